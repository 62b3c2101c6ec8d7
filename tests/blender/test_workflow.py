# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole photo workflow on the shipped sample, in background mode, through the operators.

2D lines are data here (the sample's pairs file), 3D lines come from selecting the Building's mesh edges in
Edit Mode and running ``linepose.add_lines_3d``; the truth (examples/sample/truth.json, written by
examples/make_sample.py and never read by the add-on) checks the solved camera.
"""

import os

import bpy
import numpy as np
from lp_helpers import enter_edit_mode, load_json, rna_snapshot, select_edges_on_segments


def _workflow(d, photo_key="photo"):
    """On the open sample in folder ``d``: add the photo, pick the 3D lines in Edit Mode, pair, solve."""
    truth = load_json(os.path.join(d, "truth.json"))["cameras"][photo_key]
    pairs = load_json(os.path.join(d, truth["pairs"]))["pairs"]
    scene = bpy.context.scene
    assert scene.camera is None  # the sample does not carry the camera it was rendered with

    assert bpy.ops.linepose.add_photo(filepath=os.path.join(d, truth["photo"])) == {'FINISHED'}
    settings = scene.linepose
    photo = settings.photos[settings.active_photo_index]
    photo.focal_unit = 'MM'
    photo.focal_mm = truth["lens_mm"]
    photo.sensor_width_mm = truth["sensor_width_mm"]

    building = bpy.data.objects[load_json(os.path.join(d, "truth.json"))["object"]]
    enter_edit_mode(building)
    for k, p in enumerate(pairs):
        line = photo.lines_2d.add()
        line.uid = k + 1
        line.p1, line.p2 = p["image"]
        photo.active_line_2d_index = k
        assert select_edges_on_segments(building, [p["world"]]) >= 1
        assert bpy.ops.linepose.add_lines_3d() == {'FINISHED'}
        assert len(photo.lines_3d) == k + 1
        l3 = photo.lines_3d[photo.active_line_3d_index]
        got, want = np.array([l3.p1, l3.p2]), np.array(p["world"])
        assert np.allclose(got, want, atol=1e-5) or np.allclose(got[::-1], want, atol=1e-5), (got, want)
        assert bpy.ops.linepose.pair() == {'FINISHED'}
    bpy.ops.object.mode_set(mode='OBJECT')
    assert len(photo.pairs) == len(pairs)

    assert bpy.ops.linepose.solve() == {'FINISHED'}
    return d, truth, scene, photo


def test_sample_workflow_solves_the_true_camera(sample):
    d, truth, scene, photo = _workflow(sample)
    assert photo.solved and photo.n_inliers == len(photo.pairs)
    assert photo.rms_px < 2.0 * truth["noise_px"] + 0.2
    assert all(p.inlier and p.residual_px > 0 for p in photo.pairs)
    cam = photo.camera
    assert cam is not None and scene.camera == cam
    C = np.array(cam.matrix_world.translation)
    err_c = np.linalg.norm(C - np.array(truth["camera_center"]))
    M_true = np.array(truth["matrix_world"])
    R_err = np.array(cam.matrix_world.to_3x3()) @ M_true[:3, :3].T
    ang = np.degrees(np.arccos(np.clip((np.trace(R_err) - 1) / 2, -1, 1)))
    print(f"\n[workflow] camera centre error {err_c:.3f} m, rotation error {ang:.3f} deg, rms {photo.rms_px:.3f} px")
    assert err_c < 0.15 and ang < 0.3
    assert (scene.render.resolution_x, scene.render.resolution_y) == (truth["intrinsics"]["width"],
                                                                      truth["intrinsics"]["height"])
    assert abs(cam.data.lens - truth["lens_mm"]) < 1e-4
    assert cam.data.background_images[0].image == photo.image and cam.data.show_background_images


def test_save_reload_keeps_everything(sample, tmp_path):
    d, truth, scene, photo = _workflow(sample)
    # a second photo with its own camera
    assert bpy.ops.linepose.import_pairs(filepath=os.path.join(d, "photo2_pairs.json"), new_photo=True) == {'FINISHED'}
    photo2 = scene.linepose.photos[1]
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    assert photo2.camera is not None and photo2.camera != scene.linepose.photos[0].camera
    before = rna_snapshot(scene.linepose)
    path = os.path.join(str(tmp_path), "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(bpy.context.scene.linepose.photos) == 0
    bpy.ops.wm.open_mainfile(filepath=path)
    after = rna_snapshot(bpy.context.scene.linepose)
    assert after == before
    photos = bpy.context.scene.linepose.photos
    n = truth["n_pairs"]
    assert len(photos) == 2 and len(photos[0].lines_2d) == len(photos[0].lines_3d) == len(photos[0].pairs) == n
    assert photos[0].camera.name != photos[1].camera.name
    assert all(p.solved for p in photos)


def test_export_then_import_round_trip(sample, tmp_path):
    d, truth, scene, photo = _workflow(sample)
    out = os.path.join(str(tmp_path), "exported.json")
    assert bpy.ops.linepose.export_pairs(filepath=out) == {'FINISHED'}
    data = load_json(out)
    assert data["format"] == "linepose-pairs/1" and len(data["pairs"]) == truth["n_pairs"]
    assert os.path.normpath(os.path.join(os.path.dirname(out), data["image"]["path"])) == \
        os.path.normpath(os.path.join(d, "photo.jpg"))
    assert abs(data["intrinsics"]["fx"] - truth["intrinsics"]["fx"]) < 1e-3
    assert bpy.ops.linepose.import_pairs(filepath=out, new_photo=True) == {'FINISHED'}
    a, b = scene.linepose.photos
    assert b.image == a.image  # the already loaded image is reused
    for la, lb in zip(a.lines_2d, b.lines_2d, strict=True):
        np.testing.assert_allclose(la.p1, lb.p1, atol=1e-4)
    for la, lb in zip(a.lines_3d, b.lines_3d, strict=True):
        np.testing.assert_allclose(la.p2, lb.p2, atol=1e-5)
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    np.testing.assert_allclose(b.rotation, a.rotation, atol=1e-5)
    np.testing.assert_allclose(b.translation, a.translation, atol=1e-4)
