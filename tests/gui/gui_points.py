# SPDX-License-Identifier: GPL-3.0-or-later
"""Point pairs in a real Blender window (run by ``../shared/tools/blender-gui run``).

    blender-gui run tests/gui/gui_points.py -- ZIP OUTDIR

Installs the extension zip, appends the sample model, adds the sample photo with its line pairs
(examples/sample/photo_pairs.json), starts the line tool, then in Edit Mode (vertex select):

- Ctrl+click on the photo with NO vertex selected: nothing is added, the status bar says what to do;
- for three Building corners: select the vertex, REAL Ctrl+click on the photo where the corner shows (its
  projection through the sample's true camera, examples/sample/truth.json, ~1 px off like a person's click);
- Ctrl+Z in Edit Mode after the third point (the tool's own history undoes it), then Ctrl+Shift+Z;
- back in Object Mode: drag the third point's marker 30 px, Ctrl+Z, click it, X, Ctrl+Z;
- solve (lines + points) and take screenshots of the photo points with their reprojections and of the 3D view.

Writes OUTDIR/result.json and screenshots; prints "GUI-POINTS-DONE" at the end.
"""

import importlib.util
import json
import os
import sys

import bpy
import gui
import numpy as np

# guilib.py sits next to this script; blender --python does not put this folder on sys.path: load it by its path
_spec = importlib.util.spec_from_file_location("guilib", os.path.join(os.path.dirname(__file__), "guilib.py"))
guilib = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(guilib)

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ZIP, OUT = argv[0], argv[1]
SAMPLE = os.path.join(os.getcwd(), "examples", "sample")
os.makedirs(OUT, exist_ok=True)
RESULT = {"steps": [], "errors": [], "points": {}}
S = {}
with open(os.path.join(SAMPLE, "truth.json")) as _fh:
    TRUTH = json.load(_fh)["cameras"]["photo"]


log, shot = guilib.recorder("gui-points", OUT, RESULT["steps"])


def photo():
    sc = bpy.context.scene
    return sc.linepose.photos[sc.linepose.active_photo_index]


def img_area():
    return guilib.area('IMAGE_EDITOR')


def draw_module():
    return __import__("bl_ext.user_default.linepose.linepose_addon.operators.draw", fromlist=["STATE"])


def to_screen_px(px):
    """Photo pixel -> X screen pixel of the Image Editor."""
    reg = guilib.region(img_area())
    w, h = photo().image.size[:]
    return gui.to_screen(reg, *reg.view2d.view_to_region(px[0] / w, 1.0 - px[1] / h, clip=False))


def ctrl_click(x, y):
    gui._x("mousemove", int(x), int(y), "sleep", 0.2, "keydown", "ctrl", "sleep", 0.1, "click", 1, "sleep", 0.1,
           "keyup", "ctrl")


# --- set-up ------------------------------------------------------------------------------------------------

def step_install():
    bpy.context.preferences.view.show_splash = False
    guilib.install_and_load_sample(ZIP, SAMPLE, log)
    gui.key("Escape")


def step_split():
    v3d = guilib.area('VIEW_3D')
    with guilib.override(v3d):
        bpy.ops.screen.area_split(direction='VERTICAL', factor=0.6)


def step_image_editor():
    scr = bpy.context.window_manager.windows[0].screen
    left = min((a for a in scr.areas if a.type == 'VIEW_3D'), key=lambda a: a.x)
    left.type = 'IMAGE_EDITOR'
    for a in scr.areas:
        if a.type in {'IMAGE_EDITOR', 'VIEW_3D'}:
            a.spaces.active.show_region_ui = True


