# SPDX-License-Identifier: GPL-3.0-or-later
"""The headless scripts with a distorting lens (issue 10): examples/solve_camera.py uses the pairs file's
distortion by default, ``--distortion`` overrides it, ``--estimate-distortion`` estimates it; bad values exit 2
with one line on stderr (texture_from_photo.py shares the options, examples/lens_options.py)."""

import importlib
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest
from lp_helpers import ROOT, copy_sample

SOLVE = os.path.join(ROOT, "examples", "solve_camera.py")
TEXTURE = os.path.join(ROOT, "examples", "texture_from_photo.py")
K_TRUE = (-0.18, 0.03, 0.0)


def _distorted_pairs(linepose, tmp_path, k_in_file):
    """A blank 800 x 600 photo and its pairs file (samples along curved edges of a K_TRUE lens; the file says
    ``k_in_file``); (photo path, pairs path, true camera centre)."""
    solver = linepose.solver
    synthetic = importlib.import_module(solver.__name__ + ".synthetic")
    pairs_json = importlib.import_module(solver.__name__ + ".pairs_json")
    K = solver.Intrinsics(width=800, height=600, fx=640.0)
    prob = synthetic.random_problem(np.random.default_rng(7), 14, sigma=0.0, K=K, distortion=K_TRUE,
                                    samples=(8, 12), kind="parallel3")
    img = bpy.data.images.new("lensphoto", 800, 600)
    photo = str(tmp_path / "lens.png")
    img.filepath_raw, img.file_format = photo, 'PNG'
    img.save()
    Kf = K.with_distortion(k_in_file) if any(k_in_file) else K
    pairs = str(tmp_path / "lens_pairs.json")
    pairs_json.dump_pairs(pairs, pairs_json.PairsFile(width=800, height=600, lines_2d=prob.lines_2d,
                                                      lines_3d=prob.lines_3d, intrinsics=Kf, image_path="lens.png",
                                                      samples_2d=prob.samples_2d))
    return photo, pairs, -prob.R.T @ prob.t


def _run(script, tmp_path, *argv):
    return subprocess.run([sys.executable, script, *argv], capture_output=True, text=True, timeout=300,
                          check=False, cwd=str(tmp_path))


@pytest.mark.parametrize("k_in_file, extra, estimated", [
    (K_TRUE, [], False),                                        # the file's lens, used by default
    ((0.0, 0.0, 0.0), ["--distortion=-0.18,0.03"], False),   # the command line's
    ((0.0, 0.0, 0.0), ["--distortion", "0,0.03", "--estimate-distortion", "k1"], True),
])
def test_solve_camera_with_a_lens(linepose, tmp_path, k_in_file, extra, estimated):
    d = copy_sample(tmp_path)
    photo, pairs, C = _distorted_pairs(linepose, tmp_path, k_in_file)
    out = str(tmp_path / "out.blend")
    proc = _run(SOLVE, tmp_path, "--blend", os.path.join(d, "building.blend"), "--photo", photo, "--pairs", pairs,
                "--save", out, *extra)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "lens k1 -0.18" in proc.stdout and ("±" in proc.stdout) == estimated, proc.stdout
    bpy.ops.wm.open_mainfile(filepath=out)
    ph = bpy.context.scene.linepose.photos[0]
    assert ph.solved and ph.rms_px < 1e-3
    assert (ph.solved_k1, ph.solved_k2) == pytest.approx(K_TRUE[:2], abs=1e-6)
    assert (ph.std_k1 > 0) == estimated and ph.estimate_distortion == ('K1' if estimated else 'NONE')
    cam = bpy.context.scene.camera
    assert np.linalg.norm(np.array(cam.matrix_world.translation) - C) < 1e-4
    assert [b.source for b in cam.data.background_images] == ['MOVIE_CLIP']


@pytest.mark.parametrize("script", [SOLVE, TEXTURE])
@pytest.mark.parametrize("args, message", [
    (["--distortion", "a,b"], "K1[,K2[,K3]]"),
    (["--distortion", "0.1,0,0,0.2"], "1 to 3 coefficients"),
    (["--distortion", "nan"], "finite"),
    (["--estimate-distortion", "k2"], "invalid choice"),
])
def test_bad_lens_values_exit_2(tmp_path, script, args, message):
    d = copy_sample(tmp_path)
    out = str(tmp_path / "o.blend")
    proc = _run(script, tmp_path, "--blend", os.path.join(d, "building.blend"), "--photo",
                os.path.join(d, "photo.jpg"), "--pairs", os.path.join(d, "photo_pairs.json"), "--save", out, *args)
    assert proc.returncode == 2, proc.stdout[-1000:] + proc.stderr[-1000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not os.path.exists(out)


def test_folding_lens_exit_2(linepose, tmp_path):
    """Coefficients that fold the photo over inside the frame: one line naming the radius, nothing saved."""
    d = copy_sample(tmp_path)
    photo, pairs, _C = _distorted_pairs(linepose, tmp_path, K_TRUE)
    out = str(tmp_path / "o.blend")
    proc = _run(SOLVE, tmp_path, "--blend", os.path.join(d, "building.blend"), "--photo", photo, "--pairs", pairs,
                "--save", out, "--distortion", "-0.9")
    assert proc.returncode == 2, proc.stdout[-1000:] + proc.stderr[-1000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "folds the image over" in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not os.path.exists(out)
