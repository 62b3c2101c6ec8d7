# SPDX-License-Identifier: GPL-3.0-or-later
"""examples/solve_camera.py and texture_from_photo.py with --auto-pairs / --initial-camera / --export-pairs
(bpy wheel, subprocesses of this Python): from 4 of the sample's pairs, and from a camera placed by hand 5° and
about a tenth of the distance off; the exported pairs file reads back; bad input exits 2 with one line."""

import json
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest
from lp_helpers import ROOT, copy_sample, load_json

SOLVE = os.path.join(ROOT, "examples", "solve_camera.py")
TEXTURE = os.path.join(ROOT, "examples", "texture_from_photo.py")


def _four_pairs(d, tmp_path):
    doc = load_json(os.path.join(d, "photo_pairs.json"))
    doc["pairs"] = [doc["pairs"][i] for i in (64, 12, 7, 63)]
    path = os.path.join(str(tmp_path), "four.json")
    with open(path, "w") as fh:
        json.dump(doc, fh)
    return path


def _rough_blend(d, tmp_path, linepose):
    """building.blend with a camera object 'Rough' 5° and (0.8, −0.7, 0.5) m off the true one."""
    truth = load_json(os.path.join(d, "truth.json"))["cameras"]["photo"]
    so3 = __import__(linepose.__name__ + ".solver.geometry", fromlist=["so3_exp"]).so3_exp
    from mathutils import Matrix

    bpy.ops.wm.open_mainfile(filepath=os.path.join(d, "building.blend"))
    axis = np.array([0.2, 0.9, -0.3]) / np.linalg.norm([0.2, 0.9, -0.3])
    R = so3(np.radians(5.0) * axis) @ np.array(truth["rotation"])
    M = np.eye(4)
    M[:3, :3] = R.T @ np.diag([1.0, -1.0, -1.0])
    M[:3, 3] = np.array(truth["camera_center"]) + [0.8, -0.7, 0.5]
    cam = bpy.data.objects.new("Rough", bpy.data.cameras.new("Rough"))
    cam.data.lens, cam.data.sensor_width = truth["lens_mm"], 36.0
    bpy.context.scene.collection.objects.link(cam)
    cam.matrix_world = Matrix(M.tolist())
    path = os.path.join(str(tmp_path), "rough.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path, truth


def _run(args):
    return subprocess.run([sys.executable, *args, "--from-repo"], capture_output=True, text=True, timeout=300,
                          check=False)


def _exported(path):
    doc = load_json(path)
    assert doc["format"].startswith("linepose-pairs/")
    return len(doc["pairs"])


@pytest.mark.usefixtures("linepose")
def test_solve_camera_auto_pairs_from_four(tmp_path):
    d = copy_sample(tmp_path)
    out, exp = os.path.join(str(tmp_path), "a.blend"), os.path.join(str(tmp_path), "a.json")
    proc = _run([SOLVE, "--blend", os.path.join(d, "building.blend"), "--photo", os.path.join(d, "photo.jpg"),
                 "--pairs", _four_pairs(d, tmp_path), "--auto-pairs", "--model", "Building", "--export-pairs", exp,
                 "--save", out])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "auto pairs:" in proc.stdout
    assert _exported(exp) >= 44
    bpy.ops.wm.open_mainfile(filepath=out)
    photo = bpy.context.scene.linepose.photos[0]
    truth = load_json(os.path.join(d, "truth.json"))["cameras"]["photo"]
    err = np.linalg.norm(np.array(photo.camera.matrix_world.translation) - truth["camera_center"])
    assert err < 0.02, err


def test_scripts_from_a_rough_camera(tmp_path, linepose):
    d = copy_sample(tmp_path)
    blend, truth = _rough_blend(d, tmp_path, linepose)
    out, exp = os.path.join(str(tmp_path), "r.blend"), os.path.join(str(tmp_path), "r.json")
    proc = _run([SOLVE, "--blend", blend, "--photo", os.path.join(d, "photo.jpg"), "--auto-pairs",
                 "--initial-camera", "Rough", "--model", "Building", "--export-pairs", exp, "--save", out])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "aligned from the camera" in proc.stdout
    assert _exported(exp) >= 40
    bpy.ops.wm.open_mainfile(filepath=out)
    cam = bpy.data.objects["Rough"]
    assert np.linalg.norm(np.array(cam.matrix_world.translation) - truth["camera_center"]) < 0.02
    tex = os.path.join(str(tmp_path), "t.blend")
    proc = _run([TEXTURE, "--blend", blend, "--photo", os.path.join(d, "photo.jpg"), "--auto-pairs",
                 "--initial-camera", "Rough", "--bake-size", "128", "--save", tex])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "auto pairs:" in proc.stdout and f"saved: {tex}" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--initial-camera", "Rough"], "--initial-camera needs --auto-pairs"),
    (["--auto-pairs", "--initial-camera", "Nope"], "no camera object 'Nope'"),
    ([], "give --pairs, or --auto-pairs with --initial-camera"),
])
def test_bad_input_exit_2(tmp_path, args, message):
    d = copy_sample(tmp_path)
    proc = _run([SOLVE, "--blend", os.path.join(d, "building.blend"), "--photo", os.path.join(d, "photo.jpg"),
                 "--save", os.path.join(str(tmp_path), "o.blend"), *args])
    assert proc.returncode == 2
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