def step_photo():
    area = img_area()
    with guilib.override(area):
        log(f"add_photo {bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, 'photo.jpg'))}")
        log(f"import_pairs {bpy.ops.linepose.import_pairs(filepath=os.path.join(SAMPLE, 'photo_pairs.json'))}")
    p = photo()
    area.spaces.active.image = p.image
    with guilib.override(area):
        bpy.ops.image.view_all(fit_view=True)
    for a in (area, guilib.area('VIEW_3D')):
        guilib.region(a, 'UI').active_panel_category = "LinePose"
    # the 3D view looks at the building from the photo's side
    v3d = guilib.area('VIEW_3D')
    r3d = v3d.spaces.active.region_3d
    from mathutils import Euler, Vector
    b = bpy.data.objects["Building"]
    corners = np.array([b.matrix_world @ Vector(c) for c in b.bound_box])
    r3d.view_perspective = 'PERSP'
    r3d.view_rotation = Euler((np.radians(75), 0, np.radians(-20)), 'XYZ').to_quaternion()
    r3d.view_location = Vector(((corners.min(0) + corners.max(0)) / 2).tolist())
    r3d.view_distance = 2.4 * float(np.linalg.norm(corners.max(0) - corners.min(0)))
    for ob in bpy.context.scene.objects:
        ob.select_set(ob == b)
    bpy.context.view_layer.objects.active = b
    with guilib.override(v3d):
        bpy.ops.object.mode_set(mode='EDIT')
        bpy.ops.mesh.select_mode(type='VERT')
        bpy.ops.mesh.select_all(action='DESELECT')
    with guilib.override(area):
        log(f"draw_lines {bpy.ops.linepose.draw_lines('INVOKE_DEFAULT')}")


def _corners():
    """Three Building vertices, far apart on the photo, visible in the Image Editor (not under its sidebar):
    (vertex index, world position, true pixel)."""
    import bmesh
    from bl_ext.user_default.linepose.solver import Intrinsics
    from bl_ext.user_default.linepose.solver.geometry import project_points

    ob = bpy.data.objects["Building"]
    bm = bmesh.from_edit_mesh(ob.data)
    mw = np.array(ob.matrix_world)
    X = np.array([mw[:3, :3] @ np.array(v.co) + mw[:3, 3] for v in bm.verts])
    K = Intrinsics(**TRUTH["intrinsics"])
    R, t = np.array(TRUTH["rotation"]), np.array(TRUTH["translation"])
    uv = project_points(R, t, K, X)
    z = (X @ R.T + t)[:, 2]
    reg, ui = guilib.region(img_area()), guilib.region(img_area(), 'UI')
    x_max = (ui.x - reg.x - 30) if ui.width > 1 else reg.width - 30
    ok = []
    for i in range(len(X)):
        if z[i] <= 0 or not (20 <= uv[i][0] <= 1260 and 20 <= uv[i][1] <= 940):
            continue
        x, y = reg.view2d.view_to_region(uv[i][0] / 1280, 1.0 - uv[i][1] / 960, clip=False)
        if 30 <= x <= x_max and 30 <= y <= reg.height - 30:
            ok.append(i)
    # a visible corner is one no other vertex hides: nearest to the camera among those within 3 px
    vis = [i for i in ok if all(z[i] <= z[j] + 1e-6 for j in ok if np.linalg.norm(uv[i] - uv[j]) < 3.0)]
    chosen = [min(vis, key=lambda i: uv[i][0] + uv[i][1])]            # top-left-most
    while len(chosen) < 3:
        chosen.append(max(vis, key=lambda i: min(np.linalg.norm(uv[i] - uv[j]) for j in chosen)))
    return [(i, X[i].tolist(), uv[i].tolist()) for i in chosen]


def step_ctrl_click_without_vertex():
    S["corners"] = _corners()
    log(f"corners {[(i, [round(c, 1) for c in px]) for i, _x, px in S['corners']]}")
    S["n_before_bad"] = len(photo().points)
    x, y = to_screen_px((640, 300))
    ctrl_click(x, y)


def step_after_bad():
    S["n_after_bad"] = len(photo().points)
    S["msg_bad"] = draw_module().STATE["last_snap"]
    log(f"Ctrl+click with no vertex: {S['n_before_bad']} -> {S['n_after_bad']} points; '{S['msg_bad']}'")
    shot("ctrl_click_no_vertex")


