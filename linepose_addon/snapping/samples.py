# SPDX-License-Identifier: GPL-3.0-or-later
"""The samples of a snapped line (:func:`edge_samples`, a 2D line's ``samples``), which the solver measures the
line by (issue 10): its ends, and between them the means of runs of its edge points, so that a line the lens curves
is measured along its curve, not along its chord."""

from __future__ import annotations

import numpy as np

__all__ = ("edge_samples",)


def edge_samples(points, q1, q2, *, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """The samples (K, 2) of a snapped line: its ends q1 first and q2 last, between them the means of the edge
    points (M, 2) in runs of equal length along q1-q2 (about ``spacing_px`` long, at most ``max_samples`` in
    all; runs without points are left out)."""
    P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    q1, q2 = np.asarray(q1, dtype=np.float64), np.asarray(q2, dtype=np.float64)
    d = q2 - q1
    length = float(np.hypot(*d))
    if length <= 0 or not len(P):
        return np.array([q1, q2])
    t = (P - q1) @ (d / length)
    inside = (t > 0.0) & (t < length)
    k = int(np.clip(round(length / spacing_px), 1, max_samples - 2))
    b = np.minimum((t[inside] / length * k).astype(int), k - 1)
    cnt = np.bincount(b, minlength=k)
    sums = np.stack([np.bincount(b, weights=P[inside, i], minlength=k) for i in (0, 1)], axis=1)
    return np.vstack([q1, sums[cnt > 0] / cnt[cnt > 0, None], q2])
