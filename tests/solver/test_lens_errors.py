"""Lens requests the lines cannot answer are a specific SolverError, never a silent wrong answer; and the CLI's
lens flags refuse bad values with exit 2 and one line on stderr."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from solver import (
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    solve_pose,
)
from solver.geometry import project_points
from solver.pairs_json import PairsFile, dump_pairs
from solver.synthetic import PAPER_INTRINSICS, random_problem, random_rotation

ROOT = Path(__file__).resolve().parents[2]
LENS = (-0.2, 0.0, 0.0)


@pytest.fixture(scope="module")
def pb():
    return random_problem(np.random.default_rng(7), 12, 0.5, "general", distortion=LENS, samples=(6, 12))


def _central_scene(K, rng, n=8, m=6):
    """n lines of m points each, all within 12 % of the way from the principal point to the corners."""
    R, t = random_rotation(rng), np.array([0.0, 0.0, 10.0])
    X = rng.uniform(-0.5, 0.5, (n, 2, 3)) @ R                   # camera frame within ±0.5 m at 10 m
    s = np.linspace(0.0, 1.0, m)[None, :, None]
    pts = X[:, :1] + s * (X[:, 1:] - X[:, :1])                  # (n, m, 3)
    samples = [project_points(R, t, K, p) for p in pts]
    return samples, X, R


def test_too_few_samples_off_the_centre():
    K = PAPER_INTRINSICS.with_distortion(LENS)
    samples, X, R = _central_scene(K, np.random.default_rng(3))
    assert max(np.hypot(*(s - (K.cx, K.cy)).T).max() for s in samples) < 0.12 * 800
    for est in ("k1", "k1k2"):
        with pytest.raises(DegenerateConfigurationError, match="too few samples off the image centre"):
            solve_pose(samples, X, K.pinhole, estimate_distortion=est)
    res = solve_pose(samples, X, K)          # the same lines with the lens known solve
    assert np.degrees(np.arccos(np.clip((np.trace(res.rotation @ R.T) - 1) / 2, -1, 1))) < 0.5


def test_k1_from_two_point_chords_only(pb):
    with pytest.raises(DegenerateConfigurationError, match="two-point chords"):
        solve_pose(pb.lines_2d, pb.lines_3d, pb.K.pinhole, estimate_distortion="k1")
    with pytest.raises(DegenerateConfigurationError, match="two-point chords"):
        solve_pose([s[[0, -1]] for s in pb.samples_2d], pb.lines_3d, pb.K.pinhole, estimate_distortion="k1k2")
    # one line with samples is enough to ask; the same call with the samples solves
    res = solve_pose(pb.samples_2d, pb.lines_3d, pb.K.pinhole, estimate_distortion="k1")
    assert abs(res.intrinsics.distortion[0] - LENS[0]) < 0.02 and res.std["distortion"][0] > 0


def test_folding_coefficients_are_refused():
    with pytest.raises(InvalidInputError, match="folds the image over"):
        PAPER_INTRINSICS.with_distortion((-0.6, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match="folds the image over"):
        Intrinsics(width=1280, height=960, fx=967.74, distortion=(0.1, -0.8, 0.0))


def test_samples_beyond_the_fold_of_a_given_lens(pb):
    # a valid lens whose distorted frame ends before the photo's corner: points there have no pinhole point
    K = PAPER_INTRINSICS.with_distortion((-0.35, 0.0, 0.0))
    corner = [np.array([[5.0, 5.0], [20.0, 15.0], [35.0, 25.0]])]
    with pytest.raises(InvalidInputError, match="no pinhole point"):
        solve_pose(corner + list(pb.samples_2d[1:]), pb.lines_3d, K)


def test_known_lens_with_a_free_focal_starting_where_it_maps_not_every_point():
    """The coefficients hold at the true focal length: at a start 15 % short, k1 −0.34 has no pinhole point for
    the photo's corners, which is no error when the focal length is free."""
    pb = random_problem(np.random.default_rng(11), 14, 0.5, "general", distortion=(-0.34, 0.0, 0.0),
                        samples=(8, 15))
    K0 = pb.K.with_focal(0.85 * pb.K.fx)
    from solver.distortion import undistort
    assert not np.isfinite(undistort(K0, np.concatenate(pb.samples_2d))).all()
    res = solve_pose(pb.samples_2d, pb.lines_3d, K0, estimate_focal=True)
    assert abs(res.intrinsics.fx - pb.K.fx) < 5 and res.intrinsics.distortion == pb.K.distortion
    with pytest.raises(InvalidInputError, match="no pinhole point"):
        solve_pose(pb.samples_2d, pb.lines_3d, K0)               # with that focal length given, it is an error


@pytest.mark.parametrize("value", ["k9", "K1", "", 1, ("k1",), "k1k2k3"])
def test_bad_estimate_distortion_values(pb, value):
    with pytest.raises(InvalidInputError, match="estimate_distortion"):
        solve_pose(pb.samples_2d, pb.lines_3d, pb.K, estimate_distortion=value)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "solver", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("args, msg", [
    (["--distortion", "abc"], "K1"),
    (["--distortion", "0.1,0.2,0.3,0.4"], "1 to 3"),
    (["--distortion", "nan"], "finite"),
    (["--distortion", ""], "K1"),
    (["--estimate-distortion", "k9"], "invalid choice"),
    (["--distortion", "-0.6"], "folds the image over"),
    (["--distortion=-0.1,-0.9"], "folds the image over"),
])
def test_cli_bad_lens_values_exit_2_with_one_line(tmp_path, pb, args, msg):
    p = tmp_path / "p.json"
    dump_pairs(p, PairsFile(1280, 960, pb.lines_2d, pb.lines_3d, pb.K.pinhole, samples_2d=pb.samples_2d))
    r = run_cli("solve", p, *args)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr and re.search(msg, lines[0]), r.stderr


def test_cli_lens_flags(tmp_path, pb):
    p = tmp_path / "p.json"
    dump_pairs(p, PairsFile(1280, 960, pb.lines_2d, pb.lines_3d, pb.K.pinhole, samples_2d=pb.samples_2d))
    est = json.loads(run_cli("solve", p, "--estimate-distortion", "k1").stdout)
    assert abs(est["distortion"]["k1"] - LENS[0]) < 0.02 and est["distortion"]["model"] == "polynomial"
    assert est["std"]["distortion"][0] > 0 and est["std"]["distortion"][1:] == [0.0, 0.0]
    known = json.loads(run_cli("solve", p, "--distortion", "-0.2").stdout)
    assert known["distortion"] == {"model": "polynomial", "k1": -0.2, "k2": 0.0, "k3": 0.0}
    assert known["std"]["distortion"] is None and known["intrinsics"]["distortion"] == known["distortion"]
    assert np.allclose(known["rotation"], pb.R, atol=5e-3)
    pinhole = json.loads(run_cli("solve", p).stdout)
    assert pinhole["rms_px"] > 3 * known["rms_px"]       # the file's pinhole camera leaves the bow unexplained
