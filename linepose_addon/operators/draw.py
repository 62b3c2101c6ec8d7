# SPDX-License-Identifier: GPL-3.0-or-later
"""The line drawing tool of the Image Editor (``linepose.draw_lines``, a modal operator) and
``linepose.snap_line_2d``.

- left-drag on the photo draws a 2D line (snapped to the nearest edge on release when Scene.linepose.snap_edges);
- left-drag starting near an endpoint moves that endpoint (Shift: draw a new line anyway);
- left-click on a line selects it (makes it the active 2D line); a click on empty photo deselects;
- Ctrl+click on the photo with exactly one mesh vertex selected in Edit Mode adds a point pair there (no
  snapping; otherwise the status bar says what to do and nothing changes); dragging a point's marker moves it,
  a click on it selects it;
- X / Delete deletes the selected line (and the pairs that use it) or point pair; Ctrl+Z / Ctrl+Shift+Z undo /
  redo (Blender's undo in Object Mode; the tool's own history while a mesh is in Edit Mode, see
  :mod:`linepose_addon.linetool.history`);
- wheel, middle mouse, Ctrl/Shift + wheel, trackpad, the sidebar and other areas keep working (events pass through);
- Esc or right-click leaves the tool, and so does a click on its button (Drawing) in the sidebar.

While it runs, the status bar shows its keys as Blender's own modal tools do (icons and short words,
``linetool.keys.HINTS``) and keeps the report banner and the progress of jobs beside them: reports of the tool and
of anything clicked meanwhile (Solve, Bake) stay visible. The tool's last message is also drawn on the photo.

Endpoints are stored in photo pixels (top-left origin, y down, pixel centres at +0.5), independent of zoom and
pan: region pixels <-> Image Editor view space (UV 0..1, v up) through ``region.view2d``, then
``x = u * width``, ``y = (1 - v) * height`` (``overlay.common.region_to_image`` / ``image_to_region``).

Live solve: with Scene.linepose.live_solve on and enough enabled pairs (lines + points), the photo is solved
again on every mouse move while an endpoint of a paired line or an enabled point is dragged (from the last pose,
so it is fast) and the overlay follows.

The operator keeps the current mode and the history and passes each event to the mode's handler
(:mod:`.draw_modes`); what the tool does to a photo (hit tests, edits, live solve, snapshots) and its state
(``STATE``) are in :mod:`linepose_addon.linetool`.
"""

import bpy

from .. import editors
from ..linetool import keys, state
from ..linetool.history import History
from ..linetool.photo import apply_snap, restore, snap_result, snapshot
from ..linetool.state import STATE
from ..properties import active_photo
from . import draw_modes, poll_photo
from .draw_modes import redraw

__all__ = ("CLASSES", "STATE", "LINEPOSE_OT_draw_lines", "LINEPOSE_OT_snap_line_2d", "draw_status_bar")


def _photo_and_size(context):
    """(active photo, (width, height)) if its image has pixels, else (None, None)."""
    photo = active_photo(context)
    if photo is None or photo.image is None:
        return None, None
    w, h = photo.image.size[:]
    if w <= 0 or h <= 0:
        return None, None
    return photo, (w, h)


def draw_status_bar(header, _context):
    """The status bar while the tool runs: its keys (``keys.HINTS``), then what Blender's status bar always
    shows (the report banner, the progress of jobs, the scene statistics) — as bl_ui's STATUSBAR_HT_header."""
    layout = header.layout
    row = layout.row(align=True)
    for what, icons in keys.HINTS:
        for icon in icons[:-1]:
            row.label(text="", icon=icon)
        row.label(text=what, icon=icons[-1])
        row.separator(factor=1.5)
    layout.separator_spacer()
    layout.template_reports_banner()
    layout.template_running_jobs()
    layout.separator_spacer()
    layout.template_status_info()


def show_hints(workspace) -> None:
    """The tool's keys in the status bar (``WorkSpace.status_text_set`` with a draw function, Blender 4.2+)."""
    workspace.status_text_set(draw_status_bar)


def hide_hints(workspace) -> None:
    """Blender's own status bar back."""
    workspace.status_text_set(None)


_wake = []   # the timer that makes the running tool see a stop request at once


