"""Plumb-line start of k1: the lens that makes every line's samples collinear again, before any pose is known.

A straight 3D line projects to a straight pinhole line, so the samples of one line (≥ 3 of them) must be
collinear once undistorted. For a candidate k1 (the other coefficients held at K's) the samples are undistorted
and each line's straightness is measured by its total-least-squares residual: M_i λ_min, λ the eigenvalues of
the scatter of its undistorted normalised samples. λ_min is rescaled by λ_max(distorted) / λ_max(undistorted)
and f² so that a lens which shrinks the whole image gains nothing: the cost is about the squared distance, in
photo pixels, of the samples to the straight line that fits them best.

The cost is evaluated on a grid of k1 (k1 r_c² from −0.5 to 0.5: the relative change of the corner radius r_c),
then on a finer grid around the best point, and a parabola through the three best points gives the start. A k1
that does not straighten the lines significantly better than K's own (by less than 9 σ², σ² the noise variance
the best fit leaves) is not used: the lines then show no measurable bow.
"""

from __future__ import annotations

import math

import numpy as np

from .distortion import corner_radius, fold_message, undistort_radius
from .samples import LineSamples
from .types import Intrinsics

#: the coarse grid of k1 r_c² (the relative change of the corner's radius the distortion makes)
COARSE = np.linspace(-0.5, 0.5, 41)
#: points of the finer grid between the coarse neighbours of the best coarse point
FINE = 21


def plumb_line_k1(samples: LineSamples, K: Intrinsics) -> float:
    """The k1 (K's k2, k3 held) that best straightens the lines with ≥ 3 samples (photo pixels of K), or K's k1
    when no k1 straightens them significantly better."""
    curved = samples.counts >= 3
    k_given = K.distortion[0]
    if int(curved.sum()) == 0:
        return k_given
    S = samples.select(curved)
    xd = np.stack([(S.uv[:, 0] - K.cx) / K.fx, (S.uv[:, 1] - K.cy) / K.fy])     # (2, S)
    spread_d = _largest_spread(S, xd[None])[0]                                  # (N,)
    rc2 = corner_radius(K) ** 2
    grid = np.array([k for k in COARSE / rc2 if fold_message(K, (k, *K.distortion[1:])) is None])
    if not len(grid):
        return k_given
    cost = _cost(S, K, xd, spread_d, grid)
    i = int(np.nanargmin(cost)) if np.isfinite(cost).any() else -1
    if i < 0:
        return k_given
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    fine = np.linspace(lo, hi, FINE)
    fine_cost = _cost(S, K, xd, spread_d, fine)
    best = _parabola_min(fine, fine_cost)
    best_cost = float(_cost(S, K, xd, spread_d, np.array([best]))[0])
    if not math.isfinite(best_cost):
        best, best_cost = float(fine[int(np.nanargmin(fine_cost))]), float(np.nanmin(fine_cost))
    given_cost = float(_cost(S, K, xd, spread_d, np.array([k_given]))[0])
    sigma2 = best_cost / max(int((S.counts - 2).sum()), 1)
    if math.isfinite(given_cost) and given_cost - best_cost < 9.0 * sigma2:
        return k_given
    return best


def _cost(S: LineSamples, K: Intrinsics, xd: np.ndarray, spread_d: np.ndarray, k1: np.ndarray) -> np.ndarray:
    """The straightness cost (G,) of each candidate k1 (G,) (NaN where a sample has no undistorted point)."""
    _, k2, k3 = K.distortion
    rd = np.hypot(xd[0], xd[1])
    rho = undistort_radius(rd, (k1[:, None], k2, k3))                           # (G, S)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(rd > 0.0, rho / np.where(rd > 0.0, rd, 1.0), 1.0)
    xu = xd[None] * scale[:, None]                                               # (G, 2, S)
    lmin, lmax = _spread(S, xu)
    return (K.fx * K.fy) * (S.counts * lmin * spread_d / lmax).sum(axis=1)


def _spread(S: LineSamples, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest and largest eigenvalues (G, N) of each line's scatter of the points x (G, 2, S)."""
    c = S.counts
    mean = np.add.reduceat(x, S.first, axis=2) / c                               # (G, 2, N)
    q = x - mean[:, :, S.line]
    a = np.add.reduceat(q[:, 0] * q[:, 0], S.first, axis=1) / c
    b = np.add.reduceat(q[:, 0] * q[:, 1], S.first, axis=1) / c
    d = np.add.reduceat(q[:, 1] * q[:, 1], S.first, axis=1) / c
    half, root = 0.5 * (a + d), np.sqrt((0.5 * (a - d)) ** 2 + b * b)
    return np.maximum(half - root, 0.0), half + root


def _largest_spread(S: LineSamples, x: np.ndarray) -> np.ndarray:
    return _spread(S, x)[1]


def _parabola_min(x: np.ndarray, y: np.ndarray) -> float:
    """The minimum of the parabola through the lowest point of (x, y) and its neighbours (the point itself at an
    end or where the three do not form a valley)."""
    ok = np.isfinite(y)
    i = int(np.nanargmin(np.where(ok, y, np.nan)))
    if i == 0 or i == len(x) - 1 or not ok[i - 1:i + 2].all():
        return float(x[i])
    x0, x1, x2 = x[i - 1:i + 2]
    y0, y1, y2 = y[i - 1:i + 2]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    if not a > 0.0:
        return float(x1)
    return float(min(max(-b / (2.0 * a), x0), x2))
