# SPDX-License-Identifier: GPL-3.0-or-later
"""Line pairs: pair a 2D line with a 3D line, unpair, the enabled pairs as arrays for the solver; a 2D line's
samples (the photo edge's points along it, issue 10)."""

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


def line_samples(line) -> np.ndarray:
    """The photo points (M, 2) the solver measures a 2D line by: its ``samples`` (the edge points the snapper
    found, p1 first, p2 last) while their ends still equal p1 and p2, else (a line drawn without snapping, or
    an end moved since) its two ends."""
    ends = np.array([tuple(line.p1), tuple(line.p2)], dtype=float)
    n = len(line.samples)
    if n < 3:
        return ends
    pts = np.empty(2 * n)
    line.samples.foreach_get("co", pts)
    pts = pts.reshape(n, 2)
    if np.array_equal(pts[[0, -1]], ends.astype(np.float32).astype(float)):
        return pts
    return ends


def set_line_samples(line, points) -> None:
    """Store the edge points (M, 2) along a 2D line as its samples and make its ends the first and the last
    (fewer than 3 points: the samples are cleared, the line is measured by its ends)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    line.samples.clear()
    if len(pts) < 3:
        return
    line.p1, line.p2 = tuple(pts[0]), tuple(pts[-1])
    for q in pts:
        line.samples.add().co = tuple(q)


def enabled_line_samples(photo) -> tuple[list[int], list[np.ndarray], np.ndarray]:
    """(pair indices, samples [(M_i, 2) px] of each 2D line (:func:`line_samples`), lines_3d (N, 2, 3)) of the
    enabled pairs, in the order of :func:`enabled_pairs`."""
    idx, pairs = _enabled(photo)
    return idx, [line_samples(s) for s, _w in pairs], _lines_3d(pairs)


def _enabled(photo):
    """(indices, [(2D line, 3D line)]) of the enabled pairs; LinePoseError for a pair of a deleted line."""
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    idx, out = [], []
    for i, pair in enumerate(photo.pairs):
        if not pair.enabled:
            continue
        s, w = l2.get(pair.line_2d_uid), l3.get(pair.line_3d_uid)
        if s is None or w is None:
            raise LinePoseError(f"Pair {i + 1} refers to a deleted line: unpair it")
        idx.append(i)
        out.append((s, w))
    return idx, out


def _lines_3d(pairs) -> np.ndarray:
    return np.array([(tuple(w.p1), tuple(w.p2)) for _s, w in pairs], dtype=float).reshape(-1, 2, 3)


def enabled_pairs(photo) -> tuple[list[int], np.ndarray, np.ndarray]:
    """(pair indices, lines_2d (N, 2, 2) px, lines_3d (N, 2, 3) world) of the enabled pairs (2D lines by their
    ends; :func:`enabled_line_samples` gives their samples)."""
    idx, pairs = _enabled(photo)
    L2 = np.array([(tuple(s.p1), tuple(s.p2)) for s, _w in pairs], dtype=float).reshape(-1, 2, 2)
    return idx, L2, _lines_3d(pairs)
