"""The residual blocks through the distortion (solver/sample_rows.py): values and Jacobians.

The analytic Jacobian of every column (pose, f, k1, k2, k3) equals central finite differences of the residuals
along CameraProblem's own increment; the Sampson residual is the exact pixel distance without distortion, and
the first-order distance to the distorted curve with it.
"""

import numpy as np
import pytest

from solver import Intrinsics
from solver.distortion import distort, undistort
from solver.geometry import project_points
from solver.problem import CameraProblem, CameraState
from solver.sample_rows import PointRows, SampleRows
from solver.samples import LineSamples
from solver.synthetic import random_problem

FREE = ("f", "k1", "k2", "k3")


def _scene(seed, k, aspect=1.0, cx=650.0, cy=470.0, per_line=7):
    rng = np.random.default_rng(seed)
    pb = random_problem(rng, 6, 0.0, "general", n_points=4)
    K = Intrinsics(width=1280, height=960, fx=1000.0, fy=1000.0 * aspect, cx=cx, cy=cy, distortion=k)
    # samples near (not on) each projected line: along the segment, moved off it by a few px
    arrays = []
    for X in pb.lines_3d:
        s = np.linspace(0.0, 1.0, per_line)[:, None]
        uv = project_points(pb.R, pb.t, K, X[0] + s * (X[1] - X[0]))
        arrays.append(uv + rng.normal(scale=3.0, size=uv.shape))
    pts = project_points(pb.R, pb.t, K, pb.points_3d) + rng.normal(scale=2.0, size=(4, 2))
    return pb, K, LineSamples.from_arrays(arrays), pts


def _fd_check(problem, x, rtol=2e-6):
    r, JT = problem.linearize(x)
    assert np.allclose(r, problem.residuals(x), rtol=0, atol=1e-12)
    p = problem.n_params
    for i in range(p):
        h = np.zeros(p)
        h[i] = 1e-6 if i < 6 else (1e-4 if problem.free[i - 6] == "f" else 1e-7)
        rp, rm = problem.residuals(problem.step(x, h)), problem.residuals(problem.step(x, -h))
        fd = (rp - rm) / (2.0 * h[i])
        scale = max(np.abs(fd).max(), 1e-9)
        assert np.abs(JT[i] - fd).max() <= rtol * scale + 1e-7, (i, np.abs(JT[i] - fd).max(), scale)


@pytest.mark.parametrize("k, aspect", [((-0.2, 0.03, 0.01), 1.0), ((0.15, -0.05, 0.0), 1.1), ((0.0, 0.0, 0.0), 0.9),
                                       ((-0.2, 0.0, 0.0), 1.0)])
def test_sample_rows_jacobian_matches_finite_differences(k, aspect):
    pb, K, S, _ = _scene(1, k, aspect)
    for free in [(), ("f",), ("k1",), FREE, ("k2", "f")]:
        problem = CameraProblem([SampleRows(S, pb.lines_3d, K)], free)
        _fd_check(problem, CameraState.of(pb.R, pb.t, K))


@pytest.mark.parametrize("k", [(-0.2, 0.03, 0.01), (0.0, 0.0, 0.0)])
def test_point_rows_jacobian_matches_finite_differences(k):
    pb, K, _, pts = _scene(2, k, 1.05)
    problem = CameraProblem([PointRows(pts, pb.points_3d)], FREE)
    _fd_check(problem, CameraState.of(pb.R, pb.t, K))
    r = problem.residuals(CameraState.of(pb.R, pb.t, K))
    assert np.allclose(r, (project_points(pb.R, pb.t, K, pb.points_3d) - pts).ravel())


def test_stacked_blocks_jacobian():
    pb, K, S, pts = _scene(3, (-0.1, 0.0, 0.0))
    problem = CameraProblem([SampleRows(S, pb.lines_3d, K), PointRows(pts, pb.points_3d)], ("f", "k1", "k2"))
    _fd_check(problem, CameraState.of(pb.R, pb.t, K))


def test_without_distortion_the_residual_is_the_pixel_distance_to_the_projected_line():
    pb, K, S, _ = _scene(4, (0.0, 0.0, 0.0), aspect=1.2)
    r = SampleRows(S, pb.lines_3d, K).residuals(CameraState.of(pb.R, pb.t, K))
    ends = project_points(pb.R, pb.t, K, pb.lines_3d).reshape(-1, 2, 2)[S.line]
    d = ends[:, 1] - ends[:, 0]
    v = S.uv - ends[:, 0]
    dist = (d[:, 0] * v[:, 1] - d[:, 1] * v[:, 0]) / np.linalg.norm(d, axis=1)   # (NumPy 2 has no 2D np.cross)
    assert np.allclose(np.abs(r), np.abs(dist), atol=1e-9)


def test_with_distortion_the_residual_is_the_distance_to_the_curve_to_first_order():
    """For a sample d px off the distorted curve, r = ±d + O(d²)."""
    pb, K, _, _ = _scene(5, (-0.3, 0.05, 0.0), per_line=2)
    for X in pb.lines_3d:
        # a point on the curve, and the curve's normal there (from two close points on it)
        P = project_points(pb.R, pb.t, K, X[0] + np.array([[0.5], [0.5 + 1e-6]]) * (X[1] - X[0]))
        tng = (P[1] - P[0]) / np.linalg.norm(P[1] - P[0])
        nrm = np.array([-tng[1], tng[0]])
        for dist in (0.01, 0.1, 1.0):
            S = LineSamples.from_arrays([np.array([P[0] + dist * nrm])])
            r = SampleRows(S, X[None], K).residuals(CameraState.of(pb.R, pb.t, K))
            assert abs(abs(r[0]) - dist) < 0.02 * dist * dist + 1e-9, (dist, r)
    # and the undistorted sample lies on the pinhole line exactly when r = 0
    assert np.allclose(distort(K, undistort(K, P)), P)


def test_a_pinhole_solve_never_reaches_the_sample_rows(monkeypatch):
    """Two-point lines on a camera without distortion, none asked for: today's pinhole method, untouched."""
    from solver import solve_lens as lens_module
    from solver import solve_pose

    def refuse(*_args, **_kwargs):
        raise AssertionError("the pinhole path reached the lens path")

    monkeypatch.setattr(SampleRows, "__init__", refuse)
    monkeypatch.setattr(PointRows, "__init__", refuse)
    monkeypatch.setattr(lens_module, "solve_lens", refuse)
    rng = np.random.default_rng(12)
    pb = random_problem(rng, 12, 1.0, "general", n_points=3)
    for kw in ({}, {"estimate_focal": True}, {"points_2d": pb.points_2d, "points_3d": pb.points_3d}):
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, **kw)
        assert res.std["distortion"] is None and not res.intrinsics.has_distortion
    res = solve_pose(list(pb.lines_2d), pb.lines_3d, pb.K)        # a sequence of (2, 2) arrays: the same path
    assert res.std["distortion"] is None
    wrong = random_problem(rng, 20, 1.0, "general", outlier_ratio=0.3)
    assert solve_pose(wrong.lines_2d, wrong.lines_3d, wrong.K).inliers.sum() < 20
    # and the same lines with a lens do reach it
    with pytest.raises(AssertionError, match="lens path"):
        solve_pose(pb.lines_2d, pb.lines_3d, pb.K.with_distortion((-0.1, 0.0, 0.0)))
