# SPDX-License-Identifier: GPL-3.0-or-later
"""The texels of a UV layout as points on the surface, and the margin around the UV islands (pure NumPy).

A texel (row r, column c; row 0 = bottom, Blender's image order) belongs to the UV triangle whose scanline span
holds its centre ``((c + 0.5) / size, (r + 0.5) / size)`` (``raster.raster_spans``: the texels of
``raster.raster_mask``). Its surface point is the triangle's world-space corners weighted by the barycentric
coordinates of that centre in UV space, and its normal is the triangle's true (geometric, winding-order)
normal — what Cycles' bake evaluates a shader at (its first sample is the texel centre) and what the
projection node group reads as ``Position`` and ``True Normal``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .raster import raster_spans


@dataclass
class TexelGeometry:
    """The texels inside UV islands (row 0 = bottom), listed span by span."""

    size: int
    index: np.ndarray      # (M,) int64 flat texel index r * size + c
    position: np.ndarray   # (3, M) float64 world-space surface point (one row per axis: fast per-axis math)
    triangle: np.ndarray   # (M,) int64 index of the texel's triangle
    corners: np.ndarray    # (T, 3, 3) float64 world-space corners of the triangles
    normal: np.ndarray     # (T, 3) float64 unit true normal of each triangle (zero for a degenerate one)
    plane: np.ndarray      # (T,) float64 normal · corner: the plane of each triangle is normal · P = plane

    @property
    def rows(self) -> np.ndarray:
        return self.index // self.size

    @property
    def cols(self) -> np.ndarray:
        return self.index - self.rows * self.size

    def part(self, lo: int, hi: int) -> TexelGeometry:
        """The texels lo..hi-1 (views of the arrays, the same triangles)."""
        return TexelGeometry(size=self.size, index=self.index[lo:hi], position=self.position[:, lo:hi],
                             triangle=self.triangle[lo:hi], corners=self.corners, normal=self.normal,
                             plane=self.plane)

    def mask(self) -> np.ndarray:
        """(size, size) bool: True at the texels inside UV islands."""
        m = np.zeros(self.size * self.size, dtype=bool)
        m[self.index] = True
        return m.reshape(self.size, self.size)


def texel_geometry(uv: np.ndarray, world: np.ndarray, size: int) -> TexelGeometry:
    """Surface point of every texel inside a UV triangle, span by span (``raster.raster_spans``).

    uv: (T, 3, 2) UV coordinates of the triangles' corners; world: (T, 3, 3) their world positions. A texel in
    the spans of several UV triangles (its centre on a shared edge, or overlapping UVs) is listed once, for one
    of them.
    """
    uv_px = np.asarray(uv, dtype=np.float64) * size
    w = np.asarray(world, dtype=np.float64)
    row, c0, c1, tri_s = raster_spans(uv_px[..., 0], uv_px[..., 1], size, size)
    n = c1 - c0 + 1
    offset = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)   # texel's place in its span
    tri = np.repeat(tri_s, n)
    index = np.repeat(row * size + c0, n) + offset
    owner = np.empty(size * size, dtype=np.int64)
    owner[index] = np.arange(len(index))
    keep = owner[index] == np.arange(len(index))   # one entry per texel
    # per triangle the world position is affine in the texel coordinates, P = A·x + B·y + C: evaluate it at the
    # first texel centre of each span, then step by A along the span
    A, B, C = _affine_maps(uv_px, w)
    position = np.empty((3, len(index)))
    for k in range(3):
        start = A[tri_s, k] * (c0 + 0.5) + B[tri_s, k] * (row + 0.5) + C[tri_s, k]
        position[k] = np.repeat(start, n) + offset * np.repeat(A[tri_s, k], n)
    if not keep.all():
        index, tri, position = index[keep], tri[keep], position[:, keep]
    nrm = np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0])
    length = np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm = np.where(length > 0, nrm / np.where(length > 0, length, 1.0), 0.0)
    return TexelGeometry(size=int(size), index=index, position=position, triangle=tri, corners=w, normal=nrm,
                         plane=np.einsum("tk,tk->t", nrm, w[:, 0]))


def _affine_maps(t: np.ndarray, w: np.ndarray):
    """(A, B, C) (T, 3) each: the world point of texel coordinates (x, y) on triangle k is A[k]·x + B[k]·y + C[k]
    (barycentric interpolation of the corners w (T, 3, 3) at (x, y) in the 2D triangle t (T, 3, 2)); a
    degenerate triangle maps everything to its first corner."""
    ax, ay, bx, by, cx, cy = t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1], t[:, 2, 0], t[:, 2, 1]
    area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
    ok = np.abs(area) > 1e-300
    a = np.where(ok, area, 1.0)
    # l0 = ((bx - x)(cy - y) - (cx - x)(by - y)) / area, l1 = ((cx - x)(ay - y) - (ax - x)(cy - y)) / area
    l0 = np.stack([(by - cy) / a, (cx - bx) / a, (bx * cy - cx * by) / a], -1)
    l1 = np.stack([(cy - ay) / a, (ax - cx) / a, (cx * ay - ax * cy) / a], -1)
    l0 = np.where(ok[:, None], l0, [0.0, 0.0, 1.0])
    l1 = np.where(ok[:, None], l1, 0.0)
    l2 = np.array([0.0, 0.0, 1.0]) - l0 - l1
    # P = l0 w0 + l1 w1 + l2 w2, each l affine: coefficient of x, of y, constant
    coef = l0[:, None, :] * w[:, 0, :, None] + l1[:, None, :] * w[:, 1, :, None] + l2[:, None, :] * w[:, 2, :, None]
    return coef[..., 0], coef[..., 1], coef[..., 2]


def footprint_points(geom: TexelGeometry, uv: np.ndarray, world: np.ndarray, samples: int) -> np.ndarray:
    """(samples − 1, 3, M) further surface points per texel besides its centre, spread over its footprint
    (offsets of the 2D R2 sequence within ±½ texel) on the plane of its triangle (uv, world as for
    ``texel_geometry``)."""
    t = np.asarray(uv, dtype=np.float64)[geom.triangle] * geom.size
    w = np.asarray(world, dtype=np.float64)[geom.triangle]
    D = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], axis=1)   # (M, 2 edges, 2) texel units
    E = np.stack([w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]], axis=1)   # (M, 2 edges, 3) world
    det = D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0]
    ok = np.abs(det) > 1e-12
    d = np.where(ok, det, 1.0)
    inv = np.stack([np.stack([D[:, 1, 1], -D[:, 0, 1]], -1), np.stack([-D[:, 1, 0], D[:, 0, 0]], -1)], 1)
    J = np.einsum("mij,mjk->mik", inv / d[:, None, None] * ok[:, None, None], E)  # (M, 2: d/dx, d/dy, 3)
    g = 1.32471795724474602596  # the plastic number (R2 sequence)
    k = np.arange(1, samples)
    ox, oy = (k / g) % 1.0 - 0.5, (k / g ** 2) % 1.0 - 0.5
    return geom.position[None] + ox[:, None, None] * J[:, 0].T[None] + oy[:, None, None] * J[:, 1].T[None]


def extend_margin(image: np.ndarray, filled: np.ndarray, margin: int) -> np.ndarray:
    """Fill the texels of ``image`` (H, W, C) that are not ``filled`` (H, W) and lie within ``margin`` texels
    (chessboard distance) of filled ones, ring by ring: each new texel takes the mean of its filled
    8-neighbours (Blender's "Extend" bake margin). ``image`` is changed in place and returned."""
    H, W = filled.shape
    done = filled.ravel().copy()
    flat = image.reshape(H * W, -1)
    steps = np.array([dy * W + dx for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx])
    dys = np.array([dy for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx])
    dxs = np.array([dx for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx])
    # the first ring: unfilled texels next to filled ones (one 3 x 3 dilation of the whole image)
    near = filled.copy()
    near[:, 1:] |= filled[:, :-1]
    near[:, :-1] |= filled[:, 1:]
    rows = near.copy()
    near[1:] |= rows[:-1]
    near[:-1] |= rows[1:]
    ring = np.nonzero((near & ~filled).ravel())[0]
    for _ in range(int(margin)):
        if not len(ring):
            break
        r, c = ring // W, ring % W
        rr, cc = r[:, None] + dys, c[:, None] + dxs                  # (R, 8) neighbours
        inside = (rr >= 0) & (rr < H) & (cc >= 0) & (cc < W)
        nb = np.where(inside, ring[:, None] + steps, 0)
        src = inside & done[nb]
        cnt = src.sum(axis=1)
        acc = np.einsum("rk,rkc->rc", src.astype(flat.dtype), flat[nb])
        flat[ring] = acc / cnt[:, None]
        done[ring] = True
        nxt = nb[inside & ~done[nb]]
        ring = np.unique(nxt)
    return image
