# SPDX-License-Identifier: GPL-3.0-or-later
"""Import / export pairs as linepose-pairs/1 JSON (the solver CLI's format)."""

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .. import headless
from . import USER_ERRORS, has_enabled_pairs, poll_photo, report_error


class LINEPOSE_OT_import_pairs(bpy.types.Operator, ImportHelper):
    """Replace the active photo's lines and pairs by a linepose-pairs/1 JSON file (with no photo, or with
    New Photo, the file's image becomes a new photo)"""

    bl_idname = "linepose.import_pairs"
    bl_label = "Import Pairs"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})
    new_photo: BoolProperty(name="New Photo", default=False,
                            description="Add the file's image as a new photo instead of using the active one")

    @classmethod
    def poll(cls, context):
        if getattr(context, "scene", None) is None or not hasattr(context.scene, "linepose"):
            cls.poll_message_set("No scene")
            return False
        return True

    def execute(self, context):
        photo = None if self.new_photo else headless.active_photo(context)
        try:
            photo = headless.import_pairs(context.scene, photo, self.filepath)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"Imported {len(photo.pairs)} pairs into '{photo.name}'")
        return {'FINISHED'}


class LINEPOSE_OT_export_pairs(bpy.types.Operator, ExportHelper):
    """Write the active photo's enabled pairs, image path and intrinsics as linepose-pairs/1 JSON"""

    bl_idname = "linepose.export_pairs"
    bl_label = "Export Pairs"
    bl_options = {'REGISTER'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(
            has_enabled_pairs, "The photo has no enabled pairs to export")) is not None

    def execute(self, context):
        try:
            n = headless.export_pairs(headless.active_photo(context), self.filepath)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        except OSError as exc:
            return report_error(self, f"Cannot write {self.filepath}: {exc.strerror}")
        self.report({'INFO'}, f"Exported {n} pairs to {self.filepath}")
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_import_pairs, LINEPOSE_OT_export_pairs)
