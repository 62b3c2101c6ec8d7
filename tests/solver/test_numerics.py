"""The small numerical kernels: the eigenvalues behind the rank tests, polar rotation, LM's H⁻¹."""

import numpy as np
import pytest

from solver.covariance import pose_std
from solver.data import SolveData
from solver.geometry import image_lines, polar_rotation
from solver.refine import Problem, refine
from solver.synthetic import random_problem, random_rotation
from solver.types import DegenerateConfigurationError
from solver.validate import check_degenerate


def _gram(kind, rng):
    if kind == "general":
        d = rng.normal(size=(12, 3))
    elif kind == "parallel":      # rank 1 (with rounding-level noise)
        d = np.outer(rng.normal(size=12), rng.normal(size=3)) + 1e-17 * rng.normal(size=(12, 3))
    elif kind == "planar":        # rank 2
        d = rng.normal(size=(12, 2)) @ rng.normal(size=(3, 2)).T
    elif kind == "two-families":  # rank 2 with a repeated largest eigenvalue
        B, _ = np.linalg.qr(rng.normal(size=(3, 2)))
        d = np.concatenate([np.tile(B[:, 0], (6, 1)), np.tile(B[:, 1], (6, 1))])
    elif kind == "axes":          # repeated eigenvalues of any order
        d = np.eye(3)[rng.integers(0, 3, size=12)] * rng.normal(size=(12, 1))
    else:                         # widely spread scales
        d = rng.normal(size=(12, 3)) * [1.0, 1e-3, 1e-7]
    return d.T @ d


@pytest.mark.parametrize("kind", ["general", "parallel", "planar", "two-families", "axes", "scales"])
def test_rank_tests_see_exact_small_eigenvalues(kind):
    """The rank tests compare the small eigenvalues of a 3×3 Gram matrix with ~1e-12 λ_max (parallel lines:
    λ₁ ≈ λ₀ ≈ 0; coplanar points: λ₀ ≈ 0): np.linalg.eigvalsh must give them exact to far better than that."""
    rng = np.random.default_rng(11)
    for _ in range(500):
        S = _gram(kind, rng)
        ev = np.linalg.eigvalsh(S)
        assert np.all(np.diff(ev) >= -1e-12 * ev[2])
        if kind in ("parallel", "planar", "two-families"):      # rank 1 or 2: the zero eigenvalues stay zero
            assert abs(ev[0]) <= 1e-13 * ev[2], (kind, ev)
        if kind == "parallel":
            assert abs(ev[1]) <= 1e-13 * ev[2], (kind, ev)


def test_rank_tests_on_scenes():
    """Coplanar scenes are planar (planarity < 1e-6, the homography start), general ones are not, and lines
    made parallel up to rounding are rejected as parallel."""
    rng = np.random.default_rng(15)
    for kind in ("coplanar", "coplanar-grid", "general", "parallel3"):
        for _ in range(20):
            pb = random_problem(rng, 8, 0.5, kind)
            D = SolveData.from_pairs(pb.lines_2d, pb.lines_3d, np.zeros((0, 2)), np.zeros((0, 3)), pb.K)
            assert (D.planarity < 1e-6) == kind.startswith("coplanar"), (kind, D.planarity)
            l3 = pb.lines_3d.copy()
            d = rng.normal(size=3)
            l3[:, 1] = l3[:, 0] + np.outer(rng.uniform(1, 5, 8), d) * (1 + 1e-16 * rng.normal(size=(8, 1)))
            D = SolveData.from_pairs(pb.lines_2d, l3, np.zeros((0, 2)), np.zeros((0, 3)), pb.K)
            with pytest.raises(DegenerateConfigurationError, match="parallel"):
                check_degenerate(D)


def test_polar_rotation_is_the_closest_rotation():
    rng = np.random.default_rng(12)
    for _ in range(300):
        M = rng.normal(size=(3, 3))
        U, _, Vt = np.linalg.svd(M)
        ref = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
        R, tr = polar_rotation(M)
        assert np.allclose(R, ref, atol=1e-9)
        assert np.isclose(tr, np.trace(ref.T @ M), atol=1e-9)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
    R0 = random_rotation(rng)
    R, tr = polar_rotation(2.5 * R0)
    assert np.allclose(R, R0, atol=1e-12) and np.isclose(tr, 7.5)


def test_refine_h_inv_is_the_inverse_of_its_h():
    """RefineResult.H_inv (from the undamped solve) is H⁻¹, so the covariance does not depend on which is used."""
    rng = np.random.default_rng(13)
    for estimate_focal in (False, True):
        for _ in range(20):
            pb = random_problem(rng, 12, 1.0, "general")
            prob = Problem(image_lines(pb.lines_2d), pb.lines_3d)
            res = refine(prob, pb.R, pb.t, pb.K, estimate_focal=estimate_focal)
            assert res.H_inv is not None
            assert np.allclose(res.H_inv @ res.H, np.eye(len(res.H)), atol=1e-8)
            a = pose_std(res.R, res.H, 30.0, 24, estimate_focal, res.H_inv)
            b = pose_std(res.R, res.H, 30.0, 24, estimate_focal)
            assert np.allclose(a["position_m"], b["position_m"], rtol=1e-8)
            assert np.allclose(a["angles_deg"], b["angles_deg"], rtol=1e-8)


def test_refine_matches_a_converged_reference():
    """The early stop (estimated decrease still to come ≤ 1e-6 of the cost) leaves the cost at the optimum's."""
    rng = np.random.default_rng(14)
    for _ in range(30):
        pb = random_problem(rng, 12, 1.0, "general")
        prob = Problem(image_lines(pb.lines_2d), pb.lines_3d)
        fast = refine(prob, pb.R, pb.t, pb.K)
        ref = refine(prob, pb.R, pb.t, pb.K, max_iterations=100, tol=1e-15)
        assert fast.cost <= ref.cost * (1 + 1e-5) + 1e-12
