"""The hand-offs between the stages of the default solve: starts, refined candidates, robust fits."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .refine import RefineResult
from .types import Intrinsics


class Start(NamedTuple):
    """A pose to refine, and the name of what produced it ("dlt", "planar", "p3l", "initial")."""

    R: np.ndarray    #: (3, 3) world→camera
    t: np.ndarray    #: (3,)
    K: Intrinsics
    label: str


class Candidate(NamedTuple):
    """A start after Levenberg–Marquardt on all pairs; ``fit.r`` holds every pair's residuals at its pose."""

    label: str
    fit: RefineResult

    @property
    def R(self) -> np.ndarray:
        return self.fit.R

    @property
    def t(self) -> np.ndarray:
        return self.fit.t

    @property
    def K(self) -> Intrinsics:
        return self.fit.K

    @property
    def cost(self) -> float:
        return self.fit.cost

    @property
    def converged(self) -> bool:
        return self.fit.converged

    def start(self) -> Start:
        return Start(self.R, self.t, self.K, self.label)


class Hypothesis(NamedTuple):
    """A pose from a minimal sample (or the all-pairs fit), scored on all pairs."""

    score: float              #: MSAC score (lower is better)
    R: np.ndarray
    t: np.ndarray
    K: Intrinsics
    inliers: np.ndarray       #: (N,) bool, line pairs within the threshold
    source: str               #: "p3l", "dlt6", "planar4" or "start"


class RobustFit(NamedTuple):
    """The outcome of the search for wrong pairs (RANSAC or trimming): the fit on the pairs it kept."""

    score: float                 #: MSAC score of the fit on all line pairs (lower is better)
    fit: RefineResult            #: refined on the inliers only (``fit.r`` are their residuals)
    line_inliers: np.ndarray     #: (N,) bool
    point_inliers: np.ndarray    #: (M,) bool
    iterations: int              #: LM iterations the search spent
    source: str                  #: the winning hypothesis: "p3l", "dlt6", "planar4", "start" (the all-pairs fit
    #: it started from) or "trimmed" (no sample agreed; the worst-fitting pairs were dropped one by one)
