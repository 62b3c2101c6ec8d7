# SPDX-License-Identifier: GPL-3.0-or-later
"""Do points along a line curve away from a straight line, as a lens that is not pinhole bends it? (pure NumPy)

:func:`bow_test` takes points along one line (the snapper's edge points, or a line's samples), expresses them
along and across their total-least-squares line (:func:`tls_line`) and fits a quadratic offset with Tukey weights
(:func:`irls_quadratic`): its sagitta over the chord, against the fit's noise, says whether the line bows
(:class:`Bow`). :func:`bow_near_line` picks the edge points of a snapped line first. The snap and solve reports
word it with :func:`bow_text`. Pixels: the project's (top-left origin, y down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ("BOW_BAND_PX", "EDGE_CORR_PX", "LENS_BOW_MAX", "MIN_BOW_PX", "MIN_BOW_SIGMAS", "Bow", "bow_near_line",
           "bow_test", "bow_text", "irls_quadratic", "tls_line")


@dataclass(frozen=True)
class Bow:
    """How far points along a line curve away from a straight line (:func:`bow_test`).

    sagitta_px: largest offset of the fitted parabola from its chord (at the middle of the points' extent), px,
    signed along ``normal``. sigma_px: 1-σ uncertainty of ``sagitta_px``. noise_px: RMS distance of the points
    from the parabola. length_px: extent of the points along the line. n: points used. middle: (x, y) the
    chord's middle; normal: (nx, ny) unit normal of the chord. significant: a curve, not noise (see
    :func:`bow_test`).
    """

    sagitta_px: float
    sigma_px: float
    noise_px: float
    length_px: float
    n: int
    significant: bool
    middle: tuple = (0.0, 0.0)
    normal: tuple = (0.0, 1.0)

    def outward(self, centre) -> bool:
        """True if the middle of the line bulges away from ``centre`` (x, y) (barrel distortion does that),
        False if towards it (pincushion)."""
        away = (self.middle[0] - centre[0]) * self.normal[0] + (self.middle[1] - centre[1]) * self.normal[1]
        return away * self.sagitta_px > 0


def tls_line(pts: np.ndarray, w: np.ndarray):
    """Weighted total-least-squares line: returns (centroid (2,), unit direction (2,))."""
    sw = w.sum()
    c = (pts * w[:, None]).sum(0) / sw
    d = pts - c
    cov = (d * w[:, None]).T @ d / sw
    _evals, evecs = np.linalg.eigh(cov)
    return c, evecs[:, 1]



# --- curvature of the points along a line -----------------------------------------------------------------

MIN_BOW_PX = 0.5        # smallest sagitta called a bow (px): under it a bow hardly moves a pose
MIN_BOW_SIGMAS = 4.0    # ... and it must exceed this many standard deviations of its estimate
BOW_BAND_PX = 3.0      # edge points within this distance of a snapped line count for its bow
EDGE_CORR_PX = 2.5     # edge points closer than this along the line share their noise (σ ≈ 1 px smoothing)
_END_TRIM_PX = 3.0      # edge points this close to a line's ends are left out of its bow


def irls_quadratic(A, r, rounds=10):
    """Tukey-weighted least squares of ``r`` (M,) on the columns of ``A`` (M, K) (a quadratic: K = 3). Returns
    (coefficients (K,), inlier mask (M,)) or None when fewer than 5 points keep a weight."""
    w = np.ones(len(r))
    coef = None
    for _ in range(rounds):
        sw = np.sqrt(w)
        coef = np.linalg.lstsq(A * sw[:, None], r * sw, rcond=None)[0]
        res = r - A @ coef
        k = 4.685 * max(1.4826 * float(np.median(np.abs(res[w > 0]))), 0.05)
        w_new = np.where(np.abs(res) < k, (1.0 - (res / k) ** 2) ** 2, 0.0)
        if np.count_nonzero(w_new) < 5:
            return None
        done = np.allclose(w_new, w, atol=1e-6)
        w = w_new
        if done:
            break
    inl = w > 0
    coef = np.linalg.lstsq(A[inl], r[inl], rcond=None)[0]
    return coef, inl


LENS_BOW_MAX = 0.15     # the most a lens bends a line of length L in a frame of diagonal D: sagitta <= this·L²/D


def bow_test(points, *, frame_diagonal_px: float | None = None, min_sagitta_px: float = MIN_BOW_PX,
             min_sigmas: float = MIN_BOW_SIGMAS, corr_px: float = 0.0) -> Bow | None:
    """Do points along one line curve away from a straight line (a bow) beyond their noise, as a lens bends it?

    points: (M, 2) pixels along the line, any order (edge points of the snapper, or a line's samples).
    The points are expressed along their total-least-squares line (t) and across it (r), and
    r = a + b·u + c·u² is fitted with Tukey weights (u = t scaled to [-1, 1] over the points' extent): the
    parabola's sagitta over its chord is -c, its 1-σ uncertainty comes from the residual noise and the design.
    ``corr_px``: spacing along the line below which neighbouring points share their noise (the snapper's edge
    points, smoothed at σ ≈ 1 px: 2.5); the uncertainty is raised by sqrt(corr_px / spacing) for denser points.

    The bow is ``significant`` when the sagitta is at least ``min_sagitta_px`` and ``min_sigmas`` σ, the points
    follow the parabola piece by piece (not steps or bumps) and, given the photo's ``frame_diagonal_px`` D, the
    line is not bent more than a lens bends one: radial distortion k1 moves a line at normalised distance a
    from the centre into a parabola of sagitta |k1|·a·L²/(4f) ≤ |k1|·D·L²/(8f²), under LENS_BOW_MAX·L²/D for
    |k1| ≤ 0.6 at f ≥ 0.7·D (a 70° diagonal field) — a sharper bend is an edge that is not straight.
    Returns None for fewer than 5 usable points or an extent under 2 px.
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    P = P[np.all(np.isfinite(P), axis=1)]
    if len(P) < 5:
        return None
    c, d = tls_line(P, np.ones(len(P)))
    n = np.array([-d[1], d[0]])
    t, r = (P - c) @ d, (P - c) @ n
    t0, t1 = float(t.min()), float(t.max())
    half = 0.5 * (t1 - t0)
    if half < 1.0:
        return None
    u = (t - 0.5 * (t0 + t1)) / half
    A = np.stack([np.ones_like(u), u, u * u], axis=1)
    fit = irls_quadratic(A, r)
    if fit is None:
        return None
    coef, inl = fit
    m = int(inl.sum())
    res = r[inl] - A[inl] @ coef
    noise = float(np.sqrt(np.sum(res ** 2) / max(m - 3, 1)))
    spacing = (t1 - t0) / max(m - 1, 1)
    sigma = _coef_sigma(A[inl], noise, 2) * float(np.sqrt(max(1.0, corr_px / max(spacing, 1e-9))))
    sag = -float(coef[2])
    length = t1 - t0
    plausible = frame_diagonal_px is None or abs(sag) <= LENS_BOW_MAX * length ** 2 / frame_diagonal_px
    significant = (abs(sag) >= min_sagitta_px and abs(sag) >= min_sigmas * sigma and plausible
                   and _parabolic(u[inl], r[inl], coef, sag))
    # the chord of the parabola: its middle lies at u = 0, offset a + c from the TLS line
    mid = c + (0.5 * (t0 + t1)) * d + (coef[0] + coef[2]) * n
    return Bow(sag, sigma, noise, length, m, bool(significant), (float(mid[0]), float(mid[1])),
               (float(n[0]), float(n[1])))


def _coef_sigma(A, noise, k) -> float:
    """1-σ of the least-squares coefficient ``k`` of design ``A`` (M, K) for residual noise ``noise``."""
    return noise * float(np.sqrt(max(np.linalg.pinv(A.T @ A)[k, k], 0.0)))


def _parabolic(u, r, coef, sag) -> bool:
    """True if the offsets ``r`` (M,) along ``u`` (M,) in [-1, 1] follow the fitted parabola ``coef`` piece by
    piece: the median residual of each sixth of the extent stays within a third of the sagitta (plus its noise).
    Radial lens distortion bends a straight line into a nearly exact parabola (k1 alone: exactly); clutter along
    an edge (colour changes beside it, crossing lines) shifts it in steps and bumps instead."""
    res = r - (coef[0] + coef[1] * u + coef[2] * u * u)
    noise = 1.4826 * float(np.median(np.abs(res)))
    for lo in np.linspace(-1.0, 1.0, 7)[:-1]:
        q = res[(u >= lo - 1e-9) & (u <= lo + 1.0 / 3.0 + 1e-9)]
        if len(q) < 3:
            return False
        if abs(float(np.median(q))) > abs(sag) / 3.0 + 2.0 * noise / np.sqrt(len(q)):
            return False
    return True


def bow_near_line(pts, c, dd, p1, p2, band_px, diagonal):
    """:func:`bow_test` of the edge points ``pts`` (M,2) along the line (c, dd) between the projections of p1
    and p2 on it (None if too few), in a photo of diagonal ``diagonal`` px.

    The points within ``band_px`` of the line are taken first; a clearly curved edge leaves that band towards
    its ends, so the points within ``band_px`` of the parabola fitted to them are taken next, over the whole
    extent (two rounds)."""
    nn = np.array([-dd[1], dd[0]])
    t, r = (pts - c) @ dd, (pts - c) @ nn
    ta, tb = sorted(((p1 - c) @ dd, (p2 - c) @ dd))
    # a few px off each end: corners, where other edges join, bend the smoothed edge
    along = (t >= ta + _END_TRIM_PX) & (t <= tb - _END_TRIM_PX)
    sel = along & (np.abs(r) <= band_px)
    for _ in range(2):
        if np.count_nonzero(sel) < 8:
            return None
        u = (t - 0.5 * (ta + tb)) / max(0.5 * (tb - ta), 1.0)
        A = np.stack([np.ones_like(u), u, u * u], axis=1)
        fit = irls_quadratic(A[sel], r[sel])
        if fit is None:
            return None
        sel = along & (np.abs(r - A @ fit[0]) <= band_px)
    if np.count_nonzero(sel) < 8:
        return None
    return bow_test(pts[sel], frame_diagonal_px=diagonal, corr_px=EDGE_CORR_PX)


def bow_text(bow: Bow | None, undistorted: bool = False) -> str:
    """The words for a significant bow ("" otherwise), as the snap and solve reports put it; ``undistorted``: a
    bow left once the photo's distortion is taken off (the coefficients are off)."""
    if bow is None or not bow.significant:
        return ""
    if undistorted:
        return f"the edge still bows {abs(bow.sagitta_px):.1f} px once undistorted (is the distortion right?)"
    return f"the edge bows {abs(bow.sagitta_px):.1f} px (lens distortion?)"
