"""The data every method of the default solve shares: the validated pairs and what is derived from them once."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .constraints import point_normals, stack_constraints
from .geometry import image_lines, plane_normals
from .problem import PinholeRows, Problem
from .samples import LineSamples
from .scoring import score_hypotheses, score_samples
from .types import Intrinsics


class SolveData(NamedTuple):
    """Validated pairs (N lines, M points) at the intrinsics K, and their derived quantities.

    Build it with :meth:`from_pairs`. ``planarity`` = √(λ_min / λ_max) of the world points' scatter (0 on a
    plane); ``dir_spread`` = λ_min / λ_max of the line directions' Gram matrix (≈ 0 when every direction is
    parallel to one plane, e.g. two families of parallel lines).
    """

    n: int                   #: line pairs
    m: int                   #: point pairs
    lines_2d: np.ndarray     #: (N, 2, 2) image endpoints, px
    lines_3d: np.ndarray     #: (N, 2, 3) world endpoints, m
    points_2d: np.ndarray    #: (M, 2) px
    points_3d: np.ndarray    #: (M, 3) m
    K: Intrinsics
    lines_px: np.ndarray     #: (N, 3) unit image lines (a² + b² = 1)
    normals: np.ndarray      #: (N, 3) unit interpretation-plane normals at K, camera frame
    dirs: np.ndarray         #: (N, 3) unit world directions
    pnormals: np.ndarray     #: (2M, 3) normals of the lines u = u_p and v = v_p through each image point
    centroid: np.ndarray     #: (3,) of the world points (line endpoints and points)
    radius: float            #: RMS distance of the world points from their centroid, m
    planarity: float
    dir_gram: np.ndarray     #: (3, 3) dirsᵀ dirs
    dir_eig: np.ndarray      #: (3,) its eigenvalues, ascending
    dir_spread: float
    problem: Problem         #: the residual rows of all pairs
    rows: PinholeRows        #: the same, prepared for K's principal point and aspect
    samples: LineSamples | None = None   #: the lines' samples in pinhole pixels of K, when they have samples
    #: (then ``lines_2d`` are chords through them, and a line pair is scored by its samples' RMS distance)

    @classmethod
    def from_pairs(cls, lines_2d: np.ndarray, lines_3d: np.ndarray, points_2d: np.ndarray, points_3d: np.ndarray,
                   K: Intrinsics, samples: LineSamples | None = None) -> SolveData:
        lines_px = image_lines(lines_2d)
        problem = Problem(lines_px, lines_3d, points_2d, points_3d)
        d = lines_3d[:, 1] - lines_3d[:, 0]
        dirs = d / np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
        X = lines_3d.reshape(-1, 3)
        if len(points_3d):
            X = np.concatenate([X, points_3d])
        centroid = X.sum(axis=0) / len(X)
        Xc = X - centroid
        gram = dirs.T @ dirs
        ev, evd = np.linalg.eigvalsh(np.array([Xc.T @ Xc, gram]))   # ascending: of the scatter, of the Gram
        e0, e1, e2 = ev.tolist()
        radius = math.sqrt((e0 + e1 + e2) / len(X)) if e2 > 0 else 1.0
        planarity = math.sqrt(max(e0, 0.0) / e2) if e2 > 0 else 0.0
        spread = float(evd[0] / evd[2]) if evd[2] > 0 else 0.0
        return cls(len(lines_2d), len(points_2d), lines_2d, lines_3d, points_2d, points_3d, K, lines_px,
                   plane_normals(lines_px, K), dirs, point_normals(points_2d, K), centroid, radius, planarity, gram,
                   evd, spread, problem, problem.block(K), samples)

    def score(self, R: np.ndarray, t: np.ndarray, K: Intrinsics, thr: float, f: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """MSAC scores (H,) and line inlier masks (H, N) of hypotheses R (H, 3, 3), t (H, 3) (``f`` (H,) their
        focal lengths, default K's), see :mod:`solver.scoring`."""
        if self.samples is None:
            return score_hypotheses(R, t, K, self.lines_px, self.lines_3d, thr, f)
        return score_samples(R, t, K, self.samples, self.lines_3d, thr, f)

    def subproblem(self, line_mask: np.ndarray, point_mask: np.ndarray) -> Problem:
        """The residual rows of the selected pairs (masks (N,), (M,) bool)."""
        return Problem(self.lines_px[line_mask], self.lines_3d[line_mask], self.points_2d[point_mask],
                       self.points_3d[point_mask])

    def constraints(self, line_mask: np.ndarray | None = None, point_mask: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Incidence constraints (normals (C, 3), world points (C, 3)) of the (selected) pairs."""
        lm = slice(None) if line_mask is None else line_mask
        pm = slice(None) if point_mask is None else point_mask
        return stack_constraints(self.normals[lm], self.lines_3d[lm], self.pnormals[pm], self.points_3d[pm])

    def errors(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All pairs' residuals r (2N + 2M,) as signed endpoint-to-line distances (N, 2) and point reprojection
        errors (M,), px."""
        n2 = 2 * self.n
        d = r[:n2].reshape(self.n, 2)
        return d, (np.hypot(r[n2::2], r[n2 + 1::2]) if self.m else np.zeros(0))
