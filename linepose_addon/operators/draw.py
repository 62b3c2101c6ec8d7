# SPDX-License-Identifier: GPL-3.0-or-later
"""The line drawing tool of the Image Editor (a modal operator).

- left-drag on the photo draws a 2D line (snapped to the nearest edge on release when Scene.linepose.snap_edges);
- left-drag starting near an endpoint moves that endpoint (Shift: draw a new line anyway);
- left-click on a line selects it (makes it the active 2D line); a click on empty photo deselects;
- Ctrl+click on the photo with exactly one mesh vertex selected in Edit Mode adds a point pair there (no
  snapping; otherwise the status bar says what to do and nothing changes); dragging a point's marker moves it,
  a click on it selects it;
- X / Delete deletes the selected line (and the pairs that use it) or point pair; Ctrl+Z / Ctrl+Shift+Z undo /
  redo (Blender's undo in Object Mode; the tool's own history while a mesh is in Edit Mode, see ``snapshot``);
- wheel, middle mouse, Ctrl/Shift + wheel, trackpad, the sidebar and other areas keep working (events pass through);
- Esc or right-click leaves the tool.

Endpoints are stored in photo pixels (top-left origin, y down, pixel centres at +0.5), independent of zoom and
pan: region pixels <-> Image Editor view space (UV 0..1, v up) through ``region.view2d``, then
``x = u * width``, ``y = (1 - v) * height``.

Live solve: with Scene.linepose.live_solve on and enough enabled pairs (lines + points), the photo is solved
again on every mouse move while an endpoint of a paired line or an enabled point is dragged (from the last pose,
so it is fast) and the overlay follows.
"""

import time

import bpy

from .. import snapping
from ..overlay import timing
from ..overlay.common import image_to_region, region_to_image
from ..properties import active_photo, new_uid
from . import poll_photo

ENDPOINT_HIT_PX = 10.0   # grab radius of an endpoint, region pixels
LINE_HIT_PX = 6.0        # click distance selecting a line, region pixels
MIN_DRAG_PX = 5.0        # shorter drags are clicks
LIVE_MIN_PAIRS = 4

# what the overlay needs to know about the running tool (one tool at a time)
STATE = {"running": False, "hover_uid": None, "hover_end": None, "hover_point": None, "last_snap": ""}


# --- coordinates ------------------------------------------------------------------------------------------------

# -- the tool's own undo history, for Edit Mode -------------------------------------------------------------
# While a mesh is in Edit Mode, Blender's Ctrl+Z restores only the mesh, never scene properties, so line and point
# edits made then could not be undone. The tool therefore keeps the states after each of its own edits and,
# in Edit Mode with the mouse over the photo, Ctrl+Z / Ctrl+Shift+Z step through them (in Object Mode Blender's
# global undo is used as usual).

_SNAP_COLLECTIONS = ("lines_2d", "pairs", "points")
_SNAP_INDICES = ("active_line_2d_index", "active_pair_index", "active_point_index")


def _item_state(item):
    out = []
    for prop in item.bl_rna.properties:
        key = prop.identifier
        if key in ("rna_type",) or prop.is_readonly:
            continue
        value = getattr(item, key)
        out.append((key, tuple(value) if getattr(prop, "is_array", False) else value))
    return tuple(out)


def snapshot(photo):
    """The photo's 2D lines, pairs and point pairs (every property) and active indices, as plain values."""
    return (tuple(tuple(_item_state(it) for it in getattr(photo, c)) for c in _SNAP_COLLECTIONS),
            tuple(getattr(photo, k) for k in _SNAP_INDICES))


def restore(photo, snap):
    """Put the photo's 2D lines, pairs and point pairs back to a :func:`snapshot`."""
    items, indices = snap
    for name, states in zip(_SNAP_COLLECTIONS, items):
        coll = getattr(photo, name)
        coll.clear()
        for state in states:
            it = coll.add()
            for key, value in state:
                setattr(it, key, value)
    for key, value in zip(_SNAP_INDICES, indices):
        setattr(photo, key, value)


