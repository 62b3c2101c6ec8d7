"""Inliers of a pose: MSAC scores of many hypotheses at once, and the refinement on a pose's inliers (local
optimisation), shared by RANSAC (:mod:`solver.ransac`) and trimming (:mod:`solver.trim`).

A line pair is an inlier when its RMS distance (:mod:`solver.scoring`: of its projected endpoints to its image
line, or of its image samples to its projected line) is ≤ the threshold and both endpoints are in front of the
camera; a point pair when its reprojection error is ≤ the threshold and it is in front.
"""

from __future__ import annotations

import numpy as np

from .candidate import RobustFit
from .data import SolveData
from .geometry import depths, project_points
from .refine import refine
from .scoring import score_hypotheses
from .types import Intrinsics, SolveOptions

__all__ = ["point_inliers", "refine_on_inliers", "score_hypotheses"]


def point_inliers(R: np.ndarray, t: np.ndarray, K: Intrinsics, p2: np.ndarray, p3: np.ndarray, thr: float
                  ) -> np.ndarray:
    """(M,) bool: the point pairs within ``thr`` px and in front of the camera."""
    if not len(p3):
        return np.zeros(0, dtype=bool)
    return (np.linalg.norm(project_points(R, t, K, p3) - p2, axis=1) <= thr) & (depths(R, t, p3) > 0)


def refine_on_inliers(D: SolveData, R: np.ndarray, t: np.ndarray, K: Intrinsics, inl: np.ndarray, thr: float,
                      estimate_focal: bool, opts: SolveOptions, min_pairs: int, source: str) -> RobustFit | None:
    """LM on the inliers, re-selecting them until stable; None when too few pairs agree.

    When the focal length is estimated, the pose is first refined at the hypothesis' focal length, selecting
    inliers with a 3× wider threshold (at a focal length 10 % off the right pairs miss by more than ``thr``),
    until enough pairs agree to free the focal length; then the selection uses ``thr``.
    """
    total_it = 0
    free = not estimate_focal   # whether this stage refines what was asked for (the focal length too)
    pin = point_inliers(R, t, K, D.points_2d, D.points_3d, thr if free else 3.0 * thr)
    res = sc = None
    for _ in range(8):
        n_in = int(inl.sum() + pin.sum())
        if n_in < 4 or (free and n_in < min_pairs):
            return None
        free = free or n_in >= min_pairs
        res = refine(D.subproblem(inl, pin), R, t, K, estimate_focal=estimate_focal and free,
                     max_iterations=opts.max_lm_iterations)
        total_it += res.iterations
        R, t, K = res.R, res.t, res.K
        th = thr if free else 3.0 * thr
        sc, new_inl = D.score(R[None], t[None], K, th)
        new_pin = point_inliers(R, t, K, D.points_2d, D.points_3d, th)
        stable = np.array_equal(new_inl[0], inl) and np.array_equal(new_pin, pin)
        if stable and free:
            break
        if stable:
            return None    # the wider selection is stable and still too small to fix the focal length
        inl, pin = new_inl[0], new_pin
    if not free or inl.sum() + pin.sum() < min_pairs:
        return None
    return RobustFit(float(sc[0]), res, inl, pin, total_it, source)   # free: scored with thr
