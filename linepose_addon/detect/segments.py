# SPDX-License-Identifier: GPL-3.0-or-later
"""Straight edge segments of an image: edge points grouped into straight runs, ranked by strength.

Method (every step vectorised over all points / segments at once):

1. Edge points (:mod:`.edges`), sub-pixel, with their normals.
2. Linking: two edge points found at pixels up to 2 apart are linked when their normals agree within
   ``link_angle_deg`` and each lies on the other's edge line within ``link_offset_px`` (so the two parallel edges
   of a thin stripe stay apart). The linked points' connected components (:mod:`.components`) are chains.
3. Splitting: a chain is fitted by a total-least-squares line (moments with ``np.bincount``); a chain that
   strays from it by more than ``straight_px`` is split where it lies farthest from the chord between its ends
   (Douglas–Peucker, all chains in one round), until every piece is straight.
4. Merging: pieces on one line (angle within ``merge_angle_deg``, each end within ``merge_offset_px`` of the
   other's line) that overlap or are separated by a gap up to ``merge_gap_px`` (e.g. where the two sides of an
   edge have the same colour for a while) are joined; joined groups are refitted from their summed moments.
5. Segments shorter than ``min_length_px`` are dropped; the rest are ranked by strength (the sum of the gradient
   magnitudes of their points: contrast times length).

A segment keeps its edge points (``points``, ordered along it): the samples a 2D line takes from a detection.

A photo with a known lens (``lens``: an ``Intrinsics`` with distortion) is grouped in UNDISTORTED (pinhole)
pixels: the edge points are linked where they were found (a link spans 2 px, where the lens does not bend an
edge measurably), then undistorted (``solver.distortion.undistort``), and steps 3–5 run on the undistorted
points, so an edge that is straight in the world but curved by the lens comes out as one segment. Its record
stays in photo (distorted) pixels: the ends are the fitted line's ends distorted back, ``points`` are the edge
points as found, ``length`` the distance between the distorted ends; ``rms_px`` is measured in undistorted
pixels. :func:`detection_samples` gives the points a 2D line made from it carries for the solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ...solver import Intrinsics
from ...solver.distortion import distort, undistort
from .components import components
from .edges import EdgePoints, band_regions, edge_points, gray_or_colour

__all__ = ("DetectOptions", "Detections", "detect_segments", "detect_steps", "detection_samples",
           "group_edge_points", "line_samples")


@dataclass(frozen=True)
class DetectOptions:
    """Tuning of :func:`detect_segments`; the defaults are what ``headless.detect_lines`` uses."""

    sigma: float = 1.0              #: σ of the Gaussian derivative, px
    min_contrast: float = 0.02      #: smallest intensity step (0..1, linear) that is an edge
    min_length_px: float = 12.0     #: shortest segment kept, px
    link_angle_deg: float = 12.0    #: largest turn between linked neighbouring edge points
    link_offset_px: float = 0.75    #: how far a neighbour may lie off a point's edge line, px
    straight_px: float = 1.0        #: largest distance of a segment's points from its line, px
    merge_angle_deg: float = 2.0    #: largest angle between two pieces joined into one segment
    merge_offset_px: float = 1.0    #: how far a piece's ends may lie off the other's line, px
    merge_gap_px: float = 16.0      #: largest gap bridged between two pieces of one line, px
    max_split_rounds: int = 16      #: rounds of Douglas–Peucker splitting


@dataclass(frozen=True)
class Detections:
    """Straight edge segments of an image, strongest first.

    p1, p2 (N, 2): end points, px (on the fitted line, at the first and last edge point).
    strength (N,): sum of the gradient magnitudes of the segment's edge points (≈ contrast × length).
    contrast (N,): mean intensity step across the segment (0..1).
    length (N,): |p2 − p1|, px. rms_px (N,): RMS distance of the edge points from the line.
    points (P, 2): the edge points of all segments, segment after segment, ordered from p1 to p2.
    offsets (N + 1,): segment i owns ``points[offsets[i]:offsets[i + 1]]``.
    shape: (H, W) of the image.
    lens: the intrinsics whose undistorted pixels the segments are straight in (None: straight as found).
    """

    p1: np.ndarray
    p2: np.ndarray
    strength: np.ndarray
    contrast: np.ndarray
    length: np.ndarray
    rms_px: np.ndarray
    points: np.ndarray
    offsets: np.ndarray
    shape: tuple = (0, 0)
    seconds: float = field(default=0.0, compare=False)
    lens: Intrinsics | None = None

    def __len__(self) -> int:
        return len(self.p1)

    def samples(self, i: int) -> np.ndarray:
        """(M, 2) edge points of segment ``i``, ordered from p1 to p2."""
        return self.points[self.offsets[i]:self.offsets[i + 1]]

    @property
    def segments(self) -> np.ndarray:
        """(N, 2, 2) end points."""
        return np.stack([self.p1, self.p2], axis=1)

    def take(self, keep) -> Detections:
        """The segments selected by ``keep`` (bool mask or indices), in that order."""
        idx = np.arange(len(self))[keep]
        counts = np.diff(self.offsets)[idx]
        starts = self.offsets[idx]
        gather = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(counts.sum())
        return Detections(self.p1[idx], self.p2[idx], self.strength[idx], self.contrast[idx], self.length[idx],
                          self.rms_px[idx], self.points[gather.astype(np.int64)],
                          np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), self.shape, self.seconds,
                          self.lens)


def _empty(shape) -> Detections:
    z2 = np.zeros((0, 2))
    return Detections(z2, z2, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), z2,
                      np.zeros(1, dtype=np.int64), tuple(shape))


# --- 2. linking -------------------------------------------------------------------------------------------

_OFFSETS = ((0, 1), (1, -1), (1, 0), (1, 1), (0, 2), (2, 0), (1, 2), (2, 1), (2, -1), (1, -2), (2, 2), (2, -2))


def _links(ep: EdgePoints, opts: DetectOptions) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (a, b) of linked edge points (see the module docstring)."""
    H, W = ep.shape
    r, c = ep.pixel[:, 0], ep.pixel[:, 1]
    grid = np.full(H * W, -1, dtype=np.int64)
    grid[r * W + c] = np.arange(len(ep))
    cos_max = np.cos(np.radians(opts.link_angle_deg))
    la, lb = [], []
    for dr, dc in _OFFSETS:
        rr, cc = r + dr, c + dc
        ok = (rr < H) & (cc >= 0) & (cc < W)
        a = np.nonzero(ok)[0]
        b = grid[rr[a] * W + cc[a]]
        a, b = a[b >= 0], b[b >= 0]
        na, nb = ep.normal[a], ep.normal[b]
        d = ep.xy[b] - ep.xy[a]
        good = (np.abs(np.einsum("ij,ij->i", na, nb)) >= cos_max)
        good &= np.abs(np.einsum("ij,ij->i", d, na)) <= opts.link_offset_px
        good &= np.abs(np.einsum("ij,ij->i", d, nb)) <= opts.link_offset_px
        la.append(a[good])
        lb.append(b[good])
    return np.concatenate(la), np.concatenate(lb)


