# SPDX-License-Identifier: GPL-3.0-or-later
"""Image Editor overlay (POST_PIXEL): the photo's 2D lines (a snapped one through its edge samples), their pair
numbers, and after a solve the paired 3D lines projected through the solved camera and lens (curves when the lens
distorts, :mod:`.curves`) with each pair's residual (outliers red). Point pairs: a circle with a
cross and "P<n>" at the photo point; after a solve an 'x' at the reprojected world point (reprojection colour,
outliers red), joined to the photo point, with its residual.

Drawn only when the editor shows the active photo's image. Shaders: 'POLYLINE_UNIFORM_COLOR' (lines, widths) and
text with blf — both exist in Blender 4.2 and 5.x.
"""

import blf
import gpu
import numpy as np
from gpu_extras.batch import batch_for_shader

from ...solver import Intrinsics, SolverError
from ...solver.geometry import project_points
from ..core.pairs import line_samples
from ..linetool.state import STATE
from ..properties import active_photo
from . import common, curves, timing

_shader = {}


def polyline_shader():
    sh = _shader.get("poly")
    if sh is None:
        sh = _shader["poly"] = gpu.shader.from_builtin('POLYLINE_UNIFORM_COLOR')
    return sh


def draw_segments(segs, color, width, alpha=1.0):
    """segs: list of ((x1, y1), (x2, y2)) region pixels (or 3D points in POST_VIEW)."""
    if not segs:
        return
    coords = []
    for a, b in segs:
        coords.append((a[0], a[1], a[2] if len(a) > 2 else 0.0))
        coords.append((b[0], b[1], b[2] if len(b) > 2 else 0.0))
    sh = polyline_shader()
    batch = batch_for_shader(sh, 'LINES', {"pos": coords})
    sh.bind()
    sh.uniform_float("viewportSize", gpu.state.viewport_get()[2:])
    sh.uniform_float("lineWidth", width)
    sh.uniform_float("color", (*color[:3], alpha))
    batch.draw(sh)


def squares(points, half):
    """Outline squares (as segments) around region points."""
    segs = []
    for x, y in points:
        a, b, c, d = (x - half, y - half), (x + half, y - half), (x + half, y + half), (x - half, y + half)
        segs += [(a, b), (b, c), (c, d), (d, a)]
    return segs


def text(x, y, s, color, size=13):
    font = 0
    blf.size(font, size)
    blf.color(font, *color[:3], 1.0)
    blf.enable(font, blf.SHADOW)
    blf.shadow(font, 3, 0.0, 0.0, 0.0, 0.9)
    blf.shadow_offset(font, 1, -1)
    blf.position(font, x, y, 0)
    blf.draw(font, s)
    blf.disable(font, blf.SHADOW)


def solved_intrinsics(photo):
    """The last solve's intrinsics with its lens distortion (pinhole when the coefficients cannot be used)."""
    w, h = photo.image.size[:]
    K = Intrinsics(width=w, height=h, fx=photo.solved_fx, fy=photo.solved_fy or photo.solved_fx,
                   cx=photo.solved_cx, cy=photo.solved_cy)
    k = (photo.solved_k1, photo.solved_k2, photo.solved_k3)
    if not any(k):
        return K
    try:
        return K.with_distortion(k)
    except SolverError:
        return K


def reprojections(photo):
    """[(pair index, (M, 2) px, residual, inlier, enabled)] of the paired 3D lines after a solve: each a polyline
    through the lens (:func:`curves.reproject_curve`; its two ends for a pinhole lens)."""
    if not photo.solved or photo.image is None or photo.solved_fx <= 0:
        return []
    R = np.array(photo.rotation, dtype=float).reshape(3, 3)
    t = np.array(photo.translation, dtype=float)
    K = solved_intrinsics(photo)
    lines3 = {ln.uid: ln for ln in photo.lines_3d}
    out = []
    for i, pair in enumerate(photo.pairs):
        ln = lines3.get(pair.line_3d_uid)
        if ln is None:
            continue
        uv = curves.reproject_curve(R, t, K, tuple(ln.p1), tuple(ln.p2))
        if uv is None or not np.all(np.isfinite(uv)):
            continue
        out.append((i, uv, pair.residual_px, pair.inlier, pair.enabled))
    return out


