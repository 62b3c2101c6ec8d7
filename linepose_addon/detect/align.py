# SPDX-License-Identifier: GPL-3.0-or-later
"""A rough camera brought close to the photo before any pair is matched (pure NumPy).

A camera placed by hand can be several degrees and a tenth of its distance off: the model's edges then land tens
of pixels from their images, among the many parallel edges of a textured facade, where matching by distance
fails. The pose is corrected in two steps that each use what does not repeat:

1. **Rotation from vanishing points.** The model's main edge directions (3D) must meet, in the photo, at their
   vanishing points ``K R d``. Every detected segment votes for the direction whose vanishing point it points
   at — a facade's texture (courses, joints) is aligned with its edges, so it helps here instead of confusing —
   and the rotation is moved (Nelder–Mead over its three angles, with a tolerance that narrows from
   ``vp_tolerances_deg[0]`` to the last) to where the segments point at the vanishing points best. Translation
   does not move vanishing points, so this needs no correspondence at all.
2. **Translation from three lines.** With R known, a 3D line seen as an image line (back-projected plane
   normal n) says n · (R X + t) = 0: one equation linear in t, so three lines that are not parallel fix t.
   Candidates of a seen model edge are the segments pointing at its vanishing point (``max_angle_deg``)
   within ``search_px``; hypotheses take three of the most distinctive long edges (the fewest candidates: an
   outline against the sky has one or two, a facade line one per course) with a few candidates each; all are
   scored at once by the edges they explain (a candidate within ``inlier_px`` at both ends), each edge weighted
   by how rarely any hypothesis explains it; the best few are judged with the segments' extent too, and the
   winner is refined by least squares. If it explains less than ``good_support`` of the seen edges, the search
   is tried again with candidates parallel to the edges as projected, and the better result is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...solver import Intrinsics
from .segments import Detections
from .visibility import VisibleLines, project

__all__ = ("AlignOptions", "AlignResult", "align_pose", "main_directions", "rotation_from_vanishing_points",
           "translation_search")


@dataclass(frozen=True)
class AlignOptions:
    """Tuning of :func:`align_pose`."""

    vp_tolerances_deg: tuple = (4.0, 2.0, 1.0, 0.5)   #: vanishing-point tolerance, coarse to fine
    max_directions: int = 8         #: main 3D directions of the model used
    min_segment_px: float = 20.0    #: shortest segment that votes
    max_evals: int = 120            #: Nelder–Mead evaluations per tolerance
    search_px: float = 300.0        #: how far a segment may be from a model edge's projection, px
    max_angle_deg: float = 3.0      #: largest angle between a candidate segment and the way to its vanishing point
    max_projected_angle_deg: float = 4.0  #: or between a candidate and the piece as projected (second try)
    good_support: float = 0.3       #: a translation explaining this share of the seen edges needs no second try
    restarts: int = 2               #: searches again around the best translation while it explains less
    candidates_per_line: int = 25   #: candidates per model edge (longest and strongest first)
    radius_frac: float = 0.15       #: the translation is searched within this share of the distance per axis
    hypothesis_lines: int = 14      #: the seen model edges with the fewest candidates make the hypotheses
    hypothesis_candidates: int = 5  #: each with its strongest candidates
    hypothesis_min_px: float = 60.0  #: shortest seen model edge that makes hypotheses, px
    max_hypotheses: int = 10000     #: translation hypotheses scored at most (a random share of them beyond)
    hypothesis_finalists: int = 8   #: the best distinct hypotheses judged with the segments' extent
    inlier_px: float = 1.5          #: a candidate explains a piece within this at both ends, px


@dataclass(frozen=True)
class AlignResult:
    """rotation, translation: the aligned pose; vp_score: the rotation step's score (share of the segments'
    length pointing at a vanishing point); support: the share of the seen model edges' length the best
    translation hypothesis explains; hypotheses: how many were scored; line (k,), segment (k,): the 3D lines
    and segments it explains (one per seen piece), the pairs a first solve can start from."""

    rotation: np.ndarray
    translation: np.ndarray
    vp_score: float
    support: float
    hypotheses: int
    line: np.ndarray
    segment: np.ndarray


def _rotate(R, p, f: float) -> np.ndarray:
    """exp([δω]×) R with δω = p / f (rad): p (3,) in pixels of image motion."""
    w = np.asarray(p, dtype=float) / f
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.array(R, dtype=float)
    k = w / th
    Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return (np.eye(3) + np.sin(th) * Kx + (1.0 - np.cos(th)) * (Kx @ Kx)) @ R


def _nelder_mead(fun, x0: np.ndarray, step: float, max_evals: int) -> tuple[np.ndarray, float]:
    """Minimise ``fun`` from x0 (n,) with an initial simplex of size ``step`` (the classic coefficients)."""
    n = len(x0)
    pts = np.vstack([x0, x0 + step * np.eye(n)])
    vals = np.array([fun(p) for p in pts])
    evals = n + 1
    while evals < max_evals and np.ptp(pts, axis=0).max() > 1e-3 * step:
        order = np.argsort(vals)
        pts, vals = pts[order], vals[order]
        c = pts[:-1].mean(axis=0)
        xr = 2.0 * c - pts[-1]
        fr = fun(xr)
        evals += 1
        if fr < vals[0]:
            xe = 3.0 * c - 2.0 * pts[-1]
            fe = fun(xe)
            evals += 1
            pts[-1], vals[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[-2]:
            pts[-1], vals[-1] = xr, fr
        else:
            xc = 0.5 * (c + pts[-1])
            fc = fun(xc)
            evals += 1
            if fc < vals[-1]:
                pts[-1], vals[-1] = xc, fc
            else:
                pts[1:] = 0.5 * (pts[0] + pts[1:])
                vals[1:] = [fun(p) for p in pts[1:]]
                evals += n
    i = int(np.argmin(vals))
    return pts[i], float(vals[i])


# --- 1. rotation from vanishing points --------------------------------------------------------------------

def main_directions(lines_3d: np.ndarray, weights: np.ndarray | None = None, max_directions: int = 8,
                    tol_deg: float = 1.0) -> np.ndarray:
    """(k, 3) unit 3D directions shared by the most line length (``weights``: per line, default its length),
    up to sign, lines within ``tol_deg`` counted together."""
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    d = L3[:, 1] - L3[:, 0]
    ln = np.linalg.norm(d, axis=1)
    ok = ln > 1e-9
    d, w = d[ok] / ln[ok, None], (ln if weights is None else np.asarray(weights, dtype=float))[ok]
    cos = np.abs(d @ d.T) >= np.cos(np.radians(tol_deg))
    out = []
    free = np.ones(len(d), dtype=bool)
    while free.any() and len(out) < max_directions:
        mass = (cos & free[None, :]) @ w * free
        i = int(np.argmax(mass))
        if mass[i] <= 0:
            break
        grp = cos[i] & free
        s = np.sign(d[grp] @ d[i])[:, None]
        v = (d[grp] * s * w[grp, None]).sum(axis=0)
        out.append(v / np.linalg.norm(v))
        free &= ~grp
    return np.array(out).reshape(-1, 3)


def _vp_score(R, dirs: np.ndarray, K: Intrinsics, mid: np.ndarray, u: np.ndarray, w: np.ndarray,
              tol: float) -> float:
    """Share of the segments' weight pointing at a vanishing point of ``dirs`` under R (Gaussian in the sine of
    the angle, σ = tol rad)."""
    v = (K.K @ R @ dirs.T).T                                   # (k, 3) homogeneous vanishing points
    to_vp = v[None, :, :2] - mid[:, None, :] * v[None, :, 2:3]  # (n, k, 2)
    nrm = np.maximum(np.linalg.norm(to_vp, axis=2), 1e-12)
    sin = np.abs(u[:, None, 0] * to_vp[..., 1] - u[:, None, 1] * to_vp[..., 0]) / nrm
    return float(np.sum(w * np.exp(-0.5 * (sin / tol) ** 2).max(axis=1)) / max(w.sum(), 1e-12))


def rotation_from_vanishing_points(D: Detections, dirs: np.ndarray, K: Intrinsics, R,
                                   opts: AlignOptions | None = None) -> tuple[np.ndarray, float]:
    """(rotation, score) that makes the segments of ``D`` point at the vanishing points of the 3D directions
    ``dirs`` (k, 3) best, searched near R (see the module docstring)."""
    opts = opts or AlignOptions()
    use = D.length >= opts.min_segment_px
    mid = 0.5 * (D.p1[use] + D.p2[use])
    u = (D.p2[use] - D.p1[use]) / D.length[use, None]
    w = D.length[use] * np.minimum(D.contrast[use], 0.5)
    R = np.asarray(R, dtype=float)
    p = np.zeros(3)
    score = 0.0
    for tol_deg in opts.vp_tolerances_deg:
        tol = np.radians(tol_deg)

        def cost(q, tol=tol):
            return -_vp_score(_rotate(R, q, K.fx), dirs, K, mid, u, w, tol)

        p, v = _nelder_mead(cost, p, K.fx * 2.0 * tol, opts.max_evals)
        score = -v
    return _rotate(R, p, K.fx), score


# --- 2. translation by RANSAC over two lines --------------------------------------------------------------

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


def translation_search(D: Detections, ends: np.ndarray, R, t, K: Intrinsics, radius_m: float,
                       opts: AlignOptions | None = None, vanishing: bool = True) -> tuple:
    """(t, support share, hypotheses scored, pieces (k,), segments (k,) it explains): the translation under the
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
        return t, 0.0, 0, none, none
    q, _ = project(R, t, K, ends)
    w_piece = np.minimum(np.hypot(*(q[:, 1] - q[:, 0]).T), 200.0)
    starts = np.concatenate([[0], np.nonzero(np.diff(C.piece))[0] + 1])
    H, n = _triplets(C, starts, w_piece[C.piece[starts]], opts)
    if not n:
        return t, 0.0, 0, none, none
    g = C.g.mean(axis=1)
    rhs = -C.c.mean(axis=1)
    A = g[H]
    ok = np.abs(np.linalg.det(A)) > 1e-9 * np.prod(np.linalg.norm(A, axis=2), axis=1)
    T = np.linalg.solve(A[ok], rhs[H][ok][..., None])[..., 0]
    T = T[np.linalg.norm(T - t, axis=1) <= radius_m]
    if not len(T):
        return t, 0.0, n, none, none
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
    return best, float(score[0]), n, C.piece[use], C.seg[use]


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


