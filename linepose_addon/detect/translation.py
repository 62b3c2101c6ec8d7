# SPDX-License-Identifier: GPL-3.0-or-later
"""Translation from three lines (step 2 of :func:`.align.align_pose`, pure NumPy).

With R known, a 3D line seen as an image line (back-projected plane normal n) says n · (R X + t) = 0: one
equation linear in t, so three lines that are not parallel fix t. Candidates of a seen model edge are the
segments pointing at its vanishing point (``max_angle_deg``) within ``search_px``; hypotheses take three of the
most distinctive long edges (the fewest candidates: an outline against the sky has one or two, a facade line one
per course) with a few candidates each; all are scored at once by the edges they explain (a candidate within
``inlier_px`` at both ends), each edge weighted by how rarely any hypothesis explains it; the best few are judged
with the segments' extent too (the consensus), and the winner is refined by least squares.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...solver import Intrinsics
from .align_options import AlignOptions
from .records import Detections
from .visibility import project

__all__ = ("TranslationFit", "translation_search")


@dataclass
class _Candidates:
    """Candidate (model piece, segment) pairs, grouped by piece: rows of the linear residual model.

    piece (P,), seg (P,), weight (P,); g (P, 2, 3), c (P, 2): the residuals (px) of the piece's two ends from
    the segment's line are ``c + g @ t``.
    """

    piece: np.ndarray
    seg: np.ndarray
    weight: np.ndarray
    g: np.ndarray
    c: np.ndarray


def _candidates(D: Detections, ends: np.ndarray, R, t, K: Intrinsics, opts: AlignOptions,
                vanishing: bool = True) -> _Candidates:
    """Every segment near each seen piece (``ends`` (P, 2, 3) world) at (R, t) that points at its vanishing
    point (``vanishing``) or is parallel to its projection."""
    q, z = project(R, t, K, ends)                               # (P, 2, 2), (P, 2)
    dq = q[:, 1] - q[:, 0]
    lq = np.maximum(np.hypot(dq[:, 0], dq[:, 1]), 1e-9)
    uq = dq / lq[:, None]
    nq = np.stack([-uq[:, 1], uq[:, 0]], axis=1)
    use = np.nonzero(D.length >= opts.min_segment_px)[0]
    us = (D.p2[use] - D.p1[use]) / D.length[use, None]
    if vanishing:
        # a candidate points at the piece's vanishing point (K R d: exact once R is, wherever t puts the line)
        d3 = ends[:, 1] - ends[:, 0]
        vp = (K.K @ R @ d3.T).T                                    # (P, 3)
        ms = 0.5 * (D.p1[use] + D.p2[use])
        to_vp = vp[:, None, :2] - ms[None] * vp[:, None, 2:3]     # (P, S, 2)
        sin = np.abs(us[None, :, 0] * to_vp[..., 1] - us[None, :, 1] * to_vp[..., 0])
        sin /= np.maximum(np.linalg.norm(to_vp, axis=2), 1e-12)
        pi, sj = np.nonzero(sin <= np.sin(np.radians(opts.max_angle_deg)))
    else:
        # a candidate is parallel to the piece as projected now
        pi, sj = np.nonzero(np.abs(uq @ us.T) >= np.cos(np.radians(opts.max_projected_angle_deg)))
    s = use[sj]
    mid = 0.5 * (D.p1[s] + D.p2[s]) - q[pi, 0]
    off = np.abs(np.einsum("ij,ij->i", mid, nq[pi]))
    along = np.einsum("ij,ij->i", mid, uq[pi])
    ok = (off <= opts.search_px) & (along >= -opts.search_px) & (along <= lq[pi] + opts.search_px)
    pi, s = pi[ok], s[ok]
    weight = np.minimum(D.length[s], lq[pi]) * np.minimum(D.contrast[s], 0.5)
    # keep the strongest candidates_per_line of each piece
    order = np.lexsort((-weight, pi))
    pi, s, weight = pi[order], s[order], weight[order]
    start = np.concatenate([[True], pi[1:] != pi[:-1]])
    rank = np.arange(len(pi)) - np.maximum.accumulate(np.where(start, np.arange(len(pi)), 0))
    keep = rank < opts.candidates_per_line
    pi, s, weight = pi[keep], s[keep], weight[keep]
    # the segment's image line l (a·x + b·y + c = 0, |(a, b)| = 1) back-projected: n = Kᵀ l
    d = D.p2[s] - D.p1[s]
    a, b = -d[:, 1] / D.length[s], d[:, 0] / D.length[s]
    lc = -(a * D.p1[s, 0] + b * D.p1[s, 1])
    n = np.stack([a, b, lc], axis=1) @ K.K                     # (P, 3)
    X = ends[pi]                                               # (P, 2, 3)
    zz = np.maximum(z[pi], 1e-6)
    g = n[:, None, :] / zz[..., None]
    c = np.einsum("pj,pkj->pk", n, X @ R.T) / zz
    return _Candidates(pi, s, weight, g, c)


def _grid_hits(C: _Candidates, starts: np.ndarray, T: np.ndarray, tol: float) -> np.ndarray:
    """(pieces with candidates, H) bool: whether each translation T (H, 3) puts one of the piece's candidates
    within ``tol`` px of it at both ends (the linear residuals ``c + g · t``, in single precision: the
    tolerance is a pixel or more)."""
    out = np.zeros((len(starts), len(T)), dtype=bool)
    g1, g2 = C.g[:, 0].astype(np.float32), C.g[:, 1].astype(np.float32)
    c1, c2 = C.c[:, 0:1].astype(np.float32), C.c[:, 1:2].astype(np.float32)
    for k in range(0, len(T), 2048):
        Tk = T[k:k + 2048].T.astype(np.float32)
        r1 = g1 @ Tk
        r1 += c1
        ok = np.abs(r1, out=r1) <= tol
        r2 = g2 @ Tk
        r2 += c2
        ok &= np.abs(r2, out=r2) <= tol
        out[:, k:k + 2048] = np.logical_or.reduceat(ok, starts, axis=0)
    return out


def _informative_support(hits: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(H,) support of each hypothesis, each piece weighted by how rarely it is explained: a piece that some
    candidate explains almost everywhere (a facade line among its courses) tells nothing, one that is explained
    in few places (an outline against the sky) tells much: weight w · log(1 / share of hypotheses it explains)."""
    share = np.maximum(hits.mean(axis=1), 1.0 / max(hits.shape[1], 1))
    return (w * np.log(1.0 / share)) @ hits


