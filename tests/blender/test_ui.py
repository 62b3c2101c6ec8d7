# SPDX-License-Identifier: GPL-3.0-or-later
"""The UI part without a window (bpy wheel, the installed extension): line tool helpers, pair-with-edge and
pair reorder operators, live solve, overlay reprojection, panel registration, load_post reset.

The interactive behaviour itself (drags, clicks, keys, drawing) is tested in a real window in tests/gui/.
"""

import importlib
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SAMPLE = os.path.join(ROOT, "examples", "sample")
PKG = "bl_ext.user_default.linepose.linepose_addon"


@pytest.fixture
def mods(linepose):
    return {name: importlib.import_module(f"{linepose.__name__}.linepose_addon.{name}") for name in
            ("operators.draw", "linetool.photo", "operators.ui_ops", "overlay.common", "overlay.image_overlay",
             "overlay.timing", "overlay.curves", "headless", "panels", "image_pixels")}


class _View2D:
    """The linear map of an Image Editor's view2d: region px <-> view (UV) for a given zoom / pan."""

    def __init__(self, x0, y0, scale):
        self.x0, self.y0, self.s = x0, y0, scale

    def region_to_view(self, x, y):
        return (x - self.x0) / self.s, (y - self.y0) / self.s

    def view_to_region(self, u, v, clip=True):
        return self.x0 + u * self.s, self.y0 + v * self.s


class _Region:
    def __init__(self, x0=40.0, y0=30.0, scale=500.0):
        self.view2d = _View2D(x0, y0, scale)


def _photo_with_image(bpy, scene, w=400, h=300):
    im = bpy.data.images.new("ui_test", w, h)
    settings = scene.linepose
    photo = settings.photos.add()
    photo.name = "p"
    photo.image = im
    settings.active_photo_index = len(settings.photos) - 1
    return photo


def _add_line(photo, new_uid, p1, p2):
    ln = photo.lines_2d.add()
    ln.uid = new_uid(photo.lines_2d)
    ln.p1, ln.p2 = p1, p2
    return ln


def test_region_image_conversion_convention(mods):
    common = mods["overlay.common"]
    reg = _Region()
    size = (400, 300)
    # the image's top-left corner is UV (0, 1): photo pixel (0, 0)
    x, y = common.image_to_region(reg, size, 0.0, 0.0)
    assert (x, y) == pytest.approx((40.0, 30.0 + 500.0))
    assert common.region_to_image(reg, size, x, y) == pytest.approx((0.0, 0.0))
    # bottom-right corner
    x, y = common.image_to_region(reg, size, 400.0, 300.0)
    assert (x, y) == pytest.approx((40.0 + 500.0, 30.0))
    # round trip of an arbitrary point, and independence of zoom / pan: the stored pixel does not change
    for r in (_Region(), _Region(-300.0, 77.0, 1800.0)):
        x, y = common.image_to_region(r, size, 123.25, 45.5)
        assert common.region_to_image(r, size, x, y) == pytest.approx((123.25, 45.5))
        # the map for many points (the detections overlay) is the same as one call per point
        to_reg = common.image_to_region_map(r, size)
        for q in ((0.0, 0.0), (400.0, 300.0), (123.25, 45.5), (-20.0, 310.0)):
            assert to_reg(*q) == pytest.approx(common.image_to_region(r, size, *q))


def test_hit_test_endpoint_body_and_miss(scene, mods):
    import bpy

    tool = mods["linetool.photo"]
    common = mods["overlay.common"]
    new_uid = importlib.import_module(f"{PKG}.properties").new_uid
    photo = _photo_with_image(bpy, scene)
    ln = _add_line(photo, new_uid, (100.0, 100.0), (300.0, 100.0))
    reg = _Region()
    size = photo.image.size[:]
    x1, y1 = common.image_to_region(reg, size, 100.0, 100.0)
    x2, y2 = common.image_to_region(reg, size, 300.0, 100.0)
    assert tool.hit_test(photo, reg, size, x1 + 3, y1 - 2) == (ln.uid, 1)
    assert tool.hit_test(photo, reg, size, x2 - 4, y2) == (ln.uid, 2)
    assert tool.hit_test(photo, reg, size, (x1 + x2) / 2, y1 + 4) == (ln.uid, 0)
    assert tool.hit_test(photo, reg, size, (x1 + x2) / 2, y1 + 30) == (None, None)


