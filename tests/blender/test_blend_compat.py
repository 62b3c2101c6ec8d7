# SPDX-License-Identifier: GPL-3.0-or-later
"""The .blend files LinePose ships and writes open without a "newer Blender" warning.

``make demo`` writes its files with the oldest Blender the manifest claims and checks them with
tools/check_blend_files.py; these tests run the same commands and the same check under the Blender of this
``bpy`` (the test matrix runs them under each claimed line, the oldest included), each file opened in a fresh
process.
"""

import os
import re
import subprocess
import sys

import bpy
from lp_helpers import ROOT, SAMPLE, copy_sample

CHECK = os.path.join(ROOT, "tools", "check_blend_files.py")


def _manifest_min():
    with open(os.path.join(ROOT, "blender_manifest.toml"), encoding="utf-8") as fh:
        m = re.search(r'^blender_version_min\s*=\s*"(\d+)\.(\d+)', fh.read(), re.M)
    return int(m.group(1)), int(m.group(2))


def _check(*args):
    proc = subprocess.run([sys.executable, CHECK, *args], capture_output=True, text=True, timeout=300, check=False)
    return proc.returncode, proc.stdout + proc.stderr


def _run(script, *args):
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "examples", script), *args], capture_output=True,
                          text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_the_shipped_sample_is_written_by_the_oldest_claimed_blender():
    """It opens in every claimed Blender without a warning, and no claimed Blender is older than its writer."""
    rc, out = _check(os.path.join(SAMPLE, "building.blend"))
    assert rc == 0 and "without a warning" in out, out
    written = re.search(r"written by Blender (\d+)\.(\d+)", out)
    assert (int(written.group(1)), int(written.group(2))) <= _manifest_min(), out


def test_demo_files_open_cleanly(tmp_path):
    d = copy_sample(tmp_path)
    cam, tex = str(tmp_path / "sample_camera.blend"), str(tmp_path / "sample_textured.blend")
    _run("solve_camera.py", "--blend", os.path.join(d, "building.blend"), "--photo", os.path.join(d, "photo.jpg"),
         "--pairs", os.path.join(d, "photo_pairs.json"), "--pack-image", "--save", cam)
    _run("texture_from_photo.py", "--blend", os.path.join(d, "building.blend"), "--bake-size", "64",
         "--photo", os.path.join(d, "photo.jpg"), "--pairs", os.path.join(d, "photo_pairs.json"),
         "--out-image", str(tmp_path / "sample_texture.png"), "--save", tex)
    for args in ([cam, "--camera"], [tex, "--camera", "--baked", "Building"]):
        rc, out = _check(*args)
        assert rc == 0 and f"opens in Blender {bpy.app.version_string} without a warning" in out, out


def _newer_copy(src, dst):
    """An uncompressed copy of ``src`` whose header says it was written by Blender 9.99."""
    import zstandard

    with open(src, "rb") as fh:
        data = fh.read()
    if data.startswith(b"\x28\xb5\x2f\xfd"):
        data = zstandard.ZstdDecompressor().stream_reader(data).read()
    m = re.match(rb"BLENDER[-_]v\d{3}", data)
    assert m, data[:16]
    with open(dst, "wb") as fh:
        fh.write(data[:m.end() - 3] + b"999" + data[m.end():])


def test_the_check_finds_a_newer_file(tmp_path):
    newer = str(tmp_path / "newer.blend")
    _newer_copy(os.path.join(SAMPLE, "building.blend"), newer)
    rc, out = _check(newer)
    assert rc == 1 and "written by Blender 9.99, newer than" in out, out


def test_the_check_finds_a_missing_image(tmp_path):
    d = copy_sample(tmp_path)
    out_blend = str(tmp_path / "cam.blend")
    _run("solve_camera.py", "--blend", os.path.join(d, "building.blend"), "--photo", os.path.join(d, "photo.jpg"),
         "--pairs", os.path.join(d, "photo_pairs.json"), "--save", out_blend)     # the photo is not packed
    os.remove(os.path.join(d, "photo.jpg"))
    rc, out = _check(out_blend, "--camera")
    assert rc == 1 and "image 'photo.jpg' has no pixels" in out, out
