# SPDX-License-Identifier: GPL-3.0-or-later
"""Following a curved edge: the image of a straight edge through a lens whose distortion is not known yet (pure
NumPy).

Without a lens, an edge that bows is followed along its curve (:func:`snap_curved`): its offset across the chord is
a low-degree polynomial, found by a deterministic RANSAC on three points (:func:`_ransac_curve`) and refined by
Tukey-weighted least squares (:func:`_refine_curve`); the drawn length is kept.
"""

from __future__ import annotations

import numpy as np

from ..bow import EDGE_CORR_PX, LENS_BOW_MAX, MIN_BOW_PX, bow_test, bow_text, irls_quadratic
from .band import INLIER_TOL_PX, candidate_edge_points
from .result import SnapResult
from .samples import edge_samples

__all__ = ("snap_curved",)

_CURVE_HYPOTHESES = 300
_CURVE_MIN_COVERAGE = 0.6


def snap_curved(gray, p1, p2, *, search_px, sigma, min_contrast, max_angle_deg) -> SnapResult | None:
    """Snap the drawn segment p1-p2 to a curved edge along it: the image of a straight edge through a lens whose
    distortion is not known yet. None when there is no such edge (then the straight snap's result stands).

    The edge may lie up to a lens' bow (LENS_BOW_MAX · L² / D for a segment of length L in a frame of diagonal D)
    beyond ``search_px`` from the chord, but its ends within ``search_px`` of the drawn ends. Across the chord the
    edge points' offset is fitted by r(u) = c0 + c1 u + c2 u² (u = 0..1 from p1 to p2) with a deterministic RANSAC
    on three points (one in each third, scored like the straight snap by the strongest inlier per 1-px bin), then
    refined by Tukey-weighted least squares, to degree 4 when the points span the segment (a lens' curve is a
    parabola only to first order). It must cover ``_CURVE_MIN_COVERAGE`` of the segment and bow (:func:`bow_test`)
    as a lens bends a line.
    """
    v = p2 - p1
    length = float(np.hypot(*v))
    if not np.isfinite(length) or length < 20.0:
        return None
    diagonal = float(np.hypot(*gray.shape[:2]))
    sag_max = min(LENS_BOW_MAX * length * length / diagonal, 0.2 * length)
    if sag_max < MIN_BOW_PX:
        return None
    d = v / length
    n = np.array([-d[1], d[0]])
    turn = float(np.degrees(4.0 * sag_max / length))     # the steepest the curve gets against the chord
    e = candidate_edge_points(gray, p1, p2, d, n, length, search_px + sag_max, sigma, min_contrast,
                               max_angle_deg + turn)
    if e is None or len(e.t) < 12:
        return None
    u = e.t / length
    coef = _ransac_curve(u, e.s, e.mag, length, search_px, sag_max)
    if coef is None:
        return None
    coef, inl = _refine_curve(u, e.s, coef)
    if coef is None:
        return None
    nb = max(1, int(np.ceil(length)))
    coverage = np.unique(np.clip(np.floor(e.t[inl]).astype(int), 0, nb - 1)).size / nb
    r0, r1 = (float(np.polynomial.polynomial.polyval(x, coef)) for x in (0.0, 1.0))
    if int(inl.sum()) < 12 or coverage < _CURVE_MIN_COVERAGE or max(abs(r0), abs(r1)) > search_px + 1.0:
        return None
    bow = bow_test(e.photo[inl], frame_diagonal_px=diagonal, corr_px=EDGE_CORR_PX)
    if bow is None or not bow.significant:
        return None
    q1, q2 = p1 + r0 * n, p2 + r1 * n
    fit_rms = float(np.sqrt(np.mean((e.s[inl] - np.polynomial.polynomial.polyval(u[inl], coef)) ** 2)))
    n_in = int(inl.sum())
    reason = f"followed a curved edge ({n_in} points, {coverage:.0%} coverage); {bow_text(bow)}"
    return SnapResult(q1, q2, True, reason, fit_rms, n_in, (abs(r0), abs(r1)), bow,
                      edge_samples(e.photo[inl], q1, q2))


def _ransac_curve(u, s, mag, length, search_px, sag_max):
    """Coefficients (3,) of the parabola s = c0 + c1 u + c2 u² through three edge points (one per third of u in
    [0, 1]) with the best score — per 1-px bin along the segment the strongest inlier (within INLIER_TOL_PX) —
    among those whose ends lie within ``search_px`` (+1) of the chord and whose sagitta is at most ``sag_max``;
    None if there is none."""
    thirds = [np.flatnonzero((u >= a) & (u < a + 1.0 / 3.0)) for a in (0.0, 1.0 / 3.0, 2.0 / 3.0)]
    thirds[2] = np.flatnonzero(u >= 2.0 / 3.0)
    if any(len(idx) == 0 for idx in thirds):
        return None
    rng = np.random.default_rng(12345)
    pick = np.stack([idx[rng.integers(0, len(idx), _CURVE_HYPOTHESES)] for idx in thirds], axis=1)
    U, S = u[pick], s[pick]
    V = np.stack([np.ones_like(U), U, U * U], axis=-1)
    ok = np.abs(np.linalg.det(V)) > 1e-9
    if not ok.any():
        return None
    C = np.linalg.solve(V[ok], S[ok][..., None])[..., 0]
    r0, r1, sag = C[:, 0], C.sum(axis=1), -0.25 * C[:, 2]
    C = C[(np.abs(r0) <= search_px + 1.0) & (np.abs(r1) <= search_px + 1.0) & (np.abs(sag) <= sag_max)]
    nb = max(1, int(np.ceil(length)))
    tbin = np.clip(np.floor(u * length).astype(int), 0, nb - 1)
    binmax = np.zeros(nb)
    best, best_score = None, -1.0
    for c in C:
        inl = np.abs(s - (c[0] + u * (c[1] + u * c[2]))) <= INLIER_TOL_PX
        binmax[:] = 0.0
        np.maximum.at(binmax, tbin[inl], mag[inl])
        score = binmax.sum()
        if score > best_score:
            best_score, best = score, c
    return best


def _refine_curve(u, s, coef):
    """Tukey-weighted polynomial fits of the offsets ``s`` (M,) along ``u`` (M,), starting from ``coef`` and
    narrowing the band of points taken (degree 2, then 4 when the points reach both tenths of the segment's ends).
    Returns (coefficients (deg + 1,), inliers (M,) within INLIER_TOL_PX) or (None, None)."""
    c = np.asarray(coef, dtype=np.float64)
    for deg, band in ((2, 1.5), (2, 1.0), (4, 1.0), (4, INLIER_TOL_PX)):
        sel = np.abs(s - np.polynomial.polynomial.polyval(u, c)) <= band
        if deg == 4 and not (np.any(sel & (u < 0.1)) and np.any(sel & (u > 0.9)) and sel.sum() >= 40):
            continue
        if sel.sum() < 3 * (deg + 1) + 2:
            return None, None
        fit = irls_quadratic(np.vander(u[sel], deg + 1, increasing=True), s[sel])
        if fit is None:
            return None, None
        c = fit[0]
    return c, np.abs(s - np.polynomial.polynomial.polyval(u, c)) <= INLIER_TOL_PX
