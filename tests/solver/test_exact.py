"""Noise-free problems are solved exactly (1e-8), for every scene kind and pair count the solver supports."""

import numpy as np
import pytest

from solver import solve_pose
from solver.geometry import camera_center, rotation_angle_deg
from solver.synthetic import random_problem


def _check(res, pb, tol=1e-8):
    assert np.degrees(tol) > rotation_angle_deg(res.rotation, pb.R) or rotation_angle_deg(res.rotation, pb.R) < 1e-6
    assert np.allclose(res.rotation, pb.R, atol=tol)
    C, Ct = res.camera_center, camera_center(pb.R, pb.t)
    assert np.linalg.norm(C - Ct) <= tol * max(1.0, np.linalg.norm(Ct))
    assert np.allclose(res.translation, pb.t, atol=tol * max(1.0, np.linalg.norm(pb.t)))
    assert np.all(res.residuals_px < 1e-5)
    assert res.inliers.all()


@pytest.mark.parametrize("kind", ["general", "coplanar", "coplanar-grid", "parallel3", "parallel2"])
@pytest.mark.parametrize("n", [4, 5, 6, 12])
def test_exact_recovery(kind, n):
    rng = np.random.default_rng(100 + n)
    for _ in range(5):
        pb = random_problem(rng, n, 0.0, kind)
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        _check(res, pb)


@pytest.mark.parametrize("kind", ["general", "coplanar", "parallel3"])
def test_exact_focal(kind):
    rng = np.random.default_rng(7)
    for _ in range(5):
        pb = random_problem(rng, 10, 0.0, kind)
        K0 = pb.K.with_focal(pb.K.fx * 1.25)
        res = solve_pose(pb.lines_2d, pb.lines_3d, K0, estimate_focal=True)
        _check(res, pb)
        assert abs(res.intrinsics.fx - pb.K.fx) < 1e-6
        assert res.std["focal_px"] is not None


def test_points_join_the_solve():
    rng = np.random.default_rng(3)
    pb = random_problem(rng, 4, 0.0, "general", n_points=3)
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, points_2d=pb.points_2d, points_3d=pb.points_3d)
    _check(res, pb)
    assert res.point_residuals_px.shape == (3,) and np.all(res.point_residuals_px < 1e-5)
    # points alone plus three lines still count towards the pose (6 pairs with two lines + four points)
    pb = random_problem(rng, 2, 0.0, "general", n_points=4)
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, points_2d=pb.points_2d, points_3d=pb.points_3d)
    _check(res, pb)


@pytest.mark.parametrize("robust", [True, False])
def test_point_pairs_alone(robust):
    """No line pairs at all: 8 clicked vertices fix the pose (and the per-pair outputs are empty)."""
    pb = random_problem(np.random.default_rng(4), 4, 0.0, "general", n_points=8)
    res = solve_pose(np.zeros((0, 2, 2)), np.zeros((0, 2, 3)), pb.K, points_2d=pb.points_2d,
                     points_3d=pb.points_3d, robust=robust)
    assert rotation_angle_deg(res.rotation, pb.R) < 1e-8
    assert np.allclose(res.translation, pb.t, atol=1e-7)
    assert res.residuals_px.shape == (0,) and res.inliers.shape == (0,)
    assert res.point_inliers.all() and np.all(res.point_residuals_px < 1e-5)
    assert np.all(np.isfinite(res.std["position_m"]))


def test_endpoint_order_and_partial_edges_do_not_matter():
    rng = np.random.default_rng(11)
    pb = random_problem(rng, 8, 0.0, "general", partial=True)
    flipped = pb.lines_2d[:, ::-1].copy()
    res = solve_pose(flipped, pb.lines_3d, pb.K)
    _check(res, pb)


def test_off_centre_principal_point_and_aspect():
    from solver import Intrinsics
    K = Intrinsics(width=960, height=1280, fx=1100.0, fy=1100.0, cx=430.0, cy=700.0)  # portrait, off-centre
    rng = np.random.default_rng(5)
    pb = random_problem(rng, 8, 0.0, "general", K=K)
    res = solve_pose(pb.lines_2d, pb.lines_3d, K)
    _check(res, pb)


def test_noisy_solution_matches_ml_optimum_and_reports_std():
    from solver.geometry import image_lines
    from solver.refine import Problem, refine
    rng = np.random.default_rng(21)
    for _ in range(10):
        pb = random_problem(rng, 12, 1.0, "general")
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        ml = refine(Problem(image_lines(pb.lines_2d), pb.lines_3d), pb.R, pb.t, pb.K)
        assert rotation_angle_deg(res.rotation, ml.R) < 1e-4
        assert 0.3 < res.rms_px < 2.0
        assert np.all(np.isfinite(res.std["position_m"])) and np.all(res.std["position_m"] > 0)
        assert np.all(res.std["angles_deg"] > 0) and res.std["focal_px"] is None
        # the 1-σ is of the right size: the actual error is rarely above 5 σ
        err = np.abs(res.camera_center - camera_center(pb.R, pb.t))
        assert np.all(err < 6 * res.std["position_m"])


@pytest.mark.parametrize("kind", ["coplanar", "coplanar-grid", "parallel2", "general"])
def test_noisy_solves_reach_the_ml_minimum(kind):
    """With σ = 1 px and 6 lines, the default solve lands on the minimum that the same cost reaches from the TRUE
    pose (to 1e-3°): the early stops of the LM must not leave it short in flat, ill-conditioned valleys."""
    from solver.geometry import image_lines
    from solver.refine import Problem, refine
    rng = np.random.default_rng({"coplanar": 21, "coplanar-grid": 22, "parallel2": 23, "general": 24}[kind])
    for _ in range(150):
        pb = random_problem(rng, 6, 1.0, kind, partial=False)
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        ml = refine(Problem(image_lines(pb.lines_2d), pb.lines_3d), pb.R, pb.t, pb.K, max_iterations=200, tol=1e-15)
        if rotation_angle_deg(ml.R, pb.R) < 1.0:
            assert rotation_angle_deg(res.rotation, ml.R) < 1e-3
