"""Wrong pairs, the fast path, cheirality on coplanar scenes."""

import numpy as np
import pytest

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


@pytest.mark.parametrize("kind", ["general", "coplanar", "coplanar-grid", "parallel2"])
def test_wrong_pairs_with_the_focal_length_estimated(kind):
    """A facade (or a building of two families of lines) with wrong pairs and only a rough focal length: the
    focal-free minimal samples need 6 pairs and fail on parallel families, so P3L is also sampled around the
    start focal and refined with the focal free (12 pairs, 3 wrong, start focal off by up to ±20 %). The answer
    must be the ML optimum of the true inliers (on a plane the focal length itself can be poorly determined)."""
    from solver import Intrinsics
    from solver.geometry import image_lines
    from solver.refine import Problem, refine
    rng = np.random.default_rng({"general": 31, "coplanar": 32, "coplanar-grid": 33, "parallel2": 34}[kind])
    same = 0
    for _ in range(20):
        pb = random_problem(rng, 12, 1.0, kind, outlier_ratio=0.25, partial=False)
        K = Intrinsics(width=pb.K.width, height=pb.K.height, fx=pb.K.fx * rng.uniform(0.8, 1.2))
        res = solve_pose(pb.lines_2d, pb.lines_3d, K, estimate_focal=True)
        m = pb.inliers
        ml = refine(Problem(image_lines(pb.lines_2d[m]), pb.lines_3d[m]), pb.R, pb.t, pb.K, estimate_focal=True,
                    max_iterations=200, tol=1e-15)
        assert not np.any(res.inliers & ~m)            # a wrong pair is never kept
        same += (np.array_equal(res.inliers, m) and rotation_angle_deg(res.rotation, ml.R) < 0.01
                 and abs(res.intrinsics.fx / ml.K.fx - 1) < 1e-3)
    assert same >= 17, same


def test_trim_drops_the_worst_fitting_pairs():
    """The fallback when no sample agrees: refit, drop the worst pair, refit … (here: 2 wrong pairs of 10)."""
    from solver import SolveOptions
    from solver.data import SolveData
    from solver.trim import trim
    from solver.validate import check_inputs
    rng = np.random.default_rng(41)
    for _ in range(10):
        pb = random_problem(rng, 10, 0.5, "general", outlier_ratio=0.2, partial=False)
        D = SolveData.from_pairs(*check_inputs(pb.lines_2d, pb.lines_3d, pb.K, None, None)[:4], pb.K)
        out = trim(D, pb.R, pb.t, pb.K, 4.0, False, SolveOptions())
        assert out is not None and out.source == "trimmed"
        inl, R = out.line_inliers, out.fit.R
        assert np.array_equal(inl, pb.inliers)
        assert rotation_angle_deg(R, pb.R) < 1.0