def test_delete_line_removes_its_pairs(scene, mods):
    import bpy

    tool = mods["linetool.photo"]
    headless = mods["headless"]
    new_uid = importlib.import_module(f"{PKG}.properties").new_uid
    photo = _photo_with_image(bpy, scene)
    a = _add_line(photo, new_uid, (10.0, 10.0), (100.0, 20.0))
    b = _add_line(photo, new_uid, (10.0, 50.0), (100.0, 60.0))
    l3 = photo.lines_3d.add()
    l3.uid, l3.p1, l3.p2 = 1, (0, 0, 0), (1, 0, 0)
    headless.pair_lines(photo, a.uid, 1)
    headless.pair_lines(photo, b.uid, 1)
    uid_a, uid_b = a.uid, b.uid
    assert tool.delete_line(photo, uid_a) == 1
    assert [ln.uid for ln in photo.lines_2d] == [uid_b]
    assert [p.line_2d_uid for p in photo.pairs] == [uid_b]
    assert tool.delete_line(photo, 999) == 0       # unknown uid: nothing changes
    assert len(photo.lines_2d) == 1


def test_snap_line_follows_the_toggle(scene, mods):
    import bpy

    tool = mods["linetool.photo"]
    pixels = mods["image_pixels"]
    new_uid = importlib.import_module(f"{PKG}.properties").new_uid
    photo = _photo_with_image(bpy, scene, 200, 150)
    w, h = 200, 150
    x = np.arange(w) + 0.5
    cover = np.clip(80.3 - (x - 0.5), 0.0, 1.0)             # dark left of x = 80.3
    row = 0.1 * cover + 0.9 * (1 - cover)
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = row[None, :, None]
    photo.image.pixels.foreach_set(rgba[::-1].ravel())
    pixels.clear_cache()
    ln = _add_line(photo, new_uid, (82.5, 20.0), (78.0, 130.0))
    scene.linepose.snap_edges = False
    assert tool.snap_line(scene, photo, ln) == ""
    assert tuple(ln.p1) == pytest.approx((82.5, 20.0))
    scene.linepose.snap_edges = True
    msg = tool.snap_line(scene, photo, ln)
    assert "snapped" in msg, msg
    assert ln.p1[0] == pytest.approx(80.3, abs=0.15) and ln.p2[0] == pytest.approx(80.3, abs=0.15)
    assert ln.p1[1] == pytest.approx(20.0, abs=0.5)
    pixels.clear_cache()


@pytest.fixture
def sample_photo(scene, mods):
    headless = mods["headless"]
    photo = headless.add_photo(scene, os.path.join(SAMPLE, "photo.jpg"))
    headless.import_pairs(scene, photo, os.path.join(SAMPLE, "photo_pairs.json"))
    return photo


def test_live_solve_and_overlay_reprojection(scene, mods, sample_photo):
    tool = mods["linetool.photo"]
    ov = mods["overlay.image_overlay"]
    photo = sample_photo
    assert len(photo.pairs) >= 6
    assert tool.live_solve(scene, photo) == ""
    assert photo.solved and photo.rms_px < 3.0
    reps = ov.reprojections(photo)
    assert len(reps) == len(photo.pairs)
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    for i, uv, res, inlier, enabled in reps:
        a, b = uv
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([-d[1], d[0]])
        ln = l2[photo.pairs[i].line_2d_uid]
        dist = [abs((np.array(p) - a) @ n) for p in (ln.p1, ln.p2)]
        # the reprojected 3D line passes within the residual's order of the drawn endpoints
        assert max(dist) < max(3.0 * res, 1.0) + 1.0, (i, dist, res)
    # moving a paired line's end and re-solving (what live mode does on a mouse move) changes the pose
    R0 = list(photo.rotation)
    ln = l2[photo.pairs[0].line_2d_uid]
    ln.p2 = (ln.p2[0] + 25.0, ln.p2[1] - 10.0)
    assert tool.live_solve(scene, photo) == ""
    assert list(photo.rotation) != R0