def step_select_vertex(k):
    import bmesh

    ob = bpy.data.objects["Building"]
    bm = bmesh.from_edit_mesh(ob.data)
    bm.verts.ensure_lookup_table()
    for v in bm.verts:
        v.select = False
    for e in bm.edges:
        e.select = False
    for f in bm.faces:
        f.select = False
    bm.verts[S["corners"][k][0]].select = True
    bmesh.update_edit_mesh(ob.data)
    rng = np.random.default_rng(k)
    px = np.array(S["corners"][k][2]) + rng.uniform(-0.4, 0.4, 2)     # the click lands within ~1 px
    x, y = to_screen_px(px)
    S.setdefault("clicked_screen", []).append((int(x), int(y)))
    ctrl_click(x, y)


def step_retry_click(k):
    """Real clicks on the virtual screen are sometimes lost under load: click again (logged) if no point came."""
    if len(photo().points) < k + 1:
        x, y = S["clicked_screen"][-1]
        log(f"Ctrl+click {k} had no effect; clicking again")
        ctrl_click(x, y)


def step_record_point(k):
    p = photo()
    pts = [(tuple(pt.p2d), tuple(pt.p3d), pt.source) for pt in p.points]
    RESULT["points"][k] = pts
    log(f"after Ctrl+click {k}: {len(pts)} points; last {pts[-1] if pts else None}")


def step_edit_undo():
    S["n_before_edit_undo"] = len(photo().points)
    gui.key("ctrl+z")


def step_edit_undo_check():
    S["n_after_edit_undo"] = len(photo().points)
    log(f"Ctrl+Z in Edit Mode: {S['n_before_edit_undo']} -> {S['n_after_edit_undo']} points")
    if S["n_after_edit_undo"] < S["n_before_edit_undo"]:
        gui.key("ctrl+shift+z")                           # redo: the point back


def step_object_mode():
    """A real Tab over the 3D view leaves Edit Mode (and records the global undo step, as for a user)."""
    S["n_after_edit_redo"] = len(photo().points)
    reg = guilib.region(guilib.area('VIEW_3D'))
    x, y = gui.to_screen(reg, reg.width * 0.3, reg.height * 0.5)
    gui._x("mousemove", int(x), int(y), "sleep", 0.3, "key", "Tab")


def step_object_mode_check():
    S["mode_after_tab"] = bpy.context.object.mode if bpy.context.object else None
    S["n_after_tab"] = len(photo().points)
    log(f"after Tab: mode {S['mode_after_tab']}, {S['n_after_tab']} points")


def step_drag_point():
    p = photo()
    k = len(p.points) - 1
    S["drag_idx"] = k
    S["drag_before"] = list(p.points[k].p2d)
    x, y = to_screen_px(p.points[k].p2d)
    gui.drag(int(x), int(y), int(x) + 30, int(y) + 12)


def step_drag_check():
    p = photo()
    S["drag_after"] = list(p.points[S["drag_idx"]].p2d)
    S["n_after_drag"] = len(p.points)
    log(f"point dragged {S['drag_before']} -> {S['drag_after']}")
    shot("point_dragged")
    gui.key("ctrl+z")


def step_drag_undo_check():
    pts = photo().points
    S["n_after_drag_undo"] = len(pts)
    if S["drag_idx"] >= len(pts):
        RESULT["errors"].append(f"Ctrl+Z after the drag left {len(pts)} points")
        return
    S["drag_after_undo"] = list(pts[S["drag_idx"]].p2d)
    log(f"after Ctrl+Z: {S['drag_after_undo']}")
    x, y = to_screen_px(pts[S["drag_idx"]].p2d)
    gui.click(int(x), int(y))


def step_delete():
    p = photo()
    S["selected_before_x"] = [pt.select for pt in p.points]
    S["n_before_x"] = len(p.points)
    gui.key("x")


def step_delete_check():
    S["n_after_x"] = len(photo().points)
    log(f"X: {S['n_before_x']} -> {S['n_after_x']} points (selected {S['selected_before_x']})")
    gui.key("ctrl+z")


def step_delete_undo_check():
    S["n_after_x_undo"] = len(photo().points)
    log(f"Ctrl+Z: {S['n_after_x_undo']} points")


