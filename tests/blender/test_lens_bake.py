# SPDX-License-Identifier: GPL-3.0-or-later
"""Projection and bake through a real lens (issue 10): the ORIGINAL, distorted photo is sampled through its
lens (linepose_addon/texture/lens.py), with no resampled copy in between.

- a printed chessboard photographed through a barrel lens (tests/blender/chessboard.py, k1 = −0.25, k2 = 0.05),
  solved from its grid lines with the known lens, baked from the distorted photo: the board's corners land where
  the UV layout puts them within 1 photo px, as the pinhole case does; the same bake with the lens IGNORED misses
  them by several px;
- a "photo" whose pixels hold their own (distorted) coordinates: the NumPy bake and the Cycles bake of the live
  projection material (the node group as Blender renders it) both sample it where the solver's projection
  through the lens puts each texel;
- the sample with a lens given to both photos: the NumPy bake and the Cycles bake of the projection material
  agree in colour and coverage (weights, feathering at both frames, occlusion); with no lens the node group has
  no lens nodes;
- bad input: a lens that folds the image over inside the frame is refused in the status bar by Project Photo
  and Bake Texture, and by the API, with nothing changed and no file written.
"""

import importlib
import os

import bench_texture  # examples/bench_texture.py: the sample's true cameras, the Cycles bake of the projection
import bpy
import chessboard as cb
import numpy as np
import pytest
from lp_helpers import load_json, state
from mathutils import Vector
from test_level_bake import numpy_vs_cycles
from test_texture import coords_image, quad_texel_points, steep_quad

LENS = (-0.25, 0.05, 0.0)


@pytest.fixture
def mods(linepose):
    pkg = linepose.__name__
    out = {n: importlib.import_module(f"{pkg}.linepose_addon.{n}")
           for n in ("projection", "bake", "camera", "headless")}
    out["pairs"] = importlib.import_module(f"{pkg}.linepose_addon.core.pairs")
    out["lens"] = importlib.import_module(f"{pkg}.linepose_addon.texture.lens")
    out["solver"] = importlib.import_module(f"{pkg}.solver")
    out["geometry"] = importlib.import_module(f"{pkg}.solver.geometry")
    return out


# --- the chessboard ------------------------------------------------------------------------------------------

X0, Y0 = -cb.MARGIN, -cb.MARGIN                       # the paper sheet: the quad, its UVs spanning 0..1
X1, Y1 = cb.COLS * cb.SQUARE + cb.MARGIN, cb.ROWS * cb.SQUARE + cb.MARGIN


def _board(scene):
    """The sheet as a quad in the plane z = 0, UV = its position on the sheet (affine)."""
    me = bpy.data.meshes.new("board")
    me.from_pydata([(X0, Y0, 0), (X1, Y0, 0), (X1, Y1, 0), (X0, Y1, 0)], [], [(0, 1, 2, 3)])
    uv = me.uv_layers.new(name="UVMap")
    for loop, (s, t) in zip(me.loops, [(0, 0), (1, 0), (1, 1), (0, 1)]):
        uv.data[loop.index].uv = (s, t)
    obj = bpy.data.objects.new("Board", me)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.update()
    return obj


def _chess_photo(mods, scene, tmp_path, k):
    """The chessboard photographed through lens ``k`` (JPEG), added as a LinePose photo with that lens, its 17
    grid lines drawn along the curved edges (samples) and paired, solved and given its camera."""
    headless, pairs = mods["headless"], mods["pairs"]
    path = str(tmp_path / f"chess_{k[0]:+.2f}.jpg")
    cb.save_jpeg(bpy, cb.render(ss=2, k=k[:2]), path, quality=90)
    photo = headless.add_photo(scene, path)
    photo.focal_unit, photo.focal_px = 'PX', cb.FOCAL
    photo.k1, photo.k2, photo.k3 = k
    for i, (_name, world) in enumerate(cb.grid_lines()):
        a, b = np.asarray(world, float)
        s = np.linspace(0.05, 0.95, 40)
        line = photo.lines_2d.add()
        line.uid = i + 1
        pairs.set_line_samples(line, cb.project(a + s[:, None] * (b - a), k=k[:2]))
        l3 = photo.lines_3d.add()
        l3.uid, l3.p1, l3.p2 = i + 1, tuple(a), tuple(b)
        headless.pair_lines(photo, line.uid, l3.uid)
    headless.solve_photo(scene, photo)
    headless.create_or_update_camera(scene, photo)
    return photo


