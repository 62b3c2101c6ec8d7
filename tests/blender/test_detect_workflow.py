# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines / Suggest Pairs through the installed add-on, on the shipped sample (bpy wheel):

- the operators: Detect, Suggest, Accept one, Reject one, Accept All, Solve; a click's helper turns a detection
  into a 2D line;
- ``headless.auto_pairs`` from 4 of the shipped pairs: at least 40 pairs, all on their model edges (checked
  against the sample's truth), the camera close to the truth;
- bad input changes nothing: Detect without a readable image, Suggest without a camera, Suggest with the model
  out of view, Accept / Reject an index that is not there.
"""

import json
import os

import bpy
import numpy as np
import pytest


@pytest.fixture
def hl(linepose):
    import importlib

    return importlib.import_module(linepose.__name__ + ".linepose_addon.headless")


def _photo_with_pairs(hl, sample, name="photo", keep=(64, 12, 7, 63)):
    scene = bpy.context.scene
    photo = hl.add_photo(scene, os.path.join(sample, name + ".jpg"))
    hl.import_pairs(scene, photo, os.path.join(sample, name + "_pairs.json"))
    uids = [(p.line_2d_uid, p.line_3d_uid) for p in photo.pairs]
    for i, (u2, u3) in enumerate(uids):
        if i not in keep:
            hl.remove_line_2d(photo, u2)
            hl.remove_line_3d(photo, u3)
    for ln in photo.lines_3d:
        ln.source = "Building"
    return scene, photo


def _truth_offsets(sample, name, photo, linepose):
    """Largest distance (px) of each pair's 2D ends from its 3D line projected by the true camera."""
    cam = json.load(open(os.path.join(sample, "truth.json")))["cameras"][name]
    R, t = np.array(cam["rotation"]), np.array(cam["translation"])
    k = cam["intrinsics"]
    K = linepose.solver.Intrinsics(k["width"], k["height"], k["fx"], k["fy"], k["cx"], k["cy"])
    from importlib import import_module

    project = import_module(linepose.__name__ + ".solver.geometry").project_points
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    out = []
    for p in photo.pairs:
        a, b = project(R, t, K, np.array([l3[p.line_3d_uid].p1, l3[p.line_3d_uid].p2], dtype=float))
        u = (b - a) / np.linalg.norm(b - a)
        n = np.array([-u[1], u[0]])
        seg = np.array([l2[p.line_2d_uid].p1, l2[p.line_2d_uid].p2], dtype=float)
        out.append(float(np.abs((seg - a) @ n).max()))
    return np.array(out), np.array(cam["camera_center"])


def test_operators_detect_suggest_accept_reject(hl, sample):
    scene, photo = _photo_with_pairs(hl, sample)
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    assert bpy.ops.linepose.detect_lines() == {'FINISHED'}
    assert len(photo.detections) > 300
    assert bpy.ops.linepose.suggest_pairs() == {'FINISHED'}
    n = len(photo.suggestions)
    assert n >= 30
    first = (tuple(photo.suggestions[0].p1), tuple(photo.suggestions[0].p2))
    assert bpy.ops.linepose.accept_suggestions(index=0) == {'FINISHED'}
    assert len(photo.pairs) == 5 and len(photo.suggestions) == n - 1
    assert tuple(photo.lines_2d[-1].p1) == pytest.approx(first[0], abs=1e-3)
    rejected = tuple(photo.suggestions[0].p1)
    assert bpy.ops.linepose.reject_suggestion(index=0) == {'FINISHED'}
    assert len(photo.rejected) == 1 and len(photo.suggestions) == n - 2
    assert bpy.ops.linepose.suggest_pairs() == {'FINISHED'}      # the rejected one is not suggested again
    assert all(tuple(s.p1) != pytest.approx(rejected, abs=1e-3) for s in photo.suggestions)
    assert bpy.ops.linepose.accept_suggestions(index=-1) == {'FINISHED'}
    assert len(photo.suggestions) == 0 and len(photo.pairs) >= 30
    assert bpy.ops.linepose.solve() == {'FINISHED'}
    assert photo.rms_px < 1.0
    # a click on a detected edge's position: the helper the line tool uses
    d = photo.detections[5]
    mid = (0.5 * (d.p1[0] + d.p2[0]), 0.5 * (d.p1[1] + d.p2[1]))
    k = hl.detection_at(photo, mid, 2.0)
    assert k is not None and k <= 5
    assert hl.detection_along(photo, d.p1, d.p2, 2.0) is not None
    assert bpy.ops.linepose.detection_to_line(index=k) == {'FINISHED'}


def test_auto_pairs_from_four_hand_pairs(hl, sample, linepose):
    scene, photo = _photo_with_pairs(hl, sample)
    hl.solve_photo(scene, photo)
    out = hl.auto_pairs(scene, photo, rounds=4)
    off, C = _truth_offsets(sample, "photo", photo, linepose)
    print(f"\nauto_pairs: {out.added} pairs added in {out.rounds} rounds ({', '.join(f'{s:.2f}' for s in out.seconds)}"
          f" s), {np.mean(off[4:] <= 1.5):.0%} within 1.5 px of the truth, camera "
          f"{np.linalg.norm(out.result.camera_center - C) * 1000:.1f} mm off")
    assert out.added >= 40
    assert np.mean(off[4:] <= 1.5) >= 0.97
    assert np.linalg.norm(out.result.camera_center - C) < 0.02


def _unchanged(photo):
    return (len(photo.lines_2d), len(photo.lines_3d), len(photo.pairs), len(photo.detections),
            len(photo.suggestions), photo.solved)


def test_bad_input_changes_nothing(hl, sample):
    scene, photo = _photo_with_pairs(hl, sample)
    before = _unchanged(photo)
    with pytest.raises(hl.LinePoseError, match="No camera"):
        hl.suggest_pairs(scene, photo)                               # not solved, no camera object
    assert _unchanged(photo) == before
    assert bpy.ops.linepose.suggest_pairs.poll() is False
    with pytest.raises(hl.LinePoseError, match="No suggestion"):
        hl.accept_suggestions(photo, [3])
    with pytest.raises(hl.LinePoseError, match="No suggestion"):
        hl.reject_suggestion(photo, 0)
    with pytest.raises(hl.LinePoseError, match="Region"):
        hl.detect_lines(photo, region=(5000, 5000, 6000, 6000))
    # a camera looking away from the model
    cam = bpy.data.objects.new("Away", bpy.data.cameras.new("Away"))
    scene.collection.objects.link(cam)
    cam.location = (0.0, 60.0, 3.0)
    cam.rotation_euler = (1.5708, 0.0, 0.0)                          # looks along +Y, away from the house
    bpy.context.view_layer.update()
    photo.camera = cam
    with pytest.raises(hl.LinePoseError, match="in view"):
        hl.suggest_pairs(scene, photo, from_camera=True, objects=["Building"])
    assert _unchanged(photo)[:3] == before[:3] and len(photo.suggestions) == 0
    # a photo whose image is missing on disk
    img = bpy.data.images.new("missing", 4, 4)
    img.source = 'FILE'
    img.filepath = os.path.join(sample, "not_there.jpg")
    photo.image = img
    with pytest.raises(hl.PhotoError):
        hl.detect_lines(photo)
    with pytest.raises(RuntimeError, match="cannot be read"):         # the operator's report (an error)
        bpy.ops.linepose.detect_lines()
    assert len(photo.detections) == 0


def test_detect_lines_as_a_job_says_its_steps_and_a_cancel_changes_nothing(hl, sample, linepose):
    """From the UI, Detect Lines is a job (reading the photo, its bands, grouping; Esc cancels): run to the end
    it gives the plain call's detections; cancelled at any step, the photo keeps the detections it had."""
    import importlib

    det = importlib.import_module(linepose.__name__ + ".linepose_addon.core.detection")
    jobs = importlib.import_module(linepose.__name__ + ".linepose_addon.jobs")
    _scene, photo = _photo_with_pairs(hl, sample)
    seen = []
    plain = hl.detect_lines(photo, region=(0, 0, 900, 700), progress=lambda f, m: seen.append((f, m)))
    messages = [m for _f, m in seen]
    assert messages[0] == "Reading the photo" and messages[-1] == "Grouping edges" and "Finding edges" in messages
    assert [f for f, _m in seen] == sorted(f for f, _m in seen)
    kept = [tuple(d.p1) for d in photo.detections]
    assert len(kept) == len(plain) > 50
    for at in range(3):
        steps = det.detect_lines_steps(photo)
        for _ in range(at + 1):
            next(steps)
        with pytest.raises(jobs.JobCancelled):
            steps.throw(jobs.JobCancelled())
        assert [tuple(d.p1) for d in photo.detections] == kept
    whole = jobs.run_inline(det.detect_lines_steps(photo, store=False))
    assert [tuple(d.p1) for d in photo.detections] == kept          # store=False leaves them
    assert np.array_equal(whole.p1, hl.detect_lines(photo).p1)
    # the operator's job: its first step taken in invoke (the checks), the rest run by the UI; its end stores
    op = importlib.import_module(linepose.__name__ + ".linepose_addon.operators.detect")
    steps = det.detect_lines_steps(photo, region=(0, 0, 900, 700), store=False)
    D = jobs.run_inline(jobs.resumed(next(steps), steps))
    assert np.array_equal(D.p1, plain.p1)
    photo.detections.clear()
    kind, message = op.LINEPOSE_OT_detect_lines._store(photo.name, D)
    assert kind == {'INFO'} and message.startswith(f"Detected {len(plain)} straight edges")
    assert len(photo.detections) == len(plain)
    kind, message = op.LINEPOSE_OT_detect_lines._store("no such photo", D)
    assert kind == {'WARNING'} and "is gone" in message and len(photo.detections) == len(plain)


def test_detect_in_box_region_and_its_poll(hl, sample, linepose):
    """Detect in Box: the dragged box becomes a photo region clipped to the photo (a thin or outside box is none);
    without an Image Editor showing the photo the button is disabled and says why. (The drag itself runs in a
    real window: tests/gui/test_gui_detect.py.)"""
    import importlib

    box = importlib.import_module(linepose.__name__ + ".linepose_addon.operators.detect_box")
    size = (1280, 960)
    assert box.box_region((800.4, 600.0), (300.0, 200.5), size) == (300.0, 200.5, 800.4, 600.0)
    assert box.box_region((-50, -20), (100, 2000), size) == (0.0, 0.0, 100.0, 960.0)
    assert box.box_region((10, 10), (11.5, 500), size) is None                 # thinner than 3 px
    assert box.box_region((1300, 10), (1400, 500), size) is None               # right of the photo
    _photo_with_pairs(hl, sample)
    before = len(bpy.context.scene.linepose.photos[0].detections)
    assert not bpy.ops.linepose.detect_lines_box.poll()
    with pytest.raises(RuntimeError, match="Show the photo in an Image Editor"):
        bpy.ops.linepose.detect_lines_box('INVOKE_DEFAULT')
    assert len(bpy.context.scene.linepose.photos[0].detections) == before
