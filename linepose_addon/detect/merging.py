# SPDX-License-Identifier: GPL-3.0-or-later
"""Merging (step 4 of :mod:`.segments`): straight pieces on one line (angle within ``merge_angle_deg``, each end
within ``merge_offset_px`` of the other's line) that overlap or are separated by a gap up to ``merge_gap_px``
(e.g. where the two sides of an edge have the same colour for a while) are joined; joined groups are refitted
from their summed moments and stay apart when the group is not straight."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .components import components
from .fitting import fit_lines, line_moments
from .records import DetectOptions

__all__ = ("Pieces", "merge_groups", "pieces_of")


@dataclass
class Pieces:
    """Straight pieces: moments (n, 6) and the end points along their own lines."""

    mom: np.ndarray
    c: np.ndarray
    d: np.ndarray
    t0: np.ndarray
    t1: np.ndarray

    @property
    def ends(self) -> tuple[np.ndarray, np.ndarray]:
        return self.c + self.t0[:, None] * self.d, self.c + self.t1[:, None] * self.d


def pieces_of(xy: np.ndarray, labels: np.ndarray, w: np.ndarray, n: int) -> Pieces:
    """The ``n`` straight pieces of points ``xy`` (M, 2) labelled 0..n−1, weighted by ``w`` (M,)."""
    mom = line_moments(labels, xy, w, n)
    c, d, _ = fit_lines(mom)
    t = np.einsum("ij,ij->i", xy - c[labels], d[labels])
    t0 = np.full(n, np.inf)
    t1 = np.full(n, -np.inf)
    np.minimum.at(t0, labels, t)
    np.maximum.at(t1, labels, t)
    return Pieces(mom, c, d, t0, t1)


def _cell_pairs(cell: np.ndarray, shift: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), i ≠ j, with ``cell[j] == cell[i] + shift`` (i < j when shift is 0), via a sort."""
    order = np.argsort(cell, kind="stable")
    sc = cell[order]
    lo = np.searchsorted(sc, sc + shift, side="left")
    hi = np.searchsorted(sc, sc + shift, side="right")
    if shift == 0:
        lo = np.arange(len(sc)) + 1
    cnt = np.maximum(hi - lo, 0)
    i = np.repeat(np.arange(len(sc)), cnt)
    k = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return order[i], order[lo[i] + k]


def _candidate_pairs(angle: np.ndarray, centre: np.ndarray, lengths: np.ndarray, max_diff: float,
                     gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) of pieces whose angles (mod π) differ by at most about ``max_diff`` (radians) and whose
    lines lie close: each piece goes into a cell of (angle, offset of its line) in two grids whose angle bins
    (2 ``max_diff`` wide) are shifted by half a bin, so two nearly parallel pieces share a bin in one of them;
    offsets are measured across the bin's middle direction in bins as wide as the largest drift that direction
    allows between two pieces that could be joined."""
    n = len(angle)
    if n < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    w = 2.0 * max_diff
    nb = int(np.ceil(np.pi / w))
    reach = float(np.max(lengths, initial=0.0)) + gap
    rho_w = max(4.0, reach * np.sin(w) + 2.0)
    out_i, out_j = [], []
    for half in (0.0, 0.5):
        ab = np.floor(angle / w + half).astype(np.int64)
        th = (ab + 0.5 - half) * w
        ab %= nb
        rho = -np.sin(th) * centre[:, 0] + np.cos(th) * centre[:, 1]
        rb = np.floor(rho / rho_w).astype(np.int64)
        rb -= rb.min()
        cell = ab * (int(rb.max()) + 2) + rb
        for shift in (0, 1):
            i, j = _cell_pairs(cell, shift)
            out_i.append(i)
            out_j.append(j)
    i, j = np.concatenate(out_i), np.concatenate(out_j)
    key = np.unique(np.minimum(i, j) * n + np.maximum(i, j))
    return key // n, key % n


def merge_groups(P: Pieces, opts: DetectOptions) -> np.ndarray:
    """Group label (n,) of each piece after joining collinear neighbours (a piece alone keeps its own)."""
    n = len(P.c)
    angle = np.mod(np.arctan2(P.d[:, 1], P.d[:, 0]), np.pi)
    i, j = _candidate_pairs(angle, P.c, P.t1 - P.t0, np.radians(opts.merge_angle_deg), opts.merge_gap_px)
    keep = np.abs(np.sin(angle[i] - angle[j])) <= np.sin(np.radians(opts.merge_angle_deg))
    i, j = i[keep], j[keep]
    e1, e2 = P.ends
    nrm = np.stack([-P.d[:, 1], P.d[:, 0]], axis=1)

    def off(k, m):  # largest distance of the ends of pieces m from the lines of pieces k
        a = np.abs(np.einsum("ij,ij->i", e1[m] - P.c[k], nrm[k]))
        b = np.abs(np.einsum("ij,ij->i", e2[m] - P.c[k], nrm[k]))
        return np.maximum(a, b)

    ok = (off(i, j) <= opts.merge_offset_px) & (off(j, i) <= opts.merge_offset_px)
    i, j = i[ok], j[ok]
    # gap along piece i's direction between the two intervals
    tj1 = np.einsum("ij,ij->i", e1[j] - P.c[i], P.d[i])
    tj2 = np.einsum("ij,ij->i", e2[j] - P.c[i], P.d[i])
    lo, hi = np.minimum(tj1, tj2), np.maximum(tj1, tj2)
    gap = np.maximum(lo - P.t1[i], P.t0[i] - hi)
    ok = gap <= opts.merge_gap_px
    groups = components(n, i[ok], j[ok])
    # a joined group must itself be straight; otherwise its pieces stay apart
    m = int(groups.max()) + 1 if n else 0
    mom = np.zeros((m, 6))
    np.add.at(mom, groups, P.mom)
    c, d, _ = fit_lines(mom)
    nrm_g = np.stack([-d[:, 1], d[:, 0]], axis=1)
    dev = np.maximum(np.abs(np.einsum("ij,ij->i", e1 - c[groups], nrm_g[groups])),
                     np.abs(np.einsum("ij,ij->i", e2 - c[groups], nrm_g[groups])))
    worst = np.zeros(m)
    np.maximum.at(worst, groups, dev)
    bent = worst[groups] > opts.straight_px
    return np.where(bent, m + np.arange(n), groups)
