"""linepose-pairs files: version 1 loads as before and is still written when nothing needs version 2; version 2
(lines with more image points, a lens with distortion) round-trips bit-exact."""

import json
from pathlib import Path

import numpy as np
import pytest

from solver import solve_pose
from solver.pairs_json import FORMAT, FORMAT_2, PairsFile, dump_pairs, load_pairs, pairs_from_dict, pairs_to_dict
from solver.synthetic import random_problem

ROOT = Path(__file__).resolve().parents[2]
V1_FILES = sorted((ROOT / "examples" / "sample").glob("*_pairs.json"))
V2_FILES = sorted((ROOT / "examples" / "real" / "chessboard").glob("*_pairs.json"))


@pytest.mark.parametrize("path", V1_FILES, ids=lambda p: p.name)
def test_version_1_files_load_as_before_and_are_written_unchanged(path):
    d = json.loads(path.read_text(encoding="utf-8"))
    assert d["format"] == FORMAT == "linepose-pairs/1"
    pf = load_pairs(path)
    assert pf.samples_2d is None and pf.lines is pf.lines_2d
    assert np.array_equal(pf.lines_2d, np.array([p["image"] for p in d["pairs"]]))
    assert np.array_equal(pf.lines_3d, np.array([p["world"] for p in d["pairs"]]))
    assert not pf.intrinsics.has_distortion and pf.intrinsics.fx == d["intrinsics"]["fx"]
    assert pairs_to_dict(pf) == d                    # still version 1, every number as it was


def test_a_minimal_version_1_file_without_intrinsics():
    d = {"format": "linepose-pairs/1", "image": {"width": 640, "height": 480},
         "pairs": [{"image": [[1, 2], [3.5, 4]], "world": [[0, 0, 0], [1, 0, 0]]}]}
    pf = pairs_from_dict(d)
    assert pf.intrinsics is None and pf.samples_2d is None and pf.lines_2d.shape == (1, 2, 2)
    assert pairs_to_dict(pf) == d


def _v2(seed, distortion=True, samples=True):
    rng = np.random.default_rng(seed)
    pb = random_problem(rng, 9, 0.7, "general", distortion=(-0.2371234567891, 0.0312345678912, -0.004) if
                        distortion else None, samples=(2, 14) if samples else None, n_points=3)
    return pb, PairsFile(pb.K.width, pb.K.height, pb.lines_2d, pb.lines_3d, pb.K, "photos/p.jpg", pb.points_2d,
                         pb.points_3d, samples_2d=pb.samples_2d)


@pytest.mark.parametrize("distortion, samples", [(True, True), (True, False), (False, True)])
def test_version_2_round_trips_bit_exact(tmp_path, distortion, samples):
    pb, pf = _v2(5, distortion, samples)
    dump_pairs(tmp_path / "a.json", pf)
    d = json.loads((tmp_path / "a.json").read_text(encoding="utf-8"))
    assert d["format"] == FORMAT_2 == "linepose-pairs/2"
    assert ("distortion" in d["intrinsics"]) == distortion
    back = load_pairs(tmp_path / "a.json")
    assert back.intrinsics == pb.K and back.intrinsics.distortion == pb.K.distortion
    assert np.array_equal(back.lines_2d, pb.lines_2d) and np.array_equal(back.lines_3d, pb.lines_3d)
    assert np.array_equal(back.points_2d, pb.points_2d) and np.array_equal(back.points_3d, pb.points_3d)
    if samples:
        assert len(back.samples_2d) == len(pb.samples_2d)
        assert all(np.array_equal(a, b) for a, b in zip(back.samples_2d, pb.samples_2d))
        assert {len(a) for a in back.samples_2d} > {2}          # lines of 2 and of more points
    else:
        assert back.samples_2d is None
    dump_pairs(tmp_path / "b.json", back)
    assert (tmp_path / "b.json").read_bytes() == (tmp_path / "a.json").read_bytes()
    r1 = solve_pose(pf.lines, pf.lines_3d, pf.intrinsics)
    r2 = solve_pose(back.lines, back.lines_3d, back.intrinsics)
    assert np.array_equal(r1.rotation, r2.rotation)


def test_a_file_needing_neither_addition_is_written_as_version_1():
    pb, pf = _v2(6, distortion=False, samples=False)
    assert pairs_to_dict(pf)["format"] == FORMAT
    two_point = PairsFile(pf.width, pf.height, pf.lines_2d, pf.lines_3d, pf.intrinsics,
                          samples_2d=[a[[0, -1]] for a in _v2(6)[0].samples_2d])
    assert pairs_to_dict(two_point)["format"] == FORMAT


@pytest.mark.parametrize("path", V2_FILES, ids=lambda p: p.name)
def test_the_real_photos_files_are_version_2_and_re_export_unchanged(path):
    d = json.loads(path.read_text(encoding="utf-8"))
    pf = load_pairs(path)
    assert d["format"] == FORMAT_2 and pf.samples_2d is not None
    assert pairs_to_dict(pf) == d
