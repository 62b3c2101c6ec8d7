# SPDX-License-Identifier: GPL-3.0-or-later
"""Projected model lines matched with detected segments: angle, distance and overlap (pure NumPy).

For each seen piece of a 3D line (:mod:`.visibility`) a detected segment is a candidate when both its ends lie
within the piece's gate (``gate_sigmas`` times the predicted 1-σ position error of the projected line at that
point, plus ``gate_px``), its direction is within ``max_angle_deg`` of the projected line's, and most of it
(``min_overlap``) lies along the piece. Its score is its length along the piece times its contrast, weighted
by the distance (Gaussian of the distance in gate units). Each segment goes to its best piece only; each 3D line
then keeps its best segment and every other one collinear with it (an edge broken by an occluder or by
texture); a line for which a segment off that line scores nearly as well (``ambiguity``) is left out: it is
not clear which edge it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .segments import Detections
from .visibility import VisibleLines

__all__ = ("MatchOptions", "Matches", "match_lines")


@dataclass(frozen=True)
class MatchOptions:
    """Tuning of :func:`match_lines`."""

    gate_sigmas: float = 3.0        #: gate half-width in predicted σ of the line's position
    gate_px: float = 1.5            #: plus this, px (the detections' own error and the model's)
    max_gate_px: float = 60.0       #: no gate wider than this, px
    max_angle_deg: float = 4.0      #: largest angle between a segment and the projected line
    min_overlap: float = 0.7        #: share of a segment's length that must lie along the seen piece
    collinear_px: float = 1.2       #: a second segment of a line lies this close to the best one's line, px
    ambiguity: float = 0.6          #: a line is left out when a segment off its best one scores this much
    min_length_px: float = 15.0     #: shortest segment matched, px


@dataclass(frozen=True)
class Matches:
    """Matched pairs, best first.

    line (M,): 3D line index; segment (M,): detection index; score (M,): the match score (higher is better);
    distance_px (M,): RMS distance of the segment's ends from the projected line; gate_px (M,): the gate it
    passed; rank (M,): 0 for the line's best segment, 1, 2, … for the collinear others.
    ambiguous (A,): 3D lines left out as ambiguous.
    """

    line: np.ndarray
    segment: np.ndarray
    score: np.ndarray
    distance_px: np.ndarray
    gate_px: np.ndarray
    rank: np.ndarray
    ambiguous: np.ndarray

    def __len__(self) -> int:
        return len(self.line)


def _candidates(V: VisibleLines, D: Detections, sigma: np.ndarray, opts: MatchOptions):
    """(piece, segment, score, distance, gate) of every piece–segment pair that passes the gates."""
    if not len(V) or not len(D):
        return (np.zeros(0, np.int64),) * 2 + (np.zeros(0),) * 3
    dv = V.q2 - V.q1
    lv = np.maximum(np.hypot(dv[:, 0], dv[:, 1]), 1e-9)
    u = dv / lv[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    usable = D.length >= opts.min_length_px
    seg = np.nonzero(usable)[0]
    ds = D.p2[seg] - D.p1[seg]
    us = ds / np.maximum(D.length[seg], 1e-9)[:, None]
    cos_min = np.cos(np.radians(opts.max_angle_deg))
    # angle test on all pairs at once (P x S booleans), then the rest on the survivors only
    cosang = np.abs(u @ us.T)
    pi, sj = np.nonzero(cosang >= cos_min)
    s = seg[sj]
    a1, a2 = D.p1[s] - V.q1[pi], D.p2[s] - V.q1[pi]
    e1 = np.einsum("ij,ij->i", a1, n[pi])
    e2 = np.einsum("ij,ij->i", a2, n[pi])
    t1 = np.einsum("ij,ij->i", a1, u[pi]) / lv[pi]
    t2 = np.einsum("ij,ij->i", a2, u[pi]) / lv[pi]
    # the gate at each end, interpolated along the piece from the σ at its ends
    sg1 = sigma[pi, 0] + np.clip(t1, 0, 1) * (sigma[pi, 1] - sigma[pi, 0])
    sg2 = sigma[pi, 0] + np.clip(t2, 0, 1) * (sigma[pi, 1] - sigma[pi, 0])
    gate1 = np.minimum(opts.gate_sigmas * sg1 + opts.gate_px, opts.max_gate_px)
    gate2 = np.minimum(opts.gate_sigmas * sg2 + opts.gate_px, opts.max_gate_px)
    lo, hi = np.minimum(t1, t2), np.maximum(t1, t2)
    margin = np.maximum(gate1, gate2) / lv[pi]
    inside = np.clip(np.minimum(hi, 1.0 + margin) - np.maximum(lo, -margin), 0.0, None)
    overlap = inside / np.maximum(hi - lo, 1e-9)
    ok = (np.abs(e1) <= gate1) & (np.abs(e2) <= gate2) & (overlap >= opts.min_overlap)
    pi, s, e1, e2, gate1, gate2, overlap = (v[ok] for v in (pi, s, e1, e2, gate1, gate2, overlap))
    gate = 0.5 * (gate1 + gate2)
    dist = np.sqrt(0.5 * (e1 * e1 + e2 * e2))
    score = overlap * D.length[s] * D.contrast[s] * np.exp(-0.5 * (dist / (gate / opts.gate_sigmas)) ** 2)
    return pi, s, score, dist, gate


def _off_line(D: Detections, best: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Largest distance (px) of the ends of segments ``other`` from the lines of segments ``best``."""
    d = D.p2[best] - D.p1[best]
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(D.length[best], 1e-9)[:, None]
    e1 = np.abs(np.einsum("ij,ij->i", D.p1[other] - D.p1[best], n))
    e2 = np.abs(np.einsum("ij,ij->i", D.p2[other] - D.p1[best], n))
    return np.maximum(e1, e2)


