"""Levenberg–Marquardt refinement on SO(3) × R³ (× f) with an analytic Jacobian, and the pose covariance.

Cost: the sum of squared pixel distances of the projected 3D segment endpoints to their image lines, plus the
squared reprojection errors of the point pairs. Parameters: an increment of the camera frame
x_c ← exp([ω]×) x_c + δt (R ← exp([ω]×) R, t ← exp([ω]×) t + δt: ω turns the camera about its own centre), and
optionally the focal length f (fx = f, fy = f · fy/fx of the start).
Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

import math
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
    #: the inverse of H when it is known from an undamped solve (else None), (p, p); H and H_inv belong to the
    #: last linearisation at which a step was solved: the result or the iterate before it
    H_inv: np.ndarray | None = None
    r: np.ndarray | None = None  #: the residuals (m,) at (R, t, K) when they were evaluated there (else None)


class Problem:
    """The stacked residuals of one pose problem, all rows of one form.

    Row k has a world point X_k and coefficients (a_k, b_k, c_k): with x_c = R X_k + t and (x, y) = x_c[:2] / z,
    ``r_k = f · (a_k x + κ b_k y) + c_k`` where f = fx and κ = fy / fx. A line pair gives two rows (its endpoints,
    with the unit image line (a, b, c): c_k = a cx + b cy + c), a point pair two rows (u: a = 1, b = 0,
    c = cx − u; v: a = 0, b = 1, c = cy − v). Stored transposed for speed: the homogeneous world points XhT
    (4, m) and the rows (a, κ b, c + principal point terms) as ra, rb, rc (m,).
    """

    def __init__(self, lines_px: np.ndarray, lines_3d: np.ndarray, points_2d: np.ndarray | None = None,
                 points_3d: np.ndarray | None = None, K: Intrinsics | None = None) -> None:
        n = len(lines_px)
        self.n_lines = n
        self.n_points = 0 if points_3d is None else len(points_3d)
        self.X = lines_3d.reshape(-1, 3)
        self.lines_px = lines_px
        if self.n_points:
            self.Xp = np.asarray(points_3d, float)
            self.uvp = np.asarray(points_2d, float)
        self.m = 2 * n + 2 * self.n_points
        self._K = None
        self._f = self._fkey = None
        if K is not None:
            self._prepare(K)

    def _prepare(self, K: Intrinsics) -> None:
        """Fold the principal point into c and build the transposed arrays (once per principal point)."""
        key = (K.cx, K.cy, K.fy / K.fx)
        if self._K == key:
            return
        cx, cy, kappa = key
        m = self.m
        XhT = np.empty((4, m))             # homogeneous world points, transposed
        coef = np.empty((3, m))            # rows a, κ b, c
        n2 = 2 * self.n_lines
        XhT[:3, :n2] = self.X.T
        XhT[3] = 1.0
        L = np.repeat(self.lines_px, 2, axis=0)          # one row per endpoint: (a, b, c)
        coef[:, :n2] = L.T
        if kappa != 1.0:
            coef[1, :n2] *= kappa
        coef[2, :n2] = L @ np.array([cx, cy, 1.0])
        if self.n_points:
            XhT[:3, n2:] = np.repeat(self.Xp, 2, axis=0).T
            coef[0, n2:] = np.tile([1.0, 0.0], self.n_points)
            coef[1, n2:] = np.tile([0.0, kappa], self.n_points)
            coef[2, n2:] = np.stack([cx - self.uvp[:, 0], cy - self.uvp[:, 1]], 1).ravel()
        self.XhT, self.XT = XhT, XhT[:3]
        self.ra, self.rb, self.rc = coef
        self._K = key

    def _scaled(self, f: float) -> tuple[np.ndarray, np.ndarray]:
        """f · a and f · κ b (cached for the last f)."""
        if self._f != f or self._fkey != self._K:
            self._fra, self._frb, self._f, self._fkey = f * self.ra, f * self.rb, f, self._K
        return self._fra, self._frb

    def residuals(self, R, t, K) -> np.ndarray:
        self._prepare(K)
        fra, frb = self._scaled(K.fx)
        xc = R @ self.XT
        xc += t[:, None]
        return (fra * xc[0] + frb * xc[1]) / xc[2] + self.rc

    def linearize(self, R, t, K, estimate_focal: bool):
        """Residuals (m,) and the TRANSPOSED Jacobian (6 or 7, m) w.r.t. (ω, δt[, f]) at the pose (R, t)."""
        return self.linearize_P(np.column_stack((R, t)), K, estimate_focal)

    def linearize_P(self, P, K, estimate_focal: bool):
        """:meth:`linearize` at the pose P = [R | t] (3, 4).

        The increment rotates and shifts the camera frame: x_c ← exp([ω]×) x_c + δt (see :func:`apply_step`), so
        the rotation rows depend on the normalised image point only: J_ω = x_c × ∂r/∂x_c.
        """
        self._prepare(K)
        fra, frb = self._scaled(K.fx)
        xc = P @ self.XhT
        iz = 1.0 / xc[2]
        xn = xc[0] * iz
        yn = xc[1] * iz
        fs = fra * xn + frb * yn            # f · s, s = a x + κ b y
        JT = np.empty((7 if estimate_focal else 6, len(fs)))
        np.subtract(-frb, yn * fs, out=JT[0])   # x_c × (f a, f κ b, −f s) / z
        np.add(fra, xn * fs, out=JT[1])
        np.subtract(frb * xn, fra * yn, out=JT[2])
        np.multiply(fra, iz, out=JT[3])
        np.multiply(frb, iz, out=JT[4])
        np.multiply(fs, -iz, out=JT[5])
        if estimate_focal:
            np.multiply(fs, 1.0 / K.fx, out=JT[6])
        return fs + self.rc, JT


def apply_step(P, K, delta, estimate_focal):
    """The pose P = [R | t] (3, 4) (and focal length) after the increment δ = (ω, δt[, δf]):
    x_c ← exp([ω]×) x_c + δt, i.e. R ← exp([ω]×) R, t ← exp([ω]×) t + δt."""
    P2 = so3_exp(delta[:3]) @ P
    P2[:, 3] += delta[3:6]
    K2 = K.with_focal(K.fx + float(delta[6])) if estimate_focal else K
    return P2, K2


def refine(prob: Problem, R: np.ndarray, t: np.ndarray, K: Intrinsics, *, estimate_focal: bool = False,
           max_iterations: int = 50, tol: float = 1e-5) -> RefineResult:
    """Levenberg–Marquardt from (R, t, K); returns the refined pose (never worse than the start).

    Undamped (Gauss–Newton) steps are tried first and damping grows only when a step fails. It stops when the
    predicted decrease of the next step is ≤ ``tol`` × cost (trusted only after a step that went as predicted;
    after a poorly predicted one GN converges linearly and only a 100× smaller prediction counts), or after a
    small step predicted to 0.1 % (GN then converges at a rate ≤ 1e-3), or at ``max_iterations``.
    """
    lam = 1e-6
    P = np.column_stack((R, t))
    r, JT = prob.linearize_P(P, K, estimate_focal)
    cost = 0.5 * float(r @ r)
    it = 0
    H = H_inv = None
    model_ok = False       # the last accepted step decreased the cost as its quadratic model predicted (±10 %)
    p = JT.shape[0]
    rhs = np.empty((p, p + 1))            # [g | I]: an undamped solve also gives H⁻¹ (for the covariance)
    rhs[:, 1:] = np.eye(p)
    solve = np.linalg.solve
    for it in range(1, max_iterations + 1):
        grad = JT @ r
        if H_inv is not None and model_ok:
            # after an undamped step that went as its quadratic model predicted, H⁻¹ of the previous iterate
            # predicts this step well (H changes by O(|δ|)); when its decrease is negligible, take it and stop
            # without a new factorisation
            delta = -(H_inv @ grad)
            pred = -0.5 * float(grad @ delta)
            if 0.0 <= pred <= tol * cost:
                P, K = apply_step(P, K, delta, estimate_focal)
                return RefineResult(P[:, :3], P[:, 3], K, it, max(cost - pred, 0.0), prob.m, H, H_inv)
        H = JT @ JT.T
        diag = None
        improved = False
        for _ in range(12):
            gauss_newton = lam <= 1e-6  # negligible damping: solve H δ = −g as it is
            try:
                if gauss_newton:
                    rhs[:, 0] = grad
                    sol = solve(H, rhs)
                    delta, H_inv = -sol[:, 0], sol[:, 1:]
                else:
                    if diag is None:
                        diag = np.maximum(H.diagonal(), 1e-12)
                    delta, H_inv = -solve(H + np.diag(lam * diag), grad), None
            except np.linalg.LinAlgError:
                lam = max(lam, 1e-6) * 10.0
                H_inv = None
                continue
            # the model's decrease: −gᵀδ − ½ δᵀHδ, which is −½ gᵀδ for the undamped step
            gd = float(grad @ delta)
            pred = -0.5 * gd if gauss_newton else -gd - 0.5 * float(delta @ (H @ delta))
            if 0.0 <= pred <= tol * cost and lam < 1e-3 and (model_ok or it == 1 or pred <= 1e-2 * tol * cost):
                # converged: the remaining decrease is negligible; take the (tiny) step and stop. After a step
                # that gained much less than predicted, Gauss–Newton is converging only linearly and its
                # prediction understates what is left: then only a 100× smaller prediction counts
                P, K = apply_step(P, K, delta, estimate_focal)
                return RefineResult(P[:, :3], P[:, 3], K, it, max(cost - pred, 0.0), prob.m, H, H_inv)
            if estimate_focal and K.fx + float(delta[6]) <= 0.0:
                lam = max(lam, 1e-6) * 10.0
                continue
            P2, K2 = apply_step(P, K, delta, estimate_focal)
            # an undamped step is usually accepted: linearise at the trial point at once (its residuals are
            # part of that), so that an accepted step costs one evaluation instead of two; but a small undamped
            # step is probably the last one: evaluate only its residuals (see below)
            last = gauss_newton and pred <= 100.0 * tol * cost
            if gauss_newton and not last:
                r2, JT2 = prob.linearize_P(P2, K2, estimate_focal)
            else:
                r2, JT2 = prob.residuals(P2[:, :3], P2[:, 3], K2), None
            c2 = 0.5 * float(r2 @ r2)
            if c2 <= cost:  # False for NaN
                # how far the actual decrease missed the quadratic model's (undamped steps only)
                miss = abs((cost - c2) / pred - 1.0) if gauss_newton else np.inf
                model_ok = miss <= 0.1
                if last and miss <= 0.001:
                    # the quadratic model predicted this step to 0.1 %: Gauss–Newton then converges at a rate
                    # ≤ 1e-3, so the next step would gain ≤ 1e-6 of this one's (≤ 1e-4 tol · cost): done
                    return RefineResult(P2[:, :3], P2[:, 3], K2, it, c2, prob.m, H, H_inv, r2)
                improved = True
                break
            lam = max(lam, 1e-6) * 10.0
        if not improved:
            break
        rel = (cost - c2) / max(cost, 1e-300)
        P, K, cost, r = P2, K2, c2, r2
        lam = max(lam * 0.1, 1e-12)
        if rel < tol * 1e-3 or cost < 1e-24 or max(abs(v) for v in delta.tolist()) < 1e-14:
            break
        r, JT = (r2, JT2) if JT2 is not None else prob.linearize_P(P, K, estimate_focal)
    return RefineResult(P[:, :3], P[:, 3], K, it, cost, prob.m, H, H_inv, r)


def pose_std(R: np.ndarray, H: np.ndarray, ssr: float, m: int, estimate_focal: bool,
             H_inv: np.ndarray | None = None) -> dict:
    """1-σ of the centre (m), of ω, φ, κ (deg) and of f (px) from H⁻¹ · SSR / (m − p).

    R (3, 3) the world→camera rotation, H (p, p) = JᵀJ at the solution in the increments of :func:`apply_step`
    (H_inv its inverse, if known), ssr = Σ r², m residuals. (The centre's σ needs no t: those increments turn the
    camera about its centre.)
    """
    p = H.shape[0]
    dof = m - p
    if dof <= 0:
        return _undetermined(estimate_focal)
    if H_inv is None:
        try:
            H_inv = np.linalg.inv(H)
        except np.linalg.LinAlgError:
            return _undetermined(estimate_focal)
    s2 = ssr / dof
    # propagate to (C, ω, φ, κ) for the increments R ← exp([δ]×) R, t ← exp([δ]×) t + δt:
    # C = −Rᵀt gives dC/dδ = 0, dC/dδt = −Rᵀ; R_cw = Rᵀ gives dR_cw = −R_cw [δ]×, and the angles
    # ω = atan2(R21, R22), φ = −asin(R20), κ = atan2(R10, R00) of R_cw are differentiated analytically
    # (dR_cw/dδ_k)[i, j] = −(e_j × R_cw[i])_k, so each needed entry's gradient over k is one cross product
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = R.T.tolist()       # R_cw rows
    d21 = (-a22, 0.0, a20)          # −(e1 × R_cw[2])
    d22 = (a21, -a20, 0.0)          # −(e2 × R_cw[2])
    d20 = (0.0, a22, -a21)          # −(e0 × R_cw[2])
    d10 = (0.0, a12, -a11)          # −(e0 × R_cw[1])
    d00 = (0.0, a02, -a01)          # −(e0 × R_cw[0])
    wo = a21 * a21 + a22 * a22 + 1e-300
    wk = a00 * a00 + a10 * a10 + 1e-300
    cphi = max(wo ** 0.5, 1e-12)
    D = np.array([
        # dC/dδ = 0, dC/dδt = −Rᵀ
        [0.0, 0.0, 0.0, -a00, -a01, -a02],
        [0.0, 0.0, 0.0, -a10, -a11, -a12],
        [0.0, 0.0, 0.0, -a20, -a21, -a22],
        [(a22 * d21[k] - a21 * d22[k]) / wo for k in range(3)] + [0.0, 0.0, 0.0],
        [-d20[k] / cphi for k in range(3)] + [0.0, 0.0, 0.0],
        [(a00 * d10[k] - a10 * d00[k]) / wk for k in range(3)] + [0.0, 0.0, 0.0],
    ])
    var = (((D @ H_inv[:6, :6]) * D).sum(axis=1) * s2).tolist()     # diag(D Σ Dᵀ), Σ = s² H⁻¹
    vf = s2 * float(H_inv[6, 6]) if estimate_focal else 0.0
    if not (math.isfinite(sum(var) + vf) and min(var) >= 0.0 and vf >= 0.0):
        return _undetermined(estimate_focal)   # a singular H: the pairs do not fix every direction of the pose
    deg = 180.0 / math.pi
    return {"position_m": np.array([var[0] ** 0.5, var[1] ** 0.5, var[2] ** 0.5]),
            "angles_deg": np.array([deg * var[3] ** 0.5, deg * var[4] ** 0.5, deg * var[5] ** 0.5]),
            "focal_px": vf ** 0.5 if estimate_focal else None}


def _undetermined(estimate_focal: bool) -> dict:
    return {"position_m": np.full(3, np.nan), "angles_deg": np.full(3, np.nan),
            "focal_px": np.nan if estimate_focal else None}
