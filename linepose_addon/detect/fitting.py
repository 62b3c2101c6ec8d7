# SPDX-License-Identifier: GPL-3.0-or-later
"""Total-least-squares lines of labelled point sets from their weighted moments, summed with ``np.bincount``
(moments add, so joined sets are refitted from their parts' sums). Shared by splitting, merging and the
record."""

from __future__ import annotations

import numpy as np

__all__ = ("fit_lines", "line_moments")


def line_moments(labels: np.ndarray, xy: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """(n, 6) weighted moments [Σw, Σwx, Σwy, Σwxx, Σwxy, Σwyy] per label (labels < 0 left out)."""
    ok = labels >= 0
    lab, x, y, ww = labels[ok], xy[ok, 0], xy[ok, 1], w[ok]
    cols = (ww, ww * x, ww * y, ww * x * x, ww * x * y, ww * y * y)
    return np.stack([np.bincount(lab, weights=v, minlength=n) for v in cols], axis=1)


def fit_lines(mom: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centroid (n, 2), unit direction (n, 2), mean squared distance from the line (n,)) of the TLS lines of
    the moments ``mom`` (n, 6)."""
    sw = np.maximum(mom[:, 0], 1e-300)
    cx, cy = mom[:, 1] / sw, mom[:, 2] / sw
    sxx = mom[:, 3] / sw - cx * cx
    sxy = mom[:, 4] / sw - cx * cy
    syy = mom[:, 5] / sw - cy * cy
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    half = 0.5 * (sxx + syy)
    lam_min = half - np.sqrt(np.maximum(0.25 * (sxx - syy) ** 2 + sxy * sxy, 0.0))
    return np.stack([cx, cy], axis=1), d, np.maximum(lam_min, 0.0)
