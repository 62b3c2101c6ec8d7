# SPDX-License-Identifier: GPL-3.0-or-later
"""Point pairs (a photo point and a world point): JSON import / export keeps them exactly, a solve from lines +
points finds the true camera, the .blend keeps them, a vertex in Edit Mode becomes the world point (object
transform applied), bad input changes nothing, disabling the add-on removes their classes."""

import json
import math
from importlib import import_module

import bpy
import numpy as np
import pytest
from lp_helpers import load_json, rna_snapshot, state

ADDON = "bl_ext.user_default.linepose"
W, H, FX = 640, 480, 520.0


def _headless():
    return import_module(ADDON + ".linepose_addon.headless")


def _write_pairs(path, prob, points_2d, points_3d):
    d = {"format": "linepose-pairs/1", "image": {"width": W, "height": H},
         "intrinsics": {"fx": FX, "fy": FX, "cx": W / 2, "cy": H / 2},
         "pairs": [{"image": a.tolist(), "world": b.tolist()} for a, b in zip(prob.lines_2d, prob.lines_3d)],
         "points": [{"image": list(a), "world": list(b)} for a, b in zip(points_2d, points_3d)]}
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(d, fh)


# values that single precision cannot hold
AWKWARD_2D = [(123.456789012345, 98.7654321098765), (0.1, 479.9), (320.00000001, 240.33333333333334)]
AWKWARD_3D = [(1.23456789012345, -2.718281828459045, 10.1), (math.pi, 1e-9, -7.000000001), (0.3, 0.2, 0.1)]


def test_import_export_round_trip_keeps_points_exactly(synthetic_photo, tmp_path):
    sp = synthetic_photo(W, H, FX, n_lines=8, seed=3, add_lines=False, name="img")
    photo, prob = sp.photo, sp.problem
    src, out = str(tmp_path / "in.json"), str(tmp_path / "out.json")
    _write_pairs(src, prob, AWKWARD_2D, AWKWARD_3D)
    assert bpy.ops.linepose.import_pairs(filepath=src) == {'FINISHED'}
    assert len(photo.points) == 3 and len(photo.pairs) == 8
    assert [pt.source for pt in photo.points] == ["import"] * 3
    assert all(pt.enabled for pt in photo.points)
    assert bpy.ops.linepose.export_pairs(filepath=out) == {'FINISHED'}
    got = load_json(out)["points"]
    assert [tuple(p["image"]) for p in got] == AWKWARD_2D        # bit for bit, not approximately
    assert [tuple(p["world"]) for p in got] == AWKWARD_3D
    # a disabled point pair is not exported; an edited one is exported with its new value
    photo.points[1].enabled = False
    photo.points[2].p2d = (10.5, 20.25)
    assert _headless().export_pairs(photo, out) == 8 + 2
    got = load_json(out)["points"]
    assert [tuple(p["image"]) for p in got] == [AWKWARD_2D[0], (10.5, 20.25)]
    assert [tuple(p["world"]) for p in got] == [AWKWARD_3D[0], AWKWARD_3D[2]]
    # importing again replaces the points (no duplicates)
    assert bpy.ops.linepose.import_pairs(filepath=src) == {'FINISHED'}
    assert len(photo.points) == 3


def test_solve_with_three_lines_and_two_points_matches_truth(synthetic_photo):
    sp = synthetic_photo(W, H, FX, n_lines=3, n_points=2, seed=11, name="img")
    photo, prob = sp.photo, sp.problem
    hl = _headless()
    with pytest.raises(RuntimeError, match="at least 4 pairs"):
        bpy.ops.linepose.solve()            # 3 lines alone are too few
    for a, b in zip(prob.points_2d, prob.points_3d):
        hl.add_point_pair(photo, a.tolist(), b.tolist(), "test")
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    R = np.array(photo.rotation).reshape(3, 3)
    t = np.array(photo.translation)
    C = -R.T @ t
    C_true = -prob.R.T @ prob.t
    assert np.linalg.norm(C - C_true) < 1e-3 * np.linalg.norm(C_true), (C, C_true)
    assert np.degrees(np.arccos(np.clip((np.trace(R @ prob.R.T) - 1) / 2, -1, 1))) < 0.01
    assert photo.n_inliers == 5
    for pt in photo.points:
        assert pt.inlier and 0.0 <= pt.residual_px < 0.01
    # the residual of a point is its reprojection error: move one photo point by 30 px and solve again
    photo.points[0].p2d = (photo.points[0].p2d[0] + 30.0, photo.points[0].p2d[1])
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    assert photo.points[0].residual_px > 1.0
    # a disabled point pair is not used (and has no residual): 3 lines + 1 point = 4 pairs are enough
    photo.points[0].enabled = False
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    assert photo.points[0].residual_px == 0.0 and not photo.points[0].inlier
    assert photo.points[1].inlier and photo.n_inliers == 4


