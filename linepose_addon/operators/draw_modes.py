# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool's modes: one handler per mode, each taking the events while it is current.

- :class:`Idle` (no button held): hover highlights; a press starts one of the drags below; Ctrl+click adds a
  point pair; X / Delete, Ctrl+Z / Ctrl+Shift+Z (Edit Mode) and Esc / right-click act (see
  :mod:`linepose_addon.linetool.keys`);
- :class:`NewLine`: a press on empty photo or on a line's body — a click selects that line (or deselects all),
  a drag draws a new line (snapped on release);
- :class:`MoveEnd`: a drag from an endpoint moves it (snapped on release);
- :class:`MovePoint`: a drag from a point pair's photo marker moves it (no snapping, kept on the photo).

Esc / right-click during a drag puts everything back as before the press. With live solve on, every mouse move
that changes a paired line or an enabled point solves again. A handler is called as
``handle(tool, context, event, photo, size)`` by the operator (``tool``), which it asks for ``tool.mode = ...``
(the next mode), ``tool.changed(photo, message)`` (an undo step), ``tool.undo(context, photo, redo)``,
``tool.finish(context)`` and ``tool.report(...)``.
"""

import time
from dataclasses import dataclass

from .. import headless
from ..linetool import hit, keys, state
from ..linetool.photo import (
    delete_line,
    delete_selected,
    hit_test,
    hit_test_point,
    line_by_uid,
    line_index,
    line_is_paired,
    live_solve,
    move_point,
    new_line,
    point_by_uid,
    point_index,
    select_line,
    select_point,
    snap_line,
)
from ..overlay import timing
from ..overlay.common import image_to_region, region_to_image
from ..properties import LinePoseError

RUNNING = {'RUNNING_MODAL'}


@dataclass(frozen=True)
class Pointer:
    """The mouse over the Image Editor that shows the active photo: its area, its main (WINDOW) region, and the
    mouse in that region's pixels."""

    area: object
    region: object
    x: float
    y: float


# --- where the mouse is, what to redraw -------------------------------------------------------------------

def area_region_under_mouse(context, event):
    """(area, WINDOW region) of an Image Editor under the mouse, or (None, None) (also over its sidebar etc.)."""
    mx, my = event.mouse_x, event.mouse_y
    for area in context.window.screen.areas:
        if area.type != 'IMAGE_EDITOR':
            continue
        if not (area.x <= mx < area.x + area.width and area.y <= my < area.y + area.height):
            continue
        win = None
        for region in area.regions:
            inside = region.x <= mx < region.x + region.width and region.y <= my < region.y + region.height
            if region.type == 'WINDOW':
                win = region if inside else None
            elif inside and region.width > 1 and region.height > 1:
                return None, None   # over the sidebar, header, toolbar: not ours
        return (area, win) if win is not None else (None, None)
    return None, None


def find_region(context, pointer):
    """The region of the window's screen whose ``as_pointer()`` is ``pointer``, or None (closed meanwhile)."""
    for area in context.window.screen.areas:
        for region in area.regions:
            if region.as_pointer() == pointer:
                return region
    return None


def redraw_image_windows(context):
    """While dragging: only the Image Editors' main regions (the sidebar follows on release)."""
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == 'IMAGE_EDITOR':
                for region in area.regions:
                    if region.type == 'WINDOW':
                        region.tag_redraw()


def redraw(context):
    """Every Image Editor and 3D Viewport (overlays and panels)."""
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
                area.tag_redraw()


def _solve_if_live(scene, photo):
    """Live solve after an edit: its error (if any) becomes the tool's message."""
    if scene.linepose.live_solve:
        err = live_solve(scene, photo)
        if err:
            state.say(err)


# --- idle -------------------------------------------------------------------------------------------------

