# SPDX-License-Identifier: GPL-3.0-or-later
"""Splitting (step 3 of :mod:`.segments`): a chain is fitted by a total-least-squares line (:mod:`.fitting`);
a chain that strays from it by more than ``straight_px`` is split where it lies farthest from the chord between
its ends (Douglas–Peucker, all chains in one round), until every piece is straight. Chains still bent after
that (two edges crossing at a shallow angle) are linked again more strictly and split again."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .components import components
from .edges import EdgePoints
from .fitting import fit_lines, line_moments
from .linking import link_pairs
from .records import DetectOptions

__all__ = ("split_chains", "unbend_chains")


def _group_bounds(sorted_labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index, label) of each run of equal values in a sorted label array."""
    start = np.concatenate([[0], np.nonzero(np.diff(sorted_labels))[0] + 1])
    return start, sorted_labels[start]


def _straightness(xy: np.ndarray, labels: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position t (M,) of each point along its chain's TLS line, largest distance (n,) of a chain's points
    from that line)."""
    n = int(labels.max()) + 1
    c, d, _ = fit_lines(line_moments(labels, xy, w, n))
    lab = np.maximum(labels, 0)
    rel = xy - c[lab]
    t = np.einsum("ij,ij->i", rel, d[lab])
    r = np.abs(rel[:, 0] * d[lab, 1] - rel[:, 1] * d[lab, 0])
    r[labels < 0] = 0.0
    worst = np.zeros(n)
    np.maximum.at(worst, lab, r)
    return t, worst


def _split_round(xy: np.ndarray, labels: np.ndarray, w: np.ndarray, straight_px: float) -> tuple[np.ndarray, bool]:
    """One Douglas–Peucker round over every chain that strays more than ``straight_px`` from its TLS line."""
    n = int(labels.max()) + 1
    t, worst = _straightness(xy, labels, w)
    lab = np.maximum(labels, 0)
    bad = worst > straight_px
    pts = np.nonzero((labels >= 0) & bad[lab])[0]
    if not len(pts):
        return labels, False
    order = pts[np.lexsort((t[pts], labels[pts]))]
    start, glab = _group_bounds(labels[order])
    end = np.concatenate([start[1:], [len(order)]]) - 1
    a, b = xy[order[start]], xy[order[end]]
    chord = b - a
    ln = np.maximum(np.hypot(chord[:, 0], chord[:, 1]), 1e-9)
    g = np.repeat(np.arange(len(start)), end - start + 1)
    rel = xy[order] - a[g]
    dist = np.abs(rel[:, 0] * chord[g, 1] - rel[:, 1] * chord[g, 0]) / ln[g]
    # the farthest point from the chord of each chain; the chain's points after it get a new label
    gmax = np.maximum.reduceat(dist, start)
    is_far = dist >= gmax[g]
    pos = np.arange(len(order))
    first_far = np.full(len(start), len(order))
    np.minimum.at(first_far, g[is_far], pos[is_far])
    cut = np.clip(first_far, start + 1, end)          # never an empty side
    new = labels.copy()
    after = pos >= cut[g]
    new[order[after]] = n + g[after]
    return new, True


def split_chains(ep: EdgePoints, labels: np.ndarray, opts: DetectOptions) -> np.ndarray:
    """Chain labels (M,) of ``ep`` split in Douglas–Peucker rounds (at most ``max_split_rounds``) until every
    chain is straight within ``straight_px``; labels renumbered 0..n−1."""
    for _ in range(opts.max_split_rounds):
        labels, changed = _split_round(ep.xy, labels, ep.strength, opts.straight_px)
        if not changed:
            break
        _, labels = np.unique(labels, return_inverse=True)
    return labels


def unbend_chains(ep: EdgePoints, linked: EdgePoints, labels: np.ndarray, opts: DetectOptions) -> np.ndarray:
    """The chains still bent after splitting (two edges crossing at a shallow angle, linked where they cross,
    form an X whose every stretch along its line holds both arms) linked again with a third of the link angle
    and split again; what is still bent then is left out (one label per point: too short to be kept)."""
    _, worst = _straightness(ep.xy, labels, ep.strength)
    bent = worst > opts.straight_px
    if not bent.any():
        return labels
    idx = np.nonzero(bent[labels])[0]
    strict = replace(opts, link_angle_deg=opts.link_angle_deg / 3.0)
    a, b = link_pairs(linked.take(idx), strict)
    new = labels.copy()
    new[idx] = int(labels.max()) + 1 + components(len(idx), a, b)
    _, new = np.unique(new, return_inverse=True)
    new = split_chains(ep, new, opts)
    _, worst = _straightness(ep.xy, new, ep.strength)
    still = np.nonzero(worst[new] > opts.straight_px)[0]
    new[still] = int(new.max()) + 1 + np.arange(len(still))
    return np.unique(new, return_inverse=True)[1]
