# SPDX-License-Identifier: GPL-3.0-or-later
"""Solve the active photo's camera with the bundled solver."""

import bpy
from bpy.props import BoolProperty

from .. import headless
from ..linetool.photo import bow_advice, bowed_lines
from ..properties import photo_distortion
from . import USER_ERRORS, has_enabled_pairs, poll_photo, report_error


class LINEPOSE_OT_solve(bpy.types.Operator):
    """Compute the camera pose (and focal length if enabled) of the active photo from its enabled pairs"""

    bl_idname = "linepose.solve"
    bl_label = "Solve Camera"
    bl_options = {'REGISTER', 'UNDO'}

    update_camera: BoolProperty(name="Update Camera", default=True,
                                description="Create or update the photo's Blender camera from the solution")

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(
            has_enabled_pairs, "No enabled pairs: pair 2D lines with 3D lines first")) is not None

    def execute(self, context):
        scene = context.scene
        photo = headless.active_photo(context)
        try:
            res = headless.solve_photo(scene, photo)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        if self.update_camera:
            headless.create_or_update_camera(scene, photo)
        n = len(res.inliers) + len(res.point_inliers)   # photo.n_inliers counts lines + points
        focal = f", f {res.intrinsics.fx:.1f} px" if photo.estimate_focal else ""
        lens = headless.lens_summary(photo)
        msg = f"Solved: RMS {res.rms_px:.3f} px, {photo.n_inliers}/{n} inliers{focal}" + (f", {lens}" if lens else "")
        # a small RMS does not tell a curved lens: the lines' own edges do (issue 14); once the lens has
        # coefficients, what is checked is the bow left in the undistorted lines (issue 10)
        undistorted = any(photo_distortion(photo))
        advice = bow_advice(bowed_lines(photo), photo.estimate_distortion != ('K1K2' if undistorted else 'K1'),
                            undistorted)
        self.report({'WARNING'} if advice else {'INFO'}, f"{msg}; {advice}" if advice else msg)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_solve,)
