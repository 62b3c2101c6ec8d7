"""1-σ of the solved camera from the LM's JᵀJ: Σ = s² (JᵀJ)⁻¹ with s² = SSR / (m − p), propagated to the
camera centre (m), the ω-φ-κ angles (deg) and each free intrinsic parameter.

The parameters are the increments of :class:`solver.problem.CameraProblem`: 6 pose entries (ω, δt) first, then
one per free intrinsic, so p = H's size and any number of intrinsics (focal length, distortion) is handled.
"""

from __future__ import annotations

import math

import numpy as np

#: the key of each free intrinsic parameter's σ in the result
STD_KEYS = {"f": "focal_px"}


def pose_std(R: np.ndarray, H: np.ndarray, ssr: float, m: int, estimate_focal: bool = False,
             H_inv: np.ndarray | None = None) -> dict:
    """``{"position_m": (3,), "angles_deg": (3,), "focal_px": float | None}`` for the pose (and f), see
    :func:`camera_std`."""
    return camera_std(R, H, ssr, m, ("f",) if estimate_focal else (), H_inv)


def camera_std(R: np.ndarray, H: np.ndarray, ssr: float, m: int, free: tuple[str, ...] = (),
               H_inv: np.ndarray | None = None) -> dict:
    """1-σ of the centre, the angles and the free intrinsics (NaN where the pairs do not fix them).

    R (3, 3) the world→camera rotation, H (p, p) = JᵀJ at the solution (H_inv its inverse, if known),
    ssr = Σ r² over m residuals, ``free`` the names of the intrinsic parameters after the 6 pose entries.
    Returns ``position_m`` (3,), ``angles_deg`` (3,) and, per free name, its key in :data:`STD_KEYS`; a
    ``focal_px`` of None says the focal length was not estimated.
    """
    dof = m - H.shape[0]
    if dof <= 0:
        return _undetermined(free)
    if H_inv is None:
        try:
            H_inv = np.linalg.inv(H)
        except np.linalg.LinAlgError:
            return _undetermined(free)
    cov = (ssr / dof) * H_inv
    D = _centre_angles_jacobian(R)
    var = ((D @ cov[:6, :6]) * D).sum(axis=1).tolist() + cov.diagonal()[6:].tolist()   # diag(D Σ Dᵀ), …
    if not (math.isfinite(sum(var)) and min(var) >= 0.0):
        return _undetermined(free)   # a singular H: the pairs do not fix every direction of the camera
    sd = [v ** 0.5 for v in var]
    std = {"position_m": np.array(sd[:3]), "angles_deg": np.degrees(sd[3:6]), "focal_px": None}
    std.update({STD_KEYS[name]: s for name, s in zip(free, sd[6:])})
    return std


def _undetermined(free: tuple[str, ...]) -> dict:
    std = {"position_m": np.full(3, np.nan), "angles_deg": np.full(3, np.nan), "focal_px": None}
    std.update({STD_KEYS[name]: np.nan for name in free})
    return std


def _centre_angles_jacobian(R: np.ndarray) -> np.ndarray:
    """∂(C, ω, φ, κ) / ∂(δ, δt) (6, 6) at the world→camera rotation R, for the increment R ← exp([δ]×) R,
    t ← exp([δ]×) t + δt.

    C = −Rᵀt does not move under δ (the camera turns about its centre), and dC/dδt = −Rᵀ. The angles are those of
    R_cw = Rᵀ: ω = atan2(R21, R22), φ = −asin(R20), κ = atan2(R10, R00) (see
    :func:`solver.geometry.opk_from_rotation`); dR_cw = −R_cw [δ]×, so the gradient over δ of the entry
    R_cw[i, j] is −(e_j × R_cw[i]).
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = R.T.tolist()       # R_cw rows
    d21 = (-a22, 0.0, a20)          # −(e1 × R_cw[2])
    d22 = (a21, -a20, 0.0)          # −(e2 × R_cw[2])
    d20 = (0.0, a22, -a21)          # −(e0 × R_cw[2])
    d10 = (0.0, a12, -a11)          # −(e0 × R_cw[1])
    d00 = (0.0, a02, -a01)          # −(e0 × R_cw[0])
    wo = a21 * a21 + a22 * a22 + 1e-300
    wk = a00 * a00 + a10 * a10 + 1e-300
    cphi = max(math.sqrt(wo), 1e-12)
    return np.array([
        [0.0, 0.0, 0.0, -a00, -a01, -a02],
        [0.0, 0.0, 0.0, -a10, -a11, -a12],
        [0.0, 0.0, 0.0, -a20, -a21, -a22],
        [(a22 * d21[k] - a21 * d22[k]) / wo for k in range(3)] + [0.0, 0.0, 0.0],
        [-d20[k] / cphi for k in range(3)] + [0.0, 0.0, 0.0],
        [(a00 * d10[k] - a10 * d00[k]) / wk for k in range(3)] + [0.0, 0.0, 0.0],
    ])