def _edge_crossing(profile):
    """Sub-texel position (in samples) where a profile across one black/white edge crosses its middle level."""
    lo, hi = profile[:4].mean(), profile[-4:].mean()
    if abs(hi - lo) < 0.3:                            # no edge in the profile (the bake is that far off)
        return np.nan
    d = (profile - 0.5 * (lo + hi)) * np.sign(hi - lo)
    i = int(np.nonzero(d > 0)[0][0])
    return i - 1 + (-d[i - 1]) / (d[i] - d[i - 1]) if i > 0 else np.nan


def _board_corners(img, covered):
    """{(i, j): (s, t) in texels} of the inner corners of the pattern found in the baked sheet ``img`` (N, N)
    (display values, row 0 = bottom): each corner from the edges beside it (the vertical edge 0.3 square above
    and below it, the horizontal one left and right of it), profiles averaged over 5 texels."""
    N = img.shape[0]
    sx, sy = N / (X1 - X0), N / (Y1 - Y0)             # texels per metre
    half = int(0.4 * cb.SQUARE * min(sx, sy))
    found = {}
    for i in range(1, cb.COLS):
        for j in range(1, cb.ROWS):
            cs, ct = (i * cb.SQUARE - X0) * sx - 0.5, (j * cb.SQUARE - Y0) * sy - 0.5   # texel-index space
            c0, r0 = int(round(cs)), int(round(ct))
            box = covered[r0 - half - 3:r0 + half + 4, c0 - half - 3:c0 + half + 4]
            if r0 - half - 3 < 0 or c0 - half - 3 < 0 or box.shape != (2 * half + 7,) * 2 or not box.all():
                continue
            off = int(0.3 * cb.SQUARE * sy)
            xs = []
            for r in (r0 - off, r0 + off):            # across the vertical edge, below and above the corner
                prof = img[r - 2:r + 3, c0 - half:c0 + half + 1].mean(axis=0)
                xs.append(c0 - half + _edge_crossing(prof))
            off = int(0.3 * cb.SQUARE * sx)
            ys = []
            for c in (c0 - off, c0 + off):            # across the horizontal edge, left and right of it
                prof = img[r0 - half:r0 + half + 1, c - 2:c + 3].mean(axis=1)
                ys.append(r0 - half + _edge_crossing(prof))
            if np.isfinite(xs + ys).all():
                found[(i, j)] = (float(np.mean(xs)), float(np.mean(ys)))
    return found


def _corner_errors_px(found, N, k, pose):
    """Photo-pixel distance, through the true lens, between each found corner and the true one."""
    errs = []
    for (i, j), (s, t) in found.items():
        true = np.array([i * cb.SQUARE, j * cb.SQUARE, 0.0])
        got = np.array([X0 + (s + 0.5) / N * (X1 - X0), Y0 + (t + 0.5) / N * (Y1 - Y0), 0.0])
        p = cb.project(np.stack([true, got]), pose=pose, k=k[:2])
        errs.append(float(np.linalg.norm(p[1] - p[0])))
    return np.array(errs)


def _display(bake, res):
    return bake.srgb_encode(res.linear.astype(np.float64)).mean(axis=-1)


@pytest.mark.parametrize("k", [LENS, (0.0, 0.0, 0.0)], ids=["barrel", "pinhole"])
def test_chessboard_corners_land_where_the_uv_layout_puts_them(mods, scene, tmp_path, k):
    bake, proj = mods["bake"], mods["projection"]
    obj = _board(scene)
    photo = _chess_photo(mods, scene, tmp_path, k)
    view = proj.view_from_photo(photo)
    assert view.distortion == pytest.approx(k, abs=1e-7)        # (float properties)
    R = np.array(photo.rotation).reshape(3, 3)
    pose = (R, np.array(photo.translation))
    N = 512
    opt = bake.BakeOptions(size=N, margin=0)
    res = bake.bake_photos(scene, obj, [view], str(tmp_path / "board.png"), opt)
    found = _board_corners(_display(bake, res), res.covered)
    err = _corner_errors_px(found, N, k, pose)
    print(f"\n[chessboard {k}] solve RMS {photo.rms_px:.4f} px; {len(err)} of {(cb.COLS - 1) * (cb.ROWS - 1)} inner "
          f"corners, error max {err.max():.3f} px, median {np.median(err):.3f} px (photo pixels)")
    assert len(found) >= 30
    assert err.max() < 1.0
    if not any(k):
        return
    # the same photo and camera with the lens ignored (the pinhole projection of today): clearly off
    ignored = proj.PhotoView(name=view.name, image=view.image, camera=view.camera)
    res0 = bake.bake_photos(scene, obj, [ignored], str(tmp_path / "board0.png"), opt)
    found0 = _board_corners(_display(bake, res0), res0.covered & res.covered)
    err0 = _corner_errors_px(found0, N, k, pose)
    print(f"[chessboard {k}] lens ignored: {len(err0)} corners, error max {err0.max():.3f} px, median "
          f"{np.median(err0):.3f} px")
    assert len(found0) >= 20
    assert err0.max() > 5.0 and np.median(err0) > 3 * np.median(err)