class Idle:
    """No button held. The events of :func:`linetool.keys.idle_action` over the photo; the rest passes through."""

    def handle(self, tool, context, event, photo, size):
        action = keys.idle_action(event, context.mode.startswith('EDIT'))
        area, region = area_region_under_mouse(context, event)
        if action == "leave":
            if event.type == 'ESC' or region is not None:
                tool.finish(context)
                return {'FINISHED'}
            return {'PASS_THROUGH'}
        if action is None or region is None or area.spaces.active.image != photo.image:
            return {'PASS_THROUGH'}          # not ours, or not over an Image Editor showing the active photo
        at = Pointer(area, region, event.mouse_x - region.x, event.mouse_y - region.y)
        return self._HANDLERS[action](self, tool, context, photo, size, at)

    def hover(self, tool, context, photo, size, at):
        pu = hit_test_point(photo, at.region, size, at.x, at.y)
        uid, end = (None, None) if pu is not None else hit_test(photo, at.region, size, at.x, at.y)
        if state.set_hover(uid, end, pu):
            at.area.tag_redraw()
        return {'PASS_THROUGH'}

    def undo(self, tool, context, photo, size, at):
        return tool.undo(context, photo, redo=False)

    def redo(self, tool, context, photo, size, at):
        return tool.undo(context, photo, redo=True)

    def add_point(self, tool, context, photo, size, at):
        """Ctrl+click: a point pair at the click with the single selected vertex; else say what to do."""
        p = region_to_image(at.region, size, at.x, at.y)
        try:
            i = headless.add_point_pair_from_edit_mesh(context, photo, p)
        except LinePoseError as exc:
            msg = f"Point pair not added: {exc}"
            state.say(msg)
            tool.report({'WARNING'}, msg)
            redraw(context)
            return RUNNING
        pt = photo.points[i]
        select_point(photo, pt.uid)
        msg = f"point pair P{i + 1} at ({pt.p2d[0]:.1f}, {pt.p2d[1]:.1f}) px ↔ {pt.source} vertex"
        state.say(msg)
        tool.report({'INFO'}, msg)
        if pt.enabled:
            _solve_if_live(context.scene, photo)
        tool.changed(photo, "LinePose: add point pair")
        redraw(context)
        return RUNNING

    def press(self, tool, context, photo, size, at, force_new=False):
        """The left button went down: grab a point marker or an endpoint (unless ``force_new``), else a
        click-or-new-line."""
        pu = None if force_new else hit_test_point(photo, at.region, size, at.x, at.y)
        if pu is not None:
            tool.mode = MovePoint(at, photo, pu)
        else:
            uid, end = hit_test(photo, at.region, size, at.x, at.y)
            if uid is not None and end in (1, 2) and not force_new:
                tool.mode = MoveEnd(at, photo, uid, end)
            else:
                tool.mode = NewLine(at, uid)
        at.area.tag_redraw()
        return RUNNING

    def press_new(self, tool, context, photo, size, at):
        return self.press(tool, context, photo, size, at, force_new=True)

    def delete(self, tool, context, photo, size, at):
        msg = delete_selected(photo)
        if not msg:
            tool.report({'INFO'}, "No line or point selected")
            return RUNNING
        tool.report({'INFO'}, msg)
        tool.changed(photo, "LinePose: delete")
        redraw(context)
        return RUNNING

    _HANDLERS = {"hover": hover, "undo": undo, "redo": redo, "add_point": add_point, "press": press,
                 "press_new": press_new, "delete": delete}


IDLE = Idle()


# --- drags ------------------------------------------------------------------------------------------------

