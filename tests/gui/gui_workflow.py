# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole interactive workflow in a real Blender window (run by ``../shared/tools/blender-gui run``).

    blender-gui run tests/gui/gui_workflow.py -- ZIP OUTDIR

Installs the extension zip, appends the sample model, adds the sample photo, draws lines on it with REAL mouse
drags in the Image Editor (the line tool, snapping on), picks each matching mesh edge with a real click in the
3D Viewport (Edit Mode, edge select) and pairs it with Ctrl+Shift+P, solves, creates the camera and looks
through it. Deletes one extra line with X and undoes with Ctrl+Z on the way. Saves a screenshot after each
step into OUTDIR and writes OUTDIR/result.json with what the data looks like at the end; prints
"GUI-WORKFLOW-DONE" when finished. Where a user would draw: near the visible edge pieces of the sample's
pairs file (examples/sample/photo_pairs.json), i.e. 0.7 px noise around the truth; the 3D edge to click is the
mesh edge on that pair's world line.
"""

import importlib.util
import json
import os
import sys

import bpy
import gui
import numpy as np
from bpy_extras.view3d_utils import location_3d_to_region_2d

# guilib.py sits next to this script; blender --python does not put this folder on sys.path: load it by its path
_spec = importlib.util.spec_from_file_location("guilib", os.path.join(os.path.dirname(__file__), "guilib.py"))
guilib = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(guilib)

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP = argv[0]
OUT = argv[1]
MODEL = argv[2]
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
N_LINES = int(argv[3]) if len(argv) > 3 else 8
os.makedirs(OUT, exist_ok=True)
RESULT = {"steps": [], "errors": []}
STATE = {}


def log(msg):
    print("gui-workflow:", msg, flush=True)
    RESULT["steps"].append(msg)


def areas():
    return guilib.area('IMAGE_EDITOR'), guilib.area('VIEW_3D')


region = guilib.region
override = guilib.override


def shot(name):
    path = os.path.join(OUT, f"{len(RESULT['steps']):02d}_{name}.png")
    gui.shot(path)
    log(f"screenshot {os.path.basename(path)}")


def photo():
    return bpy.context.scene.linepose.photos[bpy.context.scene.linepose.active_photo_index]


# --- steps -------------------------------------------------------------------------------------------------

def step_dismiss_splash():
    bpy.context.preferences.view.show_splash = False
    gui.key("Escape")


def step_install():
    res = bpy.ops.extensions.package_install_files(filepath=ZIP, repo="user_default", enable_on_install=True)
    log(f"install {res}")
    # the model: the sample's objects appended from examples/sample/building.blend (keeps this window's
    # layout); if this Blender cannot read that file (written by a newer Blender), the same objects exported
    # to OBJ with world transforms applied (tests/gui/export_sample_model.py)
    for ob in list(bpy.context.scene.objects):
        if ob.type == 'MESH':
            bpy.data.objects.remove(ob)          # the default cube
    try:
        with bpy.data.libraries.load(os.path.join(SAMPLE, "building.blend")) as (src, dst):
            dst.objects = [n for n in src.objects if n in ("Building", "GardenWall", "Ground")]
        for ob in dst.objects:
            bpy.context.scene.collection.objects.link(ob)
        RESULT["model_from"] = "building.blend"
    except OSError as exc:
        log(f"building.blend not readable here ({exc}); using the OBJ export")
        _img, v3d = areas()
        with override(v3d):
            bpy.ops.wm.obj_import(filepath=MODEL, forward_axis='Y', up_axis='Z')
        RESULT["model_from"] = "obj"
    log(f"model: {sorted(o.name for o in bpy.context.scene.objects if o.type == 'MESH')}")


def step_layout_close(kind):
    """Layout: only the 3D Viewport stays (one area closed per step: the UI must refresh in between)."""
    scr = bpy.context.window_manager.windows[0].screen
    for a in scr.areas:
        if a.type == kind:
            with override(a):
                bpy.ops.screen.area_close()
            return


def step_layout_split():
    _img, v3d = areas()
    with override(v3d):
        bpy.ops.screen.area_split(direction='VERTICAL', factor=0.56)


def step_layout_types():
    scr = bpy.context.window_manager.windows[0].screen
    left = min((a for a in scr.areas if a.type == 'VIEW_3D'), key=lambda a: a.x)
    left.type = 'IMAGE_EDITOR'


def step_layout_sidebars():
    scr = bpy.context.window_manager.windows[0].screen
    for a in scr.areas:
        if a.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
            a.spaces.active.show_region_ui = True
    log("layout ready")


def step_add_photo():
    img_area, v3d = areas()
    with override(img_area):
        res = bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo.jpg"))
    log(f"add_photo {res}")
    p = photo()
    # the sample camera's true intrinsics (the pairs file's fx, centred principal point): an honest fit
    with open(os.path.join(SAMPLE, "photo_pairs.json")) as fh:
        K = json.load(fh)["intrinsics"]
    p.focal_unit = 'PX'
    p.focal_px = float(K["fx"])
    img_area.spaces.active.image = p.image
    with override(img_area):
        bpy.ops.image.view_all(fit_view=True)
    for a in (img_area, v3d):
        try:
            region(a, 'UI').active_panel_category = "LinePose"
        except (TypeError, ValueError) as exc:
            log(f"panel category: {exc}")
    # 3D view: look at the building from the photo's side, X-ray so edge clicks are not occluded
    space = v3d.spaces.active
    space.shading.show_xray = True
    r3d = space.region_3d
    from mathutils import Euler
    r3d.view_perspective = 'PERSP'
    r3d.view_rotation = Euler((np.radians(75), 0, np.radians(-25)), 'XYZ').to_quaternion()
    b = bpy.data.objects["Building"]
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == b)
    bpy.context.view_layer.objects.active = b
    from mathutils import Vector as V
    corners = [b.matrix_world @ V(c) for c in b.bound_box]
    lo = np.min(np.array(corners), axis=0)
    hi = np.max(np.array(corners), axis=0)
    r3d.view_location = V(((lo + hi) / 2).tolist())
    r3d.view_distance = 1.6 * float(np.linalg.norm(hi - lo))
    with override(img_area):
        res = bpy.ops.linepose.draw_lines('INVOKE_DEFAULT')
    log(f"draw_lines {res}")


def choose_lines():
    STATE["todo"] = _pairs_to_draw()
    log(f"{len(STATE['todo'])} edges to draw")


def _pairs_to_draw():
    """The longest visible pieces of the sample's pairs (distinct world lines) whose drawn ends lie in the
    visible part of the Image Editor (not under its sidebar)."""
    with open(os.path.join(SAMPLE, "photo_pairs.json")) as fh:
        pairs = json.load(fh)["pairs"]
    img_area, _ = areas()
    reg, ui = region(img_area), region(img_area, 'UI')
    x_max = (ui.x - reg.x - 25) if ui.width > 1 else reg.width - 25
    w, h = photo().image.size[:]

    def visible(q):
        x, y = reg.view2d.view_to_region(q[0] / w, 1.0 - q[1] / h, clip=False)
        return 25 <= x <= x_max and 25 <= y <= reg.height - 25

    order = sorted(range(len(pairs)), key=lambda i: -np.linalg.norm(np.subtract(*pairs[i]["image"])))
    chosen, worlds = [], []
    for i in order:
        a, b = np.array(pairs[i]["image"], dtype=float)
        if not (visible(a + 0.12 * (b - a)) and visible(b - 0.12 * (b - a))):
            continue
        wl = np.array(pairs[i]["world"], dtype=float)
        if any(np.allclose(wl, o) or np.allclose(wl[::-1], o) for o in worlds):
            continue
        chosen.append(pairs[i])
        worlds.append(wl)
        if len(chosen) == N_LINES:
            break
    return chosen


def drag_line(k):
    img_area, _ = areas()
    reg = region(img_area)
    p = photo()
    w, h = p.image.size[:]
    if k >= len(STATE["todo"]):
        STATE["n_before_drag"] = len(p.lines_2d)
        return
    a, b = np.array(STATE["todo"][k]["image"], dtype=float)
    # a person draws a bit inside the visible piece, ~1-2 px off the edge
    rng = np.random.default_rng(k)
    a2, b2 = a + 0.12 * (b - a), b - 0.12 * (b - a)
    pts = []
    for q in (a2, b2):
        x, y = reg.view2d.view_to_region(q[0] / w, 1.0 - q[1] / h, clip=False)
        x, y = x + rng.uniform(-1.5, 1.5), y + rng.uniform(-1.5, 1.5)
        pts.append(gui.to_screen(reg, x, y))
    (x1, y1), (x2, y2) = pts
    STATE["n_before_drag"] = len(p.lines_2d)
    gui.drag(int(x1), int(y1), int(x2), int(y2))


def record_line(k):
    """After drag k: remember which 2D line it made (the active one), or that it made none."""
    p = photo()
    made = len(p.lines_2d) > STATE["n_before_drag"]
    uid = p.lines_2d[p.active_line_2d_index].uid if made else None
    STATE.setdefault("uid_for", {})[k] = uid
    if not made:
        log(f"drag {k} made no new line")


def after_drags():
    p = photo()
    log(f"2D lines after drags: {len(p.lines_2d)}")
    shot("lines_drawn")


def extra_line_draw():
    # an extra, wrong line in the sky: drawn, selected, deleted with X, undone with Ctrl+Z, deleted again
    img_area, _ = areas()
    reg = region(img_area)
    w, h = photo().image.size[:]
    pts = [gui.to_screen(reg, *reg.view2d.view_to_region(x / w, 1.0 - y / h, clip=False))
           for x, y in ((100, 60), (300, 80))]
    STATE["n_before_extra"] = len(photo().lines_2d)
    STATE["extra_pts"] = pts
    gui.drag(int(pts[0][0]), int(pts[0][1]), int(pts[1][0]), int(pts[1][1]))


def extra_line_delete():
    n = len(photo().lines_2d)
    log(f"extra line drawn: {n} lines (was {STATE['n_before_extra']})")
    STATE["n_with_extra"] = n
    gui.key("x")


def extra_line_undo():
    n = len(photo().lines_2d)
    log(f"after X: {n} lines")
    STATE["n_after_delete"] = n
    gui.key("ctrl+z")


def extra_line_check_undo():
    n = len(photo().lines_2d)
    log(f"after Ctrl+Z: {n} lines")
    STATE["n_after_undo"] = n
    shot("undo_restored_extra_line")
    # select it by clicking on it, then delete it again
    (x1, y1), (x2, y2) = STATE["extra_pts"]
    gui.click(int((x1 + x2) / 2), int((y1 + y2) / 2))


def extra_line_delete_again():
    gui.key("Delete")


def zoom_check():
    n = len(photo().lines_2d)
    STATE["n_final_lines"] = n
    log(f"after click + Delete: {n} lines")
    img_area, _ = areas()
    reg = region(img_area)
    STATE["zoom_before"] = reg.view2d.region_to_view(0, 0)
    cx, cy = gui.to_screen(reg, reg.width / 2, reg.height / 2)
    gui.move(int(cx), int(cy))
    gui._x("mousemove", int(cx), int(cy), "sleep", 0.2, "click", 4, "sleep", 0.2, "click", 4)   # wheel up


def zoom_after():
    img_area, _ = areas()
    reg = region(img_area)
    after = reg.view2d.region_to_view(0, 0)
    STATE["zoomed"] = bool(np.hypot(after[0] - STATE["zoom_before"][0], after[1] - STATE["zoom_before"][1]) > 1e-3)
    log(f"wheel zoom while the tool runs changed the view: {STATE['zoomed']}")
    shot("zoomed_while_tool_active")
    with override(img_area):
        bpy.ops.image.view_all(fit_view=True)


def _screen_of(px):
    img_area, _ = areas()
    reg = region(img_area)
    w, h = photo().image.size[:]
    return gui.to_screen(reg, *reg.view2d.view_to_region(px[0] / w, 1.0 - px[1] / h, clip=False))


def cancel_drag():
    """Start drawing a line in the sky, press Esc before releasing: no line is added, the tool keeps running."""
    STATE["n_before_cancel"] = len(photo().lines_2d)
    (x1, y1), (x2, y2) = _screen_of((120, 50)), _screen_of((320, 70))
    gui._x("mousemove", int(x1), int(y1), "sleep", 0.1, "mousedown", 1, "sleep", 0.1,
           "mousemove", int((x1 + x2) / 2), int((y1 + y2) / 2), "sleep", 0.2, "mousemove", int(x2), int(y2),
           "sleep", 0.3, "key", "Escape", "sleep", 0.2, "mouseup", 1)


def cancel_drag_check():
    draw = __import__("bl_ext.user_default.linepose.linepose_addon.operators.draw", fromlist=["STATE"])
    STATE["n_after_cancel"] = len(photo().lines_2d)
    STATE["running_after_cancel"] = draw.STATE["running"]
    log(f"Esc during a drag: {STATE['n_before_cancel']} -> {STATE['n_after_cancel']} lines, "
        f"tool running {draw.STATE['running']}")


def move_end_drag():
    """Drag the end of the first line 25 px away (an endpoint move, not a new line)."""
    ln = photo().lines_2d[0]
    STATE["end_before"] = list(ln.p2)
    STATE["n_before_move"] = len(photo().lines_2d)
    x, y = _screen_of(ln.p2)
    gui.drag(int(x), int(y), int(x) + 25, int(y) + 10)


def move_end_check_and_undo():
    ln = photo().lines_2d[0]
    STATE["end_moved"] = list(ln.p2)
    STATE["n_after_move"] = len(photo().lines_2d)
    log(f"end moved {STATE['end_before']} -> {STATE['end_moved']}")
    shot("endpoint_moved")
    gui.key("ctrl+z")


def move_end_redo():
    STATE["end_after_undo"] = list(photo().lines_2d[0].p2)
    gui.key("ctrl+shift+z")


def move_end_undo_again():
    STATE["end_after_redo"] = list(photo().lines_2d[0].p2)
    log(f"undo -> {STATE['end_after_undo']}, redo -> {STATE['end_after_redo']}")
    gui.key("ctrl+z")


def move_end_done():
    STATE["end_final"] = list(photo().lines_2d[0].p2)


def leave_tool():
    img_area, _ = areas()
    reg = region(img_area)
    x, y = gui.to_screen(reg, reg.width * 0.3, reg.height * 0.5)
    gui.move(int(x), int(y))
    gui._x("mousemove", int(x), int(y), "sleep", 0.2, "key", "Escape")


def after_leave():
    draw = __import__("bl_ext.user_default.linepose.linepose_addon.operators.draw", fromlist=["STATE"])
    STATE["tool_running_after_esc"] = draw.STATE["running"]
    log(f"line tool running after Esc: {draw.STATE['running']}")


def enter_edit_mode():
    _, v3d = areas()
    b = bpy.data.objects["Building"]
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == b)
    bpy.context.view_layer.objects.active = b
    with override(v3d):
        bpy.ops.object.mode_set(mode='EDIT')
        bpy.ops.mesh.select_mode(type='EDGE')
        bpy.ops.mesh.select_all(action='DESELECT')
    v3d.spaces.active.show_region_ui = False      # room for clicking edges
    log("Building in Edit Mode, edge select")


def _edge_for(world_line):
    """Index and midpoint (world) of a Building mesh edge lying on the world line."""
    import bmesh

    ob = bpy.data.objects["Building"]
    bm = bmesh.from_edit_mesh(ob.data)
    mw = np.array(ob.matrix_world)
    A, B = np.array(world_line, dtype=float)
    d = (B - A) / np.linalg.norm(B - A)
    best = None
    for e in bm.edges:
        P = np.array([mw[:3, :3] @ np.array(v.co) + mw[:3, 3] for v in e.verts])
        off = P - A - np.outer((P - A) @ d, d)
        if np.max(np.linalg.norm(off, axis=1)) < 1e-4:
            length = np.linalg.norm(P[1] - P[0])
            if best is None or length > best[2]:
                best = (e.index, P.mean(0), length)
    return best


def pick_edge(k):
    """Make 2D line k active (click on it in the Image Editor) — then click its edge in the 3D view."""
    p = photo()
    img_area, v3d = areas()
    uid = STATE["uid_for"].get(k)
    STATE["pick_k"] = k
    if uid is None:
        return
    line = next(ln for ln in p.lines_2d if ln.uid == uid)
    reg = region(img_area)
    w, h = p.image.size[:]
    m = 0.5 * (np.array(line.p1) + np.array(line.p2))
    x, y = reg.view2d.view_to_region(m[0] / w, 1.0 - m[1] / h, clip=False)
    sx, sy = gui.to_screen(reg, x, y)
    gui.click(int(sx), int(sy))


def _seg_dist(p, a, b):
    d = b - a
    t = np.clip(((p - a) @ d) / max(d @ d, 1e-9), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * d)))


def _click_point(v3d, edge_index):
    """A region point on the mesh edge, inside the visible part of the 3D view (not under the sidebar, toolbar
    or header), as far as possible from every other edge's projection (an unambiguous click)."""
    import bmesh

    ob = bpy.data.objects["Building"]
    bm = bmesh.from_edit_mesh(ob.data)
    bm.edges.ensure_lookup_table()
    mw = np.array(ob.matrix_world)
    reg = region(v3d)
    r3d = v3d.spaces.active.region_3d
    ui = region(v3d, 'UI')
    x_max = (ui.x - reg.x - 15) if ui.width > 1 else reg.width - 15

    def to2d(co):
        q = location_3d_to_region_2d(reg, r3d, mw[:3, :3] @ np.array(co) + mw[:3, 3])
        return None if q is None else np.array(q)

    segs = {}
    for e in bm.edges:
        a, b = to2d(e.verts[0].co), to2d(e.verts[1].co)
        if a is not None and b is not None:
            segs[e.index] = (a, b)
    a, b = segs[edge_index]
    best = None
    for t in np.linspace(0.1, 0.9, 17):
        p = a + t * (b - a)
        if not (60 <= p[0] <= x_max and 20 <= p[1] <= reg.height - 70):
            continue
        clear = min((_seg_dist(p, *ab) for i, ab in segs.items() if i != edge_index), default=1e9)
        if best is None or clear > best[1]:
            best = (p, clear)
    return None if best is None else best[0]


