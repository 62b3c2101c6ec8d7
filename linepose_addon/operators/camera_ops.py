# SPDX-License-Identifier: GPL-3.0-or-later
"""Create / update the photo's Blender camera; look through it."""

import bpy

from .. import editors, headless
from ..camera import apply_intrinsics, solved_intrinsics
from . import USER_ERRORS, poll_photo, report_error


class LINEPOSE_OT_create_camera(bpy.types.Operator):
    """Create or update the Blender camera of the active photo from its last solve (pose, lens, sensor,
    shift, render resolution, photo as background)"""

    bl_idname = "linepose.create_camera"
    bl_label = "Create / Update Camera"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(lambda p: p.solved,
                                                 "The photo is not solved yet: solve it first")) is not None

    def execute(self, context):
        photo = headless.active_photo(context)
        try:
            cam = headless.create_or_update_camera(context.scene, photo)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"Camera '{cam.name}' updated")
        return {'FINISHED'}


class LINEPOSE_OT_look_through(bpy.types.Operator):
    """Make the photo's camera the scene camera (with the photo's render size) and look through it in the
    window's 3D Viewports, framed"""

    bl_idname = "linepose.look_through"
    bl_label = "Look Through Camera"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(
            lambda p: p.camera is not None, "The photo has no camera yet: solve it and create the camera")) is not None

    def execute(self, context):
        scene = context.scene
        photo = headless.active_photo(context)
        cam = photo.camera
        if scene.objects.get(cam.name) is None:
            scene.collection.objects.link(cam)
        if photo.solved:
            try:
                apply_intrinsics(cam, scene, solved_intrinsics(photo))
            except USER_ERRORS as exc:
                return report_error(self, exc)
        scene.camera = cam
        n = editors.look_through(context, cam)
        if n:
            views = "the 3D Viewport" if n == 1 else f"{n} 3D Viewports"
            self.report({'INFO'}, f"Looking through '{cam.name}' in {views}")
        else:
            self.report({'WARNING'}, f"'{cam.name}' is the scene camera, but no 3D Viewport is open to look "
                                     "through it: open one and press Numpad 0")
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_create_camera, LINEPOSE_OT_look_through)
