# SPDX-License-Identifier: GPL-3.0-or-later
"""3D lines from the selected mesh edges (Edit Mode), and removing lines."""

import bpy

from .. import headless
from . import USER_ERRORS, active_item, poll_active, poll_photo, report_error


class LINEPOSE_OT_add_lines_3d(bpy.types.Operator):
    """Add the selected mesh edges (a collinear chain makes one line), or two selected vertices, as 3D lines
    in world coordinates"""

    bl_idname = "linepose.add_lines_3d"
    bl_label = "Add 3D Lines from Selection"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if poll_photo(cls, context, need_image=False) is None:
            return False
        if context.mode != 'EDIT_MESH':
            cls.poll_message_set("Enter Edit Mode on a mesh and select edges (or two vertices)")
            return False
        return True

    def execute(self, context):
        photo = headless.active_photo(context)
        try:
            uids = headless.add_lines_3d_from_edit_mesh(context, photo)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        if not uids:
            self.report({'WARNING'}, "The selected lines are already in the photo's 3D lines")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Added {len(uids)} 3D line{'s' if len(uids) != 1 else ''}")
        return {'FINISHED'}


class _RemoveLine:
    bl_options = {'REGISTER', 'UNDO'}
    kind = ""  # "2d" / "3d"

    @classmethod
    def poll(cls, context):
        return poll_active(cls, context, f"lines_{cls.kind}")

    def execute(self, context):
        photo = headless.active_photo(context)
        uid = active_item(photo, f"lines_{self.kind}").uid
        try:
            getattr(headless, f"remove_line_{self.kind}")(photo, uid)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        return {'FINISHED'}


class LINEPOSE_OT_remove_line_3d(_RemoveLine, bpy.types.Operator):
    """Remove the active 3D line and its pairs"""

    bl_idname = "linepose.remove_line_3d"
    bl_label = "Remove 3D Line"
    kind = "3d"


class LINEPOSE_OT_remove_line_2d(_RemoveLine, bpy.types.Operator):
    """Remove the active 2D line and its pairs"""

    bl_idname = "linepose.remove_line_2d"
    bl_label = "Remove 2D Line"
    kind = "2d"


CLASSES = (LINEPOSE_OT_add_lines_3d, LINEPOSE_OT_remove_line_3d, LINEPOSE_OT_remove_line_2d)
