# SPDX-License-Identifier: GPL-3.0-or-later
"""Live mode latency in a real Blender window (run by ``../shared/tools/blender-gui run``).

    blender-gui run tests/gui/gui_live_latency.py -- ZIP OUTDIR [N_PAIRS]

The sample photo gets N_PAIRS (default 30) line pairs: random world segments around the sample building,
projected through the sample's true camera (examples/sample/truth.json — only to make consistent test data).
After a first solve, live mode is switched on, the line tool started, and one endpoint of a paired line is
dragged with a REAL mouse drag (many small moves). Each mouse move re-solves; the probe in
linepose_addon/overlay/timing.py measures the time from the handled mouse move to the end of the overlay draw
that shows the new solve. Writes OUTDIR/latency.json and a screenshot taken after the drag (not during it:
taking a screenshot stalls the X server).
"""

import importlib.util
import json
import os
import sys
import time

import bpy
import gui
import numpy as np

# guilib.py sits next to this script; blender --python does not put this folder on sys.path: load it by its path
_spec = importlib.util.spec_from_file_location("guilib", os.path.join(os.path.dirname(__file__), "guilib.py"))
guilib = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(guilib)

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP, OUT = argv[0], argv[1]
N_PAIRS = int(argv[2]) if len(argv) > 2 else 30
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
os.makedirs(OUT, exist_ok=True)
RESULT = {"errors": []}


def addon():
    import importlib

    return importlib.import_module("bl_ext.user_default.linepose")


def img_area():
    return guilib.area('IMAGE_EDITOR')


region = guilib.region
override = guilib.override


def step_setup():
    bpy.context.preferences.view.show_splash = False
    gui.key("Escape")
    res = bpy.ops.extensions.package_install_files(filepath=ZIP, repo="user_default", enable_on_install=True)
    print("install", res, flush=True)
    scr = bpy.context.window_manager.windows[0].screen
    v3d = next(a for a in scr.areas if a.type == 'VIEW_3D')
    v3d.type = 'IMAGE_EDITOR'


def step_data():
    lp = addon()
    headless = lp.linepose_addon.headless
    from bl_ext.user_default.linepose.solver import Intrinsics
    from bl_ext.user_default.linepose.solver.geometry import project_points

    scene = bpy.context.scene
    photo = headless.add_photo(scene, os.path.join(SAMPLE, "photo.jpg"))
    with open(os.path.join(SAMPLE, "truth.json")) as fh:
        truth = json.load(fh)["cameras"]["photo"]
    ki = truth["intrinsics"]
    K = Intrinsics(width=ki["width"], height=ki["height"], fx=ki["fx"], fy=ki["fy"], cx=ki["cx"], cy=ki["cy"])
    R, t = np.array(truth["rotation"]), np.array(truth["translation"])
    photo.focal_unit = 'PX'
    photo.focal_px = ki["fx"]
    rng = np.random.default_rng(5)
    C = -R.T @ t
    made = 0
    while made < N_PAIRS:
        X = C + R.T @ np.array([rng.uniform(-6, 6), rng.uniform(-4, 4), rng.uniform(14, 24)])
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        seg = np.array([X, X + rng.uniform(2.0, 5.0) * d])
        uv = project_points(R, t, K, seg)
        if not (np.all(uv > 20) and np.all(uv[:, 0] < K.width - 20) and np.all(uv[:, 1] < K.height - 20)):
            continue
        if np.linalg.norm(uv[1] - uv[0]) < 80:
            continue
        uv = uv + rng.normal(0, 0.5, uv.shape)
        l2 = photo.lines_2d.add()
        l2.uid = lp.linepose_addon.properties.new_uid(photo.lines_2d)
        l2.p1, l2.p2 = uv[0].tolist(), uv[1].tolist()
        l3 = photo.lines_3d.add()
        l3.uid = lp.linepose_addon.properties.new_uid(photo.lines_3d)
        l3.p1, l3.p2 = seg[0].tolist(), seg[1].tolist()
        headless.pair_lines(photo, l2.uid, l3.uid)
        made += 1
    t0 = time.perf_counter()
    for _ in range(10):
        headless.solve_photo(scene, photo, use_last_pose=True)
    RESULT["solve_ms"] = (time.perf_counter() - t0) / 10 * 1000.0
    RESULT["n_pairs"] = len(photo.pairs)
    RESULT["rms_before"] = photo.rms_px
    area = img_area()
    area.spaces.active.image = photo.image
    area.spaces.active.show_region_ui = True
    with override(area):
        bpy.ops.image.view_all(fit_view=True)
    scene.linepose.snap_edges = False        # measure the live solve, not the snapping (runs on release only)
    scene.linepose.live_solve = True
    photo.active_line_2d_index = 0
    with override(area):
        print("draw_lines", bpy.ops.linepose.draw_lines('INVOKE_DEFAULT'), flush=True)


def step_drag():
    lp = addon()
    lp.linepose_addon.overlay.timing.reset()
    photo = bpy.context.scene.linepose.photos[0]
    RESULT["rotation_before"] = list(photo.rotation)
    area = img_area()
    reg = region(area)
    w, h = photo.image.size[:]
    ln = photo.lines_2d[0]
    x, y = reg.view2d.view_to_region(ln.p2[0] / w, 1.0 - ln.p2[1] / h, clip=False)
    sx, sy = gui.to_screen(reg, x, y)
    RESULT["drag_from_px"] = list(ln.p2)
    gui.drag(int(sx), int(sy), int(sx) + 60, int(sy) + 25, steps=40, seconds=3.0)


def step_report():
    lp = addon()
    timing = lp.linepose_addon.overlay.timing
    photo = bpy.context.scene.linepose.photos[0]
    RESULT["latency"] = timing.summary()
    RESULT["rms_after"] = photo.rms_px
    RESULT["drag_to_px"] = list(photo.lines_2d[0].p2)
    RESULT["rotation_after"] = list(photo.rotation)
    gui.shot(os.path.join(OUT, "live_after.png"))


def finish():
    try:
        with open(os.path.join(OUT, "latency.json"), "w") as fh:
            json.dump(RESULT, fh, indent=1)
        print("LIVE-LATENCY", json.dumps(RESULT.get("latency")), "solve_ms", RESULT.get("solve_ms"), flush=True)
    finally:
        print("GUI-LATENCY-DONE", flush=True)
        gui.quit()


STEPS = [(step_setup, 1.5), (step_data, 2.0), (step_drag, 4.5), (step_report, 0.5), (finish, 0.1)]


gui.later(lambda: guilib.run_steps(STEPS, RESULT["errors"], finish), 3.0)