def click_edge(k):
    p = photo()
    uid = STATE["uid_for"].get(k)
    if uid is None:
        return
    STATE.setdefault("active_ok", []).append(p.lines_2d[p.active_line_2d_index].uid == uid)
    _, v3d = areas()
    e = _edge_for(STATE["todo"][k]["world"])
    if e is None:
        RESULT["errors"].append(f"no mesh edge on the world line of pair {k}")
        return
    q = _click_point(v3d, e[0])
    if q is None:
        log(f"edge {e[0]} of pair {k} is not visible in the 3D view")
        return
    sx, sy = gui.to_screen(region(v3d), q[0], q[1])
    STATE.setdefault("expected_edges", {})[k] = e[0]
    gui.click(int(sx), int(sy))


def press_pair(k):
    import bmesh

    expected = STATE.get("expected_edges", {}).get(k)
    if STATE["uid_for"].get(k) is None or expected is None:
        return
    ob = bpy.data.objects["Building"]
    bm = bmesh.from_edit_mesh(ob.data)
    sel = [e.index for e in bm.edges if e.select]
    STATE.setdefault("selected_edges", {})[k] = sel
    if sel != [expected]:
        log(f"pair {k}: the click selected edges {sel}, not edge {expected}: not paired")
        return
    gui.key("ctrl+shift+p")


