"""1-σ of the solved camera from the LM's JᵀJ: Σ = s² (JᵀJ)⁻¹ with s² = SSR / (m − p), propagated to the
camera centre (m), the ω-φ-κ angles (deg) and each free intrinsic parameter (the focal length in px, the
distortion coefficients k1, k2, k3 as one (3,) array, 0 for those held fixed).

The parameters are the increments of :class:`solver.problem.CameraProblem`: 6 pose entries (ω, δt) first, then
one per free intrinsic, so p = H's size and any number of intrinsics (focal length, distortion) is handled.
"""

from __future__ import annotations

import math

import numpy as np

#: the key of each free intrinsic parameter's σ in the result (the coefficients: an entry of "distortion")
STD_KEYS = {"f": "focal_px"}
#: the entry of each distortion coefficient in ``std["distortion"]``
DISTORTION_ENTRY = {"k1": 0, "k2": 1, "k3": 2}


def pose_std(R: np.ndarray, H: np.ndarray, ssr: float, m: int, estimate_focal: bool = False,
             H_inv: np.ndarray | None = None) -> dict:
    """``{"position_m": (3,), "angles_deg": (3,), "focal_px": float | None, "distortion": None}`` for the pose
    (and f), see :func:`camera_std`."""
    return camera_std(R, H, ssr, m, ("f",) if estimate_focal else (), H_inv)


def camera_std(R: np.ndarray, H: np.ndarray, ssr: float, m: int, free: tuple[str, ...] = (),
               H_inv: np.ndarray | None = None) -> dict:
    """1-σ of the centre, the angles and the free intrinsics (NaN where the pairs do not fix them).

    R (3, 3) the world→camera rotation, H (p, p) = JᵀJ at the solution (H_inv its inverse, if known),
    ssr = Σ r² over m residuals, ``free`` the names of the intrinsic parameters after the 6 pose entries.
    Returns ``position_m`` (3,), ``angles_deg`` (3,), ``focal_px`` and ``distortion`` ((3,) for k1, k2, k3, 0
    for a coefficient held fixed); None says the focal length / no distortion coefficient was estimated.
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
    return _intrinsic_std({"position_m": np.array(sd[:3]), "angles_deg": np.degrees(sd[3:6])}, free, sd[6:])


def _undetermined(free: tuple[str, ...]) -> dict:
    return _intrinsic_std({"position_m": np.full(3, np.nan), "angles_deg": np.full(3, np.nan)}, free,
                          [np.nan] * len(free))


def _intrinsic_std(std: dict, free: tuple[str, ...], sd: list) -> dict:
    """``std`` with the σ of the free intrinsics ``sd`` (in the order of ``free``) under their keys."""
    std["focal_px"] = std["distortion"] = None
    for name, s in zip(free, sd):
        if name in DISTORTION_ENTRY:
            if std["distortion"] is None:
                std["distortion"] = np.zeros(3)
            std["distortion"][DISTORTION_ENTRY[name]] = s
        else:
            std[STD_KEYS[name]] = s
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
