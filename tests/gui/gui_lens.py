# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue 10 in a real Blender window (run by ``../shared/tools/blender-gui run``): a photo through a barrel lens.

    blender-gui run tests/gui/gui_lens.py -- ZIP OUTDIR

The photo: a webcam-like printed chessboard through a lens with k1 = -0.28, k2 = 0.06 (tests/blender/chessboard.py:
blur, noise, JPEG at quality 80), so the board's long grid lines are visibly curved; a grid mesh of the board.

1. the photo is added, its focal length typed, Estimate Distortion set to k1 (the Lens Distortion panel);
2. Draw Lines (its button), then real drags from end to end of long curved grid lines, near the photo's edges
   too: each must snap along its whole length (its samples from end to end, on the curve);
3. the lines are paired with the board's world lines; Solve (its button): the estimated k1 with σ in the report;
   the reprojected world lines are curves lying on the curved edges (measured against the true curves);
4. Detect Lines through the solved lens: the grid lines come out whole, drawn along their curves;
5. Look Through (its button), the 3D Viewport in wireframe: the board's edges over the undistorted background,
   screenshots of the whole frame and of its four corners;
6. Blender's own undistortion, the one Render Undistorted shows: a photo of round dots (in the pinhole image)
   at 3D points whose projections spread over the whole frame, seen through the solved lens, gets a Movie Clip
   with the camera's intrinsics (``camera.set_clip_intrinsics``), and the Movie Clip Editor's Build Proxy writes
   it undistorted
   (``BKE_tracking_undistort_frame``, as the camera background); each dot's centroid there against
   ``world_to_camera_view`` of its 3D point through the Blender camera.

