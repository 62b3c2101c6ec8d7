"""Global starts of the default method: linear solves without sampling, and P3L over line triples."""

from __future__ import annotations

from itertools import combinations

import numpy as np

from .candidate import Start
from .data import SolveData
from .init_dlt import dlt_pose
from .init_planar import planar_poses
from .minimal import p3l
from .types import Intrinsics


def linear_starts(D: SolveData, K: Intrinsics, estimate_focal: bool) -> list[Start]:
    """Linear starts from all pairs: the DLT (general scenes) and/or the homography (near-planar scenes).

    With ``estimate_focal`` the normals are those of the starting focal length; the linear solve then finds the
    factor g between it and the true one (f = g · K.fx).
    """
    starts = []
    n_rows, X_rows = D.constraints()
    if D.planarity < 0.15:
        for R, t, g in planar_poses(n_rows, X_rows, estimate_focal):
            starts.append(Start(R, t, K.with_focal(K.fx * g) if estimate_focal else K, "planar"))
    if D.planarity >= 1e-6 and len(n_rows) >= 12:
        res = dlt_pose(n_rows, X_rows, D.centroid, D.radius, estimate_focal)
        if res is not None:
            R, t, g = res
            starts.append(Start(R, t, K.with_focal(K.fx * g) if estimate_focal else K, "dlt"))
    return starts


def p3l_starts(D: SolveData, K: Intrinsics, seed: int, max_triples: int = 40) -> list[Start]:
    """P3L over line triples (all of them for small N, else ``max_triples`` random ones drawn with ``seed``), the
    best 4 by truncated cost."""
    if D.n < 3:
        return []
    rng = np.random.default_rng(seed)
    trip = list(combinations(range(D.n), 3))
    if len(trip) > max_triples:
        idx = rng.choice(len(trip), size=max_triples, replace=False)
        trip = [trip[i] for i in idx]
    T = np.array(trip)
    R, t, _ = p3l(D.normals[T], D.dirs[T], D.lines_3d[T, 0], rng)
    if len(R) == 0:
        return []
    score, _ = D.score(R, t, K, np.inf)
    return [Start(R[i], t[i], K, "p3l") for i in np.argsort(score)[:4]]
