# SPDX-License-Identifier: GPL-3.0-or-later
"""UI-only operators: pair the active 2D line with the selected mesh edge in one click (Ctrl+Shift+P in the
Image Editor and in mesh Edit Mode), move a pair up / down in the list."""

import bpy
import numpy as np
from bpy.props import EnumProperty

from .. import headless
from ..core.selection import selected_points
from . import USER_ERRORS, poll_photo, report_error

_keymaps = []


def _lines_on_selection(photo, P, tol=1e-6):
    """uids of the photo's 3D lines whose two endpoints are both selected vertices."""
    if len(P) == 0:
        return []
    out = []
    for ln in photo.lines_3d:
        d1 = np.min(np.linalg.norm(P - np.array(ln.p1), axis=1))
        d2 = np.min(np.linalg.norm(P - np.array(ln.p2), axis=1))
        if d1 <= tol and d2 <= tol:
            out.append(ln.uid)
    return out


class LINEPOSE_OT_pair_selected_edge(bpy.types.Operator):
    """Pair the active 2D line with the selected mesh edge (a collinear chain of edges, or two vertices),
    adding it as a 3D line if needed"""

    bl_idname = "linepose.pair_selected_edge"
    bl_label = "Pair with Selected Edge"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        photo = poll_photo(cls, context, need_image=False)
        if photo is None:
            return False
        if not 0 <= photo.active_line_2d_index < len(photo.lines_2d):
            cls.poll_message_set("No active 2D line: draw or select a line on the photo")
            return False
        if not any(o.type == 'MESH' and o.mode == 'EDIT' for o in context.view_layer.objects):
            cls.poll_message_set("Select the matching edge of the model in Edit Mode")
            return False
        return True

    def execute(self, context):
        photo = headless.active_photo(context)
        uid_2d = photo.lines_2d[photo.active_line_2d_index].uid
        try:
            new = headless.add_lines_3d_from_edit_mesh(context, photo)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        uids = new or _lines_on_selection(photo, selected_points(context))
        if len(uids) != 1:
            for uid in new:          # change nothing: take back what was just added
                headless.remove_line_3d(photo, uid)
            self.report({'ERROR'}, f"Select ONE straight edge (or a collinear chain, or two vertices): "
                                   f"the selection makes {len(uids)} lines")
            return {'CANCELLED'}
        uid_3d = uids[0]
        for i, ln in enumerate(photo.lines_3d):
            if ln.uid == uid_3d:
                photo.active_line_3d_index = i
        try:
            index = headless.pair_lines(photo, uid_2d, uid_3d)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"Pair {index + 1}: 2D line {uid_2d} with 3D line {uid_3d}")
        _redraw(context)
        return {'FINISHED'}


class LINEPOSE_OT_move_pair(bpy.types.Operator):
    """Move the active pair up or down in the list (its number changes)"""

    bl_idname = "linepose.move_pair"
    bl_label = "Move Pair"
    bl_options = {'REGISTER', 'UNDO'}

    direction: EnumProperty(items=(('UP', "Up", "Move the pair up"), ('DOWN', "Down", "Move the pair down")),
                            name="Direction", default='UP')

    @classmethod
    def poll(cls, context):
        photo = poll_photo(cls, context, need_image=False)
        if photo is None:
            return False
        if not 0 <= photo.active_pair_index < len(photo.pairs):
            cls.poll_message_set("No active pair")
            return False
        if len(photo.pairs) < 2:
            cls.poll_message_set("Only one pair")
            return False
        return True

    def execute(self, context):
        photo = headless.active_photo(context)
        i = photo.active_pair_index
        j = i - 1 if self.direction == 'UP' else i + 1
        if not 0 <= j < len(photo.pairs):
            self.report({'WARNING'}, f"Pair {i + 1} is already at the {'top' if j < 0 else 'bottom'}")
            return {'CANCELLED'}
        photo.pairs.move(i, j)
        photo.active_pair_index = j
        _redraw(context)
        return {'FINISHED'}


def _redraw(context):
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
                area.tag_redraw()


CLASSES = (LINEPOSE_OT_pair_selected_edge, LINEPOSE_OT_move_pair)


def register():
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is None:            # background mode: no key configuration
        return
    for name, space in (("Mesh", 'EMPTY'), ("Image", 'IMAGE_EDITOR')):
        km = kc.keymaps.new(name=name, space_type=space)
        kmi = km.keymap_items.new(LINEPOSE_OT_pair_selected_edge.bl_idname, 'P', 'PRESS', ctrl=True, shift=True)
        _keymaps.append((km, kmi))


def unregister():
    for km, kmi in _keymaps:
        try:
            km.keymap_items.remove(kmi)
        except (ReferenceError, RuntimeError):
            pass
    _keymaps.clear()
