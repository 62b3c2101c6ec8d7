# SPDX-License-Identifier: GPL-3.0-or-later
"""Line pairs: pair a 2D line with a 3D line, unpair, the enabled pairs as arrays for the solver."""

from __future__ import annotations

import numpy as np

from ..properties import LinePoseError
from .items import index_of, remove_at


def pair_lines(photo, uid_2d: int, uid_3d: int) -> int:
    """Pair a 2D line with a 3D line; returns the pair's index (which becomes the active pair).

    A photo line shows one world line, so a 2D line already paired is re-paired (its pair now points to
    ``uid_3d``); one 3D line may be paired with several 2D lines (e.g. an edge interrupted by an occluder).
    """
    if index_of(photo.lines_2d, uid_2d) < 0:
        raise LinePoseError(f"No 2D line with uid {uid_2d}")
    if index_of(photo.lines_3d, uid_3d) < 0:
        raise LinePoseError(f"No 3D line with uid {uid_3d}")
    for i, pair in enumerate(photo.pairs):
        if pair.line_2d_uid == uid_2d:
            pair.line_3d_uid = uid_3d
            pair.enabled = True
            pair.residual_px, pair.inlier = 0.0, False
            photo.active_pair_index = i
            return i
    pair = photo.pairs.add()
    pair.line_2d_uid, pair.line_3d_uid, pair.enabled = uid_2d, uid_3d, True
    photo.active_pair_index = len(photo.pairs) - 1
    return photo.active_pair_index


def unpair(photo, index: int | None = None) -> None:
    """Remove a pair (default: the active one); the lines stay."""
    remove_at(photo, "pairs", "active_pair_index", "pair", index)


def enabled_pairs(photo) -> tuple[list[int], np.ndarray, np.ndarray]:
    """(pair indices, lines_2d (N, 2, 2) px, lines_3d (N, 2, 3) world) of the enabled pairs."""
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    idx, a, b = [], [], []
    for i, pair in enumerate(photo.pairs):
        if not pair.enabled:
            continue
        s, w = l2.get(pair.line_2d_uid), l3.get(pair.line_3d_uid)
        if s is None or w is None:
            raise LinePoseError(f"Pair {i + 1} refers to a deleted line: unpair it")
        idx.append(i)
        a.append((tuple(s.p1), tuple(s.p2)))
        b.append((tuple(w.p1), tuple(w.p2)))
    return idx, np.array(a, dtype=float).reshape(-1, 2, 2), np.array(b, dtype=float).reshape(-1, 2, 3)
