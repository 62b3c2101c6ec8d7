"""Linear start for general (non-coplanar) scenes: the DLT of [R | t] from incidence constraints.

Each constraint row ``nᵀ [M | τ] X̃ = 0`` is linear in the 12 entries of P = [M | τ] ~ diag(g, g, 1) [R | t]
(g = 1 for known intrinsics, the normalised focal length otherwise). ≥ 6 line pairs (11 independent rows) are
needed. World points are centred and scaled first (Hartley normalisation).
"""

from __future__ import annotations

import numpy as np

from .constraints import normalise_world
from .geometry import det3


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
    if len(A) < 11:
        return None
    # null vector of A from the 12×12 normal matrix (cheaper than the SVD of A; the data are normalised)
    ev, V = np.linalg.eigh(A.T @ A)
    if ev[1] < 1e-14 * ev[-1]:
        return None
    P = V[:, 0].reshape(3, 4)
    M, tau = P[:, :3] / s, P[:, 3] - P[:, :3] @ mu / s
    g = 1.0
    if estimate_focal:
        n1, n2, n3 = np.linalg.norm(M, axis=1)
        g = 0.5 * (n1 + n2) / n3
        if not np.isfinite(g) or g <= 0:
            return None
        M = M * np.array([1.0 / g, 1.0 / g, 1.0])[:, None]
        tau = tau * np.array([1.0 / g, 1.0 / g, 1.0])
    if det3(M) < 0:
        M, tau = -M, -tau
    U, sing, Vt = np.linalg.svd(M)
    lam = float(sing.sum()) / 3.0
    if lam <= 0:
        return None
    R = U @ Vt
    if det3(R) < 0:  # cannot happen for det(M) > 0 up to rounding; keep R a rotation regardless
        R = U @ np.diag([1.0, 1.0, -1.0]) @ Vt
    t = tau / lam
    return R, t, g
