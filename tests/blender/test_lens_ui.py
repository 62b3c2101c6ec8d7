# SPDX-License-Identifier: GPL-3.0-or-later
"""The Lens Distortion panel and its operators (issue 10): what the panel shows before and after a solve that
estimated k1, the buttons' poll messages, Keep Estimate."""

from importlib import import_module

import bpy
import lp_helpers
import numpy as np
import pytest


class _Layout:
    """Records the props, operators and labels a panel's draw function puts into its layout."""

    def __init__(self, log):
        self.log = log
        self.alert = False
        self.scale_y = 1.0

    def column(self, **_kw):
        return self

    row = box = column

    def prop(self, data, name, **_kw):
        self.log.append(("prop", name))

    def operator(self, name, **_kw):
        self.log.append(("op", name))

    def label(self, text="", icon='NONE'):
        self.log.append(("label", text))


def _draw(linepose, photo):
    panels = import_module(f"{linepose.__name__}.linepose_addon.panels")
    log = []
    panels.draw_lens(panels.Ui(_Layout(log), bpy.context.scene.linepose, photo, True))
    return log


def _estimated_photo(linepose, synthetic_photo, estimate='K1'):
    synthetic = import_module(linepose.solver.__name__ + ".synthetic")
    sp = synthetic_photo(800, 600, 600.0, add_lines=False)
    K = linepose.solver.Intrinsics(width=800, height=600, fx=600.0)
    prob = synthetic.random_problem(np.random.default_rng(1), 14, sigma=0.3, K=K, distortion=(-0.2, 0.0, 0.0),
                                    samples=(10, 14), kind="parallel3", partial=False)
    lp_helpers.add_paired_lines(sp.photo, prob.lines_2d, prob.lines_3d)
    for line, s in zip(sp.photo.lines_2d, prob.samples_2d, strict=True):
        linepose.linepose_addon.headless.set_line_samples(line, s)
    sp.photo.estimate_distortion = estimate
    return sp.photo


def test_panel_before_and_after_an_estimate(linepose, scene, synthetic_photo):
    photo = _estimated_photo(linepose, synthetic_photo)
    log = _draw(linepose, photo)
    assert [e for e in log if e[0] == "prop"] == [("prop", "k1"), ("prop", "k2"), ("prop", "k3"),
                                                  ("prop", "estimate_distortion")]
    assert ("op", "linepose.lens_from_clip") in log and not any(e[0] == "label" for e in log)
    linepose.linepose_addon.headless.solve_photo(scene, photo)
    log = _draw(linepose, photo)
    labels = [e[1] for e in log if e[0] == "label"]
    assert labels[0].startswith("k1 -0.") and "σ 0.0" in labels[0], labels
    assert labels[1] == "k2 +0.00000 (fixed)" and labels[2] == "k3 +0.00000 (fixed)", labels
    assert ("op", "linepose.apply_lens_estimate") in log
    assert photo.solved_k1 == pytest.approx(-0.2, abs=0.01) and photo.std_k1 > 0


def test_keep_estimate(linepose, scene, synthetic_photo):
    photo = _estimated_photo(linepose, synthetic_photo)
    assert not bpy.ops.linepose.apply_lens_estimate.poll()
    linepose.linepose_addon.headless.solve_photo(scene, photo)
    assert bpy.ops.linepose.apply_lens_estimate() == {'FINISHED'}
    assert photo.k1 == pytest.approx(photo.solved_k1) and photo.estimate_distortion == 'NONE'
    assert photo.k1 != 0.0


def test_lens_buttons_say_why_they_are_off(linepose, scene):
    """No photo / no Movie Clip: the buttons are off, with a poll message (nothing changes)."""
    before = lp_helpers.state(scene)
    assert not bpy.ops.linepose.lens_from_clip.poll() and not bpy.ops.linepose.apply_lens_estimate.poll()
    img = bpy.data.images.new("p", 64, 48)
    linepose.linepose_addon.headless.add_photo(scene, image=img)
    assert not bpy.ops.linepose.lens_from_clip.poll()           # no Movie Clip in the file
    with pytest.raises(RuntimeError, match="No Movie Clip: open the photo"):
        bpy.ops.linepose.lens_from_clip(clip="x")
    assert lp_helpers.state(scene)["linepose"]["photos"][0]["k1"] == 0.0
    assert before["cameras"] == lp_helpers.state(scene)["cameras"]


def test_set_lens_bad_values_change_nothing(linepose, scene):
    headless = linepose.linepose_addon.headless
    img = bpy.data.images.new("p", 640, 480)
    photo = headless.add_photo(scene, image=img)
    photo.focal_unit, photo.focal_px = 'PX', 500.0
    headless.set_lens(photo, (-0.1,), "k1")
    assert (photo.k1, photo.k2, photo.k3, photo.estimate_distortion) == (pytest.approx(-0.1), 0.0, 0.0, 'K1')
    before = lp_helpers.state(scene)
    for bad, est, msg in [((1, 2, 3, 4), None, "1 to 3"), (("a",), None, "numbers"), ((float("inf"),), None, "finite"),
                          (None, "k3", "estimate must be"), ((-2.0,), None, "folds the image over")]:
        with pytest.raises(linepose.linepose_addon.headless.LinePoseError, match=msg):
            headless.set_lens(photo, bad, est)
        assert lp_helpers.state(scene) == before


def test_solve_report_says_the_lens(linepose, synthetic_photo, capfd):
    photo = _estimated_photo(linepose, synthetic_photo)
    assert bpy.ops.linepose.solve(update_camera=False) == {'FINISHED'}
    out = capfd.readouterr().out
    assert "Solved: RMS" in out and f"k1 {photo.solved_k1:.5f} ± {photo.std_k1:.5f}" in out, out
    assert linepose.linepose_addon.headless.lens_summary(photo).startswith("k1 -0.")