def test_solve_and_export_from_point_pairs_only(synthetic_photo, tmp_path):
    sp = synthetic_photo(W, H, FX, n_lines=3, n_points=8, seed=4, add_lines=False, name="img")
    photo, prob = sp.photo, sp.problem
    for a, b in zip(prob.points_2d, prob.points_3d):
        _headless().add_point_pair(photo, a.tolist(), b.tolist())
    assert bpy.ops.linepose.solve() == {'FINISHED'}     # no line pairs: 8 point pairs are enough
    C = -np.array(photo.rotation).reshape(3, 3).T @ np.array(photo.translation)
    assert np.allclose(C, -prob.R.T @ prob.t, atol=1e-3)
    assert photo.n_inliers == 8
    out = str(tmp_path / "pts.json")
    assert bpy.ops.linepose.export_pairs(filepath=out) == {'FINISHED'}
    d = load_json(out)
    assert d["pairs"] == [] and len(d["points"]) == 8


def test_point_from_the_selected_vertex_in_world_coordinates(scene, synthetic_photo):
    photo = synthetic_photo(W, H, FX, name="img").photo
    me = bpy.data.meshes.new("m")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1), (0, 2)], [])
    obj = bpy.data.objects.new("Thing", me)
    scene.collection.objects.link(obj)
    obj.location = (2.0, -1.0, 0.5)
    obj.rotation_euler = (0.0, 0.0, math.pi / 2)
    obj.scale = (2.0, 2.0, 2.0)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    with pytest.raises(RuntimeError, match="Enter Edit Mode"):
        bpy.ops.linepose.add_point_pair(position=(10, 10))
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_mode(type='VERT')
    import bmesh

    bm = bmesh.from_edit_mesh(me)
    bm.verts.ensure_lookup_table()
    for v in bm.verts:
        v.select = v.index == 1
    bmesh.update_edit_mesh(me)
    assert bpy.ops.linepose.add_point_pair(position=(100.5, 200.25)) == {'FINISHED'}
    pt = photo.points[0]
    # (1, 0, 0) scaled 2x, turned 90° about z, moved: (0, 2, 0) + (2, -1, 0.5)
    assert np.allclose(pt.p3d, (2.0, 1.0, 0.5), atol=1e-6)
    assert tuple(pt.p2d) == (100.5, 200.25) and pt.source == "Thing" and pt.enabled
    assert photo.active_point_index == 0
    assert bpy.ops.linepose.remove_point_pair() == {'FINISHED'}
    assert len(photo.points) == 0
    bpy.ops.object.mode_set(mode='OBJECT')


