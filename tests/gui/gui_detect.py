# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines and Suggest Pairs in a real Blender window (run by ``../shared/tools/blender-gui``).

    blender-gui run tests/gui/gui_detect.py -- ZIP OUTDIR

Installs the extension zip, appends the sample model, adds the sample photo and starts the line tool; draws 4
lines with REAL mouse drags near 4 edges of the photo (a person's drawing: inside the visible piece, a pixel or
two off) and pairs each with its model edge (the world line of the sample's pairs file, as picking the edge in
Edit Mode would give); then Solve, Detect Lines, Suggest Pairs, Reject one suggestion, Accept All, Solve, undo
and redo the Accept, and a REAL click on a detected edge that is not yet a line (it becomes a 2D line). A
screenshot after each step goes to OUTDIR; OUTDIR/result.json holds the figures; prints "GUI-DETECT-DONE".
"""

import importlib.util
import json
import os
import sys

import bpy
import gui
import numpy as np

_spec = importlib.util.spec_from_file_location("guilib", os.path.join(os.path.dirname(__file__), "guilib.py"))
guilib = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(guilib)

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP, OUT = argv[0], argv[1]
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
HAND = (64, 12, 7, 63)                     # the 4 shipped pairs drawn by hand (spread over the photo)
os.makedirs(OUT, exist_ok=True)
RESULT = {"steps": [], "errors": []}
log, shot = guilib.recorder("gui-detect", OUT, RESULT["steps"])
ADDON = "bl_ext.user_default.linepose"


def photo():
    s = bpy.context.scene.linepose
    return s.photos[s.active_photo_index]


def img_area():
    return guilib.area('IMAGE_EDITOR')


def op(name, **kw):
    """Run a LinePose operator as its sidebar button would (Image Editor context, then the undo step the window
    manager pushes after a button's operator); returns its result."""
    with guilib.override(img_area()):
        res = getattr(bpy.ops.linepose, name)(**kw)
        bpy.ops.ed.undo_push(message=f"LinePose: {name}")
    log(f"{name} {res}")
    return res


def step_sidebar_tab():
    """A click on the sidebar's LinePose tab (the last of the vertical tabs at its right edge: Tool, Image, View,
    Scopes, LinePose in Blender 4.3's Image Editor)."""
    ui = guilib.region(img_area(), 'UI')
    x, top = gui.to_screen(ui, ui.width, ui.height)
    gui.click(int(x) - 11, int(top) + 244)


def to_screen(p):
    reg = guilib.region(img_area())
    w, h = photo().image.size[:]
    x, y = reg.view2d.view_to_region(p[0] / w, 1.0 - p[1] / h, clip=False)
    return gui.to_screen(reg, x, y)


# --- steps -------------------------------------------------------------------------------------------------

def step_start():
    bpy.context.preferences.view.show_splash = False
    gui.key("Escape")


def step_install():
    guilib.install_and_load_sample(ZIP, SAMPLE, log)
    scr = bpy.context.window_manager.windows[0].screen
    big = max(scr.areas, key=lambda a: a.width * a.height)
    big.type = 'IMAGE_EDITOR'


def step_photo():
    area = img_area()
    with guilib.override(area):
        log(f"add_photo {bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, 'photo.jpg'))}")
    p = photo()
    with open(os.path.join(SAMPLE, "photo_pairs.json")) as fh:
        doc = json.load(fh)
    p.focal_unit, p.focal_px = 'PX', float(doc["intrinsics"]["fx"])
    area.spaces.active.image = p.image
    area.spaces.active.show_region_ui = True
    try:
        guilib.region(area, 'UI').active_panel_category = "LinePose"
    except (AttributeError, TypeError, ValueError) as exc:     # read-only before Blender 4.4
        log(f"panel category: {exc}")
    with guilib.override(area):
        bpy.ops.image.view_all(fit_view=True)
        log(f"draw_lines {bpy.ops.linepose.draw_lines('INVOKE_DEFAULT')}")
    RESULT["pairs"] = [doc["pairs"][i] for i in HAND]


def drag(k):
    def fn():
        a, b = np.array(RESULT["pairs"][k]["image"], dtype=float)
        rng = np.random.default_rng(k)
        ends = [q + rng.uniform(-1.5, 1.5, 2) for q in (a + 0.1 * (b - a), b - 0.1 * (b - a))]
        (x1, y1), (x2, y2) = (to_screen(q) for q in ends)
        RESULT.setdefault("n_before", []).append(len(photo().lines_2d))
        gui.drag(int(x1), int(y1), int(x2), int(y2))
    return fn


def step_pair_hand_lines():
    """Each drawn line with its model edge (the world line a click on the mesh edge would add)."""
    p = photo()
    hl = __import__(ADDON + ".linepose_addon.headless", fromlist=["pair_lines"])
    log(f"{len(p.lines_2d)} lines drawn")
    for line, pair in zip(p.lines_2d, RESULT["pairs"]):
        l3 = p.lines_3d.add()
        l3.uid = hl.new_uid(p.lines_3d)
        l3.p1, l3.p2, l3.source = pair["world"][0], pair["world"][1], "Building"
        hl.pair_lines(p, line.uid, l3.uid)
    bpy.ops.ed.undo_push(message="LinePose: pair hand lines")
    shot("hand_pairs")


def step_solve():
    op("solve")
    p = photo()
    RESULT.setdefault("solves", []).append({"pairs": len(p.pairs), "rms_px": p.rms_px, "inliers": p.n_inliers})


def step_detect():
    """Detect Lines as the sidebar button starts it: a job (band after band, the status bar shows its progress)."""
    with guilib.override(img_area()):
        log(f"detect_lines {bpy.ops.linepose.detect_lines('INVOKE_DEFAULT')}")
    RESULT["detections_at_start"] = len(photo().detections)


def step_detect_done():
    progress = __import__(ADDON + ".linepose_addon.operators.progress", fromlist=["running"])
    RESULT["detect_job_running"] = progress.running()
    RESULT["detections"] = len(photo().detections)
    RESULT["detect_seconds"] = photo().detect_seconds


def step_suggest():
    op("suggest_pairs")
    RESULT["suggestions"] = len(photo().suggestions)


def step_scroll_sidebar():
    """Scroll the sidebar down (mouse wheel over it) so that the Detect & Suggest panel shows."""
    ui = guilib.region(img_area(), 'UI')
    x, y = gui.to_screen(ui, ui.width * 0.5, ui.height * 0.5)
    gui._x("mousemove", int(x), int(y), *(["click", "5"] * 12))


def later_shot(name):
    return lambda: shot(name)


def step_reject():
    op("reject_suggestion", index=0)
    RESULT["after_reject"] = len(photo().suggestions)


def step_accept():
    op("accept_suggestions", index=-1)
    RESULT["pairs_after_accept"] = len(photo().pairs)


def step_solve_after():
    step_solve()


def step_undo():
    with guilib.override(img_area()):
        bpy.ops.ed.undo()          # the solve
        bpy.ops.ed.undo()          # the accept
    RESULT["pairs_after_undo"] = len(photo().pairs)
    RESULT["suggestions_after_undo"] = len(photo().suggestions)
    log(f"undo: {RESULT['pairs_after_undo']} pairs, {RESULT['suggestions_after_undo']} suggestions")


def step_redo():
    with guilib.override(img_area()):
        bpy.ops.ed.redo()
        bpy.ops.ed.redo()
    RESULT["pairs_after_redo"] = len(photo().pairs)
    log(f"redo: {RESULT['pairs_after_redo']} pairs")


def step_click_detection():
    """A real click on a strong detected edge that no 2D line covers yet."""
    p = photo()
    reg = guilib.region(img_area())
    ui = guilib.region(img_area(), 'UI')
    left, top = gui.to_screen(reg, 0, reg.height)
    right = gui.to_screen(ui, 0, 0)[0] if ui.width > 1 else gui.to_screen(reg, reg.width, 0)[0]
    bottom = gui.to_screen(reg, 0, 0)[1]
    used = [(np.array(ln.p1), np.array(ln.p2)) for ln in p.lines_2d]
    for d in p.detections:
        a, b = np.array(d.p1), np.array(d.p2)
        if np.hypot(*(b - a)) < 60:
            continue
        m = 0.5 * (a + b)
        if any(np.hypot(*(m - 0.5 * (u + v))) < 20 for u, v in used):
            continue
        x, y = to_screen(m)
        if left + 30 < x < right - 30 and top + 30 < y < bottom - 30:
            RESULT["n_lines_before_click"] = len(p.lines_2d)
            RESULT["clicked"] = m.tolist()
            gui.click(int(x), int(y))
            return
    log("no free detection to click")


def step_after_click():
    p = photo()
    RESULT["n_lines_after_click"] = len(p.lines_2d)
    last = p.lines_2d[-1]
    RESULT["clicked_line"] = [list(last.p1), list(last.p2)]


def finish():
    try:
        with open(os.path.join(OUT, "result.json"), "w") as fh:
            json.dump(RESULT, fh, indent=1)
    finally:
        print("GUI-DETECT-DONE", flush=True)
        gui.quit()


STEPS = [(step_start, 1.0), (step_install, 2.0), (step_photo, 2.5), (step_sidebar_tab, 1.5)]
for _k in range(len(HAND)):
    STEPS.append((drag(_k), 1.6))
STEPS += [(step_pair_hand_lines, 1.0), (step_solve, 1.0), (step_detect, 4.0), (step_detect_done, 0.5),
          (later_shot("detected"), 0.5),
          (step_suggest, 1.0), (step_scroll_sidebar, 1.5), (later_shot("suggested"), 0.5), (step_reject, 0.5),
          (step_accept, 0.5),
          (step_solve_after, 1.5), (later_shot("accepted_solved"), 0.5), (step_undo, 1.0), (step_redo, 1.0),
          (step_click_detection, 1.5), (step_after_click, 1.0), (later_shot("clicked_detection"), 0.5),
          (finish, 0.1)]
gui.later(lambda: guilib.run_steps(STEPS, RESULT["errors"], finish), 2.0)
