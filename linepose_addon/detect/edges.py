# SPDX-License-Identifier: GPL-3.0-or-later
"""Sub-pixel edge points of a whole image, vectorised (no loop over pixels).

Method: the image is differentiated with separable Gaussian-derivative filters (σ ≈ 1 px); colour images use
the structure tensor of their channels (Di Zenzo: the edge strength is the square root of its largest
eigenvalue, the edge normal its eigenvector), so two colours of equal brightness still make an edge. Edge
points are the local maxima of the strength along the axis (x or y) nearest to the normal, placed to sub-pixel
precision by a parabola through the three strengths along that axis (Devernay's variant of Canny's
non-maximum suppression: the point is where the edge crosses the pixel row / column).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ("EdgePoints", "band_regions", "edge_points", "gaussian_blur", "gradient_threshold", "gray_or_colour")


@dataclass(frozen=True)
class EdgePoints:
    """Edge points of an image.

    xy (M, 2): sub-pixel positions in pixels (top-left origin, y down, pixel centres at +0.5).
    normal (M, 2): unit edge normals (the direction of the strongest change; its sign is arbitrary).
    strength (M,): gradient magnitude at the point (intensity units per pixel).
    pixel (M, 2) int: (row, column) of the pixel each point was found at.
    shape: (H, W) of the image.
    """

    xy: np.ndarray
    normal: np.ndarray
    strength: np.ndarray
    pixel: np.ndarray
    shape: tuple

    def __len__(self) -> int:
        return len(self.xy)

    def take(self, keep: np.ndarray) -> EdgePoints:
        """The points selected by ``keep`` (bool mask or indices)."""
        return EdgePoints(self.xy[keep], self.normal[keep], self.strength[keep], self.pixel[keep], self.shape)

    @staticmethod
    def concat(parts, shape) -> EdgePoints:
        """The points of ``parts`` (EdgePoints of disjoint regions of one image of ``shape`` (H, W)) as one set,
        in the order :func:`edge_points` gives for the whole image (row-major by pixel)."""
        parts = list(parts)
        if not parts:
            return EdgePoints(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2), dtype=np.int64),
                              tuple(shape))
        pixel = np.concatenate([p.pixel for p in parts])
        order = np.lexsort((pixel[:, 1], pixel[:, 0]))
        return EdgePoints(np.concatenate([p.xy for p in parts])[order],
                          np.concatenate([p.normal for p in parts])[order],
                          np.concatenate([p.strength for p in parts])[order], pixel[order], tuple(shape))


def gray_or_colour(image) -> np.ndarray:
    """(H, W, C) float32 view of an (H, W) or (H, W, C) image (C = 1..4; an alpha channel is dropped)."""
    a = np.asarray(image)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[0] < 1 or a.shape[1] < 1 or not 1 <= a.shape[2] <= 4:
        raise ValueError(f"image must be a (H, W) or (H, W, C) array, got shape {a.shape}")
    if a.shape[2] in (2, 4):
        a = a[..., :-1]
    return np.asarray(a, dtype=np.float32)


def _kernels(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """(smoothing, derivative) correlation kernels of σ: the smoothing sums to 1, the derivative gives 1 on
    the ramp f(x) = x."""
    r = max(1, int(np.ceil(3.0 * sigma)))
    x = np.arange(-r, r + 1, dtype=np.float64)
    g = np.exp(-0.5 * (x / sigma) ** 2)
    smooth = g / g.sum()
    deriv = x * g / np.sum(x * x * g)
    return smooth.astype(np.float32), deriv.astype(np.float32)


def _correlate(a: np.ndarray, w: np.ndarray, axis: int) -> np.ndarray:
    """1D correlation of ``a`` (H, W, C) with the odd-length kernel ``w`` along ``axis`` (0 or 1), borders
    repeated: ``out[i] = Σ_k w[k] · a[i + k − r]`` (symmetric and antisymmetric kernels fold their taps)."""
    r = len(w) // 2
    pad = [(0, 0)] * a.ndim
    pad[axis] = (r, r)
    p = np.pad(a, pad, mode="edge")
    n = a.shape[axis]

    def tap(k):
        sl = [slice(None)] * a.ndim
        sl[axis] = slice(k, k + n)
        return p[tuple(sl)]

    out = np.multiply(tap(r), w[r]) if w[r] != 0.0 else np.zeros_like(a)
    tmp = np.empty_like(out)
    sym = np.allclose(w, w[::-1])
    for k in range(r):
        wk = w[k]
        if wk == 0.0:
            continue
        # w[2r - k] = ±w[k]: one multiply for the pair of taps
        np.add(tap(k), tap(2 * r - k), out=tmp) if sym else np.subtract(tap(k), tap(2 * r - k), out=tmp)
        tmp *= wk
        out += tmp
    return out


def gaussian_blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of the first two axes of ``a`` ((H, W) or (H, W, C)), borders repeated."""
    smooth, _ = _kernels(sigma)
    b = np.asarray(a, dtype=np.float32)
    squeeze = b.ndim == 2
    if squeeze:
        b = b[..., None]
    b = _correlate(_correlate(b, smooth, 0), smooth, 1)
    return b[..., 0] if squeeze else b