class LINEPOSE_OT_draw_lines(bpy.types.Operator):
    """Draw and edit 2D lines on the photo in the Image Editor (click again, Esc or right-click to stop)"""

    bl_idname = "linepose.draw_lines"
    bl_label = "Draw Lines"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        if STATE["running"]:
            return True              # the button stops the tool (it shows as pressed while the tool runs)
        if context.area is None or context.area.type != 'IMAGE_EDITOR':
            cls.poll_message_set("Use it in an Image Editor")
            return False
        photo = poll_photo(cls, context)
        if photo is None:
            return False
        if photo.image.size[0] <= 0:
            cls.poll_message_set("The active photo's image cannot be read (missing on disk?)")
            return False
        return True

    def invoke(self, context, event):
        if STATE["running"]:
            return self._request_stop(context)
        photo = active_photo(context)
        if context.space_data.image != photo.image:
            editors.show_photo(context, photo)
        self.mode = draw_modes.IDLE
        self._history = History(snapshot(photo))
        state.start()
        show_hints(context.workspace)
        context.window_manager.modal_handler_add(self)
        redraw(context)
        return {'RUNNING_MODAL'}

    @staticmethod
    def _request_stop(context):
        """The button was clicked while the tool runs: ask it to stop (a timer event reaches it at once)."""
        state.request_stop()
        if not _wake and context.window is not None:
            _wake.append(context.window_manager.event_timer_add(0.02, window=context.window))
        return {'CANCELLED'}

    def modal(self, context, event):
        photo, size = _photo_and_size(context)
        if photo is None or STATE["stop"]:
            self.finish(context)
            return {'FINISHED'} if photo is not None else {'CANCELLED'}
        if event.type == 'TIMER':
            return {'PASS_THROUGH'}
        return self.mode.handle(self, context, event, photo, size)

    def cancel(self, context):
        self.finish(context)

    # -- what the mode handlers ask of the tool
    def changed(self, photo, message):
        """After an edit: Blender's undo step, and the tool's own history (used in Edit Mode)."""
        bpy.ops.ed.undo_push(message=message)
        self._history.push(snapshot(photo))

    def undo(self, context, photo, redo):
        """Ctrl+Z / Ctrl+Shift+Z in Edit Mode: step through the tool's own history of this photo."""
        snap = self._history.step(snapshot(photo), redo)
        if snap is None:
            self.report({'INFO'}, "Nothing to redo in the line tool" if redo else "Nothing to undo in the line tool")
            return {'RUNNING_MODAL'}
        restore(photo, snap)
        msg = ("Redo" if redo else "Undo") + " (line tool, Edit Mode)"
        state.say(msg)
        self.report({'INFO'}, msg)
        redraw(context)
        return {'RUNNING_MODAL'}

    def finish(self, context):
        """The tool ends (Esc, right-click, its button, no photo left, or Blender cancels it)."""
        state.stop()
        while _wake:
            context.window_manager.event_timer_remove(_wake.pop())
        hide_hints(context.workspace)
        redraw(context)


class LINEPOSE_OT_snap_line_2d(bpy.types.Operator):
    """Snap the active 2D line to the nearest straight edge of the photo"""

    bl_idname = "linepose.snap_line_2d"
    bl_label = "Snap Line to Edge"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        photo = active_photo(context)
        if photo is None or not photo.lines_2d:
            cls.poll_message_set("Draw a 2D line first")
            return False
        if photo.image is None:
            cls.poll_message_set("The active photo has no image")
            return False
        return True

    def execute(self, context):
        photo = active_photo(context)
        i = photo.active_line_2d_index
        if not 0 <= i < len(photo.lines_2d):
            self.report({'ERROR'}, "No active 2D line")
            return {'CANCELLED'}
        line = photo.lines_2d[i]
        res = snap_result(photo, line)
        if not res.snapped:
            self.report({'WARNING'}, f"Line kept as drawn: {res.reason}")
            return {'CANCELLED'}
        apply_snap(line, res)
        self.report({'INFO'}, f"Snapped: moved {max(res.shift_px):.2f} px ({res.reason})")
        redraw(context)
        return {'FINISHED'}


CLASSES = (LINEPOSE_OT_draw_lines, LINEPOSE_OT_snap_line_2d)


def unregister():
    if STATE["running"]:          # Blender's status bar back even if the tool could not finish itself
        try:
            hide_hints(bpy.context.workspace)
        except AttributeError:
            pass
    state.stop()
