# SPDX-License-Identifier: GPL-3.0-or-later
"""Synthetic photos with known straight edges for the detector's tests (pure NumPy, no bpy).

``scene(seed, ...)`` renders coloured convex polygons over a cluttered background, anti-aliased by
supersampling (box filter), then degrades it as a camera and its JPEG would: Gaussian blur, noise, and JPEG
(8×8 DCT of YCbCr quantised with the standard tables at a given quality). The true edges are the polygons'
sides, cut where a later polygon covers them.
"""

from __future__ import annotations

import numpy as np

_Q_LUMA = np.array([16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69, 56,
                    14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113,
                    92, 49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99], float).reshape(8, 8)
_Q_CHROMA = np.full((8, 8), 99.0)
_Q_CHROMA[:4, :4] = np.array([17, 18, 24, 47, 18, 21, 26, 66, 24, 26, 56, 99, 47, 66, 99, 99], float).reshape(4, 4)


def _dct_matrix() -> np.ndarray:
    k, n = np.mgrid[0:8, 0:8]
    D = np.cos((2 * n + 1) * k * np.pi / 16.0) * np.sqrt(2.0 / 8.0)
    D[0] /= np.sqrt(2.0)
    return D


def jpeg(rgb: np.ndarray, quality: int = 75) -> np.ndarray:
    """JPEG round trip of an (H, W, 3) image in 0..1 (H, W multiples of 8): YCbCr, 8×8 DCT, quantisation."""
    s = 5000.0 / quality if quality < 50 else 200.0 - 2.0 * quality
    D = _dct_matrix()
    x = np.clip(rgb, 0, 1) * 255.0
    ycc = np.stack([0.299 * x[..., 0] + 0.587 * x[..., 1] + 0.114 * x[..., 2],
                    128 - 0.168736 * x[..., 0] - 0.331264 * x[..., 1] + 0.5 * x[..., 2],
                    128 + 0.5 * x[..., 0] - 0.418688 * x[..., 1] - 0.081312 * x[..., 2]], axis=-1) - 128.0
    H, W = rgb.shape[:2]
    out = np.empty_like(ycc)
    for ch, table in ((0, _Q_LUMA), (1, _Q_CHROMA), (2, _Q_CHROMA)):
        q = np.clip(np.floor((table * s + 50) / 100), 1, 255)
        b = ycc[..., ch].reshape(H // 8, 8, W // 8, 8).transpose(0, 2, 1, 3)
        c = np.round(D @ b @ D.T / q) * q
        out[..., ch] = (D.T @ c @ D).transpose(0, 2, 1, 3).reshape(H, W)
    y, cb, cr = out[..., 0] + 128.0, out[..., 1], out[..., 2]
    back = np.stack([y + 1.402 * cr, y - 0.344136 * cb - 0.714136 * cr, y + 1.772 * cb], axis=-1)
    return np.clip(np.round(back), 0, 255) / 255.0


def blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur (edges repeated) of an (H, W, C) image."""
    r = int(np.ceil(3 * sigma))
    x = np.arange(-r, r + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    k /= k.sum()
    for axis in (0, 1):
        pad = [(0, 0)] * img.ndim
        pad[axis] = (r, r)
        p = np.pad(img, pad, mode="edge")
        n = img.shape[axis]
        img = sum(kk * np.take(p, range(i, i + n), axis=axis) for i, kk in enumerate(k))
    return img


def _polygon(rng, w, h):
    c = rng.uniform([0.15 * w, 0.15 * h], [0.85 * w, 0.85 * h])
    nv = int(rng.integers(3, 7))
    ang = np.sort(rng.uniform(0, 2 * np.pi, nv))
    ang = ang + 0.0 if np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi])).max() < np.pi else \
        np.arange(nv) * 2 * np.pi / nv + rng.uniform(0, 2 * np.pi)
    rad = rng.uniform(0.08, 0.22) * min(w, h) * rng.uniform(0.8, 1.2, nv)
    return c + np.stack([np.cos(ang) * rad, np.sin(ang) * rad], axis=1)


def _inside(verts, X, Y):
    k = len(verts)
    area = 0.5 * sum(verts[i, 0] * verts[(i + 1) % k, 1] - verts[(i + 1) % k, 0] * verts[i, 1] for i in range(k))
    inside = np.ones(X.shape, bool)
    for i in range(k):
        a, b = verts[i], verts[(i + 1) % k]
        cr = (b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0])
        inside &= (cr >= 0) if area > 0 else (cr <= 0)
    return inside


def scene(seed: int = 0, w: int = 320, h: int = 240, n_polys: int = 6, ss: int = 6, clutter: float = 0.0,
          blur_px: float = 0.0, noise: float = 0.0, quality: int | None = None):
    """(image (h, w, 3) row 0 = top, true edges [(a (2,), b (2,))] px): see the module docstring.

    clutter: amplitude of a smooth random background texture (0..1); blur_px: σ of the lens blur; noise: σ of
    Gaussian noise; quality: JPEG quality (None: no JPEG).
    """
    rng = np.random.default_rng(seed)
    ys = (np.arange(h * ss) + 0.5) / ss
    xs = (np.arange(w * ss) + 0.5) / ss
    X, Y = np.meshgrid(xs, ys)
    base = rng.uniform(0.2, 0.8, 3)
    img = np.broadcast_to(base, X.shape + (3,)).copy()
    if clutter > 0:
        coarse = rng.uniform(-clutter, clutter, (h // 16 + 2, w // 16 + 2, 3))
        iy = np.clip((Y / 16).astype(int), 0, coarse.shape[0] - 1)
        ix = np.clip((X / 16).astype(int), 0, coarse.shape[1] - 1)
        img += coarse[iy, ix]
    polys = [_polygon(rng, w, h) for _ in range(n_polys)]
    cover = []
    for verts in polys:
        m = _inside(verts, X, Y)
        img[m] = rng.uniform(0.05, 0.95, 3)
        cover.append(m)
    img = img.reshape(h, ss, w, ss, 3).mean(axis=(1, 3))
    if blur_px > 0:
        img = blur(img, blur_px)
    if noise > 0:
        img = img + rng.normal(0.0, noise, img.shape)
    if quality is not None:
        img = jpeg(img, quality)
    edges = []
    for k, verts in enumerate(polys):
        later = [p for p in polys[k + 1:]]
        for i in range(len(verts)):
            a, b = verts[i], verts[(i + 1) % len(verts)]
            edges.extend(_visible_pieces(a, b, later, w, h))
    return np.clip(img, 0.0, 1.0).astype(np.float32), edges


def _visible_pieces(a, b, later, w, h, n=400, margin=3.0):
    """The pieces of the segment a-b not covered by any polygon of ``later`` and inside the image."""
    t = np.linspace(0.0, 1.0, n)
    P = a[None] + t[:, None] * (b - a)[None]
    vis = (P[:, 0] > margin) & (P[:, 0] < w - margin) & (P[:, 1] > margin) & (P[:, 1] < h - margin)
    for verts in later:
        vis &= ~_inside(verts, P[:, 0], P[:, 1])
    pieces, start = [], None
    for i, v in enumerate(np.append(vis, False)):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - 1 > start:
                pieces.append((P[start], P[i - 1]))
            start = None
    return pieces


def bilinear(img: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Values of ``img`` (H, W, C), row 0 = top, at the pixel positions ``xy`` (..., 2) (pixel centres at +0.5;
    borders repeated): bilinear interpolation."""
    H, W = img.shape[:2]
    x = np.clip(xy[..., 0] - 0.5, 0.0, W - 1.0)
    y = np.clip(xy[..., 1] - 0.5, 0.0, H - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.int64), W - 2)
    y0 = np.minimum(np.floor(y).astype(np.int64), H - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    return ((1 - fy) * ((1 - fx) * img[y0, x0] + fx * img[y0, x0 + 1])
            + fy * ((1 - fx) * img[y0 + 1, x0] + fx * img[y0 + 1, x0 + 1]))


def through_lens(img: np.ndarray, undistort) -> np.ndarray:
    """The pinhole image ``img`` (H, W, C), row 0 = top, as a lens shows it: each output (distorted) pixel takes
    the pinhole image at ``undistort(its centre)`` (a callable on pixel positions (..., 2) -> (..., 2)),
    bilinear; where no pinhole point maps there (NaN) the border is repeated."""
    H, W = img.shape[:2]
    X, Y = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    src = undistort(np.stack([X, Y], axis=-1))
    src = np.where(np.isfinite(src), src, np.stack([X, Y], axis=-1))
    return bilinear(np.asarray(img, dtype=np.float64), src)


def lines_through_lens(seed: int, w: int, h: int, undistort, n_lines: int = 5, ss: int = 3,
                       contrast=(0.08, 0.14)):
    """(image (h, w, 3) row 0 = top, lines [(a (2,), b (2,))] pinhole px): ``n_lines`` straight world edges
    across the whole frame, seen through a lens. Each line adds a colour step (random sign, ``contrast`` per
    channel) on one side of it, so every line is one long edge of constant contrast; the image is rendered
    through the lens directly: each of the ``ss`` × ``ss`` samples of an output (distorted) pixel takes the
    pinhole scene at ``undistort(sample)`` (a callable on pixel positions (..., 2) -> (..., 2)), box-filtered.
    The lines' ends ``a``, ``b`` lie on the pinhole frame's border, grown by 25 %."""
    rng = np.random.default_rng(seed)
    ys = (np.arange(h * ss) + 0.5) / ss
    xs = (np.arange(w * ss) + 0.5) / ss
    X, Y = np.meshgrid(xs, ys)
    P = undistort(np.stack([X, Y], axis=-1))
    img = np.full(X.shape + (3,), 0.5)
    lines = []
    centre = np.array([w, h]) / 2.0
    for _ in range(n_lines):
        p = centre + rng.uniform(-0.3, 0.3, 2) * np.array([w, h])
        th = rng.uniform(0, np.pi)
        u = np.array([np.cos(th), np.sin(th)])
        n = np.array([-u[1], u[0]])
        reach = 0.625 * np.hypot(w, h)
        lines.append((p - reach * u, p + reach * u))
        side = ((P - p) @ n) > 0
        step = rng.uniform(*contrast, 3) * rng.choice([-1.0, 1.0], 3)
        img += np.where(side[..., None], step, 0.0)
    img = img.reshape(h, ss, w, ss, 3).mean(axis=(1, 3))
    return np.clip(img, 0.0, 1.0), lines
