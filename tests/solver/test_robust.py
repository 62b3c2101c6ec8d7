"""Wrong pairs, the fast path, cheirality on coplanar scenes."""

import numpy as np

from solver import solve_pose
from solver.geometry import depths, rotation_angle_deg
from solver.synthetic import random_problem


def test_wrong_pairs_are_found_and_excluded():
    rng = np.random.default_rng(1)
    for _ in range(10):
        pb = random_problem(rng, 20, 1.0, "general", outlier_ratio=0.3)
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        assert rotation_angle_deg(res.rotation, pb.R) < 1.0
        assert np.array_equal(res.inliers, pb.inliers)
        assert res.method.startswith("ransac")
        assert np.all(res.residuals_px[~pb.inliers] > 4.0)


def test_fast_path_has_no_sampling_when_every_pair_fits():
    rng = np.random.default_rng(2)
    pb = random_problem(rng, 12, 1.0, "general")
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
    assert not res.method.startswith("ransac")
    assert res.inliers.all()


def test_not_robust_keeps_every_pair():
    rng = np.random.default_rng(3)
    pb = random_problem(rng, 20, 1.0, "general", outlier_ratio=0.2)
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, robust=False)
    assert res.inliers.all()


def test_coplanar_never_returns_the_pose_behind_the_plane():
    rng = np.random.default_rng(4)
    for kind in ("coplanar", "coplanar-grid"):
        for _ in range(30):
            pb = random_problem(rng, 8, 1.0, kind)
            res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
            assert np.all(depths(res.rotation, res.translation, pb.lines_3d.reshape(-1, 3)) > 0)
            assert rotation_angle_deg(res.rotation, pb.R) < 5.0


def test_threshold_controls_inliers():
    rng = np.random.default_rng(6)
    pb = random_problem(rng, 15, 1.0, "general", outlier_ratio=0.2)
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, threshold_px=8.0)
    assert np.all(res.residuals_px[res.inliers] <= 8.0)
