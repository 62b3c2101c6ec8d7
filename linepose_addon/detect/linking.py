# SPDX-License-Identifier: GPL-3.0-or-later
"""Linking (step 2 of :mod:`.segments`): two edge points found at pixels up to 2 apart are linked when their
normals agree within ``link_angle_deg`` and each lies on the other's edge line within ``link_offset_px`` (so the
two parallel edges of a thin stripe stay apart). The linked points' connected components (:mod:`.components`)
are the chains that :mod:`.splitting` cuts into straight pieces."""

from __future__ import annotations

import numpy as np

from .edges import EdgePoints
from .records import DetectOptions

__all__ = ("link_pairs",)

_OFFSETS = ((0, 1), (1, -1), (1, 0), (1, 1), (0, 2), (2, 0), (1, 2), (2, 1), (2, -1), (1, -2), (2, 2), (2, -2))


def link_pairs(ep: EdgePoints, opts: DetectOptions) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (a, b) of linked edge points (see the module docstring)."""
    H, W = ep.shape
    r, c = ep.pixel[:, 0], ep.pixel[:, 1]
    grid = np.full(H * W, -1, dtype=np.int64)
    grid[r * W + c] = np.arange(len(ep))
    cos_max = np.cos(np.radians(opts.link_angle_deg))
    la, lb = [], []
    for dr, dc in _OFFSETS:
        rr, cc = r + dr, c + dc
        ok = (rr < H) & (cc >= 0) & (cc < W)
        a = np.nonzero(ok)[0]
        b = grid[rr[a] * W + cc[a]]
        a, b = a[b >= 0], b[b >= 0]
        na, nb = ep.normal[a], ep.normal[b]
        d = ep.xy[b] - ep.xy[a]
        good = (np.abs(np.einsum("ij,ij->i", na, nb)) >= cos_max)
        good &= np.abs(np.einsum("ij,ij->i", d, na)) <= opts.link_offset_px
        good &= np.abs(np.einsum("ij,ij->i", d, nb)) <= opts.link_offset_px
        la.append(a[good])
        lb.append(b[good])
    return np.concatenate(la), np.concatenate(lb)