def match_lines(V: VisibleLines, D: Detections, sigma: np.ndarray, opts: MatchOptions | None = None,
                exclude_segments=None) -> Matches:
    """Match seen pieces ``V`` with detections ``D`` (see the module docstring).

    sigma (P, 2): predicted 1-σ position error (px, across the line) of each piece's projected ends.
    exclude_segments: detection indices not to use (already paired).
    """
    opts = opts or MatchOptions()
    pi, s, score, dist, gate = _candidates(V, D, np.asarray(sigma, dtype=float).reshape(-1, 2), opts)
    if exclude_segments is not None and len(s):
        keep = ~np.isin(s, np.asarray(exclude_segments, dtype=np.int64))
        pi, s, score, dist, gate = pi[keep], s[keep], score[keep], dist[keep], gate[keep]
    line = V.line[pi] if len(pi) else np.zeros(0, np.int64)
    # each segment to its best line
    order = np.lexsort((-score, s))
    first = np.ones(len(order), dtype=bool)
    first[1:] = s[order][1:] != s[order][:-1]
    k = order[first]
    line, s, score, dist, gate = line[k], s[k], score[k], dist[k], gate[k]
    # each line: its best segment, then the ones collinear with it; ambiguous lines out
    order = np.lexsort((-score, line))
    line, s, score, dist, gate = line[order], s[order], score[order], dist[order], gate[order]
    start = np.ones(len(line), dtype=bool)
    start[1:] = line[1:] != line[:-1]
    head = np.maximum.accumulate(np.where(start, np.arange(len(line)), 0))
    best_s, best_score = s[head], score[head]
    off = _off_line(D, best_s, s)
    collinear = off <= opts.collinear_px
    rival = ~collinear & (score >= opts.ambiguity * best_score)
    bad_lines = np.unique(line[rival])
    keep = collinear & ~np.isin(line, bad_lines)
    line, s, score, dist, gate = (v[keep] for v in (line, s, score, dist, gate))
    start = np.ones(len(line), dtype=bool)
    start[1:] = line[1:] != line[:-1]
    rank = np.arange(len(line)) - np.maximum.accumulate(np.where(start, np.arange(len(line)), 0))
    best = np.argsort(-score, kind="stable")
    return Matches(line[best], s[best], score[best], dist[best], gate[best], rank[best], bad_lines)
