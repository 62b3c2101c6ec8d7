"""The default method for lines sampled along curved edges and for lens distortion, known or estimated.

Reached when a line has more than two image points, K has distortion, or ``estimate_distortion`` asks for it
(a pinhole solve of two-point lines never comes here). Steps:

1. The start lens: K's distortion; when coefficients are estimated, k1 from the plumb-line start
   (:mod:`solver.plumb_line`: the k1 that makes each line's samples collinear, before any pose is known).
2. Pose starts from the pinhole pipeline (:func:`solver.solve.pinhole_solution`, every global start and RANSAC)
   on chords: the samples undistorted by the start lens, each line's total-least-squares line from its first
   to its last sample. Hypotheses score a line pair by the RMS distance of its undistorted samples to its
   projected line.
3. Levenberg–Marquardt on every sample (:class:`~solver.sample_rows.SampleRows`: its distance in photo pixels to
   the projection of its 3D line through the lens) and every point pair (:class:`~solver.sample_rows.PointRows`)
   over the pose, the focal length with ``estimate_focal`` and the coefficients asked for, from the best pinhole
   pose. With ``robust`` the inliers are then re-selected by their sample RMS (≤ the threshold, in front) and
   the fit repeated until they no longer change.

A large unknown distortion bends the chords of step 2 enough to spoil the pinhole poses (0.2–3.3° on the real
chessboard photos of examples/real/); the plumb-line start straightens them before any pose is needed.

Conventions as in :mod:`solver.types` and :mod:`solver.distortion`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .covariance import camera_std
from .data import SolveData
from .distortion import undistort
from .geometry import depths, opk_from_rotation
from .lm import LMOptions, levenberg_marquardt
from .plumb_line import plumb_line_k1
from .problem import CameraProblem, CameraState
from .refine import RefineResult
from .sample_rows import PointRows, SampleRows
from .samples import LineSamples
from .solve import pinhole_solution
from .types import (
    CheiralityError,
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    PoseResult,
    SolveOptions,
)
from .validate import Checked, check_degenerate, check_lens_request

#: re-selections of the inliers after the joint fit, at most
RESELECT = 4


class _Pairs(NamedTuple):
    """The validated pairs in the photo's pixels."""

    samples: LineSamples
    lines_3d: np.ndarray
    points_2d: np.ndarray
    points_3d: np.ndarray


class _Fit(NamedTuple):
    fit: RefineResult
    line_in: np.ndarray       #: (N,) bool
    point_in: np.ndarray      #: (M,) bool
    rms: np.ndarray           #: (N,) each pair's sample RMS at the fit, photo px
    point_err: np.ndarray     #: (M,) each point's reprojection error, photo px
    iterations: int
    label: str


def solve_lens(C: Checked, K: Intrinsics, thr: float, initial, robust: bool, estimate_focal: bool,
               free_k: tuple[str, ...], opts: SolveOptions) -> PoseResult:
    """The camera (and lens) of the pairs ``C`` from K (its focal length and distortion are the start of the
    estimated ones)."""
    samples = C.samples if C.samples is not None else LineSamples.from_endpoints(C.lines_2d)
    pairs = _Pairs(samples, C.lines_3d, C.points_2d, C.points_3d)
    check_lens_request(samples, K, free_k, undistort(K, samples.uv), undistort(K, pairs.points_2d),
                       focal_free=estimate_focal)
    free = (("f",) if estimate_focal else ()) + free_k
    K0 = K
    if "k1" in free_k:
        K0 = K.with_distortion((plumb_line_k1(samples, K), *K.distortion[1:]))
    return _result(pairs, _from_start_lens(pairs, K0, thr, initial, robust, free, opts), free)


def _chord_lens(pairs: _Pairs, K0: Intrinsics, free: tuple[str, ...]) -> Intrinsics:
    """The lens that undistorts the image points for the pinhole starts of step 2: K0, or when the focal length
    is free and K0's lens (whose coefficients hold at the true focal length, not at its start) has no pinhole
    point for some of them, the plumb-line k1 at the start focal length, else no lens."""
    candidates = [K0]
    if "f" in free:
        candidates += [K0.pinhole.with_distortion((plumb_line_k1(pairs.samples, K0.pinhole), 0.0, 0.0)), K0.pinhole]
    for lens in candidates:
        if np.isfinite(undistort(lens, pairs.samples.uv)).all() and np.isfinite(undistort(lens, pairs.points_2d)).all():
            return lens
    raise InvalidInputError(f"an image point lies where the start lens {K0.distortion} has no pinhole point "
                            "(beyond the radius where it folds)")


def _from_start_lens(pairs: _Pairs, K0: Intrinsics, thr: float, initial, robust: bool, free: tuple[str, ...],
                     opts: SolveOptions) -> _Fit:
    """Steps 2 and 3 from the start lens K0."""
    lens = _chord_lens(pairs, K0, free)
    und = pairs.samples.with_uv(undistort(lens, pairs.samples.uv))
    p2 = undistort(lens, pairs.points_2d)
    D = SolveData.from_pairs(und.chords(), pairs.lines_3d, p2, pairs.points_3d, K0.pinhole, samples=und)
    check_degenerate(D)
    sol = pinhole_solution(D, thr, initial, robust, "f" in free, opts)
    line_in = np.ones(D.n, dtype=bool) if sol.line_inliers is None else sol.line_inliers
    point_in = np.ones(D.m, dtype=bool) if sol.point_inliers is None else sol.point_inliers
    K = _with_focal(K0, sol.fit.K.fx, free) if "f" in free else K0
    return _joint(pairs, sol.fit.R, sol.fit.t, K, line_in, point_in, thr, robust, free, opts,
                  sol.iterations, sol.label + "+samples")


