# SPDX-License-Identifier: GPL-3.0-or-later
"""Photos, pairs, focal estimation and look-through through the operators."""

import os

import bpy
import numpy as np
import pytest
from lp_helpers import load_json


def test_pair_repair_and_unpair(scene):
    img = bpy.data.images.new("img", 64, 48)
    bpy.ops.linepose.add_photo_from_image(image=img.name)
    photo = scene.linepose.photos[0]
    for i in range(3):
        a, b = photo.lines_2d.add(), photo.lines_3d.add()
        a.uid = b.uid = i + 1
        a.p1, a.p2, b.p1, b.p2 = (1, 1), (20, 30 + i), (0, 0, i), (1, 0, i)
    photo.active_line_2d_index, photo.active_line_3d_index = 0, 0
    bpy.ops.linepose.pair()
    photo.active_line_3d_index = 2
    bpy.ops.linepose.pair()  # the same 2D line: re-paired, not duplicated
    assert [(p.line_2d_uid, p.line_3d_uid) for p in photo.pairs] == [(1, 3)]
    photo.active_line_2d_index = 1
    bpy.ops.linepose.pair()  # a second 2D line on the same 3D line is fine
    assert [(p.line_2d_uid, p.line_3d_uid) for p in photo.pairs] == [(1, 3), (2, 3)]
    photo.active_pair_index = 0
    assert bpy.ops.linepose.unpair() == {'FINISHED'}
    assert [(p.line_2d_uid, p.line_3d_uid) for p in photo.pairs] == [(2, 3)]
    assert len(photo.lines_2d) == len(photo.lines_3d) == 3
    assert bpy.ops.linepose.remove_line_2d.poll()
    photo.active_line_2d_index = 1
    assert bpy.ops.linepose.remove_line_2d() == {'FINISHED'}
    assert len(photo.pairs) == 0 and [ln.uid for ln in photo.lines_2d] == [1, 3]


def test_several_photos_each_with_its_camera_and_look_through(scene, synthetic_photo):
    synthetic_photo(320, 240, 300.0, n_lines=12, seed=1, name="land")
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    synthetic_photo(240, 320, 280.0, n_lines=12, seed=2, name="port")
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    settings = scene.linepose
    p1, p2 = settings.photos  # (fresh references: adding to a collection may move its items)
    assert p1.camera and p2.camera and p1.camera != p2.camera
    assert scene.camera == p2.camera and scene.render.resolution_x == 240
    settings.active_photo_index = 0
    assert bpy.ops.linepose.look_through() == {'FINISHED'}
    assert scene.camera == p1.camera
    assert (scene.render.resolution_x, scene.render.resolution_y) == (320, 240)
    assert p1.camera.data.sensor_fit == 'HORIZONTAL' and p2.camera.data.sensor_fit == 'VERTICAL'
    # removing a photo keeps its camera object and moves the active index
    assert bpy.ops.linepose.remove_photo() == {'FINISHED'}
    assert len(settings.photos) == 1 and settings.photos[0].name == "port"
    assert bpy.data.objects.get("LinePose land") is not None


def test_estimate_focal_on_the_sample(sample):
    d = sample
    truth = load_json(os.path.join(d, "truth.json"))["cameras"]["photo2"]
    scene = bpy.context.scene
    bpy.ops.linepose.add_photo(filepath=os.path.join(d, truth["photo"]))
    photo = scene.linepose.photos[0]
    bpy.ops.linepose.import_pairs(filepath=os.path.join(d, truth["pairs"]))
    f_true = truth["intrinsics"]["fx"]
    photo.focal_unit, photo.focal_px = 'PX', 0.7 * f_true  # a poor guess
    photo.estimate_focal = True
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    err = abs(photo.solved_fx - f_true) / f_true
    print(f"\n[estimate focal] photo2: f {photo.solved_fx:.2f} px (true {f_true}), σ {photo.std_focal:.2f} px, "
          f"rms {photo.rms_px:.3f} px")
    assert err < 0.01 and photo.std_focal > 0
    cam = photo.camera
    assert cam.data.lens == pytest.approx(photo.solved_fx * cam.data.sensor_width / max(photo.image.size), rel=1e-5)
    C = np.array(cam.matrix_world.translation)
    assert np.linalg.norm(C - np.array(truth["camera_center"])) < 0.2
