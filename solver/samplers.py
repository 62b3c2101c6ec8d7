"""Minimal-sample hypothesis generators for RANSAC: B random samples of k pairs → candidate poses.

Each generator is ``gen(D, K, rng, B) -> (R (H, 3, 3), t (H, 3), f (H,) | None)``, with ``f`` the focal length of
each hypothesis when the sample also estimates it (None: all at K).
"""

from __future__ import annotations

import numpy as np

from .constraints import stack_constraints
from .data import SolveData
from .geometry import plane_normals
from .init_dlt import dlt_pose_batch
from .init_planar import planar_poses
from .minimal import p3l
from .types import Intrinsics


def samples(rng: np.random.Generator, n: int, k: int, B: int) -> np.ndarray:
    """B random samples (B, k) of k distinct indices below n."""
    return np.argsort(rng.random((B, n)), axis=1)[:, :k]


def hyp_p3l(D: SolveData, K: Intrinsics, rng: np.random.Generator, B: int):
    """P3L on line triples at the intrinsics K."""
    S = samples(rng, D.n, 3, B)
    # the interpretation-plane normals depend on the focal length: D's are those of D.K
    normals = D.normals if K == D.K else plane_normals(D.lines_px, K)
    R, t, _ = p3l(normals[S], D.dirs[S], D.lines_3d[S, 0], rng)
    return R, t, None


def hyp_dlt6(D: SolveData, K: Intrinsics, rng: np.random.Generator, B: int):
    """The DLT of 6 line pairs with the focal length free."""
    S = samples(rng, D.n, 6, B)
    R, t, g = dlt_pose_batch(D.normals[S], D.lines_3d[S])
    return R, t, K.fx * g


def hyp_planar4(D: SolveData, K: Intrinsics, rng: np.random.Generator, B: int):
    """The plane→image homography of 4 coplanar line pairs with the focal length free."""
    Rs, ts, fs = [], [], []
    for smp in samples(rng, D.n, 4, B):
        for R, t, g in planar_poses(*stack_constraints(D.normals[smp], D.lines_3d[smp]), True):
            Rs.append(R)
            ts.append(t)
            fs.append(K.fx * g)
    if not Rs:
        return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0)
    return np.array(Rs), np.array(ts), np.array(fs)
