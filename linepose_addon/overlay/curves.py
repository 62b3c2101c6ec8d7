# SPDX-License-Identifier: GPL-3.0-or-later
"""Straight world lines as the photo shows them through a distorting lens: polylines (no gpu here).

A 3D line projects to a straight line in the pinhole image; the lens bends it. :func:`reproject_curve` samples
the pinhole image of a world segment densely (every ``step_px`` pinhole pixels), then distorts the samples
(``solver.distortion.distort``), so the overlay draws the curve the photo's edge follows. Samples beyond the
radius where the lens model folds over (outside the frame) are dropped: the curve stops there.
"""

import math

import numpy as np

from ...solver.distortion import distort, max_monotonic_radius
from ...solver.geometry import project_points_pinhole

MAX_POINTS = 256


def clip_to_front(R, t, p1, p2, z_min=1e-3):
    """The world segment p1-p2 (2, 3) cut to the part in front of the camera (depth > z_min); None if behind."""
    X = np.array([p1, p2], dtype=float)
    z = (X @ np.asarray(R, dtype=float).T + np.asarray(t, dtype=float))[:, 2]
    if z[0] <= z_min and z[1] <= z_min:
        return None
    if z[0] <= z_min or z[1] <= z_min:
        s = (z_min - z[0]) / (z[1] - z[0])
        X[0 if z[0] <= z_min else 1] = X[0] + s * (X[1] - X[0])
    return X


def reproject_curve(R, t, K, p1, p2, step_px: float = 4.0, z_min: float = 1e-3):
    """World segment -> the photo pixels (M, 2) of its image, M >= 2 (M = 2 for a pinhole lens), clipped to the
    part in front of the camera; None if it is all behind, or all where the lens folds over.

    R (3, 3), t (3,): world->camera; K: ``solver.Intrinsics`` with its distortion.
    """
    X = clip_to_front(R, t, p1, p2, z_min)
    if X is None:
        return None
    ends = project_points_pinhole(R, t, K, X)
    if not K.has_distortion:
        return ends
    n = int(min(MAX_POINTS - 1, max(1, math.ceil(float(np.hypot(*(ends[1] - ends[0]))) / step_px))))
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    pin = ends[0] + s * (ends[1] - ends[0])     # the pinhole image of a 3D line is straight
    r = np.hypot((pin[:, 0] - K.cx) / K.fx, (pin[:, 1] - K.cy) / K.fy)
    keep = r < max_monotonic_radius(K.distortion)
    if keep.sum() < 2:
        return None
    return distort(K, pin[keep])


def polyline_segments(points):
    """Consecutive pairs ((x1, y1), (x2, y2)) of a polyline (M, 2)."""
    pts = [tuple(p) for p in points]
    return list(zip(pts[:-1], pts[1:], strict=False))