def point_reprojections(photo):
    """[(point index, (2,) px, residual, inlier, enabled)] of the world points (in front of the camera) after a
    solve."""
    if not photo.solved or photo.image is None or photo.solved_fx <= 0 or not photo.points:
        return []
    R = np.array(photo.rotation, dtype=float).reshape(3, 3)
    t = np.array(photo.translation, dtype=float)
    K = solved_intrinsics(photo)
    X = np.array([tuple(pt.p3d) for pt in photo.points], dtype=float).reshape(-1, 3)
    z = (X @ R.T + t)[:, 2]
    uv = project_points(R, t, K, X)
    out = []
    for i, pt in enumerate(photo.points):
        if z[i] > 1e-3 and np.all(np.isfinite(uv[i])):
            out.append((i, uv[i], pt.residual_px, pt.inlier, pt.enabled))
    return out


def _add_points(photo, region, size, ui, add, texts):
    """The point pairs' markers (and reprojections after a solve) into the overlay's layers / texts."""
    to_reg = common.image_to_region
    marks = {}
    for i, uv, res, inlier, enabled in point_reprojections(photo):
        q = to_reg(region, size, *uv)
        a = to_reg(region, size, *photo.points[i].p2d)
        col, label = common.result_style(res, inlier, enabled)
        alpha = 0.95 if enabled else 0.4
        add(0, col, 1.0 * ui, alpha, (a, q))
        for seg in common.cross_segments(q[0], q[1], 6.0 * ui, diagonal=True):
            add(1, (0, 0, 0), 4.0 * ui, 0.7, seg)
            add(4, col, 2.0 * ui, alpha, seg)
        marks[i] = q
        texts.append((q[0] + 8 * ui, q[1] - 18 * ui, label, col, int(11 * ui)))
    active_i = photo.active_point_index
    for i, pt in enumerate(photo.points):
        x, y = to_reg(region, size, *pt.p2d)
        col = common.point_color(i)
        alpha = 1.0 if pt.enabled else 0.45
        ring = common.circle_segments(x, y, 6.0 * ui)
        for seg in ring:
            add(1, (0, 0, 0), 4.5 * ui, 0.7, seg)
            add(3, col, 2.0 * ui, alpha, seg)
        for seg in common.cross_segments(x, y, 3.5 * ui):
            add(3, col, 1.5 * ui, alpha, seg)
        hover = STATE["running"] and STATE["hover_point"] == pt.uid
        if pt.select or i == active_i or hover:
            hi = (1, 1, 0.2) if (pt.select or hover) else common.ACTIVE
            for seg in common.circle_segments(x, y, 9.5 * ui):
                add(5, hi, 1.5 * ui, 0.9, seg)
        texts.append((x + 9 * ui, y + 5 * ui, common.point_label(i), col, int(14 * ui)))


def draw_image_overlay():
    import time

    import bpy

    t0 = time.perf_counter()
    try:
        _draw(bpy.context)
    finally:
        timing.draw_done(time.perf_counter() - t0)
        timing.frame_drawn()


def _draw(context):
    space = context.space_data
    region = context.region
    photo = active_photo(context)
    if photo is None or photo.image is None or space is None or space.image != photo.image:
        return
    size = photo.image.size[:]
    if size[0] <= 0 or size[1] <= 0:
        return
    ui = context.preferences.view.ui_scale
    gpu.state.blend_set('ALPHA')
    layers = _Layers()
    texts = []
    _add_reprojections(photo, region, size, ui, layers.add, texts)   # under the drawn lines
    handles = _add_lines(photo, region, size, ui, layers.add, texts)
    _add_points(photo, region, size, ui, layers.add, texts)
    layers.draw()
    for t in texts:
        text(*t)
    if STATE["running"]:
        _draw_tool_marks(photo, region, size, ui, *handles)
    if photo.solved:
        text(10 * ui, 30 * ui,
             f"RMS {photo.rms_px:.2f} px · {photo.n_inliers}/"
             f"{sum(p.enabled for p in photo.pairs) + sum(p.enabled for p in photo.points)} inliers",
             (1, 1, 1), int(13 * ui))
    gpu.state.blend_set('NONE')