Screenshots go to OUTDIR (look at them); OUTDIR/lens.json holds what was measured; "GUI-LENS-DONE" at the end.
"""

import glob
import importlib.util
import json
import math
import os
import sys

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
os.makedirs(os.path.join(OUT, "photos"), exist_ok=True)
PHOTO = os.path.join(OUT, "photos", "board_barrel.jpg")
DOTS = os.path.join(OUT, "photos", "dots.png")
R = {"steps": [], "errors": [], "state": {}}
MOD = "bl_ext.user_default.linepose"
# long grid lines of the pattern, those near its sides where the lens bends them most (its outer outline is a
# broken edge: white squares meet the white paper there)
LINES = ("row 1", "row 3", "row 6", "col 1", "col 4", "col 8")
INSET = 0.03                 # the drags start and end this share of the line's length from its ends
log, shot = guilib.recorder("gui-lens", OUT, R["steps"])
R["retries"] = guilib.RETRIES
ST = R["state"]


def mod(name):
    return __import__(f"{MOD}.{name}", fromlist=["x"])


def settings():
    return bpy.context.scene.linepose


def photo():
    return settings().photos[settings().active_photo_index]


def crop(src, dst, box):
    """Save the screen rectangle box = (x0, y0, x1, y1) (X pixels, y down) of screenshot ``src`` as ``dst``."""
    im = bpy.data.images.load(src)
    w, h = im.size
    px = np.empty(w * h * 4, np.float32)
    im.pixels.foreach_get(px)
    px = px.reshape(h, w, 4)[::-1]                           # rows from the top
    x0, y0, x1, y1 = (int(round(v)) for v in box)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    part = np.ascontiguousarray(px[y0:y1, x0:x1][::-1])
    out = bpy.data.images.new("crop", x1 - x0, y1 - y0)
    out.pixels.foreach_set(part.ravel())
    out.filepath_raw, out.file_format = dst, 'PNG'
    out.save()
    bpy.data.images.remove(out)
    bpy.data.images.remove(im)
    log(f"crop {os.path.basename(dst)} {box}")


def last_shot():
    return sorted(glob.glob(os.path.join(OUT, "[0-9][0-9]_*.png")))[-1]


def curve_distance(poly, pts):
    """Distance (px) of each point (M, 2) to the polyline (K, 2)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    s = np.clip(np.einsum("mij,ij->mi", pts[:, None] - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(pts[:, None] - (a[None] + s[..., None] * ab[None]), axis=2).min(axis=1)


# --- the scene ------------------------------------------------------------------------------------------------

def setup():
    bpy.context.preferences.view.show_splash = False
    gui.key("Escape")
    yield 1.0
    cb.save_jpeg(bpy, cb.render(), PHOTO, quality=80)
    res = bpy.ops.extensions.package_install_files(filepath=ZIP, repo="user_default", enable_on_install=True)
    log(f"install {res}; photo {PHOTO}")
    for ob in list(bpy.context.scene.objects):
        if ob.type == 'MESH':
            bpy.data.objects.remove(ob)
    guilib.board_mesh(cb)
    yield from guilib.two_editor_layout()
    yield from guilib.linepose_tabs()
    img = area('IMAGE_EDITOR')
    with override(img):
        bpy.ops.linepose.add_photo(filepath=PHOTO)
    yield 2.0
    p = photo()
    p.focal_unit, p.focal_px = 'PX', cb.FOCAL
    p.estimate_distortion = 'K1'
    gui.key("Escape")
    yield 1.0
    shot("photo_added")


# --- the scenario ---------------------------------------------------------------------------------------------

def draw_lines(img):
    """Real drags from end to end of long curved lines; each snaps along its whole length."""
    draw = mod("linepose_addon.operators.draw")
    top = yield from guilib.scan(img)
    yield from guilib.press(need(top, "draw_lines"), "draw lines", lambda: draw.STATE["running"])
    yield 1.0
    reg = region(img)
    size = tuple(photo().image.size)
    world = dict(cb.grid_lines())
    pairs_mod = mod("linepose_addon.core.pairs")
    rng = np.random.default_rng(4)
    ST["snaps"] = {}
    for name in LINES:
        truth = cb.photo_line(world[name], inset=0.0, n=400)           # the whole curve on the photo
        ends = cb.photo_line(world[name], inset=INSET, n=2)
        (x1, y1), (x2, y2) = (guilib.screen_of(reg, size, q + rng.uniform(-1.0, 1.0, 2)) for q in ends)
        n = len(photo().lines_2d)
        gui.drag(int(x1), int(y1), int(x2), int(y2))
        yield 1.8
        made = len(photo().lines_2d) > n
        rec = {"made": made, "message": draw.STATE["last_snap"]}
        if made:
            line = photo().lines_2d[photo().active_line_2d_index]
            s = pairs_mod.line_samples(line)
            d = curve_distance(truth, s)
            chord = float(np.hypot(*(ends[1] - ends[0])))
            cover = float(np.hypot(*(s[-1] - s[0]))) / chord
            mid = truth[len(truth) // 2]
            sag = float(curve_distance(np.array([truth[0], truth[-1]]), mid[None])[0])
            gap = float(np.hypot(*np.diff(s, axis=0).T).max()) / max(float(np.hypot(*(s[-1] - s[0]))), 1e-9)
            rec.update(uid=line.uid, n_samples=len(s), coverage=round(cover, 3), max_off_curve=round(float(d.max()), 3),
                       largest_gap=round(gap, 3), sagitta_px=round(sag, 1))
        ST["snaps"][name] = rec
        log(f"{name}: {rec}")
    gui.click(*map(int, guilib.screen_of(reg, size, (620, 20))))
    yield 1.0
    shot("lines_snapped_along_curves")


def pair_and_solve(img):
    p = photo()
    world = dict(cb.grid_lines())
    headless = mod("linepose_addon.headless")
    paired = []
    for name in LINES:
        uid = ST["snaps"][name].get("uid")
        if uid is None:
            continue
        paired.append(name)
        l3 = p.lines_3d.add()
        l3.uid = mod("linepose_addon.properties").new_uid(p.lines_3d)
        l3.p1, l3.p2 = tuple(world[name][0]), tuple(world[name][1])
        headless.pair_lines(p, uid, l3.uid)
    yield 1.0
    top = yield from guilib.scan(img)
    before = reports()
    solve = top.get("solve")
    if solve is None:
        yield from guilib.scroll(img, 'DOWN')
        solve = need((yield from guilib.scan(img)), "solve")
    yield from guilib.press_op(solve, "solve", before)
    yield 1.0
    p = photo()
    R_s = np.array(p.rotation).reshape(3, 3)
    R_t = cb.POSE[0]
    ang = math.degrees(2.0 * math.asin(min(1.0, float(np.linalg.norm(R_s - R_t)) / (2.0 * math.sqrt(2.0)))))
    C_s = -R_s.T @ np.array(p.translation)
    C_t = -R_t.T @ cb.POSE[1]
    ST["solve"] = {"reports": guilib.new_reports(before), "rms": p.rms_px, "k1": p.solved_k1, "std_k1": p.std_k1,
                   "true_k": [cb.K1, cb.K2], "angle_error_deg": ang,
                   "centre_error_mm": float(np.linalg.norm(C_s - C_t) * 1000)}
    # the reprojected world lines: curves on the curved edges
    ov = mod("linepose_addon.overlay.image_overlay")
    errs = {}
    for i, uv, _res, _inl, _en in ov.reprojections(p):
        name = paired[i]
        truth = cb.photo_line(world[name], inset=0.0, n=200)
        errs[name] = {"n_points": len(uv), "max_px": round(float(curve_distance(uv, truth[5:-5]).max()), 3)}
    ST["reprojections"] = errs
    log(f"solve: {ST['solve']}; reprojections {errs}")
    yield from guilib.scroll(img, 'UP')
    draw = mod("linepose_addon.operators.draw")
    top = yield from guilib.scan(img)
    yield from guilib.press(need(top, "draw_lines"), "drawing button (stop)", lambda: not draw.STATE["running"])
    yield 1.0
    shot("solved_curved_reprojections")
    yield from shot_photo_large(img, "solved_curved_reprojections_large", "crop_photo_reprojections.png")


def shot_photo_large(img, name, crop_name):
    """The photo as large as the editor allows (sidebar hidden): a screenshot ``name`` and its crop to the photo,
    ``crop_name``; then the sidebar back and the photo framed beside it."""
    img.spaces.active.show_region_ui = False
    yield 1.0
    with override(img):
        bpy.ops.image.view_all(fit_view=True)
    yield 1.5
    shot(name)
    reg = region(img)
    size = tuple(photo().image.size)
    a = guilib.screen_of(reg, size, (0, 0))
    b = guilib.screen_of(reg, size, size)
    crop(last_shot(), os.path.join(OUT, crop_name), (a[0], a[1], b[0], b[1]))
    img.spaces.active.show_region_ui = True
    yield 1.0
    mod("linepose_addon.editors").frame_image(win(), img)
    yield 1.5


def detect_curved(img):
    """Detect Lines through the solved lens: the board's long grid lines come out whole, drawn along their curve
    (through their samples)."""
    with override(img):
        res = bpy.ops.linepose.detect_lines()
    p = photo()
    n_curved = sum(1 for d in p.detections if len(d.samples) > 2)
    longest = max((math.dist(d.p1, d.p2) for d in p.detections), default=0.0)
    ST["detect"] = {"result": sorted(res), "detections": len(p.detections), "with_samples": n_curved,
                    "longest_px": round(longest, 1)}
    log(f"detect: {ST['detect']}")
    yield 1.5
    yield from shot_photo_large(img, "detected_curved", "crop_photo_detections.png")
    with override(img):
        bpy.ops.linepose.clear_detections()


def look_through(img, v3d):
    low = yield from guilib.scan_bottom(img)
    before = reports()
    r3d = v3d.spaces.active.region_3d
    yield from guilib.press(need(low, "look_through"), "look through", lambda: r3d.view_perspective == 'CAMERA')
    yield 1.5
    sh = v3d.spaces.active.shading
    sh.type = 'WIREFRAME'
    sh.wireframe_color_type = 'OBJECT'
    bpy.data.objects["Board"].color = (1.0, 0.2, 0.9, 1.0)
    v3d.spaces.active.overlay.show_floor = False
    v3d.spaces.active.overlay.show_axis_x = v3d.spaces.active.overlay.show_axis_y = False
    v3d.spaces.active.show_region_ui = False        # the camera frame as large as the viewport allows
    yield 1.0
    mod("linepose_addon.editors").frame_camera(win(), v3d, bpy.context.scene, photo().camera)
    yield 2.0
    cam = photo().camera
    ST["look"] = {"reports": guilib.new_reports(before), "perspective": r3d.view_perspective,
                  "backgrounds": [b.source for b in cam.data.background_images],
                  "undistorted": [b.clip_user.use_render_undistorted for b in cam.data.background_images
                                  if b.source == 'MOVIE_CLIP']}
    log(f"look through: {ST['look']}")
    shot("look_through_undistorted_background")
    reg = region(v3d)
    corners = mod("linepose_addon.editors")._frame_corners(bpy.context.scene, cam, reg, r3d)
    src = last_shot()
    xs = [gui.to_screen(reg, *c) for c in corners]
    x0, x1 = min(x for x, _y in xs), max(x for x, _y in xs)
    y0, y1 = min(y for _x, y in xs), max(y for _x, y in xs)
    crop(src, os.path.join(OUT, "crop_camera_frame.png"), (x0 - 4, y0 - 4, x1 + 4, y1 + 4))
    w, h = (x1 - x0) * 0.3, (y1 - y0) * 0.3
    for tag, (cx, cy) in {"top_left": (x0, y0), "top_right": (x1 - w, y0), "bottom_left": (x0, y1 - h),
                          "bottom_right": (x1 - w, y1 - h)}.items():
        crop(src, os.path.join(OUT, f"crop_corner_{tag}.png"), (cx, cy, cx + w, cy + h))
    v3d.spaces.active.show_region_ui = True
    yield 1.0


# --- Blender's own undistortion (Build Proxy, Undistorted) ---------------------------------------------------

def _dots(K, R, t, n=(9, 7), margin=14.0, sigma=2.5):
    """3D points (N, 3) at 0.2-0.4 m whose pinhole projections cover the frame; their photo, saved as a PNG:
    round dots of ``sigma`` px in the pinhole image (as small discs in the world would be), seen through K's lens
    (each photo pixel shows the dots at its undistorted position), so the undistorted dots are round again and
    their centroids unbiased (dots round on the photo would come out stretched towards the corners)."""
    distortion = mod("solver.distortion")
    xs = np.linspace(margin, K.width - margin, n[0])
    ys = np.linspace(margin, K.height - margin, n[1])
    uv = np.array([(x, y) for y in ys for x in xs])
    depth = np.linspace(0.2, 0.4, len(uv))
    xc = np.column_stack([(uv[:, 0] - K.cx) / K.fx, (uv[:, 1] - K.cy) / K.fy, np.ones(len(uv))]) * depth[:, None]
    X = (xc - t) @ R
    W, H = K.width, K.height
    P = np.stack(np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5), axis=-1)
    Pu = distortion.undistort(K, P)
    a = np.zeros((H, W))
    for x, y in uv:
        a += np.exp(-((Pu[..., 0] - x) ** 2 + (Pu[..., 1] - y) ** 2) / (2 * sigma ** 2))
    im = bpy.data.images.new("dots", W, H)
    px = np.ones((H, W, 4), np.float32)
    px[..., :3] = np.clip(np.nan_to_num(a), 0, 1)[::-1, :, None]
    im.pixels.foreach_set(px.ravel())
    im.filepath_raw, im.file_format = DOTS, 'PNG'
    im.save()
    bpy.data.images.remove(im)
    return X


def blender_undistortion():
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    p = photo()
    camera = mod("linepose_addon.camera")
    K = camera.solved_intrinsics(p)
    R, t = np.array(p.rotation).reshape(3, 3), np.array(p.translation)
    X = _dots(K, R, t)
    clip = bpy.data.movieclips.load(DOTS)
    camera.set_clip_intrinsics(clip, K)
    clip.use_proxy = True
    pr = clip.proxy
    for n in ("build_25", "build_50", "build_75", "build_100", "build_undistorted_25", "build_undistorted_50",
              "build_undistorted_75"):
        setattr(pr, n, False)
    pr.build_undistorted_100 = True
    pr.quality = 100
    info = area('INFO')
    info.type = 'CLIP_EDITOR'
    yield 1.0
    ce = area('CLIP_EDITOR')
    ce.spaces.active.clip = clip
    yield 1.0
    with override(ce):
        res = bpy.ops.clip.rebuild_proxy()
    log(f"rebuild proxy {res}")
    files = []
    for _ in range(120):
        files = glob.glob(os.path.join(os.path.dirname(DOTS), "BL_proxy", "**", "*undistorted*", "*"), recursive=True)
        if files:
            break
        yield 0.5
    yield 1.0
    ce.type = 'INFO'
    yield 1.0
    if not files:
        raise RuntimeError("Build Proxy wrote no undistorted frame")
    im = bpy.data.images.load(files[0])
    W, H = im.size
    px = np.empty(W * H * 4, np.float32)
    im.pixels.foreach_get(px)
    g = px.reshape(H, W, 4)[::-1, :, :3].mean(axis=2)       # rows from the top
    scene = bpy.context.scene
    cam = p.camera
    errs, corner = [], []
    for Xi in X:
        u, v, _z = world_to_camera_view(scene, cam, Vector(Xi))
        x, y = u * W, (1 - v) * H
        # a window of 4 σ each side, centred on the expected place
        c0, c1 = max(int(round(x)) - 10, 0), min(int(round(x)) + 10, W)
        r0, r1 = max(int(round(y)) - 10, 0), min(int(round(y)) + 10, H)
        patch = np.clip(g[r0:r1, c0:c1] - np.median(g), 0, None)
        cols, rows = np.meshgrid(np.arange(c0, c1) + 0.5, np.arange(r0, r1) + 0.5)
        wsum = patch.sum()
        if wsum <= 0:
            errs.append(float("inf"))
            continue
        d = math.hypot(float((patch * cols).sum() / wsum) - x, float((patch * rows).sum() / wsum) - y)
        errs.append(d)
        if min(x, W - x) < 20 and min(y, H - y) < 20:
            corner.append(d)
    ST["undistortion"] = {"file": os.path.relpath(files[0], OUT), "size": [W, H], "n_dots": len(errs),
                          "max_px": float(max(errs)), "mean_px": float(np.mean(errs)),
                          "corners_px": [round(c, 4) for c in corner]}
    log(f"Blender's undistortion vs the camera: {ST['undistortion']}")


def scenario():
    yield from setup()
    img, v3d = area('IMAGE_EDITOR'), area('VIEW_3D')
    yield from draw_lines(img)
    yield from pair_and_solve(img)
    yield from detect_curved(img)
    yield from look_through(img, v3d)
    yield from blender_undistortion()
    R["all_reports"] = reports()


def finish():
    with open(os.path.join(OUT, "lens.json"), "w") as fh:
        json.dump(R, fh, indent=1, default=str)
    print("GUI-LENS-DONE", flush=True)
    gui.quit()


gui.later(lambda: guilib.run_generator(scenario(), R["errors"], finish), 3.0)
