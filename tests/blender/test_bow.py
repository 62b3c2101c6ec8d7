# SPDX-License-Identifier: GPL-3.0-or-later
"""Curved lines (issue 14, point 6): a straight edge seen through a lens that is not pinhole bows, and the snap and
solve reports say so (linepose_addon/bow.py ``bow_test``, snapping/ ``edge_bow``, linetool/photo.py
``bowed_lines``, the Solve operator's report).

- synthetic edges along circle arcs of known sagitta, and straight ones at random angles, with noise;
- points along a line as a lens bends it (a line's samples, issue 10), against steps and hooks of clutter;
- a webcam-like photo of a printed chessboard through a known barrel lens, saved as JPEG (tests/blender/
  chessboard.py): the snapped board lines bow as the lens says; the shipped pinhole sample photos give no alarm;
- the Solve report on the chessboard warns and names the pairs; on the sample it does not.
Run with -s to see the figures.
"""

import importlib
import json
import os

import bpy
import chessboard as cb
import numpy as np
import pytest
from lp_helpers import SAMPLE


@pytest.fixture(scope="module")
def snap(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.snapping")


@pytest.fixture(scope="module")
def pixels(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.image_pixels")


@pytest.fixture(scope="module")
def bow_mod(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.bow")


def _arc_edge(sag, length=200.0, w=400, h=200, noise=0.02, seed=0, ss=6):
    """An image whose dark / bright edge is a circle arc through (200 ± length/2, y) with ``sag`` px of sagitta
    (0: a straight edge at ``seed``-dependent angle); returns (image, p1, p2) of a drawn chord near the edge."""
    rng = np.random.default_rng(seed)
    ys = (np.arange(h * ss) + 0.5) / ss
    xs = (np.arange(w * ss) + 0.5) / ss
    X, Y = np.meshgrid(xs, ys)
    if sag == 0:
        a = rng.uniform(-0.3, 0.3)
        inside = (Y - 100) * np.cos(a) - (X - 200) * np.sin(a) > 0
        p1 = np.array([200 - length / 2 * np.cos(a), 100 - length / 2 * np.sin(a)])
        p2 = np.array([200 + length / 2 * np.cos(a), 100 + length / 2 * np.sin(a)])
    else:
        R = ((length / 2) ** 2 + sag ** 2) / (2 * sag)
        cx, cy = 200 + rng.uniform(-3, 3), 100 + R
        inside = (X - cx) ** 2 + (Y - cy) ** 2 <= R * R
        y_end = cy - np.sqrt(R * R - (length / 2) ** 2)
        p1, p2 = np.array([cx - length / 2, y_end - sag / 2 + 1]), np.array([cx + length / 2, y_end - sag / 2 + 1])
    img = np.where(inside, 0.8, 0.2).reshape(h, ss, w, ss).mean(axis=(1, 3))
    return img + rng.normal(0, noise, img.shape), p1, p2


@pytest.mark.parametrize("sag", [0.8, 1.0, 2.0])
def test_snapping_reports_the_bow_of_a_curved_edge(snap, sag):
    for seed in range(5):
        img, p1, p2 = _arc_edge(sag, seed=seed)
        res = snap.refine_segment(img, p1, p2)
        assert res.snapped and res.bow is not None and res.bow.significant, res.reason
        assert abs(res.bow.sagitta_px) == pytest.approx(sag, abs=0.12 * sag + 0.05)
        assert f"the edge bows {abs(res.bow.sagitta_px):.1f} px" in res.reason


def test_straight_and_faintly_curved_edges_raise_no_alarm(snap):
    for seed in range(12):
        img, p1, p2 = _arc_edge(0, seed=seed, noise=0.04)
        res = snap.refine_segment(img, p1, p2)
        assert res.snapped and not res.bow.significant and "bows" not in res.reason
        assert abs(res.bow.sagitta_px) < 0.1
    img, p1, p2 = _arc_edge(0.3, seed=3)                 # under MIN_BOW_PX: not called a bow
    assert not snap.refine_segment(img, p1, p2).bow.significant


def test_bow_test_on_a_lines_samples(bow_mod):
    """The same test on points along a line (a line's samples once lines carry them, issue 10): a straight world
    line through the barrel lens bows by what the lens says; the pinhole image of it does not."""
    rng = np.random.default_rng(0)
    world = dict(cb.grid_lines())["row 6"]
    curved = cb.photo_line(world, n=25)
    true = bow_mod.bow_test(curved)                              # exact points: the curve's own sagitta
    noisy = curved + rng.normal(0, 0.1, curved.shape)
    bow = bow_mod.bow_test(noisy, frame_diagonal_px=np.hypot(cb.WIDTH, cb.HEIGHT))
    assert bow.significant and bow.sagitta_px == pytest.approx(true.sagitta_px, abs=0.15)
    assert bow.outward((cb.WIDTH / 2, cb.HEIGHT / 2))          # barrel: the middle bulges away from the centre
    straight = cb.project(np.linspace(world[0], world[1], 25), k=(0.0, 0.0)) + rng.normal(0, 0.1, (25, 2))
    assert not bow_mod.bow_test(straight).significant
    assert bow_mod.bow_test(curved[:4]) is None                   # too few points


def test_steps_and_hooks_are_not_bows(bow_mod):
    """Clutter beside an edge shifts it in steps, a joining edge bends one end: not a lens bow."""
    t = np.linspace(0, 200, 201)
    rng = np.random.default_rng(1)
    step = np.stack([t, 50 + np.where(t > 120, 1.5, 0.0) + rng.normal(0, 0.05, t.size)], axis=1)
    hook = np.stack([t, 50 + np.where(t > 170, (t - 170) * 0.1, 0.0) + rng.normal(0, 0.05, t.size)], axis=1)
    for pts in (step, hook):
        bow = bow_mod.bow_test(pts, frame_diagonal_px=800.0)
        assert bow is not None and not bow.significant
    # bent more than any lens bends a line that short in that frame: not a lens bow either
    u = np.linspace(-1, 1, 60)
    sharp = np.stack([30 * u, 3.0 * (1 - u * u)], axis=1)
    assert bow_mod.bow_test(sharp).significant and not bow_mod.bow_test(sharp, frame_diagonal_px=1600.0).significant


@pytest.fixture(scope="module")
def chess_photo(snap, tmp_path_factory):
    """The chessboard photo as a JPEG file (``snap``: the add-on is installed, bpy saves it)."""
    assert snap is not None
    path = str(tmp_path_factory.mktemp("chess") / "chessboard.jpg")
    cb.save_jpeg(bpy, cb.render(ss=2), path, quality=80)
    return path


def _chess_array(pixels, path):
    img = bpy.data.images.load(path, check_existing=True)
    return pixels.image_array(img)


def test_chessboard_lines_through_a_barrel_lens_bow_as_the_lens_says(snap, pixels, bow_mod, chess_photo):
    arr = _chess_array(pixels, chess_photo)
    rng = np.random.default_rng(0)
    rows = []
    for name, world in cb.grid_lines()[1:-1]:
        if name in ("col 0", "col 9"):
            continue                                             # the pattern's outer edges: half an edge
        pts = cb.photo_line(world)
        true = bow_mod.bow_test(pts).sagitta_px
        a, b = pts[0] + rng.normal(0, 1.0, 2), pts[-1] + rng.normal(0, 1.0, 2)
        res = snap.refine_segment(arr, a, b)
        rows.append((name, true, res))
        if abs(true) >= 0.7 and res.bow is not None:
            assert res.bow.significant and "bows" in res.reason, (name, true, res.reason)
            assert res.bow.sagitta_px == pytest.approx(true, abs=0.25), (name, true, res.bow)
        elif abs(true) < 0.3:
            assert res.bow is None or not res.bow.significant, (name, true, res.reason)
    bowed = [r for r in rows if r[2].bow is not None and r[2].bow.significant]
    print(f"\nchessboard: {len(bowed)}/{len(rows)} lines report a bow; true vs measured sagitta: "
          + ", ".join(f"{n} {t:+.2f}/{r.bow.sagitta_px:+.2f}" for n, t, r in rows if r.bow is not None))
    assert len(bowed) >= len(rows) // 2


def test_the_pinhole_sample_photos_raise_no_alarm(snap, pixels):
    for name in ("photo", "photo2"):
        arr = pixels.image_array(bpy.data.images.load(os.path.join(SAMPLE, f"{name}.jpg"), check_existing=True))
        with open(os.path.join(SAMPLE, f"{name}_pairs.json")) as fh:
            pairs = json.load(fh)["pairs"]
        alarms = []
        for p in pairs:
            a, b = p["image"]
            res = snap.refine_segment(arr, a, b)
            bow = res.bow if res.snapped else snap.edge_bow(arr, a, b)
            if bow is not None and bow.significant:
                alarms.append((a, b, bow.sagitta_px))
        assert not alarms, alarms


def _chess_photo_with_pairs(linepose, scene, path):
    """The chessboard photo as a LinePose photo: its grid lines drawn (snapped) and paired with the world lines."""
    headless = importlib.import_module(linepose.__name__ + ".linepose_addon.headless")
    lt = importlib.import_module(linepose.__name__ + ".linepose_addon.linetool.photo")
    photo = headless.add_photo(scene, path)
    photo.focal_unit, photo.focal_px = 'PX', cb.FOCAL
    for _name, world in cb.grid_lines()[1:-1]:
        pts = cb.photo_line(world)
        line = lt.new_line(photo, tuple(pts[0]))
        line.p2 = tuple(pts[-1])
        lt.snap_line(scene, photo, line)
        l3 = photo.lines_3d.add()
        l3.uid = line.uid
        l3.p1, l3.p2 = tuple(world[0]), tuple(world[1])
        headless.pair_lines(photo, line.uid, l3.uid)
    return photo


def test_solve_report_warns_when_paired_lines_bow(linepose, scene, chess_photo, capfd):
    lt = importlib.import_module(linepose.__name__ + ".linepose_addon.linetool.photo")
    lt.clear_bows()
    photo = _chess_photo_with_pairs(linepose, scene, chess_photo)
    capfd.readouterr()
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    out = capfd.readouterr().out
    bowed = lt.bowed_lines(photo, compute=False)            # what the Solve found, as the panel reads it
    assert len(bowed) >= 4
    assert "Warning: Solved: RMS" in out and "bow up to" in out and "Estimate Distortion" in out, out
    numbers = [n for n, _b in bowed]
    assert f"the lines of pairs {', '.join(str(n) for n in sorted(numbers)[:3])}" in out
    # the advice points at Estimate Distortion (issue 10); without it, at the pose
    advice = lt.bow_advice(bowed, can_estimate=True)
    assert advice.endswith("set Estimate Distortion (Lens Distortion) to k1 and solve again")
    assert lt.bow_advice(bowed, can_estimate=False).endswith("the pose may be off")
    assert "still bow" in lt.bow_advice(bowed, can_estimate=True, undistorted=True)
    assert lt.bow_advice([], can_estimate=True) == ""


def test_solve_report_on_the_pinhole_sample_has_no_warning(linepose, scene, capfd):
    headless = importlib.import_module(linepose.__name__ + ".linepose_addon.headless")
    photo = headless.add_photo(scene, os.path.join(SAMPLE, "photo.jpg"))
    headless.import_pairs(scene, photo, os.path.join(SAMPLE, "photo_pairs.json"))
    capfd.readouterr()
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    out = capfd.readouterr().out
    assert "Info: Solved: RMS" in out and "bows" not in out