def _dist_point_segment(p, a, b):
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    ll = dx * dx + dy * dy
    t = 0.0 if ll <= 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / ll))
    qx, qy = ax + t * dx, ay + t * dy
    return ((px - qx) ** 2 + (py - qy) ** 2) ** 0.5


def hit_test(photo, region, size, mx, my):
    """(uid, end) under the region point: end is 1 / 2 for an endpoint, 0 for the line body; (None, None)."""
    best = (None, None, ENDPOINT_HIT_PX)
    body = (None, LINE_HIT_PX)
    for line in photo.lines_2d:
        a = image_to_region(region, size, *line.p1)
        b = image_to_region(region, size, *line.p2)
        for end, q in ((1, a), (2, b)):
            d = ((q[0] - mx) ** 2 + (q[1] - my) ** 2) ** 0.5
            if d <= best[2]:
                best = (line.uid, end, d)
        d = _dist_point_segment((mx, my), a, b)
        if d <= body[1]:
            body = (line.uid, d)
    if best[0] is not None:
        return best[0], best[1]
    if body[0] is not None:
        return body[0], 0
    return None, None


def hit_test_point(photo, region, size, mx, my):
    """uid of the point pair whose photo marker is under the region point (within ENDPOINT_HIT_PX), or None."""
    best, best_d = None, ENDPOINT_HIT_PX
    for pt in photo.points:
        q = image_to_region(region, size, *pt.p2d)
        d = ((q[0] - mx) ** 2 + (q[1] - my) ** 2) ** 0.5
        if d <= best_d:
            best, best_d = pt.uid, d
    return best


def _uid_index(items, uid):
    for i, item in enumerate(items):
        if item.uid == uid:
            return i
    return -1


def point_index(photo, uid):
    return _uid_index(photo.points, uid)


def line_index(photo, uid):
    return _uid_index(photo.lines_2d, uid)


def _select_only(photo, kind, uid):
    """Select only the item ``uid`` of ``photo.<kind>`` ("lines_2d" / "points") and make it the active one;
    everything in the other collection is deselected (uid None: deselect all)."""
    items, active, other = (photo.lines_2d, "active_line_2d_index", photo.points) if kind == "lines_2d" else \
        (photo.points, "active_point_index", photo.lines_2d)
    for i, item in enumerate(items):
        item.select = item.uid == uid
        if item.uid == uid:
            setattr(photo, active, i)
    for item in other:
        item.select = False


def select_point(photo, uid):
    """Make the point pair ``uid`` the only selected item (lines deselected) and the active point pair."""
    _select_only(photo, "points", uid)


def select_line(photo, uid):
    """Make the line with ``uid`` the only selected and the active one (uid None: deselect all, points too)."""
    _select_only(photo, "lines_2d", uid)


def delete_line(photo, uid):
    """Remove a 2D line and the pairs using it (headless.remove_line_2d). Returns the number of pairs removed."""
    from .. import headless

    if line_index(photo, uid) < 0:
        return 0
    n = sum(1 for p in photo.pairs if p.line_2d_uid == uid)
    headless.remove_line_2d(photo, uid)
    return n


def snap_line(scene, photo, line):
    """Snap a line of ``photo`` to the nearest image edge if Scene.linepose.snap_edges. Returns the reason text."""
    if not scene.linepose.snap_edges or photo.image is None:
        return ""
    try:
        res = snapping.snap_on_image(photo.image, tuple(line.p1), tuple(line.p2))
    except ValueError as exc:
        return str(exc)
    if res.snapped:
        line.p1 = tuple(res.p1)
        line.p2 = tuple(res.p2)
        return f"line {line.uid} {res.reason}, moved {max(res.shift_px):.1f} px"
    return f"line {line.uid} kept as drawn: {res.reason}"


# --- live solve -------------------------------------------------------------------------------------------------

def enabled_pair_count(photo):
    """Enabled line pairs + enabled point pairs (the solver counts both toward its minimum)."""
    return sum(1 for p in photo.pairs if p.enabled) + sum(1 for p in photo.points if p.enabled)


