# SPDX-License-Identifier: GPL-3.0-or-later
"""The record (step 5 of :mod:`.segments`): each group of labelled edge points becomes a segment on its fitted
line, oriented left to right; segments shorter than ``min_length_px`` are dropped and the rest ranked by
strength (the sum of the gradient magnitudes of their points: contrast times length). With a lens the record is
put back into photo (distorted) pixels: the ends are the fitted line's ends distorted back, ``points`` are the
edge points as found, ``length`` the distance between the distorted ends; ``rms_px`` is measured in undistorted
pixels."""

from __future__ import annotations

import numpy as np

from ...solver import Intrinsics
from ...solver.distortion import distort
from .edges import EdgePoints
from .fitting import fit_lines, line_moments
from .records import Detections, DetectOptions

__all__ = ("ranked_segments",)


def ranked_segments(ep: EdgePoints, labels: np.ndarray, opts: DetectOptions, lens: Intrinsics | None = None,
                    photo_xy: np.ndarray | None = None) -> Detections:
    """The segments of the labelled points (fitted in ``ep.xy``); with a ``lens``, ``ep.xy`` are undistorted and
    ``photo_xy`` the same points as found: the record is put back into photo pixels (module docstring)."""
    keep = labels >= 0
    xy, w, lab = ep.xy[keep], ep.strength[keep], labels[keep]
    if not len(lab):
        return Detections.empty(ep.shape)
    _, lab = np.unique(lab, return_inverse=True)
    n = int(lab.max()) + 1
    mom = line_moments(lab, xy, w, n)
    c, d, msd = fit_lines(mom)
    # orient every segment left to right (top to bottom when vertical)
    flip = (d[:, 0] < -1e-9) | ((np.abs(d[:, 0]) <= 1e-9) & (d[:, 1] < 0))
    d[flip] *= -1.0
    t = np.einsum("ij,ij->i", xy - c[lab], d[lab])
    t0 = np.full(n, np.inf)
    t1 = np.full(n, -np.inf)
    np.minimum.at(t0, lab, t)
    np.maximum.at(t1, lab, t)
    length = t1 - t0
    e1, e2 = c + t0[:, None] * d, c + t1[:, None] * d
    if lens is not None:
        e1, e2 = distort(lens, e1), distort(lens, e2)
        length = np.hypot(*(e2 - e1).T)
        xy = photo_xy[keep]
    cnt = np.bincount(lab, minlength=n)
    strength = np.bincount(lab, weights=w, minlength=n)
    good = (length >= opts.min_length_px) & (cnt >= 0.5 * length)
    rank = np.argsort(-strength[good], kind="stable")
    sel = np.nonzero(good)[0][rank]
    new_of = np.full(n, -1)
    new_of[sel] = np.arange(len(sel))
    pl = new_of[lab]
    use = pl >= 0
    order = np.lexsort((t[use], pl[use]))
    pts = xy[use][order]
    counts = np.bincount(pl[use], minlength=len(sel))
    peak = np.sqrt(2.0 * np.pi) * opts.sigma          # gradient peak -> step height
    return Detections(
        p1=e1[sel], p2=e2[sel], strength=strength[sel],
        contrast=strength[sel] / np.maximum(cnt[sel], 1) * peak, length=length[sel],
        rms_px=np.sqrt(msd[sel]), points=pts, offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        shape=tuple(ep.shape), lens=lens)
