# SPDX-License-Identifier: GPL-3.0-or-later
"""overlay.curves: a world segment drawn through the lens follows the distorted projection of its points, and
the overlay draws reprojections as those curves (issue 10)."""

from importlib import import_module

import lp_helpers
import numpy as np
import pytest


@pytest.fixture
def curves(linepose):
    return import_module(f"{linepose.__name__}.linepose_addon.overlay.curves")


def _K(linepose, k=(-0.25, 0.05, 0.0)):
    return linepose.solver.Intrinsics(width=800, height=600, fx=600.0, cx=410.0, cy=290.0).with_distortion(k)


def test_curve_follows_the_distorted_line(linepose, curves):
    geometry = import_module(linepose.solver.__name__ + ".geometry")
    K = _K(linepose)
    R, t = np.eye(3), np.zeros(3)
    A, B = np.array([-3.0, -2.1, 5.0]), np.array([3.2, -1.9, 6.0])      # across the top of the frame
    pts = curves.reproject_curve(R, t, K, A, B, step_px=4.0)
    assert len(pts) > 100
    # the curve starts and ends at the distorted projections of the ends ...
    ends = geometry.project_points(R, t, K, np.array([A, B]))
    np.testing.assert_allclose(pts[[0, -1]], ends, atol=1e-9)
    # ... and every 3D point of the segment lies on it: its distorted projection is within 0.05 px of the polyline
    X = A + np.linspace(0, 1, 97)[:, None] * (B - A)
    uv = geometry.project_points(R, t, K, X)
    a, b = pts[:-1], pts[1:]
    ab = b - a
    s = np.clip(np.einsum("mij,ij->mi", uv[:, None, :] - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    d = np.linalg.norm(uv[:, None, :] - (a[None] + s[..., None] * ab[None]), axis=2).min(axis=1)
    assert d.max() < 0.05, d.max()
    # it is visibly curved: its middle is far from the chord
    chord = ends[1] - ends[0]
    n = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    assert abs((pts[len(pts) // 2] - ends[0]) @ n) > 10.0


def test_pinhole_is_two_points_and_behind_is_none(linepose, curves):
    K = linepose.solver.Intrinsics(width=800, height=600, fx=600.0)
    R, t = np.eye(3), np.zeros(3)
    assert curves.reproject_curve(R, t, K, (0, 0, -1), (1, 0, -2)) is None
    assert curves.reproject_curve(R, t, K, (-1, 0, 5), (1, 0, 5)).shape == (2, 2)
    assert len(curves.polyline_segments(np.zeros((5, 2)))) == 4


def test_curve_stops_where_the_lens_folds(linepose, curves):
    distortion = import_module(linepose.solver.__name__ + ".distortion")
    K = _K(linepose, k=(-0.3, 0.0, 0.0))
    rho = distortion.max_monotonic_radius(K.distortion)                  # ~1.05: beyond the frame's corners
    R, t = np.eye(3), np.zeros(3)
    pts = curves.reproject_curve(R, t, K, (-0.2, 0.0, 1.0), (4.0, 0.0, 1.0))
    assert pts is not None and np.all(np.isfinite(pts))
    r = np.hypot(*((distortion.undistort(K, pts) - (K.cx, K.cy)) / K.fx).T)
    assert r.max() < rho and np.all(np.diff(pts[:, 0]) > 0)
    assert curves.reproject_curve(R, t, K, (3.0, 0.0, 1.0), (4.0, 0.0, 1.0)) is None


def test_overlay_reprojections_are_curves(linepose, scene, synthetic_photo):
    """A photo solved with its lens: the overlay's reprojection of each pair is a curve through the samples."""
    ov = import_module(f"{linepose.__name__}.linepose_addon.overlay.image_overlay")
    synthetic = import_module(linepose.solver.__name__ + ".synthetic")
    sp = synthetic_photo(800, 600, 600.0, n_lines=0, add_lines=False)
    K = linepose.solver.Intrinsics(width=800, height=600, fx=600.0).with_distortion((-0.2, 0.0, 0.0))
    prob = synthetic.random_problem(np.random.default_rng(3), 10, sigma=0.0, K=K, samples=(8, 10), partial=False)
    photo = sp.photo
    photo.k1 = -0.2
    lp_helpers.add_paired_lines(photo, prob.lines_2d, prob.lines_3d)
    for line, s in zip(photo.lines_2d, prob.samples_2d, strict=True):
        linepose.linepose_addon.headless.set_line_samples(line, s)
    res = linepose.linepose_addon.headless.solve_photo(scene, photo)
    assert res.rms_px < 1e-3
    reps = ov.reprojections(photo)
    assert len(reps) == 10
    for i, uv, _res, _inl, _en in reps:
        assert len(uv) > 2
        samples = prob.samples_2d[i]
        a, b = uv[:-1], uv[1:]
        ab = b - a
        s = np.clip(np.einsum("mij,ij->mi", samples[:, None] - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        d = np.linalg.norm(samples[:, None] - (a[None] + s[..., None] * ab[None]), axis=2).min(axis=1)
        assert d.max() < 0.05, (i, d.max())
