"""Linear start for general (non-coplanar) scenes: the DLT of [R | t] from incidence constraints.

Each constraint row ``nᵀ [M | τ] X̃ = 0`` is linear in the 12 entries of P = [M | τ] ~ diag(g, g, 1) [R | t]
(g = 1 for known intrinsics, the normalised focal length otherwise). ≥ 6 line pairs (11 independent rows) are
needed. World points are centred and scaled first (Hartley normalisation).
"""

from __future__ import annotations

import numpy as np

from .geometry import polar_rotation


def dlt_pose(n_rows: np.ndarray, X_rows: np.ndarray, mu: np.ndarray, s: float, estimate_focal: bool = False
             ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Pose from C ≥ 11 constraints: normals (C, 3) and world points (C, 3).

    The points are taken about ``mu`` (3,) in units of ``s`` (Hartley normalisation: the scene's centroid and RMS
    radius, e.g. :attr:`SolveData.centroid` and :attr:`SolveData.radius`).
    Returns (R (3, 3), t (3,), g) with g the focal factor of the normals' frame (1.0 unless estimated),
    or None when the system is rank deficient.
    """
    if len(n_rows) < 11:
        return None
    Xh = np.ones((len(X_rows), 4))                   # homogeneous normalised points
    Xh[:, :3] = (X_rows - mu) / s
    A = (n_rows[:, :, None] * Xh[:, None, :]).reshape(len(Xh), 12)
    # the null vector of A with τ_z = 1: in the normalised frame τ is the camera-frame centroid of the points,
    # whose depth is positive and of the order of their spread, so fixing it is well conditioned
    N = A.T @ A
    try:
        q = np.linalg.solve(N[:11, :11], -N[:11, 11])
    except np.linalg.LinAlgError:
        return None
    P = np.append(q, 1.0).reshape(3, 4)
    # a (near-)rank-deficient system (e.g. every direction in one plane) gives an exploding solution
    if not np.abs(P).max() < 1e6:
        return None
    M = P[:, :3] / s                     # back to world units: M ← M / s, τ ← τ − M μ
    tau = P[:, 3] - M @ mu
    g = 1.0
    if estimate_focal:
        nr = np.linalg.norm(M, axis=1)
        g = 0.5 * (nr[0] + nr[1]) / nr[2]
        if not np.isfinite(g) or g <= 0:
            return None
        M[:2] /= g
        tau[:2] /= g
    if np.linalg.det(M) < 0:  # the null vector's sign is arbitrary: take the one with det M > 0
        M, tau = -M, -tau
    R, trace = polar_rotation(M)   # M ≈ λ R; λ = Σ σ_i / 3 = tr(Rᵀ M) / 3
    if trace <= 0:
        return None
    return R, tau * (3.0 / trace), float(g)


def dlt_pose_batch(normals: np.ndarray, lines_3d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The DLT with the focal factor free for B samples of 6 line pairs at once: normals (B, 6, 3), world
    endpoints (B, 6, 2, 3) -> (R (H, 3, 3), t (H, 3), g (H,)) for the H ≤ B samples that are not degenerate."""
    B = len(normals)
    X = lines_3d.reshape(B, 12, 3)
    mu = X.mean(axis=1, keepdims=True)
    s = np.sqrt(np.mean(np.sum((X - mu) ** 2, axis=2), axis=1))[:, None, None]
    Xh = np.concatenate([(X - mu) / s, np.ones((B, 12, 1))], axis=2)
    N = np.repeat(normals, 2, axis=1)                              # (B, 12, 3)
    A = (N[:, :, :, None] * Xh[:, :, None, :]).reshape(B, 12, 12)
    _, _, Vt = np.linalg.svd(A)
    P = Vt[:, -1].reshape(B, 3, 4)
    M = P[:, :, :3] / s
    tau = P[:, :, 3] - np.einsum("bij,bj->bi", M, mu[:, 0])
    nr = np.linalg.norm(M, axis=2)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):   # degenerate samples: dropped here
        g = 0.5 * (nr[:, 0] + nr[:, 1]) / nr[:, 2]
        scale = np.stack([1 / g, 1 / g, np.ones(B)], axis=1)
        M = M * scale[:, :, None]
        tau = tau * scale
    ok = np.isfinite(g) & (g > 0) & np.isfinite(M).all(axis=(1, 2)) & np.isfinite(tau).all(axis=1)
    M, tau, g = M[ok], tau[ok], g[ok]
    sgn = np.sign(np.linalg.det(M))
    M, tau = M * sgn[:, None, None], tau * sgn[:, None]
    U, sv, Vt2 = np.linalg.svd(M)
    dfix = np.sign(np.linalg.det(U @ Vt2))
    U[:, :, 2] *= dfix[:, None]
    R = U @ Vt2
    with np.errstate(invalid="ignore", divide="ignore"):
        t = tau / sv.mean(axis=1)[:, None]
    ok = np.isfinite(t).all(axis=1)
    return R[ok], t[ok], g[ok]
