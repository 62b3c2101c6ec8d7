# SPDX-License-Identifier: GPL-3.0-or-later
"""examples/solve_camera.py end to end: with the bpy wheel (a subprocess of this Python) and, when a
``blender`` executable is on PATH, as ``blender --background SCENE --python ... -- ...``."""

import os
import shutil
import subprocess
import sys

import bpy
import numpy as np
import pytest
from lp_helpers import ROOT, copy_sample, load_json

SCRIPT = os.path.join(ROOT, "examples", "solve_camera.py")


def _check_saved(path, truth):
    bpy.ops.wm.open_mainfile(filepath=path)
    scene = bpy.context.scene
    cam = scene.camera
    assert cam is not None and cam.type == 'CAMERA'
    photo = scene.linepose.photos[0]
    assert photo.camera == cam and photo.solved and len(photo.pairs) == truth["n_pairs"]
    err = np.linalg.norm(np.array(cam.matrix_world.translation) - np.array(truth["camera_center"]))
    assert err < 0.15, err
    assert (scene.render.resolution_x, scene.render.resolution_y) == tuple(photo.image.size)
    return err


@pytest.mark.parametrize("extra, how", [
    ([], "installed linepose-0.1.0.zip as bl_ext.user_default.linepose"),
    (["--from-repo"], "registered from the source tree"),
])
@pytest.mark.usefixtures("linepose")
def test_wheel_mode_saves_the_active_camera(tmp_path, extra, how):
    d = copy_sample(tmp_path)
    truth = load_json(os.path.join(d, "truth.json"))["cameras"]["photo"]
    out = os.path.join(str(tmp_path), "out.blend")
    proc = subprocess.run([sys.executable, SCRIPT, "--blend", os.path.join(d, "building.blend"),
                           "--photo", os.path.join(d, "photo.jpg"), "--pairs", os.path.join(d, "photo_pairs.json"),
                           "--save", out, *extra], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert f"saved: {out}" in proc.stdout
    assert how in proc.stdout
    err = _check_saved(out, truth)
    print(f"\n[solve_camera.py] camera centre error {err:.3f} m")


@pytest.mark.parametrize("args, message", [
    (["--photo", "nope.jpg"], "photo not found"),
    (["--pairs", "bad.json"], "not valid JSON"),
    (["--focal-mm", "-3"], "must be positive"),
])
def test_wheel_mode_bad_input_exit_2(tmp_path, args, message):
    d = copy_sample(tmp_path)
    with open(os.path.join(str(tmp_path), "bad.json"), "w") as fh:
        fh.write("{oops")
    base = {"--blend": os.path.join(d, "building.blend"), "--photo": os.path.join(d, "photo.jpg"),
            "--pairs": os.path.join(d, "photo_pairs.json"), "--save": os.path.join(str(tmp_path), "o.blend")}
    for k, v in zip(args[::2], args[1::2], strict=True):
        base[k] = v if os.path.isabs(v) or k != "--pairs" else os.path.join(str(tmp_path), v)
    argv = [x for kv in base.items() for x in kv]
    proc = subprocess.run([sys.executable, SCRIPT, *argv], capture_output=True, text=True, timeout=300,
                          check=False, cwd=str(tmp_path))
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not os.path.exists(base["--save"])


@pytest.mark.skipif(shutil.which("blender") is None, reason="no blender executable on PATH")
@pytest.mark.usefixtures("linepose")
def test_blender_background_mode(tmp_path):
    d = copy_sample(tmp_path)
    truth = load_json(os.path.join(d, "truth.json"))["cameras"]["photo"]
    out = os.path.join(str(tmp_path), "out.blend")
    proc = subprocess.run(["blender", "--background", "--factory-startup", "--python", SCRIPT, "--",
                           "--photo", os.path.join(d, "photo.jpg"), "--pairs", os.path.join(d, "photo_pairs.json"),
                           "--save", out], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    _check_saved(out, truth)
