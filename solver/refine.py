"""Levenberg–Marquardt refinement on SO(3) × R³ (× f) with an analytic Jacobian, and the pose covariance.

Cost: the sum of squared pixel distances of the projected 3D segment endpoints to their image lines, plus the
squared reprojection errors of the point pairs. Parameters: a left rotation increment ω (R ← exp([ω]×) R), the
translation t, and optionally the focal length f (fx = f, fy = f · fy/fx of the start).
Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import so3_exp
from .types import Intrinsics


@dataclass(frozen=True)
class RefineResult:
    R: np.ndarray          #: (3, 3)
    t: np.ndarray          #: (3,)
    K: Intrinsics
    iterations: int
    cost: float            #: ½ Σ r²
    n_residuals: int
    H: np.ndarray | None = None  #: JᵀJ of the last linearisation (at or next to the result), (p, p)


class Problem:
    """The stacked residuals of one pose problem, all rows of one form.

    Row k has a world point X_k and coefficients (a_k, b_k, c_k): with x_c = R X_k + t and (x, y) = x_c[:2] / z,
    ``r_k = f · (a_k x + κ b_k y) + c_k`` where f = fx and κ = fy / fx. A line pair gives two rows (its endpoints,
    with the unit image line (a, b, c): c_k = a cx + b cy + c), a point pair two rows (u: a = 1, b = 0,
    c = cx − u; v: a = 0, b = 1, c = cy − v). The arrays are stored transposed (3, m) for speed.
    """

    def __init__(self, lines_px: np.ndarray, lines_3d: np.ndarray, points_2d: np.ndarray | None = None,
                 points_3d: np.ndarray | None = None, K: Intrinsics | None = None) -> None:
        n = len(lines_px)
        self.n_lines = n
        self.n_points = 0 if points_3d is None else len(points_3d)
        self.X = lines_3d.reshape(-1, 3)
        self.a = np.repeat(lines_px[:, 0], 2)
        self.b = np.repeat(lines_px[:, 1], 2)
        self.c = np.repeat(lines_px[:, 2], 2)
        if self.n_points:
            self.Xp = np.asarray(points_3d, float)
            self.uvp = np.asarray(points_2d, float)
        self.m = 2 * n + 2 * self.n_points
        self._K = None
        if K is not None:
            self._prepare(K)

    def _prepare(self, K: Intrinsics) -> None:
        """Fold the principal point into c and build the transposed arrays (once per principal point)."""
        key = (K.cx, K.cy, K.fy / K.fx)
        if self._K == key:
            return
        cx, cy, kappa = key
        rows_X = [self.X]
        a, b, c = [self.a], [self.b], [self.a * cx + self.b * cy + self.c]
        if self.n_points:
            mp = self.n_points
            rows_X.append(np.repeat(self.Xp, 2, axis=0))
            one, zero = np.ones(mp), np.zeros(mp)
            a.append(np.stack([one, zero], 1).ravel())
            b.append(np.stack([zero, one], 1).ravel())
            c.append(np.stack([cx - self.uvp[:, 0], cy - self.uvp[:, 1]], 1).ravel())
        self.XT = np.ascontiguousarray(np.concatenate(rows_X).T)
        self.ra = np.concatenate(a)
        self.rb = np.concatenate(b) * kappa
        self.rc = np.concatenate(c)
        self._K = key

    def residuals(self, R, t, K) -> np.ndarray:
        self._prepare(K)
        Xc = R @ self.XT
        iz = 1.0 / (Xc[2] + t[2])
        return K.fx * (self.ra * (Xc[0] + t[0]) + self.rb * (Xc[1] + t[1])) * iz + self.rc

    def linearize(self, R, t, K, estimate_focal: bool):
        """Residuals (m,) and the TRANSPOSED Jacobian (6 or 7, m) w.r.t. (ω, t[, f])."""
        self._prepare(K)
        q = R @ self.XT
        iz = 1.0 / (q[2] + t[2])
        xn = (q[0] + t[0]) * iz
        yn = (q[1] + t[1]) * iz
        s = self.ra * xn + self.rb * yn
        f = K.fx
        r = f * s + self.rc
        JT = np.empty((7 if estimate_focal else 6, len(r)))
        g0 = f * self.ra * iz
        g1 = f * self.rb * iz
        g2 = -f * s * iz
        JT[0] = q[1] * g2 - q[2] * g1      # (q × g)
        JT[1] = q[2] * g0 - q[0] * g2
        JT[2] = q[0] * g1 - q[1] * g0
        JT[3] = g0
        JT[4] = g1
        JT[5] = g2
        if estimate_focal:
            JT[6] = s
        return r, JT


def _apply(R, t, K, delta, estimate_focal):
    R2 = so3_exp(delta[:3]) @ R
    t2 = t + delta[3:6]
    K2 = K.with_focal(K.fx + delta[6]) if estimate_focal else K
    return R2, t2, K2


def refine(prob: Problem, R: np.ndarray, t: np.ndarray, K: Intrinsics, *, estimate_focal: bool = False,
           max_iterations: int = 50, tol: float = 1e-5) -> RefineResult:
    """Levenberg–Marquardt from (R, t, K); returns the refined pose (never worse than the start)."""
    lam = 1e-6
    r, JT = prob.linearize(R, t, K, estimate_focal)
    cost = 0.5 * float(r @ r)
    it = 0
    p = JT.shape[0]
    idx = np.arange(p)
    for it in range(1, max_iterations + 1):
        H = JT @ JT.T
        grad = JT @ r
        diag = np.maximum(H[idx, idx], 1e-12)
        improved = False
        for _ in range(12):
            gauss_newton = lam <= 1e-6  # negligible damping: solve H δ = −g as it is
            if gauss_newton:
                A = H
            else:
                A = H.copy()
                A[idx, idx] += lam * diag
            try:
                delta = np.linalg.solve(A, -grad)
            except np.linalg.LinAlgError:
                lam = max(lam, 1e-6) * 10.0
                continue
            # the model's decrease: −gᵀδ − ½ δᵀHδ, which is −½ gᵀδ for the undamped step
            gd = float(grad @ delta)
            pred = -0.5 * gd if gauss_newton else -gd - 0.5 * float(delta @ (H @ delta))
            if 0.0 <= pred <= tol * cost and lam < 1e-3:
                # converged: the remaining decrease is negligible; take the (tiny) step and stop
                R, t, K = _apply(R, t, K, delta, estimate_focal)
                return RefineResult(R, t, K, it, max(cost - pred, 0.0), prob.m, H)
            R2, t2, K2 = _apply(R, t, K, delta, estimate_focal)
            if K2.fx <= 0:
                lam *= 10.0
                continue
            # an undamped step is usually accepted: linearise at the trial point at once (its residuals are
            # part of that), so that an accepted step costs one evaluation instead of two
            if gauss_newton:
                r2, JT2 = prob.linearize(R2, t2, K2, estimate_focal)
            else:
                r2, JT2 = prob.residuals(R2, t2, K2), None
            c2 = 0.5 * float(r2 @ r2)
            if np.isfinite(c2) and c2 <= cost:
                improved = True
                break
            lam = max(lam, 1e-6) * 10.0
        if not improved:
            break
        rel = (cost - c2) / max(cost, 1e-300)
        R, t, K, cost = R2, t2, K2, c2
        lam = max(lam * 0.1, 1e-12)
        if rel < tol * 1e-3 or float(np.abs(delta).max()) < 1e-14 or cost < 1e-24:
            break
        r, JT = (r2, JT2) if JT2 is not None else prob.linearize(R, t, K, estimate_focal)
    return RefineResult(R, t, K, it, cost, prob.m, H)


def pose_std(R: np.ndarray, t: np.ndarray, H: np.ndarray, ssr: float, m: int, estimate_focal: bool) -> dict:
    """1-σ of the centre (m), of ω, φ, κ (deg) and of f (px) from H⁻¹ · SSR / (m − p).

    H (p, p) = JᵀJ at the solution, ssr = Σ r², m residuals.
    """
    p = H.shape[0]
    dof = m - p
    nan3 = np.full(3, np.nan)
    if dof <= 0:
        return {"position_m": nan3, "angles_deg": nan3, "focal_px": np.nan if estimate_focal else None}
    s2 = ssr / dof
    try:
        cov = s2 * np.linalg.inv(H)
        if not np.isfinite(cov).all() or (cov.diagonal() < 0).any():
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        return {"position_m": nan3, "angles_deg": nan3, "focal_px": np.nan if estimate_focal else None}
    # propagate to (C, ω, φ, κ) for left increments R ← exp([δ]×) R, t ← t + δt:
    # C = −Rᵀt gives dC/dδ = −Rᵀ[t]×, dC/dt = −Rᵀ; R_cw = Rᵀ gives dR_cw = −R_cw [δ]×, and the angles
    # ω = atan2(R21, R22), φ = −asin(R20), κ = atan2(R10, R00) of R_cw are differentiated analytically
    # (dR_cw/dδ_k)[i, j] = −(e_j × R_cw[i])_k, so each needed entry's gradient over k is one cross product
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = R.T.tolist()       # R_cw rows
    t0, t1, t2 = (float(v) for v in t)
    d21 = (-a22, 0.0, a20)          # −(e1 × R_cw[2])
    d22 = (a21, -a20, 0.0)          # −(e2 × R_cw[2])
    d20 = (0.0, a22, -a21)          # −(e0 × R_cw[2])
    d10 = (0.0, a12, -a11)          # −(e0 × R_cw[1])
    d00 = (0.0, a02, -a01)          # −(e0 × R_cw[0])
    wo = a21 * a21 + a22 * a22 + 1e-300
    wk = a00 * a00 + a10 * a10 + 1e-300
    cphi = max(wo ** 0.5, 1e-12)
    D = np.array([
        # dC/dδ = −Rᵀ[t]× (row i: t × R_cw[i]), dC/dt = −Rᵀ
        [t1 * a02 - t2 * a01, t2 * a00 - t0 * a02, t0 * a01 - t1 * a00, -a00, -a01, -a02],
        [t1 * a12 - t2 * a11, t2 * a10 - t0 * a12, t0 * a11 - t1 * a10, -a10, -a11, -a12],
        [t1 * a22 - t2 * a21, t2 * a20 - t0 * a22, t0 * a21 - t1 * a20, -a20, -a21, -a22],
        [(a22 * d21[k] - a21 * d22[k]) / wo for k in range(3)] + [0.0, 0.0, 0.0],
        [-d20[k] / cphi for k in range(3)] + [0.0, 0.0, 0.0],
        [(a00 * d10[k] - a10 * d00[k]) / wk for k in range(3)] + [0.0, 0.0, 0.0],
    ])
    sd = np.sqrt(np.maximum(((D @ cov[:6, :6]) * D).sum(axis=1), 0.0))  # diag(D Σ Dᵀ)
    return {"position_m": sd[:3], "angles_deg": np.degrees(sd[3:]),
            "focal_px": float(np.sqrt(max(cov[6, 6], 0.0))) if estimate_focal else None}
