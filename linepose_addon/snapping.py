"""Sub-pixel edge snapping for drawn 2D segments (pure NumPy; no bpy import), straight or through a lens.

Conventions (the project's, see DEVELOPERS.md): pixel coordinates have their origin at the top-left corner of
the image, x right, y down; the centre of the top-left pixel is (0.5, 0.5). Image arrays handled here are
``(H, W)`` gray or ``(H, W, C)`` colour float arrays whose row 0 is the TOP row of the image (Blender stores
``Image.pixels`` bottom row first; :func:`image_array` flips it once and caches the result).

Method (:func:`refine_segment`): in a band around the drawn segment the image is smoothed (Gaussian, σ≈1 px)
and differentiated (colour: the channels' structure tensor); edge pixels are the local maxima of the gradient
magnitude along the dominant gradient axis, located to sub-pixel precision by a parabola through the three
magnitudes (Devernay's variant of Canny's non-maximum suppression). Only edge points whose gradient is nearly
perpendicular to the segment count. The strongest straight edge is chosen by a deterministic RANSAC scored by
the strongest inlier per 1-px bin along the segment (continuity beats a few strong bits), then refined by an
iteratively re-weighted (Tukey) total-least-squares line fit. The drawn endpoints are projected onto that line,
so the user's extent is kept. If there is no clear edge (too few edge points, not covering enough of the segment,
too large a jump or turn) the segment is returned as drawn, with the reason. A snapped line keeps samples of its
edge points (``SnapResult.samples``: the ends and the means of runs of edge points between them), which the
solver measures the line by (issue 10).

Lenses (issue 10): a straight world edge is a curve on a photo through a lens. With the photo's distortion known
(``lens``: a ``solver.Intrinsics``) the edge points are undistorted, the straight edge is found there as above and
carried back onto the photo. With it not known yet, an edge that bows is followed along its curve
(:func:`_follow_curve`: a low-degree polynomial across the chord, found by RANSAC and refined), the drawn length kept.

Curvature (:mod:`.bow`, its own module): a straight edge seen through a lens that is not pinhole curves. The
edge points near the fitted line are tested for a bow (:func:`.bow.bow_near_line`); a significant one goes into
``SnapResult.bow``, which the solve report repeats: the pose of a pinhole camera cannot fit such lines (see
:func:`edge_bow` for a line already drawn).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bow import (
    BOW_BAND_PX,
    EDGE_CORR_PX,
    LENS_BOW_MAX,
    MIN_BOW_PX,
    Bow,
    bow_near_line,
    bow_test,
    bow_text,
    irls_quadratic,
    tls_line,
)

__all__ = ("SnapResult", "array_from_pixels", "clear_cache", "edge_bow",
           "edge_samples", "image_array", "refine_segment", "snap_on_image")


@dataclass(frozen=True)
class SnapResult:
    """Outcome of :func:`refine_segment`.

    p1, p2: (2,) float pixel coordinates (snapped, or as drawn when ``snapped`` is False).
    snapped: whether an edge was found and used. reason: a short readable explanation.
    fit_rms_px: RMS distance of the inlier edge points from the fitted line (0 when not snapped).
    n_points: number of inlier edge points used. shift_px: (2,) distance each endpoint moved.
    bow: the edge points' curvature along the fitted line (:class:`Bow`; ``reason`` mentions a significant one;
    through a lens: what is left of it once undistorted).
    samples: (K, 2) photo pixels along the edge, p1 first and p2 last, the means of the inlier edge points in
    between (:func:`edge_samples`; a 2D line's ``samples``); None when not snapped.
    """

    p1: np.ndarray
    p2: np.ndarray
    snapped: bool
    reason: str
    fit_rms_px: float = 0.0
    n_points: int = 0
    shift_px: tuple = (0.0, 0.0)
    bow: Bow | None = None      # curvature of the edge points along the line (None: not enough points)
    samples: np.ndarray | None = None


def _gauss_kernel(sigma: float) -> np.ndarray:
    r = max(1, int(np.ceil(3.0 * sigma)))
    x = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def _smooth(a: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of a (H, W) array with edge replication (shifted sums, no SciPy)."""
    k = _gauss_kernel(sigma)
    r = len(k) // 2
    p = np.pad(a, ((0, 0), (r, r)), mode="edge")
    out = np.zeros_like(a)
    w = a.shape[1]
    for i, ki in enumerate(k):
        out += ki * p[:, i:i + w]
    p = np.pad(out, ((r, r), (0, 0)), mode="edge")
    out2 = np.zeros_like(a)
    h = a.shape[0]
    for i, ki in enumerate(k):
        out2 += ki * p[i:i + h, :]
    return out2


def _edge_points(img: np.ndarray, x0: int, y0: int, x1: int, y1: int, sigma: float):
    """Sub-pixel edge points in the crop [y0:y1, x0:x1] of ``img`` ((H, W) gray or (H, W, C) colour).

    Colour edges use the structure tensor of the channels (Di Zenzo): strength sqrt(largest eigenvalue),
    direction its eigenvector — an edge between two colours of equal brightness is still an edge.
    Returns (pts (M,2) pixel coords, normal (M,2) unit gradient direction (sign arbitrary), mag (M,)).
    """
    pad = max(2, int(np.ceil(3.0 * sigma)) + 2)
    h, w = img.shape[:2]
    cx0, cy0 = max(0, x0 - pad), max(0, y0 - pad)
    cx1, cy1 = min(w, x1 + pad), min(h, y1 + pad)
    crop = np.asarray(img[cy0:cy1, cx0:cx1], dtype=np.float64)
    empty = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    if crop.shape[0] < 5 or crop.shape[1] < 5:
        return empty
    if crop.ndim == 2:
        crop = crop[..., None]
    jxx = np.zeros(crop.shape[:2])
    jxy = np.zeros(crop.shape[:2])
    jyy = np.zeros(crop.shape[:2])
    for ch in range(crop.shape[2]):
        s = _smooth(crop[..., ch], sigma) if sigma > 0 else crop[..., ch]
        gy, gx = np.gradient(s)
        jxx += gx * gx
        jxy += gx * gy
        jyy += gy * gy
    root = np.sqrt((jxx - jyy) ** 2 + 4.0 * jxy ** 2)
    mag = np.sqrt(np.maximum(0.5 * (jxx + jyy + root), 0.0))
    theta = 0.5 * np.arctan2(2.0 * jxy, jxx - jyy)
    ex, ey = np.cos(theta), np.sin(theta)
    # interior only (need neighbours on both sides)
    m = mag[1:-1, 1:-1]
    exi, eyi = ex[1:-1, 1:-1], ey[1:-1, 1:-1]
    horiz = np.abs(exi) >= np.abs(eyi)
    a = np.where(horiz, mag[1:-1, :-2], mag[:-2, 1:-1])
    c = np.where(horiz, mag[1:-1, 2:], mag[2:, 1:-1])
    is_max = (m > a) & (m >= c) & (m > 0)
    rr, cc = np.nonzero(is_max)
    if rr.size == 0:
        return empty
    av, bv, cv = a[rr, cc], m[rr, cc], c[rr, cc]
    den = av - 2.0 * bv + cv
    delta = np.where(den < 0, 0.5 * (av - cv) / np.where(den < 0, den, -1.0), 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    hz = horiz[rr, cc]
    # array index (row r, col c) of the crop interior -> pixel centre coords
    px = cc + 1 + cx0 + 0.5 + np.where(hz, delta, 0.0)
    py = rr + 1 + cy0 + 0.5 + np.where(hz, 0.0, delta)
    pts = np.stack([px, py], axis=1)
    normal = np.stack([exi[rr, cc], eyi[rr, cc]], axis=1)
    return pts, normal, bv


_INLIER_TOL_PX = 0.75   # distance from a line within which an edge point supports it


class _Warp:
    """Photo pixels <-> the pixels in which the edge is straight: the same (pinhole lens), or the undistorted ones
    of ``lens`` (a ``solver.Intrinsics`` with distortion, :mod:`solver.distortion`)."""

    def __init__(self, lens=None):
        self.lens = lens if lens is not None and getattr(lens, "has_distortion", False) else None
        if self.lens is not None:
            # (imported here: without a lens this module stands alone, tests/blender/test_snapping.py loads it so)
            from ..solver import distortion

            self._model = distortion

    def straight(self, pts: np.ndarray) -> np.ndarray:
        """Photo pixels (M, 2) -> straight-frame pixels (M, 2) (NaN where the lens maps nothing there)."""
        return pts if self.lens is None else self._model.undistort(self.lens, pts)

    def photo(self, pts: np.ndarray) -> np.ndarray:
        """Straight-frame pixels (M, 2) -> photo pixels (M, 2)."""
        return pts if self.lens is None else self._model.distort(self.lens, pts)

    def box(self, a, b, margin: float) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1) photo pixels around the photo image of the straight segment a-b, ``margin`` wide."""
        curve = self.photo(a + np.linspace(0.0, 1.0, 33)[:, None] * (b - a)) if self.lens is not None \
            else np.array([a, b])
        lo, hi = np.nanmin(curve, axis=0) - margin, np.nanmax(curve, axis=0) + margin
        return int(np.floor(lo[0])), int(np.floor(lo[1])), int(np.ceil(hi[0])), int(np.ceil(hi[1]))

    def normals(self, pts: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """The edge normals (M, 2) at photo points ``pts`` carried into the straight frame (through the tangent)."""
        if self.lens is None:
            return normal
        tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
        tu = self.straight(pts + 0.5 * tangent) - self.straight(pts - 0.5 * tangent)
        tu /= np.maximum(np.linalg.norm(tu, axis=1, keepdims=True), 1e-12)
        return np.stack([tu[:, 1], -tu[:, 0]], axis=1)


@dataclass(frozen=True)
class _Edges:
    """Edge points near a drawn segment: ``xy`` (M, 2) in the straight frame, ``photo`` (M, 2) on the photo,
    ``mag`` (M,) gradient magnitude, ``t`` (M,) position along the segment from its start, ``s`` (M,) signed
    distance from it (straight frame)."""

    xy: np.ndarray
    photo: np.ndarray
    mag: np.ndarray
    t: np.ndarray
    s: np.ndarray


def _candidate_edge_points(gray, p1, p2, d, n, length, search_px, sigma, min_contrast, max_angle_deg,
                           warp=None) -> _Edges | None:
    """The edge points that may belong to the edge the user meant: strong enough, gradient nearly perpendicular
    to the drawn segment, within ``search_px`` of it and along its extent (1 px slack). p1, p2, d, n, length: the
    segment in the straight frame of ``warp`` (default: the photo's own pixels).

    Returns None if the search band lies outside the image, else the :class:`_Edges`.
    """
    warp = warp or _Warp()
    h, w = gray.shape[:2]
    x0, y0, x1, y1 = warp.box(p1, p2, search_px + 2.0)
    if x1 <= 0 or y1 <= 0 or x0 >= w or y0 >= h:
        return None
    pts, normal, mag = _edge_points(gray, max(0, x0), max(0, y0), min(w, x1), min(h, y1), sigma)
    # the peak gradient of a step c blurred by sigma is c / (sqrt(2 pi) sigma)
    thresh = min_contrast / (np.sqrt(2.0 * np.pi) * max(sigma, 0.5))
    if not len(pts):
        return _Edges(pts, pts, mag, np.zeros(0), np.zeros(0))
    xy = warp.straight(pts)
    normal = warp.normals(pts, normal)
    rel = xy - p1
    t = rel @ d
    s = rel @ n
    cos_ok = np.abs(normal @ n) >= np.cos(np.radians(max_angle_deg + 10.0))
    with np.errstate(invalid="ignore"):
        sel = (mag >= thresh) & cos_ok & (np.abs(s) <= search_px) & (t >= -1.0) & (t <= length + 1.0)
    return _Edges(xy[sel], pts[sel], mag[sel], t[sel], s[sel])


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
        inl = r <= _INLIER_TOL_PX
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
        inl = np.abs(r) <= _INLIER_TOL_PX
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


_LOW_COVERAGE = "edge covers only"     # (the reason a curved edge too far from the chord gets from the straight snap)


def _kept(p1, p2, reason, bow=None):
    """The segment as drawn, not snapped, with the reason."""
    return SnapResult(p1.copy(), p2.copy(), False, reason, bow=bow)


def _checked_result(pts, tbin, nb, c, dd, p1, p2, d, search_px, min_coverage, max_angle_deg, bow):
    """The drawn endpoints projected onto the fitted line (c, dd), unless too little of the segment is supported
    by inlier edge points or the line turns or jumps too far: then the segment as drawn, with the reason. The
    result carries ``bow``, the edge points' curvature along the line (a curved edge may fail the coverage)."""
    nn = np.array([-dd[1], dd[0]])
    r = (pts - c) @ nn
    inl = np.abs(r) <= _INLIER_TOL_PX
    n_in = int(inl.sum())
    curved = bow_text(bow)
    # coverage of the segment by inlier edge points, in 1-px bins along the drawn segment
    coverage = np.unique(tbin[inl]).size / nb
    if n_in < 5 or coverage < min_coverage:
        if curved:
            return _kept(p1, p2, f"{curved}: a straight line fits only {coverage:.0%} of it", bow)
        return _kept(p1, p2, f"{_LOW_COVERAGE} {coverage:.0%} of the segment", bow)
    if abs(dd @ d) < np.cos(np.radians(max_angle_deg)):
        return _kept(p1, p2, "nearest edge turns too far from the drawn segment")
    q1 = c + ((p1 - c) @ dd) * dd
    q2 = c + ((p2 - c) @ dd) * dd
    sh = (float(np.hypot(*(q1 - p1))), float(np.hypot(*(q2 - p2))))
    if max(sh) > search_px + 1.0:
        return _kept(p1, p2, "nearest edge is too far from the drawn segment")
    fit_rms = float(np.sqrt(np.mean(r[inl] ** 2)))
    reason = f"snapped to an edge ({n_in} points, {coverage:.0%} coverage)" + (f"; {curved}" if curved else "")
    return SnapResult(q1, q2, True, reason, fit_rms, n_in, sh, bow, edge_samples(pts[inl], q1, q2))


def refine_segment(image: np.ndarray, p1, p2, *, lens=None, follow_curve: bool = True, search_px: float = 6.0,
                   sigma: float = 1.0, min_contrast: float = 0.04, max_angle_deg: float = 12.0,
                   min_coverage: float = 0.5, proximity: float = 0.35, ambiguity: float = 0.8) -> SnapResult:
    """Snap a drawn segment to the strongest straight intensity edge nearby (straight in the world: through the
    photo's lens, a curve on the photo).

    image: (H, W) gray or (H, W, C) colour float array, row 0 = top, values ~0..1.
    p1, p2: (2,) drawn endpoints in pixels.
    lens: the photo's lens, a ``solver.Intrinsics`` with distortion (None or a pinhole one: the photo's pixels).
    Through a lens the edge points are undistorted, the straight edge is found among them, and its ends and
    samples are carried back onto the photo: the snapped line follows the curve the lens makes of the edge.
    follow_curve: without a lens, an edge that bows (a lens not known yet) is followed along its curve
    (:func:`follow_curve`) when a straight line does not fit it.
    search_px: how far (perpendicular) from the drawn segment an edge may be. min_contrast: smallest
    intensity step (0..1) treated as an edge. max_angle_deg: largest turn allowed. min_coverage: fraction of
    the segment's length that must be supported by edge points. proximity: σ of the preference for edges
    near the drawn segment, as a fraction of search_px (0: no preference, the strongest edge wins).
    ambiguity: if another edge more than 1.5 px away scores at least this fraction of the best one, the
    segment is kept as drawn (1: never).
    """
    gray = np.asarray(image)
    p1 = np.asarray(p1, dtype=np.float64).reshape(2)
    p2 = np.asarray(p2, dtype=np.float64).reshape(2)
    if gray.ndim not in (2, 3) or gray.shape[0] < 1 or gray.shape[1] < 1:
        raise ValueError(f"image must be a (H, W) or (H, W, C) array, got shape {gray.shape}")
    opts = dict(search_px=search_px, sigma=sigma, min_contrast=min_contrast, max_angle_deg=max_angle_deg)
    tuning = dict(min_coverage=min_coverage, proximity=proximity, ambiguity=ambiguity)
    warp = _Warp(lens)
    if warp.lens is not None:
        a, b = warp.straight(np.array([p1, p2]))
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            return _kept(p1, p2, "segment beyond the part of the photo the lens distortion covers")
        return _to_photo(_snap_straight(gray, a, b, warp, **opts, **tuning), warp, p1, p2)
    res = _snap_straight(gray, p1, p2, warp, **opts, **tuning)
    if follow_curve and _may_curve(res):
        curve = _follow_curve(gray, p1, p2, **opts)
        if curve is not None:
            return curve
    return res


def _may_curve(res: SnapResult) -> bool:
    """Whether the straight snap's result hints at a curved edge: its edge points bow, or a straight line covers
    too little of the segment (the middle of a strongly bowed edge lies beyond the search band). Two parallel
    edges (ambiguous) or no edge at all are no hint."""
    return (res.bow is not None and res.bow.significant) or (not res.snapped and res.reason.startswith(_LOW_COVERAGE))


def _snap_straight(gray, p1, p2, warp, *, search_px, sigma, min_contrast, max_angle_deg, min_coverage, proximity,
                   ambiguity) -> SnapResult:
    """:func:`refine_segment` for a straight edge in the frame of ``warp`` (p1, p2 and the result in it)."""
    v = p2 - p1
    length = float(np.hypot(*v))

    def keep(reason):
        return _kept(p1, p2, reason)

    if not np.all(np.isfinite(v)) or length < 6.0:
        return keep("segment shorter than 6 px")
    d = v / length
    n = np.array([-d[1], d[0]])
    found = _candidate_edge_points(gray, p1, p2, d, n, length, search_px, sigma, min_contrast, max_angle_deg, warp)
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
            return _kept(p1, p2, f"{bow_text(bow)}: no single straight edge fits it", bow)
        return keep("two similar edges nearby (ambiguous)")
    line = _irls_line(pts, mag, *best)
    if line is None:
        return keep("no straight edge along the segment")
    bow = bow_near_line(pts, *line, p1, p2, BOW_BAND_PX, diagonal)
    return _checked_result(pts, tbin, nb, *line, p1, p2, d, search_px, min_coverage, max_angle_deg, bow)


def _to_photo(res: SnapResult, warp: _Warp, p1, p2) -> SnapResult:
    """A straight-frame :class:`SnapResult` of the drawn photo segment p1-p2 carried back onto the photo."""
    if not res.snapped:
        return _kept(p1, p2, res.reason, res.bow)
    q = warp.photo(np.array([res.p1, res.p2]))
    samples = warp.photo(res.samples)
    samples[0], samples[-1] = q[0], q[1]
    shift = (float(np.hypot(*(q[0] - p1))), float(np.hypot(*(q[1] - p2))))
    reason = res.reason.replace("snapped to an edge", "snapped to an edge through the lens")
    if bow_text(res.bow):
        reason = reason.replace(bow_text(res.bow), bow_text(res.bow, undistorted=True))
    return SnapResult(q[0], q[1], True, reason, res.fit_rms_px, res.n_points, shift, res.bow, samples)


def edge_samples(points, q1, q2, *, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """The samples (K, 2) of a snapped line: its ends q1 first and q2 last, between them the means of the edge
    points (M, 2) in runs of equal length along q1-q2 (about ``spacing_px`` long, at most ``max_samples`` in
    all; runs without points are left out)."""
    P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    q1, q2 = np.asarray(q1, dtype=np.float64), np.asarray(q2, dtype=np.float64)
    d = q2 - q1
    length = float(np.hypot(*d))
    if length <= 0 or not len(P):
        return np.array([q1, q2])
    t = (P - q1) @ (d / length)
    inside = (t > 0.0) & (t < length)
    k = int(np.clip(round(length / spacing_px), 1, max_samples - 2))
    b = np.minimum((t[inside] / length * k).astype(int), k - 1)
    cnt = np.bincount(b, minlength=k)
    sums = np.stack([np.bincount(b, weights=P[inside, i], minlength=k) for i in (0, 1)], axis=1)
    return np.vstack([q1, sums[cnt > 0] / cnt[cnt > 0, None], q2])


# --- curved edges (a lens not known yet) ----------------------------------------------------------------------

_CURVE_HYPOTHESES = 300
_CURVE_MIN_COVERAGE = 0.6


def _follow_curve(gray, p1, p2, *, search_px, sigma, min_contrast, max_angle_deg) -> SnapResult | None:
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
    e = _candidate_edge_points(gray, p1, p2, d, n, length, search_px + sag_max, sigma, min_contrast,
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
    [0, 1]) with the best score — per 1-px bin along the segment the strongest inlier (within _INLIER_TOL_PX) —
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
        inl = np.abs(s - (c[0] + u * (c[1] + u * c[2]))) <= _INLIER_TOL_PX
        binmax[:] = 0.0
        np.maximum.at(binmax, tbin[inl], mag[inl])
        score = binmax.sum()
        if score > best_score:
            best_score, best = score, c
    return best


def _refine_curve(u, s, coef):
    """Tukey-weighted polynomial fits of the offsets ``s`` (M,) along ``u`` (M,), starting from ``coef`` and
    narrowing the band of points taken (degree 2, then 4 when the points reach both tenths of the segment's ends).
    Returns (coefficients (deg + 1,), inliers (M,) within _INLIER_TOL_PX) or (None, None)."""
    c = np.asarray(coef, dtype=np.float64)
    for deg, band in ((2, 1.5), (2, 1.0), (4, 1.0), (4, _INLIER_TOL_PX)):
        sel = np.abs(s - np.polynomial.polynomial.polyval(u, c)) <= band
        if deg == 4 and not (np.any(sel & (u < 0.1)) and np.any(sel & (u > 0.9)) and sel.sum() >= 40):
            continue
        if sel.sum() < 3 * (deg + 1) + 2:
            return None, None
        fit = irls_quadratic(np.vander(u[sel], deg + 1, increasing=True), s[sel])
        if fit is None:
            return None, None
        c = fit[0]
    return c, np.abs(s - np.polynomial.polynomial.polyval(u, c)) <= _INLIER_TOL_PX


# --- bpy Image wrapper (duck-typed: no bpy import needed) -------------------------------------------------

_CACHE: dict = {}
_CACHE_MAX = 4


def array_from_pixels(pixels: np.ndarray, width: int, height: int, channels: int = 4) -> np.ndarray:
    """Blender-ordered flat pixels (bottom row first) -> (H, W, 3) float32 RGB (or (H, W) for 1-2 channels),
    row 0 = top."""
    a = np.asarray(pixels, dtype=np.float32).reshape(height, width, channels)[::-1]
    a = a[..., :3] if channels >= 3 else a[..., 0]
    return np.ascontiguousarray(a, dtype=np.float32)


def _image_key(image):
    return (image.name_full, tuple(image.size), image.filepath_raw, image.source,
            bool(getattr(image, "is_dirty", False)))


def image_array(image) -> np.ndarray:
    """(H, W, 3) float32 RGB of a bpy Image (row 0 = top), read once and cached per image state."""
    key = _image_key(image)
    g = _CACHE.get(key)
    if g is not None:
        return g
    width, height = int(image.size[0]), int(image.size[1])
    if width <= 0 or height <= 0:
        raise ValueError(f"image '{image.name}' has no pixels (size {width}x{height})")
    ch = int(image.channels)
    buf = np.empty(width * height * ch, dtype=np.float32)
    image.pixels.foreach_get(buf)
    g = array_from_pixels(buf, width, height, ch)
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = g
    return g


def clear_cache() -> None:
    _CACHE.clear()


def snap_on_image(image, p1, p2, **kw) -> SnapResult:
    """:func:`refine_segment` on a bpy Image (pixels read once, cached)."""
    return refine_segment(image_array(image), p1, p2, **kw)


def edge_bow(image: np.ndarray, p1, p2, *, lens=None, band_px: float = 4.0, sigma: float = 1.0,
             min_contrast: float = 0.04) -> Bow | None:
    """The :func:`bow_test` of the image edge along a line already drawn (or snapped) from ``p1`` to ``p2``.

    image: (H, W) gray or (H, W, C) colour float array, row 0 = top. The edge points within ``band_px`` of the
    segment whose gradient is nearly perpendicular to it are tested. ``lens``: the photo's lens (a
    ``solver.Intrinsics`` with distortion): the edge points along the curve it makes of the segment are tested
    undistorted (a bow left means the coefficients are off). None when there are too few of them.
    """
    img = np.asarray(image)
    warp = _Warp(lens)
    p1, p2 = warp.straight(np.asarray([p1, p2], dtype=np.float64).reshape(2, 2))
    v = p2 - p1
    length = float(np.hypot(*v))
    if not np.isfinite(length) or length < 6.0:
        return None
    d = v / length
    n = np.array([-d[1], d[0]])
    found = _candidate_edge_points(img, p1, p2, d, n, length, band_px, sigma, min_contrast, 12.0, warp)
    if found is None or len(found.xy) < 8:
        return None
    return bow_near_line(found.xy, p1, d, p1, p2, band_px, float(np.hypot(*img.shape[:2])))