def _with_focal(K: Intrinsics, f: float, free: tuple[str, ...]) -> Intrinsics:
    """K at the focal length f, the estimated coefficients rescaled to move the photo's pixels as before
    (k_j r^(2j) at the same pixel radius: k_j ∝ f^(2j)); K itself when that lens would fold the frame."""
    ratio2 = (f / K.fx) ** 2
    k = [c * ratio2 ** (j + 1) if name in free else c
         for j, (name, c) in enumerate(zip(("k1", "k2", "k3"), K.distortion))]
    try:
        return replace(K, fx=float(f), fy=float(f) * (K.fy / K.fx), distortion=tuple(k))
    except InvalidInputError:
        return K


def _blocks(pairs: _Pairs, K: Intrinsics, line_in: np.ndarray, point_in: np.ndarray) -> list:
    blocks = [SampleRows(pairs.samples.select(line_in), pairs.lines_3d[line_in], K)]
    if point_in.any():
        blocks.append(PointRows(pairs.points_2d[point_in], pairs.points_3d[point_in]))
    return blocks


def _joint(pairs: _Pairs, R: np.ndarray, t: np.ndarray, K: Intrinsics, line_in: np.ndarray, point_in: np.ndarray,
           thr: float, robust: bool, free: tuple[str, ...], opts: SolveOptions, iterations: int, label: str) -> _Fit:
    """Step 3: the joint fit on the inliers, re-selected by their sample RMS until stable (``robust``)."""
    min_pairs = 6 if "f" in free else 4
    fit = rms = pe = None
    for _ in range(RESELECT):
        problem = CameraProblem(_blocks(pairs, K, line_in, point_in), free)
        out = levenberg_marquardt(problem, CameraState.of(R, t, K), LMOptions(max_iterations=opts.max_lm_iterations))
        x = out.x
        fit = RefineResult(x.R, x.t, x.K, out.iterations, out.cost, out.r, out.H, out.H_inv, out.stop)
        iterations += out.iterations
        R, t, K = x.R, x.t, x.K
        rms, pe, front, pfront = _errors(pairs, x)
        if not robust:
            break
        new_in, new_pin = (rms <= thr) & front, (pe <= thr) & pfront
        if (np.array_equal(new_in, line_in) and np.array_equal(new_pin, point_in)) or \
                int(new_in.sum() + new_pin.sum()) < min_pairs or int(new_in.sum()) < 3 and len(new_in) >= 3:
            break
        line_in, point_in = new_in, new_pin
    return _Fit(fit, line_in, point_in, rms, pe, iterations, label)


def _errors(pairs: _Pairs, x: CameraState):
    """Every pair's sample RMS (N,) and point error (M,) at the state x, and whether each is in front."""
    S = pairs.samples
    r = SampleRows(S, pairs.lines_3d, x.K).residuals(x)
    bad = ~np.isfinite(r)
    rms = np.where(np.add.reduceat(bad, S.first) > 0, np.inf, S.rms(np.where(bad, 0.0, r)))
    front = (depths(x.R, x.t, pairs.lines_3d.reshape(-1, 3)).reshape(-1, 2) > 0).all(axis=1)
    if len(pairs.points_2d):
        pr = PointRows(pairs.points_2d, pairs.points_3d).residuals(x).reshape(-1, 2)
        pe = np.hypot(pr[:, 0], pr[:, 1])
        pfront = depths(x.R, x.t, pairs.points_3d) > 0
    else:
        pe, pfront = np.zeros(0), np.zeros(0, dtype=bool)
    return rms, pe, front, pfront


def _result(pairs: _Pairs, best: _Fit, free: tuple[str, ...]) -> PoseResult:
    fit = best.fit
    R, t = np.ascontiguousarray(fit.R), np.ascontiguousarray(fit.t)
    if not (_in_front(R, t, pairs.lines_3d[best.line_in].reshape(-1, 3))
            and _in_front(R, t, pairs.points_3d[best.point_in])):
        raise CheiralityError(f"no pose puts the {pairs.samples.n} world lines in front of the camera "
                              "(check the pairs, the focal length and the distortion)")
    ssr, n_res = 2.0 * fit.cost, len(fit.r)
    n_points = int(best.point_in.sum())
    n_dist = n_res - n_points                       # 1 per sample, 1 per point (2 residuals)
    std = camera_std(R, fit.H, ssr, n_res, free, fit.H_inv)
    _check_determined(std, n_res, len(free))
    return PoseResult(rotation=R, translation=t, camera_center=-(R.T @ t), intrinsics=fit.K,
                      residuals_px=best.rms, inliers=best.line_in,
                      rms_px=math.sqrt(ssr / n_dist) if n_dist else 0.0, iterations=int(best.iterations),
                      std=std, opk=opk_from_rotation(R.T), method=best.label, point_residuals_px=best.point_err,
                      point_inliers=best.point_in)


def _check_determined(std: dict, n_res: int, n_free: int) -> None:
    if n_res <= 6 + n_free:
        return
    if not math.isfinite(float(std["position_m"].sum())):
        raise DegenerateConfigurationError(
            "degenerate configuration: the pairs do not fix every degree of freedom of the pose "
            "(e.g. all lines in a plane through the camera, or too few independent directions)")
    if std["distortion"] is not None and not np.isfinite(std["distortion"]).all():
        raise DegenerateConfigurationError("the samples do not fix the distortion (too few lines with samples "
                                           "off the image centre, or lines through the principal point)")
    if std["focal_px"] is not None and not math.isfinite(std["focal_px"]):
        raise DegenerateConfigurationError("the pairs do not fix the focal length together with the distortion")


def _in_front(R: np.ndarray, t: np.ndarray, X: np.ndarray) -> bool:
    return not len(X) or bool((depths(R, t, X) > 0).all())

