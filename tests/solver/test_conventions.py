"""The conventions written in solver/__init__.py hold."""

import numpy as np

from solver import Intrinsics, solve_pose
from solver.geometry import opk_from_rotation, project_points, rotation_from_opk, so3_exp, so3_log
from solver.synthetic import random_problem, random_rotation


def test_opk_is_the_paper_rotation_and_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(200):
        o, p, k = rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-np.pi, np.pi)
        R = rotation_from_opk(o, p, k)
        assert np.allclose(opk_from_rotation(R), [o, p, k], atol=1e-9)
    co, so = np.cos(0.3), np.sin(0.3)
    assert np.allclose(rotation_from_opk(0.3, 0, 0), [[1, 0, 0], [0, co, -so], [0, so, co]])
    assert np.allclose(rotation_from_opk(0, 0.3, 0), [[co, 0, so], [0, 1, 0], [-so, 0, co]])
    assert np.allclose(rotation_from_opk(0, 0, 0.3), [[co, -so, 0], [so, co, 0], [0, 0, 1]])
    assert np.allclose(rotation_from_opk(0.1, 0.2, 0.3),
                       rotation_from_opk(0, 0, 0.3) @ rotation_from_opk(0, 0.2, 0) @ rotation_from_opk(0.1, 0, 0))


def test_result_opk_and_centre():
    pb = random_problem(np.random.default_rng(1), 8, 0.0, "general")
    res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
    assert np.allclose(rotation_from_opk(*res.opk), res.rotation.T, atol=1e-9)
    assert np.allclose(res.camera_center, -res.rotation.T @ res.translation)


def test_pixel_convention():
    K = Intrinsics(width=4, height=2, fx=2.0)
    assert (K.cx, K.cy, K.fy) == (2.0, 1.0, 2.0)
    # the optical axis hits the image centre; +x_c is right (u grows), +y_c is down (v grows)
    uv = project_points(np.eye(3), np.zeros(3), K, [[0, 0, 1], [1, 0, 2], [0, 1, 2]])
    assert np.allclose(uv, [[2.0, 1.0], [3.0, 1.0], [2.0, 2.0]])


def test_so3_exp_log_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(100):
        R = random_rotation(rng)
        assert np.allclose(so3_exp(so3_log(R)), R, atol=1e-9)


def test_std_propagation_matches_finite_differences():
    """The analytic (C, ω, φ, κ) Jacobian behind PoseResult.std equals a numerical one."""
    from solver.covariance import pose_std
    from solver.geometry import camera_center
    rng = np.random.default_rng(3)
    for _ in range(20):
        R, t = random_rotation(rng), rng.normal(size=3) * 5
        A = rng.normal(size=(6, 6))
        H = A @ A.T + np.eye(6)  # full covariance: couples rotation and translation
        std = pose_std(R, H, ssr=10.0, m=16, estimate_focal=False)
        cov = 10.0 / 10 * np.linalg.inv(H)
        D = np.zeros((6, 6))
        for k in range(6):
            d = np.zeros(6)
            d[k] = 1e-7
            E = so3_exp(d[:3])
            R2, t2 = E @ R, E @ t + d[3:]  # the increment of solver.problem.CameraProblem.step
            D[:3, k] = (camera_center(R2, t2) - camera_center(R, t)) / 1e-7
            D[3:, k] = (opk_from_rotation(R2.T) - opk_from_rotation(R.T)) / 1e-7
        sd = np.sqrt(np.diag(D @ cov @ D.T))
        assert np.allclose(std["position_m"], sd[:3], rtol=1e-4)
        assert np.allclose(std["angles_deg"], np.degrees(sd[3:]), rtol=1e-4)
