"""method="seed": the paper's Gauss-Newton on F = N_O·N_E/(|N_O||N_E|) − 1."""

import numpy as np

from solver import SolveOptions, solve_pose
from solver.geometry import cross, opk_from_rotation, rotation_angle_deg, rotation_from_opk
from solver.seed import seed_residuals
from solver.synthetic import random_problem


def test_seed_jacobian_is_the_derivative_of_f():
    pb = random_problem(np.random.default_rng(0), 8, 0.5, "general", partial=False)
    m = lambda p: np.c_[p[:, 0] - pb.K.cx, p[:, 1] - pb.K.cy, np.full(len(p), pb.K.fx)]  # noqa: E731
    ne = cross(m(pb.lines_2d[:, 0]), m(pb.lines_2d[:, 1]))
    x = np.concatenate([-pb.R.T @ pb.t + 0.5, opk_from_rotation(pb.R.T) + 0.05])
    F, J = seed_residuals(x, pb.lines_3d, ne)
    for k in range(6):
        d = np.zeros(6)
        d[k] = 1e-6
        num = (seed_residuals(x + d, pb.lines_3d, ne, False)[0] - seed_residuals(x - d, pb.lines_3d, ne, False)[0])
        assert np.allclose(J[:, k], num / 2e-6, atol=1e-7)


def test_seed_converges_from_a_near_start_and_reports_iterations():
    pb = random_problem(np.random.default_rng(1), 10, 0.0, "general", partial=False)
    Rcw = rotation_from_opk(*(opk_from_rotation(pb.R.T) + np.radians([2.0, -1.5, 1.0])))
    C0 = -pb.R.T @ pb.t + np.array([0.3, -0.2, 0.2])
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, initial=(Rcw.T, -Rcw.T @ C0), method="seed",
                     options=SolveOptions(seed_max_iterations=3000))
    assert res.method == "seed"
    assert 1 < res.iterations <= 3000
    assert rotation_angle_deg(res.rotation, pb.R) < 0.05
    assert np.linalg.norm(res.camera_center + pb.R.T @ pb.t) < 0.05


def test_default_method_ignores_a_bad_initial():
    pb = random_problem(np.random.default_rng(2), 12, 1.0, "general", partial=False)
    Rcw = rotation_from_opk(*(opk_from_rotation(pb.R.T) + np.radians([-100.48, -182.46, 93.94])))
    C0 = -pb.R.T @ pb.t + np.array([-11.9117, 5.2837, 2.6052])
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, initial=(Rcw.T, -Rcw.T @ C0))
    assert rotation_angle_deg(res.rotation, pb.R) < 1.0


def test_a_good_initial_is_used_directly_and_gives_the_same_answer():
    pb = random_problem(np.random.default_rng(3), 12, 1.0, "general")
    ref = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
    near = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, initial=(ref.rotation, ref.translation + 0.05))
    assert near.method == "initial+lm"
    assert rotation_angle_deg(near.rotation, ref.rotation) < 1e-4
    assert np.allclose(near.camera_center, ref.camera_center, atol=1e-4)
