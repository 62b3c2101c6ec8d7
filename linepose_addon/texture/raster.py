# SPDX-License-Identifier: GPL-3.0-or-later
"""The projection's geometry in pure NumPy (no bpy): projecting points, clipping, rasterising, depth edges.

Conventions
-----------
- ``A`` (4, 4) is a world -> clip matrix (Blender's camera projection times the inverse camera matrix); the
  depth of a point is its clip ``w`` (distance along the viewing axis).
- Screen coordinates: ``sx = (x/w + 1)/2 · width``, ``sy = (y/w + 1)/2 · height`` — x right, y UP, row 0 of a
  buffer is the BOTTOM row (Blender's image order); the centre of pixel (row r, column c) is (c + 0.5, r + 0.5).
- Photo pixels (``project_points``): top-left origin, y down, ``x = sx``, ``y = height − sy``.
- A pixel belongs to a triangle when its centre is inside it or on an edge.
"""

from __future__ import annotations

import numpy as np


def project_points(A: np.ndarray, width: int, height: int, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points (M, 3) -> (photo pixels (M, 2) top-left origin y down, depth w (M,))."""
    X = np.asarray(X, dtype=np.float64)
    clip = X @ A[:3, :3].T + A[:3, 3]
    w = X @ A[3, :3] + A[3, 3]
    u = (clip[:, 0] / w + 1.0) * 0.5
    v = (clip[:, 1] / w + 1.0) * 0.5
    return np.stack([u * width, (1.0 - v) * height], axis=-1), w


def perspective_coefficients(P: np.ndarray, tol: float = 1e-6) -> tuple[float, float, float, float]:
    """(ax, bx, ay, by) of a plain perspective projection P (4, 4) (camera-local -> clip): image-space
    ``u = ax·X/Z + bx``, ``v = ay·Y/Z + by`` for camera-local (X, Y, Z), Z < 0 in front.

    ValueError if P has skew, an offset or a non-perspective ``w`` row (then u, v are not of that form).
    """
    if (abs(P[0, 1]) > tol or abs(P[0, 3]) > tol or abs(P[1, 0]) > tol or abs(P[1, 3]) > tol
            or abs(P[3, 2] + 1.0) > tol or np.abs(P[3, [0, 1, 3]]).max() > tol):
        raise ValueError("not a plain perspective projection")
    # x_clip / w = (p00 X + p02 Z) / (-Z) = -p00 X/Z - p02 ; u = (x_clip/w + 1) / 2
    return -0.5 * P[0, 0], 0.5 * (1.0 - P[0, 2]), -0.5 * P[1, 1], 0.5 * (1.0 - P[1, 2])


def clip_near(clip: np.ndarray, near: float) -> np.ndarray:
    """Clip triangles (T, 3, 4) in clip space against ``w >= near``; returns (T', 3, 4).

    Triangles wholly in front are kept as they are, wholly behind are dropped; one vertex behind gives two
    triangles, two behind give one (the new vertices lie on ``w = near`` on the original edges).
    """
    inside = clip[..., 3] >= near
    full = clip[inside.all(axis=1)]
    part = clip[inside.any(axis=1) & ~inside.all(axis=1)]
    out = [full]
    for tri in part:
        poly = []
        for i in range(3):
            a, b = tri[i], tri[(i + 1) % 3]
            ia, ib = a[3] >= near, b[3] >= near
            if ia:
                poly.append(a)
            if ia != ib:
                s = (near - a[3]) / (b[3] - a[3])
                poly.append(a + s * (b - a))
        for k in range(1, len(poly) - 1):
            out.append(np.stack([poly[0], poly[k], poly[k + 1]])[None])
    return np.concatenate(out) if len(out) > 1 else full


def raster_depth(buf: np.ndarray, sx: np.ndarray, sy: np.ndarray, iw: np.ndarray, small: int = 8) -> None:
    """Min-depth rasterisation of screen triangles into ``buf`` (H, W; row 0 = bottom), in place.

    sx, sy: (T, 3) screen coordinates (see the module docstring); iw: (T, 3) 1/depth at the vertices (linear in
    screen space, so the depth is perspective-correct). Pixels of a triangle get its depth where it is nearer.
    Degenerate (zero-area) triangles draw nothing. Triangles whose bounding box fits ``small`` x ``small``
    pixels are drawn all at once, larger ones one by one over their bounding box.
    """
    H, W = buf.shape
    x0 = np.floor(sx.min(axis=1) - 0.5).astype(np.int64) + 1
    x1 = np.floor(sx.max(axis=1) - 0.5).astype(np.int64)
    y0 = np.floor(sy.min(axis=1) - 0.5).astype(np.int64) + 1
    y1 = np.floor(sy.max(axis=1) - 0.5).astype(np.int64)
    x0, y0 = np.maximum(x0, 0), np.maximum(y0, 0)
    x1, y1 = np.minimum(x1, W - 1), np.minimum(y1, H - 1)
    keep = (x1 >= x0) & (y1 >= y0)
    area = (sx[:, 1] - sx[:, 0]) * (sy[:, 2] - sy[:, 0]) - (sx[:, 2] - sx[:, 0]) * (sy[:, 1] - sy[:, 0])
    keep &= np.abs(area) > 1e-12
    idx = np.nonzero(keep)[0]
    if not len(idx):
        return
    bw, bh = x1 - x0 + 1, y1 - y0 + 1
    is_small = (bw <= small) & (bh <= small)
    box = (x0, x1, y0, y1)
    _raster_small(buf, sx, sy, iw, area, box, idx[is_small[idx]], small)
    for t in idx[~is_small[idx]]:
        _raster_one(buf, sx[t], sy[t], iw[t], area[t], (x0[t], x1[t], y0[t], y1[t]))


_EPS = -1e-7  # barycentric tolerance: pixel centres on an edge (up to rounding) belong to the triangle


def _raster_small(buf, sx, sy, iw, area, box, ts, small) -> None:
    """Triangles ``ts`` whose bounding boxes fit ``small`` x ``small``: all at once on that grid."""
    x0, x1, y0, y1 = box
    gy, gx = np.mgrid[0:small, 0:small]
    for start in range(0, len(ts), 65536):
        t = ts[start:start + 65536]
        px = x0[t, None] + gx.ravel()[None]
        py = y0[t, None] + gy.ravel()[None]
        valid = (px <= x1[t, None]) & (py <= y1[t, None])
        tt = t[:, None]
        qx, qy = px + 0.5, py + 0.5  # pixel centres
        ax, ay, bx, by, cx, cy = sx[tt, 0], sy[tt, 0], sx[tt, 1], sy[tt, 1], sx[tt, 2], sy[tt, 2]
        a = area[tt]
        l1 = ((cx - bx) * (qy - by) - (cy - by) * (qx - bx)) / a
        l2 = ((ax - cx) * (qy - cy) - (ay - cy) * (qx - cx)) / a
        l3 = 1.0 - l1 - l2
        inside = valid & (l1 >= _EPS) & (l2 >= _EPS) & (l3 >= _EPS)
        iwp = l1 * iw[tt, 0] + l2 * iw[tt, 1] + l3 * iw[tt, 2]
        inside &= iwp > 0
        d = 1.0 / np.where(inside, iwp, 1.0)
        np.minimum.at(buf, (py[inside], px[inside]), d[inside])


def _raster_one(buf, sx, sy, iw, a, box) -> None:
    """One triangle (sx, sy, iw (3,)) over its bounding box; barycentrics and 1/depth are affine in (x, y)."""
    x0, x1, y0, y1 = box
    ax, ay, bx, by, cx, cy = sx[0], sy[0], sx[1], sy[1], sx[2], sy[2]
    xs = (np.arange(x0, x1 + 1, dtype=np.float64) + 0.5)[None, :]
    ys = (np.arange(y0, y1 + 1, dtype=np.float64) + 0.5)[:, None]
    l1 = (-(cy - by) / a) * xs + ((cx - bx) / a * ys + ((cy - by) * bx - (cx - bx) * by) / a)
    l2 = (-(ay - cy) / a) * xs + ((ax - cx) / a * ys + ((ay - cy) * cx - (ax - cx) * cy) / a)
    w0, w1, w2 = iw
    iwp = w2 + l1 * (w0 - w2) + l2 * (w1 - w2)
    inside = (l1 >= _EPS) & (l2 >= _EPS) & (l1 + l2 <= 1.0 - _EPS) & (iwp > 0)
    sub = buf[y0:y1 + 1, x0:x1 + 1]
    np.copyto(sub, np.minimum(sub, 1.0 / np.where(inside, iwp, 1.0)), where=inside)


def raster_spans(sx: np.ndarray, sy: np.ndarray, H: int, W: int):
    """Scanline spans of the screen triangles (T, 3) over an (H, W) grid (row 0 = bottom, pixel centres at
    +0.5): (row, first column, last column, triangle) int64 arrays, one entry per non-empty (triangle, row),
    ordered by triangle. A pixel is in a span when its centre is inside the triangle or on an edge."""
    empty = np.zeros(0, dtype=np.int64)
    if len(sx) == 0:
        return empty, empty, empty, empty
    r0 = np.maximum(np.ceil(sy.min(axis=1) - 0.5).astype(np.int64), 0)
    r1 = np.minimum(np.floor(sy.max(axis=1) - 0.5).astype(np.int64), H - 1)
    n = np.maximum(r1 - r0 + 1, 0)
    tri = np.repeat(np.arange(len(sx)), n)
    row = r0[tri] + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
    yc = row + 0.5
    xl = np.full(len(row), np.inf)
    xr = np.full(len(row), -np.inf)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        x0, y0, x1, y1 = sx[tri, a], sy[tri, a], sx[tri, b], sy[tri, b]
        lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
        span = (yc >= lo) & (yc <= hi)
        dy = np.where(y1 != y0, y1 - y0, 1.0)
        x = np.where(y1 != y0, x0 + (yc - y0) * (x1 - x0) / dy, np.minimum(x0, x1))
        xe = np.where(y1 != y0, x, np.maximum(x0, x1))
        xl = np.where(span, np.minimum(xl, np.minimum(x, xe)), xl)
        xr = np.where(span, np.maximum(xr, np.maximum(x, xe)), xr)
    c0 = np.maximum(np.ceil(xl - 0.5), 0)
    c1 = np.minimum(np.floor(xr - 0.5), W - 1)
    ok = np.isfinite(xl) & (c1 >= c0)
    return row[ok], c0[ok].astype(np.int64), c1[ok].astype(np.int64), tri[ok]


def raster_mask(sx: np.ndarray, sy: np.ndarray, H: int, W: int) -> np.ndarray:
    """(H, W) bool: pixel centres inside (or on an edge of) any of the screen triangles (T, 3) — scanline
    spans of all triangles at once (row 0 = bottom, pixel centres at +0.5)."""
    row, c0, c1, _tri = raster_spans(sx, sy, H, W)
    m = H * (W + 1)
    cover = (np.bincount(row * (W + 1) + c0, minlength=m)
             - np.bincount(row * (W + 1) + c1 + 1, minlength=m)).reshape(H, W + 1)
    return np.cumsum(cover, axis=1)[:, :W] > 0


def depth_buffer(tris: np.ndarray, A: np.ndarray, width: int, height: int, near: float) -> np.ndarray:
    """(height, width) float64 nearest depth ``w`` of the world triangles (T, 3, 3) seen through ``A``, row 0 =
    bottom; ``inf`` where no triangle is seen. The parts of triangles nearer than ``near`` are clipped off."""
    buf = np.full((height, width), np.inf, dtype=np.float64)
    if not len(tris):
        return buf
    hom = np.concatenate([tris, np.ones(tris.shape[:2] + (1,))], axis=-1)
    clip = hom @ A.T
    clip = clip[~(clip[..., 3] < near).all(axis=1)]
    clip = clip_near(clip, near)
    wv = clip[..., 3]
    sx = (clip[..., 0] / wv + 1.0) * 0.5 * width
    sy = (clip[..., 1] / wv + 1.0) * 0.5 * height
    out = (sx.max(1) < 0) | (sx.min(1) > width) | (sy.max(1) < 0) | (sy.min(1) > height)  # outside the frame
    raster_depth(buf, sx[~out], sy[~out], 1.0 / wv[~out])
    return buf


def min_filter3(a: np.ndarray) -> np.ndarray:
    """(H, W) minimum over each pixel's 3 x 3 neighbourhood (the border pixels repeated outside the image)."""
    p = np.pad(a, 1, mode="edge")
    out = a.copy()
    H, W = a.shape
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            np.minimum(out, p[dy:dy + H, dx:dx + W], out=out)
    return out


def depth_edge_distance(depth: np.ndarray, opts) -> np.ndarray:
    """(H, W) float32 distance in pixels (chessboard, capped at ``ceil(opts.feather_px)``) to the nearest
    depth discontinuity: a pixel is on one when the depth step to a 4-neighbour exceeds
    ``opts.edge_rel · (the nearer depth) + opts.edge_abs`` (``opts``: a ``ProjectionOptions``)."""
    H, W = depth.shape
    edge = np.zeros((H, W), dtype=bool)
    for axis in (0, 1):
        d = np.abs(np.diff(depth, axis=axis))
        m = np.minimum(np.take(depth, range(depth.shape[axis] - 1), axis=axis),
                       np.take(depth, range(1, depth.shape[axis]), axis=axis))
        step = d > opts.edge_rel * m + opts.edge_abs
        if axis == 0:
            edge[:-1] |= step
            edge[1:] |= step
        else:
            edge[:, :-1] |= step
            edge[:, 1:] |= step
    cap = int(np.ceil(opts.feather_px))
    dist = np.full((H, W), float(cap), dtype=np.float32)
    cur = edge
    for k in range(cap):
        dist[cur & (dist > k)] = k
        p = np.pad(cur, 1)
        cur = (p[1:-1, 1:-1] | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
               | p[:-2, :-2] | p[:-2, 2:] | p[2:, :-2] | p[2:, 2:])
    return dist