def show_3d_sidebar():
    _, v3d = areas()
    v3d.spaces.active.show_region_ui = True


def after_pairs():
    p = photo()
    log(f"pairs: {len(p.pairs)}; 3D lines: {len(p.lines_3d)}")
    shot("pairs_made")


def solve():
    img_area, _ = areas()
    with override(img_area, 'UI'):
        res = bpy.ops.linepose.solve()
    p = photo()
    log(f"solve {res}: RMS {p.rms_px:.3f} px, {p.n_inliers} inliers")


def after_solve():
    shot("solved_overlay")


def camera():
    img_area, v3d = areas()
    with override(v3d, 'UI'):
        res = bpy.ops.linepose.create_camera()
    log(f"create_camera {res}")
    with override(v3d):
        bpy.ops.object.mode_set(mode='OBJECT')
    v3d.spaces.active.shading.show_xray = False
    with override(v3d):
        res = bpy.ops.linepose.look_through()
    log(f"look_through {res}")
    v3d.spaces.active.show_region_ui = False
    with override(v3d):
        bpy.ops.view3d.view_center_camera()


def after_camera():
    shot("look_through_camera")


def finish():
    try:
        _finish()
    except Exception:
        print("GUI-WORKFLOW-DONE", flush=True)
        gui.quit()
        raise
    print("GUI-WORKFLOW-DONE", flush=True)
    if RESULT["errors"]:
        gui.quit()
        return
    reload_file()