def _triplets(C: _Candidates, starts: np.ndarray, length: np.ndarray,
              opts: AlignOptions) -> tuple[np.ndarray, np.ndarray]:
    """(hypotheses (H, 3) candidate indices, their count) from the most distinctive pieces: those at least
    ``hypothesis_min_px`` long (``length`` (pieces with candidates,)) with the fewest candidates, each with its
    ``hypothesis_candidates`` strongest, in triples whose lines fix t."""
    counts = np.diff(np.concatenate([starts, [len(C.piece)]]))
    long_enough = np.nonzero(length >= opts.hypothesis_min_px)[0]
    pieces = long_enough[np.argsort(counts[long_enough], kind="stable")[:opts.hypothesis_lines]]
    g = C.g.mean(axis=1)
    gn = g / np.maximum(np.linalg.norm(g, axis=1), 1e-12)[:, None]
    rows = []
    for a in range(len(pieces)):
        for b in range(a + 1, len(pieces)):
            for c in range(b + 1, len(pieces)):
                trio = [starts[pieces[k]] for k in (a, b, c)]
                if abs(np.linalg.det(gn[trio])) < 0.05:          # the three lines leave t undetermined
                    continue
                sets = [np.arange(starts[pieces[k]], starts[pieces[k]] + min(counts[pieces[k]],
                                                                               opts.hypothesis_candidates))
                        for k in (a, b, c)]
                grid = np.stack(np.meshgrid(*sets, indexing="ij"), axis=-1).reshape(-1, 3)
                rows.append(grid)
    if not rows:
        return np.zeros((0, 3), dtype=np.int64), 0
    H = np.concatenate(rows)
    if len(H) > opts.max_hypotheses:
        H = H[np.random.default_rng(0).choice(len(H), opts.max_hypotheses, replace=False)]
    return H, len(H)


@dataclass(frozen=True)
class TranslationFit:
    """What :func:`translation_search` found."""

    translation: np.ndarray     #: (3,) t under the fixed rotation
    support: float              #: share of the seen model pieces it explains (weighted)
    hypotheses: int             #: hypotheses scored
    pieces: np.ndarray          #: (k,) the model pieces it explains
    segments: np.ndarray        #: (k,) the detected segments explaining them


