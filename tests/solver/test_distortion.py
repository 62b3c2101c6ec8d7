"""The distortion model (solver/distortion.py, Intrinsics.distortion, project_points): Blender's POLYNOMIAL."""

import math

import numpy as np
import pytest

from solver import Intrinsics, InvalidInputError
from solver.distortion import (
    check_distortion,
    corner_radius,
    distort,
    distort_normalised,
    max_distorted_radius,
    max_monotonic_radius,
    undistort,
    undistort_normalised,
)
from solver.geometry import project_points, project_points_pinhole
from solver.synthetic import random_rotation

#: (coefficients, focal length px) valid on a 1280×960 frame
LENSES = [((-0.35, 0.1, 0.0), 967.74), ((-0.2, 0.0, 0.0), 967.74), ((0.25, 0.0, 0.0), 967.74),
          ((0.25, -0.3, 0.0), 967.74), ((-0.2729, 0.0177, 0.0935), 967.74), ((-0.35, 0.0, 0.0), 1300.0),
          ((0.0, 0.0, -0.05), 967.74)]


def test_the_model_is_the_polynomial_on_normalised_coordinates():
    K = Intrinsics(width=640, height=480, fx=500.0, fy=520.0, cx=330.0, cy=250.0, distortion=(-0.2, 0.03, 0.01))
    p = np.array([[600.0, 50.0], [10.0, 470.0]])
    xn, yn = (p[:, 0] - 330.0) / 500.0, (p[:, 1] - 250.0) / 520.0
    r2 = xn ** 2 + yn ** 2
    L = 1 - 0.2 * r2 + 0.03 * r2 ** 2 + 0.01 * r2 ** 3
    assert np.allclose(distort(K, p), np.stack([330 + 500 * xn * L, 250 + 520 * yn * L], axis=1), rtol=0, atol=1e-12)
    # barrel (k1 < 0): a corner point moves toward the principal point
    assert np.linalg.norm(distort(K, p)[0] - (330, 250)) < np.linalg.norm(p[0] - (330, 250))


@pytest.mark.parametrize("k, f", LENSES)
def test_undistort_inverts_distort_over_the_whole_frame(k, f):
    K = Intrinsics(width=1280, height=960, fx=f, distortion=k)
    rng = np.random.default_rng(1)
    uv = np.concatenate([rng.uniform(0, [1280, 960], (20000, 2)), [[0, 0], [1280, 0], [0, 960], [1280, 960],
                                                                    [640, 480]]])
    und = undistort(K, uv)
    assert np.isfinite(und).all()
    assert np.abs(distort(K, und) - uv).max() < 1e-9
    pin = rng.uniform(200, 1000, (1000, 2))           # and the other way round, inside the monotonic range
    assert np.abs(undistort(K, distort(K, pin)) - pin).max() < 1e-9
    xd = (uv - (K.cx, K.cy)) / K.fx
    assert np.abs(distort_normalised(undistort_normalised(xd, k), k) - xd).max() < 1e-12


def test_fold_radius_is_where_the_radius_map_stops_increasing():
    """max_monotonic_radius: where ρ L(ρ²) first stops increasing; max_distorted_radius: its value there."""
    for k in [(-0.3, 0.0, 0.0), (0.1, -0.2, 0.0), (-0.1, 0.002, 0.0), (0.0, -0.1, 0.0), (-0.27, 0.02, -0.1),
              (0.2, 0.1, 0.0), (-0.1, 0.01, 0.0), (-0.27, 0.0177, 0.0935)]:
        rho_f = max_monotonic_radius(k)
        rho = np.linspace(0, 3, 300001)
        g = distort_normalised(np.stack([rho, 0 * rho], axis=1), k)[:, 0]
        dec = np.nonzero(np.diff(g) <= 0)[0]
        if dec.size:
            assert abs(rho[dec[0]] - rho_f) < 2e-5, k
            assert math.isclose(max_distorted_radius(k), g[: dec[0] + 1].max(), rel_tol=1e-8)
        else:
            assert rho_f > 3 - 1e-4, k


