# SPDX-License-Identifier: GPL-3.0-or-later
"""View selection and the blend of several photos at the texels (pure NumPy).

Every photo that sees a texel has a ``feather`` (frame-border and depth-edge ramps) and a ``quality`` (view
angle × resolution on the surface ^ power; see sampling.py). Its selection weight is

    s_i = feather_i · (quality_i / max_j quality_j) ^ sharpness

and the texel's colour is ``Σ s_i · m_i · c_i / Σ s_i`` (``m_i`` the photo's leveling factor there). With
``sharpness = 1`` this is ``Σ w_i c_i / Σ w_i`` with the node group's weights ``w = feather · quality`` —
the live projection material's blend. Higher values let the photo that sees the surface best dominate: at
``sharpness = 4`` (with the resolution term's power of 2) a photo with 20 % more pixels per square metre of
surface takes about 80 % of the weight (1.2^(2·4) ≈ 4.3 : 1, against 1.44 : 1 for the plain blend), so a
blurred (distant) or grazing photo no longer washes out a sharp frontal one, while photos of equal quality
still blend over a band where the selection changes — the seam falls where the views are equally good, and the
leveling (leveling.py) makes them agree there. The feather is
not sharpened: seams at a frame border or occlusion edge stay as soft as before. Normalising by the best
quality keeps the weights in range whatever the scale of the scene; the best photo's weight is its feather,
never 0, so the coverage is exactly the union of what the photos see.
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


def blend_views(n_texels: int, views: list, sharpness: float = 1.0, factors=None) -> Blend:
    """Blend the ``views`` (``sampling.ViewTexels``) over ``n_texels`` texels; ``factors[i]`` is None or the
    (3, K_i) multiplier of view i's colours (its leveling)."""
    best = np.zeros(n_texels)
    for v in views:
        best[v.index] = np.maximum(best[v.index], v.quality)
    num = np.zeros((3, n_texels), dtype=np.float32)
    den = np.zeros(n_texels)
    top = np.zeros(n_texels)
    dominant = np.full(n_texels, -1, dtype=np.int16)
    for i, v in enumerate(views):
        s = v.feather * _relative(v.quality, best[v.index], sharpness)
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
