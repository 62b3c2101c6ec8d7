# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue 14's first hour, in a real Blender window (run by ``../shared/tools/blender-gui run``).

    blender-gui run tests/gui/gui_ux.py -- ZIP OUTDIR

A webcam-like photo of a printed chessboard through a barrel lens (tests/blender/chessboard.py, saved as JPEG
into OUTDIR/photos) and a grid mesh of the board. Every step is a real click, drag or key press:

1. Add Photo (the sidebar's + and the file browser): the Image Editor shows the photo, fitted beside the sidebar;
   a second photo, then a click on the first in the photo list: the editor shows it again, fitted;
2. Draw Lines: the button stays pressed and enabled, the status bar shows the keys; lines dragged along the
   board's grid lines snap, and the curved ones are reported (the snap report says the edge bows);
3. the lines are paired with the board's world lines; Solve clicked while the tool runs: its report shows in
   the status bar beside the tool's keys, and warns that the paired lines bow;
4. a click on the pressed Drawing button stops the tool;
5. Look Through clicked in the Image Editor's sidebar: the 3D Viewport (in Top Orthographic before) looks
   through the camera, its frame fitted beside the sidebar;
6. Project Photo; Bake Texture: the file browser opens beside the photo (the .blend is unsaved) with the name
   Board_photo.png; the 2048 px bake runs as a job: the UI keeps running (a timer's ticks are recorded), the
   status bar shows LinePose's step and its progress, and LinePose's report comes last;
7. Bake Texture again, Esc while the photo is evaluated: cancelled, no file, nothing changed.

Screenshots go to OUTDIR (look at them); OUTDIR/ux.json holds what was measured; "GUI-UX-DONE" at the end.
"""

import importlib.util
import json
import os
import sys
import time

import bpy
import gui
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def _load(name, path):
    """A sibling module by its path (blender --python does not put this folder on sys.path)."""
    spec = importlib.util.spec_from_file_location(name, path)
    mod = sys.modules[name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


cb = _load("chessboard", os.path.join(os.path.dirname(HERE), "blender", "chessboard.py"))  # the photo and its lens
guilib = _load("guilib", os.path.join(HERE, "guilib.py"))
from guilib import area, need, override, region, reports, win  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP, OUT = argv[0], argv[1]
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
os.makedirs(os.path.join(OUT, "photos"), exist_ok=True)
PHOTO = os.path.join(OUT, "photos", "chessboard.jpg")
R = {"steps": [], "errors": [], "state": {}, "reports": {}}
MOD = "bl_ext.user_default.linepose.linepose_addon"
LINES = ("row 2", "row 3", "row 5", "row 6", "col 2", "col 7")     # the grid lines dragged on the photo
log, shot = guilib.recorder("gui-ux", OUT, R["steps"])
R["retries"] = guilib.RETRIES
ST = R["state"]


def mod(name):
    return __import__(f"{MOD}.{name}", fromlist=["x"])


def settings():
    return bpy.context.scene.linepose


def photo():
    return settings().photos[settings().active_photo_index]


# --- measuring what is on the screen --------------------------------------------------------------------------

def image_fit(img_area):
    """How the Image Editor shows its image: its corners in the main region against the free part beside the
    sidebar: {"inside": bool, "fill": largest share of the free width / height it takes}."""
    reg = region(img_area)
    free = mod("editors").area_free_rect(img_area)
    x0, y0 = reg.view2d.view_to_region(0.0, 0.0, clip=False)
    x1, y1 = reg.view2d.view_to_region(1.0, 1.0, clip=False)
    inside = free.x0 - 2 <= x0 and x1 <= free.x1 + 2 and free.y0 - 2 <= y0 and y1 <= free.y1 + 2
    fill = max((x1 - x0) / free.width, (y1 - y0) / free.height)
    return {"inside": bool(inside), "fill": round(float(fill), 3), "image": [x0, y0, x1, y1],
            "free": [free.x0, free.y0, free.x1, free.y1], "region_width": reg.width}


def camera_fit(v3d, cam):
    """The camera frame in the 3D Viewport against the free part of its main region."""
    reg = region(v3d)
    r3d = v3d.spaces.active.region_3d
    corners = mod("editors")._frame_corners(bpy.context.scene, cam, reg, r3d)
    free = mod("editors").area_free_rect(v3d)
    xs, ys = [p[0] for p in corners], [p[1] for p in corners]
    inside = free.x0 - 3 <= min(xs) and max(xs) <= free.x1 + 3 and free.y0 - 3 <= min(ys) and max(ys) <= free.y1 + 3
    fill = max((max(xs) - min(xs)) / free.width, (max(ys) - min(ys)) / free.height)
    return {"perspective": r3d.view_perspective, "inside": bool(inside), "fill": round(float(fill), 3),
            "frame": [min(xs), min(ys), max(xs), max(ys)], "free": [free.x0, free.y0, free.x1, free.y1]}


def data_fingerprint():
    return {"images": sorted(i.name for i in bpy.data.images), "materials": sorted(m.name for m in bpy.data.materials),
            "groups": sorted(g.name for g in bpy.data.node_groups), "engine": bpy.context.scene.render.engine,
            "slots": [s.material.name if s.material else None for s in bpy.data.objects["Board"].material_slots],
            "uv": [u.name for u in bpy.data.objects["Board"].data.uv_layers]}


# --- the scene ------------------------------------------------------------------------------------------------

def setup():
    bpy.context.preferences.view.show_splash = False
    bpy.context.preferences.view.filebrowser_display_type = 'SCREEN'
    gui.key("Escape")
    yield 1.0
    cb.save_jpeg(bpy, cb.render(), PHOTO, quality=80)
    res = bpy.ops.extensions.package_install_files(filepath=ZIP, repo="user_default", enable_on_install=True)
    log(f"install {res}; photo {PHOTO}")
    for ob in list(bpy.context.scene.objects):
        if ob.type == 'MESH':
            bpy.data.objects.remove(ob)
    board = guilib.board_mesh(cb, uv=True)
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == board)
    bpy.context.view_layer.objects.active = board
    yield from guilib.two_editor_layout()      # Image Editor | 3D Viewport, the Info editor at the bottom
    yield from guilib.linepose_tabs()
    v3d = area('VIEW_3D')
    with override(v3d):
        bpy.ops.view3d.view_axis(type='TOP')          # as the issue found it: Top Orthographic
        bpy.ops.view3d.view_selected()
    gui.key("Escape")
    yield 1.5
    shot("layout")


# --- the scenario ---------------------------------------------------------------------------------------------

def add_photos(img):
    """Point 2: Add Photo shows the photo in the Image Editor, fitted; choosing a photo in the list too."""
    ui = region(img, 'UI')
    top = {}
    for dx in (52, 46, 58, 40):          # the + / - column right of the photo list (the tabs are further right)
        top.update((yield from guilib.scan(img, dx=ui.width - dx, step=8,
                                    y_range=(win().height - (ui.y + ui.height) + 20,
                                             win().height - (ui.y + ui.height) + 110))))
        if "add_photo" in top:
            break
    before = reports()
    yield from guilib.press(need(top, "add_photo"), "add photo (+)", lambda: guilib.file_browser() is not None)
    yield 1.0
    yield from guilib.choose_file(PHOTO)
    yield from guilib.wait_closed()
    yield 2.0
    ST["added"] = {"shown": img.spaces.active.image == photo().image, "fit": image_fit(img),
                   "reports": guilib.new_reports(before)}
    log(f"photo added: {ST['added']}")
    shot("photo_added_fitted")
    with override(img):
        bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo.jpg"))
    yield 2.0
    ST["second"] = {"shown": img.spaces.active.image.name, "fit": image_fit(img)}
    rows = yield from guilib.scan(img, frac=0.3, step=6, pattern=r"(chessboard)\.jpg",
                           y_range=(win().height - (region(img, 'UI').y + region(img, 'UI').height) + 20,
                                    win().height - (region(img, 'UI').y + region(img, 'UI').height) + 120))
    yield from guilib.press(need(rows, "chessboard"), "photo list row", lambda: settings().active_photo_index == 0)
    yield 2.0
    ST["chosen"] = {"index": settings().active_photo_index, "shown": img.spaces.active.image.name,
                    "fit": image_fit(img)}
    log(f"second photo {ST['second']}; chosen again {ST['chosen']}")
    shot("photo_chosen_fitted")
    p = photo()
    p.focal_unit, p.focal_px = 'PX', cb.FOCAL
    return top


def draw_lines(img, top):
    """Points 2, 4, 5, 6: the tool's button pressed, its keys in the status bar, lines snapped and bows said."""
    draw = mod("operators.draw")
    top = yield from guilib.scan(img)
    before = reports()
    yield from guilib.press(need(top, "draw_lines"), "draw lines", lambda: draw.STATE["running"])
    yield 1.0
    from bl_ui.space_statusbar import STATUSBAR_HT_header
    ST["tool"] = {"running": draw.STATE["running"],
                  "status_bar_is_tool": STATUSBAR_HT_header.draw is draw.draw_status_bar}
    shot("tool_running_button_pressed")
    reg = region(img)
    size = tuple(photo().image.size)
    world = dict(cb.grid_lines())
    rng = np.random.default_rng(2)
    ST["snaps"] = {}
    for name in LINES:
        pts = cb.photo_line(world[name], inset=0.1)
        (x1, y1), (x2, y2) = (guilib.screen_of(reg, size, q + rng.uniform(-1.0, 1.0, 2)) for q in (pts[0], pts[-1]))
        n = len(photo().lines_2d)
        gui.drag(int(x1), int(y1), int(x2), int(y2))
        yield 1.8
        made = len(photo().lines_2d) > n
        ST["snaps"][name] = {"made": made, "message": draw.STATE["last_snap"],
                             "uid": photo().lines_2d[photo().active_line_2d_index].uid if made else None}
        log(f"{name}: {draw.STATE['last_snap']}")
    ST["reports_drawing"] = guilib.new_reports(before)
    # select nothing (a click on empty table) so that every line is drawn as unpaired / paired, not active
    gui.click(*map(int, guilib.screen_of(reg, size, (600, 30))))
    yield 1.0
    shot("lines_drawn_unpaired_halo")
    return top


def pair_and_solve(img, top):
    """Point 4 and 6: pairs, then Solve clicked while the tool runs: its report in the status bar, warning."""
    p = photo()
    world = dict(cb.grid_lines())
    headless = mod("headless")
    for name in LINES:
        uid = ST["snaps"][name]["uid"]
        if uid is None:
            continue
        l3 = p.lines_3d.add()
        l3.uid = mod("properties").new_uid(p.lines_3d)
        l3.p1, l3.p2 = tuple(world[name][0]), tuple(world[name][1])
        headless.pair_lines(p, uid, l3.uid)
    yield 1.0
    top = yield from guilib.scan(img)
    before = reports()
    solve = top.get("solve")
    if solve is None:
        yield from guilib.scroll(img, 'DOWN')
        solve = need((yield from guilib.scan(img)), "solve")
    yield from guilib.press_op(solve, "solve (tool running)", before)
    yield 0.8
    ST["solve"] = {"reports": guilib.new_reports(before), "tool_running": mod("operators.draw").STATE["running"],
                   "rms": photo().rms_px, "n_pairs": len(photo().pairs)}
    log(f"solve while the tool runs: {ST['solve']}")
    shot("solve_report_while_tool_runs")
    yield from guilib.scroll(img, 'UP')
    top = yield from guilib.scan(img)
    draw = mod("operators.draw")
    yield from guilib.press(need(top, "draw_lines"), "drawing button (stop)", lambda: not draw.STATE["running"])
    yield 1.0
    ST["stopped_by_button"] = not draw.STATE["running"]
    shot("tool_stopped_by_its_button")


def look_through(img, v3d):
    """Point 1: Look Through from the Image Editor's sidebar switches the 3D Viewport, framed."""
    r3d = v3d.spaces.active.region_3d
    ST["before_look"] = r3d.view_perspective
    low = yield from guilib.scan_bottom(img)
    before = reports()
    yield from guilib.press(need(low, "look_through"), "look through (Image Editor)",
                     lambda: r3d.view_perspective == 'CAMERA')
    yield 1.5
    ST["look"] = dict(camera_fit(v3d, photo().camera), reports=guilib.new_reports(before))
    log(f"look through: {ST['look']}")
    shot("look_through_from_image_editor")


def bake_job(v3d):
    """Points 3 and 5: Project, then Bake from the file browser (beside the photo, named after the object) as a
    job; the UI keeps running; LinePose's report comes last."""
    low = yield from guilib.scan_bottom(v3d)
    before = reports()
    yield from guilib.press_op(need(low, "project_photo"), "project photo", before)
    yield 2.0
    ST["project"] = guilib.new_reports(before)
    low = yield from guilib.scan_bottom(v3d)
    before = reports()
    yield from guilib.press(need(low, "bake_texture"), "bake texture", lambda: guilib.file_browser() is not None)
    yield 1.5
    params = guilib.file_browser().spaces.active.params
    ST["browser"] = {"directory": params.directory.decode() if isinstance(params.directory, bytes)
                     else params.directory, "filename": params.filename}
    shot("bake_file_browser")
    out = os.path.join(ST["browser"]["directory"], ST["browser"]["filename"])
    ticks = []

    def tick():
        ticks.append((time.perf_counter(), mod("operators.progress").running(), _job_step()))
        return None if ST.get("bake_done") else 0.2
    bpy.app.timers.register(tick, first_interval=0.2)
    yield from guilib.choose_file(out, size=2048, margin=8)
    took = yield from wait_bake(out, "bake_progress")
    ST["bake_done"] = True
    yield 1.0
    gaps = np.diff([t for t, _r, _s in ticks]) if len(ticks) > 1 else np.array([0.0])
    during = [i for i in range(1, len(ticks)) if ticks[i][1] and ticks[i - 1][1]]     # both while the job ran
    rep = guilib.new_reports(before)
    ST["bake"] = {"exists": os.path.isfile(out), "seconds": took, "n_ticks": len(ticks),
                  "ticks_during_job": len(during),
                  "max_gap_during_job": float(max((gaps[i - 1] for i in during), default=0.0)),
                  "median_gap_during_job": float(np.median([gaps[i - 1] for i in during])) if during else 0.0,
                  "job_seconds": float(sum(gaps[i - 1] for i in during)),
                  "max_gap": float(gaps.max()), "steps": sorted({s for _t, _r, s in ticks if s}),
                  "shot_at": ST.get("shot_at"),
                  "ticks": [(round(t - ticks[0][0], 2), r, s) for t, r, s in ticks],
                  "reports": rep, "last_report": [x for x in rep if not x.startswith("bpy.ops.")][-1:]}
    log(f"bake: {ST['bake']}")
    shot("baked_report_last")


def _job_step():
    prog = mod("operators.progress")
    return prog._CURRENT[0].message if prog._CURRENT else ""


def _evaluating():
    """The bake job is at a photo's step (its evaluation runs on worker threads)."""
    return _job_step().startswith("photo ")


def wait_bake(out, shot_name, limit=240):
    """Wait for the bake job to end; the screenshot is taken while it evaluates the photo."""
    t0 = time.perf_counter()
    shot_taken = False
    for _ in range(limit * 10):
        running = mod("operators.progress").running()
        if not shot_taken and _evaluating():
            ST["shot_at"] = _job_step()
            shot(shot_name)
            shot_taken = True
        if not running and (os.path.isfile(out) or shot_taken):
            break
        yield 0.1
    return round(time.perf_counter() - t0, 1)


def bake_cancel(v3d):
    """Point 3: Esc while the photo is evaluated: cancelled, no file written, nothing changed."""
    fp = data_fingerprint()
    low = yield from guilib.scan_bottom(v3d)
    before = reports()
    yield from guilib.press(need(low, "bake_texture"), "bake texture (to cancel)",
                            lambda: guilib.file_browser() is not None)
    yield 1.5
    out = os.path.join(os.path.dirname(PHOTO), "Board_cancelled.png")
    yield from guilib.choose_file(out, size=2048, margin=8)
    for _ in range(400):
        if _evaluating():
            break
        yield 0.05
    at = _job_step()
    reg = region(v3d)
    x, y = gui.to_screen(reg, reg.width * 0.4, reg.height * 0.5)
    gui._x("mousemove", int(x), int(y), "sleep", 0.1, "key", "Escape")
    for _ in range(120):
        if not mod("operators.progress").running():
            break
        yield 0.5
    yield 1.0
    ST["cancel"] = {"at": at, "exists": os.path.isfile(out),
                    "unchanged": data_fingerprint() == fp, "reports": guilib.new_reports(before),
                    "before": fp, "after": data_fingerprint()}
    log(f"cancel: {ST['cancel']}")
    shot("bake_cancelled")


def scenario():
    yield from setup()
    img, v3d = area('IMAGE_EDITOR'), area('VIEW_3D')
    top = yield from add_photos(img)
    top = yield from draw_lines(img, top)
    yield from pair_and_solve(img, top)
    yield from look_through(img, v3d)
    yield from bake_job(v3d)
    yield from bake_cancel(v3d)
    R["all_reports"] = reports()


def finish():
    with open(os.path.join(OUT, "ux.json"), "w") as fh:
        json.dump(R, fh, indent=1, default=str)
    print("GUI-UX-DONE", flush=True)
    gui.quit()


gui.later(lambda: guilib.run_generator(scenario(), R["errors"], finish), 3.0)
