# SPDX-License-Identifier: GPL-3.0-or-later
"""Long work as jobs (linepose_addon/jobs.py) headless: bake and projection as steps with progress, the same
results as the plain calls, and a cancel (Esc in the UI) at any step leaves nothing behind.

The UI runner itself (operators/progress.py: status bar, Blender's own bake job, the report that comes last)
runs in a real window in tests/gui/test_gui_ux.py; here its status bar drawing is checked with a stand-in layout.
"""

import importlib
import os

import bpy
import chessboard
import numpy as np
import pytest
from mathutils import Matrix


@pytest.fixture
def mods(linepose):
    names = ("jobs", "bake", "projection", "camera", "operators.progress", "operators.draw", "operators.texture")
    out = {n: importlib.import_module(f"{linepose.__name__}.linepose_addon.{n}") for n in names}
    out["solver"] = importlib.import_module(f"{linepose.__name__}.solver")
    return out


# --- the step protocol ------------------------------------------------------------------------------------

def _job(mods, log, fail=False):
    jobs = mods["jobs"]

    def steps():
        log.append("start")
        try:
            yield jobs.Progress(0.1, "first")
            log.append("first done")
            for _ in range(3):                   # waiting for worker threads: the same step again
                yield jobs.Progress(0.5, "second")
            if fail:
                raise ValueError("no way")
            yield jobs.Progress(0.8, "last")
            return "result"
        finally:
            log.append("cleanup")
    return steps()


def test_run_inline_reports_each_progress_once_and_returns(mods):
    log, seen = [], []
    res = mods["jobs"].run_inline(_job(mods, log), lambda f, m: seen.append((f, m)))
    assert res == "result" and seen == [(0.1, "first"), (0.5, "second"), (0.8, "last")]
    assert log == ["start", "first done", "cleanup"]
    assert mods["jobs"].run_inline(_job(mods, [])) == "result"


def test_a_step_error_comes_out_after_the_job_cleaned_up(mods):
    log = []
    with pytest.raises(ValueError, match="no way"):
        mods["jobs"].run_inline(_job(mods, log, fail=True))
    assert log == ["start", "first done", "cleanup"]


def test_percent_is_clamped(mods):
    pct = mods["jobs"].percent
    assert (pct(-1), pct(0.004), pct(0.5), pct(1.7)) == (0, 0, 50, 100)


# --- bake and projection as jobs ----------------------------------------------------------------------------

def _scene(mods, scene):
    """A quad with a UV map in front of two cameras with small photos."""
    me = bpy.data.meshes.new("quad")
    me.from_pydata([(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)], [], [(0, 1, 2, 3)])
    uv = me.uv_layers.new(name="UVMap")
    for loop, (u, v) in zip(me.loops, [(0, 0), (1, 0), (1, 1), (0, 1)]):
        uv.data[loop.index].uv = (u, v)
    obj = bpy.data.objects.new("Quad", me)
    scene.collection.objects.link(obj)
    views = []
    K = mods["solver"].Intrinsics(width=64, height=48, fx=60.0)
    for k, C in enumerate((np.array([1.0, -3.0, 3.0]), np.array([2.5, -2.0, 2.5]))):
        cam = bpy.data.objects.new(f"cam{k}", bpy.data.cameras.new(f"cam{k}"))
        scene.collection.objects.link(cam)
        mods["camera"].apply_intrinsics(cam, scene, K)
        cam.matrix_world = mods["camera"].pose_to_blender_matrix_world(*chessboard.look_at(C, (1.0, 1.0, 0.0)))
        img = bpy.data.images.new(f"photo{k}", 64, 48)
        img.pixels.foreach_set(np.random.default_rng(k).uniform(0, 1, 64 * 48 * 4).astype(np.float32))
        views.append(mods["projection"].PhotoView(name=f"photo{k}", image=img, camera=cam))
    obj.matrix_world = Matrix.Identity(4)
    bpy.context.view_layer.update()
    for o in scene.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    return obj, views


def _fingerprint(scene, obj, folder):
    """What a bake or projection must leave as it was when cancelled."""
    r = scene.render
    return {
        "images": sorted(i.name for i in bpy.data.images),
        "materials": sorted(m.name for m in bpy.data.materials),
        "groups": sorted(g.name for g in bpy.data.node_groups),
        "uv": [u.name for u in obj.data.uv_layers],
        "slots": [s.material.name if s.material else None for s in obj.material_slots],
        "props": sorted(obj.keys()),
        "render": (r.engine, r.bake.margin, r.bake.use_clear, r.bake.target, scene.cycles.samples),
        "selected": sorted(o.name for o in scene.objects if o.select_get()),
        "active": bpy.context.view_layer.objects.active.name,
        "files": sorted(os.listdir(folder)),
    }


