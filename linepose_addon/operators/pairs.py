# SPDX-License-Identifier: GPL-3.0-or-later
"""Pair the active 2D line with the active 3D line; unpair."""

import bpy

from .. import headless
from . import USER_ERRORS, active_item, poll_active, report_error


class LINEPOSE_OT_pair(bpy.types.Operator):
    """Pair the active 2D line with the active 3D line (a 2D line already paired is re-paired)"""

    bl_idname = "linepose.pair"
    bl_label = "Pair Lines"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_active(cls, context, "lines_2d", "lines_3d")

    def execute(self, context):
        photo = headless.active_photo(context)
        a = active_item(photo, "lines_2d").uid
        b = active_item(photo, "lines_3d").uid
        try:
            headless.pair_lines(photo, a, b)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"Paired 2D line {a} with 3D line {b} ({len(photo.pairs)} pairs)")
        return {'FINISHED'}


class LINEPOSE_OT_unpair(bpy.types.Operator):
    """Remove the active pair (the lines stay)"""

    bl_idname = "linepose.unpair"
    bl_label = "Unpair"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_active(cls, context, "pairs")

    def execute(self, context):
        try:
            headless.unpair(headless.active_photo(context))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_pair, LINEPOSE_OT_unpair)
