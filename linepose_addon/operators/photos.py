# SPDX-License-Identifier: GPL-3.0-or-later
"""Add / remove photos."""

import bpy
from bpy.props import BoolProperty, StringProperty

from .. import editors, headless
from . import USER_ERRORS, poll_photo, report_error


class LINEPOSE_OT_add_photo(bpy.types.Operator):
    """Add a photo from an image file; reads its EXIF focal length"""

    bl_idname = "linepose.add_photo"
    bl_label = "Add Photo"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(name="File Path", subtype='FILE_PATH', options={'SKIP_SAVE'})
    filter_image: BoolProperty(default=True, options={'HIDDEN', 'SKIP_SAVE'})
    filter_folder: BoolProperty(default=True, options={'HIDDEN', 'SKIP_SAVE'})

    @classmethod
    def poll(cls, context):
        if getattr(context, "scene", None) is None:
            cls.poll_message_set("No scene")
            return False
        return True

    def invoke(self, context, event):
        if self.filepath:
            return self.execute(context)
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        try:
            photo = headless.add_photo(context.scene, filepath=self.filepath)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self._report_added(photo)
        return {'FINISHED'}

    def _report_added(self, photo):
        """Show the new photo in the Image Editors (framed) and say what was added and where it shows."""
        w, h = photo.image.size
        extra = f", EXIF focal {photo.exif_focal_mm:g} mm" if photo.exif_focal_mm > 0 else ""
        shown = editors.show_photo(bpy.context, photo)
        where = "" if shown else "; open an Image Editor to draw lines on it"
        self.report({'INFO'}, f"Added photo '{photo.name}' ({w}x{h}{extra}){where}")


def _default_image_name(context):
    space = getattr(context, "space_data", None)
    img = getattr(space, "image", None) if space is not None and space.type == 'IMAGE_EDITOR' else None
    return img.name if img is not None else ""


class LINEPOSE_OT_add_photo_from_image(bpy.types.Operator):
    """Add an image already loaded in Blender as a photo (default: the one shown in the Image Editor)"""

    bl_idname = "linepose.add_photo_from_image"
    bl_label = "Add Loaded Image as Photo"
    bl_options = {'REGISTER', 'UNDO'}

    image: StringProperty(name="Image", description="Name of a loaded image", options={'SKIP_SAVE'})

    @classmethod
    def poll(cls, context):
        if getattr(context, "scene", None) is None:
            cls.poll_message_set("No scene")
            return False
        if not bpy.data.images:
            cls.poll_message_set("No image loaded: open an image first, or use Add Photo")
            return False
        return True

    def execute(self, context):
        name = self.image or _default_image_name(context)
        img = bpy.data.images.get(name) if name else None
        if img is None:
            return report_error(self, headless.LinePoseError(
                f"No loaded image named '{name}'" if name else "No image chosen: show one in the Image Editor"))
        try:
            photo = headless.add_photo(context.scene, image=img)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        LINEPOSE_OT_add_photo._report_added(self, photo)
        return {'FINISHED'}


class LINEPOSE_OT_remove_photo(bpy.types.Operator):
    """Remove the active photo with its lines and pairs (its camera object is kept)"""

    bl_idname = "linepose.remove_photo"
    bl_label = "Remove Photo"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, need_image=False) is not None

    def execute(self, context):
        try:
            headless.remove_photo(context.scene)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_add_photo, LINEPOSE_OT_add_photo_from_image, LINEPOSE_OT_remove_photo)