def reload_file():
    """Save the file and open it again (load_ui): the overlays must keep drawing the reloaded data, no error.
    Timers are dropped on file load unless persistent, so the check after loading is a persistent timer."""
    path = os.path.join(OUT, "reload_test.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)

    def after_load():
        try:
            sc = bpy.context.scene
            p = sc.linepose.photos[sc.linepose.active_photo_index]
            img = next((a for a in bpy.context.window_manager.windows[0].screen.areas
                        if a.type == 'IMAGE_EDITOR'), None)
            info = {"n_lines_2d": len(p.lines_2d), "n_pairs": len(p.pairs), "solved": p.solved,
                    "image_editor_shows_photo": bool(img and img.spaces.active.image == p.image)}
            with open(os.path.join(OUT, "reload.json"), "w") as fh:
                json.dump(info, fh)
            gui.shot(os.path.join(OUT, "99_after_reload.png"))
            print("GUI-RELOAD-DONE", flush=True)
        finally:
            gui.quit()

    bpy.app.timers.register(after_load, first_interval=3.0, persistent=True)
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=True)


def _finish():
    with open(os.path.join(OUT, "result.json"), "w") as fh:
        json.dump(RESULT, fh, indent=1, default=str)
    p = photo()
    sc = bpy.context.scene
    _, v3d = areas()
    RESULT.update({
        "n_lines_2d": len(p.lines_2d),
        "n_lines_3d": len(p.lines_3d),
        "n_pairs": len(p.pairs),
        "pairs": [(q.line_2d_uid, q.line_3d_uid, q.enabled, q.residual_px, q.inlier) for q in p.pairs],
        "lines_2d": [(ln.uid, tuple(ln.p1), tuple(ln.p2)) for ln in p.lines_2d],
        "lines_3d": [(ln.uid, tuple(ln.p1), tuple(ln.p2)) for ln in p.lines_3d],
        "solved": p.solved, "rms_px": p.rms_px, "n_inliers": p.n_inliers,
        "camera": p.camera.name if p.camera else None,
        "scene_camera": sc.camera.name if sc.camera else None,
        "camera_location": tuple(p.camera.matrix_world.translation) if p.camera else None,
        "view_perspective": v3d.spaces.active.region_3d.view_perspective,
        "state": {k: v for k, v in STATE.items() if k != "todo"},
    })
    with open(os.path.join(OUT, "result.json"), "w") as fh:
        json.dump(RESULT, fh, indent=1, default=str)


