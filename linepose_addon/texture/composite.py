# SPDX-License-Identifier: GPL-3.0-or-later
"""View selection and the blend of several photos at the texels (pure NumPy).

Every photo that sees a texel has a ``feather`` (frame-border and depth-edge ramps) and a ``quality`` (view
angle × resolution on the surface ^ power; see sampling.py). Its selection weight is

    s_i = feather_i · (quality_i / max_j quality_j) ^ sharpness

and the texel's colour is ``Σ s_i · m_i · c_i / Σ s_i`` (``m_i`` the photo's leveling factor there). With
``sharpness = 1`` (and no smoothing, below) this is ``Σ w_i c_i / Σ w_i`` with the node group's weights
``w = feather · quality`` — the live projection material's blend. Higher values let the photo that sees the
surface best dominate: at ``sharpness = 4`` (with the resolution term's power of 2) a photo with 20 % more
pixels per square metre of surface takes about 80 % of the weight (1.2^(2·4) ≈ 4.3 : 1, against 1.44 : 1 for
the plain blend), so a blurred (distant) or grazing photo no longer washes out a sharp frontal one. Normalising
by the best quality keeps the weights in range whatever the scale of the scene.

Sharper weights make sharper hand-overs, and two photos never agree texel for texel (noise, blur, JPEG), so
a hand-over within a texel or two shows as a line even after leveling — and the weights themselves jump at a
crease (the view angle changes) or where a photo's coverage ends (an occlusion edge: the better photo would
dominate up to its last texel). ``smooth_weights`` therefore spreads every hand-over over a band of texture
texels: each photo's weight is averaged over a box of about ``2r + 1`` texels (on blocks of r/4 texels,
interpolated back), then faded to (almost) 0 towards the edge of what the photo sees, over the same width, so
another photo that sees on takes over before it. Inside a
region one photo dominates nothing changes; colours are never averaged across texels (only the weights), so
the texture stays as sharp as the best photo. Every weight stays > 0 where its photo sees: the coverage is
exactly the union of what the photos see.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Blend:
    """The blended texels (indices of the ``TexelGeometry``)."""

    colour: np.ndarray    # (3, M) float32 linear colour (0 where no photo sees the texel)
    covered: np.ndarray   # (M,) bool: some photo sees the texel
    dominant: np.ndarray  # (M,) int16: the photo with the largest selection weight, -1 where none


def selection_weights(n_texels: int, views: list, sharpness: float = 1.0) -> list:
    """Per view (K_i,) its selection weight ``feather · (quality / best quality at the texel) ^ sharpness``."""
    best = np.zeros(n_texels)
    for v in views:
        best[v.index] = np.maximum(best[v.index], v.quality)
    return [v.feather * _relative(v.quality, best[v.index], sharpness) for v in views]


def smooth_weights(weights: list, views: list, texel: np.ndarray, size: int, radius: int) -> list:
    """Each view's selection weights (per view (K_i,)) averaged over a (2·radius + 1)² box of texels of the
    size² texture and faded towards the edge of what the view sees (see the module docstring); ``texel`` (M,)
    is the flat texel index of every geometry texel."""
    if radius <= 0:
        return weights
    return [_smooth_one(w, texel[v.index], size, radius) for w, v in zip(weights, views)]


def _smooth_one(w: np.ndarray, flat: np.ndarray, size: int, r: int) -> np.ndarray:
    """One view's smoothed weights: box means on a grid of f x f texel blocks (f = r / 4: the weights only
    change over r texels), interpolated bilinearly back to its texels."""
    if not len(flat):
        return w
    f = max(1, r // 4)
    g = -(-size // f)                                   # blocks per side
    rows = flat // size
    cols = flat - rows * size
    block = (rows // f) * g + cols // f
    maps = np.stack([np.bincount(block, weights=w, minlength=g * g),
                     np.bincount(block, minlength=g * g).astype(np.float64)]).astype(np.float32) / np.float32(f * f)
    rc = max(1, int(round(r / f)))
    maps = _box(_box(maps.reshape(2, g, g), rc, 1), rc, 2).reshape(2, -1)
    mean_w, seen = _bilinear(maps, rows, cols, f, g)
    fade = np.clip(2.0 * seen - 1.0, 1e-6, 1.0)        # 0 at the edge of what it sees, 1 at r texels inside
    return np.maximum(mean_w.astype(np.float64) * fade, 1e-12 * w)


def _bilinear(maps: np.ndarray, rows: np.ndarray, cols: np.ndarray, f: int, g: int):
    """Values of the block maps (C, g·g) at texels (rows, cols), interpolated between block centres."""
    def axis(t):
        x = np.clip((t + 0.5) / f - 0.5, 0.0, g - 1.0)
        i = np.minimum(x.astype(np.int64), max(g - 2, 0))
        return i, (x - i).astype(np.float32)

    y0, ty = axis(rows)
    x0, tx = axis(cols)
    base = y0 * g + x0
    dx, dy = (1 if g > 1 else 0), (g if g > 1 else 0)
    out = []
    for m in maps:
        top = np.take(m, base)
        top += (np.take(m, base + dx) - top) * tx
        bottom = np.take(m, base + dy)
        bottom += (np.take(m, base + dy + dx) - bottom) * tx
        out.append(top + (bottom - top) * ty)
    return out


def _box(a: np.ndarray, r: int, axis: int) -> np.ndarray:
    """Mean over a window of 2r + 1 along ``axis`` (zeros beyond the border), float32."""
    c = np.cumsum(np.pad(a, [(r + 1, r) if k == axis else (0, 0) for k in range(a.ndim)]), axis=axis,
                  dtype=np.float32)
    n = a.shape[axis]
    hi = [slice(None)] * a.ndim
    lo = [slice(None)] * a.ndim
    hi[axis], lo[axis] = slice(2 * r + 1, 2 * r + 1 + n), slice(0, n)
    out = c[tuple(hi)] - c[tuple(lo)]
    out *= np.float32(1.0 / (2 * r + 1))
    return out


def blend_views(n_texels: int, views: list, weights: list, factors=None) -> Blend:
    """Blend the ``views`` (``sampling.ViewTexels``) over ``n_texels`` texels with their selection ``weights``
    (``selection_weights``, per view (K_i,)); ``factors[i]`` is None or the (3, K_i) multiplier of view i's
    colours (its leveling)."""
    num = np.zeros((3, n_texels), dtype=np.float32)
    den = np.zeros(n_texels)
    top = np.zeros(n_texels)
    dominant = np.full(n_texels, -1, dtype=np.int16)
    for i, (v, s) in enumerate(zip(views, weights)):
        c = v.colour if factors is None or factors[i] is None else v.colour * factors[i]
        s32 = s.astype(np.float32)
        for k in range(3):
            num[k, v.index] += s32 * c[k]
        den[v.index] += s
        win = s > top[v.index]
        top[v.index[win]] = s[win]
        dominant[v.index[win]] = i
    covered = dominant >= 0
    inv = np.zeros(n_texels, dtype=np.float32)
    inv[covered] = 1.0 / den[covered]
    colour = num * inv
    return Blend(colour=colour, covered=covered, dominant=dominant)


def concat_blends(parts: list[Blend]) -> Blend:
    """One ``Blend`` from those of consecutive parts of the texels."""
    return Blend(colour=np.concatenate([p.colour for p in parts], axis=1),
                 covered=np.concatenate([p.covered for p in parts]),
                 dominant=np.concatenate([p.dominant for p in parts]))


def _relative(q: np.ndarray, best: np.ndarray, sharpness: float) -> np.ndarray:
    r = q / np.maximum(best, 1e-300)
    if sharpness == 1.0:
        return r
    return np.power(r, sharpness)