def live_solve(scene, photo):
    """Solve the photo again (live mode). Returns an error text or "" (errors never raise: the user is dragging)."""
    from ...solver import SolverError
    from .. import headless

    if enabled_pair_count(photo) < LIVE_MIN_PAIRS:
        return f"live solve needs {LIVE_MIN_PAIRS} enabled pairs"
    try:
        headless.solve_photo(scene, photo, use_last_pose=True)
    except (SolverError, headless.LinePoseError, ValueError) as exc:
        return str(exc)
    return ""


def line_is_paired(photo, uid):
    return any(p.line_2d_uid == uid and p.enabled for p in photo.pairs)


# --- the operator -----------------------------------------------------------------------------------------------

def _area_region_under_mouse(context, event):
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


STATUS = ("LinePose: drag to draw a line · drag an end or point to move it (Shift: new line) · click to select · "
          "Ctrl+click: point pair with the selected vertex · X delete · Ctrl+Z undo · wheel/MMB zoom & pan · "
          "Esc / right-click to leave")


class LINEPOSE_OT_draw_lines(bpy.types.Operator):
    """Draw and edit 2D lines on the photo in the Image Editor"""

    bl_idname = "linepose.draw_lines"
    bl_label = "Draw Lines"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        if context.area is None or context.area.type != 'IMAGE_EDITOR':
            cls.poll_message_set("Use it in an Image Editor")
            return False
        photo = poll_photo(cls, context)
        if photo is None:
            return False
        if photo.image.size[0] <= 0:
            cls.poll_message_set("The active photo's image cannot be read (missing on disk?)")
            return False
        if STATE["running"]:
            cls.poll_message_set("The line tool is already running")
            return False
        return True

    def invoke(self, context, event):
        photo = active_photo(context)
        space = context.space_data
        if space.image != photo.image:
            space.image = photo.image
        self._mode = None          # None | 'NEW' | 'MOVE'
        self._uid = None
        self._end = 0
        self._press = (0.0, 0.0)
        self._orig = None
        self._region_ptr = 0
        STATE.update(running=True, hover_uid=None, hover_end=None, hover_point=None, last_snap="")
        self._hist, self._hist_i = [snapshot(photo)], 0
        context.workspace.status_text_set(STATUS)
        context.window_manager.modal_handler_add(self)
        _redraw(context)
        return {'RUNNING_MODAL'}

    # -- helpers
    def _changed(self, photo, message):
        """After an edit: Blender's undo step, and the tool's own history (used in Edit Mode)."""
        bpy.ops.ed.undo_push(message=message)
        del self._hist[self._hist_i + 1:]
        self._hist.append(snapshot(photo))
        self._hist_i = len(self._hist) - 1

    def _edit_mode_undo(self, context, photo, redo):
        """Ctrl+Z / Ctrl+Shift+Z in Edit Mode: step through the tool's own history of this photo."""
        if snapshot(photo) != self._hist[self._hist_i]:
            # changed from elsewhere (panel, another operator): the history starts again from here
            self._hist, self._hist_i = [snapshot(photo)], 0
        target = self._hist_i + (1 if redo else -1)
        if not 0 <= target < len(self._hist):
            msg = "Nothing to redo in the line tool" if redo else "Nothing to undo in the line tool"
            self.report({'INFO'}, msg)
            return {'RUNNING_MODAL'}
        self._hist_i = target
        restore(photo, self._hist[target])
        msg = ("Redo" if redo else "Undo") + " (line tool, Edit Mode)"
        STATE["last_snap"] = msg
        self.report({'INFO'}, msg)
        _redraw(context)
        return {'RUNNING_MODAL'}

    def _finish(self, context):
        STATE.update(running=False, hover_uid=None, hover_end=None, hover_point=None)
        context.workspace.status_text_set(None)
        _redraw(context)

    def _photo_and_size(self, context):
        photo = active_photo(context)
        if photo is None or photo.image is None:
            return None, None
        w, h = photo.image.size[:]
        if w <= 0 or h <= 0:
            return None, None
        return photo, (w, h)

    def _find_region(self, context):
        for area in context.window.screen.areas:
            for region in area.regions:
                if region.as_pointer() == self._region_ptr:
                    return region
        return None

    def _line(self, photo):
        i = line_index(photo, self._uid)
        return photo.lines_2d[i] if i >= 0 else None

    def _point(self, photo):
        i = point_index(photo, self._uid)
        return photo.points[i] if i >= 0 else None

    def _add_point(self, context, photo, region, size, mx, my):
        """Ctrl+click: a point pair at the click with the single selected vertex; else say what to do."""
        from .. import headless

        p = region_to_image(region, size, mx, my)
        try:
            i = headless.add_point_pair_from_edit_mesh(context, photo, p)
        except headless.LinePoseError as exc:
            msg = f"Point pair not added: {exc}"
            STATE["last_snap"] = msg
            self.report({'WARNING'}, msg)
            context.workspace.status_text_set(msg + "   ·   " + STATUS)
            _redraw(context)
            return {'RUNNING_MODAL'}
        pt = photo.points[i]
        select_point(photo, pt.uid)
        msg = f"point pair P{i + 1} at ({pt.p2d[0]:.1f}, {pt.p2d[1]:.1f}) px ↔ {pt.source} vertex"
        STATE["last_snap"] = msg
        self.report({'INFO'}, msg)
        context.workspace.status_text_set(STATUS)
        if context.scene.linepose.live_solve and pt.enabled:
            err = live_solve(context.scene, photo)
            if err:
                STATE["last_snap"] = err
        self._changed(photo, "LinePose: add point pair")
        _redraw(context)
        return {'RUNNING_MODAL'}

    # -- events
    def modal(self, context, event):
        photo, size = self._photo_and_size(context)
        if photo is None:
            self._finish(context)
            return {'CANCELLED'}

        if self._mode is not None:
            return self._modal_drag(context, event, photo, size)

        if event.type in {'ESC', 'RIGHTMOUSE'} and event.value == 'PRESS':
            area, region = _area_region_under_mouse(context, event)
            if event.type == 'ESC' or region is not None:
                self._finish(context)
                return {'FINISHED'}
            return {'PASS_THROUGH'}

        area, region = _area_region_under_mouse(context, event)
        if region is None or area.spaces.active.image != photo.image:
            return {'PASS_THROUGH'}          # not over an Image Editor showing the active photo
        mx, my = event.mouse_x - region.x, event.mouse_y - region.y

        if event.type == 'MOUSEMOVE':
            pu = hit_test_point(photo, region, size, mx, my)
            uid, end = (None, None) if pu is not None else hit_test(photo, region, size, mx, my)
            if (uid, end, pu) != (STATE["hover_uid"], STATE["hover_end"], STATE["hover_point"]):
                STATE.update(hover_uid=uid, hover_end=end, hover_point=pu)
                area.tag_redraw()
            return {'PASS_THROUGH'}

        if (event.type == 'Z' and event.value == 'PRESS' and event.ctrl and not event.alt
                and context.mode.startswith('EDIT')):
            return self._edit_mode_undo(context, photo, redo=event.shift)

        if event.type == 'LEFTMOUSE' and event.value == 'PRESS' and event.ctrl and not (event.alt or event.shift):
            return self._add_point(context, photo, region, size, mx, my)

        if event.type == 'LEFTMOUSE' and event.value == 'PRESS' and not (event.ctrl or event.alt):
            self._press = (mx, my)
            self._region_ptr = region.as_pointer()
            pu = None if event.shift else hit_test_point(photo, region, size, mx, my)
            if pu is not None:
                self._mode, self._uid, self._end = 'POINT', pu, 0
                pt = self._point(photo)
                self._orig = (tuple(pt.p2d), pt.exact)
                self._moved = False
                select_point(photo, pu)
                area.tag_redraw()
                return {'RUNNING_MODAL'}
            uid, end = hit_test(photo, region, size, mx, my)
            if uid is not None and end in (1, 2) and not event.shift:
                self._mode, self._uid, self._end = 'MOVE', uid, end
                line = self._line(photo)
                self._orig = (tuple(line.p1), tuple(line.p2))
                select_line(photo, uid)
            else:
                self._mode, self._uid, self._end = 'NEW', uid, 2   # uid: the line clicked (if no drag follows)
                self._orig = None
            area.tag_redraw()
            return {'RUNNING_MODAL'}

        if event.type in {'X', 'DEL'} and event.value == 'PRESS' and not (event.ctrl or event.alt or event.shift):
            sel = [line.uid for line in photo.lines_2d if line.select]
            sel_pts = [i for i, pt in enumerate(photo.points) if pt.select]
            if not sel and not sel_pts:
                self.report({'INFO'}, "No line or point selected")
                return {'RUNNING_MODAL'}
            n_pairs = sum(delete_line(photo, uid) for uid in sel)
            for i in reversed(sel_pts):
                photo.points.remove(i)
            photo.active_point_index = min(photo.active_point_index, max(len(photo.points) - 1, 0))
            parts = [f"{len(sel)} line(s)"] if sel else []
            parts += [f"{len(sel_pts)} point pair(s)"] if sel_pts else []
            parts += [f"{n_pairs} pair(s)"] if n_pairs else []
            msg = "Deleted " + " and ".join(parts)
            self.report({'INFO'}, msg)
            self._changed(photo, "LinePose: delete")
            _redraw(context)
            return {'RUNNING_MODAL'}

        return {'PASS_THROUGH'}

    def _modal_drag(self, context, event, photo, size):
        region = self._find_region(context)
        if region is None:
            self._mode = None
            return {'RUNNING_MODAL'}
        mx, my = event.mouse_x - region.x, event.mouse_y - region.y
        scene = context.scene

        if event.type in {'ESC', 'RIGHTMOUSE'} and event.value == 'PRESS':
            uid, mode = self._uid, self._mode
            self._cancel_drag(photo)
            if mode == 'POINT':
                if scene.linepose.live_solve:
                    live_solve(scene, photo)
                _redraw(context)
                return {'RUNNING_MODAL'}
            if scene.linepose.live_solve and uid is not None and line_is_paired(photo, uid):
                live_solve(scene, photo)       # the pose of the restored line, not of the abandoned drag
            _redraw(context)
            return {'RUNNING_MODAL'}

        if self._mode == 'POINT':
            return self._modal_point(context, event, photo, size, region, mx, my)

        if event.type in {'MOUSEMOVE', 'INBETWEEN_MOUSEMOVE'}:
            t_event = time.perf_counter()
            moved = ((mx - self._press[0]) ** 2 + (my - self._press[1]) ** 2) ** 0.5
            if self._mode == 'NEW' and self._orig is None:
                if moved < MIN_DRAG_PX:
                    return {'RUNNING_MODAL'}
                # the drag became a new line
                p = region_to_image(region, size, *self._press)
                line = photo.lines_2d.add()
                line.uid = new_uid(photo.lines_2d)
                line.p1 = p
                line.p2 = p
                self._uid = line.uid
                self._orig = "new"
                select_line(photo, line.uid)
            line = self._line(photo)
            if line is None:
                self._mode = None
                return {'RUNNING_MODAL'}
            q = region_to_image(region, size, mx, my)
            if self._end == 1:
                line.p1 = q
            else:
                line.p2 = q
            if scene.linepose.live_solve and line_is_paired(photo, line.uid):
                STATE["last_snap"] = live_solve(scene, photo)
            timing.mark_event(t_event)
            _redraw_image_windows(context)
            return {'RUNNING_MODAL'}

        if event.type == 'LEFTMOUSE' and event.value == 'RELEASE':
            mode, orig = self._mode, self._orig
            self._mode = None
            if mode == 'NEW' and orig is None:
                # a click: select the line under the mouse, or deselect all
                select_line(photo, self._uid)
                _redraw(context)
                return {'RUNNING_MODAL'}
            line = self._line(photo)
            if line is None:
                return {'RUNNING_MODAL'}
            a = image_to_region(region, size, *line.p1)
            b = image_to_region(region, size, *line.p2)
            if mode == 'NEW' and ((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5 < MIN_DRAG_PX:
                delete_line(photo, line.uid)
                _redraw(context)
                return {'RUNNING_MODAL'}
            reason = snap_line(scene, photo, line)
            STATE["last_snap"] = reason
            if scene.linepose.live_solve and line_is_paired(photo, line.uid):
                err = live_solve(scene, photo)
                if err:
                    STATE["last_snap"] = err
            self._changed(photo, "LinePose: draw line" if mode == 'NEW' else "LinePose: move line end")
            _redraw(context)
            return {'RUNNING_MODAL'}

        if event.type in {'WHEELUPMOUSE', 'WHEELDOWNMOUSE', 'MIDDLEMOUSE', 'TRACKPADPAN', 'TRACKPADZOOM'}:
            return {'PASS_THROUGH'}
        return {'RUNNING_MODAL'}

    def _modal_point(self, context, event, photo, size, region, mx, my):
        """Dragging a point pair's photo marker (no snapping); the point stays on the photo."""
        from .. import headless

        scene = context.scene
        pt = self._point(photo)
        if pt is None:
            self._mode = None
            return {'RUNNING_MODAL'}
        if event.type in {'MOUSEMOVE', 'INBETWEEN_MOUSEMOVE'}:
            t_event = time.perf_counter()
            moved = ((mx - self._press[0]) ** 2 + (my - self._press[1]) ** 2) ** 0.5
            if not self._moved and moved < MIN_DRAG_PX:
                return {'RUNNING_MODAL'}
            self._moved = True
            x, y = region_to_image(region, size, mx, my)
            headless.set_point_2d(photo, point_index(photo, pt.uid),
                                  (min(max(x, 0.0), size[0]), min(max(y, 0.0), size[1])))
            if scene.linepose.live_solve and pt.enabled:
                STATE["last_snap"] = live_solve(scene, photo)
            timing.mark_event(t_event)
            _redraw_image_windows(context)
            return {'RUNNING_MODAL'}
        if event.type == 'LEFTMOUSE' and event.value == 'RELEASE':
            self._mode = None
            if self._moved:
                STATE["last_snap"] = (f"point pair P{point_index(photo, pt.uid) + 1} moved to "
                                      f"({pt.p2d[0]:.1f}, {pt.p2d[1]:.1f}) px")
                if scene.linepose.live_solve and pt.enabled:
                    err = live_solve(scene, photo)
                    if err:
                        STATE["last_snap"] = err
                self._changed(photo, "LinePose: move point")
            _redraw(context)
            return {'RUNNING_MODAL'}
        if event.type in {'WHEELUPMOUSE', 'WHEELDOWNMOUSE', 'MIDDLEMOUSE', 'TRACKPADPAN', 'TRACKPADZOOM'}:
            return {'PASS_THROUGH'}
        return {'RUNNING_MODAL'}

    def _cancel_drag(self, photo):
        mode, orig = self._mode, self._orig
        self._mode = None
        if mode == 'POINT':
            pt = self._point(photo)
            if pt is not None and orig is not None and self._moved:
                pt.p2d, pt.exact = orig     # exactly as before the drag
            return
        line = self._line(photo)
        if line is None:
            return
        if mode == 'NEW' and orig == "new":
            delete_line(photo, line.uid)
        elif mode == 'MOVE' and orig:
            line.p1, line.p2 = orig

    def cancel(self, context):
        self._finish(context)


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
        res = snapping.snap_on_image(photo.image, tuple(line.p1), tuple(line.p2))
        if not res.snapped:
            self.report({'WARNING'}, f"Line kept as drawn: {res.reason}")
            return {'CANCELLED'}
        line.p1, line.p2 = tuple(res.p1), tuple(res.p2)
        self.report({'INFO'}, f"Snapped: moved {max(res.shift_px):.2f} px ({res.reason})")
        _redraw(context)
        return {'FINISHED'}


def _redraw_image_windows(context):
    """While dragging: only the Image Editors' main regions (the sidebar follows on release)."""
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == 'IMAGE_EDITOR':
                for region in area.regions:
                    if region.type == 'WINDOW':
                        region.tag_redraw()


def _redraw(context):
    wm = context.window_manager
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
                area.tag_redraw()


CLASSES = (LINEPOSE_OT_draw_lines, LINEPOSE_OT_snap_line_2d)


def unregister():
    STATE.update(running=False, hover_uid=None, hover_end=None, hover_point=None)
