"""Six real 640×480 photos of a chessboard through a strongly distorting webcam lens (examples/real/chessboard/):
LinePose's rotation against OpenCV's pose of each photo (its calibration of all six, reference.json).

The issue's bar (a one-photo prototype fitting pose + k1 over the samples of the 15 grid lines): median 0.15°,
worst 0.34°. The same photos solved as pinhole images (distortion ignored) are 0.5–3.6° off.
"""

import numpy as np
import pytest

from solver.bench_real import CASES, evaluate, photos, reference

BAR_MEDIAN_DEG, BAR_WORST_DEG = 0.15, 0.34


def _case(label):
    return next(c for c in CASES if c.label == label)


@pytest.fixture(scope="module")
def ref():
    return reference()


@pytest.fixture(scope="module")
def ignored(ref):
    return evaluate(_case("distortion ignored: pinhole, two-point lines"), ref)


def test_the_files_hold_the_grid_lines_with_their_edge_points(ref):
    ps = photos(ref)
    assert len(ps) == 6
    for p in ps:
        assert p.pairs.samples_2d is not None and len(p.pairs.samples_2d) == 15
        assert min(len(s) for s in p.pairs.samples_2d) >= 6
        assert not p.pairs.intrinsics.has_distortion          # the lens is for the solver to find
        assert np.allclose(p.R @ p.R.T, np.eye(3), atol=1e-9)


@pytest.mark.parametrize("label", ["k1 estimated, focal known", "k1 and focal estimated",
                                   "k1 k2 estimated, focal known", "k1 k2 and focal estimated"])
def test_estimated_lens_reaches_the_bar_and_beats_ignoring_it(ref, ignored, label):
    o = evaluate(_case(label), ref)
    med, worst = float(np.median(o.errors_deg)), float(o.errors_deg.max())
    assert med <= BAR_MEDIAN_DEG and worst <= BAR_WORST_DEG, (label, o.errors_deg)
    # ignoring the lens is clearly worse: several times the error, and the worst photo far beyond the bar
    assert np.median(ignored.errors_deg) >= 4 * med and ignored.errors_deg.max() >= 5 * worst, ignored.errors_deg
    cal = ref["calibration"]["k1k2k3"]
    for r in o.results:
        assert -0.34 < r.intrinsics.distortion[0] < -0.22              # strong barrel, as OpenCV's k1 −0.30
        assert r.std["distortion"][0] > 0 and r.std["distortion"][2] == 0.0
        assert abs(r.intrinsics.fx - cal["fx"]) < 0.03 * cal["fx"]     # from a start 68 % too long
    # the fitted curves lie on the photo's edge points
    assert all(np.median(r.residuals_px) < 0.5 for r in o.results)


def test_known_lens_is_as_good_as_opencv_s_own_pose(ref, ignored):
    o = evaluate(_case("distortion known (OpenCV's k1 k2 k3)"), ref)
    assert o.errors_deg.max() <= 0.1, o.errors_deg
    assert ignored.errors_deg.max() > 1.0
    assert all(r.std["distortion"] is None for r in o.results)


def test_all_image_points_do_not_rescue_a_pinhole_solve(ref):
    o = evaluate(_case("distortion ignored: pinhole, all image points"), ref)
    assert np.median(o.errors_deg) > 3 * BAR_MEDIAN_DEG and o.errors_deg.max() > 3 * BAR_WORST_DEG
