"""RANSAC over vectorised minimal samples, MSAC scoring of all hypotheses at once, refinement on inliers.

Only reached when the all-pairs solution does not fit every pair (the fast path in :mod:`solver.solve` costs no
sampling). Samples are P3L triples for known intrinsics. When the focal length is estimated: P3L triples at a few
focal lengths around the start, plus a fixed budget of 6-pair DLTs (4-pair homographies on coplanar scenes), and
every candidate is refined with the focal length free. A pair is an inlier when the RMS distance of its projected
endpoints to its image line is ≤ the threshold and both endpoints are in front of the camera.
"""

from __future__ import annotations

import numpy as np

from .geometry import depths, plane_normals, project_points
from .minimal import p3l
from .refine import refine
from .types import Intrinsics


def score_hypotheses(R: np.ndarray, t: np.ndarray, K: Intrinsics, lines_px: np.ndarray, lines_3d: np.ndarray,
                     thr: float, f: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """MSAC scores (H,) (lower is better) and inlier masks (H, N) of hypotheses R (H, 3, 3), t (H, 3).

    ``f`` (H,) overrides fx per hypothesis (fy scaled by the same factor).
    """
    XT = lines_3d.reshape(-1, 3).T
    Xc = np.matmul(R, XT) + t[:, :, None]                          # (H, 3, 2N)
    z = Xc[:, 2]
    zs = np.where(np.abs(z) < 1e-12, 1e-12, z)
    fx = K.fx if f is None else f[:, None]
    fy = K.fy if f is None else f[:, None] * (K.fy / K.fx)
    u = fx * Xc[:, 0] / zs + K.cx
    v = fy * Xc[:, 1] / zs + K.cy
    a = np.repeat(lines_px[:, 0], 2)
    b = np.repeat(lines_px[:, 1], 2)
    c = np.repeat(lines_px[:, 2], 2)
    d = (u * a + v * b + c).reshape(len(R), -1, 2)
    rms2 = 0.5 * (d[..., 0] ** 2 + d[..., 1] ** 2)
    front = (z.reshape(len(R), -1, 2) > 0).all(axis=2)
    rms2 = np.where(front, rms2, np.inf)
    inl = rms2 <= thr * thr
    cap = thr * thr if np.isfinite(thr) else 1e12
    score = np.minimum(rms2, cap).sum(axis=1)
    return score, inl


def _point_inliers(R, t, K, p2, p3, thr):
    if not len(p3):
        return np.zeros(0, dtype=bool)
    return (np.linalg.norm(project_points(R, t, K, p3) - p2, axis=1) <= thr) & (depths(R, t, p3) > 0)


def _samples(rng, n, k, B):
    return np.argsort(rng.random((B, n)), axis=1)[:, :k]


def _hyp_p3l(D, K, rng, B):
    S = _samples(rng, D.n, 3, B)
    # the interpretation-plane normals depend on the focal length: D's are those of D.K
    normals = D.normals if K == D.K else plane_normals(D.lines_px, K)
    R, t, _ = p3l(normals[S], D.dirs[S], D.l3[S, 0], rng)
    return R, t, None


def _hyp_dlt6(D, K, rng, B):
    """Batched 6-pair DLT with unknown focal factor: (R, t, f) per sample."""
    S = _samples(rng, D.n, 6, B)
    X = D.l3[S].reshape(B, 12, 3)
    mu = X.mean(axis=1, keepdims=True)
    s = np.sqrt(np.mean(np.sum((X - mu) ** 2, axis=2), axis=1))[:, None, None]
    Xh = np.concatenate([(X - mu) / s, np.ones((B, 12, 1))], axis=2)
    N = np.repeat(D.normals[S], 2, axis=1)                         # (B, 12, 3)
    A = (N[:, :, :, None] * Xh[:, :, None, :]).reshape(B, 12, 12)
    _, _, Vt = np.linalg.svd(A)
    P = Vt[:, -1].reshape(B, 3, 4)
    M = P[:, :, :3] / s
    tau = P[:, :, 3] - np.einsum("bij,bj->bi", M, mu[:, 0])
    nr = np.linalg.norm(M, axis=2)
    g = 0.5 * (nr[:, 0] + nr[:, 1]) / np.maximum(nr[:, 2], 1e-300)
    scale = np.stack([1 / g, 1 / g, np.ones(B)], axis=1)
    M = M * scale[:, :, None]
    tau = tau * scale
    sgn = np.sign(np.linalg.det(M))
    M, tau = M * sgn[:, None, None], tau * sgn[:, None]
    U, sv, Vt2 = np.linalg.svd(M)
    dfix = np.sign(np.linalg.det(U @ Vt2))
    U[:, :, 2] *= dfix[:, None]
    R = U @ Vt2
    with np.errstate(invalid="ignore", divide="ignore"):  # degenerate samples: dropped below
        t = tau / sv.mean(axis=1)[:, None]
    ok = np.isfinite(g) & (g > 0) & np.all(np.isfinite(R), axis=(1, 2))
    return R[ok], t[ok], K.fx * g[ok]


def _hyp_planar4(D, K, rng, B):
    from .constraints import stack_constraints
    from .init_planar import planar_poses
    S = _samples(rng, D.n, 4, B)
    Rs, ts, fs = [], [], []
    for smp in S:
        n_rows, X_rows = stack_constraints(D.normals[smp], D.l3[smp])
        for R, t, g in planar_poses(n_rows, X_rows, True):
            Rs.append(R)
            ts.append(t)
            fs.append(K.fx * g)
    if not Rs:
        return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0)
    return np.array(Rs), np.array(ts), np.array(fs)


