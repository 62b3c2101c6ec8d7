"""Linear start for general (non-coplanar) scenes: the DLT of [R | t] from incidence constraints.

Each constraint row ``nᵀ [M | τ] X̃ = 0`` is linear in the 12 entries of P = [M | τ] ~ diag(g, g, 1) [R | t]
(g = 1 for known intrinsics, the normalised focal length otherwise). ≥ 6 line pairs (11 independent rows) are
needed. World points are centred and scaled first (Hartley normalisation).
"""

from __future__ import annotations

import numpy as np

from .constraints import normalise_world
from .geometry import nearest_rotation


def dlt_pose(n_rows: np.ndarray, X_rows: np.ndarray, estimate_focal: bool = False
             ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Pose from C ≥ 11 constraints: normals (C, 3) and world points (C, 3).

    Returns (R (3, 3), t (3,), g) with g the focal factor of the normals' frame (1.0 unless estimated),
    or None when the system is rank deficient.
    """
    mu, s = normalise_world(X_rows)
    Xn = (X_rows - mu) / s
    Xh = np.concatenate([Xn, np.ones((len(Xn), 1))], axis=1)
    A = (n_rows[:, :, None] * Xh[:, None, :]).reshape(len(Xn), 12)
    _, sv, Vt = np.linalg.svd(A, full_matrices=False)
    if len(sv) < 12 or sv[-2] < 1e-9 * sv[0]:
        return None
    P = Vt[-1].reshape(3, 4)
    M, tau = P[:, :3] / s, P[:, 3] - P[:, :3] @ mu / s
    g = 1.0
    if estimate_focal:
        n1, n2, n3 = np.linalg.norm(M, axis=1)
        g = 0.5 * (n1 + n2) / n3
        if not np.isfinite(g) or g <= 0:
            return None
        M = M * np.array([1.0 / g, 1.0 / g, 1.0])[:, None]
        tau = tau * np.array([1.0 / g, 1.0 / g, 1.0])
    if np.linalg.det(M) < 0:
        M, tau = -M, -tau
    sing = np.linalg.svd(M, compute_uv=False)
    lam = float(np.mean(sing))
    if lam <= 0:
        return None
    R = nearest_rotation(M / lam)
    t = tau / lam
    return R, t, g
