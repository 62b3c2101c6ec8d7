# SPDX-License-Identifier: GPL-3.0-or-later
"""The straight snap: the strongest straight edge among a band's edge points (pure NumPy).

The strongest straight edge is chosen by a deterministic RANSAC scored by the strongest inlier per 1-px bin along
the segment (continuity beats a few strong bits; :func:`_ransac_edge`), then refined by an iteratively re-weighted
(Tukey) total-least-squares line fit (:func:`_irls_line`). The drawn endpoints are projected onto that line, so the
user's extent is kept (:func:`_checked_result`). If there is no clear edge (too few edge points, not covering
enough of the segment, too large a jump or turn) the segment is returned as drawn, with the reason.

All of it happens in the frame of a :class:`.band.Warp`: through a known lens the edge points are undistorted, the
straight edge is found there, and :func:`to_photo` carries it back onto the photo. The edge points near the fitted
line are tested for a bow (:func:`..bow.bow_near_line`), which goes into ``SnapResult.bow``.
"""

from __future__ import annotations

import numpy as np

from ..bow import BOW_BAND_PX, bow_near_line, bow_text, tls_line
from .band import INLIER_TOL_PX, Warp, candidate_edge_points
from .result import SnapResult, kept
from .samples import edge_samples

__all__ = ("LOW_COVERAGE", "snap_straight", "to_photo")

LOW_COVERAGE = "edge covers only"     # (the reason a curved edge too far from the chord gets from the straight snap)


