"""Refinement of a camera: Levenberg–Marquardt (:mod:`solver.lm`) on a :class:`~solver.problem.Problem`'s rows.

Cost: the sum of squared pixel distances of the projected 3D segment endpoints to their image lines, plus the
squared reprojection errors of the point pairs, over the pose (and the focal length with ``estimate_focal``).
Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .lm import LMOptions, levenberg_marquardt
from .problem import CameraProblem, CameraState, PinholeRows, Problem
from .types import Intrinsics


class RefineResult(NamedTuple):
    R: np.ndarray          #: (3, 3)
    t: np.ndarray          #: (3,)
    K: Intrinsics
    iterations: int
    cost: float            #: ½ Σ r²
    r: np.ndarray          #: (m,) the residuals at (R, t, K)
    H: np.ndarray          #: (p, p) JᵀJ of the last linearisation (at the result or the iterate before it)
    H_inv: np.ndarray | None   #: (p, p) H⁻¹ when the LM knows it (see :class:`solver.lm.LMResult`)
    stop: str              #: the LM's stop rule (see :mod:`solver.lm`)

    @property
    def converged(self) -> bool:
        """Stopped by a tolerance, not at the iteration cap."""
        return self.stop != "max_iterations"


def refine(prob: Problem, R: np.ndarray, t: np.ndarray, K: Intrinsics, *, estimate_focal: bool = False,
           max_iterations: int = 50, tol: float = 1e-6) -> RefineResult:
    """Levenberg–Marquardt from (R, t, K) over the pose (and f = fx); ``tol`` is the LM's relative-decrease
    tolerance. The result is never worse than the start."""
    return refine_rows(prob.block(K), R, t, K, estimate_focal=estimate_focal, max_iterations=max_iterations,
                       tol=tol)


def refine_rows(rows: PinholeRows, R: np.ndarray, t: np.ndarray, K: Intrinsics, *, estimate_focal: bool = False,
                max_iterations: int = 50, tol: float = 1e-6) -> RefineResult:
    """:func:`refine` of rows already prepared for K's principal point and aspect (:meth:`Problem.block`)."""
    problem = CameraProblem([rows], ("f",) if estimate_focal else ())
    out = levenberg_marquardt(problem, CameraState.of(R, t, K),
                              LMOptions(max_iterations=max_iterations, decrease_tol=tol))
    x = out.x
    return RefineResult(x.R, x.t, x.K, out.iterations, out.cost, out.r, out.H, out.H_inv, out.stop)
