"""``solve_pose``: the default method (global start → LM) and the dispatcher to ``method="seed"``.

Pipeline of the default method:

1. Linear starts without sampling: the DLT of [R | t] (general scenes, ≥ 6 pairs), the plane→image homography
   (coplanar scenes, ≥ 4 pairs), P3L over triples (3–5 lines, or when the linear start fails), and ``initial``.
2. Each start is refined by Levenberg–Marquardt on all pairs; the lowest cost with every segment in front wins.
3. Fast path: if every pair then fits within the threshold, that is the answer (no sampling at all).
4. Otherwise, with ``robust=True``, RANSAC over vectorised minimal samples (P3L; a 6-pair DLT when the focal
   length is estimated) scores every hypothesis at once, and the best is refined on its inliers.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from . import robust as _robust
from .constraints import point_normals, stack_constraints
from .geometry import depths, eigvalsh3, image_lines, opk_from_rotation, plane_normals
from .init_dlt import dlt_pose
from .init_planar import planar_poses
from .minimal import p3l
from .refine import Problem, pose_std, refine
from .types import (
    CheiralityError,
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    PoseResult,
    SolveOptions,
)
from .validate import Checked, check_counts, check_degenerate, check_inputs

METHODS = ("auto", "seed")
_DEFAULTS = SolveOptions()


class _Data:
    """Everything derived once from the inputs."""

    def __init__(self, checked: Checked, K: Intrinsics):
        l2, l3, p2, p3 = checked[:4]
        self.l2, self.l3, self.p2, self.p3, self.K = l2, l3, p2, p3, K
        self.n, self.m = len(l2), len(p2)
        self.lines_px = image_lines(l2, checked.d2, checked.sq2)
        self.normals = plane_normals(self.lines_px, K)
        self.dirs = checked.d3 / np.sqrt(checked.sq3)[:, None]
        if self.m:
            K_inv = np.array([[1.0 / K.fx, 0.0, -K.cx / K.fx], [0.0, 1.0 / K.fy, -K.cy / K.fy], [0.0, 0.0, 1.0]])
            self.pnormals = point_normals(p2, K_inv)
            X = np.concatenate([l3.reshape(-1, 3), p3])
        else:
            self.pnormals = np.zeros((0, 3))
            X = l3.reshape(-1, 3)
        self.centroid = X.sum(axis=0) / len(X)
        Xc = X - self.centroid
        ev = eigvalsh3(Xc.T @ Xc)                      # ascending; planarity = σ_min / σ_max
        #: RMS distance of the world points from their centroid (m)
        self.radius = (sum(ev) / len(X)) ** 0.5 if ev[2] > 0 else 1.0
        self.planarity = (max(ev[0], 0.0) / ev[2]) ** 0.5 if ev[2] > 0 else 0.0
        self.dir_gram = self.dirs.T @ self.dirs
        evd = self.dir_eig = eigvalsh3(self.dir_gram)
        #: ≈ 0 when every line direction is parallel to one plane (e.g. two families of parallel lines)
        self.dir_spread = evd[0] / evd[2] if evd[2] > 0 else 0.0
        self._all = None
        self._err_key, self._err = None, None

    def errors(self, R, t, K) -> tuple[np.ndarray, np.ndarray]:
        """Signed endpoint-to-line distances (N, 2) and point reprojection errors (M,), px (last call cached)."""
        key = self._err_key
        if key is None or key[0] is not R or key[1] is not t or key[2] != K:  # holds R, t: ids stay unique
            self.seed_errors(R, t, K, self.problem().residuals(R, t, K))
        return self._err

    def seed_errors(self, R, t, K, r: np.ndarray) -> None:
        """Cache the residuals (m,) of all pairs at (R, t, K), known from elsewhere, for :meth:`errors`."""
        d = r[:2 * self.n].reshape(self.n, 2)
        pe = np.hypot(r[2 * self.n::2], r[2 * self.n + 1::2]) if self.m else np.zeros(0)
        self._err_key, self._err = (R, t, K), (d, pe)

    def problem(self, line_mask=None, point_mask=None) -> Problem:
        if line_mask is None and point_mask is None:
            if self._all is None:
                self._all = Problem(self.lines_px, self.l3, self.p2, self.p3, self.K)
            return self._all
        lm = slice(None) if line_mask is None else line_mask
        pm = slice(None) if point_mask is None else point_mask
        return Problem(self.lines_px[lm], self.l3[lm], self.p2[pm], self.p3[pm], self.K)

    def constraints(self, line_mask=None, point_mask=None):
        """Incidence constraints (normals (C, 3), world points (C, 3)) of the (masked) pairs."""
        lm = slice(None) if line_mask is None else line_mask
        pm = slice(None) if point_mask is None else point_mask
        return stack_constraints(self.normals[lm], self.l3[lm], self.pnormals[pm], self.p3[pm])


class _LazyRng:
    """np.random.default_rng(seed), created on first use (the fast path never needs it)."""

    def __init__(self, seed: int) -> None:
        self._seed, self._rng = seed, None

    def __getattr__(self, name):
        if self._rng is None:
            self._rng = np.random.default_rng(self._seed)
        return getattr(self._rng, name)


def _in_front(R, t, X) -> bool:
    return bool((depths(R, t, X) > 0).all())


def _linear_starts(D: _Data, K: Intrinsics, estimate_focal: bool, line_mask=None, point_mask=None):
    """Linear starts (R, t, K) from all (masked) pairs: DLT and/or homography, by planarity."""
    starts = []
    # with estimate_focal the normals are those of the starting focal length; the linear solve then finds the
    # factor g between it and the true one (f = g · K.fx)
    n_rows, X_rows = D.constraints(line_mask, point_mask)
    planar = D.planarity < 1e-6
    near_planar = D.planarity < 0.15
    if near_planar:
        for R, t, g in planar_poses(n_rows, X_rows, estimate_focal):
            starts.append((R, t, K.with_focal(K.fx * g) if estimate_focal else K, "planar"))
    if not planar and len(n_rows) >= 12:
        known = line_mask is None and point_mask is None and not D.m  # then X_rows are exactly D's points
        res = dlt_pose(n_rows, X_rows, estimate_focal, *((D.centroid, D.radius) if known else ()))
        if res is not None:
            R, t, g = res
            starts.append((R, t, K.with_focal(K.fx * g) if estimate_focal else K, "dlt"))
    return starts


def _p3l_starts(D: _Data, K: Intrinsics, rng, max_triples: int = 40):
    """P3L over line triples (all for small N), the best few by truncated cost."""
    if D.n < 3:
        return []
    trip = list(combinations(range(D.n), 3))
    if len(trip) > max_triples:
        idx = rng.choice(len(trip), size=max_triples, replace=False)
        trip = [trip[i] for i in idx]
    T = np.array(trip)
    R, t, bi = p3l(D.normals[T], D.dirs[T], D.l3[T, 0], rng)
    if len(R) == 0:
        return []
    score, _ = _robust.score_hypotheses(R, t, K, D.lines_px, D.l3, np.inf)
    order = np.argsort(score)[:4]
    return [(R[i], t[i], K, "p3l") for i in order]


def _refine_starts(D: _Data, starts, estimate_focal, opts: SolveOptions, line_mask=None, point_mask=None,
                   max_iterations: int | None = None):
    """LM from each start on the (masked) pairs; best (cost, R, t, K, label, RefineResult, converged) with all
    points in front."""
    prob = D.problem(line_mask, point_mask)
    max_iterations = opts.max_lm_iterations if max_iterations is None else max_iterations
    best = None
    total_it = 0
    for R, t, K, label in starts:
        if 2 * int(np.count_nonzero(depths(R, t, prob.X) > 0)) < len(prob.X):  # also skips NaN starts
            continue
        res = refine(prob, R, t, K, estimate_focal=estimate_focal, max_iterations=max_iterations)
        total_it += res.iterations
        if res.r is not None and line_mask is None and point_mask is None:
            D.seed_errors(res.R, res.t, res.K, res.r)
        if not _in_front(res.R, res.t, prob.X):
            continue
        if prob.n_points and not _in_front(res.R, res.t, prob.Xp):
            continue
        if best is None or res.cost < best[0]:
            best = (res.cost, res.R, res.t, res.K, label, res, res.iterations < max_iterations)
    return best, total_it


def _converge(D: _Data, best, estimate_focal, opts: SolveOptions):
    """``best`` of a capped first pass refined to convergence when it stopped at its cap: (best, iterations)."""
    if best[6]:
        return best, 0
    return _refine_starts(D, [(best[1], best[2], best[3], best[4])], estimate_focal, opts)


def solve_pose(lines_2d, lines_3d, K: Intrinsics, *, initial=None, robust: bool = True,
               estimate_focal: bool = False, method: str = "auto", threshold_px: float | None = None,
               points_2d=None, points_3d=None, options: SolveOptions | None = None) -> PoseResult:
    """Camera pose (and optionally focal length) from 2D↔3D line pairs (and optional point pairs).

    Parameters
    ----------
    lines_2d : (N, 2, 2) image segment endpoints, pixels (top-left origin, y down, pixel centres at +0.5).
    lines_3d : (N, 2, 3) world segment endpoints, metres. Endpoints need not correspond to the 2D ones.
    K : intrinsics; its focal length is the start when ``estimate_focal``.
    initial : optional (R (3, 3), t (3,)) world→camera start; required by ``method="seed"``.
    robust : search for wrong pairs (RANSAC) when not every pair fits.
    estimate_focal : refine fx = fy (aspect kept) too; needs ≥ 6 pairs.
    method : ``"auto"`` (default) or ``"seed"`` (the seed paper's Gauss–Newton, for reproduction).
    threshold_px : inlier threshold on a pair's RMS endpoint-to-line distance (default 4 px).
    points_2d, points_3d : optional (M, 2) / (M, 3) point pairs.

    Raises
    ------
    InvalidInputError, TooFewPairsError, DegenerateConfigurationError, CheiralityError (all SolverError).
    """
    opts = options or _DEFAULTS
    if method not in METHODS:
        raise InvalidInputError(f"method must be one of {METHODS}, got {method!r}")
    try:
        thr = opts.threshold_px if threshold_px is None else float(threshold_px)
    except (TypeError, ValueError):
        raise InvalidInputError(f"threshold_px must be a number, got {threshold_px!r}") from None
    if not math.isfinite(thr) or thr <= 0:
        raise InvalidInputError(f"threshold_px must be positive, got {threshold_px}")
    checked = check_inputs(lines_2d, lines_3d, K, points_2d, points_3d)
    l2, l3, p2, p3 = checked[:4]
    if initial is not None:
        try:
            R0 = np.asarray(initial[0], dtype=float).reshape(3, 3)
            t0 = np.asarray(initial[1], dtype=float).reshape(3)
        except (TypeError, ValueError, IndexError):
            raise InvalidInputError("initial must be a pair (R (3, 3), t (3,))") from None
        if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(t0))):
            raise InvalidInputError("initial pose has NaN or infinite values")
        if abs(np.linalg.det(R0) - 1.0) > 1e-3 or np.max(np.abs(R0 @ R0.T - np.eye(3))) > 1e-3:
            raise InvalidInputError("initial rotation is not a rotation matrix")
        initial = (R0, t0)
    if method == "seed":
        from .seed import solve_seed
        return solve_seed(l2, l3, K, initial, opts)
    check_counts(len(l2), len(p2), estimate_focal)
    D = _Data(checked, K)
    check_degenerate(l3, p3, l2, D.lines_px, dirs=D.dirs, gram=D.dir_gram, gram_eig=D.dir_eig, scale=D.radius)
    rng = _LazyRng(opts.seed)

    if initial is not None:
        # a start close to the answer (e.g. the previous solve while the user edits lines): refine it first; if
        # every pair then fits, no global start is needed
        best, iters0 = _refine_starts(D, [(initial[0], initial[1], K, "initial")], estimate_focal, opts,
                                      max_iterations=8)
        if best is not None and _fits_all(D, best, thr):
            best, it2 = _converge(D, best, estimate_focal, opts)
            _, R, t, Kf, lab, rr, _ = best
            iters0 += it2
            return _result(D, R, t, Kf, rr, np.ones(D.n, dtype=bool), np.ones(D.m, dtype=bool), iters0,
                           "initial+lm", estimate_focal)
    else:
        iters0 = 0
    starts = _linear_starts(D, K, estimate_focal)
    if initial is not None:
        starts.append((initial[0], initial[1], K, "initial"))
    if not starts or D.n < 6 or (D.dir_spread < 1e-3 and D.planarity > 0.15 and not estimate_focal):
        # 3–5 lines, no linear start, or directions in one plane (the DLT is then poorly conditioned)
        starts += _p3l_starts(D, K, rng)
    # with robust=True a start spoiled by wrong pairs must not cost a full LM: cap the first pass
    best, iters = _refine_starts(D, starts, estimate_focal, opts, max_iterations=5 if robust else None)
    iters += iters0
    label = "" if best is None else best[4]
    fits = best is not None and _fits_all(D, best, thr)
    if fits:
        best, it2 = _converge(D, best, estimate_focal, opts)
        iters += it2
    if not fits and not estimate_focal and D.n >= 3 and label != "p3l" and not (robust and D.n >= 6):
        # the linear start landed in a poor minimum: try the minimal solver too (no-robust path)
        more, it2 = _refine_starts(D, _p3l_starts(D, K, rng), estimate_focal, opts)
        iters += it2
        if more is not None and (best is None or more[0] < best[0]):
            best, label = more, "p3l"
        fits = _fits_all(D, best, thr) if best is not None else False

    line_in = np.ones(D.n, dtype=bool)
    point_in = np.ones(D.m, dtype=bool)
    if robust and not fits:
        found = _robust.ransac(D, K, thr, estimate_focal, opts, rng, prior=best)
        if found is None and best is not None:
            # no sample found a consensus: drop the worst-fitting pairs one by one instead
            found = _robust.trim(D, best[1], best[2], best[3], thr, estimate_focal, opts)
        if found is not None:
            cost, R, t, Kr, line_in, point_in, it_r, rr, src = found
            how = "trimmed" if src == "trimmed" else "ransac-" + (label if src == "start" else src)
            best, label = (cost, R, t, Kr, how, rr, True), None
            iters += it_r
    if best is None:
        check_degenerate(l3, p3, l2, D.lines_px)  # a degenerate configuration explains the failure best
        raise CheiralityError(f"no pose puts the {D.n} world lines in front of the camera "
                              "(check the pairs and the focal length)")
    _, R, t, Kf, lab, rr, _ = best
    return _result(D, R, t, Kf, rr, line_in, point_in, iters, (label or lab) + "+lm", estimate_focal)


def _fits_all(D: _Data, best, thr) -> bool:
    d, pe = D.errors(*best[1:4])
    return bool(np.einsum("ij,ij->i", d, d).max(initial=0.0) <= 2.0 * thr * thr) and bool(pe.max(initial=0.0) <= thr)


def _result(D: _Data, R, t, K, rr, line_in, point_in, iters, label, estimate_focal) -> PoseResult:
    """The PoseResult of the pose (R, t, K) refined as ``rr`` (a RefineResult, for H / H⁻¹)."""
    d, pe = D.errors(R, t, K)
    e = np.einsum("ij,ij->i", d, d)                   # per pair, the sum of its two squared distances
    res = np.sqrt(0.5 * e)
    n_in = int(np.count_nonzero(line_in))
    ssr_lines = float(e[line_in].sum()) if n_in < D.n else float(e.sum())
    ssr = ssr_lines
    m = 2 * n_in                                       # distances in the RMS
    m_res = 2 * n_in                                   # residuals in the fit
    if D.m:
        pin = pe[point_in]
        ssr += float(pin @ pin)
        m += len(pin)
        m_res += 2 * len(pin)
    rms = (ssr / m) ** 0.5 if m else 0.0
    std = pose_std(R, rr.H, ssr, m_res, estimate_focal, rr.H_inv)
    if not math.isfinite(float(std["position_m"].sum())) and m_res > (7 if estimate_focal else 6):
        check_degenerate(D.l3, D.p3, D.l2, D.lines_px)
        raise DegenerateConfigurationError(
            "degenerate configuration: the pairs do not fix every degree of freedom of the pose "
            "(e.g. all lines in a plane through the camera, or too few independent directions)")
    R, t = np.ascontiguousarray(R), np.ascontiguousarray(t)
    return PoseResult(rotation=R, translation=t, camera_center=-(R.T @ t), intrinsics=K,
                      residuals_px=res, inliers=line_in, rms_px=rms, iterations=int(iters), std=std,
                      opk=opk_from_rotation(R.T), method=label, point_residuals_px=pe,
                      point_inliers=point_in)