def test_live_solve_too_few_pairs_changes_nothing(scene, mods, sample_photo):
    tool = mods["linetool.photo"]
    photo = sample_photo
    while len(photo.pairs) > 3:
        photo.pairs.remove(len(photo.pairs) - 1)
    msg = tool.live_solve(scene, photo)
    assert "4" in msg and not photo.solved


def test_reproject_segment_clips_behind_camera(mods):
    ov = mods["overlay.curves"]
    solver = importlib.import_module("bl_ext.user_default.linepose.solver")
    K = solver.Intrinsics(width=640, height=480, fx=500.0)
    R, t = np.eye(3), np.zeros(3)
    assert ov.reproject_curve(R, t, K, (0, 0, -1), (1, 0, -2)) is None
    uv = ov.reproject_curve(R, t, K, (0, 0, -1), (0.0, 0.5, 5.0))
    assert uv is not None and np.all(np.isfinite(uv))
    assert uv[1] == pytest.approx((320.0, 240.0 + 500.0 * 0.1))


def _mesh_in_edit_mode(bpy):
    import bmesh

    me = bpy.data.meshes.new("m")
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=2.0)
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new("box", me)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = (1.0, 2.0, 3.0)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    return ob


def _select_edges(ob, which):
    import bmesh

    bm = bmesh.from_edit_mesh(ob.data)
    for v in bm.verts:
        v.select = False
    for e in bm.edges:
        e.select = False
    bm.edges.ensure_lookup_table()
    for i in which:
        bm.edges[i].select = True
        for v in bm.edges[i].verts:
            v.select = True
    bm.select_flush_mode()
    bmesh.update_edit_mesh(ob.data)


def test_pair_with_selected_edge(scene):
    import bpy

    new_uid = importlib.import_module(f"{PKG}.properties").new_uid
    photo = _photo_with_image(bpy, scene)
    a = _add_line(photo, new_uid, (10.0, 10.0), (100.0, 20.0))
    b = _add_line(photo, new_uid, (10.0, 50.0), (100.0, 60.0))
    assert not bpy.ops.linepose.pair_selected_edge.poll()       # not in Edit Mode
    ob = _mesh_in_edit_mode(bpy)
    _select_edges(ob, [0])
    photo.active_line_2d_index = 0
    assert bpy.ops.linepose.pair_selected_edge() == {'FINISHED'}
    assert len(photo.lines_3d) == 1 and len(photo.pairs) == 1
    assert (photo.pairs[0].line_2d_uid, photo.pairs[0].line_3d_uid) == (a.uid, photo.lines_3d[0].uid)
    # world coordinates: the object's location is applied
    import bmesh
    bm = bmesh.from_edit_mesh(ob.data)
    bm.edges.ensure_lookup_table()
    world = sorted(tuple(np.round(np.array(v.co) + (1, 2, 3), 6)) for v in bm.edges[0].verts)
    got = sorted(tuple(np.round(p, 6)) for p in (photo.lines_3d[0].p1, photo.lines_3d[0].p2))
    assert got == world
    # the same edge for the second 2D line: the existing 3D line is reused
    photo.active_line_2d_index = 1
    assert bpy.ops.linepose.pair_selected_edge() == {'FINISHED'}
    assert len(photo.lines_3d) == 1 and len(photo.pairs) == 2
    assert photo.pairs[1].line_2d_uid == b.uid
    # a selection that makes several lines: an error, nothing changes
    _select_edges(ob, [0, 1, 2, 3, 4, 5])
    with pytest.raises(RuntimeError, match="ONE straight edge"):
        bpy.ops.linepose.pair_selected_edge()
    assert len(photo.lines_3d) == 1 and len(photo.pairs) == 2
    bpy.ops.object.mode_set(mode='OBJECT')


def test_move_pair_up_down(scene, mods):
    import bpy

    headless = mods["headless"]
    new_uid = importlib.import_module(f"{PKG}.properties").new_uid
    photo = _photo_with_image(bpy, scene)
    for k in range(3):
        ln = _add_line(photo, new_uid, (10.0, 10.0 + 20 * k), (100.0, 20.0 + 20 * k))
        l3 = photo.lines_3d.add()
        l3.uid, l3.p1, l3.p2 = k + 1, (0, 0, k), (1, 0, k)
        headless.pair_lines(photo, ln.uid, l3.uid)
    order = [p.line_3d_uid for p in photo.pairs]
    photo.active_pair_index = 2
    assert bpy.ops.linepose.move_pair(direction='UP') == {'FINISHED'}
    assert [p.line_3d_uid for p in photo.pairs] == [order[0], order[2], order[1]]
    assert photo.active_pair_index == 1
    photo.active_pair_index = 0
    assert bpy.ops.linepose.move_pair(direction='UP') == {'CANCELLED'}      # warns "already at the top"
    assert [p.line_3d_uid for p in photo.pairs] == [order[0], order[2], order[1]]


