"""Incidence constraints ``nᵀ (R X + t) = 0`` shared by the linear starts.

A line pair gives two constraints (its plane normal with each 3D endpoint); a point pair gives two (the normals
of the two image lines x = u and y = v through the point, with the 3D point).
"""

from __future__ import annotations

import numpy as np

from .types import Intrinsics


def point_normals(points_2d: np.ndarray, K: Intrinsics) -> np.ndarray:
    """Unit normals (2M, 3) of the planes through the centre and the lines u = u_p and v = v_p through each pixel
    point (M, 2), camera frame."""
    if not len(points_2d):
        return np.zeros((0, 3))
    xn = (points_2d[:, 0] - K.cx) / K.fx
    yn = (points_2d[:, 1] - K.cy) / K.fy
    out = np.zeros((len(points_2d), 2, 3))
    out[:, 0, 0] = out[:, 1, 1] = 1.0
    out[:, 0, 2], out[:, 1, 2] = -xn, -yn
    out = out.reshape(-1, 3)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def stack_constraints(normals: np.ndarray, lines_3d: np.ndarray, pnormals: np.ndarray | None = None,
                      points_3d: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(C, 3) normals and (C, 3) points: two rows per line pair (N) and per point pair (M)."""
    n_rows = np.repeat(normals, 2, axis=0)
    X_rows = lines_3d.reshape(-1, 3)
    if pnormals is not None and len(pnormals):
        n_rows = np.concatenate([n_rows, pnormals])
        X_rows = np.concatenate([X_rows, np.repeat(points_3d, 2, axis=0)])
    return n_rows, X_rows


def normalise_world(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Points (C, 3) centred on their centroid and scaled to unit RMS radius (Hartley's normalisation):
    (the normalised points (C, 3), the centroid (3,), the radius)."""
    mu = X.sum(axis=0) / len(X)
    Y = X - mu
    s = float(np.sqrt(np.einsum("ij,ij->", Y, Y) / len(X))) or 1.0
    return Y / s, mu, s
