# SPDX-License-Identifier: GPL-3.0-or-later
"""The sRGB transfer functions (IEC 61966-2-1) used to write baked scene-linear colours as 8-bit PNG codes.

Pure NumPy (no bpy).
"""

from __future__ import annotations

import numpy as np

_LUT_N = 65535
_LUT = None


def srgb_encode(c: np.ndarray) -> np.ndarray:
    """Scene-linear -> sRGB-encoded, clipped to [0, 1] (float32 stays float32)."""
    c = np.asarray(c)
    dt = np.dtype(np.float32) if c.dtype == np.float32 else np.dtype(np.float64)
    c = np.minimum(np.maximum(c.astype(dt, copy=False), dt.type(0.0)), dt.type(1.0))
    hi = np.power(c, dt.type(1.0 / 2.4))
    hi *= dt.type(1.055)
    hi -= dt.type(0.055)
    low = c <= 0.0031308
    hi[low] = c[low] * dt.type(12.92)
    return hi


def srgb_bytes(linear: np.ndarray) -> np.ndarray:
    """Scene-linear -> 8-bit sRGB codes (uint8) through a 16-bit lookup table (fast for big textures; within
    one code of the exact rounding)."""
    global _LUT
    if _LUT is None:
        _LUT = np.round(srgb_encode(np.arange(_LUT_N + 1) / _LUT_N) * 255.0).astype(np.uint8)
    x = np.asarray(linear, dtype=np.float32) * np.float32(_LUT_N)
    np.minimum(np.maximum(x, np.float32(0.0), out=x), np.float32(_LUT_N), out=x)
    x += np.float32(0.5)
    return _LUT[x.astype(np.uint16)]


def srgb_decode(c: np.ndarray) -> np.ndarray:
    """sRGB-encoded -> scene-linear (float32 stays float32, anything else becomes float64)."""
    c = np.asarray(c)
    dt = np.dtype(np.float32) if c.dtype == np.float32 else np.dtype(np.float64)
    c = c.astype(dt, copy=False)
    return np.where(c <= dt.type(0.04045), c / dt.type(12.92),
                    np.power((c + dt.type(0.055)) / dt.type(1.055), dt.type(2.4)))
