"""Incidence constraints ``nᵀ (R X + t) = 0`` shared by the linear starts.

A line pair gives two constraints (its plane normal with each 3D endpoint); a point pair gives two (the normals
of the two image lines x = u and y = v through the point, with the 3D point).
"""

from __future__ import annotations

import numpy as np


def point_normals(points_2d: np.ndarray, K_inv: np.ndarray) -> np.ndarray:
    """Normals (2M, 3) of the lines x = u and y = v through each pixel point (M, 2), in normalised coordinates."""
    m = len(points_2d)
    if m == 0:
        return np.zeros((0, 3))
    xn = np.concatenate([points_2d, np.ones((m, 1))], axis=1) @ K_inv.T
    na = np.stack([np.ones(m), np.zeros(m), -xn[:, 0] / xn[:, 2]], axis=1)
    nb = np.stack([np.zeros(m), np.ones(m), -xn[:, 1] / xn[:, 2]], axis=1)
    out = np.stack([na, nb], axis=1).reshape(-1, 3)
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


def normalise_world(X: np.ndarray) -> tuple[np.ndarray, float]:
    """Centroid (3,) and RMS radius of the points (C, 3)."""
    mu = X.sum(axis=0) / len(X)
    Y = X - mu
    s = float(np.sqrt(np.einsum("ij,ij->", Y, Y) / len(X)))
    return mu, (s if s > 0 else 1.0)
