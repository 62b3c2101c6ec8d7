# SPDX-License-Identifier: GPL-3.0-or-later
"""What one photo sees of the texels: its colour, visibility and blending weight there (pure NumPy).

This is the projection node group of ``nodes.projection_group`` evaluated with NumPy at the texels' surface
points (``texels.TexelGeometry``), term for term, so the bake and the live projection material agree:

- camera-local point ``(X, Y, Z) = V·P`` (Z < 0 in front), image-space ``u = ax·X/Z + bx``, ``v = ay·Y/Z + by``;
- visible when in front (``Z < -1e-4``), inside the frame (``0 < u, v < 1``), not behind the depth map at the
  closest depth pixel (``w <= d·(1 + rel_bias) + abs_bias``) and facing the camera (``cos > min_cos``: true
  normal against the direction to the camera centre);
- ``feather`` = frame-border ramp × depth-edge ramp (never 0 where visible), ``quality`` = view-angle ramp ×
  ``(cos·(f/w)²)^power`` (photo pixels per square metre of surface), so ``feather · quality`` is the node
  group's Weight;
- colour: bilinear ("Linear", "Extend") at ``(u·width − 0.5, v·height − 0.5)``; 8-bit sRGB photos are
  interpolated on their codes and decoded afterwards, as Cycles does;
- a photo whose lens distorts (``ViewCamera.lens``, see lens.py) is sampled at the DISTORTED point
  ``(u_d, v_d)`` instead; the depth map and its edges are still read at the pinhole ``(u, v)``, a point must also
  lie inside the photo (``0 < u_d, v_d < 1``) and inside the lens' fold radius, and the frame-border ramp is
  that of the nearer of the two borders. With no lens every term is as above.

Pixel arrays are in Blender's order (row 0 = bottom), like the depth maps (see raster.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .colour import srgb_decode
from .lens import Lens, distort_image_space


@dataclass
class PhotoPixels:
    """A photo's pixels: (h, w, 3) sRGB codes (uint8, ``srgb=True``) or linear values (float32), row 0 = bottom."""

    rgb: np.ndarray
    srgb: bool
    _packed: np.ndarray | None = None
    _clip: np.ndarray | None = None

    def packed(self) -> np.ndarray:
        """(h·w,) uint32: the sRGB codes of a pixel in one word (bytes R, G, B, 0; one gather per pixel)."""
        if self._packed is None:
            h, w = self.rgb.shape[:2]
            rgba = np.zeros((h * w, 4), dtype=np.uint8)
            rgba[:, :3] = self.rgb.reshape(-1, 3)
            self._packed = rgba.view(np.uint32).ravel()
        return self._packed

    def clip_map(self) -> np.ndarray | None:
        """(h·w,) bool, flat: the 2 x 2 pixels from each pixel up and to the right hold a clipped highlight (a
        code >= 254: what a bilinear sample there mixes in); None for float photos, which do not clip."""
        if not self.srgb:
            return None
        if self._clip is None:
            c = self.rgb.max(axis=2) >= 254
            c[:, :-1] |= c[:, 1:]
            c[:-1] |= c[1:]
            self._clip = c.ravel()
        return self._clip


@dataclass
class ViewCamera:
    """The parts of a view the sampler needs (see ``views.view_camera``)."""

    V: np.ndarray            # (4, 4) world -> camera-local (x right, y up, looking down -z)
    coefficients: tuple      # (ax, bx, ay, by): u = ax·X/Z + bx, v = ay·Y/Z + by
    centre: np.ndarray       # (3,) camera centre, world
    width: int               # photo size, pixels
    height: int
    depth: np.ndarray        # (height, width) float32 depth map (min-filtered), row 0 = bottom
    edge: np.ndarray         # (height, width) float32 distance to depth edges, pixels
    lens: Lens | None = None  # the photo's distortion (None: pinhole); the depth map stays pinhole

    @property
    def fx(self) -> float:
        """Focal length in pixels."""
        return abs(self.coefficients[0]) * 2.0 * self.width


@dataclass
class ViewTexels:
    """What one photo sees of a ``TexelGeometry``: only the texels it sees, ``index`` into its arrays."""

    index: np.ndarray     # (K,) int64, ascending
    colour: np.ndarray    # (3, K) float32 linear colour (one row per channel)
    feather: np.ndarray   # (K,) float64 in (0, 1]: frame-border × depth-edge ramps
    quality: np.ndarray   # (K,) float64 > 0: view-angle ramp × resolution on the surface ^ power
    clean: np.ndarray     # (K,) bool: full weight there (feather = 1, view-angle ramp = 1), colour not clipped
    clipped: np.ndarray   # (K,) bool: a saturated photo pixel takes part in the colour