def _advance(steps, n):
    """Run a job to its ``n``-th distinct step (0: the first) and stop at that yield; returns the messages seen
    (a Progress repeated while worker threads run counts once)."""
    seen = [next(steps).message]
    while len(seen) <= n:
        msg = next(steps).message
        if msg != seen[-1]:
            seen.append(msg)
    return seen


BAKE_STEPS = ["texels", "photo 1/2 (photo0)", "photo 2/2 (photo1)", "leveling", "view selection", "blending",
              "margin", "writing images"]


def test_bake_as_steps_gives_the_plain_bake_and_says_each_step(mods, scene, tmp_path):
    obj, views = _scene(mods, scene)
    bake = mods["bake"]
    opt = bake.BakeOptions(size=32, margin=2)
    seen = []
    res = bake.bake_photos(scene, obj, views, str(tmp_path / "a.png"), opt, progress=lambda f, m: seen.append((f, m)))
    assert [m for _f, m in seen] == BAKE_STEPS + ["done"]
    assert [f for f, _m in seen] == sorted(f for f, _m in seen)            # the fractions only grow
    steps = bake.bake_steps(scene, obj, views, str(tmp_path / "b.png"), opt)
    items = []
    try:
        while True:
            items.append(next(steps))
    except StopIteration as stop:
        res2 = stop.value
    assert all(isinstance(i, mods["jobs"].Progress) for i in items)
    assert res2.coverage == pytest.approx(res.coverage) and np.array_equal(res2.covered, res.covered)
    assert np.array_equal(res2.linear, res.linear) and res.coverage > 0.5
    assert [p.gain for p in res2.leveling.photos] == [p.gain for p in res.leveling.photos]


@pytest.mark.parametrize("at", range(len(BAKE_STEPS)))
def test_a_cancelled_bake_leaves_nothing_behind(mods, scene, tmp_path, at):
    """Esc at any step (before the texels, each photo, leveling, view selection, blend, margin, writing):
    everything as it was — no file, no image, material or node group, the render settings, selection and UV
    maps (Smart UV Project's is removed again)."""
    obj, views = _scene(mods, scene)
    bake, jobs = mods["bake"], mods["jobs"]
    obj.data.uv_layers.remove(obj.data.uv_layers["UVMap"])     # Smart UV Project makes one for the bake
    before = _fingerprint(scene, obj, str(tmp_path))
    steps = bake.bake_steps(scene, obj, views, str(tmp_path / "t.png"), bake.BakeOptions(size=32, smart_uv=True))
    assert _advance(steps, at) == BAKE_STEPS[:at + 1]
    with pytest.raises(jobs.JobCancelled):
        steps.throw(jobs.JobCancelled())
    assert _fingerprint(scene, obj, str(tmp_path)) == before


def test_a_bake_cancelled_while_the_photos_are_evaluated_stops_its_threads(mods, scene, tmp_path, monkeypatch):
    """The photos are evaluated on worker threads, and the job yields its step again while it waits for them:
    Esc then drops the parts not started, waits for the running ones and leaves nothing behind."""
    import threading
    import time

    obj, views = _scene(mods, scene)
    bake, jobs = mods["bake"], mods["jobs"]
    started = []

    def slow(*args, **kw):
        started.append(1)
        time.sleep(0.5)
        return evaluate(*args, **kw)
    evaluate = bake.view_texels
    monkeypatch.setattr(bake, "view_texels", slow)
    before = _fingerprint(scene, obj, str(tmp_path))
    n_threads = threading.active_count()
    steps = bake.bake_steps(scene, obj, views, str(tmp_path / "t.png"), bake.BakeOptions(size=32))
    items = [next(steps) for _ in range(4)]                 # texels, photo 1/2, photo 2/2, photo 2/2 again
    assert [i.message for i in items] == BAKE_STEPS[:3] + [BAKE_STEPS[2]] and items[3] == items[2]
    with pytest.raises(jobs.JobCancelled):
        steps.throw(jobs.JobCancelled())
    assert len(started) == len(bake._parts(1000)) - 1           # photo 1's parts ran, photo 2's were dropped
    assert threading.active_count() == n_threads and _fingerprint(scene, obj, str(tmp_path)) == before


