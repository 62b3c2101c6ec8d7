# SPDX-License-Identifier: GPL-3.0-or-later
"""The plain types of line detection: its options (:class:`DetectOptions`) and its result (:class:`Detections`,
straight edge segments of an image, strongest first, each with its edge points)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...solver import Intrinsics

__all__ = ("DetectOptions", "Detections")

@dataclass(frozen=True)
class DetectOptions:
    """Tuning of :func:`.segments.detect_segments`; the defaults are what ``headless.detect_lines`` uses."""

    sigma: float = 1.0              #: σ of the Gaussian derivative, px
    min_contrast: float = 0.02      #: smallest intensity step (0..1, linear) that is an edge
    min_length_px: float = 12.0     #: shortest segment kept, px
    link_angle_deg: float = 12.0    #: largest turn between linked neighbouring edge points
    link_offset_px: float = 0.75    #: how far a neighbour may lie off a point's edge line, px
    straight_px: float = 1.0        #: largest distance of a segment's points from its line, px
    merge_angle_deg: float = 2.0    #: largest angle between two pieces joined into one segment
    merge_offset_px: float = 1.0    #: how far a piece's ends may lie off the other's line, px
    merge_gap_px: float = 16.0      #: largest gap bridged between two pieces of one line, px
    max_split_rounds: int = 16      #: rounds of Douglas–Peucker splitting


@dataclass(frozen=True)
class Detections:
    """Straight edge segments of an image, strongest first.

    p1, p2 (N, 2): end points, px (on the fitted line, at the first and last edge point).
    strength (N,): sum of the gradient magnitudes of the segment's edge points (≈ contrast × length).
    contrast (N,): mean intensity step across the segment (0..1).
    length (N,): |p2 − p1|, px. rms_px (N,): RMS distance of the edge points from the line.
    points (P, 2): the edge points of all segments, segment after segment, ordered from p1 to p2.
    offsets (N + 1,): segment i owns ``points[offsets[i]:offsets[i + 1]]``.
    shape: (H, W) of the image.
    lens: the intrinsics whose undistorted pixels the segments are straight in (None: straight as found).
    """

    p1: np.ndarray
    p2: np.ndarray
    strength: np.ndarray
    contrast: np.ndarray
    length: np.ndarray
    rms_px: np.ndarray
    points: np.ndarray
    offsets: np.ndarray
    shape: tuple = (0, 0)
    seconds: float = field(default=0.0, compare=False)
    lens: Intrinsics | None = None

    def __len__(self) -> int:
        return len(self.p1)

    def samples(self, i: int) -> np.ndarray:
        """(M, 2) edge points of segment ``i``, ordered from p1 to p2."""
        return self.points[self.offsets[i]:self.offsets[i + 1]]

    @property
    def segments(self) -> np.ndarray:
        """(N, 2, 2) end points."""
        return np.stack([self.p1, self.p2], axis=1)

    def take(self, keep) -> Detections:
        """The segments selected by ``keep`` (bool mask or indices), in that order."""
        idx = np.arange(len(self))[keep]
        counts = np.diff(self.offsets)[idx]
        starts = self.offsets[idx]
        gather = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(counts.sum())
        return Detections(self.p1[idx], self.p2[idx], self.strength[idx], self.contrast[idx], self.length[idx],
                          self.rms_px[idx], self.points[gather.astype(np.int64)],
                          np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), self.shape, self.seconds,
                          self.lens)

    @classmethod
    def empty(cls, shape) -> Detections:
        """No segments in an image of ``shape`` (H, W)."""
        z2 = np.zeros((0, 2))
        return cls(z2, z2, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), z2, np.zeros(1, dtype=np.int64),
                   tuple(shape))
