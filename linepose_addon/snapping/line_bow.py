# SPDX-License-Identifier: GPL-3.0-or-later
"""The bow of the image edge along a line already drawn or snapped (:func:`edge_bow`; pure NumPy).

The edge points in a band around the line are tested for a curve, as a lens that is not pinhole bends a straight
edge (:func:`..bow.bow_near_line`); through the photo's known lens they are tested undistorted: a bow left means
the coefficients are off."""

from __future__ import annotations

import numpy as np

from ..bow import Bow, bow_near_line
from .band import Warp, candidate_edge_points

__all__ = ("edge_bow",)


def edge_bow(image: np.ndarray, p1, p2, *, lens=None, band_px: float = 4.0, sigma: float = 1.0,
             min_contrast: float = 0.04) -> Bow | None:
    """The :func:`bow_test` of the image edge along a line already drawn (or snapped) from ``p1`` to ``p2``.

    image: (H, W) gray or (H, W, C) colour float array, row 0 = top. The edge points within ``band_px`` of the
    segment whose gradient is nearly perpendicular to it are tested. ``lens``: the photo's lens (a
    ``solver.Intrinsics`` with distortion): the edge points along the curve it makes of the segment are tested
    undistorted (a bow left means the coefficients are off). None when there are too few of them.
    """
    img = np.asarray(image)
    warp = Warp(lens)
    p1, p2 = warp.straight(np.asarray([p1, p2], dtype=np.float64).reshape(2, 2))
    v = p2 - p1
    length = float(np.hypot(*v))
    if not np.isfinite(length) or length < 6.0:
        return None
    d = v / length
    n = np.array([-d[1], d[0]])
    found = candidate_edge_points(img, p1, p2, d, n, length, band_px, sigma, min_contrast, 12.0, warp)
    if found is None or len(found.xy) < 8:
        return None
    return bow_near_line(found.xy, p1, d, p1, p2, band_px, float(np.hypot(*img.shape[:2])))