#: starting-focal factors at which P3L is also sampled when the focal length is estimated (see :func:`ransac`)
FOCAL_SWEEP = (1.0, 0.8, 1.25, 0.64, 1.56)
#: at most this many focal-free minimal samples (6-pair DLT / 4-pair homography) when the focal length is estimated
FOCAL_FREE_SAMPLES = 128
#: at most this many of the best hypotheses are refined on their inliers (local optimisation)
LO_CANDIDATES = 8


def ransac(D, K: Intrinsics, thr: float, estimate_focal: bool, opts, rng, prior=None):
    """(cost, R, t, K, line_inliers (N,), point_inliers (M,), iterations, RefineResult, source) or None;
    source names the hypothesis that won ("p3l", "dlt6", "planar4", or "start" for the all-pairs fit).

    With ``estimate_focal`` the focal-free minimal samples (6-pair DLT, or 4-pair homography on a plane) need
    many pairs and fail on families of parallel lines; P3L is sampled too, at a few focal lengths around the
    start (``FOCAL_SWEEP``), and every candidate is refined with the focal length free.
    """
    cands: list = []   # (score, R, t, K, inliers, source) of the best hypotheses seen
    if prior is not None:
        R0, t0, K0 = prior[1:4]
        sc, inl = score_hypotheses(R0[None], t0[None], K0, D.lines_px, D.l3, thr)
        cands.append((float(sc[0]), R0, t0, K0, inl[0], "start"))
    if estimate_focal:
        k, gen = (4, _hyp_planar4) if D.planarity < 1e-6 else (6, _hyp_dlt6)
        w = 0.0   # the best inlier ratio seen so far: the estimate that sets how many samples are needed
        if D.n >= 4:
            for factor in FOCAL_SWEEP:
                found, w = _sample(D, K.with_focal(K.fx * factor), thr, 3, _hyp_p3l, opts, rng,
                                   opts.ransac_max_samples // len(FOCAL_SWEEP), w, "p3l")
                cands += found
        if D.n >= k + 1:   # a fixed budget: on parallel families these samples are degenerate, and slow
            found, w = _sample(D, K, thr, k, gen, opts, rng, min(opts.ransac_max_samples, FOCAL_FREE_SAMPLES), w,
                               "planar4" if k == 4 else "dlt6")
            cands += found
    elif D.n >= 4:
        found, _ = _sample(D, K, thr, 3, _hyp_p3l, opts, rng, opts.ransac_max_samples, 0.0, "p3l")
        cands = _distinct_best(cands + found)
    cands.sort(key=lambda c: c[0])   # with the focal length free: the best few of every sampler, best first
    if not cands:
        return None
    # local optimisation of the few best distinct hypotheses; the best MSAC score after refinement wins
    min_pairs = 6 if estimate_focal else 4
    best, total_it = None, 0
    for _, R, t, Kb, inl, src in cands[:LO_CANDIDATES]:
        if best is not None and inl.sum() < best[2].sum() and not estimate_focal:
            continue  # fewer inliers than the refined best: refining it cannot win (at a known focal length)
        out = _refine_on_inliers(D, R, t, Kb, inl, thr, estimate_focal, opts, min_pairs)
        if out is None:
            continue
        total_it += out[-1]
        if best is None or out[0] < best[0]:
            best, best_src = out, src
    if best is None:
        return None
    score, res, inl, pin, _ = best
    return res.cost, res.R, res.t, res.K, inl, pin, total_it, res, best_src


def trim(D, R, t, K: Intrinsics, thr: float, estimate_focal: bool, opts):
    """Backward elimination when sampling found no consensus: refit on all pairs, drop the worst-fitting one,
    refit, … until the rest fit within ``thr``; then the inliers are re-selected as in RANSAC's local
    optimisation. The same tuple as :func:`ransac`, or None when fewer pairs than a pose needs would remain."""
    min_pairs = 6 if estimate_focal else 4
    inl = np.ones(D.n, dtype=bool)
    pin = np.ones(D.m, dtype=bool)
    total_it = 0
    while True:
        if inl.sum() + pin.sum() < min_pairs:
            return None
        res = refine(D.problem(inl, pin), R, t, K, estimate_focal=estimate_focal,
                     max_iterations=opts.max_lm_iterations)
        total_it += res.iterations
        R, t, K = res.R, res.t, res.K
        d, pe = D.errors(R, t, K)
        rms2 = np.where(inl, 0.5 * np.einsum("ij,ij->i", d, d), -1.0)
        pe2 = np.where(pin, pe * pe, -1.0)
        worst_line, worst_point = float(rms2.max(initial=-1.0)), float(pe2.max(initial=-1.0))
        if max(worst_line, worst_point) <= thr * thr:
            break
        if worst_line >= worst_point:
            inl[int(np.argmax(rms2))] = False
        else:
            pin[int(np.argmax(pe2))] = False
    out = _refine_on_inliers(D, R, t, K, inl, thr, estimate_focal, opts, min_pairs)
    if out is None:
        return None
    score, res, inl, pin, it = out
    return res.cost, res.R, res.t, res.K, inl, pin, total_it + it, res, "trimmed"


def _sample(D, K: Intrinsics, thr: float, k: int, gen, opts, rng, max_samples: int, w: float, src: str
            ) -> tuple[list, float]:
    """Adaptive RANSAC with the minimal solver ``gen`` (samples of k pairs) at intrinsics K.

    Returns its ``_TOP`` best distinct hypotheses (score, R, t, K, inliers, src) and the best inlier ratio seen
    (including ``w``, that of earlier samplers of the same data): sampling stops when that ratio makes more
    samples pointless, or at ``max_samples``.
    """
    cands: list = []
    drawn = 0
    needed = max_samples
    log_fail = np.log(1.0 - opts.ransac_confidence)
    while drawn < min(needed, max_samples):
        B = opts.ransac_batch
        R, t, f = gen(D, K, rng, B)
        drawn += B
        if len(R) == 0:
            continue
        sc, inl = score_hypotheses(R, t, K, D.lines_px, D.l3, thr, f)
        for i in np.argsort(sc)[:_TOP]:
            cands.append((float(sc[i]), R[i], t[i], K if f is None else K.with_focal(float(f[i])), inl[i], src))
        cands = _distinct_best(cands)
        w = max(w, float(cands[0][4].mean()))
        if w >= 1.0:
            break
        if w > 0:
            p = w ** k
            needed = int(np.ceil(log_fail / np.log(1.0 - p))) if p < 1 else 0
    return cands, w


_TOP = 3


def _distinct_best(cands):
    """The ``_TOP`` best-scoring candidates with distinct inlier sets."""
    cands = sorted(cands, key=lambda c: c[0])
    out, seen = [], set()
    for c in cands:
        key = c[4].tobytes()
        if key in seen:
            continue
        seen.add(key)
        out.append(c)
        if len(out) == _TOP:
            break
    return out


def _refine_on_inliers(D, R, t, Kb, inl, thr, estimate_focal, opts, min_pairs):
    """LM on the inliers, re-selecting them until stable: (MSAC score, RefineResult, inl, pin, iterations).

    When the focal length is estimated, the pose is first refined at the hypothesis' focal length, selecting
    inliers with a 3× wider threshold (at a focal length 10 % off the right pairs miss by more than ``thr``),
    until enough pairs agree to free the focal length; then the selection uses ``thr``.
    """
    total_it = 0
    free = not estimate_focal   # whether this stage refines what was asked for (the focal length too)
    pin = _point_inliers(R, t, Kb, D.p2, D.p3, thr if free else 3.0 * thr)
    res = None
    for _ in range(8):
        n_in = int(inl.sum() + pin.sum())
        if n_in < 4 or (free and n_in < min_pairs):
            return None
        if not free and n_in >= min_pairs:
            free = True
        res = refine(D.problem(inl, pin), R, t, Kb, estimate_focal=estimate_focal and free,
                     max_iterations=opts.max_lm_iterations)
        total_it += res.iterations
        R, t, Kb = res.R, res.t, res.K
        th = thr if free else 3.0 * thr
        sc, new_inl = score_hypotheses(R[None], t[None], Kb, D.lines_px, D.l3, th)
        new_pin = _point_inliers(R, t, Kb, D.p2, D.p3, th)
        if np.array_equal(new_inl[0], inl) and np.array_equal(new_pin, pin) and free:
            break
        if not free and np.array_equal(new_inl[0], inl) and np.array_equal(new_pin, pin):
            return None    # the wider selection is stable and still too small to fix the focal length
        inl, pin = new_inl[0], new_pin
    if not free or inl.sum() + pin.sum() < min_pairs:
        return None
    return float(sc[0]), res, inl, pin, total_it   # free: scored with thr
