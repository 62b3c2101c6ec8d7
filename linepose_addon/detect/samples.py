# SPDX-License-Identifier: GPL-3.0-or-later
"""The points a 2D line made from a detection carries for the solver: its ends and a few means of runs of its
edge points between them (so along a curved, distorted edge they follow the curve)."""

from __future__ import annotations

import numpy as np

from .records import Detections

__all__ = ("detection_samples", "line_samples")


def line_samples(points: np.ndarray, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """A few samples (K, 2) along an edge from its edge points (M, 2) ordered along it: the means of
    ``K = clip(length / spacing_px, 2, max_samples)`` runs of consecutive points (the first and last samples
    are the ends' neighbourhoods). For a 2D line's ``samples``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return pts.copy()
    length = float(np.hypot(*(pts[-1] - pts[0])))
    k = int(np.clip(round(length / spacing_px), 2, max_samples))
    k = min(k, len(pts))
    bins = np.minimum((np.arange(len(pts)) * k) // len(pts), k - 1)
    cnt = np.bincount(bins, minlength=k)
    return np.stack([np.bincount(bins, weights=pts[:, i], minlength=k) / cnt for i in (0, 1)], axis=1)


def detection_samples(D: Detections, i: int, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """The points (K, 2) photo px a 2D line made from segment ``i`` carries: its two ends, and between them the
    means of runs of its edge points (:func:`line_samples`; at most ``max_samples`` in all). Along a curved
    (distorted) edge they follow the curve."""
    inner = line_samples(D.samples(i), max_samples - 2, spacing_px)
    return np.concatenate([D.p1[i][None], inner, D.p2[i][None]])
