# SPDX-License-Identifier: GPL-3.0-or-later
"""The outcome of a snap (:class:`SnapResult`), and the segment kept as drawn (:func:`kept`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bow import Bow

__all__ = ("SnapResult", "kept")


@dataclass(frozen=True)
class SnapResult:
    """Outcome of :func:`refine_segment`.

    p1, p2: (2,) float pixel coordinates (snapped, or as drawn when ``snapped`` is False).
    snapped: whether an edge was found and used. reason: a short readable explanation.
    fit_rms_px: RMS distance of the inlier edge points from the fitted line (0 when not snapped).
    n_points: number of inlier edge points used. shift_px: (2,) distance each endpoint moved.
    bow: the edge points' curvature along the fitted line (:class:`Bow`; ``reason`` mentions a significant one;
    through a lens: what is left of it once undistorted).
    samples: (K, 2) photo pixels along the edge, p1 first and p2 last, the means of the inlier edge points in
    between (:func:`.samples.edge_samples`; a 2D line's ``samples``); None when not snapped.
    """

    p1: np.ndarray
    p2: np.ndarray
    snapped: bool
    reason: str
    fit_rms_px: float = 0.0
    n_points: int = 0
    shift_px: tuple = (0.0, 0.0)
    bow: Bow | None = None      # curvature of the edge points along the line (None: not enough points)
    samples: np.ndarray | None = None


def kept(p1, p2, reason, bow=None):
    """The segment as drawn, not snapped, with the reason."""
    return SnapResult(p1.copy(), p2.copy(), False, reason, bow=bow)
