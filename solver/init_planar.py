"""Linear start for coplanar scenes: a plane→image homography from incidence constraints, then its pose.

With the world points on a plane, ``nᵀ H x̃ = 0`` (x̃ homogeneous plane coordinates) is linear in the 9 entries of
H ~ diag(g, g, 1) [r1 r2 t]; ≥ 4 line pairs are needed. A homography fixes the pose up to the sign of its scale:
the two signs give the true pose and one with every point behind the camera; the cheirality (depth) test keeps the
pose that puts the segments in front (``pose_candidates`` returns both; the caller decides).
"""

from __future__ import annotations

import numpy as np

from .constraints import normalise_world
from .geometry import nearest_rotation


def plane_frame(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Best-fit plane of points (C, 3): their normalised coordinates (C, 3) (see
    :func:`~solver.constraints.normalise_world`), origin (3,), right-handed basis B (3, 3) (columns e1, e2,
    normal), scale."""
    Xn, mu, s = normalise_world(X)
    _, _, Vt = np.linalg.svd(Xn, full_matrices=False)
    e1, e2 = Vt[0], Vt[1]
    B = np.stack([e1, e2, np.cross(e1, e2)], axis=1)
    return Xn, mu, B, s


def planar_poses(n_rows: np.ndarray, X_rows: np.ndarray, estimate_focal: bool = False
                 ) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Both sign choices of the homography pose: list of (R (3, 3), t (3,), g); empty if degenerate."""
    Xn, mu, B, s = plane_frame(X_rows)
    xy = Xn @ B[:, :2]
    xh = np.concatenate([xy, np.ones((len(xy), 1))], axis=1)
    A = (n_rows[:, :, None] * xh[:, None, :]).reshape(len(xy), 9)
    _, sv, Vt = np.linalg.svd(A, full_matrices=False)
    if len(sv) < 9 or sv[-2] < 1e-9 * sv[0]:
        return []
    H = Vt[-1].reshape(3, 3)
    g = 1.0
    if estimate_focal:
        # orthogonality and equal norms of the first two columns of diag(1/g, 1/g, 1) H, linear in w = 1/g²
        h = H
        a1, b1 = h[0, 0] * h[0, 1] + h[1, 0] * h[1, 1], h[2, 0] * h[2, 1]
        a2, b2 = h[0, 0] ** 2 + h[1, 0] ** 2 - h[0, 1] ** 2 - h[1, 1] ** 2, h[2, 0] ** 2 - h[2, 1] ** 2
        den = a1 * a1 + a2 * a2
        w = -(a1 * b1 + a2 * b2) / den if den > 0 else -1.0
        if not np.isfinite(w) or w <= 0:
            return []
        g = 1.0 / np.sqrt(w)
        H = H * np.array([1.0 / g, 1.0 / g, 1.0])[:, None]
    out = []
    for sign in (1.0, -1.0):
        Hs = sign * H
        lam = 0.5 * (np.linalg.norm(Hs[:, 0]) + np.linalg.norm(Hs[:, 1]))
        if lam <= 0:
            continue
        r1, r2 = Hs[:, 0] / lam, Hs[:, 1] / lam
        RB = nearest_rotation(np.stack([r1, r2, np.cross(r1, r2)], axis=1))
        R = RB @ B.T
        t = Hs[:, 2] / lam * s - R @ mu
        # H's third column is λ (R μ + t) in units where the plane coordinates were divided by s
        out.append((R, t, g))
    return out