def view_texels(geom, cam: ViewCamera, photo: PhotoPixels, opts, offsets: np.ndarray | None = None) -> ViewTexels:
    """Evaluate the projection of ``cam`` / ``photo`` at the texels of ``geom`` (a ``texels.TexelGeometry``);
    ``opts`` is a ``ProjectionOptions``.

    ``offsets`` (S, 3, M), if given, are further points per texel (e.g. spread over its footprint) whose photo
    colours are averaged with the centre's; visibility and weights are the centre's.
    """
    C = cam.centre
    facing = geom.normal @ C - geom.plane   # (T,) (C − P) · n, the same at every point of a triangle
    cand = np.nonzero(np.take(_candidate_triangles(geom, cam, facing, opts.min_cos), geom.triangle))[0]
    V = cam.V
    X, Y, Z = V[:3, :3] @ geom.position[:, cand]
    X += V[0, 3]
    Y += V[1, 3]
    Z += V[2, 3]
    ax, bx, ay, by = cam.coefficients
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = 1.0 / Z
        u = X * iz * ax + bx
        v = Y * iz * ay + by
    inside = (Z < -1e-4) & (u > 0.0) & (u < 1.0) & (v > 0.0) & (v < 1.0)
    if cam.lens is not None:
        ud, vd, inside_photo = _through_lens(X, Y, iz, cam)
        keep = np.nonzero(inside & inside_photo)[0]
        ud, vd = ud[keep], vd[keep]
    else:
        keep = np.nonzero(inside)[0]
    cand, u, v, X, Y, Z = cand[keep], u[keep], v[keep], X[keep], Y[keep], Z[keep]
    W, H = cam.width, cam.height
    pix = np.minimum((v * H).astype(np.int64), H - 1) * W + np.minimum((u * W).astype(np.int64), W - 1)
    vis = Z > -np.take(cam.depth.ravel(), pix) * (1.0 + opts.rel_bias) - opts.abs_bias
    # cos of the view angle: true normal · (C − P) / |C − P|, with |C − P| = |camera-local point|
    cos = np.take(facing, geom.triangle[cand]) / np.maximum(np.sqrt(X * X + Y * Y + Z * Z), 1e-300)
    seen = np.nonzero(vis & (cos > opts.min_cos))[0]
    idx = cand[seen]
    u, v, Z, cos, pix = u[seen], v[seen], Z[seen], cos[seen], pix[seen]

    F = max(opts.feather_px, 1e-3)
    if cam.lens is None:
        su, sv = u, v                   # where the photo is sampled, whose border the feathering ramps from
        feather = np.minimum(np.minimum(u, 1.0 - u) * (W / F), 1.0)
        feather *= np.minimum(np.minimum(v, 1.0 - v) * (H / F), 1.0)
    else:                               # the nearer of the two borders: the pinhole frame's, the photo's
        su, sv = ud[seen], vd[seen]
        feather = np.minimum(np.minimum(np.minimum(u, 1.0 - u), np.minimum(su, 1.0 - su)) * (W / F), 1.0)
        feather *= np.minimum(np.minimum(np.minimum(v, 1.0 - v), np.minimum(sv, 1.0 - sv)) * (H / F), 1.0)
    feather *= np.minimum((np.take(cam.edge.ravel(), pix) + 1.0) / (F + 1.0), 1.0)
    ramp = np.clip((cos - opts.min_cos) / (opts.ramp_cos - opts.min_cos), 0.0, 1.0)
    ppm = cam.fx / 100.0 / -Z
    quality = ramp * np.power(np.maximum(cos, 1e-6) * ppm * ppm, opts.power)

    colour, clipped = sample_bilinear(photo, su * W, sv * H)
    if offsets is not None and len(offsets):
        for pts in offsets:
            colour += _colour_at(pts[:, idx], cam, photo)
        colour /= np.float32(1 + len(offsets))
    clean = (feather >= 1.0) & (ramp >= 1.0) & ~clipped
    return ViewTexels(index=idx, colour=colour, feather=feather, quality=quality, clean=clean, clipped=clipped)


def _through_lens(X: np.ndarray, Y: np.ndarray, iz: np.ndarray, cam: ViewCamera):
    """(u_d, v_d, inside) of camera-local points (K,) (``iz`` = 1/Z): their place in the distorted photo (image
    space, lens.py) and whether the photo has them (inside it, inside the lens' fold radius)."""
    with np.errstate(invalid="ignore", over="ignore"):
        ud, vd, r2 = distort_image_space(X * iz, Y * iz, cam.coefficients, cam.lens)
        inside = (ud > 0.0) & (ud < 1.0) & (vd > 0.0) & (vd < 1.0) & (r2 < cam.lens.fold_r2)
    return ud, vd, inside


