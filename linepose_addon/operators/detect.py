# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines, Suggest Pairs and the review of suggestions (accept all / one, reject one), and Auto Pairs.

Every operator is one undo step; bad input is a report in the status bar and changes nothing (the headless
functions check first).
"""

import bpy
from bpy.props import BoolProperty, FloatVectorProperty, IntProperty

from .. import headless
from ..core.detection import detect_lines_steps, options_from_settings, store_detections
from ..core.suggestion import model_objects
from ..jobs import resumed
from ..properties import LinePoseError, new_uid
from . import USER_ERRORS, poll_photo, progress, report_error


def _redraw(context) -> None:
    """The photo overlay shows detections and suggestions: redraw the Image Editors (a sidebar button redraws
    only its own region)."""
    screen = getattr(context, "screen", None)
    for area in (screen.areas if screen is not None else ()):
        if area.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
            area.tag_redraw()


def _has_camera(photo) -> bool:
    return bool(photo.solved and any(p.enabled for p in photo.pairs)) or photo.camera is not None


_NO_CAMERA = "No camera: solve the photo from a few pairs, or give it a camera placed by hand"


def _view_region(context, photo):
    """(x0, y0, x1, y1) photo pixels the Image Editor showing the photo has in view, or None."""
    from ..overlay.common import region_to_image

    areas = [context.area] if context.area is not None else []
    areas += list(getattr(context.screen, "areas", ()))
    for area in areas:
        if area.type == 'IMAGE_EDITOR' and area.spaces.active.image == photo.image:
            reg = next(r for r in area.regions if r.type == 'WINDOW')
            size = photo.image.size[:]
            a = region_to_image(reg, size, 0, 0)
            b = region_to_image(reg, size, reg.width, reg.height)
            return min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])
    return None


class LINEPOSE_OT_detect_lines(bpy.types.Operator):
    """Find the straight edges of the active photo (or of a region of it); they show as a dim overlay"""

    bl_idname = "linepose.detect_lines"
    bl_label = "Detect Lines"
    bl_options = {'REGISTER', 'UNDO'}

    region: FloatVectorProperty(name="Region", size=4, default=(0.0, 0.0, 0.0, 0.0),
                                description="x0, y0, x1, y1 in photo pixels (all zero: the whole photo)")
    in_view: BoolProperty(name="In View", default=False,
                          description="Only the part of the photo the Image Editor shows (zoom in on a region first)")

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context) is not None

    def invoke(self, context, _event):
        """From the UI: the detection runs as a job (band after band, with progress; Esc cancels and leaves the
        photo's detections as they were)."""
        if context.window is None:
            return self.execute(context)
        if progress.running():
            self.report({'WARNING'}, progress.BUSY)
            return {'CANCELLED'}
        photo = headless.active_photo(context)
        try:
            steps = detect_lines_steps(photo, region=self._region(context, photo), store=False,
                                       options=options_from_settings(context.scene.linepose.detect))
            first = next(steps)                  # the checks run here: bad input is reported, nothing started
        except USER_ERRORS as exc:
            return report_error(self, exc)
        name, done = photo.name, LINEPOSE_OT_detect_lines._store  # (the operator is gone when the job ends)
        progress.start("Detect Lines", resumed(first, steps), lambda D: done(name, D))
        return {'FINISHED'}

    @staticmethod
    def _store(name, D):
        """The job's end: the detections go to the photo (looked up again by name: the photo list may have
        changed meanwhile)."""
        photo = bpy.context.scene.linepose.photos.get(name)
        if photo is None:
            return {'WARNING'}, f"Detect Lines: the photo '{name}' is gone, its detections were dropped"
        store_detections(photo, D)
        return LINEPOSE_OT_detect_lines._done(bpy.context, D)

    def execute(self, context):
        photo = headless.active_photo(context)
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            D = headless.detect_lines(photo, region=self._region(context, photo),
                                      options=options_from_settings(context.scene.linepose.detect),
                                      progress=lambda f, _m: wm.progress_update(int(100 * f)))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        finally:
            wm.progress_end()
        self.report(*self._done(context, D))
        return {'FINISHED'}

    def _region(self, context, photo):
        if self.in_view:
            return _view_region(context, photo)
        return tuple(self.region) if any(self.region) else None

    @staticmethod
    def _done(context, D):
        _redraw(context)
        return {'INFO'}, f"Detected {len(D)} straight edges in {D.seconds:.2f} s"


class LINEPOSE_OT_clear_detections(bpy.types.Operator):
    """Remove the active photo's detected edges and suggestions"""

    bl_idname = "linepose.clear_detections"
    bl_label = "Clear Detections"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, need_image=False, require=(
            lambda p: len(p.detections) or len(p.suggestions), "Nothing detected")) is not None

    def execute(self, context):
        photo = headless.active_photo(context)
        photo.detections.clear()
        photo.suggestions.clear()
        _redraw(context)
        return {'FINISHED'}


