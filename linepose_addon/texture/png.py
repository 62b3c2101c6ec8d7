# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing the baked texture and its coverage mask as PNG files through Blender's own colour conversion.

A scene-linear texture goes through a temporary float image and ``Image.save_render`` with the Standard view
transform (no look, no dither; the scene's settings are put back), so a pixel of an sRGB photo comes back with
the value it had; the mask is written as 8-bit codes directly.
"""

from __future__ import annotations

import os

import bpy
import numpy as np


def _save_png(name: str, codes: np.ndarray, path: str) -> bpy.types.Image:
    """Save (h, w, 3) uint8 sRGB codes as an 8-bit PNG through a byte image named ``name``."""
    h, w = codes.shape[:2]
    img = bpy.data.images.get(name)
    if img is not None and (tuple(img.size) != (w, h) or img.is_float or img.source != 'GENERATED'):
        bpy.data.images.remove(img)
        img = None
    if img is None:
        img = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=False)
    img.colorspace_settings.name = 'sRGB'
    lut = np.arange(256, dtype=np.float32) / np.float32(255.0)
    px = np.ones((h, w, 4), dtype=np.float32)
    px[..., :3] = lut[codes]
    img.pixels.foreach_set(px.ravel())
    img.filepath_raw = path
    img.file_format = 'PNG'
    img.save()
    return img


def save_linear_png(scene, img, path: str) -> None:
    """Save a float image holding scene-linear colours as an 8-bit sRGB PNG (Blender's own conversion, with
    the Standard view transform, no look, no dither; the scene's settings are put back)."""
    vs, ds, r = scene.view_settings, scene.display_settings, scene.render
    fmt = r.image_settings
    saved = [(vs, k, getattr(vs, k)) for k in ("view_transform", "look", "exposure", "gamma", "use_curve_mapping")
             if hasattr(vs, k)]
    if hasattr(vs, "use_white_balance"):
        saved.append((vs, "use_white_balance", vs.use_white_balance))
    saved += [(ds, "display_device", ds.display_device), (r, "dither_intensity", r.dither_intensity)]
    saved += [(fmt, k, getattr(fmt, k)) for k in ("file_format", "color_mode", "color_depth", "compression")]
    try:
        ds.display_device = 'sRGB'
        vs.view_transform = 'Standard'
        vs.look = 'None'
        vs.exposure, vs.gamma, vs.use_curve_mapping = 0.0, 1.0, False
        if hasattr(vs, "use_white_balance"):
            vs.use_white_balance = False
        r.dither_intensity = 0.0
        fmt.file_format = 'PNG'
        fmt.color_mode = 'RGB'
        fmt.color_depth = '8'
        fmt.compression = 15
        if img.colorspace_settings.name != 'Linear Rec.709':
            img.colorspace_settings.name = 'Linear Rec.709'
        img.save_render(path, scene=scene)
    finally:
        for owner, k, v in reversed(saved):
            setattr(owner, k, v)


def save_texture(scene, px: np.ndarray, out_path: str) -> bpy.types.Image:
    """Write the scene-linear pixels ``px`` (size, size, 4) as the sRGB PNG at ``out_path`` (through a
    temporary float image); returns that PNG loaded as an image named after the file."""
    size = px.shape[0]
    target = bpy.data.images.new("LinePose Bake (temporary)", width=size, height=size, alpha=True,
                                 float_buffer=True)
    try:
        target.colorspace_settings.name = 'Linear Rec.709'
        target.pixels.foreach_set(px.ravel())
        save_linear_png(scene, target, out_path)
    finally:
        bpy.data.images.remove(target)
    image = bpy.data.images.load(out_path, check_existing=False)
    image.name = os.path.splitext(os.path.basename(out_path))[0]
    return image


def save_mask(covered: np.ndarray, mask_path: str | None) -> str | None:
    """Save the coverage mask (white = covered) at ``mask_path`` if given; returns the path written or None."""
    if not mask_path:
        return None
    m = np.repeat(covered[..., None].astype(np.uint8) * np.uint8(255), 3, axis=-1)
    mimg = _save_png(os.path.splitext(os.path.basename(mask_path))[0], m, mask_path)
    bpy.data.images.remove(mimg)
    return mask_path