# --- where the photo is sampled: NumPy and Cycles against the solver ------------------------------------------

def test_numpy_bake_and_projection_nodes_sample_the_photo_through_the_lens(mods, scene, tmp_path):
    proj, bake, solver, geometry = mods["projection"], mods["bake"], mods["solver"], mods["geometry"]
    obj = steep_quad(scene)
    W, H = 320, 240
    K = solver.Intrinsics(width=W, height=H, fx=230.0, cx=150.0, cy=131.0).with_distortion((-0.2, 0.03, -0.002))
    R, t = cb.look_at(np.array([0.5, -4.0, 2.0]), np.array(obj.matrix_world @ Vector((3, 3, 0))))
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    mods["camera"].apply_intrinsics(cam, scene, solver.Intrinsics(width=W, height=H, fx=230.0, cx=150.0, cy=131.0))
    cam.matrix_world = mods["camera"].pose_to_blender_matrix_world(R, t)
    bpy.context.view_layer.update()
    view = proj.PhotoView(name="coords", image=coords_image(W, H), camera=cam, distortion=K.distortion)

    N = 64
    res = bake.bake_photos(scene, obj, [view], str(tmp_path / "coords.png"), bake.BakeOptions(size=N, margin=0))
    cyc = bench_texture.cycles_blend(bpy, np, proj, scene, obj, [view], N)
    X, _local = quad_texel_points(obj, N)
    expect = geometry.project_points(R, t, K, X).reshape(N, N, 2)        # through the lens
    pinhole = geometry.project_points_pinhole(R, t, K, X).reshape(N, N, 2)
    inner = (expect[..., 0] > 1) & (expect[..., 0] < W - 1) & (expect[..., 1] > 1) & (expect[..., 1] < H - 1)

    def px(lin):
        return np.stack([lin[..., 0] * W, (1 - lin[..., 1]) * H], -1)

    ok = res.covered & inner
    assert ok.sum() > 0.3 * N * N, ok.sum()
    err = np.linalg.norm(px(res.linear) - expect, axis=-1)[ok]
    lens_px = np.linalg.norm(pinhole - expect, axis=-1)[ok]
    cyc_cov = res.islands & (cyc[..., 0] < bench_texture.SENTINEL / 2)
    both = ok & cyc_cov
    err_c = np.linalg.norm(px(cyc) - expect, axis=-1)[both]
    print(f"\n[lens sampling] {ok.sum()} texels (the lens moves them by up to {lens_px.max():.1f} px): NumPy max "
          f"{err.max():.4f} px; Cycles (projection nodes) max {err_c.max():.4f} px, coverage differs at "
          f"{int((cyc_cov ^ res.covered).sum())} texels")
    assert lens_px.max() > 10.0
    assert err.max() < 0.02, err.max()
    assert both.sum() > 0.95 * ok.sum() and err_c.max() < 0.05, err_c.max()
    assert int((cyc_cov ^ res.covered).sum()) <= 0.01 * res.covered.sum()
    # points spread over each texel's footprint go through the lens too: their mean is near the centre's (the
    # mapping's curvature over a texel spanning several photo px), not the pinhole points' (up to 13 px away)
    four = bake.bake_photos(scene, obj, [view], str(tmp_path / "coords4.png"),
                            bake.BakeOptions(size=N, margin=0, samples=4))
    err4 = np.linalg.norm(px(four.linear) - expect, axis=-1)[ok & four.covered]
    print(f"[lens sampling] 4 samples per texel: max {err4.max():.4f} px")
    assert np.array_equal(four.covered, res.covered) and err4.max() < 0.5, err4.max()


# --- the node group against the NumPy bake on the sample ------------------------------------------------------

