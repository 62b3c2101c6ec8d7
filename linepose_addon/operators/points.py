# SPDX-License-Identifier: GPL-3.0-or-later
"""Point pairs: a photo position and the single mesh vertex selected in Edit Mode (world coordinates); remove.

In the Image Editor's line tool, Ctrl+click on the photo does the same at the click (see operators/draw.py).
The enable checkbox of each point pair is in the "Point Pairs" list (a plain property, undoable).
"""

import bpy
from bpy.props import FloatVectorProperty

from .. import headless
from . import USER_ERRORS, poll_photo, report_error


def _has_points(photo):
    return len(photo.points) > 0


class LINEPOSE_OT_add_point_pair(bpy.types.Operator):
    """Add a point pair: the single mesh vertex selected in Edit Mode (world coordinates) and a position on the
    photo in pixels (in the line tool: Ctrl+click on the photo)"""

    bl_idname = "linepose.add_point_pair"
    bl_label = "Add Point Pair from Vertex"
    bl_options = {'REGISTER', 'UNDO'}

    position: FloatVectorProperty(name="Photo Position", size=2, subtype='XYZ',
                                  description="Position on the photo in pixels (top-left origin, y down)")

    @classmethod
    def poll(cls, context):
        if poll_photo(cls, context) is None:
            return False
        if context.mode != 'EDIT_MESH':
            cls.poll_message_set("Enter Edit Mode on a mesh and select one vertex")
            return False
        return True

    def invoke(self, context, event):
        photo = headless.active_photo(context)
        if not self.properties.is_property_set("position"):
            try:
                w, h = headless.image_size(photo)
            except USER_ERRORS as exc:
                return report_error(self, exc)
            self.position = (w / 2.0, h / 2.0)
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        photo = headless.active_photo(context)
        try:
            i = headless.add_point_pair_from_edit_mesh(context, photo, tuple(self.position))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        pt = photo.points[i]
        x, y, z = pt.p3d
        self.report({'INFO'}, f"Point pair P{i + 1}: ({pt.p2d[0]:.1f}, {pt.p2d[1]:.1f}) px ↔ "
                              f"({x:.3f}, {y:.3f}, {z:.3f}) m ({len(photo.points)} point pairs)")
        return {'FINISHED'}


class LINEPOSE_OT_remove_point_pair(bpy.types.Operator):
    """Remove the active point pair"""

    bl_idname = "linepose.remove_point_pair"
    bl_label = "Remove Point Pair"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        photo = poll_photo(cls, context, need_image=False, require=(
            _has_points, "No point pairs: Ctrl+click the photo in the line tool with one vertex selected"))
        if photo is None:
            return False
        if not 0 <= photo.active_point_index < len(photo.points):
            cls.poll_message_set("No active point pair: click one in the list")
            return False
        return True

    def execute(self, context):
        try:
            headless.remove_point_pair(headless.active_photo(context))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_add_point_pair, LINEPOSE_OT_remove_point_pair)