def texels_between(view: ViewTexels, lo: int, hi: int) -> ViewTexels:
    """The part of ``view`` at the texels lo..hi-1, indexed from lo."""
    a, b = np.searchsorted(view.index, [lo, hi])
    return ViewTexels(index=view.index[a:b] - lo, colour=view.colour[:, a:b], feather=view.feather[a:b],
                      quality=view.quality[a:b], clean=view.clean[a:b], clipped=view.clipped[a:b])


def concat_texels(parts: list[ViewTexels], starts: list[int]) -> ViewTexels:
    """One ``ViewTexels`` from those of consecutive parts of a geometry (``TexelGeometry.part``) starting at the
    texels ``starts``."""
    return ViewTexels(index=np.concatenate([p.index + s for p, s in zip(parts, starts)]),
                      colour=np.concatenate([p.colour for p in parts], axis=1),
                      feather=np.concatenate([p.feather for p in parts]),
                      quality=np.concatenate([p.quality for p in parts]),
                      clean=np.concatenate([p.clean for p in parts]),
                      clipped=np.concatenate([p.clipped for p in parts]))


def _candidate_triangles(geom, cam: ViewCamera, facing: np.ndarray, min_cos: float) -> np.ndarray:
    """(T,) bool: triangles that may hold a texel the camera sees — facing it (when ``min_cos`` >= 0), not
    wholly behind it and not wholly beyond one side of the frame (a conservative test on the corners; the
    texels decide)."""
    V = cam.V
    w = geom.corners                                              # (T, 3, 3)
    Xc = w @ V[:3, :3].T + V[:3, 3]                               # (T, 3 corners, 3)
    Z = Xc[..., 2]
    front = Z < -1e-4
    ax, bx, ay, by = cam.coefficients
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(front, Xc[..., 0] / Z * ax + bx, np.nan)
        v = np.where(front, Xc[..., 1] / Z * ay + by, np.nan)
    all_front = front.all(axis=1)
    beyond = all_front & ((u <= 0).all(1) | (u >= 1).all(1) | (v <= 0).all(1) | (v >= 1).all(1))
    ok = front.any(axis=1) & ~beyond
    return ok & (facing > 0) if min_cos >= 0 else ok


def _colour_at(points: np.ndarray, cam: ViewCamera, photo: PhotoPixels) -> np.ndarray:
    """(3, K) float32 photo colour at world points (3, K) (clamped to the frame, as "Extend" does)."""
    V = cam.V
    X, Y, Z = (V[k, 0] * points[0] + V[k, 1] * points[1] + V[k, 2] * points[2] + V[k, 3] for k in range(3))
    ax, bx, ay, by = cam.coefficients
    Z = np.minimum(Z, -1e-9)
    if cam.lens is not None:
        with np.errstate(invalid="ignore", over="ignore"):
            u, v, _r2 = distort_image_space(X / Z, Y / Z, cam.coefficients, cam.lens)
    else:
        u = X / Z * ax + bx
        v = Y / Z * ay + by
    return sample_bilinear(photo, u * cam.width, v * cam.height)[0]


def sample_bilinear(photo: PhotoPixels, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear samples of the photo at pixel coordinates (x, y) (K,) (x right, y up from the bottom edge;
    pixel centres at +0.5; clamped at the border): ((3, K) float32 linear colour, (K,) bool: any of the
    four pixels clipped)."""
    h, w = photo.rgb.shape[:2]
    fx = np.asarray(x, dtype=np.float64) - 0.5
    fy = np.asarray(y, dtype=np.float64) - 0.5
    x0 = np.floor(fx)
    y0 = np.floor(fy)
    tx = (fx - x0).astype(np.float32)
    ty = (fy - y0).astype(np.float32)
    x0 = x0.astype(np.int64)
    y0 = y0.astype(np.int64)
    xa, xb = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    ya, yb = np.clip(y0, 0, h - 1) * w, np.clip(y0 + 1, 0, h - 1) * w
    corners = (ya + xa, ya + xb, yb + xa, yb + xb)
    clip_map = photo.clip_map()
    clipped = np.zeros(len(fx), dtype=bool) if clip_map is None else np.take(clip_map, corners[0])
    out = np.empty((3, len(fx)), dtype=np.float32)
    if photo.srgb:
        taps = [np.take(photo.packed(), c).view(np.uint8).reshape(-1, 4) for c in corners]
        for k in range(3):
            f = [t[:, k].astype(np.float32) for t in taps]
            top = f[0] + (f[1] - f[0]) * tx
            bottom = f[2] + (f[3] - f[2]) * tx
            out[k] = top + (bottom - top) * ty
        out *= np.float32(1.0 / 255.0)
        return srgb_decode(out), clipped
    flat = photo.rgb.reshape(-1, 3)
    for k in range(3):
        f = [np.take(flat[:, k], c) for c in corners]
        top = f[0] + (f[1] - f[0]) * tx
        bottom = f[2] + (f[3] - f[2]) * tx
        out[k] = top + (bottom - top) * ty
    return out, clipped
