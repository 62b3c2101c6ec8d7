"""`python -m solver solve` and the linepose-pairs/1 format."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from solver import PairsFileError, solve_pose
from solver.pairs_json import PairsFile, dump_pairs, load_pairs
from solver.synthetic import random_problem

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "solver", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


def write_problem(path, n=10, intrinsics=True, seed=0, outliers=0.0):
    pb = random_problem(np.random.default_rng(seed), n, 0.5, "general", outlier_ratio=outliers)
    dump_pairs(path, PairsFile(pb.K.width, pb.K.height, pb.lines_2d, pb.lines_3d,
                               pb.K if intrinsics else None, "photo.jpg"))
    return pb


def test_cli_solves_a_good_file(tmp_path):
    pb = write_problem(tmp_path / "p.json")
    r = run_cli("solve", tmp_path / "p.json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("rotation", "translation", "camera_center", "intrinsics", "residuals_px", "inliers", "rms_px",
                "iterations", "std", "opk_deg", "method"):
        assert key in out
    assert np.allclose(np.array(out["rotation"]), pb.R, atol=1e-2)
    assert set(out["intrinsics"]) == {"fx", "fy", "cx", "cy", "width", "height", "distortion"}
    assert out["intrinsics"]["distortion"] == {"model": "polynomial", "k1": 0.0, "k2": 0.0, "k3": 0.0}
    assert len(out["residuals_px"]) == 10 and all(out["inliers"])


def test_cli_options(tmp_path):
    pb = write_problem(tmp_path / "p.json", n=16, outliers=0.25)
    r = run_cli("solve", tmp_path / "p.json", "--threshold", "5")
    out = json.loads(r.stdout)
    assert out["inliers"] == pb.inliers.tolist()
    r = run_cli("solve", tmp_path / "p.json", "--no-robust")
    assert all(json.loads(r.stdout)["inliers"])
    write_problem(tmp_path / "q.json", n=12)
    r = run_cli("solve", tmp_path / "q.json", "--estimate-focal")
    out = json.loads(r.stdout)
    assert abs(out["intrinsics"]["fx"] - 967.74) < 20 and out["std"]["focal_px"] > 0


def test_cli_without_intrinsics_estimates_focal(tmp_path):
    write_problem(tmp_path / "p.json", n=12, intrinsics=False)
    r = run_cli("solve", tmp_path / "p.json")
    assert r.returncode == 0, r.stderr
    assert abs(json.loads(r.stdout)["intrinsics"]["fx"] - 967.74) < 20


@pytest.mark.parametrize("content, msg", [
    (None, "cannot read pairs file"),
    ("{not json", "not valid JSON"),
    ('{"format": "other"}', "format"),
    ('{"format": "linepose-pairs/1", "image": {"width": 10}, "pairs": []}', "width and height"),
    ('{"format": "linepose-pairs/1", "image": {"width": 10, "height": 10}, "pairs": [{"image": [[1, 2]],'
     ' "world": [[0, 0, 0], [1, 1, 1]]}]}', r"pair 0 'image'"),
    ('{"format": "linepose-pairs/1", "image": {"width": 10, "height": 10}, "intrinsics": {"fx": -1},'
     ' "pairs": []}', "bad intrinsics"),
    ('{"format": "linepose-pairs/1", "image": {"width": 10, "height": 10}, "intrinsics": {"fx": 10},'
     ' "pairs": [{"image": [[1, 2], [3, 4]], "world": [[0, 0, 0], [1, 1, NaN]]}]}', "not allowed|NaN"),
])
def test_cli_bad_files_exit_2_with_one_line(tmp_path, content, msg):
    p = tmp_path / "bad.json"
    if content is not None:
        p.write_text(content)
    r = run_cli("solve", p)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    import re
    assert re.search(msg, lines[0]), lines[0]
    with pytest.raises(PairsFileError):
        load_pairs(p)


def test_cli_solver_errors_exit_2(tmp_path):
    write_problem(tmp_path / "few.json", n=3)
    r = run_cli("solve", tmp_path / "few.json")
    assert r.returncode == 2 and "at least 4 pairs" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    pb = write_problem(tmp_path / "par.json", n=8)
    d = json.loads((tmp_path / "par.json").read_text())
    for i, p in enumerate(d["pairs"]):
        p["world"] = [[i, 0, 10], [i, 1, 10]]
    (tmp_path / "par.json").write_text(json.dumps(d))
    r = run_cli("solve", tmp_path / "par.json")
    assert r.returncode == 2 and "parallel" in r.stderr
    r = run_cli("solve")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert pb is not None


def test_pairs_round_trip(tmp_path):
    pb = random_problem(np.random.default_rng(4), 6, 0.5, "general", n_points=2)
    pf = PairsFile(1280, 960, pb.lines_2d, pb.lines_3d, pb.K, "photos/a.jpg", pb.points_2d, pb.points_3d)
    dump_pairs(tmp_path / "a.json", pf)
    back = load_pairs(tmp_path / "a.json")
    assert back.image_path == "photos/a.jpg" and back.intrinsics == pb.K
    for a, b in ((back.lines_2d, pb.lines_2d), (back.lines_3d, pb.lines_3d), (back.points_2d, pb.points_2d),
                 (back.points_3d, pb.points_3d)):
        assert np.array_equal(a, b)  # exact: JSON floats round-trip
    r1 = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
    r2 = solve_pose(back.lines_2d, back.lines_3d, back.intrinsics)
    assert np.array_equal(r1.rotation, r2.rotation)
