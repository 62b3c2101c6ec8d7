"""Trimming: backward elimination of the worst-fitting pairs, the fallback when no RANSAC sample agrees."""

from __future__ import annotations

import numpy as np

from .candidate import RobustFit
from .consensus import refine_on_inliers
from .data import SolveData
from .refine import refine
from .types import Intrinsics, SolveOptions


def trim(D: SolveData, R: np.ndarray, t: np.ndarray, K: Intrinsics, thr: float, estimate_focal: bool,
         opts: SolveOptions) -> RobustFit | None:
    """Refit on all pairs, drop the worst-fitting one, refit, … until the rest fit within ``thr``; then the
    inliers are re-selected as in RANSAC's local optimisation. None when fewer pairs than a pose needs remain."""
    min_pairs = 6 if estimate_focal else 4
    inl = np.ones(D.n, dtype=bool)
    pin = np.ones(D.m, dtype=bool)
    total_it = 0
    while True:
        if inl.sum() + pin.sum() < min_pairs:
            return None
        res = refine(D.subproblem(inl, pin), R, t, K, estimate_focal=estimate_focal,
                     max_iterations=opts.max_lm_iterations)
        total_it += res.iterations
        R, t, K = res.R, res.t, res.K
        d, pe = D.errors(D.problem.residuals(R, t, K))
        rms2 = np.where(inl, 0.5 * np.einsum("ij,ij->i", d, d), -1.0)
        pe2 = np.where(pin, pe * pe, -1.0)
        worst_line, worst_point = float(rms2.max(initial=-1.0)), float(pe2.max(initial=-1.0))
        if max(worst_line, worst_point) <= thr * thr:
            break
        if worst_line >= worst_point:
            inl[int(np.argmax(rms2))] = False
        else:
            pin[int(np.argmax(pe2))] = False
    out = refine_on_inliers(D, R, t, K, inl, thr, estimate_focal, opts, min_pairs, "trimmed")
    return None if out is None else out._replace(iterations=total_it + out.iterations)
