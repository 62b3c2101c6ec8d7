# SPDX-License-Identifier: GPL-3.0-or-later
"""Snapping a drawn segment (:func:`refine_segment`, on a bpy Image :func:`snap_on_image`): the straight snap
(:mod:`.straight`), through the photo's lens when it is known; without one, a curved edge (:mod:`.curve`) when the
straight snap hints at one."""

from __future__ import annotations

import numpy as np

from ..image_pixels import image_array
from .band import Warp
from .curve import snap_curved
from .result import SnapResult, kept
from .straight import LOW_COVERAGE, snap_straight, to_photo

__all__ = ("refine_segment", "snap_on_image")


def refine_segment(image: np.ndarray, p1, p2, *, lens=None, follow_curve: bool = True, search_px: float = 6.0,
                   sigma: float = 1.0, min_contrast: float = 0.04, max_angle_deg: float = 12.0,
                   min_coverage: float = 0.5, proximity: float = 0.35, ambiguity: float = 0.8) -> SnapResult:
    """Snap a drawn segment to the strongest straight intensity edge nearby (straight in the world: through the
    photo's lens, a curve on the photo).

    image: (H, W) gray or (H, W, C) colour float array, row 0 = top, values ~0..1.
    p1, p2: (2,) drawn endpoints in pixels.
    lens: the photo's lens, a ``solver.Intrinsics`` with distortion (None or a pinhole one: the photo's pixels).
    Through a lens the edge points are undistorted, the straight edge is found among them, and its ends and
    samples are carried back onto the photo: the snapped line follows the curve the lens makes of the edge.
    follow_curve: without a lens, an edge that bows (a lens not known yet) is followed along its curve
    (:func:`.curve.snap_curved`) when a straight line does not fit it.
    search_px: how far (perpendicular) from the drawn segment an edge may be. min_contrast: smallest
    intensity step (0..1) treated as an edge. max_angle_deg: largest turn allowed. min_coverage: fraction of
    the segment's length that must be supported by edge points. proximity: σ of the preference for edges
    near the drawn segment, as a fraction of search_px (0: no preference, the strongest edge wins).
    ambiguity: if another edge more than 1.5 px away scores at least this fraction of the best one, the
    segment is kept as drawn (1: never).
    """
    gray = np.asarray(image)
    p1 = np.asarray(p1, dtype=np.float64).reshape(2)
    p2 = np.asarray(p2, dtype=np.float64).reshape(2)
    if gray.ndim not in (2, 3) or gray.shape[0] < 1 or gray.shape[1] < 1:
        raise ValueError(f"image must be a (H, W) or (H, W, C) array, got shape {gray.shape}")
    opts = dict(search_px=search_px, sigma=sigma, min_contrast=min_contrast, max_angle_deg=max_angle_deg)
    tuning = dict(min_coverage=min_coverage, proximity=proximity, ambiguity=ambiguity)
    warp = Warp(lens)
    if warp.lens is not None:
        a, b = warp.straight(np.array([p1, p2]))
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            return kept(p1, p2, "segment beyond the part of the photo the lens distortion covers")
        return to_photo(snap_straight(gray, a, b, warp, **opts, **tuning), warp, p1, p2)
    res = snap_straight(gray, p1, p2, warp, **opts, **tuning)
    if follow_curve and _may_curve(res):
        curve = snap_curved(gray, p1, p2, **opts)
        if curve is not None:
            return curve
    return res


def _may_curve(res: SnapResult) -> bool:
    """Whether the straight snap's result hints at a curved edge: its edge points bow, or a straight line covers
    too little of the segment (the middle of a strongly bowed edge lies beyond the search band). Two parallel
    edges (ambiguous) or no edge at all are no hint."""
    return (res.bow is not None and res.bow.significant) or (not res.snapped and res.reason.startswith(LOW_COVERAGE))


def snap_on_image(image, p1, p2, **kw) -> SnapResult:
    """:func:`refine_segment` on a bpy Image (pixels read once, cached)."""
    return refine_segment(image_array(image), p1, p2, **kw)