def build_steps():
    steps = [(step_dismiss_splash, 1.0), (step_install, 1.0)]
    steps += [(lambda kind=kind: step_layout_close(kind), 0.7) for kind in ('PROPERTIES', 'OUTLINER',
                                                                           'DOPESHEET_EDITOR', 'PROPERTIES')]
    steps += [(step_layout_split, 0.7), (step_layout_types, 0.7), (step_layout_sidebars, 1.0),
              (step_dismiss_splash, 0.7), (step_add_photo, 1.5), (choose_lines, 0.5)]
    for k in range(N_LINES):
        steps += [(lambda k=k: drag_line(k), 1.6), (lambda k=k: record_line(k), 0.3)]
    steps += [(after_drags, 1.0), (extra_line_draw, 2.0), (extra_line_delete, 1.0), (extra_line_undo, 1.5),
              (extra_line_check_undo, 1.5), (extra_line_delete_again, 1.0), (zoom_check, 1.5), (zoom_after, 1.0),
              (cancel_drag, 2.0), (cancel_drag_check, 0.3),
              (move_end_drag, 1.6), (move_end_check_and_undo, 1.0), (move_end_redo, 1.0),
              (move_end_undo_again, 1.0), (move_end_done, 0.5), (enter_edit_mode, 1.0)]
    for k in range(N_LINES):
        steps += [(lambda k=k: pick_edge(k), 1.0), (lambda k=k: click_edge(k), 1.0), (lambda k=k: press_pair(k), 1.2)]
    steps += [(show_3d_sidebar, 1.0), (after_pairs, 1.0), (solve, 1.0), (after_solve, 1.0), (camera, 1.5),
              (after_camera, 1.0), (leave_tool, 1.0), (after_leave, 0.3), (finish, 0.5)]
    return steps


gui.later(lambda: guilib.run_steps(build_steps(), RESULT["errors"], finish), 3.0)
