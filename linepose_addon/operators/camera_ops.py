# SPDX-License-Identifier: GPL-3.0-or-later
"""Create / update the photo's Blender camera; look through it."""

import bpy

from .. import headless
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
    """Make the photo's camera the scene camera (with the photo's render size) and look through it"""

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
        space = getattr(context, "space_data", None)
        if space is not None and space.type == 'VIEW_3D' and space.region_3d is not None:
            space.region_3d.view_perspective = 'CAMERA'
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_create_camera, LINEPOSE_OT_look_through)