# --- 3. fitting and splitting -----------------------------------------------------------------------------

def _moments(labels: np.ndarray, xy: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """(n, 6) weighted moments [Σw, Σwx, Σwy, Σwxx, Σwxy, Σwyy] per label (labels < 0 left out)."""
    ok = labels >= 0
    lab, x, y, ww = labels[ok], xy[ok, 0], xy[ok, 1], w[ok]
    cols = (ww, ww * x, ww * y, ww * x * x, ww * x * y, ww * y * y)
    return np.stack([np.bincount(lab, weights=v, minlength=n) for v in cols], axis=1)


def _fit(mom: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centroid (n, 2), unit direction (n, 2), mean squared distance from the line (n,)) of the TLS lines of
    the moments ``mom`` (n, 6)."""
    sw = np.maximum(mom[:, 0], 1e-300)
    cx, cy = mom[:, 1] / sw, mom[:, 2] / sw
    sxx = mom[:, 3] / sw - cx * cx
    sxy = mom[:, 4] / sw - cx * cy
    syy = mom[:, 5] / sw - cy * cy
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    half = 0.5 * (sxx + syy)
    lam_min = half - np.sqrt(np.maximum(0.25 * (sxx - syy) ** 2 + sxy * sxy, 0.0))
    return np.stack([cx, cy], axis=1), d, np.maximum(lam_min, 0.0)


def _group_bounds(sorted_labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index, label) of each run of equal values in a sorted label array."""
    start = np.concatenate([[0], np.nonzero(np.diff(sorted_labels))[0] + 1])
    return start, sorted_labels[start]


def _straightness(xy: np.ndarray, labels: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position t (M,) of each point along its chain's TLS line, largest distance (n,) of a chain's points
    from that line)."""
    n = int(labels.max()) + 1
    c, d, _ = _fit(_moments(labels, xy, w, n))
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


def _split(ep: EdgePoints, labels: np.ndarray, opts: DetectOptions) -> np.ndarray:
    for _ in range(opts.max_split_rounds):
        labels, changed = _split_round(ep.xy, labels, ep.strength, opts.straight_px)
        if not changed:
            break
        _, labels = np.unique(labels, return_inverse=True)
    return labels


def _unbend(ep: EdgePoints, linked: EdgePoints, labels: np.ndarray, opts: DetectOptions) -> np.ndarray:
    """The chains still bent after splitting (two edges crossing at a shallow angle, linked where they cross,
    form an X whose every stretch along its line holds both arms) linked again with a third of the link angle
    and split again; what is still bent then is left out (one label per point: too short to be kept)."""
    _, worst = _straightness(ep.xy, labels, ep.strength)
    bent = worst > opts.straight_px
    if not bent.any():
        return labels
    idx = np.nonzero(bent[labels])[0]
    strict = replace(opts, link_angle_deg=opts.link_angle_deg / 3.0)
    a, b = _links(linked.take(idx), strict)
    new = labels.copy()
    new[idx] = int(labels.max()) + 1 + components(len(idx), a, b)
    _, new = np.unique(new, return_inverse=True)
    new = _split(ep, new, opts)
    _, worst = _straightness(ep.xy, new, ep.strength)
    still = np.nonzero(worst[new] > opts.straight_px)[0]
    new[still] = int(new.max()) + 1 + np.arange(len(still))
    return np.unique(new, return_inverse=True)[1]


# --- 4. merging -------------------------------------------------------------------------------------------

@dataclass
class _Pieces:
    """Straight pieces: moments (n, 6) and the end points along their own lines."""

    mom: np.ndarray
    c: np.ndarray
    d: np.ndarray
    t0: np.ndarray
    t1: np.ndarray

    @property
    def ends(self) -> tuple[np.ndarray, np.ndarray]:
        return self.c + self.t0[:, None] * self.d, self.c + self.t1[:, None] * self.d


def _pieces(xy: np.ndarray, labels: np.ndarray, w: np.ndarray, n: int) -> _Pieces:
    mom = _moments(labels, xy, w, n)
    c, d, _ = _fit(mom)
    t = np.einsum("ij,ij->i", xy - c[labels], d[labels])
    t0 = np.full(n, np.inf)
    t1 = np.full(n, -np.inf)
    np.minimum.at(t0, labels, t)
    np.maximum.at(t1, labels, t)
    return _Pieces(mom, c, d, t0, t1)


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


def _merge(P: _Pieces, opts: DetectOptions) -> np.ndarray:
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
    c, d, _ = _fit(mom)
    nrm_g = np.stack([-d[:, 1], d[:, 0]], axis=1)
    dev = np.maximum(np.abs(np.einsum("ij,ij->i", e1 - c[groups], nrm_g[groups])),
                     np.abs(np.einsum("ij,ij->i", e2 - c[groups], nrm_g[groups])))
    worst = np.zeros(m)
    np.maximum.at(worst, groups, dev)
    bent = worst[groups] > opts.straight_px
    return np.where(bent, m + np.arange(n), groups)


# --- 5. the record ----------------------------------------------------------------------------------------

def _record(ep: EdgePoints, labels: np.ndarray, opts: DetectOptions, lens: Intrinsics | None = None,
            photo_xy: np.ndarray | None = None) -> Detections:
    """The segments of the labelled points (fitted in ``ep.xy``); with a ``lens``, ``ep.xy`` are undistorted and
    ``photo_xy`` the same points as found: the record is put back into photo pixels (module docstring)."""
    keep = labels >= 0
    xy, w, lab = ep.xy[keep], ep.strength[keep], labels[keep]
    if not len(lab):
        return _empty(ep.shape)
    _, lab = np.unique(lab, return_inverse=True)
    n = int(lab.max()) + 1
    mom = _moments(lab, xy, w, n)
    c, d, msd = _fit(mom)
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


def _undistorted(ep: EdgePoints, lens: Intrinsics) -> tuple[EdgePoints, EdgePoints]:
    """(the points as found, the same points undistorted), leaving out the few that have no pinhole point (beyond
    the radius where the lens folds, in the extreme corners of a strongly distorted photo)."""
    xy = undistort(lens, ep.xy)
    ok = np.isfinite(xy).all(axis=1)
    if not ok.all():
        ep, xy = ep.take(ok), xy[ok]
    return ep, EdgePoints(xy, ep.normal, ep.strength, ep.pixel, ep.shape)


def group_edge_points(ep: EdgePoints, opts: DetectOptions | None = None, lens: Intrinsics | None = None
                      ) -> Detections:
    """Straight segments of edge points ``ep`` (steps 2–5 of the module docstring); ``lens``: the photo's
    intrinsics when its lens distortion is known (straight in undistorted pixels; None or no distortion: as
    found)."""
    opts = opts or DetectOptions()
    found = None
    if lens is not None and lens.has_distortion:
        found, ep = _undistorted(ep, lens)
    else:
        lens = None
    if len(ep) < 2:
        return _empty(ep.shape)
    linked = ep if found is None else found
    a, b = _links(linked, opts)
    labels = _unbend(ep, linked, _split(ep, components(len(ep), a, b), opts), opts)
    # chains too short to matter are left out of the merge
    n = int(labels.max()) + 1
    P = _pieces(ep.xy, labels, ep.strength, n)
    small = (P.t1 - P.t0) < 3.0
    labels = np.where(small[labels], -1, labels)
    keep_lab = np.nonzero(~small)[0]
    remap = np.full(n, -1)
    remap[keep_lab] = np.arange(len(keep_lab))
    labels = np.where(labels >= 0, remap[np.maximum(labels, 0)], -1)
    if len(keep_lab):
        P = _Pieces(P.mom[keep_lab], P.c[keep_lab], P.d[keep_lab], P.t0[keep_lab], P.t1[keep_lab])
        groups = _merge(P, opts)
        labels = np.where(labels >= 0, groups[np.maximum(labels, 0)], -1)
    return _record(ep, labels, opts, lens, None if found is None else found.xy)


def detect_steps(image, opts: DetectOptions | None = None, *, region=None, band_pixels: int = 1_000_000,
                 lens: Intrinsics | None = None):
    """:func:`detect_segments` in steps: a generator that yields the fraction done (0..1) before each band of
    about ``band_pixels`` pixels is searched for edge points and before they are grouped, and returns the
    Detections (the same as in one step: each band's filters see a margin beyond it)."""
    import time

    t0 = time.perf_counter()
    opts = opts or DetectOptions()
    img = gray_or_colour(image)
    bands = band_regions(img.shape, region, band_pixels)
    parts = []
    for i, band in enumerate(bands):
        yield 0.9 * i / len(bands)
        parts.append(edge_points(img, sigma=opts.sigma, min_contrast=opts.min_contrast, region=band))
    yield 0.9
    det = group_edge_points(EdgePoints.concat(parts, img.shape[:2]), opts, lens)
    return Detections(det.p1, det.p2, det.strength, det.contrast, det.length, det.rms_px, det.points, det.offsets,
                      det.shape, time.perf_counter() - t0, det.lens)


def detect_segments(image, opts: DetectOptions | None = None, *, region=None, lens: Intrinsics | None = None
                    ) -> Detections:
    """Straight edge segments of ``image`` ((H, W) or (H, W, C), row 0 = top), strongest first; ``region``
    (x0, y0, x1, y1) px limits the search to a rectangle; ``lens`` (Intrinsics with distortion): straight in
    undistorted pixels, recorded in the photo's (module docstring)."""
    steps = detect_steps(image, opts, region=region, lens=lens)
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


def line_samples(points: np.ndarray, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """A few samples (K, 2) along an edge from its edge points (M, 2) ordered along it: the means of
    ``K = clip(length / spacing_px, 2, max_samples)`` runs of consecutive points (the first and last samples
    are the ends' neighbourhoods). For a 2D line's ``samples``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return pts.copy()
    length = float(np.hypot(*(pts[-1] - pts[0])))
    k = int(np.clip(round(length / spacing_px), 2, max_samples))
    k = min(k, len(pts))
    bins = np.minimum((np.arange(len(pts)) * k) // len(pts), k - 1)
    cnt = np.bincount(bins, minlength=k)
    return np.stack([np.bincount(bins, weights=pts[:, i], minlength=k) / cnt for i in (0, 1)], axis=1)


def detection_samples(D: Detections, i: int, max_samples: int = 16, spacing_px: float = 12.0) -> np.ndarray:
    """The points (K, 2) photo px a 2D line made from segment ``i`` carries: its two ends, and between them the
    means of runs of its edge points (:func:`line_samples`; at most ``max_samples`` in all). Along a curved
    (distorted) edge they follow the curve."""
    inner = line_samples(D.samples(i), max_samples - 2, spacing_px)
    return np.concatenate([D.p1[i][None], inner, D.p2[i][None]])