def step_solve():
    with guilib.override(img_area(), 'UI'):
        res = bpy.ops.linepose.solve()
    p = photo()
    S["solve"] = str(res)
    S["point_res"] = [(pt.residual_px, pt.inlier, pt.enabled) for pt in p.points]
    R = np.array(p.rotation).reshape(3, 3)
    t = np.array(p.translation)
    S["center_error_m"] = float(np.linalg.norm(-R.T @ t - np.array(TRUTH["camera_center"])))
    log(f"solve {res}: RMS {p.rms_px:.3f} px, {p.n_inliers} inliers, points {S['point_res']}, "
        f"camera centre off by {S['center_error_m'] * 100:.1f} cm")


def step_scroll_sidebar():
    """Scroll the Image Editor's sidebar (real wheel) down to the Point Pairs list."""
    ui = guilib.region(img_area(), 'UI')
    x, y = gui.to_screen(ui, 6, ui.height * 0.5)       # the left margin: not over a list (lists scroll)
    gui._x("mousemove", int(x), int(y), "sleep", 0.2, *sum((["click", 5, "sleep", 0.05] for _ in range(25)), []))


def step_after_solve():
    shot("solved_points_overlay")
    # zoom in on the second point so the marker, its reprojection and the residual are readable
    area = img_area()
    p = photo()
    w, h = p.image.size[:]
    q = p.points[1].p2d
    with guilib.override(area):
        bpy.ops.image.view_all(fit_view=True)
        bpy.ops.image.view_pan(offset=(q[0] - w / 2, h / 2 - q[1]))   # image pixels from the centre
        bpy.ops.image.view_zoom_ratio(ratio=4.0)


def step_zoomed():
    shot("solved_point_zoomed")


def step_outlier():
    """Move the second point 40 px off and solve again: its reprojection is an outlier (red)."""
    p = photo()
    a = p.points[1].p2d
    p.points[1].p2d = (a[0] + 40.0, a[1] + 25.0)
    with guilib.override(img_area()):
        bpy.ops.image.view_all(fit_view=True)
    with guilib.override(img_area(), 'UI'):
        res = bpy.ops.linepose.solve()
    S["outlier_res"] = [(pt.residual_px, pt.inlier) for pt in p.points]
    log(f"solve with point 2 moved 47 px: {res} {S['outlier_res']}")


def step_outlier_shot():
    shot("point_outlier")
    v3d = guilib.area('VIEW_3D')
    v3d.spaces.active.show_region_ui = False
    with guilib.override(v3d):
        bpy.ops.view3d.view_selected()          # the Building (selected) fills the 3D view


def step_view3d_shot():
    shot("view3d_points")


def finish():
    try:
        RESULT["state"] = {k: v for k, v in S.items()}
        with open(os.path.join(OUT, "result.json"), "w") as fh:
            json.dump(RESULT, fh, indent=1, default=str)
    finally:
        print("GUI-POINTS-DONE", flush=True)
        gui.quit()


def build_steps():
    steps = [(step_install, 1.5), (step_split, 0.8), (step_image_editor, 1.0), (step_photo, 2.0),
             (step_ctrl_click_without_vertex, 1.5), (step_after_bad, 0.8)]
    for k in range(3):
        steps += [(lambda k=k: step_select_vertex(k), 1.5), (lambda k=k: step_retry_click(k), 1.5),
                  (lambda k=k: step_retry_click(k), 1.5), (lambda k=k: step_record_point(k), 0.5)]
    steps += [(step_edit_undo, 1.2), (step_edit_undo_check, 1.2),
              (step_object_mode, 1.5), (step_object_mode_check, 0.3),
              (step_drag_point, 1.8), (step_drag_check, 1.2), (step_drag_undo_check, 1.2),
              (step_delete, 1.0), (step_delete_check, 1.2), (step_delete_undo_check, 0.5),
              (step_solve, 1.0), (step_scroll_sidebar, 2.5), (step_after_solve, 2.0), (step_zoomed, 0.8),
              (step_outlier, 1.5), (step_outlier_shot, 1.5), (step_view3d_shot, 0.5),
              (finish, 0.3)]
    return steps


gui.later(lambda: guilib.run_steps(build_steps(), RESULT["errors"], finish), 3.0)
