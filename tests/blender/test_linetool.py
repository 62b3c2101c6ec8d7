# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool's parts outside its operator (linepose_addon/linetool/), through the installed extension:
hit-testing geometry, the event → action map, the tool's own history, the shared state, and its photo edits.

The pure modules (hit, keys, history, state) get plain values; the photo edits run on a real photo of the bpy
wheel. The operator itself (drags, clicks, keys in a window) is tested in tests/gui/.
"""

import importlib
from types import SimpleNamespace

import pytest


@pytest.fixture
def lt(linepose):
    """The linetool modules by short name."""
    base = linepose.__name__ + ".linepose_addon."
    names = ("linetool.hit", "linetool.keys", "linetool.history", "linetool.state", "linetool.photo",
             "operators.draw", "panels", "properties")
    return SimpleNamespace(**{n.rpartition(".")[2]: importlib.import_module(base + n) for n in names})


# --- hit ----------------------------------------------------------------------------------------------------

def test_distance_to_a_segment(lt):
    d = lt.hit.dist_point_segment
    assert d((5.0, 3.0), (0.0, 0.0), (10.0, 0.0)) == pytest.approx(3.0)        # foot inside
    assert d((-3.0, 4.0), (0.0, 0.0), (10.0, 0.0)) == pytest.approx(5.0)       # beyond an end: to the end
    assert d((14.0, 3.0), (0.0, 0.0), (10.0, 0.0)) == pytest.approx(5.0)
    assert d((3.0, 4.0), (0.0, 0.0), (0.0, 0.0)) == pytest.approx(5.0)         # degenerate: a point


def test_line_under_prefers_ends_then_bodies(lt):
    h = lt.hit
    lines = [(7, (0.0, 0.0), (100.0, 0.0)), (8, (0.0, 20.0), (100.0, 20.0))]
    assert h.line_under(lines, (3.0, 2.0)) == (7, 1)
    assert h.line_under(lines, (97.0, 18.0)) == (8, 2)
    assert h.line_under(lines, (50.0, 5.0)) == (7, 0)                          # body within LINE_HIT_PX
    assert h.line_under(lines, (50.0, 10.0)) == (None, None)                   # 10 px from both bodies
    # an end within its radius wins over a nearer body
    crossing = [(1, (0.0, 0.0), (100.0, 0.0)), (2, (50.0, 9.0), (50.0, 60.0))]
    assert h.line_under(crossing, (50.0, 1.0)) == (2, 1)
    # the nearest end wins; at equal distance the later line (drawn on top)
    ends = [(1, (0.0, 0.0), (50.0, 0.0)), (2, (6.0, 0.0), (60.0, 50.0))]
    assert h.line_under(ends, (2.0, 0.0)) == (1, 1)
    assert h.line_under(ends, (3.0, 0.0)) == (2, 1)
    assert h.line_under([], (0.0, 0.0)) == (None, None)
    r = h.ENDPOINT_HIT_PX
    far = [(5, (0.0, 0.0), (0.0, 50.0))]
    assert h.line_under(far, (-r, 0.0)) == (5, 1)                             # the radius is inclusive
    assert h.line_under(far, (-r - 0.01, 0.0)) == (None, None)


def test_point_under_and_drag_threshold(lt):
    h = lt.hit
    pts = [(1, (10.0, 10.0)), (2, (16.0, 10.0))]
    assert h.point_under(pts, (12.0, 10.0)) == 1
    assert h.point_under(pts, (14.0, 10.0)) == 2
    assert h.point_under(pts, (10.0, 10.0 + h.ENDPOINT_HIT_PX + 0.5)) is None
    assert not h.is_drag((0.0, 0.0), (3.0, 3.9))                               # 4.95 px: a click
    assert h.is_drag((0.0, 0.0), (3.0, 4.0))                                   # 5 px: a drag
    assert h.MIN_DRAG_PX == 5.0


# --- keys ---------------------------------------------------------------------------------------------------

def _ev(type_, value='PRESS', ctrl=False, shift=False, alt=False):
    return SimpleNamespace(type=type_, value=value, ctrl=ctrl, shift=shift, alt=alt)


def test_idle_actions(lt):
    act = lt.keys.idle_action
    assert act(_ev('ESC'), False) == "leave"
    assert act(_ev('RIGHTMOUSE'), True) == "leave"
    assert act(_ev('ESC', 'RELEASE'), False) is None
    assert act(_ev('MOUSEMOVE', 'NOTHING'), False) == "hover"
    assert act(_ev('MOUSEMOVE', 'NOTHING', ctrl=True), False) == "hover"
    assert act(_ev('Z', ctrl=True), True) == "undo"
    assert act(_ev('Z', ctrl=True, shift=True), True) == "redo"
    assert act(_ev('Z', ctrl=True), False) is None             # Object Mode: Blender's own undo
    assert act(_ev('Z', ctrl=True, alt=True), True) is None
    assert act(_ev('LEFTMOUSE'), False) == "press"
    assert act(_ev('LEFTMOUSE', shift=True), False) == "press_new"
    assert act(_ev('LEFTMOUSE', ctrl=True), True) == "add_point"
    assert act(_ev('LEFTMOUSE', ctrl=True, shift=True), True) is None
    assert act(_ev('LEFTMOUSE', alt=True), False) is None      # Alt+click: Blender's
    assert act(_ev('LEFTMOUSE', 'RELEASE'), False) is None
    assert act(_ev('X'), False) == "delete"
    assert act(_ev('DEL'), True) == "delete"
    assert act(_ev('X', shift=True), False) is None
    assert act(_ev('WHEELUPMOUSE'), False) is None             # zoom passes through
    assert act(_ev('MIDDLEMOUSE'), False) is None


def test_drag_actions(lt):
    act = lt.keys.drag_action
    assert act(_ev('ESC')) == "cancel"
    assert act(_ev('RIGHTMOUSE')) == "cancel"
    assert act(_ev('MOUSEMOVE', 'NOTHING')) == "move"
    assert act(_ev('INBETWEEN_MOUSEMOVE', 'NOTHING')) == "move"
    assert act(_ev('LEFTMOUSE', 'RELEASE')) == "release"
    assert act(_ev('LEFTMOUSE')) == "swallow"
    for t in ('WHEELUPMOUSE', 'WHEELDOWNMOUSE', 'MIDDLEMOUSE', 'TRACKPADPAN', 'TRACKPADZOOM'):
        assert act(_ev(t)) == "navigate"
    assert act(_ev('X')) == "swallow"                          # no delete in the middle of a drag


# --- history ------------------------------------------------------------------------------------------------

def test_history_undo_redo_and_branching(lt):
    hist = lt.history.History("a")
    assert hist.step("a", redo=False) is None                  # nothing to undo: stays at "a"
    assert hist.current == "a"
    hist.push("b")
    hist.push("c")
    assert hist.step("c", redo=False) == "b"
    assert hist.step("b", redo=False) == "a"
    assert hist.step("a", redo=False) is None
    assert hist.step("a", redo=True) == "b"
    hist.push("d")                                             # an edit after undo drops the redo step "c"
    assert len(hist) == 3 and hist.current == "d"
    assert hist.step("d", redo=True) is None
    assert hist.step("d", redo=False) == "b"


def test_history_starts_again_after_a_change_from_elsewhere(lt):
    hist = lt.history.History("a")
    hist.push("b")
    # the photo is now "x" (edited in a panel): undo cannot go back past it
    assert hist.step("x", redo=False) is None
    assert hist.current == "x" and len(hist) == 1


# --- state --------------------------------------------------------------------------------------------------

def test_state_is_one_record_for_tool_panels_and_overlay(lt):
    st = lt.state
    assert lt.draw.STATE is st.STATE and lt.panels.STATE is st.STATE
    st.start()
    assert st.STATE == {"running": True, "hover_uid": None, "hover_end": None, "hover_point": None,
                        "last_snap": "", "stop": False}
    assert st.set_hover(3, 1, None) and not st.set_hover(3, 1, None)
    st.say("line 3 snapped")
    st.request_stop()                      # the tool's button clicked again: the tool ends at its next event
    assert st.STATE["stop"] is True and st.STATE["running"] is True
    st.stop()
    assert not st.STATE["running"] and st.STATE["hover_uid"] is None and st.STATE["stop"] is False
    st.request_stop()                      # no tool running: nothing to stop
    assert st.STATE["stop"] is False
    assert st.STATE["last_snap"] == "line 3 snapped"          # the last message stays until a file load
    st.reset()
    assert st.STATE["last_snap"] == ""


# --- photo edits --------------------------------------------------------------------------------------------

class _View2D:
    """An Image Editor view at scale 2 region px per photo px, photo (0, 0) at region (10, 210) (200 px high)."""

    def region_to_view(self, x, y):
        return (x - 10.0) / 400.0, (y - 10.0) / 200.0

    def view_to_region(self, u, v, clip=True):
        return 10.0 + 400.0 * u, 10.0 + 200.0 * v


@pytest.fixture
def photo(scene):
    import bpy

    settings = scene.linepose
    p = settings.photos.add()
    p.name = "p"
    p.image = bpy.data.images.new("linetool_test", 200, 100)
    settings.active_photo_index = len(settings.photos) - 1
    return p


def test_hit_tests_in_region_pixels(lt, photo):
    ed = lt.photo
    region = SimpleNamespace(view2d=_View2D())
    size = (200, 100)
    line = ed.new_line(photo, (20.0, 30.0))
    line.p2 = (120.0, 30.0)
    x0, y0 = region.view2d.view_to_region(20.0 / 200, 1 - 30.0 / 100)
    assert ed.hit_test(photo, region, size, x0 + 4, y0) == (line.uid, 1)
    assert ed.hit_test(photo, region, size, x0 + 100, y0 + 5) == (line.uid, 0)
    assert ed.hit_test(photo, region, size, x0 + 100, y0 + 7) == (None, None)   # 3.5 photo px, 7 region px
    lt.photo.headless.add_point_pair(photo, (60.0, 80.0), (0.0, 0.0, 0.0))
    xp, yp = region.view2d.view_to_region(60.0 / 200, 1 - 80.0 / 100)
    assert ed.hit_test_point(photo, region, size, xp + 6, yp - 6) == photo.points[0].uid
    assert ed.hit_test_point(photo, region, size, xp + 8, yp - 8) is None


def test_new_line_selects_only_it(lt, photo):
    ed = lt.photo
    a = ed.new_line(photo, (5.0, 5.0))
    lt.photo.headless.add_point_pair(photo, (60.0, 80.0), (0.0, 0.0, 0.0))
    ed.select_point(photo, photo.points[0].uid)
    b = ed.new_line(photo, (9.0, 7.0))
    assert tuple(b.p1) == tuple(b.p2) == (9.0, 7.0) and b.uid != a.uid
    assert [ln.select for ln in photo.lines_2d] == [False, True] and photo.active_line_2d_index == 1
    assert not photo.points[0].select
    ed.select_line(photo, None)                                               # deselect all
    assert not any(ln.select for ln in photo.lines_2d)


def test_delete_selected_lines_and_points(lt, photo, monkeypatch):
    ed = lt.photo
    headless = lt.photo.headless
    removed = []                                        # point pairs go through headless (the front door)
    remove = headless.remove_point_pair
    monkeypatch.setattr(headless, "remove_point_pair", lambda p, i=None: (removed.append(i), remove(p, i)))
    lines = [ed.new_line(photo, (10.0 * k, 5.0)) for k in range(3)]
    for ln in lines:
        ln.p2 = (ln.p1[0] + 50.0, 60.0)
    l3 = photo.lines_3d.add()
    l3.uid, l3.p1, l3.p2 = 1, (0, 0, 0), (1, 0, 0)
    headless.pair_lines(photo, lines[1].uid, 1)
    uids = [ln.uid for ln in lines]                     # (item references go stale when items are removed)
    for k in range(4):
        headless.add_point_pair(photo, (10.0 + k, 20.0), (k, 0.0, 0.0), source=f"v{k}")
    before = (len(photo.lines_2d), len(photo.pairs), len(photo.points))
    ed.select_line(photo, None)                         # deselects lines and points
    assert ed.delete_selected(photo) == ""                                    # nothing selected: no change
    assert (len(photo.lines_2d), len(photo.pairs), len(photo.points)) == before
    photo.lines_2d[1].select = True
    photo.points[1].select = photo.points[3].select = True
    photo.active_point_index = 3
    msg = ed.delete_selected(photo)
    assert msg == "Deleted 1 line(s) and 2 point pair(s) and 1 pair(s)"
    assert [ln.uid for ln in photo.lines_2d] == [uids[0], uids[2]] and len(photo.pairs) == 0
    assert [pt.source for pt in photo.points] == ["v0", "v2"] and removed == [3, 1]
    assert photo.active_point_index == 1                # where it was, within the remaining ones


def test_move_point_stays_on_the_photo(lt, photo):
    ed = lt.photo
    lt.photo.headless.add_point_pair(photo, (60.0, 80.0), (1.0, 2.0, 3.0))
    uid = photo.points[0].uid
    ed.move_point(photo, uid, (250.0, -4.0), (200, 100))
    assert tuple(photo.points[0].p2d) == (200.0, 0.0)
    ed.move_point(photo, uid, (12.25, 40.5), (200, 100))
    p2d, p3d = lt.photo.headless.point_values(photo.points[0])
    assert tuple(p2d) == (12.25, 40.5) and tuple(p3d) == (1.0, 2.0, 3.0)
