# SPDX-License-Identifier: GPL-3.0-or-later
"""examples/texture_from_photo.py end to end with the bpy wheel (a subprocess of this Python), and under
``blender --background`` when a ``blender`` executable is on PATH."""

import os
import shutil
import subprocess
import sys

import bpy
import numpy as np
import pytest
from lp_helpers import ROOT, copy_sample, load_json

SCRIPT = os.path.join(ROOT, "examples", "texture_from_photo.py")


def _args(d, tmp_path, size=96):
    return ["--object", "Building",
            "--photo", os.path.join(d, "photo.jpg"), "--pairs", os.path.join(d, "photo_pairs.json"),
            "--photo", os.path.join(d, "photo2.jpg"), "--pairs", os.path.join(d, "photo2_pairs.json"),
            "--bake-size", str(size), "--out-image", str(tmp_path / "tex.png"),
            "--mask", str(tmp_path / "mask.png"), "--save", str(tmp_path / "out.blend")]


def _check_outputs(tmp_path, d, size):
    truth = load_json(os.path.join(d, "truth.json"))
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "out.blend"))
    scene = bpy.context.scene
    assert len(scene.linepose.photos) == 2
    for photo, name in zip(scene.linepose.photos, ("photo", "photo2")):
        err = np.linalg.norm(np.array(photo.camera.matrix_world.translation)
                             - np.array(truth["cameras"][name]["camera_center"]))
        assert photo.solved and err < 0.15, err
    obj = bpy.data.objects["Building"]
    mat = obj.material_slots[0].material
    tex = [n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage"]
    assert tex and os.path.samefile(bpy.path.abspath(tex[0].image.filepath), str(tmp_path / "tex.png"))
    img = bpy.data.images.load(str(tmp_path / "mask.png"))
    assert tuple(img.size) == (size, size)
    m = np.empty(size * size * 4, np.float32)
    img.pixels.foreach_get(m)
    cover = (m.reshape(size, size, 4)[..., 0] > 0.5).mean()
    assert 0.3 < cover < 0.9, cover


@pytest.mark.usefixtures("linepose")
def test_wheel_mode_bakes_both_photos(tmp_path):
    d = copy_sample(tmp_path)
    proc = subprocess.run([sys.executable, SCRIPT, "--blend", os.path.join(d, "building.blend"),
                           *_args(d, tmp_path)], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "baked 2 photo(s) into 'Building'" in proc.stdout
    # the photos are levelled to the first one and their gains printed
    assert "leveling: photo.jpg: reference ×(1.000, 1.000, 1.000)" in proc.stdout, proc.stdout[-2000:]
    assert "leveling: photo2.jpg: ×(" in proc.stdout
    _check_outputs(tmp_path, d, 96)


@pytest.mark.usefixtures("linepose")
def test_wheel_mode_unknown_reference_exit_2(tmp_path):
    d = copy_sample(tmp_path)
    proc = subprocess.run([sys.executable, SCRIPT, "--blend", os.path.join(d, "building.blend"),
                           *_args(d, tmp_path), "--reference", "nope.jpg"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    last = [ln for ln in proc.stderr.splitlines() if ln.strip()][-1]
    assert last.startswith("texture_from_photo: error: --reference 'nope.jpg' is none of the photos"), last
    assert "Traceback" not in proc.stderr and not os.path.exists(str(tmp_path / "out.blend"))


@pytest.mark.parametrize("change, message", [
    ({"--pairs": "missing.json"}, "file not found"),
    ({"--object": "Nope"}, "no mesh object 'Nope'"),
    ({"--bake-size": "8"}, "between 16 and 16384"),
    ({"--out-image": "/nonexistent-dir/t.png"}, "output folder does not exist"),
])
def test_wheel_mode_bad_input_exit_2(tmp_path, change, message):
    d = copy_sample(tmp_path)
    args = _args(d, tmp_path)[:2] + ["--photo", os.path.join(d, "photo.jpg"),
                                    "--pairs", os.path.join(d, "photo_pairs.json")] + _args(d, tmp_path)[10:]
    for k, v in change.items():
        i = args.index(k)
        args[i + 1] = v if os.path.isabs(v) or not v.endswith(".json") else str(tmp_path / v)
    proc = subprocess.run([sys.executable, SCRIPT, "--blend", os.path.join(d, "building.blend"), *args],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines and lines[-1].startswith("texture_from_photo: error:") and message in lines[-1], lines
    assert "Traceback" not in proc.stderr
    assert not os.path.exists(str(tmp_path / "out.blend"))


@pytest.mark.skipif(shutil.which("blender") is None, reason="no blender executable on PATH")
@pytest.mark.usefixtures("linepose")
def test_blender_background_mode(tmp_path):
    d = copy_sample(tmp_path)
    proc = subprocess.run(["blender", "--background", "--factory-startup", os.path.join(d, "building.blend"),
                           "--python", SCRIPT, "--", *_args(d, tmp_path)],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    _check_outputs(tmp_path, d, 96)
