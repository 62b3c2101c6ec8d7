"""``solve_pose``: the default method (global start → LM) and the dispatcher to ``method="seed"`` and to the
default method for samples along curved edges and lens distortion (:mod:`solver.solve_lens`).

Pipeline of the default method:

1. Linear starts without sampling: the DLT of [R | t] (general scenes, ≥ 6 pairs), the plane→image homography
   (coplanar scenes, ≥ 4 pairs), P3L over triples (3–5 lines, or when the linear start fails), and ``initial``.
2. Each start is refined by Levenberg–Marquardt on all pairs; the lowest cost with every segment in front wins.
3. Fast path: if every pair then fits within the threshold, that is the answer (no sampling at all).
4. Otherwise, with ``robust=True``, RANSAC over vectorised minimal samples (P3L; a 6-pair DLT when the focal
   length is estimated) scores every hypothesis at once, and the best is refined on its inliers; when no sample
   agrees, the worst-fitting pairs are trimmed one by one.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .candidate import Candidate, RobustFit, Start
from .covariance import pose_std
from .data import SolveData
from .geometry import depths, opk_from_rotation
from .ransac import ransac
from .refine import RefineResult, refine_rows
from .starts import linear_starts, p3l_starts
from .trim import trim
from .types import (
    CheiralityError,
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    PoseResult,
    SolveOptions,
)
from .validate import (
    check_counts,
    check_degenerate,
    check_estimate_distortion,
    check_flag,
    check_initial,
    check_inputs,
    check_method,
    check_options,
    check_threshold,
)


def solve_pose(lines_2d, lines_3d, K: Intrinsics, *, initial=None, robust: bool = True,
               estimate_focal: bool = False, method: str = "auto", threshold_px: float | None = None,
               points_2d=None, points_3d=None, options: SolveOptions | None = None,
               estimate_distortion: str | None = None) -> PoseResult:
    """Camera pose (and optionally focal length and lens distortion) from 2D↔3D line pairs (and point pairs).

    Parameters
    ----------
    lines_2d : (N, 2, 2) image segment endpoints, or a sequence of N arrays (M_i, 2), M_i ≥ 2: image points along
        each edge, ordered along it (the first and last are its ends). Pixels of the photo as taken (top-left
        origin, y down, pixel centres at +0.5; distorted by K's lens).
    lines_3d : (N, 2, 3) world segment endpoints, metres. Endpoints need not correspond to the 2D ones.
    K : intrinsics and lens distortion; the focal length / distortion are the start when estimated.
    initial : optional (R (3, 3), t (3,)) world→camera start; required by ``method="seed"``.
    robust : search for wrong pairs (RANSAC) when not every pair fits.
    estimate_focal : refine fx = fy (aspect kept) too; needs ≥ 6 pairs.
    method : ``"auto"`` (default) or ``"seed"`` (the seed paper's Gauss–Newton, for reproduction: two-point
        lines on a pinhole camera only).
    threshold_px : inlier threshold on a pair's RMS distance (default 4 px): of its projected endpoints to its
        image line for two-point lines on a pinhole camera, else of its image points to its projected line.
    points_2d, points_3d : optional (M, 2) / (M, 3) point pairs (photo pixels, as taken).
    estimate_distortion : None, ``"k1"`` or ``"k1k2"``: estimate these coefficients jointly with the pose (and
        the focal length), K's other coefficients held; needs lines with ≥ 3 image points off the image centre.

    Raises
    ------
    InvalidInputError, TooFewPairsError, DegenerateConfigurationError, CheiralityError (all SolverError).
    """
    opts = check_options(options)
    check_method(method)
    robust, estimate_focal = check_flag(robust, "robust"), check_flag(estimate_focal, "estimate_focal")
    free_k = check_estimate_distortion(estimate_distortion)
    thr = check_threshold(threshold_px, opts.threshold_px)
    C = check_inputs(lines_2d, lines_3d, K, points_2d, points_3d)
    l2, l3, p2, p3 = C.lines_2d, C.lines_3d, C.points_2d, C.points_3d
    initial = check_initial(initial)
    lens = bool(free_k) or K.has_distortion or (C.samples is not None and bool((C.samples.counts > 2).any()))
    if method == "seed":
        if lens:
            raise InvalidInputError("method='seed' (the seed paper's formulation) takes two-point lines on a "
                                    "pinhole camera: no samples along the edges, no distortion")
        from .seed import solve_seed
        return solve_seed(l2, l3, K, initial, opts)
    check_counts(len(l2), len(p2), estimate_focal)
    if lens:
        from .solve_lens import solve_lens
        return solve_lens(C, K, thr, initial, robust, estimate_focal, free_k, opts)
    D = SolveData.from_pairs(l2, l3, p2, p3, K)
    check_degenerate(D)
    return _default_method(D, thr, initial, robust, estimate_focal, opts)


class _Refined(NamedTuple):
    best: Candidate | None   #: the lowest-cost candidate with every segment (and point) in front
    iterations: int          #: LM iterations spent on all starts


class _Search(NamedTuple):
    best: Candidate | None
    iterations: int
    fits: bool               #: every pair fits ``best`` within the threshold


class PinholeSolution(NamedTuple):
    """The default method's answer on the pinhole rows, before it becomes a PoseResult."""

    fit: RefineResult               #: the refinement the answer comes from (on the inliers)
    r: np.ndarray                   #: all pairs' residuals at its camera
    robust_fit: RobustFit | None    #: the search for wrong pairs that found it (None: every pair is an inlier)
    iterations: int
    label: str                      #: ``PoseResult.method``

    @property
    def line_inliers(self) -> np.ndarray | None:
        return None if self.robust_fit is None else self.robust_fit.line_inliers

    @property
    def point_inliers(self) -> np.ndarray | None:
        return None if self.robust_fit is None else self.robust_fit.point_inliers


def _default_method(D: SolveData, thr: float, initial, robust: bool, estimate_focal: bool,
                    opts: SolveOptions) -> PoseResult:
    s = pinhole_solution(D, thr, initial, robust, estimate_focal, opts)
    return _result(D, s.fit, s.r, s.robust_fit, s.iterations, s.label, estimate_focal)


def pinhole_solution(D: SolveData, thr: float, initial, robust: bool, estimate_focal: bool,
                     opts: SolveOptions) -> PinholeSolution:
    """Steps 1–4 of the default method on D's pinhole rows (see the module docstring)."""
    iters = 0
    if initial is not None:
        # a start close to the answer (e.g. the previous solve while the user edits lines): refine it first; if
        # every pair then fits, no global start is needed
        near = _refine_starts(D, [Start(*initial, D.K, "initial")], estimate_focal, opts, max_iterations=8)
        iters = near.iterations
        if near.best is not None and _fits_all(D, near.best.fit.r, thr):
            done = _converge(D, near.best, estimate_focal, opts)
            return PinholeSolution(done.best.fit, done.best.fit.r, None, iters + done.iterations, "initial+lm")
    found = _global_search(D, initial, thr, robust, estimate_focal, opts)
    best, iters = found.best, iters + found.iterations
    if robust and not found.fits:
        rf = _search_wrong_pairs(D, best, thr, estimate_focal, opts)
        if rf is not None:
            how = "trimmed" if rf.source == "trimmed" else "ransac-" + (best.label if rf.source == "start"
                                                                         else rf.source)
            r = D.problem.residuals(rf.fit.R, rf.fit.t, rf.fit.K)
            return PinholeSolution(rf.fit, r, rf, iters + rf.iterations, how + "+lm")
    if best is None:
        check_degenerate(D, scale=_extent(D))  # a degenerate configuration explains the failure best
        raise CheiralityError(f"no pose puts the {D.n} world lines in front of the camera "
                              "(check the pairs and the focal length)")
    return PinholeSolution(best.fit, best.fit.r, None, iters, best.label + "+lm")


def _global_search(D: SolveData, initial, thr: float, robust: bool, estimate_focal: bool, opts: SolveOptions
                   ) -> _Search:
    """The best candidate from the global starts (and ``initial``), refined to convergence if it fits."""
    starts = linear_starts(D, D.K, estimate_focal)
    if initial is not None:
        starts.append(Start(*initial, D.K, "initial"))
    if not starts or D.n < 6 or (D.dir_spread < 1e-3 and D.planarity > 0.15 and not estimate_focal):
        # 3–5 lines, no linear start, or directions in one plane (the DLT is then poorly conditioned)
        starts += p3l_starts(D, D.K, opts.seed)
    # with robust=True a start spoiled by wrong pairs must not cost a full LM: cap the first pass
    first = _refine_starts(D, starts, estimate_focal, opts, max_iterations=5 if robust else None)
    best, iters = first.best, first.iterations
    if best is not None and _fits_all(D, best.fit.r, thr):
        done = _converge(D, best, estimate_focal, opts)
        return _Search(done.best, iters + done.iterations, True)
    if not estimate_focal and D.n >= 3 and (best is None or best.label != "p3l") and not (robust and D.n >= 6):
        # the linear start landed in a poor minimum: try the minimal solver too, on other triples (no-robust path)
        more = _refine_starts(D, p3l_starts(D, D.K, opts.seed + 1), estimate_focal, opts)
        iters += more.iterations
        if more.best is not None and (best is None or more.best.cost < best.cost):
            best = more.best
    return _Search(best, iters, best is not None and _fits_all(D, best.fit.r, thr))


def _search_wrong_pairs(D: SolveData, best: Candidate | None, thr: float, estimate_focal: bool,
                        opts: SolveOptions) -> RobustFit | None:
    """RANSAC; when no sample finds a consensus, drop the worst-fitting pairs of ``best`` one by one instead."""
    found = ransac(D, D.K, thr, estimate_focal, opts, prior=best)
    if found is None and best is not None:
        found = trim(D, best.R, best.t, best.K, thr, estimate_focal, opts)
    return found


def _refine_starts(D: SolveData, starts: list[Start], estimate_focal: bool, opts: SolveOptions,
                   max_iterations: int | None = None) -> _Refined:
    """LM on all pairs from each start that puts at least half the segment endpoints in front."""
    prob = D.problem
    max_iterations = opts.max_lm_iterations if max_iterations is None else max_iterations
    best, total_it = None, 0
    for R, t, K, label in starts:
        if 2 * int(np.count_nonzero(depths(R, t, prob.X) > 0)) < len(prob.X):  # also skips NaN starts
            continue
        res = refine_rows(D.rows, R, t, K, estimate_focal=estimate_focal, max_iterations=max_iterations)
        total_it += res.iterations
        if not (_in_front(res.R, res.t, prob.X) and _in_front(res.R, res.t, prob.Xp)):
            continue
        if best is None or res.cost < best.cost:
            best = Candidate(label, res)
    return _Refined(best, total_it)


def _converge(D: SolveData, best: Candidate, estimate_focal: bool, opts: SolveOptions) -> _Refined:
    """``best`` of a capped first pass refined to convergence when it stopped at its cap."""
    if best.converged:
        return _Refined(best, 0)
    again = _refine_starts(D, [best.start()], estimate_focal, opts)
    return _Refined(again.best or best, again.iterations)


def _in_front(R: np.ndarray, t: np.ndarray, X: np.ndarray) -> bool:
    return not len(X) or bool((depths(R, t, X) > 0).all())


def _fits_all(D: SolveData, r: np.ndarray, thr: float) -> bool:
    """Whether every pair fits within ``thr`` at the all-pairs residuals r."""
    d, pe = D.errors(r)
    return bool(np.einsum("ij,ij->i", d, d).max(initial=0.0) <= 2.0 * thr * thr) and (not D.m or pe.max() <= thr)


def _extent(D: SolveData) -> float:
    """The largest coordinate difference of the segment endpoints from the first one (m)."""
    X = D.lines_3d.reshape(-1, 3)
    return (float(np.abs(X - X[0]).max()) if len(X) else 0.0) or 1.0


def _result(D: SolveData, fit: RefineResult, r: np.ndarray, robust_fit: RobustFit | None, iters: int, label: str,
            estimate_focal: bool) -> PoseResult:
    """The PoseResult of ``fit`` with all pairs' residuals r; the inliers are ``robust_fit``'s (default: all).

    ``fit.r`` holds the residuals of the pairs the fit used (the inliers): the RMS and the σ come from those.
    """
    if robust_fit is None:
        line_in, point_in = np.ones(D.n, dtype=bool), np.ones(D.m, dtype=bool)
    else:
        line_in, point_in = robust_fit.line_inliers, robust_fit.point_inliers
    d, pe = D.errors(r)
    e = np.einsum("ij,ij->i", d, d)                   # per pair, the sum of its two squared distances
    ssr, n_res = 2.0 * fit.cost, len(fit.r)           # over the residuals of the fit: 2 per line and per point
    n_dist = n_res - int(np.count_nonzero(point_in))  # the distances in the RMS: 2 per line, 1 per point
    R, t = np.ascontiguousarray(fit.R), np.ascontiguousarray(fit.t)
    std = pose_std(R, fit.H, ssr, n_res, estimate_focal, fit.H_inv)
    if not math.isfinite(float(std["position_m"].sum())) and n_res > (7 if estimate_focal else 6):
        check_degenerate(D, scale=_extent(D))
        raise DegenerateConfigurationError(
            "degenerate configuration: the pairs do not fix every degree of freedom of the pose "
            "(e.g. all lines in a plane through the camera, or too few independent directions)")
    return PoseResult(rotation=R, translation=t, camera_center=-(R.T @ t), intrinsics=fit.K,
                      residuals_px=np.sqrt(0.5 * e), inliers=line_in, rms_px=(ssr / n_dist) ** 0.5 if n_dist else 0.0,
                      iterations=int(iters), std=std, opk=opk_from_rotation(R.T), method=label,
                      point_residuals_px=pe, point_inliers=point_in)
