# SPDX-License-Identifier: GPL-3.0-or-later
"""The edge points in a band around a drawn segment, and the frame in which a world edge is straight (pure NumPy).

In a box around the segment the image is smoothed (Gaussian, σ≈1 px) and differentiated (colour: the channels'
structure tensor); edge pixels are the local maxima of the gradient magnitude along the dominant gradient axis,
located to sub-pixel precision by a parabola through the three magnitudes (Devernay's variant of Canny's
non-maximum suppression): :func:`_edge_points`. :func:`candidate_edge_points` keeps those strong enough, within the
band and along the segment's extent, whose gradient is nearly perpendicular to the segment (:class:`Edges`).

Lenses (issue 10): a straight world edge is a curve on a photo through a lens. :class:`Warp` maps the photo's
pixels to the ones in which the edge is straight: the same for a pinhole lens, the undistorted ones when the photo's
distortion is known (a ``solver.Intrinsics``). The edge points are found on the photo and carried into that frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ("INLIER_TOL_PX", "Edges", "Warp", "candidate_edge_points")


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


INLIER_TOL_PX = 0.75   # distance from a line within which an edge point supports it


class Warp:
    """Photo pixels <-> the pixels in which the edge is straight: the same (pinhole lens), or the undistorted ones
    of ``lens`` (a ``solver.Intrinsics`` with distortion, :mod:`solver.distortion`)."""

    def __init__(self, lens=None):
        self.lens = lens if lens is not None and getattr(lens, "has_distortion", False) else None
        if self.lens is not None:
            # (imported here: without a lens the package stands alone, tests/blender/test_snapping.py loads it so)
            from ...solver import distortion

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
class Edges:
    """Edge points near a drawn segment: ``xy`` (M, 2) in the straight frame, ``photo`` (M, 2) on the photo,
    ``mag`` (M,) gradient magnitude, ``t`` (M,) position along the segment from its start, ``s`` (M,) signed
    distance from it (straight frame)."""

    xy: np.ndarray
    photo: np.ndarray
    mag: np.ndarray
    t: np.ndarray
    s: np.ndarray


def candidate_edge_points(gray, p1, p2, d, n, length, search_px, sigma, min_contrast, max_angle_deg,
                           warp=None) -> Edges | None:
    """The edge points that may belong to the edge the user meant: strong enough, gradient nearly perpendicular
    to the drawn segment, within ``search_px`` of it and along its extent (1 px slack). p1, p2, d, n, length: the
    segment in the straight frame of ``warp`` (default: the photo's own pixels).

    Returns None if the search band lies outside the image, else the :class:`Edges`.
    """
    warp = warp or Warp()
    h, w = gray.shape[:2]
    x0, y0, x1, y1 = warp.box(p1, p2, search_px + 2.0)
    if x1 <= 0 or y1 <= 0 or x0 >= w or y0 >= h:
        return None
    pts, normal, mag = _edge_points(gray, max(0, x0), max(0, y0), min(w, x1), min(h, y1), sigma)
    # the peak gradient of a step c blurred by sigma is c / (sqrt(2 pi) sigma)
    thresh = min_contrast / (np.sqrt(2.0 * np.pi) * max(sigma, 0.5))
    if not len(pts):
        return Edges(pts, pts, mag, np.zeros(0), np.zeros(0))
    xy = warp.straight(pts)
    normal = warp.normals(pts, normal)
    rel = xy - p1
    t = rel @ d
    s = rel @ n
    cos_ok = np.abs(normal @ n) >= np.cos(np.radians(max_angle_deg + 10.0))
    with np.errstate(invalid="ignore"):
        sel = (mag >= thresh) & cos_ok & (np.abs(s) <= search_px) & (t >= -1.0) & (t <= length + 1.0)
    return Edges(xy[sel], pts[sel], mag[sel], t[sel], s[sel])