@pytest.mark.parametrize("at", range(3))
def test_a_cancelled_projection_leaves_nothing_behind(mods, scene, tmp_path, at):
    obj, views = _scene(mods, scene)
    proj, jobs = mods["projection"], mods["jobs"]
    before = _fingerprint(scene, obj, str(tmp_path))
    steps = proj.project_steps(scene, obj, views)
    if at < 2:
        _advance(steps, at)
        with pytest.raises(jobs.JobCancelled):
            steps.throw(jobs.JobCancelled())
        assert _fingerprint(scene, obj, str(tmp_path)) == before
    else:                                   # run to the end: the projection materials
        mats = jobs.run_inline(steps)
        assert [s.material for s in obj.material_slots] == mats and obj.get(proj.PROP_ORIGINALS) is not None


def test_bake_file_browser_opens_beside_the_photo_then_beside_the_blend(mods, scene, tmp_path):
    obj, _views = _scene(mods, scene)
    tex = mods["operators.texture"]
    ctx = bpy.context
    assert tex.default_bake_path(ctx, obj) == "Quad_photo.png"          # nothing known: just the name
    photos = tmp_path / "photos"
    photos.mkdir()
    img = bpy.data.images["photo0"]
    img.filepath_raw = str(photos / "photo0.png")
    img.save()
    p = scene.linepose.photos.add()
    p.name, p.image = "photo0", img
    assert tex.default_bake_path(ctx, obj) == str(photos / "Quad_photo.png")
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    assert tex.default_bake_path(ctx, bpy.data.objects["Quad"]) == str(tmp_path / "Quad_photo.png")


# --- status bars --------------------------------------------------------------------------------------------

class _Layout:
    """Records what a status bar draw function puts into the layout."""

    def __init__(self, log):
        self.log = log
        self.ui_units_x = 0

    def row(self, **_kw):
        return self

    def label(self, text="", icon='NONE'):
        self.log.append(("label", text, icon))

    def progress(self, factor=0.0, type='BAR', text=""):
        self.log.append(("progress", round(factor, 3), text))

    def separator(self, factor=1.0):
        pass

    def __getattr__(self, name):        # template_* and separator_spacer
        if name.startswith("template_") or name == "separator_spacer":
            return lambda: self.log.append((name,))
        raise AttributeError(name)


class _Header:
    def __init__(self, log):
        self.layout = _Layout(log)


def _tail(log):
    return [e[0] for e in log if e[0].startswith("template_")]


def test_line_tool_status_bar_keeps_the_report_banner_and_jobs(mods):
    """Point 4: the tool's keys as icons and words, and after them what Blender's status bar shows (reports,
    running jobs, statistics), so reports clicked meanwhile stay visible."""
    draw = mods["operators.draw"]
    log = []
    draw.draw_status_bar(_Header(log), None)
    words = [e[1] for e in log if e[0] == "label" and e[1]]
    assert "Draw / move end" in words and "Leave" in words and all(len(w) <= 16 for w in words)
    assert _tail(log) == ["template_reports_banner", "template_running_jobs", "template_status_info"]
    assert log.index(("template_reports_banner",)) > max(i for i, e in enumerate(log) if e[0] == "label")
    icons = {i.identifier for i in bpy.types.UILayout.bl_rna.functions['label'].parameters['icon'].enum_items}
    assert all(e[2] in icons for e in log if e[0] == "label")


def test_line_tool_hints_replace_and_restore_blenders_status_bar(mods):
    from bl_ui.space_statusbar import STATUSBAR_HT_header

    draw = mods["operators.draw"]
    ws = bpy.context.workspace
    original = STATUSBAR_HT_header.draw
    draw.show_hints(ws)
    try:
        assert STATUSBAR_HT_header.draw is draw.draw_status_bar
    finally:
        draw.hide_hints(ws)
    assert STATUSBAR_HT_header.draw is original


def test_job_status_bar_shows_the_step_and_its_progress(mods):
    prog, jobs = mods["operators.progress"], mods["jobs"]
    job = prog._Job("Bake Texture", iter(()), lambda r: ({'INFO'}, ""))
    job.fraction, job.message = 0.3, "baking"
    prog._CURRENT[:] = [job]
    log = []
    try:
        prog.draw_status_bar(_Header(log), None)
    finally:
        prog._CURRENT.clear()
    assert ("label", "LinePose Bake Texture:", 'TIME') in log and ("progress", 0.3, "baking 30 %") in log
    assert ("label", "Cancel", 'EVENT_ESC') in log
    assert _tail(log) == ["template_reports_banner", "template_running_jobs", "template_status_info"]
    assert jobs.percent(job.fraction) == 30 and not prog.running()