def translation_search(D: Detections, ends: np.ndarray, R, t, K: Intrinsics, radius_m: float,
                       opts: AlignOptions | None = None, vanishing: bool = True) -> TranslationFit:
    """The translation (a :class:`TranslationFit`) under the
    fixed rotation R that explains the most seen model pieces (``ends`` (P, 2, 3) world), within ``radius_m``
    of t; ``vanishing`` chooses how candidates are found (see :func:`_candidates`).

    With R fixed, a candidate (piece, segment) says g · t = −c (linear in t), so three of them on lines that are
    not parallel fix t. Hypotheses come from the pieces with the fewest candidates (an outline against the sky
    has one or two; a facade line has one per course), each with its strongest few; every hypothesis is scored
    at once (a piece counts when a candidate lies within ``inlier_px`` at both ends, weighted by its projected
    length capped at 200 px and by how rarely it is explained, see :func:`_informative_support`); the best few
    are judged with the segments' extent too, and the winner is refined by least squares over the candidates it
    explains."""
    opts = opts or AlignOptions()
    t = np.asarray(t, dtype=float)
    C = _candidates(D, ends, R, t, K, opts, vanishing)
    none = np.zeros(0, dtype=np.int64)
    if not len(C.piece):
        return TranslationFit(t, 0.0, 0, none, none)
    q, _ = project(R, t, K, ends)
    w_piece = np.minimum(np.hypot(*(q[:, 1] - q[:, 0]).T), 200.0)
    starts = np.concatenate([[0], np.nonzero(np.diff(C.piece))[0] + 1])
    H, n = _triplets(C, starts, w_piece[C.piece[starts]], opts)
    if not n:
        return TranslationFit(t, 0.0, 0, none, none)
    g = C.g.mean(axis=1)
    rhs = -C.c.mean(axis=1)
    A = g[H]
    ok = np.abs(np.linalg.det(A)) > 1e-9 * np.prod(np.linalg.norm(A, axis=2), axis=1)
    T = np.linalg.solve(A[ok], rhs[H][ok][..., None])[..., 0]
    T = T[np.linalg.norm(T - t, axis=1) <= radius_m]
    if not len(T):
        return TranslationFit(t, 0.0, n, none, none)
    sup = _informative_support(_grid_hits(C, starts, T, opts.inlier_px), w_piece[C.piece[starts]])
    # the best few distinct hypotheses, judged with the segments' extent too
    order = np.argsort(-sup)
    top = []
    for i in order:
        if all(np.linalg.norm(T[i] - T[j]) > 0.02 * radius_m for j in top):
            top.append(i)
        if len(top) >= opts.hypothesis_finalists:
            break
    scores, uses = _consensus(C, D, ends, R, T[top], K, opts)
    k = int(np.argmax(scores))
    centre, score, use = T[top[k]], scores[k:k + 1], uses[k]
    best = centre
    if len(use) >= 3:
        sw = np.sqrt(C.weight[use])
        cand = np.linalg.lstsq(g[use] * sw[:, None], rhs[use] * sw, rcond=None)[0]
        score2, use2 = _consensus(C, D, ends, R, cand[None], K, opts)
        if score2[0] >= score[0]:
            best, score, use = cand, score2, use2[0]
    return TranslationFit(best, float(score[0]), n, C.piece[use], C.seg[use])


def _consensus(C: _Candidates, D: Detections, ends: np.ndarray, R, T: np.ndarray, K: Intrinsics,
               opts: AlignOptions) -> tuple[np.ndarray, list]:
    """(score (H,), [candidate indices used (one per explained piece)] per hypothesis) of translations T (H, 3):
    the share of the seen pieces' length (each capped at 200 px) with a candidate within ``inlier_px`` at both
    ends that lies along the piece."""
    out, used = np.zeros(len(T)), []
    for h, th in enumerate(T):
        q, _ = project(R, th, K, ends)                          # (P, 2, 2)
        dq = q[:, 1] - q[:, 0]
        lq = np.maximum(np.hypot(dq[:, 0], dq[:, 1]), 1e-9)
        r = C.c + C.g @ th                                      # (M, 2)
        pi = C.piece
        u = dq[pi] / lq[pi, None]
        t1 = np.einsum("ij,ij->i", D.p1[C.seg] - q[pi, 0], u)
        t2 = np.einsum("ij,ij->i", D.p2[C.seg] - q[pi, 0], u)
        lo, hi = np.minimum(t1, t2), np.maximum(t1, t2)
        inside = np.clip(np.minimum(hi, lq[pi]) - np.maximum(lo, 0.0), 0.0, None) / np.maximum(hi - lo, 1e-9)
        ok = (np.abs(r).max(axis=1) <= opts.inlier_px) & (inside >= 0.5)
        w = np.minimum(lq, 200.0)
        hit = np.zeros(len(ends), dtype=bool)
        hit[pi[ok]] = True
        out[h] = w[hit].sum() / max(w.sum(), 1e-9)
        idx = np.nonzero(ok)[0]
        order = np.lexsort((np.abs(r[idx]).max(axis=1), pi[idx]))
        idx = idx[order]
        first = np.concatenate([[True], pi[idx][1:] != pi[idx][:-1]]) if len(idx) else np.zeros(0, bool)
        used.append(idx[first])
    return out, used
