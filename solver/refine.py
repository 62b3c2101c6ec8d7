"""Levenberg–Marquardt refinement on SO(3) × R³ (× f) with an analytic Jacobian, and the pose covariance.

Cost: the sum of squared pixel distances of the projected 3D segment endpoints to their image lines, plus the
squared reprojection errors of the point pairs. Parameters: a left rotation increment ω (R ← exp([ω]×) R), the
translation t, and optionally the focal length f (fx = f, fy = f · fy/fx of the start).
Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import cross, opk_from_rotation, so3_exp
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
    """The stacked residuals of one pose problem (lines as endpoint rows, points as u/v rows)."""

    def __init__(self, lines_px: np.ndarray, lines_3d: np.ndarray, points_2d: np.ndarray | None = None,
                 points_3d: np.ndarray | None = None) -> None:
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

    def residuals(self, R, t, K) -> np.ndarray:
        Xc = self.X @ R.T + t
        iz = 1.0 / Xc[:, 2]
        u = K.fx * Xc[:, 0] * iz + K.cx
        v = K.fy * Xc[:, 1] * iz + K.cy
        r = self.a * u + self.b * v + self.c
        if self.n_points:
            Xp = self.Xp @ R.T + t
            izp = 1.0 / Xp[:, 2]
            rp = np.stack([K.fx * Xp[:, 0] * izp + K.cx - self.uvp[:, 0],
                           K.fy * Xp[:, 1] * izp + K.cy - self.uvp[:, 1]], axis=1).ravel()
            r = np.concatenate([r, rp])
        return r

    def linearize(self, R, t, K, estimate_focal: bool):
        """Residuals (m,) and Jacobian (m, 6 or 7) w.r.t. (ω, t[, f])."""
        q = self.X @ R.T
        Xc = q + t
        iz = 1.0 / Xc[:, 2]
        xn, yn = Xc[:, 0] * iz, Xc[:, 1] * iz
        u = K.fx * xn + K.cx
        v = K.fy * yn + K.cy
        r = self.a * u + self.b * v + self.c
        afx, bfy = self.a * K.fx, self.b * K.fy
        g = np.stack([afx * iz, bfy * iz, -(afx * xn + bfy * yn) * iz], axis=1)
        cols = [cross(q, g), g]
        if estimate_focal:
            cols.append((self.a * xn + self.b * yn * (K.fy / K.fx))[:, None])
        J = np.concatenate(cols, axis=1)
        if self.n_points:
            qp = self.Xp @ R.T
            Xp = qp + t
            izp = 1.0 / Xp[:, 2]
            xp, yp = Xp[:, 0] * izp, Xp[:, 1] * izp
            rp = np.stack([K.fx * xp + K.cx - self.uvp[:, 0], K.fy * yp + K.cy - self.uvp[:, 1]], axis=1).ravel()
            zero = np.zeros_like(izp)
            gu = np.stack([K.fx * izp, zero, -K.fx * xp * izp], axis=1)
            gv = np.stack([zero, K.fy * izp, -K.fy * yp * izp], axis=1)
            gp = np.stack([gu, gv], axis=1).reshape(-1, 3)
            qq = np.repeat(qp, 2, axis=0)
            colsp = [cross(qq, gp), gp]
            if estimate_focal:
                colsp.append(np.stack([xp, yp * (K.fy / K.fx)], axis=1).reshape(-1, 1))
            J = np.concatenate([J, np.concatenate(colsp, axis=1)], axis=0)
            r = np.concatenate([r, rp])
        return r, J


def _apply(R, t, K, delta, estimate_focal):
    R2 = so3_exp(delta[:3]) @ R
    t2 = t + delta[3:6]
    K2 = K.with_focal(K.fx + delta[6]) if estimate_focal else K
    return R2, t2, K2


def refine(prob: Problem, R: np.ndarray, t: np.ndarray, K: Intrinsics, *, estimate_focal: bool = False,
           max_iterations: int = 50, tol: float = 1e-10) -> RefineResult:
    """Levenberg–Marquardt from (R, t, K); returns the refined pose (never worse than the start)."""
    lam = 1e-6
    r, J = prob.linearize(R, t, K, estimate_focal)
    cost = 0.5 * float(r @ r)
    it = 0
    for it in range(1, max_iterations + 1):
        H = J.T @ J
        grad = J.T @ r
        diag = np.diag(H).copy()
        diag[diag < 1e-12] = 1e-12
        improved = False
        for _ in range(12):
            try:
                delta = np.linalg.solve(H + lam * np.diag(diag), -grad)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            R2, t2, K2 = _apply(R, t, K, delta, estimate_focal)
            if K2.fx <= 0:
                lam *= 10.0
                continue
            r2 = prob.residuals(R2, t2, K2)
            c2 = 0.5 * float(r2 @ r2)
            if np.isfinite(c2) and c2 <= cost:
                improved = True
                break
            lam *= 10.0
        if not improved:
            break
        rel = (cost - c2) / max(cost, 1e-300)
        R, t, K, cost = R2, t2, K2, c2
        lam = max(lam * 0.1, 1e-12)
        if rel < tol or float(np.max(np.abs(delta))) < 1e-12 or cost < 1e-24:
            break
        r, J = prob.linearize(R, t, K, estimate_focal)
    return RefineResult(R, t, K, it, cost, prob.m, J.T @ J)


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
        if not np.all(np.isfinite(cov)) or np.any(np.diag(cov) < 0):
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        return {"position_m": nan3, "angles_deg": nan3, "focal_px": np.nan if estimate_focal else None}
    # propagate to (C, ω, φ, κ): C = −Rᵀt gives dC/dω = −Rᵀ[t]×, dC/dt = −Rᵀ (left increments);
    # the angles by central differences of the rotation increment
    D = np.zeros((6, 6))
    tx = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    D[:3, :3] = -R.T @ tx
    D[:3, 3:] = -R.T
    eps = 1e-6
    for k in range(3):
        d = np.zeros(3)
        d[k] = eps
        da = opk_from_rotation((so3_exp(d) @ R).T) - opk_from_rotation((so3_exp(-d) @ R).T)
        da = (da + np.pi) % (2 * np.pi) - np.pi
        D[3:, k] = da / (2 * eps)
    cov6 = D @ cov[:6, :6] @ D.T
    sd = np.sqrt(np.maximum(np.diag(cov6), 0.0))
    return {"position_m": sd[:3], "angles_deg": np.degrees(sd[3:]),
            "focal_px": float(np.sqrt(max(cov[6, 6], 0.0))) if estimate_focal else None}
