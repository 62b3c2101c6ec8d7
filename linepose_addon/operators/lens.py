# SPDX-License-Identifier: GPL-3.0-or-later
"""The photo's lens distortion (issue 10): k1..k3 from a Movie Clip's tracking camera; the last estimate kept."""

import bpy
from bpy.props import BoolProperty, StringProperty

from .. import headless
from ..properties import LinePoseError
from . import USER_ERRORS, poll_photo, report_error


def _clip_names(_self, _context, text):
    return [c.name for c in bpy.data.movieclips if text.lower() in c.name.lower()]


class LINEPOSE_OT_lens_from_clip(bpy.types.Operator):
    """Copy k1, k2, k3 (Polynomial model) from a Movie Clip's tracking camera into the photo's lens; with
    Intrinsics too, also its focal length and principal point"""

    bl_idname = "linepose.lens_from_clip"
    bl_label = "From Movie Clip"
    bl_options = {'REGISTER', 'UNDO'}

    clip: StringProperty(name="Movie Clip", description="The clip whose tracking camera holds the lens",
                         search=_clip_names)
    intrinsics: BoolProperty(name="Intrinsics Too", default=False,
                             description="Copy the focal length (px) and the principal point as well")

    @classmethod
    def poll(cls, context):
        if poll_photo(cls, context) is None:
            return False
        if not bpy.data.movieclips:
            cls.poll_message_set("No Movie Clip: open the photo (or a clip of the same camera) in the Movie Clip "
                                 "Editor and calibrate its lens there")
            return False
        return True

    def invoke(self, context, _event):
        if not self.clip:
            clip = getattr(context, "edit_movieclip", None) or bpy.data.movieclips[0]
            self.clip = clip.name
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        photo = headless.active_photo(context)
        clip = bpy.data.movieclips.get(self.clip)
        try:
            if clip is None:
                raise LinePoseError(f"No Movie Clip named '{self.clip}'")
            k = headless.lens_from_clip(photo, clip, intrinsics=self.intrinsics)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"Lens from '{clip.name}': k1 {k[0]:.5f}, k2 {k[1]:.5f}, k3 {k[2]:.5f}")
        return {'FINISHED'}


class LINEPOSE_OT_apply_lens_estimate(bpy.types.Operator):
    """Keep the lens distortion the last solve estimated: it becomes the photo's k1, k2, k3, and Estimate
    Distortion goes back to None"""

    bl_idname = "linepose.apply_lens_estimate"
    bl_label = "Keep Estimate"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, need_image=False, require=(
            lambda p: p.solved and p.estimate_distortion != 'NONE',
            "Solve with Estimate Distortion first")) is not None

    def execute(self, context):
        photo = headless.active_photo(context)
        photo.k1, photo.k2, photo.k3 = photo.solved_k1, photo.solved_k2, photo.solved_k3
        photo.estimate_distortion = 'NONE'
        self.report({'INFO'}, f"Lens kept: k1 {photo.k1:.5f}, k2 {photo.k2:.5f}, k3 {photo.k3:.5f}")
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_lens_from_clip, LINEPOSE_OT_apply_lens_estimate)
