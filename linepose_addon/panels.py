# SPDX-License-Identifier: GPL-3.0-or-later
"""The "LinePose" sidebar tab, in the Image Editor and in the 3D Viewport (the same panels in both).

Photo (selector, image; Intrinsics closed under it) · Lines (line tool, snapping, counts; the 2D and 3D line
lists closed under it) · Pairs (pair buttons and a short list with residual and inlier mark; Point Pairs closed
under it) · Solve (live mode, result with σ, a warning when paired lines bow on the photo) · Camera & Texture
(create / update, look through, project, bake) · Import / Export (closed). The rarely needed parts are closed
sub-panels and the lists are short (LIST_ROWS), so the sidebar stays short and the mouse wheel mostly scrolls
the sidebar rather than a list (a list takes the wheel only while the pointer is over it and it has more items
than rows). Buttons whose operator cannot run are drawn disabled; Blender shows the operator's poll message in
the tooltip. The Draw Lines button is pressed (and enabled: a click stops the tool) while the line tool runs.

Each section is a function of a :class:`Ui` (layout, settings, photo, which editor); ``_SECTIONS`` makes one
panel of it in each editor. The Draw Lines button reads the running tool from ``linetool.state``.
"""

from dataclasses import dataclass

import bpy

from .linetool.photo import bowed_lines
from .linetool.state import STATE
from .overlay.common import pair_maps, point_label
from .properties import LinePoseError, active_photo, photo_distortion, photo_intrinsics

LIST_ROWS = 3            # rows of every list (photos 2): short, so the sidebar scrolls rather than the lists


