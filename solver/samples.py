"""Image samples along the edges of N lines: M_i ≥ 2 pixels per line (the first and last are its ends), stored
flat, line by line, for vectorised residuals.

Conventions as in :mod:`solver.types`; the samples of a photo are in its (distorted) pixels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class LineSamples(NamedTuple):
    """The samples of N lines: ``uv`` (S, 2) pixels, line by line; ``line`` (S,) the line of each sample;
    ``counts`` (N,) M_i ≥ 2; ``first`` (N,) the index in ``uv`` of each line's first sample."""

    uv: np.ndarray
    line: np.ndarray
    counts: np.ndarray
    first: np.ndarray

    @classmethod
    def from_arrays(cls, arrays) -> LineSamples:
        """From a sequence of N arrays (M_i, 2) (validated already)."""
        counts = np.array([len(a) for a in arrays], dtype=np.intp)
        uv = np.concatenate(arrays).reshape(-1, 2) if len(arrays) else np.zeros((0, 2))
        return cls._of(uv, counts)

    @classmethod
    def from_endpoints(cls, lines_2d: np.ndarray) -> LineSamples:
        """Two samples per line from endpoints (N, 2, 2)."""
        return cls._of(lines_2d.reshape(-1, 2), np.full(len(lines_2d), 2, dtype=np.intp))

    @classmethod
    def _of(cls, uv: np.ndarray, counts: np.ndarray) -> LineSamples:
        first = np.zeros(len(counts), dtype=np.intp)
        if len(counts):
            first[1:] = np.cumsum(counts)[:-1]
        return cls(uv, np.repeat(np.arange(len(counts)), counts), counts, first)

    @property
    def n(self) -> int:
        return len(self.counts)

    @property
    def last(self) -> np.ndarray:
        """(N,) the index of each line's last sample."""
        return self.first + self.counts - 1

    def with_uv(self, uv: np.ndarray) -> LineSamples:
        """The same lines with the samples moved to ``uv`` (S, 2) (e.g. undistorted)."""
        return self._replace(uv=uv)

    def select(self, mask: np.ndarray) -> LineSamples:
        """The samples of the lines selected by ``mask`` (N,) bool."""
        return LineSamples._of(self.uv[mask[self.line]], self.counts[mask])

    def arrays(self) -> list[np.ndarray]:
        """The samples as N arrays (M_i, 2)."""
        return np.split(self.uv, self.first[1:])

    def ends(self) -> np.ndarray:
        """(N, 2, 2) each line's first and last sample."""
        return np.stack([self.uv[self.first], self.uv[self.last]], axis=1)

    def rms(self, d: np.ndarray) -> np.ndarray:
        """Per-line RMS (N,) of per-sample values d (S,) (or (H, S) -> (H, N))."""
        d = np.asarray(d)
        sq = np.add.reduceat(d * d, self.first, axis=-1) if self.n else np.zeros(d.shape[:-1] + (0,))
        return np.sqrt(sq / self.counts)

    def chords(self) -> np.ndarray:
        """(N, 2, 2) for each line the total-least-squares line through its samples, from the foot of its first
        sample to that of its last (the two samples themselves for a two-point line)."""
        if not self.n:
            return np.zeros((0, 2, 2))
        c = self.counts
        mean = np.add.reduceat(self.uv, self.first, axis=0) / c[:, None]
        q = self.uv - mean[self.line]
        sxx = np.add.reduceat(q[:, 0] * q[:, 0], self.first)
        sxy = np.add.reduceat(q[:, 0] * q[:, 1], self.first)
        syy = np.add.reduceat(q[:, 1] * q[:, 1], self.first)
        theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)                 # the direction of the largest spread
        d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        ends = self.ends() - mean[:, None]
        along = np.einsum("nkj,nj->nk", ends, d)
        out = mean[:, None] + along[:, :, None] * d[:, None]
        two = c == 2
        out[two] = self.ends()[two]
        return out