def _ransac_edge(pts, near, tbin, nb, d, length, mid, max_angle_deg):
    """Deterministic RANSAC for the strongest straight edge through the edge points ``pts`` (M,2).

    Score of a line: per 1-px bin along the segment (``tbin`` (M,) of ``nb``), the strongest inlier's ``near``
    weight. Returns (best, best_score, scores (H,), offsets (H,)): best = (point (2,), unit direction (2,)
    oriented like the drawn segment ``d``) or None; scores and signed offsets of ``mid`` from every scored line.
    """
    rng = np.random.default_rng(12345)
    best_score, best = -1.0, None
    k = len(pts)
    n_hyp = min(300, k * (k - 1) // 2)
    ii = rng.integers(0, k, size=(n_hyp, 2))
    binmax = np.zeros(nb)
    scores, offsets = [], []
    for a, b in ii:
        if a == b:
            continue
        dd = pts[b] - pts[a]
        ln = np.hypot(*dd)
        if ln < 0.25 * length:
            continue
        dd = dd / ln if (pts[b] - pts[a]) @ d >= 0 else -dd / ln   # oriented like the drawn segment
        if dd @ d < np.cos(np.radians(max_angle_deg)):
            continue
        nn = np.array([-dd[1], dd[0]])
        r = np.abs((pts - pts[a]) @ nn)
        inl = r <= INLIER_TOL_PX
        binmax[:] = 0.0
        np.maximum.at(binmax, tbin[inl], near[inl])
        score = binmax.sum()
        scores.append(score)
        offsets.append(float((mid - pts[a]) @ nn))
        if score > best_score:
            best_score, best = score, (pts[a].copy(), dd)
    return best, best_score, np.array(scores), np.array(offsets)


def _is_ambiguous(best, best_score, scores, offsets, mid, ambiguity):
    """True if a line more than 1.5 px from the best one scores at least ``ambiguity`` times as much."""
    if ambiguity >= 1.0:
        return False
    nn0 = np.array([-best[1][1], best[1][0]])
    off0 = float((mid - best[0]) @ nn0)
    other = np.abs(offsets - off0) > 1.5
    return bool(np.any(other) and scores[other].max() >= ambiguity * best_score)


def _irls_line(pts, mag, c, dd):
    """Tukey-weighted (scale 1 px, times the gradient magnitude ``mag``) total-least-squares refit of the line
    through ``c`` (2,) along ``dd`` (2,) to the edge points ``pts`` (M,2), at most 10 rounds.

    Returns (centroid (2,), unit direction (2,)) or None when too few points stay near the line.
    """
    for _ in range(10):
        nn = np.array([-dd[1], dd[0]])
        r = (pts - c) @ nn
        scale = 1.0
        u = r / scale
        wts = np.where(np.abs(u) < 1.0, (1.0 - u ** 2) ** 2, 0.0) * mag
        inl = np.abs(r) <= INLIER_TOL_PX
        if wts.sum() <= 0 or inl.sum() < 3:
            return None
        c_new, dd_new = tls_line(pts, wts)
        if dd_new @ dd < 0:
            dd_new = -dd_new
        done = np.hypot(*(c_new - c)) < 1e-4 and abs(dd_new @ dd) > 1 - 1e-10
        c, dd = c_new, dd_new
        if done:
            break
    return c, dd


def _checked_result(pts, tbin, nb, c, dd, p1, p2, d, search_px, min_coverage, max_angle_deg, bow):
    """The drawn endpoints projected onto the fitted line (c, dd), unless too little of the segment is supported
    by inlier edge points or the line turns or jumps too far: then the segment as drawn, with the reason. The
    result carries ``bow``, the edge points' curvature along the line (a curved edge may fail the coverage)."""
    nn = np.array([-dd[1], dd[0]])
    r = (pts - c) @ nn
    inl = np.abs(r) <= INLIER_TOL_PX
    n_in = int(inl.sum())
    curved = bow_text(bow)
    # coverage of the segment by inlier edge points, in 1-px bins along the drawn segment
    coverage = np.unique(tbin[inl]).size / nb
    if n_in < 5 or coverage < min_coverage:
        if curved:
            return kept(p1, p2, f"{curved}: a straight line fits only {coverage:.0%} of it", bow)
        return kept(p1, p2, f"{LOW_COVERAGE} {coverage:.0%} of the segment", bow)
    if abs(dd @ d) < np.cos(np.radians(max_angle_deg)):
        return kept(p1, p2, "nearest edge turns too far from the drawn segment")
    q1 = c + ((p1 - c) @ dd) * dd
    q2 = c + ((p2 - c) @ dd) * dd
    sh = (float(np.hypot(*(q1 - p1))), float(np.hypot(*(q2 - p2))))
    if max(sh) > search_px + 1.0:
        return kept(p1, p2, "nearest edge is too far from the drawn segment")
    fit_rms = float(np.sqrt(np.mean(r[inl] ** 2)))
    reason = f"snapped to an edge ({n_in} points, {coverage:.0%} coverage)" + (f"; {curved}" if curved else "")
    return SnapResult(q1, q2, True, reason, fit_rms, n_in, sh, bow, edge_samples(pts[inl], q1, q2))



def snap_straight(gray, p1, p2, warp, *, search_px, sigma, min_contrast, max_angle_deg, min_coverage, proximity,
                   ambiguity) -> SnapResult:
    """:func:`refine_segment` for a straight edge in the frame of ``warp`` (p1, p2 and the result in it)."""
    v = p2 - p1
    length = float(np.hypot(*v))

    def keep(reason):
        return kept(p1, p2, reason)

    if not np.all(np.isfinite(v)) or length < 6.0:
        return keep("segment shorter than 6 px")
    d = v / length
    n = np.array([-d[1], d[0]])
    found = candidate_edge_points(gray, p1, p2, d, n, length, search_px, sigma, min_contrast, max_angle_deg, warp)
    if found is None:
        return keep("segment outside the image")
    pts, mag, t, s = found.xy, found.mag, found.t, found.s
    if len(pts) < 5:
        return keep("no clear edge near the segment")

    # RANSAC (deterministic) for the strongest straight edge. Score: per 1-px bin along the segment, the
    # strongest inlier edge point — a line continuous over the whole segment beats a few strong bits
    # (e.g. the staggered joints of a brick texture) — weighted by its nearness to the drawn segment
    # (the user drew close to the edge they mean: a parallel edge 4 px away must be much stronger to win).
    near = mag * np.exp(-0.5 * (s / (proximity * search_px)) ** 2) if proximity > 0 else mag
    nb = max(1, int(np.ceil(length)))
    tbin = np.clip(np.floor(t).astype(int), 0, nb - 1)
    mid = p1 + 0.5 * v
    diagonal = float(np.hypot(*gray.shape[:2]))
    best, best_score, scores, offsets = _ransac_edge(pts, near, tbin, nb, d, length, mid, max_angle_deg)
    if best is None:
        return keep("no straight edge along the segment")
    if _is_ambiguous(best, best_score, scores, offsets, mid, ambiguity):
        # a curved edge has straight lines at several offsets that fit parts of it
        bow = bow_near_line(pts, *best, p1, p2, BOW_BAND_PX, diagonal)
        if bow is not None and bow.significant:
            return kept(p1, p2, f"{bow_text(bow)}: no single straight edge fits it", bow)
        return keep("two similar edges nearby (ambiguous)")
    line = _irls_line(pts, mag, *best)
    if line is None:
        return keep("no straight edge along the segment")
    bow = bow_near_line(pts, *line, p1, p2, BOW_BAND_PX, diagonal)
    return _checked_result(pts, tbin, nb, *line, p1, p2, d, search_px, min_coverage, max_angle_deg, bow)


def to_photo(res: SnapResult, warp: Warp, p1, p2) -> SnapResult:
    """A straight-frame :class:`SnapResult` of the drawn photo segment p1-p2 carried back onto the photo."""
    if not res.snapped:
        return kept(p1, p2, res.reason, res.bow)
    q = warp.photo(np.array([res.p1, res.p2]))
    samples = warp.photo(res.samples)
    samples[0], samples[-1] = q[0], q[1]
    shift = (float(np.hypot(*(q[0] - p1))), float(np.hypot(*(q[1] - p2))))
    reason = res.reason.replace("snapped to an edge", "snapped to an edge through the lens")
    if bow_text(res.bow):
        reason = reason.replace(bow_text(res.bow), bow_text(res.bow, undistorted=True))
    return SnapResult(q[0], q[1], True, reason, res.fit_rms_px, res.n_points, shift, res.bow, samples)
