# SPDX-License-Identifier: GPL-3.0-or-later
"""Matching on a photo with a known lens: detections seen through a pinhole camera (pure NumPy).

Projection, the depth test, the gates, aligning a rough camera and the pose covariance (:mod:`.visibility`,
:mod:`.matching`, :mod:`.align`, :mod:`.grow`) are pinhole geometry: a straight model edge projects to a
straight image line. On a distorted photo they run in UNDISTORTED pixels: the detections' ends and points are
undistorted (:func:`pinhole_detections`) and the model edges projected with the same intrinsics without the
distortion (:func:`pinhole`). The solves go through the lens instead: the pairs' 2D lines are the detections'
samples in the photo's (distorted) pixels (:class:`LensLines`), and the solver applies the distortion. The photo
of a barrel lens shows more than its pinhole frame: the model edges are projected and depth-tested in a pinhole
frame grown to the photo's undistorted extent (:func:`pinhole_frame`), so edges near its border are matched too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...solver import Intrinsics
from ...solver.distortion import undistort
from .segments import Detections

__all__ = ("LensLines", "pinhole", "pinhole_detections", "pinhole_frame", "pinhole_lines", "undistort_or_keep")


def pinhole(K: Intrinsics) -> Intrinsics:
    """``K`` without its distortion (the same focal length and principal point)."""
    return K.with_distortion((0.0, 0.0, 0.0)) if K.has_distortion else K


def undistort_or_keep(K: Intrinsics | None, uv) -> np.ndarray:
    """Photo pixels (..., 2) in the undistorted pixels of ``K`` (``solver.distortion.undistort``), the rare point
    that has no pinhole point kept where it is; as given (a float array) when K is None or has no distortion."""
    uv = np.asarray(uv, dtype=float)
    if K is None or not K.has_distortion:
        return uv
    out = undistort(K, uv)
    return np.where(np.isfinite(out), out, uv)


def pinhole_detections(D: Detections, K: Intrinsics) -> Detections:
    """``D`` (photo pixels) in the undistorted pixels of ``K``: ends and points undistorted, lengths measured
    there; strength, contrast and the order stay. ``D`` itself when K has no distortion."""
    if not K.has_distortion:
        return D
    p1, p2 = undistort_or_keep(K, D.p1), undistort_or_keep(K, D.p2)
    pts = undistort_or_keep(K, D.points) if len(D.points) else D.points
    return Detections(p1, p2, D.strength, D.contrast, np.hypot(*(p2 - p1).T), D.rms_px, pts, D.offsets, D.shape,
                      D.seconds)


def pinhole_lines(K: Intrinsics, lines_2d) -> np.ndarray:
    """(N, 2, 2) the 2D lines' ends (N, 2, 2) photo px in undistorted pixels of ``K``."""
    L = np.asarray(lines_2d, dtype=float).reshape(-1, 2, 2)
    return undistort_or_keep(K, L) if len(L) else L


def pinhole_frame(K: Intrinsics, n: int = 64) -> tuple[Intrinsics, np.ndarray]:
    """(pinhole intrinsics whose frame holds the whole photo of ``K`` undistorted, offset (2,) of their pixels
    from those of :func:`pinhole` (K)): ``pinhole(K)`` and (0, 0) when the photo's undistorted extent lies inside
    its own frame (no distortion, or pincushion)."""
    W, H = K.width, K.height
    s = np.linspace(0.0, 1.0, n)
    border = np.concatenate([np.stack([s * W, np.zeros(n)], 1), np.stack([s * W, np.full(n, float(H))], 1),
                             np.stack([np.zeros(n), s * H], 1), np.stack([np.full(n, float(W)), s * H], 1)])
    u = undistort_or_keep(K, border)
    lo = np.floor(np.minimum(u.min(axis=0), 0.0))
    hi = np.ceil(np.maximum(u.max(axis=0), [W, H]))
    if not K.has_distortion or ((lo >= 0).all() and (hi <= [W, H]).all()):
        return pinhole(K), np.zeros(2)
    Kf = Intrinsics(int(hi[0] - lo[0]), int(hi[1] - lo[1]), K.fx, K.fy, K.cx - lo[0], K.cy - lo[1])
    return Kf, -lo


@dataclass(frozen=True)
class LensLines:
    """What a solve through the lens measures: the photo's intrinsics with their distortion, the samples (M_i, 2)
    photo px of every detection, and those of the fixed pairs' 2D lines (in their order)."""

    K: Intrinsics
    samples: list
    fixed: list = field(default_factory=list)

    def lines_2d(self, segments) -> list:
        """The 2D lines of a solve: the fixed pairs' samples, then those of the detections ``segments``."""
        return list(self.fixed) + [self.samples[int(s)] for s in segments]

    @property
    def frame(self) -> tuple[Intrinsics, np.ndarray]:
        """:func:`pinhole_frame` of the lens."""
        return pinhole_frame(self.K)