def test_panels_in_both_editors(mods):
    import bpy

    closed = {"intrinsics", "lines_2d", "lines_3d", "points", "io"}      # the rarely needed parts start closed
    parents = {"intrinsics": "photo", "lines_2d": "lines", "lines_3d": "lines", "points": "pairs"}
    for tag in ("image", "view3d"):
        for sid in ("photo", "intrinsics", "lines", "lines_2d", "lines_3d", "pairs", "points", "solve", "camera",
                    "io"):
            cls = getattr(bpy.types, f"LINEPOSE_PT_{tag}_{sid}")
            assert cls.bl_category == "LinePose"
            assert ('DEFAULT_CLOSED' in getattr(cls, "bl_options", set())) == (sid in closed), sid
            assert getattr(cls, "bl_parent_id", "") == (f"LINEPOSE_PT_{tag}_{parents[sid]}" if sid in parents else "")
    panels = mods["panels"]
    assert panels._op_registered("linepose.solve")
    assert not panels._op_registered("linepose.no_such_operator")
    # the texture part registers its operators: the Camera & Texture panel shows their buttons
    assert panels._op_registered("linepose.project_photo") and panels._op_registered("linepose.bake_texture")


@pytest.mark.usefixtures("scene")
def test_timing_probe_and_load_post_reset(mods):
    import bpy

    timing = mods["overlay.timing"]
    draw = mods["operators.draw"]
    timing.reset()
    timing.mark_event()
    timing.frame_drawn()
    timing.frame_drawn()                      # no pending event: ignored
    s = timing.summary()
    assert s["n"] == 1 and s["max_ms"] >= 0
    draw.STATE["running"] = True
    bpy.ops.wm.read_homefile(use_empty=True)  # load_post resets the tool state and the probe
    assert draw.STATE["running"] is False
    assert timing.summary() == {}


def test_disabled_pair_is_drawn_off_not_as_an_outlier(mods):
    common = mods["overlay.common"]
    col, label = common.result_style(0.0, False, False)   # what solve_photo stores for a disabled pair
    assert label == "off" and col == common.REPROJECTED
    assert common.result_style(1.234, True, True) == (common.REPROJECTED, "1.23 px")
    assert common.result_style(48.8, False, True) == (common.OUTLIER, "48.80 px outlier")


def test_tool_history_snapshot_restores_lines_pairs_and_points(mods, sample_photo):
    """The line tool's own undo history (used in Edit Mode, where Blender's undo restores only the mesh)."""
    tool = mods["linetool.photo"]
    headless = mods["headless"]
    photo = sample_photo
    headless.add_point_pair(photo, (100.25, 200.5), (1.0, 2.0, 3.0), source="test")
    before = tool.snapshot(photo)
    n_lines, n_pairs, n_points = len(photo.lines_2d), len(photo.pairs), len(photo.points)
    p1 = tuple(photo.lines_2d[3].p1)
    # edits: delete a line (and its pair), move another, remove the point, change the active pair
    tool.delete_line(photo, photo.lines_2d[0].uid)
    photo.lines_2d[3].p1 = (5.0, 6.0)
    photo.points.remove(0)
    photo.active_pair_index = 7
    after = tool.snapshot(photo)
    assert after != before
    tool.restore(photo, before)
    assert tool.snapshot(photo) == before
    assert (len(photo.lines_2d), len(photo.pairs), len(photo.points)) == (n_lines, n_pairs, n_points)
    assert tuple(photo.lines_2d[3].p1) == p1
    assert photo.points[0].source == "test" and tuple(photo.points[0].p3d) == (1.0, 2.0, 3.0)
    tool.restore(photo, after)  # redo
    assert tool.snapshot(photo) == after
