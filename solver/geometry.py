"""Rotations, projection and homogeneous lines (pure NumPy).

Conventions: world→camera ``x_c = R X + t`` (x right, y down, z forward); pixels from the image's top-left
corner, y down, pixel centres at +0.5. ω-φ-κ are those of the seed paper (Chon, Ding & Sastry 2007):
``R_cw = Rκ(κ) · Rφ(φ) · Rω(ω)`` maps camera to world, so the world→camera rotation is ``R_cw.T``.
"""

from __future__ import annotations

import math

import numpy as np

from .types import Intrinsics


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (np.cross costs 7× as much on small arrays: the seed method calls
    this three times per Gauss–Newton iteration, for up to 20,000 iterations)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rodrigues: (3,) rotation vector -> (3, 3) rotation."""
    x, y, z = w.tolist() if isinstance(w, np.ndarray) else (float(w[0]), float(w[1]), float(w[2]))
    th2 = x * x + y * y + z * z
    if th2 < 1e-16:
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = th2 ** 0.5
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return np.array([
        [1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y],
        [b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x],
        [b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)],
    ])


def so3_log(R: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> (3,) rotation vector (angle in [0, π])."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = float(np.arccos(c))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return 0.5 * v
    if np.pi - th < 1e-4:
        # near π: axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        axis = B[np.argmax(np.diag(B))]
        axis = axis / np.linalg.norm(axis)
        if axis @ v < 0:
            axis = -axis
        return th * axis
    return th / (2.0 * np.sin(th)) * v


def rotation_angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Angle of Ra·Rbᵀ in degrees."""
    # 2·asin(‖Ra − Rb‖_F / √8): accurate for small angles too (arccos of the trace is not)
    d = float(np.linalg.norm(Ra - Rb)) / np.sqrt(8.0)
    return float(np.degrees(2.0 * np.arcsin(min(d, 1.0))))


def nearest_rotation(M: np.ndarray) -> np.ndarray:
    """Closest rotation (Frobenius) to a (3, 3) matrix."""
    return polar_rotation(M)[0]


def polar_rotation(M: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotation R (3, 3) that maximises tr(Rᵀ M) (the closest one to M, Frobenius), and that maximum.

    Horn's quaternion form: tr(R(q)ᵀ M) = qᵀ N q for a symmetric (4, 4) N, maximised by N's top eigenvector;
    the answer is always a proper rotation (it is the SVD's U diag(1, 1, ±1) Vᵀ without the sign test).
    """
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = M.tolist()
    N = np.array([
        [m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01],
        [m21 - m12, m00 - m11 - m22, m01 + m10, m02 + m20],
        [m02 - m20, m01 + m10, m11 - m00 - m22, m12 + m21],
        [m10 - m01, m02 + m20, m12 + m21, m22 - m00 - m11],
    ])
    ev, V = np.linalg.eigh(N)
    w, x, y, z = V[:, 3].tolist()
    return np.array([
        [w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ]), float(ev[3])


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_opk(omega: float, phi: float, kappa: float) -> np.ndarray:
    """The seed paper's camera→world rotation R_cw = Rκ·Rφ·Rω, (3, 3). Angles in radians."""
    return _rz(kappa) @ _ry(phi) @ _rx(omega)


def opk_from_rotation(R_cw: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_from_opk`: (3, 3) camera→world -> (3,) (ω, φ, κ) radians, φ in [−π/2, π/2]."""
    # R = Rz(k) Ry(p) Rx(o): R[2,0] = -sin p, R[2,1] = cos p sin o, R[2,2] = cos p cos o,
    # R[0,0] = cos k cos p, R[1,0] = sin k cos p
    (r00, r01, _), (r10, r11, _), (r20, r21, r22) = np.asarray(R_cw, dtype=float).tolist()
    sp = min(max(-r20, -1.0), 1.0)
    phi = math.asin(sp)
    if abs(sp) < 1.0 - 1e-12:
        omega = math.atan2(r21, r22)
        kappa = math.atan2(r10, r00)
    else:  # gimbal lock: put everything in kappa
        omega = 0.0
        kappa = math.atan2(-r01, r11)
    return np.array([omega, phi, kappa])


def camera_center(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """C = −Rᵀ t, (3,)."""
    return -R.T @ t


def project_points(R: np.ndarray, t: np.ndarray, K: Intrinsics, X: np.ndarray) -> np.ndarray:
    """Project world points (M, 3) to the photo's pixels (M, 2), through K's lens distortion (see
    :mod:`solver.distortion`). Points behind the camera still get a (meaningless) value."""
    if not K.has_distortion:
        return project_points_pinhole(R, t, K, X)
    X = np.asarray(X, dtype=float).reshape(-1, 3)
    Xc = X @ R.T + t
    xn = Xc[:, :2] / Xc[:, 2:]
    s = xn[:, 0] ** 2 + xn[:, 1] ** 2
    k1, k2, k3 = K.distortion
    xd = xn * (1.0 + s * (k1 + s * (k2 + s * k3)))[:, None]
    return np.stack([K.fx * xd[:, 0] + K.cx, K.fy * xd[:, 1] + K.cy], axis=1)


def project_points_pinhole(R: np.ndarray, t: np.ndarray, K: Intrinsics, X: np.ndarray) -> np.ndarray:
    """Project world points (M, 3) to pinhole (undistorted) pixels (M, 2), ignoring K's distortion."""
    X = np.asarray(X, dtype=float).reshape(-1, 3)
    Xc = X @ R.T + t
    z = Xc[:, 2]
    return np.stack([K.fx * Xc[:, 0] / z + K.cx, K.fy * Xc[:, 1] / z + K.cy], axis=1)


def depths(R: np.ndarray, t: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Camera-frame depth z_c of world points (M, 3) -> (M,)."""
    return np.asarray(X, dtype=float).reshape(-1, 3) @ R[2] + t[2]


def image_lines(lines_2d: np.ndarray) -> np.ndarray:
    """Homogeneous pixel lines (N, 3) through the endpoint pairs (N, 2, 2), scaled so that a² + b² = 1.

    ``l @ (u, v, 1)`` is then the signed distance of the pixel (u, v) to the line.
    """
    x1, y1, x2, y2 = lines_2d.reshape(-1, 4).T
    L = np.array([y1 - y2, x2 - x1, x1 * y2 - x2 * y1]).T     # (x1, y1, 1) × (x2, y2, 1)
    return L / np.hypot(L[:, 0], L[:, 1])[:, None]


def plane_normals(lines_px: np.ndarray, K: Intrinsics) -> np.ndarray:
    """Camera-frame normals (N, 3), unit, of the planes through the centre and each image line (N, 3).

    A camera-frame point x_c lies on the plane iff ``n @ x_c = 0`` (n = Kᵀ l).
    """
    n = lines_px @ K.K
    n /= np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]
    return n


def pair_rms(d: np.ndarray) -> np.ndarray:
    """Per-pair RMS (N,) of endpoint distances (N, 2)."""
    return np.sqrt(0.5 * (d[:, 0] ** 2 + d[:, 1] ** 2))