class _Layers:
    """Segments batched per style: one draw call per (layer, colour, width, alpha), lower layers first."""

    def __init__(self):
        self._segs = {}

    def add(self, layer, color, width, alpha, seg):
        self._segs.setdefault((layer, tuple(color[:3]), width, alpha), []).append(seg)

    def draw(self):
        for (_layer, color, width, alpha), segs in sorted(self._segs.items(), key=lambda kv: kv[0][0]):
            draw_segments(segs, color, width, alpha)


def _add_reprojections(photo, region, size, ui, add, texts):
    """The paired 3D lines projected through the solved camera, each with its residual (outliers red, disabled
    pairs dimmed and "off")."""
    to_reg = common.image_to_region
    for _i, uv, res, inlier, enabled in reprojections(photo):
        pts = [to_reg(region, size, *p) for p in uv]
        col, label = common.result_style(res, inlier, enabled)  # a disabled pair: dimmed and "off"
        for seg in curves.polyline_segments(pts):
            add(0, col, 1.5 * ui, 0.95 if enabled else 0.4, seg)
        mx, my = pts[len(pts) // 2] if len(pts) > 2 else (0.5 * (pts[0][0] + pts[1][0]), 0.5 * (pts[0][1] + pts[1][1]))
        texts.append((mx + 6 * ui, my - 16 * ui, label, col, int(11 * ui)))


def _add_lines(photo, region, size, ui, add, texts):
    """The 2D lines (:func:`common.line_style`: haloed, unpaired ones white on a wide dark halo; the active one
    white-rimmed; pair colour, dimmed if the pair is disabled) with their pair numbers. Returns (handles,
    selected handles): the endpoints in region pixels, for the tool."""
    to_reg = common.image_to_region
    by2, _by3 = common.pair_maps(photo)
    active_i = photo.active_line_2d_index
    handles, handles_sel = [], []
    for k, line in enumerate(photo.lines_2d):
        a = to_reg(region, size, *line.p1)
        b = to_reg(region, size, *line.p2)
        pi = by2.get(line.uid)
        col = common.pair_color(pi) if pi is not None else None
        hover = STATE["running"] and STATE["hover_uid"] == line.uid
        segs = [(a, b)]
        if len(line.samples) > 2:          # a snapped line: through the edge points it follows
            segs = curves.polyline_segments([to_reg(region, size, *p) for p in line_samples(line)])
        for layer, colour, width, alpha in common.line_style(
                col, enabled=pi is None or photo.pairs[pi].enabled, active=k == active_i,
                emphasised=hover or line.select, ui=ui):
            for seg in segs:
                add(layer, colour, width, alpha, seg)
        (handles_sel if (line.select or k == active_i) else handles).extend((a, b))
        if pi is not None:
            texts.append(_pair_number(a, b, pi, col, ui))
    return handles, handles_sel


def _pair_number(a, b, pi, col, ui):
    """The text of pair number ``pi + 1`` beside the middle of the region segment a-b (on its left normal)."""
    mx, my = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    dx, dy = b[0] - a[0], b[1] - a[1]
    ln = max(1e-6, (dx * dx + dy * dy) ** 0.5)
    nx, ny = -dy / ln, dx / ln
    return (mx + 9 * ui * nx - 4 * ui, my + 9 * ui * ny - 5 * ui, str(pi + 1), col, int(15 * ui))


def _draw_tool_marks(photo, region, size, ui, handles, handles_sel):
    """While the line tool runs: end handles (selected ones yellow), the hovered end, the tool's status line."""
    draw_segments(squares(handles, 3.5 * ui), (1, 1, 1), 1.5 * ui, alpha=0.8)
    draw_segments(squares(handles_sel, 4.5 * ui), (1, 1, 0.2), 2.0 * ui)
    if STATE["hover_end"] in (1, 2):
        for line in photo.lines_2d:
            if line.uid == STATE["hover_uid"]:
                p = line.p1 if STATE["hover_end"] == 1 else line.p2
                draw_segments(squares([common.image_to_region(region, size, *p)], 7.0 * ui), (1, 1, 0.2),
                              2.0 * ui)
    text(10 * ui, 10 * ui, "LinePose line tool" + (f" — {STATE['last_snap']}" if STATE["last_snap"] else ""),
         (1, 1, 1), int(12 * ui))
