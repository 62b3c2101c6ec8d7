# SPDX-License-Identifier: GPL-3.0-or-later
"""The UV map a bake writes into: which one, Smart UV Project when there is none (if asked), its island mask."""

from __future__ import annotations

import math

import bpy
import numpy as np

from .common import BakeError
from .raster import raster_mask


def ensure_uv_map(obj, name: str | None = None, *, smart_uv: bool = False) -> str:
    """Name of the UV map to bake into; creates one with Smart UV Project if asked and there is none."""
    uvs = obj.data.uv_layers
    if name:
        if uvs.get(name) is None:
            have = ", ".join(u.name for u in uvs) or "none"
            raise BakeError(f"Object '{obj.name}' has no UV map '{name}' (it has: {have})")
        return name
    if len(uvs):
        for uv in uvs:
            if uv.active_render:
                return uv.name
        return uvs.active.name
    if not smart_uv:
        raise BakeError(f"Object '{obj.name}' has no UV map: add one or use Smart UV Project")
    smart_uv_project(obj)
    return obj.data.uv_layers.active.name


def smart_uv_project(obj, angle_limit_deg: float = 66.0, island_margin: float = 0.01) -> None:
    """Add a UV map made by Blender's Smart UV Project (works in background mode)."""
    view_layer = bpy.context.view_layer
    prev_active = view_layer.objects.active
    prev_sel = [o for o in view_layer.objects if o.select_get()]
    prev_mode = obj.mode
    try:
        view_layer.objects.active = obj
        for o in prev_sel:
            o.select_set(False)
        obj.select_set(True)
        if not obj.data.uv_layers:
            obj.data.uv_layers.new(name="UVMap")
        bpy.ops.object.mode_set(mode='EDIT')
        bpy.ops.mesh.select_all(action='SELECT')
        bpy.ops.uv.smart_project(angle_limit=math.radians(angle_limit_deg), island_margin=island_margin)
    finally:
        if obj.mode != prev_mode:
            bpy.ops.object.mode_set(mode=prev_mode)
        obj.select_set(False)
        for o in prev_sel:
            o.select_set(True)
        view_layer.objects.active = prev_active


def uv_island_mask(obj, uv_map: str, size: int) -> np.ndarray:
    """(size, size) bool: texel centres inside a UV triangle of ``uv_map`` (row 0 = bottom)."""
    me = obj.data
    me.calc_loop_triangles()
    n = len(me.loop_triangles)
    if n == 0:
        return np.zeros((size, size), dtype=bool)
    loops = np.empty(n * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("loops", loops)
    uv = np.empty(len(me.loops) * 2, dtype=np.float64)
    me.uv_layers[uv_map].uv.foreach_get("vector", uv)
    uv = uv.reshape(-1, 2)[loops].reshape(n, 3, 2) * size
    return raster_mask(uv[..., 0], uv[..., 1], size, size)
