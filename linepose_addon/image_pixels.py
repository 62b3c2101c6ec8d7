# SPDX-License-Identifier: GPL-3.0-or-later
"""The pixels of a bpy Image as a NumPy array, row 0 = top (duck-typed: no bpy import needed).

Blender stores ``Image.pixels`` bottom row first; :func:`array_from_pixels` flips them once into the project's
pixel convention (origin at the top-left corner, x right, y down). :func:`image_array` reads an image once and
keeps the last few arrays, keyed on the image's state (name, size, file, source, unsaved edits), so the line tool
and the detection do not read a large photo again on every stroke; :func:`clear_cache` forgets them (a file load).
"""

from __future__ import annotations

import numpy as np

__all__ = ("array_from_pixels", "clear_cache", "image_array")

_CACHE: dict = {}
_CACHE_MAX = 4


def array_from_pixels(pixels: np.ndarray, width: int, height: int, channels: int = 4) -> np.ndarray:
    """Blender-ordered flat pixels (bottom row first) -> (H, W, 3) float32 RGB (or (H, W) for 1-2 channels),
    row 0 = top."""
    a = np.asarray(pixels, dtype=np.float32).reshape(height, width, channels)[::-1]
    a = a[..., :3] if channels >= 3 else a[..., 0]
    return np.ascontiguousarray(a, dtype=np.float32)


def _image_key(image):
    return (image.name_full, tuple(image.size), image.filepath_raw, image.source,
            bool(getattr(image, "is_dirty", False)))


def image_array(image) -> np.ndarray:
    """(H, W, 3) float32 RGB of a bpy Image (row 0 = top), read once and cached per image state."""
    key = _image_key(image)
    g = _CACHE.get(key)
    if g is not None:
        return g
    width, height = int(image.size[0]), int(image.size[1])
    if width <= 0 or height <= 0:
        raise ValueError(f"image '{image.name}' has no pixels (size {width}x{height})")
    ch = int(image.channels)
    buf = np.empty(width * height * ch, dtype=np.float32)
    image.pixels.foreach_get(buf)
    g = array_from_pixels(buf, width, height, ch)
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = g
    return g


def clear_cache() -> None:
    _CACHE.clear()