def test_save_and_reload_keeps_points(scene, synthetic_photo, tmp_path):
    sp = synthetic_photo(W, H, FX, n_lines=6, seed=5, add_lines=False, name="img")
    photo, prob = sp.photo, sp.problem
    src = str(tmp_path / "in.json")
    _write_pairs(src, prob, AWKWARD_2D, AWKWARD_3D)
    photo.image.pack()  # generated image: keep its pixels (size) in the file
    assert bpy.ops.linepose.import_pairs(filepath=src) == {'FINISHED'}
    photo.points[1].enabled = False
    photo.active_point_index = 2
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    before = rna_snapshot(scene.linepose)
    exact = [_headless().point_values(pt) for pt in photo.points]
    path = str(tmp_path / "points.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(bpy.context.scene.linepose.photos) == 0
    bpy.ops.wm.open_mainfile(filepath=path)
    settings = bpy.context.scene.linepose
    assert rna_snapshot(settings) == before
    photo = settings.photos[0]
    assert photo.active_point_index == 2 and not photo.points[1].enabled
    for pt, (a, b) in zip(photo.points, exact, strict=True):
        a2, b2 = _headless().point_values(pt)
        assert np.array_equal(a, a2) and np.array_equal(b, b2)
    assert tuple(_headless().point_values(photo.points[0])[0]) == AWKWARD_2D[0]
    assert photo.points[0].residual_px > 0.0 or photo.points[0].inlier


def test_bad_point_input_changes_nothing(scene, synthetic_photo, tmp_path):
    hl = _headless()
    sp = synthetic_photo(W, H, FX, n_lines=6, seed=2, add_lines=False, name="img")
    photo = sp.photo
    hl.add_point_pair(photo, (5.0, 6.0), (1.0, 2.0, 3.0), "a")
    before = state(scene)
    for p2, p3, msg in [((float("nan"), 1.0), (0, 0, 0), "finite"),
                        ((1.0, 2.0), (0, float("inf"), 0), "finite"),
                        ((W + 1.0, 2.0), (0, 0, 0), "outside"),
                        ((1.0, -0.5), (0, 0, 0), "outside"),
                        ((1.0,), (0, 0, 0), "2 numbers"),
                        ((1.0, 2.0), ("a", 0, 0), "3 numbers")]:
        with pytest.raises(hl.LinePoseError, match=msg):
            hl.add_point_pair(photo, p2, p3)
        assert state(scene) == before
    with pytest.raises(hl.LinePoseError, match="No point pair at index 4"):
        hl.remove_point_pair(photo, 4)
    with pytest.raises(hl.LinePoseError, match="No mesh in Edit Mode"):
        hl.add_point_pair_from_edit_mesh(bpy.context, photo, (3.0, 4.0))
    assert state(scene) == before

    # Edit Mode with 0 or 2 selected vertices: the operator reports what to do, nothing changes
    me = bpy.data.meshes.new("m")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1)], [])
    obj = bpy.data.objects.new("Thing", me)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    for action, msg in (('DESELECT', r"exactly one mesh vertex.*no vertex"),
                        ('SELECT', r"exactly one mesh vertex.*more than one")):
        bpy.ops.mesh.select_all(action=action)
        before = state(scene)
        with pytest.raises(RuntimeError, match=msg):
            bpy.ops.linepose.add_point_pair(position=(10, 10))
        assert state(scene) == before
    bpy.ops.object.mode_set(mode='OBJECT')

    # a malformed point in a pairs file: import refuses, the photo keeps its lines and points
    src = str(tmp_path / "bad.json")
    _write_pairs(src, sp.problem, [(1.0, 2.0)], [(1.0, 2.0)])          # world point with 2 numbers
    before = state(scene)
    with pytest.raises(RuntimeError, match="point 0 'world'"):
        bpy.ops.linepose.import_pairs(filepath=src)
    assert state(scene) == before


def test_poll_messages(synthetic_photo):
    synthetic_photo(W, H, FX, name="img")
    with pytest.raises(RuntimeError, match="No point pairs"):
        bpy.ops.linepose.remove_point_pair()
    with pytest.raises(RuntimeError, match="Enter Edit Mode"):
        bpy.ops.linepose.add_point_pair()


def test_unregister_removes_point_classes(synthetic_photo, tmp_path):
    addon_utils = import_module("addon_utils")   # (importable only once bpy is)
    photo = synthetic_photo(W, H, FX, name="img").photo
    photo.image.pack()
    _headless().add_point_pair(photo, (5.0, 6.0), (1.0, 2.0, 3.0), "a")
    path = str(tmp_path / "p.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    names = ("LINEPOSE_OT_add_point_pair", "LINEPOSE_OT_remove_point_pair", "LINEPOSE_UL_points",
             "LINEPOSE_PT_image_points", "LINEPOSE_PT_view3d_points")
    assert all(hasattr(bpy.types, n) for n in names)
    props = import_module(ADDON + ".linepose_addon.properties")
    assert props.LinePosePointPair.is_registered
    addon_utils.disable(ADDON, default_set=True)
    try:
        assert not [n for n in names if hasattr(bpy.types, n)]
        assert not props.LinePosePointPair.is_registered
        assert not _op_exists("add_point_pair") and not _op_exists("remove_point_pair")
    finally:
        addon_utils.enable(ADDON, default_set=True)
    assert all(hasattr(bpy.types, n) for n in names)
    bpy.ops.wm.open_mainfile(filepath=path)    # the data saved before comes back with the add-on
    pts = bpy.context.scene.linepose.photos[0].points
    assert len(pts) == 1 and tuple(pts[0].p2d) == (5.0, 6.0) and tuple(pts[0].p3d) == (1.0, 2.0, 3.0)


def _op_exists(name):
    try:
        getattr(bpy.ops.linepose, name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True