def align_pose(D: Detections, lines_3d: np.ndarray, V: VisibleLines, K: Intrinsics, R, t,
               opts: AlignOptions | None = None) -> AlignResult:
    """Correct the rough pose (R, t): rotation from vanishing points, then translation from the seen model
    pieces ``V`` of ``lines_3d`` (see the module docstring). The camera centre is kept while the rotation
    moves."""
    opts = opts or AlignOptions()
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    A, B = L3[V.line, 0], L3[V.line, 1]
    ends = np.stack([A + V.s0[:, None] * (B - A), A + V.s1[:, None] * (B - A)], axis=1)
    dirs = main_directions(ends, V.length, opts.max_directions)
    C = -R.T @ t
    R1, vp = rotation_from_vanishing_points(D, dirs, K, R, opts)
    radius = opts.radius_frac * float(np.median(np.linalg.norm(ends.reshape(-1, 3) - C, axis=1)))
    best, start = None, -R1 @ C
    for _attempt in range(opts.restarts + 1):
        for vanishing in (True, False):     # two ways of choosing the candidates; the better-supported wins
            found = translation_search(D, ends, R1, start, K, radius, opts, vanishing)
            if best is None or found[1] > best[1]:
                best = found
            if best[1] >= opts.good_support:
                break
        if best[1] >= opts.good_support:
            break
        start = best[0]                     # search again around the best so far: other candidates rank first
    t1, support, n, pieces, segs = best
    return AlignResult(R1, t1, vp, support, n, V.line[pieces], segs)
