"""Linear start for general (non-coplanar) scenes: the DLT of [R | t] from incidence constraints.

Each constraint row ``nᵀ [M | τ] X̃ = 0`` is linear in the 12 entries of P = [M | τ] ~ diag(g, g, 1) [R | t]
(g = 1 for known intrinsics, the normalised focal length otherwise). ≥ 6 line pairs (11 independent rows) are
needed. World points are centred and scaled first (Hartley normalisation).
"""

from __future__ import annotations

import numpy as np

from .constraints import normalise_world
from .geometry import det3, polar_rotation


def dlt_pose(n_rows: np.ndarray, X_rows: np.ndarray, estimate_focal: bool = False,
             centroid: np.ndarray | None = None, radius: float | None = None
             ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Pose from C ≥ 11 constraints: normals (C, 3) and world points (C, 3).

    ``centroid`` (3,) and ``radius`` (RMS distance from it) of X_rows may be passed when already known.
    Returns (R (3, 3), t (3,), g) with g the focal factor of the normals' frame (1.0 unless estimated),
    or None when the system is rank deficient.
    """
    if len(n_rows) < 11:
        return None
    mu, s = normalise_world(X_rows) if centroid is None else (centroid, radius)
    Xh = np.empty((len(X_rows), 4))
    np.multiply(X_rows - mu, 1.0 / s, out=Xh[:, :3])
    Xh[:, 3] = 1.0
    A = (n_rows[:, :, None] * Xh[:, None, :]).reshape(len(Xh), 12)
    # the null vector of A with τ_z = 1: in the normalised frame τ is the camera-frame centroid of the points,
    # whose depth is positive and of the order of their spread, so fixing it is well conditioned (and one
    # 11×11 solve is cheaper than the 12×12 eigen-decomposition of AᵀA)
    N = A.T @ A
    try:
        q = np.linalg.solve(N[:11, :11], -N[:11, 11])
    except np.linalg.LinAlgError:
        return None
    p = q.tolist() + [1.0]
    # a (near-)rank-deficient system (e.g. every direction in one plane) gives an exploding solution
    if not max(map(abs, p)) < 1e6:
        return None
    # P = [M | τ] in the normalised frame: back to world units, M ← M / s, τ ← τ − M μ / s
    mx, my, mz = (float(v) for v in mu)
    rows = []
    for i in range(3):
        a, b, c, d = p[4 * i:4 * i + 4]
        rows.append((a / s, b / s, c / s, d - (a * mx + b * my + c * mz) / s))
    g = 1.0
    if estimate_focal:
        n1, n2, n3 = ((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) ** 0.5 for r in rows)
        g = 0.5 * (n1 + n2) / n3
        if not np.isfinite(g) or g <= 0:
            return None
        rows = [tuple(v / g for v in rows[0]), tuple(v / g for v in rows[1]), rows[2]]
    M = np.array([r[:3] for r in rows])
    tau = np.array([r[3] for r in rows])
    if det3(M) < 0:  # the null vector's sign is arbitrary: take the one with det M > 0
        M, tau = -M, -tau
    R, trace = polar_rotation(M)   # M ≈ λ R; λ = Σ σ_i / 3 = tr(Rᵀ M) / 3
    if trace <= 0:
        return None
    return R, tau * (3.0 / trace), g