class LINEPOSE_OT_suggest_pairs(bpy.types.Operator):
    """Project the model edges the photo's camera sees and suggest the detected edges that match them"""

    bl_idname = "linepose.suggest_pairs"
    bl_label = "Suggest Pairs"
    bl_options = {'REGISTER', 'UNDO'}

    from_camera: BoolProperty(name="From Camera", default=False,
                              description="Start from the photo's camera object (placed by hand), not the last "
                                          "solve")

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(_has_camera, _NO_CAMERA)) is not None

    def execute(self, context):
        photo = headless.active_photo(context)
        try:
            idx = headless.suggest_pairs(context.scene, photo, from_camera=self.from_camera)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, f"{len(idx)} suggested pairs: accept them all, or one by one")
        _redraw(context)
        return {'FINISHED'}


class _OnSuggestion:
    """What Accept and Reject share: an ``index`` (−1: see the subclass), a poll that needs suggestions, and
    ``act(photo) -> report text`` run with the user's mistakes reported."""

    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, need_image=False, require=(
            lambda p: len(p.suggestions) > 0, "No suggestions: Suggest Pairs first")) is not None

    def execute(self, context):
        try:
            msg = self.act(headless.active_photo(context))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        if msg:
            self.report({'INFO'}, msg)
        _redraw(context)
        return {'FINISHED'}


class LINEPOSE_OT_accept_suggestions(_OnSuggestion, bpy.types.Operator):
    """Turn suggestions into pairs (index −1: all of them)"""

    bl_idname = "linepose.accept_suggestions"
    bl_label = "Accept"

    index: IntProperty(name="Index", default=-1, description="The suggestion to accept (−1: all)")

    def act(self, photo):
        made = headless.accept_suggestions(photo, None if self.index < 0 else [self.index])
        return f"{len(made)} pairs added"


class LINEPOSE_OT_reject_suggestion(_OnSuggestion, bpy.types.Operator):
    """Drop a suggestion; it is not suggested again"""

    bl_idname = "linepose.reject_suggestion"
    bl_label = "Reject"

    index: IntProperty(name="Index", default=-1, description="The suggestion to reject (−1: the active one)")

    def act(self, photo):
        headless.reject_suggestion(photo, photo.active_suggestion_index if self.index < 0 else self.index)
        return ""


class LINEPOSE_OT_auto_pairs(bpy.types.Operator):
    """Suggest, accept and solve in rounds until nothing new is found (robust solves drop wrong matches)"""

    bl_idname = "linepose.auto_pairs"
    bl_label = "Auto Pairs"
    bl_options = {'REGISTER', 'UNDO'}

    rounds: IntProperty(name="Rounds", default=3, min=1, max=10)
    from_camera: BoolProperty(name="From Camera", default=False,
                              description="Start from the photo's camera object (placed by hand)")
    update_camera: BoolProperty(name="Update Camera", default=True)

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, require=(_has_camera, _NO_CAMERA)) is not None

    def execute(self, context):
        scene = context.scene
        photo = headless.active_photo(context)
        try:
            model_objects(scene, photo)
            out = headless.auto_pairs(scene, photo, rounds=self.rounds, from_camera=self.from_camera)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        if self.update_camera:
            headless.create_or_update_camera(scene, photo)
        r = out.result
        self.report({'INFO'}, f"{out.added} pairs added in {out.rounds} rounds; solved: RMS {r.rms_px:.3f} px, "
                              f"{photo.n_inliers} inliers")
        _redraw(context)
        return {'FINISHED'}


class LINEPOSE_OT_detection_to_line(bpy.types.Operator):
    """Turn a detected edge into a 2D line"""

    bl_idname = "linepose.detection_to_line"
    bl_label = "Detection to Line"
    bl_options = {'REGISTER', 'UNDO'}

    index: IntProperty(name="Index", default=0)

    @classmethod
    def poll(cls, context):
        return poll_photo(cls, context, need_image=False, require=(
            lambda p: len(p.detections) > 0, "No detected edges: Detect Lines first")) is not None

    def execute(self, context):
        photo = headless.active_photo(context)
        try:
            headless.line_from_detection(photo, self.index)
        except LinePoseError as exc:
            return report_error(self, exc)
        line = photo.lines_2d.add()
        line.uid = new_uid(photo.lines_2d)
        headless.line_from_detection(photo, self.index, line=line)
        photo.active_line_2d_index = len(photo.lines_2d) - 1
        _redraw(context)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_detect_lines, LINEPOSE_OT_clear_detections, LINEPOSE_OT_suggest_pairs,
           LINEPOSE_OT_accept_suggestions, LINEPOSE_OT_reject_suggestion, LINEPOSE_OT_auto_pairs,
           LINEPOSE_OT_detection_to_line)
