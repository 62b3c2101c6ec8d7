# SPDX-License-Identifier: GPL-3.0-or-later
"""3D Viewport overlay: the active photo's 3D lines (POST_VIEW), paired ones in their pair's colour, with the
pair number at the line's middle (POST_PIXEL, blf) — the same number and colour as the 2D partner on the photo.
Point pairs: a circle with a cross at the world point and "P<n>", as on the photo (POST_PIXEL)."""

import gpu
from bpy_extras.view3d_utils import location_3d_to_region_2d

from ..properties import active_photo
from . import common
from .image_overlay import draw_segments, text


def draw_view3d_lines():
    import bpy

    context = bpy.context
    photo = active_photo(context)
    if photo is None or not photo.lines_3d:
        return
    _by2, by3 = common.pair_maps(photo)
    ui = context.preferences.view.ui_scale
    depth = gpu.state.depth_test_get()
    gpu.state.blend_set('ALPHA')
    gpu.state.depth_test_set('NONE')       # always visible, also behind the model
    active_i = photo.active_line_3d_index
    layers = {}                              # one draw call per style
    for k, ln in enumerate(photo.lines_3d):
        seg = (tuple(ln.p1), tuple(ln.p2))
        pi = by3.get(ln.uid)
        col = common.pair_color(pi) if pi is not None else common.UNPAIRED
        if k == active_i:
            layers.setdefault((0, (0, 0, 0), 8.0 * ui, 0.6), []).append(seg)
            layers.setdefault((1, common.ACTIVE, 5.0 * ui, 1.0), []).append(seg)
        else:
            layers.setdefault((0, (0, 0, 0), 5.0 * ui, 0.5), []).append(seg)
        layers.setdefault((2, tuple(col), 3.0 * ui, 1.0), []).append(seg)
    for (_layer, color, width, alpha), segs in sorted(layers.items(), key=lambda kv: kv[0][0]):
        draw_segments(segs, color, width, alpha)
    gpu.state.blend_set('NONE')
    gpu.state.depth_test_set(depth)


def draw_view3d_labels():
    import bpy

    context = bpy.context
    photo = active_photo(context)
    if photo is None or not (photo.lines_3d or photo.points):
        return
    region, rv3d = context.region, context.region_data
    if rv3d is None:
        return
    _draw_points(photo, region, rv3d, context.preferences.view.ui_scale)
    _by2, by3 = common.pair_maps(photo)
    ui = context.preferences.view.ui_scale
    for ln in photo.lines_3d:
        pi = by3.get(ln.uid)
        if pi is None:
            continue
        mid = [(a + b) * 0.5 for a, b in zip(ln.p1, ln.p2)]
        p = location_3d_to_region_2d(region, rv3d, mid)
        if p is None:
            continue
        text(p[0] + 6 * ui, p[1] + 6 * ui, str(pi + 1), common.pair_color(pi), int(15 * ui))


def _draw_points(photo, region, rv3d, ui):
    """The point pairs' world points as screen-size markers with their number (outlines first, one call per
    style)."""
    if not photo.points:
        return
    layers = {}
    labels = []
    for i, pt in enumerate(photo.points):
        p = location_3d_to_region_2d(region, rv3d, tuple(pt.p3d))
        if p is None:
            continue
        col = common.point_color(i)
        alpha = 1.0 if pt.enabled else 0.45
        for seg in common.circle_segments(p[0], p[1], 6.0 * ui):
            layers.setdefault((0, (0, 0, 0), 4.5 * ui, 0.7), []).append(seg)
            layers.setdefault((1, tuple(col), 2.0 * ui, alpha), []).append(seg)
        for seg in common.cross_segments(p[0], p[1], 3.5 * ui):
            layers.setdefault((1, tuple(col), 1.5 * ui, alpha), []).append(seg)
        if i == photo.active_point_index:
            for seg in common.circle_segments(p[0], p[1], 9.5 * ui):
                layers.setdefault((2, common.ACTIVE, 1.5 * ui, 0.9), []).append(seg)
        labels.append((p[0] + 9 * ui, p[1] + 5 * ui, common.point_label(i), col, int(14 * ui)))
    gpu.state.blend_set('ALPHA')
    for (_layer, color, width, alpha), segs in sorted(layers.items(), key=lambda kv: kv[0][0]):
        draw_segments(segs, color, width, alpha)
    gpu.state.blend_set('NONE')
    for t in labels:
        text(*t)