def _op_registered(idname):
    """True if the operator ``module.name`` is registered (the texture part is optional)."""
    mod, _, name = idname.partition(".")
    try:
        getattr(getattr(bpy.ops, mod), name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True


def _length(a, b):
    return sum((x - y) ** 2 for x, y in zip(a, b)) ** 0.5


class LINEPOSE_UL_photos(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False, icon='IMAGE_DATA')
        if item.solved:
            row.label(text=f"{item.rms_px:.2f} px", icon='CHECKMARK')


def _draw_line_row(layout, data, item, dim):
    """A 2D (dim 2, length in px) or 3D (dim 3, in m) line row: uid, length, pair number."""
    by2, by3 = pair_maps(data)
    pi = (by2 if dim == 2 else by3).get(item.uid)
    row = layout.row(align=True)
    row.label(text=f"{dim}D {item.uid}", icon='IPO_LINEAR' if dim == 2 else 'MESH_DATA')
    length = _length(item.p1, item.p2)
    row.label(text=f"{length:.0f} px" if dim == 2 else f"{length:.2f} m")
    row.label(text=f"pair {pi + 1}" if pi is not None else "unpaired")


class LINEPOSE_UL_lines_2d(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        _draw_line_row(layout, data, item, 2)


class LINEPOSE_UL_lines_3d(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        _draw_line_row(layout, data, item, 3)


def _draw_result(row, photo, item):
    """The end of a pair / point pair row: residual with ✓ (inlier) or ⚠ (outlier) after a solve, or "off"."""
    if photo.solved and item.enabled:
        row.label(text=f"{item.residual_px:.2f} px", icon='CHECKMARK' if item.inlier else 'ERROR')
    elif not item.enabled:
        row.label(text="off")
    else:
        row.label(text="")


class LINEPOSE_UL_pairs(bpy.types.UIList):
    """Pair number. 2D line uid ↔ 3D line uid, enabled, residual after the last solve (✓ inlier, ⚠ outlier)."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.label(text=f"{index + 1}.  {item.line_2d_uid} ↔ {item.line_3d_uid}")
        _draw_result(row, data, item)


class LINEPOSE_UL_points(bpy.types.UIList):
    """Enabled, P<n> ↔ source, residual after the last solve (✓ inlier, ⚠ outlier); the active one's photo and
    world coordinates are shown (and editable) under the list."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.label(text=f"{point_label(index)} ↔ {item.source or 'point'}")
        _draw_result(row, data, item)


class _LinePosePanel:
    bl_region_type = 'UI'
    bl_category = "LinePose"


@dataclass(frozen=True)
class Ui:
    """What a section draws from: its panel's layout, the scene's LinePose settings, the active photo (None only
    for the sections that work without one) and whether the panel is in the Image Editor (else the 3D Viewport)."""

    layout: object
    settings: object
    photo: object
    in_image_editor: bool


def _no_photo(layout):
    layout.label(text="Add a photo to start", icon='INFO')


def draw_photo(ui):
    layout, settings, photo = ui.layout, ui.settings, ui.photo
    row = layout.row()
    row.template_list("LINEPOSE_UL_photos", "", settings, "photos", settings, "active_photo_index", rows=2,
                      maxrows=LIST_ROWS)
    col = row.column(align=True)
    col.operator("linepose.add_photo", text="", icon='ADD')
    col.operator("linepose.add_photo_from_image", text="", icon='IMAGE_DATA')
    col.operator("linepose.remove_photo", text="", icon='REMOVE')
    if photo is None:
        _no_photo(layout)
        return
    layout.prop(photo, "image")
    try:
        K = photo_intrinsics(photo)
    except LinePoseError as exc:
        layout.label(text=str(exc), icon='ERROR')
        return
    layout.label(text=f"{K.width} × {K.height} px · focal {K.fx:.1f} px", icon='CAMERA_DATA')


def draw_intrinsics(ui):
    photo = ui.photo
    box = ui.layout.column()
    box.prop(photo, "focal_unit", expand=True)
    if photo.focal_unit == 'MM':
        box.prop(photo, "focal_mm")
        box.prop(photo, "sensor_width_mm")
    else:
        box.prop(photo, "focal_px")
    if photo.exif_focal_mm > 0 or photo.exif_focal_35mm > 0:
        box.label(text=f"EXIF: {photo.exif_focal_mm:g} mm (35 mm eq. {photo.exif_focal_35mm:g})")
    box.prop(photo, "estimate_focal")
    box.prop(photo, "use_custom_principal_point")
    if photo.use_custom_principal_point:
        r = box.row(align=True)
        r.prop(photo, "cx")
        r.prop(photo, "cy")


def draw_lens(ui):
    layout, photo = ui.layout, ui.photo
    col = layout.column(align=True)
    col.prop(photo, "k1")
    col.prop(photo, "k2")
    col.prop(photo, "k3")
    layout.operator("linepose.lens_from_clip", icon='TRACKER')
    layout.prop(photo, "estimate_distortion")
    if photo.solved and (photo.estimate_distortion != 'NONE' or any(photo_distortion(photo))):
        draw_solved_lens(layout.box(), photo)
        if photo.estimate_distortion != 'NONE':
            layout.operator("linepose.apply_lens_estimate", icon='CHECKMARK')


def draw_solved_lens(layout, photo):
    """The last solve's k1..k3, with σ for the estimated ones (σ 0: held fixed)."""
    col = layout.column(align=True)
    for k, s in (("solved_k1", "std_k1"), ("solved_k2", "std_k2"), ("solved_k3", "std_k3")):
        v, sd = getattr(photo, k), getattr(photo, s)
        text = f"{k[-2:]} {v:+.5f}  σ {sd:.5f}" if sd > 0 else f"{k[-2:]} {v:+.5f} (fixed)"
        col.label(text=text)


def draw_lines(ui):
    layout, settings, photo = ui.layout, ui.settings, ui.photo
    if not ui.in_image_editor:
        layout.label(text="Draw 2D lines in the Image Editor", icon='INFO')
    row = layout.row(align=True)
    if ui.in_image_editor:
        running = STATE["running"]
        row.operator("linepose.draw_lines", icon='GREASEPENCIL', depress=running,
                     text="Drawing (Esc)" if running else "Draw Lines")
    row.prop(settings, "snap_edges", text="Snap to Edges" if not ui.in_image_editor else "Snap", toggle=True,
             icon='SNAP_ON' if settings.snap_edges else 'SNAP_OFF')
    layout.operator("linepose.add_lines_3d", text=f"Add 3D Lines from Selection ({len(photo.lines_3d)})",
                    icon='EDGESEL')


def draw_lines_2d(ui):
    photo = ui.photo
    row = ui.layout.row()
    row.template_list("LINEPOSE_UL_lines_2d", "", photo, "lines_2d", photo, "active_line_2d_index",
                      rows=LIST_ROWS, maxrows=LIST_ROWS)
    col = row.column(align=True)
    col.operator("linepose.remove_line_2d", text="", icon='REMOVE')
    col.operator("linepose.snap_line_2d", text="", icon='SNAP_ON')


def draw_lines_3d(ui):
    photo = ui.photo
    row = ui.layout.row()
    row.template_list("LINEPOSE_UL_lines_3d", "", photo, "lines_3d", photo, "active_line_3d_index",
                      rows=LIST_ROWS, maxrows=LIST_ROWS)
    col = row.column(align=True)
    col.operator("linepose.remove_line_3d", text="", icon='REMOVE')


def draw_pairs(ui):
    layout, photo = ui.layout, ui.photo
    col = layout.column(align=True)
    col.operator("linepose.pair_selected_edge", icon='LINKED')
    col.operator("linepose.pair", text="Pair Active 2D + Active 3D Line", icon='LINKED')
    n_on = sum(1 for p in photo.pairs if p.enabled)
    layout.label(text=f"Pairs: {len(photo.pairs)} ({n_on} enabled)")
    row = layout.row()
    row.template_list("LINEPOSE_UL_pairs", "", photo, "pairs", photo, "active_pair_index", rows=LIST_ROWS,
                      maxrows=LIST_ROWS)
    col = row.column(align=True)
    col.operator("linepose.unpair", text="", icon='REMOVE')
    col.separator()
    col.operator("linepose.move_pair", text="", icon='TRIA_UP').direction = 'UP'
    col.operator("linepose.move_pair", text="", icon='TRIA_DOWN').direction = 'DOWN'


def draw_points(ui):
    layout, photo = ui.layout, ui.photo
    layout.operator("linepose.add_point_pair", icon='VERTEXSEL')
    if ui.in_image_editor:
        layout.label(text="Line tool: Ctrl+click = point at the selected vertex", icon='INFO')
    n_on = sum(1 for p in photo.points if p.enabled)
    layout.label(text=f"Point pairs: {len(photo.points)} ({n_on} enabled)")
    row = layout.row()
    row.template_list("LINEPOSE_UL_points", "", photo, "points", photo, "active_point_index", rows=LIST_ROWS,
                      maxrows=LIST_ROWS)
    col = row.column(align=True)
    col.operator("linepose.remove_point_pair", text="", icon='REMOVE')
    i = photo.active_point_index
    if 0 <= i < len(photo.points):
        pt = photo.points[i]
        box = layout.column(align=True)
        box.prop(pt, "p2d", text="Photo (px)")
        box.prop(pt, "p3d", text="World")


def draw_solve(ui):
    layout, settings, photo = ui.layout, ui.settings, ui.photo
    row = layout.row(align=True)
    row.scale_y = 1.4
    row.operator("linepose.solve", icon='PLAY')
    row = layout.row(align=True)
    row.prop(settings, "live_solve", toggle=True, icon='REC' if settings.live_solve else 'PLAY')
    row.prop(photo, "estimate_focal", text="Focal", toggle=True)
    if not photo.solved:
        layout.label(text="Not solved yet")
        return
    box = layout.box()
    n_on = sum(1 for p in photo.pairs if p.enabled) + sum(1 for p in photo.points if p.enabled)
    box.label(text=f"RMS {photo.rms_px:.3f} px · {photo.n_inliers}/{n_on} inliers", icon='CHECKMARK')
    box.label(text=f"{photo.method} · {photo.iterations} iterations")
    sp = photo.std_position
    sa = photo.std_angles
    box.label(text=f"σ position  {sp[0] * 100:.1f} {sp[1] * 100:.1f} {sp[2] * 100:.1f} cm")
    box.label(text=f"σ ω φ κ  {sa[0]:.3f}° {sa[1]:.3f}° {sa[2]:.3f}°")
    if photo.estimate_focal:
        box.label(text=f"focal {photo.solved_fx:.1f} px  σ {photo.std_focal:.2f} px")
    else:
        box.label(text=f"focal {photo.solved_fx:.1f} px (fixed)")
    if photo.estimate_distortion != 'NONE':
        draw_solved_lens(box, photo)
    bowed = bowed_lines(photo, compute=False)     # what the last Solve found (drawing never computes it)
    if bowed:
        worst = max(abs(b.sagitta_px) for _n, b in bowed)
        col = box.column(align=True)
        col.alert = True
        col.label(text=f"{len(bowed)} paired line(s) bow up to {worst:.1f} px", icon='ERROR')
        col.label(text=_LENS_ADVICE[photo.estimate_distortion])


_LENS_ADVICE = {
    'NONE': "The lens distorts: set Estimate Distortion (Lens Distortion) to k1 and solve again",
    'K1': "The distortion is off: set Estimate Distortion to k1 + k2 and solve again",
    'K1K2': "The lens distorts more than k1 + k2 describe: the pose may be off",
}


def draw_camera(ui):
    layout, photo = ui.layout, ui.photo
    col = layout.column(align=True)
    col.operator("linepose.create_camera", icon='OUTLINER_OB_CAMERA')
    col.operator("linepose.look_through", icon='VIEW_CAMERA')
    if photo.camera is not None:
        layout.label(text=f"Camera: {photo.camera.name}", icon='CAMERA_DATA')
    texture_ops = [op for op in ("linepose.project_photo", "linepose.bake_texture", "linepose.remove_projection")
                   if _op_registered(op)]
    if texture_ops:
        box = layout.box()
        box.label(text="Texture", icon='TEXTURE')
        col = box.column(align=True)
        for op in texture_ops:
            col.operator(op)


def draw_io(ui):
    row = ui.layout.row(align=True)
    row.operator("linepose.import_pairs", icon='IMPORT')
    row.operator("linepose.export_pairs", icon='EXPORT')


def _panel_draw(fn, needs_photo):
    def draw(self, context):
        photo = active_photo(context)
        if needs_photo and photo is None:
            _no_photo(self.layout)
            return
        fn(Ui(self.layout, context.scene.linepose, photo, context.area.type == 'IMAGE_EDITOR'))
    return draw


_SECTIONS = (
    # (id, label, draw, default closed, parent id); all but "photo" and "io" need an active photo
    ("photo", "Photo", draw_photo, False, None),
    ("intrinsics", "Intrinsics", draw_intrinsics, True, "photo"),
    ("lens", "Lens Distortion", draw_lens, True, "photo"),
    ("lines", "Lines", draw_lines, False, None),
    ("lines_2d", "2D Lines", draw_lines_2d, True, "lines"),
    ("lines_3d", "3D Lines", draw_lines_3d, True, "lines"),
    ("pairs", "Pairs", draw_pairs, False, None),
    ("points", "Point Pairs", draw_points, True, "pairs"),
    ("solve", "Solve", draw_solve, False, None),
    ("camera", "Camera & Texture", draw_camera, False, None),
    ("io", "Import / Export", draw_io, True, None),
)


#: the sub-panels whose header shows how many items their list holds (at its right end, also when closed)
_COUNTED = {"lines_2d": "lines_2d", "lines_3d": "lines_3d", "points": "points"}


def _header_count(collection):
    def draw_header_preset(self, context):
        photo = active_photo(context)
        if photo is not None:
            self.layout.label(text=str(len(getattr(photo, collection))))
    return draw_header_preset


def _make_panels():
    classes = []
    for space, tag in (('IMAGE_EDITOR', "image"), ('VIEW_3D', "view3d")):
        for sid, label, fn, closed, parent in _SECTIONS:
            attrs = {
                "bl_idname": f"LINEPOSE_PT_{tag}_{sid}",
                "bl_label": label,
                "bl_space_type": space,
                "draw": _panel_draw(fn, sid not in ("photo", "io")),
                "poll": classmethod(lambda cls, context: getattr(context.scene, "linepose", None) is not None),
            }
            if sid in _COUNTED:
                attrs["draw_header_preset"] = _header_count(_COUNTED[sid])
            if closed:
                attrs["bl_options"] = {'DEFAULT_CLOSED'}
            if parent:
                attrs["bl_parent_id"] = f"LINEPOSE_PT_{tag}_{parent}"
            classes.append(type(f"LINEPOSE_PT_{tag}_{sid}", (_LinePosePanel, bpy.types.Panel), attrs))
    return tuple(classes)


CLASSES = (LINEPOSE_UL_photos, LINEPOSE_UL_lines_2d, LINEPOSE_UL_lines_3d, LINEPOSE_UL_pairs,
           LINEPOSE_UL_points) + _make_panels()