def test_folding_coefficients_are_refused_naming_the_radius():
    # k1 = −0.6 alone: the radius map turns back at ρ = 1/√1.8 = 0.745, inside the frame (corner at 0.827)
    with pytest.raises(InvalidInputError, match=r"folds the image over at the normalised radius 0\.745"):
        Intrinsics(width=1280, height=960, fx=967.74, distortion=(-0.6, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match="px from the principal point"):
        Intrinsics(width=1280, height=960, fx=967.74).with_distortion((0.1, -0.8))
    # the same lens with a longer focal length (a smaller normalised frame) does not fold
    K = Intrinsics(width=1280, height=960, fx=1300.0, distortion=(-0.6,))
    assert K.distortion == (-0.6, 0.0, 0.0) and corner_radius(K) < max_monotonic_radius(K.distortion)
    check_distortion(K)
    # k1 = −0.35 is valid on the paper's camera (its fold at ρ = 0.976 lies beyond the corner, 0.827), but the fold
    # reaches only the photo radius 0.65: photo pixels beyond it have no pinhole point (NaN, not the wrong branch)
    K = Intrinsics(width=1280, height=960, fx=967.74, distortion=(-0.35,))
    assert math.isclose(max_distorted_radius(K.distortion), 2 / 3 / math.sqrt(1.05))
    und = undistort(K, np.array([[640.0 + 967.74 * 0.64, 480.0], [640.0 + 967.74 * 0.66, 480.0], [0.0, 0.0]]))
    assert np.isfinite(und[0]).all() and np.isnan(und[1:]).all()
    assert np.isnan(undistort_normalised(np.array([[0.7, 0.0]]), (-0.35, 0, 0))).all()


@pytest.mark.parametrize("bad", [(np.nan,), (0.1, np.inf), (1, 2, 3, 4), (), "0.1", (True,), ("a",), 0.1,
                                 (1e300,), ({"k1": 0.1},), (1j,)])
def test_malformed_distortion_is_an_invalid_input_error(bad):
    with pytest.raises(InvalidInputError):
        Intrinsics(width=640, height=480, fx=500.0, distortion=bad)


def test_intrinsics_distortion_helpers():
    K = Intrinsics(width=640, height=480, fx=500.0)
    assert K.distortion == (0.0, 0.0, 0.0) and not K.has_distortion and K.pinhole is K
    D = K.with_distortion([-0.1, 0.01])
    assert D.distortion == (-0.1, 0.01, 0.0) and D.has_distortion and all(type(v) is float for v in D.distortion)
    assert D.pinhole == K and D != K
    assert not Intrinsics(width=640, height=480, fx=500.0, distortion=np.zeros(3)).has_distortion
    assert D.to_dict()["distortion"] == {"model": "polynomial", "k1": -0.1, "k2": 0.01, "k3": 0.0}
    assert K.to_dict()["distortion"] == {"model": "polynomial", "k1": 0.0, "k2": 0.0, "k3": 0.0}
    # a focal length that makes the frame fold is refused too
    with pytest.raises(InvalidInputError):
        Intrinsics(width=1280, height=960, fx=1300.0, distortion=(-0.6,)).with_focal(900.0)


def test_project_points_goes_through_the_distortion():
    rng = np.random.default_rng(4)
    R, t = random_rotation(rng), rng.normal(size=3)
    X = (rng.uniform([-3, -2, 8], [3, 2, 20], (50, 3)) - t) @ R      # in front of the camera
    K = Intrinsics(width=1280, height=960, fx=967.74, cx=650.0, cy=470.0, distortion=(-0.2, 0.02, 0.0))
    pin = project_points_pinhole(R, t, K, X)
    assert np.allclose(project_points(R, t, K, X), distort(K, pin), atol=1e-9)
    assert np.array_equal(project_points(R, t, K.pinhole, X), pin)
    assert np.allclose(undistort(K, project_points(R, t, K, X)), pin, atol=1e-9)
