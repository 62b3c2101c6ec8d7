# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar buttons nobody clicked yet, in a real Blender window (run by ``../shared/tools/blender-gui run``).

    blender-gui run tests/gui/gui_review.py -- ZIP OUTDIR

On the shipped sample (examples/sample: the objects of building.blend, photo.jpg, photo_pairs.json imported
through the Import Pairs operator) every step is a REAL mouse click on a sidebar button: Solve, Create / Update
Camera, Look Through, Project Photo (then Material Preview), Bake Texture (512 px, through the file browser),
Export Pairs, the enable checkbox of a pair (off, re-solve, on, re-solve), Draw Lines and a right-click to leave
it; then bad input: Solve with 3 enabled pairs, Project Photo with an unsolved active photo, Import of a
malformed JSON file. Each must show an ERROR report (read back from an Info editor) and change nothing.

Button positions are not exposed to Python, so they are found the way a person's pointer would: the pointer
hovers over points of the sidebar and Ctrl+C copies the Python command of the button under it
(``bpy.ops.linepose.solve()``); Ctrl+Shift+C over a checkbox copies its data path (``...pairs[3].enabled``).
Files chosen in the file browser are typed into its path fields through the browser's own parameters, then
its confirm button is clicked. Screenshots go to OUTDIR; OUTDIR/review.json holds what the data looked like
after each step; "GUI-REVIEW-DONE" is printed at the end.
"""

import importlib.util
import json
import os
import sys
from types import SimpleNamespace

import bpy
import gui

# guilib.py sits next to this script; blender --python does not put this folder on sys.path: load it by its path
_spec = importlib.util.spec_from_file_location("guilib", os.path.join(os.path.dirname(__file__), "guilib.py"))
guilib = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(guilib)
from guilib import (  # noqa: E402  (loaded by path just above) the pointer and file browser helpers
    area,
    choose_file,
    click,
    file_browser,
    file_op,
    need,
    new_reports,
    override,
    press,
    press_op,
    region,
    reports,
    scan,
    scan_bottom,
    scroll,
    sidebar_x,
    win,
)

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP, OUT = argv[0], argv[1]
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
os.makedirs(OUT, exist_ok=True)
R = {"steps": [], "errors": [], "reports": {}}
MOD = "bl_ext.user_default.linepose.linepose_addon"


log, shot = guilib.recorder("gui-review", OUT, R["steps"])


def settings():
    return bpy.context.scene.linepose


def photo():
    return settings().photos[settings().active_photo_index]


R["retries"] = guilib.RETRIES


def wait_job(limit=60):
    """Project Photo and Bake Texture run as LinePose jobs (progress, Esc): wait until the job has ended."""
    prog = __import__(MOD + ".operators.progress", fromlist=["running"])
    for _ in range(limit * 2):
        if not prog.running():
            return
        yield 0.5


# --- state snapshots ----------------------------------------------------------------------------------------

def fingerprint(p=None):
    p = p or photo()
    cam = p.camera
    return {
        "n_lines_2d": len(p.lines_2d), "n_lines_3d": len(p.lines_3d), "n_pairs": len(p.pairs),
        "enabled": [q.enabled for q in p.pairs], "solved": p.solved, "rms_px": round(p.rms_px, 6),
        "n_inliers": p.n_inliers,
        "camera": cam.name if cam else None,
        "camera_matrix": [round(v, 6) for row in cam.matrix_world for v in row] if cam else None,
        "lines_2d": [[round(c, 4) for c in (*ln.p1, *ln.p2)] for ln in p.lines_2d][:5],
    }


def materials(ob):
    return [s.material.name if s.material else None for s in ob.material_slots]


# --- the scenario -------------------------------------------------------------------------------------------

def setup():
    bpy.context.preferences.view.show_splash = False
    bpy.context.preferences.view.filebrowser_display_type = 'SCREEN'
    gui.key("Escape")
    yield 1.0
    guilib.install_and_load_sample(ZIP, SAMPLE, log)
    log(f"model: {sorted(o.name for o in bpy.context.scene.objects if o.type == 'MESH')}")
    # layout: Image Editor | 3D Viewport, Info editor at the bottom (reports), no Properties / Outliner
    yield from guilib.two_editor_layout()
    gui.key("Escape")
    yield 0.5
    img = area('IMAGE_EDITOR')
    with override(img):
        bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo.jpg"))
    with override(img, 'UI'):
        res = bpy.ops.linepose.import_pairs(filepath=os.path.join(SAMPLE, "photo_pairs.json"))
    log(f"import_pairs {res}: {len(photo().pairs)} pairs, focal {photo().focal_unit} {photo().focal_px:.2f}")
    img.spaces.active.image = photo().image
    with override(img):
        bpy.ops.image.view_all(fit_view=True)
    for a in (img, area('VIEW_3D')):
        region(a, 'UI').active_panel_category = "LinePose"
    b = bpy.data.objects["Building"]
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == b)
    bpy.context.view_layer.objects.active = b
    R["materials_before"] = materials(b)
    yield 1.5
    shot("imported_pairs")


def scenario():
    yield from setup()
    c = SimpleNamespace(img=area('IMAGE_EDITOR'), v3d=area('VIEW_3D'), st=R.setdefault("state", {}))
    for step in (solve_step, camera_step, project_step, bake_step, export_step, import_malformed_step,
                 checkbox_step, solve_3_pairs_step, draw_tool_step, project_unsolved_step):
        yield from step(c)
    R["all_reports"] = reports()


def solve_step(c):
    """Solve (the 3D Viewport's sidebar, scrolled to its end; the Image Editor's keeps its top part)."""
    c.top = yield from scan(c.img)
    R["buttons_image_top"] = c.top
    low = yield from scan_bottom(c.v3d)
    before = reports()
    yield from press_op(need(low, "solve"), "solve", before)
    yield 1.0
    c.st["after_solve"] = fingerprint()
    R["reports"]["solve"] = new_reports(before)
    log(f"Solve clicked: {c.st['after_solve']['solved']} RMS {photo().rms_px:.3f} px {photo().n_inliers} inliers, "
        f"reports {R['reports']['solve']}")
    shot("solved")


def camera_step(c):
    """Camera & Texture (3D Viewport sidebar, scrolled down): Create / Update Camera, Look Through."""
    st, v3d = c.st, c.v3d
    c.low = low = yield from scan_bottom(v3d)             # the solve added its result box: scan again
    R["buttons_view3d_low"] = low
    before = reports()
    cam = photo().camera
    if cam is not None:                     # Solve made the camera; move it so that Update visibly restores it
        st["camera_before_update"] = [round(v, 6) for v in cam.location]
        cam.location.x += 5.0
    yield from press_op(need(low, "create_camera"), "create_camera", before)
    st["camera_after_update"] = [round(v, 6) for v in photo().camera.location] if photo().camera else None
    R["reports"]["create_camera"] = new_reports(before)
    yield from press(need(low, "look_through"), "look_through",
                     lambda: v3d.spaces.active.region_3d.view_perspective == 'CAMERA')
    yield 0.5
    r3d = v3d.spaces.active.region_3d
    st["look_through"] = {"view_perspective": r3d.view_perspective,
                          "scene_camera": bpy.context.scene.camera.name if bpy.context.scene.camera else None,
                          "photo_camera": photo().camera.name if photo().camera else None,
                          "resolution": [bpy.context.scene.render.resolution_x,
                                         bpy.context.scene.render.resolution_y]}
    log(f"look through: {st['look_through']}")
    shot("look_through")


def project_step(c):
    """Project Photo, seen in Material Preview through the camera and from the other side."""
    st, v3d = c.st, c.v3d
    r3d = v3d.spaces.active.region_3d
    before = reports()
    yield from press_op(need(c.low, "project_photo"), "project_photo", before)
    yield 1.0
    yield from wait_job()
    b = bpy.data.objects["Building"]
    st["materials_projected"] = materials(b)
    st["projection_prop"] = b.get("linepose_original_materials") is not None or any(
        k.startswith("linepose") for k in b.keys())
    R["reports"]["project_photo"] = new_reports(before)
    v3d.spaces.active.shading.type = 'MATERIAL'
    v3d.spaces.active.show_region_ui = False
    if r3d.view_perspective == 'CAMERA':
        with override(v3d):
            bpy.ops.view3d.view_center_camera()
    yield 15.0                              # Material Preview compiles its shaders first (software GL)
    shot("projected_material_preview")
    from mathutils import Euler, Vector
    r3d.view_perspective = 'PERSP'
    r3d.view_rotation = Euler((1.25, 0.0, 0.75), 'XYZ').to_quaternion()
    r3d.view_location = Vector((0.0, 0.0, 1.5))
    r3d.view_distance = 17.0
    yield 6.0
    shot("projected_from_the_side")
    v3d.spaces.active.show_region_ui = True
    with override(v3d):
        bpy.ops.view3d.view_camera()
    yield 1.0


def bake_step(c):
    """Bake Texture, 512 px, through the file browser."""
    st, img = c.st, c.img
    bake_path = os.path.join(OUT, "baked_512.png")
    if os.path.exists(bake_path):
        os.remove(bake_path)
    before = reports()
    st["image_editor_before_bake"] = img.spaces.active.image.name if img.spaces.active.image else None
    yield from press(need(c.low, "bake_texture"), "bake_texture", lambda: file_browser() is not None)
    yield 1.0
    shot("bake_file_browser")
    yield from choose_file(bake_path, size=512, margin=8)
    for _ in range(120):
        if os.path.isfile(bake_path) and file_browser() is None:
            break
        yield 1.0
    yield 1.0
    R["reports"]["bake_texture"] = new_reports(before)
    st["bake"] = {"path": bake_path, "exists": os.path.isfile(bake_path)}
    if os.path.isfile(bake_path):
        st["bake"].update(bake_figures(bake_path))
    st["image_editor_after_bake"] = img.spaces.active.image.name if img.spaces.active.image else None
    log(f"bake: {st['bake']}, reports {R['reports']['bake_texture']}; Image Editor shows "
        f"{st['image_editor_before_bake']} -> {st['image_editor_after_bake']}")
    shot("baked")
    img.spaces.active.image = photo().image


def bake_figures(path):
    """Size, textured / fill fractions and the spread of the textured texels of a baked PNG."""
    import numpy as np

    im = bpy.data.images.load(path)
    px = np.empty(im.size[0] * im.size[1] * 4, dtype=np.float32)
    im.pixels.foreach_get(px)
    px = px.reshape(-1, 4)[:, :3]
    fill = np.all(np.abs(px - 0.5) < 0.01, axis=1)      # the default fill colour (0.5, 0.5, 0.5)
    black = np.all(px < 0.004, axis=1)                   # outside the UV islands
    out = {"size": list(im.size), "textured_fraction": float(np.mean(~fill & ~black)),
           "fill_fraction": float(fill.mean()), "std": float(px[~fill & ~black].std())}
    bpy.data.images.remove(im)
    return out


def export_step(c):
    """Import / Export panel: open it, Export Pairs.

    The panel is closed: scroll the 3D Viewport's sidebar to its end and click the panel's header, which is the
    last thing in it, just below the Texture box (Remove Projection)."""
    st, v3d = c.st, c.v3d
    low2 = {}
    for attempt, dy in enumerate((44, 52, 36, 60, 68)):
        low2 = yield from scan_bottom(v3d)
        if "import_pairs" in low2:
            break
        if "remove_projection" not in low2:
            continue
        if attempt == 0:
            shot("before_open_io")
        yield from click((sidebar_x(v3d, 0.35), low2["remove_projection"][1] + dy))
        yield 0.5
    R["buttons_view3d_io"] = c.low2 = low2
    c.io_row = io_row = need(low2, "import_pairs")
    export_pos = (sidebar_x(v3d, 0.75), io_row[1])
    exp_path = os.path.join(OUT, "exported_pairs.json")
    if os.path.exists(exp_path):
        os.remove(exp_path)
    R["reports"]["export_pairs"] = yield from file_op(export_pos, "export_pairs", exp_path)
    st["image_editor_after_export"] = c.img.spaces.active.image.name if c.img.spaces.active.image else None
    st["export"] = {"exists": os.path.isfile(exp_path)}
    if os.path.isfile(exp_path):
        with open(exp_path) as fh:
            d = json.load(fh)
        st["export"].update({"n_pairs": len(d["pairs"]), "format": d.get("format"),
                             "intrinsics": d.get("intrinsics")})
    log(f"export: {st['export']}")


def import_malformed_step(c):
    """Bad input 1: Import a malformed JSON file -> ERROR report, nothing changed."""
    st = c.st
    bad = os.path.join(OUT, "malformed.json")
    with open(bad, "w") as fh:
        fh.write('{"format": "linepose-pairs/1", "image": {"width": 1280, "height": 960}, "pairs": [')
    fp = fingerprint()
    R["reports"]["import_malformed"] = yield from file_op(c.io_row, "import_pairs", bad)
    st["import_malformed_unchanged"] = fingerprint() == fp
    log(f"malformed import: reports {R['reports']['import_malformed']}, unchanged {st['import_malformed_unchanged']}")
    shot("error_import_malformed")


def checkbox_step(c):
    """The pair checkbox (Image Editor sidebar, pairs list): off, re-solve, on, re-solve."""
    st, img = c.st, c.img
    yield from scroll(img, 'UP')
    lo = c.top.get("pair", (0, win().height - region(img, 'UI').y - region(img, 'UI').height))[1] + 14
    hi = lo + 240
    boxes = yield from scan(img, dx=34, step=8, keys="ctrl+shift+c",
                            pattern=r"pairs\[(\d+)\]\.enabled", y_range=(lo, hi))
    if not boxes:
        raise RuntimeError("no pair checkbox found in the pairs list")
    k_str, pos = sorted(boxes.items(), key=lambda kv: kv[1][1])[0]
    k = int(k_str)
    p = photo()
    st["checkbox"] = {"pair": k, "residual_before": p.pairs[k].residual_px, "inlier_before": p.pairs[k].inlier,
                      "n_inliers_before": p.n_inliers}

    def toggle_and_solve(tag, want):
        """Click the checkbox (pair k enabled == want afterwards), click Solve; pair k and the result."""
        yield from press(pos, f"pair checkbox ({tag})", lambda: photo().pairs[k].enabled == want)
        before = reports()
        yield from press_op(need(c.low2, "solve"), f"solve (pair {tag})", before)
        yield 1.0
        p = photo()
        return {"enabled": p.pairs[k].enabled, "residual": p.pairs[k].residual_px, "inlier": p.pairs[k].inlier,
                "n_inliers": p.n_inliers, "n_enabled": sum(q.enabled for q in p.pairs),
                "report": new_reports(before)}

    st["checkbox"]["off"] = yield from toggle_and_solve("off", False)
    shot("pair_disabled_resolved")
    st["checkbox"]["on"] = yield from toggle_and_solve("on", True)
    log(f"checkbox: {st['checkbox']}")


def solve_3_pairs_step(c):
    """Bad input 2: Solve with only 3 enabled pairs -> ERROR report, the solution and camera unchanged."""
    st = c.st
    p = photo()
    for i, q in enumerate(p.pairs):
        q.enabled = i < 3
    yield 0.5
    fp = fingerprint()
    before = reports()
    yield from press_op(need(c.low2, "solve"), "solve (3 pairs)", before)
    yield 1.0
    R["reports"]["solve_3_pairs"] = new_reports(before)
    st["solve_3_pairs_unchanged"] = fingerprint() == fp
    log(f"solve with 3 pairs: {R['reports']['solve_3_pairs']}, unchanged {st['solve_3_pairs_unchanged']}")
    shot("error_solve_3_pairs")
    for q in p.pairs:
        q.enabled = True
    with override(c.img, 'UI'):
        bpy.ops.linepose.solve()


def draw_tool_step(c):
    """The line tool: Draw Lines button, then a right-click in the photo leaves it."""
    st = c.st
    draw = __import__(MOD + ".operators.draw", fromlist=["STATE"])
    yield from press(need(c.top, "draw_lines"), "draw_lines", lambda: draw.STATE["running"])
    yield 0.5
    st["tool_running_after_click"] = draw.STATE["running"]
    reg = region(c.img)
    shot("draw_tool_running")
    sx, sy = gui.to_screen(reg, reg.width * 0.3, reg.height * 0.15)
    gui._x("mousemove", int(sx), int(sy), "sleep", 0.2, "click", 3)
    yield 1.0
    st["tool_running_after_right_click"] = draw.STATE["running"]
    st["lines_after_right_click"] = len(photo().lines_2d)
    log(f"draw tool: running {st['tool_running_after_click']} -> after right-click "
        f"{st['tool_running_after_right_click']}")


def project_unsolved_step(c):
    """Bad input 3: Project Photo while the active photo was never solved -> ERROR, materials unchanged."""
    st = c.st
    with override(c.img):
        bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo2.jpg"))
    st["second_photo"] = {"name": photo().name, "solved": photo().solved, "camera": bool(photo().camera)}
    b = bpy.data.objects["Building"]
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == b)
    bpy.context.view_layer.objects.active = b
    mats = materials(b)
    yield 1.0
    low3 = yield from scan_bottom(c.v3d)
    before = reports()
    yield from press_op(need(low3, "project_photo"), "project_photo (unsolved)", before)
    yield 1.0
    R["reports"]["project_unsolved"] = new_reports(before)
    st["project_unsolved_unchanged"] = materials(b) == mats
    log(f"project unsolved: {R['reports']['project_unsolved']}, unchanged {st['project_unsolved_unchanged']}")
    shot("error_project_unsolved")


def finish():
    R["state"] = R.get("state", {})
    with open(os.path.join(OUT, "review.json"), "w") as fh:
        json.dump(R, fh, indent=1, default=str)
    print("GUI-REVIEW-DONE", flush=True)
    gui.quit()


gui.later(lambda: guilib.run_generator(scenario(), R["errors"], finish), 3.0)