def test_lens_bake_matches_the_cycles_bake_of_the_projection_material(mods, sample, tmp_path):
    proj, bake = mods["projection"], mods["bake"]
    truth = load_json(os.path.join(sample, "truth.json"))
    views = bench_texture.true_views(proj, sample, truth)
    vs = [views["photo"], views["photo2"]]
    for v, k in zip(vs, [(-0.12, 0.02, 0.0), (0.08, 0.0, -0.01)]):   # barrel and pincushion
        v.distortion = k
    N = 256
    res, cyc_cov, differ, d = numpy_vs_cycles(mods, vs, N, str(tmp_path / "np.png"))
    both = cyc_cov & res.covered
    pinhole = bench_texture.true_views(proj, sample, truth)
    plain = bake.bake_photos(bpy.context.scene, bpy.data.objects["Building"], [pinhole["photo"], pinhole["photo2"]],
                             str(tmp_path / "plain.png"), bake.BakeOptions(size=N))
    moved = np.abs(plain.linear[both & plain.covered] - res.linear[both & plain.covered]).mean()
    print(f"\n[lens numpy vs cycles {N}] coverage differs at {differ} of {cyc_cov.sum()} texels; colour difference "
          f"max {d.max():.4f}, mean {d.mean():.5f} (linear); the lens changes the colours by {moved:.4f} on average")
    assert differ <= 5e-4 * cyc_cov.sum()
    assert d.mean() < 5e-4 and np.quantile(d, 0.999) < 0.01
    assert moved > 20 * d.mean()


def test_a_pinhole_photo_gets_no_lens_nodes(mods, sample):
    proj = mods["projection"]
    view = bench_texture.true_views(proj, sample, load_json(os.path.join(sample, "truth.json")))["photo"]

    def group(k):
        view.distortion = k
        (ng,) = proj.build_views([view])
        tex = {n.image.name.startswith(proj.DEPTH_PREFIX): n for n in ng.nodes if n.bl_idname == "ShaderNodeTexImage"}
        same = tex[False].inputs["Vector"].links[0].from_node == tex[True].inputs["Vector"].links[0].from_node
        return len(ng.nodes), same

    n0, same0 = group((0.0, 0.0, 0.0))
    n1, same1 = group((-0.1, 0.0, 0.0))
    n3, _ = group((-0.1, -0.01, 0.001))        # (folds at the normalised radius 1.6, beyond the frame)
    print(f"\n[nodes] pinhole {n0}, k1 {n1}, k1..k3 {n3} nodes")
    assert same0 and not same1                 # a pinhole photo is read where the depth map is
    assert n0 < n1 < n3 == n1 + 2               # k2, k3: two more terms of the polynomial


# --- bad input -------------------------------------------------------------------------------------------------

def _board_scene(mods, scene, tmp_path, k):
    obj = _board(scene)
    photo = _chess_photo(mods, scene, tmp_path, k)
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    return obj, photo


def test_a_lens_that_folds_inside_the_frame_is_refused(mods, scene, tmp_path):
    proj, bake = mods["projection"], mods["bake"]
    obj, photo = _board_scene(mods, scene, tmp_path, (-0.2, 0.0, 0.0))   # folds at the normalised radius 1.29
    # the camera made wider by hand (its frame reaches 1.48): the solved lens now folds inside it
    photo.camera.data.lens *= 0.5
    out = str(tmp_path / "never.png")
    before = state(scene)
    for op, kw in ((bpy.ops.linepose.project_photo, {}), (bpy.ops.linepose.bake_texture, {"filepath": out})):
        with pytest.raises(RuntimeError, match=r"cannot be projected: its lens distortion .* folds the image over"):
            op(**kw)
        assert state(scene) == before and not os.path.exists(out)
    assert obj.get(proj.PROP_ORIGINALS) is None and not any(m.get(proj.PROP_PROJECTED) for m in bpy.data.materials)
    # a photo not solved yet, with a camera and typed coefficients that fold: refused too
    photo.camera.data.lens *= 2.0
    photo.solved = False
    photo.k1, photo.k2 = -0.9, 0.0
    before = state(scene)
    with pytest.raises(RuntimeError, match=r"folds the image over"):
        bpy.ops.linepose.bake_texture(filepath=out)
    assert state(scene) == before and not os.path.exists(out)
    # the API: a view given such a lens, or one that is not numbers
    for k, words in (((-2.0, 0.0, 0.0), "folds the image over"), ((float("nan"), 0.0, 0.0), "three finite")):
        view = proj.PhotoView(name="bad", image=photo.image, camera=photo.camera, distortion=k)
        with pytest.raises(proj.ProjectionError, match=words):
            bake.bake_photos(scene, obj, [view], out)
        with pytest.raises(proj.ProjectionError, match=words):
            proj.project_photos(scene, obj, [view])
        assert not os.path.exists(out) and obj.get(proj.PROP_ORIGINALS) is None


def test_lens_module_is_pure(mods):
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(mods["lens"]))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(("." * node.level) + (node.module or ""))
    assert names <= {"__future__", "math", "dataclasses", "numpy", "...solver.distortion"}, names