class Drag:
    """A left-button drag that started at ``at`` on the photo. Subclasses say what a move, the release and a
    cancel do, and whether the dragged item still exists (``alive``: if not, the drag ends)."""

    def __init__(self, at):
        self.region_ptr = at.region.as_pointer()
        self.press = (at.x, at.y)

    def handle(self, tool, context, event, photo, size):
        region = find_region(context, self.region_ptr)
        if region is None:
            tool.mode = IDLE
            return RUNNING
        action = keys.drag_action(event)
        if action == "cancel":
            tool.mode = IDLE
            self.cancel(context.scene, photo)
            redraw(context)
            return RUNNING
        if not self.alive(photo):
            tool.mode = IDLE
            return RUNNING
        m = (event.mouse_x - region.x, event.mouse_y - region.y)
        if action == "move":
            t_event = time.perf_counter()
            if self.move(context.scene, photo, size, region, m):
                timing.mark_event(t_event)
                redraw_image_windows(context)
            return RUNNING
        if action == "release":
            tool.mode = IDLE
            self.release(tool, context.scene, photo, size, region)
            redraw(context)
            return RUNNING
        return {'PASS_THROUGH'} if action == "navigate" else RUNNING

    def alive(self, photo) -> bool:
        raise NotImplementedError

    def move(self, scene, photo, size, region, m) -> bool:
        """The mouse moved to region pixel ``m``: update the item; True if the photo changed (redraw)."""
        raise NotImplementedError

    def release(self, tool, scene, photo, size, region) -> None:
        raise NotImplementedError

    def cancel(self, scene, photo) -> None:
        """Esc / right-click: everything as before the press."""
        raise NotImplementedError


class _LineDrag(Drag):
    """What drawing a new line and moving an end share: ``uid`` is the 2D line being changed."""

    uid = None

    def alive(self, photo):
        return self.uid is None or line_index(photo, self.uid) >= 0

    def _set_end(self, scene, photo, line, end, q):
        if end == 1:
            line.p1 = q
        else:
            line.p2 = q
        if scene.linepose.live_solve and line_is_paired(photo, line.uid):
            state.say(live_solve(scene, photo))

    def _finish_line(self, tool, scene, photo, line, message):
        """On release: snap (if on; a refused snap or a bowing edge is also reported), solve (live, paired),
        one undo step."""
        state.say(snap_line(scene, photo, line, warn=lambda msg: tool.report({'WARNING'}, msg)))
        if line_is_paired(photo, line.uid):
            _solve_if_live(scene, photo)
        tool.changed(photo, message)

    @staticmethod
    def _solve_again(scene, photo, uid):
        """After a cancel: the pose of the restored line, not of the abandoned drag."""
        if scene.linepose.live_solve and uid is not None and line_is_paired(photo, uid):
            live_solve(scene, photo)


class NewLine(_LineDrag):
    """A press on empty photo or on a line's body (``clicked``: its uid, or None): a click selects that line (or
    deselects all); a drag of at least MIN_DRAG_PX draws a new line from the press point."""

    def __init__(self, at, clicked):
        super().__init__(at)
        self.clicked = clicked

    def move(self, scene, photo, size, region, m):
        if self.uid is None:
            if not hit.is_drag(self.press, m):
                return False
            self.uid = new_line(photo, region_to_image(region, size, *self.press)).uid
        self._set_end(scene, photo, line_by_uid(photo, self.uid), 2, region_to_image(region, size, *m))
        return True

    def release(self, tool, scene, photo, size, region):
        if self.uid is None:
            if self.clicked is None and _line_from_detection(tool, photo, size, region, self.press):
                return                        # a click on a detected edge: it becomes a 2D line
            select_line(photo, self.clicked)
            return
        line = line_by_uid(photo, self.uid)
        a = image_to_region(region, size, *line.p1)
        b = image_to_region(region, size, *line.p2)
        if hit.distance(a, b) < hit.MIN_DRAG_PX:
            delete_line(photo, line.uid)      # too short to be meant: a click that slipped
            return
        if _follow_detection(tool, photo, size, region, line):
            return                            # drawn along a detected edge: the line takes its position
        self._finish_line(tool, scene, photo, line, "LinePose: draw line")

    def cancel(self, scene, photo):
        if self.uid is not None:
            delete_line(photo, self.uid)
        self._solve_again(scene, photo, self.uid if self.uid is not None else self.clicked)