def _structure(img: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(strength (H, W), normal x, normal y) of the colour structure tensor of ``img`` (H, W, C)."""
    smooth, deriv = _kernels(sigma)
    gx = _correlate(_correlate(img, smooth, 0), deriv, 1)
    gy = _correlate(_correlate(img, smooth, 1), deriv, 0)
    if img.shape[2] == 1:
        gx, gy = gx[..., 0], gy[..., 0]
        mag = np.hypot(gx, gy)
        inv = np.where(mag > 0, 1.0 / np.maximum(mag, 1e-30), 0.0).astype(np.float32)
        return mag, gx * inv, gy * inv
    jxx = np.einsum("ijk,ijk->ij", gx, gx)
    jyy = np.einsum("ijk,ijk->ij", gy, gy)
    jxy = np.einsum("ijk,ijk->ij", gx, gy)
    diff = jxx - jyy
    root = np.sqrt(diff * diff + 4.0 * jxy * jxy)
    mag = np.sqrt(np.maximum(0.5 * (jxx + jyy + root), 0.0))
    # eigenvector of the largest eigenvalue, in the form without cancellation for the sign of jxx - jyy
    pos = diff >= 0
    vx = np.where(pos, diff + root, 2.0 * jxy)
    vy = np.where(pos, 2.0 * jxy, root - diff)
    nrm = np.hypot(vx, vy)
    flat = nrm <= 0
    vx = np.where(flat, 0.0, vx)
    vy = np.where(flat, 1.0, vy)
    nrm = np.where(flat, 1.0, nrm)
    return mag, (vx / nrm).astype(np.float32), (vy / nrm).astype(np.float32)


def gradient_threshold(min_contrast: float, sigma: float) -> float:
    """The gradient peak of an ideal step of height ``min_contrast`` blurred by σ: ``c / (√(2π) σ)``."""
    return float(min_contrast) / (np.sqrt(2.0 * np.pi) * max(float(sigma), 0.5))


def band_regions(shape, region=None, band_pixels: int = 1_000_000) -> list[tuple[int, int, int, int]]:
    """Horizontal bands (x0, y0, x1, y1) covering ``region`` (or the whole image of ``shape`` (H, W)), each of
    about ``band_pixels`` pixels: :func:`edge_points` of each band, joined with :meth:`EdgePoints.concat`, are
    the edge points of the whole (each band's filters see a margin beyond it)."""
    H, W = shape[:2]
    x0, y0, x1, y1 = (0, 0, W, H) if region is None else (
        int(np.floor(region[0])), int(np.floor(region[1])), int(np.ceil(region[2])), int(np.ceil(region[3])))
    x0, y0, x1, y1 = max(0, min(x0, x1)), max(0, min(y0, y1)), min(W, max(x0, x1)), min(H, max(y0, y1))
    rows = max(32, int(band_pixels) // max(x1 - x0, 1))
    return [(x0, y, x1, min(y + rows, y1)) for y in range(y0, y1, rows)] or [(x0, y0, x1, y1)]


def edge_points(image, *, sigma: float = 1.0, min_contrast: float = 0.03, region=None) -> EdgePoints:
    """Sub-pixel edge points of an image (see the module docstring).

    image: (H, W) gray or (H, W, C) colour array, row 0 = top, values ~0..1.
    sigma: σ of the Gaussian derivative, px. min_contrast: smallest step (0..1) kept as an edge.
    region: optional (x0, y0, x1, y1) in pixels: only points inside it are returned (the filters still see a
    margin around it, so the result inside is the same as for the whole image).
    """
    img = gray_or_colour(image)
    H, W = img.shape[:2]
    ox = oy = 0
    x0, y0, x1, y1 = 0, 0, W, H
    if region is not None:
        x0, y0, x1, y1 = (int(np.floor(region[0])), int(np.floor(region[1])),
                          int(np.ceil(region[2])), int(np.ceil(region[3])))
        x0, y0, x1, y1 = max(0, min(x0, x1)), max(0, min(y0, y1)), min(W, max(x0, x1)), min(H, max(y0, y1))
        m = int(np.ceil(3.0 * sigma)) + 3
        ox, oy = max(0, x0 - m), max(0, y0 - m)
        img = img[oy:min(H, y1 + m), ox:min(W, x1 + m)]
    empty = EdgePoints(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2), dtype=np.int64), (H, W))
    if img.shape[0] < 3 or img.shape[1] < 3 or x1 <= x0 or y1 <= y0:
        return empty
    mag, nx, ny = _structure(img, sigma)
    h, w = mag.shape
    thr = gradient_threshold(min_contrast, sigma)
    inner = mag[1:-1, 1:-1]
    rr, cc = np.nonzero(inner > thr)
    if not len(rr):
        return empty
    rr += 1
    cc += 1
    m = mag[rr, cc]
    ex, ey = nx[rr, cc], ny[rr, cc]
    horiz = np.abs(ex) >= np.abs(ey)
    flat = mag.ravel()
    k = rr * w + cc
    step = np.where(horiz, 1, w)
    a = flat[k - step]
    c = flat[k + step]
    is_max = (m > a) & (m >= c)
    rr, cc, m, a, c, ex, ey, horiz = (v[is_max] for v in (rr, cc, m, a, c, ex, ey, horiz))
    den = a - 2.0 * m + c
    delta = np.clip(0.5 * (a - c) / np.where(den < 0, den, -1.0), -0.5, 0.5)
    delta = np.where(den < 0, delta, 0.0)
    px = cc + ox + 0.5 + np.where(horiz, delta, 0.0)
    py = rr + oy + 0.5 + np.where(horiz, 0.0, delta)
    keep = (px >= x0) & (px < x1) & (py >= y0) & (py < y1)
    xy = np.stack([px, py], axis=1).astype(np.float64)[keep]
    normal = np.stack([ex, ey], axis=1).astype(np.float64)[keep]
    pixel = np.stack([rr + oy, cc + ox], axis=1).astype(np.int64)[keep]
    return EdgePoints(xy, normal, m.astype(np.float64)[keep], pixel, (H, W))
