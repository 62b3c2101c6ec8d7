"""Every error class, with the counts or the reason in its message."""

import numpy as np
import pytest

from solver import (
    CheiralityError,
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    SolverError,
    TooFewPairsError,
    solve_pose,
)
from solver.synthetic import random_problem

K = Intrinsics(width=1280, height=960, fx=967.74)


@pytest.fixture
def pb():
    return random_problem(np.random.default_rng(0), 8, 0.5, "general")


def test_too_few_pairs_says_how_many(pb):
    with pytest.raises(TooFewPairsError, match=r"at least 4 pairs.*got 3"):
        solve_pose(pb.lines_2d[:3], pb.lines_3d[:3], K)
    with pytest.raises(TooFewPairsError, match=r"focal length needs at least 6 pairs, got 5"):
        solve_pose(pb.lines_2d[:5], pb.lines_3d[:5], K, estimate_focal=True)
    with pytest.raises(TooFewPairsError, match=r"at least 6 line pairs"):
        solve_pose(pb.lines_2d[:5], pb.lines_3d[:5], K, method="seed", initial=(pb.R, pb.t))


@pytest.mark.parametrize("bad, msg", [
    (lambda l2, l3: (l2[:, :, :1], l3), r"lines_2d must have shape \(N, 2, 2\)"),
    (lambda l2, l3: (l2, l3[:, :, :2]), r"lines_3d must have shape \(N, 2, 3\)"),
    (lambda l2, l3: (l2[:-1], l3), r"lines_2d has 7 lines but lines_3d has 8"),
    (lambda l2, l3: (np.where(np.arange(16).reshape(8, 2, 1) == 3, np.nan, l2), l3), r"NaN or infinite"),
    (lambda l2, l3: (l2, np.where(np.arange(16).reshape(8, 2, 1) == 5, np.inf, l3)), r"NaN or infinite"),
    (lambda l2, l3: (np.concatenate([l2[:1, :1], l2[:1, :1]], 1).repeat(8, 0), l3), r"zero length"),
    (lambda l2, l3: (l2, l3[:, [0, 0]]), r"world line\(s\) have zero length"),
    (lambda l2, l3: ("abc", l3), r"must be numeric|shape"),
])
def test_invalid_input(pb, bad, msg):
    l2, l3 = bad(pb.lines_2d.copy(), pb.lines_3d.copy())
    with pytest.raises(InvalidInputError, match=msg):
        solve_pose(l2, l3, K)


def test_invalid_options(pb):
    with pytest.raises(InvalidInputError, match="method"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, method="magic")
    with pytest.raises(InvalidInputError, match="threshold"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, threshold_px=-1)
    with pytest.raises(InvalidInputError, match="initial"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, initial=(np.eye(3) * 2, np.zeros(3)))
    with pytest.raises(InvalidInputError, match="K must be"):
        solve_pose(pb.lines_2d, pb.lines_3d, {"fx": 1})
    with pytest.raises(InvalidInputError, match="seed.*initial"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, method="seed")


@pytest.mark.parametrize("fx", [0.0, -5.0, float("nan"), float("inf")])
def test_non_positive_focal(fx):
    with pytest.raises(InvalidInputError, match="focal length must be positive"):
        Intrinsics(width=100, height=100, fx=fx)
    with pytest.raises(InvalidInputError, match="image size"):
        Intrinsics(width=0, height=100, fx=100.0)


def test_degenerate_parallel(pb):
    l3 = pb.lines_3d.copy()
    d = np.array([0.3, -0.5, 0.8])
    l3[:, 1] = l3[:, 0] + d * np.arange(1, 9)[:, None]
    with pytest.raises(DegenerateConfigurationError, match="all 8 world lines are parallel"):
        solve_pose(pb.lines_2d, l3, K)


def test_degenerate_concurrent(pb):
    l3 = pb.lines_3d.copy()
    l3[:, 0] = np.array([1.0, 2.0, 3.0])
    with pytest.raises(DegenerateConfigurationError, match="pass through one point"):
        solve_pose(pb.lines_2d, l3, K)


def test_degenerate_plane_through_camera():
    # every world line in one plane that contains the camera centre: all image lines coincide
    R, t = np.eye(3), np.zeros(3)
    rng = np.random.default_rng(1)
    P = np.concatenate([rng.uniform(-3, 3, (6, 2, 1)), np.zeros((6, 2, 1)), rng.uniform(8, 20, (6, 2, 1))], 2)
    uv = np.stack([K.fx * P[..., 0] / P[..., 2] + K.cx, K.fy * P[..., 1] / P[..., 2] + K.cy], -1)
    with pytest.raises(DegenerateConfigurationError, match="coincide|plane through"):
        solve_pose(uv, P @ R.T + t, K)


def test_cheirality_error_when_only_a_pose_behind_fits():
    pb = random_problem(np.random.default_rng(9), 10, 0.0, "general")
    mirrored = pb.lines_3d * np.array([1.0, 1.0, -1.0])  # a mirror world: only a pose with every depth < 0 fits
    with pytest.raises(CheiralityError, match="in front of the camera"):
        solve_pose(pb.lines_2d, mirrored, pb.K)


def test_all_errors_are_solver_errors():
    for cls in (InvalidInputError, TooFewPairsError, DegenerateConfigurationError, CheiralityError):
        assert issubclass(cls, SolverError)


@pytest.mark.parametrize("scale", [1e200, 1e-200, 1e13])
def test_extreme_scales_are_invalid_input_not_a_crash(pb, scale):
    """World coordinates ×1e200 raised OverflowError; now every scale the solver cannot handle is named."""
    with pytest.raises(InvalidInputError, match="beyond|zero length"):
        solve_pose(pb.lines_2d, pb.lines_3d * scale, K)
    with pytest.raises(InvalidInputError, match="beyond|zero length"):
        solve_pose(pb.lines_2d * scale, pb.lines_3d, K)


def test_bad_options_flags_and_initial_are_invalid_input(pb):
    from solver import SolveOptions
    for kw in ({"max_lm_iterations": 0}, {"ransac_batch": 0}, {"ransac_confidence": 1.0}, {"seed": -1},
               {"threshold_px": "4"}, {"seed_max_iterations": 2.5}):
        with pytest.raises(InvalidInputError, match="SolveOptions." + next(iter(kw))):
            SolveOptions(**kw)
    with pytest.raises(InvalidInputError, match="options must be"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, options={"seed": 1})
    with pytest.raises(InvalidInputError, match="robust must be True or False"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, robust=np.array([1, 2]))
    with pytest.raises(InvalidInputError, match="initial must be a pair"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, initial={"R": pb.R, "t": pb.t})
    with pytest.raises(InvalidInputError, match="threshold_px must be a number"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, threshold_px=10 ** 400)
    with pytest.raises(InvalidInputError, match="method must be"):
        solve_pose(pb.lines_2d, pb.lines_3d, K, method=np.array(["auto", "seed"]))
    with pytest.raises(InvalidInputError, match="real numbers"):
        solve_pose(pb.lines_2d + 1j, pb.lines_3d, K)