def _photo_px(region, size, px: float) -> float:
    """``px`` region pixels in photo pixels at the editor's zoom."""
    a = region_to_image(region, size, 0.0, 0.0)
    b = region_to_image(region, size, px, 0.0)
    return abs(b[0] - a[0])


def _line_from_detection(tool, photo, size, region, at) -> bool:
    """A click near a detected edge (Detect Lines) adds it as a new 2D line; False if none is near."""
    k = headless.detection_at(photo, region_to_image(region, size, *at), _photo_px(region, size, hit.LINE_HIT_PX))
    if k is None:
        return False
    p1, _p2 = headless.line_from_detection(photo, k)
    line = new_line(photo, p1)
    headless.line_from_detection(photo, k, line=line)    # its ends, and its samples on a distorted photo
    state.say(f"line {line.uid} from detected edge {k + 1}")
    tool.changed(photo, "LinePose: line from detected edge")
    return True


def _follow_detection(tool, photo, size, region, line) -> bool:
    """A line drawn along a detected edge is moved onto it (the drawn extent kept); False if none is near."""
    k = headless.detection_along(photo, tuple(line.p1), tuple(line.p2), _photo_px(region, size, 2 * hit.LINE_HIT_PX))
    if k is None:
        return False
    headless.line_from_detection(photo, k, tuple(line.p1), tuple(line.p2), line=line)
    state.say(f"line {line.uid} on detected edge {k + 1}")
    tool.changed(photo, "LinePose: draw line")
    return True


class MoveEnd(_LineDrag):
    """A drag from endpoint ``end`` (1 / 2) of line ``uid``: the end follows the mouse at once."""

    def __init__(self, at, photo, uid, end):
        super().__init__(at)
        self.uid, self.end = uid, end
        line = line_by_uid(photo, uid)
        self.orig = (tuple(line.p1), tuple(line.p2))
        select_line(photo, uid)

    def alive(self, photo):
        return line_index(photo, self.uid) >= 0

    def move(self, scene, photo, size, region, m):
        self._set_end(scene, photo, line_by_uid(photo, self.uid), self.end, region_to_image(region, size, *m))
        return True

    def release(self, tool, scene, photo, size, region):
        self._finish_line(tool, scene, photo, line_by_uid(photo, self.uid), "LinePose: move line end")

    def cancel(self, scene, photo):
        line = line_by_uid(photo, self.uid)
        if line is not None:
            line.p1, line.p2 = self.orig
        self._solve_again(scene, photo, self.uid)


class MovePoint(Drag):
    """A drag from the photo marker of point pair ``uid`` (moves once the drag reaches MIN_DRAG_PX)."""

    def __init__(self, at, photo, uid):
        super().__init__(at)
        self.uid = uid
        pt = point_by_uid(photo, uid)
        self.orig = (tuple(pt.p2d), pt.exact)
        self.moved = False
        select_point(photo, uid)

    def alive(self, photo):
        return point_index(photo, self.uid) >= 0

    def move(self, scene, photo, size, region, m):
        if not self.moved and not hit.is_drag(self.press, m):
            return False
        self.moved = True
        move_point(photo, self.uid, region_to_image(region, size, *m), size)
        if scene.linepose.live_solve and point_by_uid(photo, self.uid).enabled:
            state.say(live_solve(scene, photo))
        return True

    def release(self, tool, scene, photo, size, region):
        if not self.moved:
            return
        pt = point_by_uid(photo, self.uid)
        state.say(f"point pair P{point_index(photo, pt.uid) + 1} moved to ({pt.p2d[0]:.1f}, {pt.p2d[1]:.1f}) px")
        if pt.enabled:
            _solve_if_live(scene, photo)
        tool.changed(photo, "LinePose: move point")

    def cancel(self, scene, photo):
        pt = point_by_uid(photo, self.uid)
        if pt is not None and self.moved:
            pt.p2d, pt.exact = self.orig      # exactly as before the drag
        if scene.linepose.live_solve:
            live_solve(scene, photo)
