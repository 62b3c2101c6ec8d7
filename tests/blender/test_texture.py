# SPDX-License-Identifier: GPL-3.0-or-later
"""Projection and bake (linepose_addon/projection.py, bake.py, operators/texture.py) on small scenes.

- perspective-correct per texel: a steep quad, a "photo" whose pixels hold their own coordinates, the baked
  photo coordinates against the solver's own projection (and against what per-vertex UVs would give);
- the shipped sample with its true cameras (built through camera.py's conversion): PSNR against the true
  texture, share of hidden texels painted (truth by ray casting), two photos covering the union;
- materials / settings restored, PNG and mask written, re-projection after a camera change, save/reload;
- bad input: a readable error and nothing changed.
"""

import os

import bpy
import make_sample  # examples/make_sample.py: the sample's truth helpers (texel positions, ray-cast visibility)
import numpy as np
import pytest
from chessboard import look_at
from lp_helpers import load_json
from mathutils import Matrix, Vector


@pytest.fixture
def mods(linepose):
    import importlib

    pkg = linepose.__name__
    names = ("projection", "bake", "camera", "headless")
    out = {n: importlib.import_module(f"{pkg}.linepose_addon.{n}") for n in names}
    out["solver"] = importlib.import_module(f"{pkg}.solver")
    importlib.import_module(f"{pkg}.solver.geometry")
    return out


def _camera_from_pose(mods, scene, name, R, t, K):
    cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    scene.collection.objects.link(cam)
    mods["camera"].apply_intrinsics(cam, scene, K)
    cam.matrix_world = mods["camera"].pose_to_blender_matrix_world(R, t)
    bpy.context.view_layer.update()
    return cam


# --- perspective correctness ---------------------------------------------------------------------------------

def steep_quad(scene):
    """A 6 m quad (two triangles, UVs over 0..1, one material slot), rotated and moved (seen at a steep angle
    from the cameras of the tests)."""
    me = bpy.data.meshes.new("quad")
    me.from_pydata([(0, 0, 0), (6, 0, 0), (6, 6, 0), (0, 6, 0)], [], [(0, 1, 2, 3)])
    uv = me.uv_layers.new(name="UVMap")
    for loop, (u, v) in zip(me.loops, [(0, 0), (1, 0), (1, 1), (0, 1)]):
        uv.data[loop.index].uv = (u, v)
    me.materials.append(bpy.data.materials.new("quad"))   # (a slot, for a Cycles bake's material)
    obj = bpy.data.objects.new("Quad", me)
    scene.collection.objects.link(obj)
    obj.matrix_world = Matrix.Translation((1.0, -2.0, 0.5)) @ Matrix.Rotation(0.3, 4, "Z")
    bpy.context.view_layer.update()
    return obj


def quad_texel_points(obj, N):
    """(N, N, 3) world points of the texel centres of ``steep_quad`` baked at N x N, row 0 = bottom."""
    jv, iv = np.mgrid[0:N, 0:N]
    local = np.stack([(iv + 0.5) / N * 6, (jv + 0.5) / N * 6, np.zeros_like(iv, dtype=float)], -1).reshape(-1, 3)
    M = np.array(obj.matrix_world)
    return local @ M[:3, :3].T + M[:3, 3], local


def coords_image(W, H):
    """A float "photo" whose every pixel holds the image-space coordinates (u, v) of its centre (bottom-left
    origin)."""
    img = bpy.data.images.new("coords", W, H, alpha=True, float_buffer=True)
    img.colorspace_settings.is_data = True
    jj, ii = np.mgrid[0:H, 0:W]
    px = np.zeros((H, W, 4), np.float32)
    px[..., 0] = (ii + 0.5) / W
    px[..., 1] = (jj + 0.5) / H
    px[..., 3] = 1
    img.pixels.foreach_set(px.ravel())
    return img


@pytest.mark.parametrize("W, H, cx, cy", [(320, 240, 150.0, 131.0), (240, 320, 127.0, 150.0)],
                         ids=["landscape", "portrait"])
def test_projection_is_perspective_correct_per_texel(mods, scene, tmp_path, W, H, cx, cy):
    proj, bake, solver = mods["projection"], mods["bake"], mods["solver"]
    obj = steep_quad(scene)
    K = solver.Intrinsics(width=W, height=H, fx=260.0, cx=cx, cy=cy)  # off-centre principal point
    C = np.array([0.5, -5.0, 2.0])
    R, t = look_at(C, np.array(obj.matrix_world @ Vector((3, 3, 0))))
    cam = _camera_from_pose(mods, scene, "cam", R, t, K)
    view = proj.PhotoView(name="coords", image=coords_image(W, H), camera=cam)

    N = 64
    res = bake.bake_photos(scene, obj, [view], str(tmp_path / "coords.png"), bake.BakeOptions(size=N, margin=0))
    X, local = quad_texel_points(obj, N)         # texel centres in world space
    M = np.array(obj.matrix_world)
    expect = solver.geometry.project_points(R, t, K, X).reshape(N, N, 2)
    got = np.stack([res.linear[..., 0] * W, (1 - res.linear[..., 1]) * H], -1)
    # photo pixels away from the frame border (where the coordinate image is clamped)
    inner = (expect[..., 0] > 1) & (expect[..., 0] < W - 1) & (expect[..., 1] > 1) & (expect[..., 1] < H - 1)
    ok = res.covered & inner
    assert ok.sum() > 0.3 * N * N, ok.sum()
    err = np.linalg.norm(got - expect, axis=-1)[ok]
    print(f"\n[perspective] {ok.sum()} texels, max error {err.max():.4f} px, mean {err.mean():.5f} px")
    assert err.max() < 0.02, err.max()
    # per-vertex UVs (what UV Project / Project from View give) interpolated affinely over a triangle
    Vw = np.array([M[:3, :3] @ np.array(v) + M[:3, 3] for v in [(0, 0, 0), (6, 0, 0), (6, 6, 0)]])
    pv = solver.geometry.project_points(R, t, K, Vw)
    s, u_ = local[:, 0] / 6, local[:, 1] / 6
    tri = (s >= u_).reshape(N, N)  # triangle (0,1,2): barycentric (1-s, s-u, u)
    affine = ((1 - s)[:, None] * pv[0] + (s - u_)[:, None] * pv[1] + u_[:, None] * pv[2]).reshape(N, N, 2)
    aff_err = np.linalg.norm(affine - expect, axis=-1)[ok & tri]
    print(f"[perspective] per-vertex affine UVs would be off by up to {aff_err.max():.1f} px")
    assert aff_err.max() > 5.0  # the scene is steep enough to tell the two apart


# --- the sample -------------------------------------------------------------------------------------------

@pytest.fixture
def sample_scene(mods, sample):
    d = sample
    scene = bpy.context.scene
    truth = load_json(os.path.join(d, "truth.json"))
    views = {}
    for name, c in truth["cameras"].items():
        Ki = c["intrinsics"]
        K = mods["solver"].Intrinsics(width=Ki["width"], height=Ki["height"], fx=Ki["fx"], fy=Ki["fy"],
                                      cx=Ki["cx"], cy=Ki["cy"])
        cam = _camera_from_pose(mods, scene, "true " + name, c["rotation"], c["translation"], K)
        img = bpy.data.images.load(os.path.join(d, c["photo"]))
        views[name] = mods["projection"].PhotoView(name=name, image=img, camera=cam)
    return d, scene, bpy.data.objects[truth["object"]], views, truth


def _texture(path, size):
    img = bpy.data.images.load(path)
    img.scale(size, size)
    px = np.empty(size * size * 4, np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    return px.reshape(size, size, 4)[..., :3]


def test_sample_bake_matches_true_texture_and_respects_occlusion(mods, sample_scene, tmp_path):
    d, scene, obj, views, truth = sample_scene
    bake = mods["bake"]
    N = 256
    mats_before = [s.material.name for s in obj.material_slots]
    engine_before = scene.render.engine
    out, mask = str(tmp_path / "tex.png"), str(tmp_path / "mask.png")
    res = bake.bake_photos(scene, obj, [views["photo"]], out, bake.BakeOptions(size=N, mask_path=mask))
    # restored, written
    assert [s.material.name for s in obj.material_slots] == mats_before
    assert scene.render.engine == engine_before
    assert not [m for m in bpy.data.materials if "temporary" in m.name]
    for p in (out, mask):
        img = bpy.data.images.load(p)
        assert tuple(img.size) == (N, N) and not img.is_float
        m = np.empty(N * N * 4, np.float32)
        img.pixels.foreach_get(m)
        m = m.reshape(N, N, 4)
        if p == mask:
            assert np.array_equal(m[..., 0] > 0.5, res.covered)
        else:  # the PNG holds the sRGB encoding of the baked linear colours
            codes = np.round(m[..., :3] * 255)
            assert np.abs(codes - bake.srgb_bytes(res.linear)).max() <= 1
            assert np.abs(codes - np.round(bake.srgb_encode(res.linear) * 255)).max() <= 1
    # accuracy against the true texture on the covered texels
    T = _texture(os.path.join(d, truth["texture"]), N)
    B = np.round(bake.srgb_encode(res.linear) * 255) / 255
    psnr = 10 * np.log10(1 / np.mean((B[res.covered] - T[res.covered]) ** 2))
    # occlusion: ray-cast truth
    P = make_sample.texel_positions(scene, obj, N)
    bvh = make_sample.scene_bvh([o for o in scene.objects if o.type == 'MESH'])
    visible, hidden = make_sample.texel_visibility(bvh, truth["cameras"]["photo"], P, res.islands)
    painted_hidden = (res.covered & hidden).sum() / hidden.sum()
    painted_visible = (res.covered & visible).sum() / visible.sum()
    print(f"\n[sample {N}] PSNR {psnr:.2f} dB, coverage {100 * res.coverage:.1f} %, hidden texels painted "
          f"{100 * painted_hidden:.3f} % of {hidden.sum()}, visible painted {100 * painted_visible:.1f} %")
    assert hidden.sum() > 0.2 * res.islands.sum()  # the sample does hide a lot from this camera
    assert painted_hidden <= 0.005
    assert painted_visible >= 0.9
    assert psnr >= 20.0
    # uncovered texels inside the islands are the fill colour
    fill = np.round(bake.srgb_encode(bake.srgb_decode(np.array([0.5, 0.5, 0.5]))) * 255) / 255
    assert np.allclose(B[res.islands & ~res.covered], fill, atol=1 / 255)


def test_bake_from_the_solved_camera_is_as_good_as_from_the_true_one(mods, sample_scene, tmp_path):
    """The shipped pairs (0.7 px noise) -> solve -> camera -> bake, against the bake from the true camera."""
    d, scene, obj, views, truth = sample_scene
    bake = mods["bake"]
    headless = mods["headless"]
    photo = headless.add_photo(scene, os.path.join(d, "photo.jpg"))
    headless.import_pairs(scene, photo, os.path.join(d, "photo_pairs.json"))
    headless.solve_photo(scene, photo)
    headless.create_or_update_camera(scene, photo)
    bpy.context.view_layer.update()
    N = 256
    r_true = bake.bake_photos(scene, obj, [views["photo"]], str(tmp_path / "t.png"), bake.BakeOptions(size=N))
    r_solved = bake.bake_photos(scene, obj, [mods["projection"].view_from_photo(photo)], str(tmp_path / "s.png"),
                                bake.BakeOptions(size=N))
    T = _texture(os.path.join(d, truth["texture"]), N)
    both = r_true.covered & r_solved.covered
    assert both.sum() > 0.95 * r_true.covered.sum()

    def psnr(res):
        B = np.round(bake.srgb_encode(res.linear) * 255) / 255
        return 10 * np.log10(1 / np.mean((B[both] - T[both]) ** 2))

    p_true, p_solved = psnr(r_true), psnr(r_solved)
    print(f"\n[solved vs true {N}] PSNR true camera {p_true:.2f} dB, solved camera {p_solved:.2f} dB")
    assert p_solved >= p_true - 1.0


def test_two_photos_cover_the_union_without_a_seam(mods, sample_scene, tmp_path):
    d, scene, obj, views, truth = sample_scene
    bake = mods["bake"]
    N = 128
    r1 = bake.bake_photos(scene, obj, [views["photo"]], str(tmp_path / "1.png"), bake.BakeOptions(size=N))
    r2 = bake.bake_photos(scene, obj, [views["photo2"]], str(tmp_path / "2.png"), bake.BakeOptions(size=N))
    r12 = bake.bake_photos(scene, obj, [views["photo"], views["photo2"]], str(tmp_path / "12.png"),
                           bake.BakeOptions(size=N))
    assert np.array_equal(r12.covered, r1.covered | r2.covered)
    assert r12.coverage > max(r1.coverage, r2.coverage) + 0.1
    T = _texture(os.path.join(d, truth["texture"]), N)

    def psnr(res, m):
        B = np.round(bake.srgb_encode(res.linear) * 255) / 255
        return 10 * np.log10(1 / np.mean((B[m] - T[m]) ** 2))

    both = r1.covered & r2.covered
    p12, p1, p2 = psnr(r12, both), psnr(r1, both), psnr(r2, both)
    print(f"\n[two photos {N}] overlap {both.sum()} texels: blended {p12:.2f} dB, photo1 {p1:.2f}, photo2 {p2:.2f}")
    # blending the overlap is no worse than the worse single photo there (no ghosting / seam)
    assert p12 >= min(p1, p2) - 0.3


def test_project_photo_material_rebuilds_and_survives_reload(mods, sample_scene, tmp_path):
    d, scene, obj, views, truth = sample_scene
    proj = mods["projection"]
    v = views["photo"]
    mats = proj.project_photos(scene, obj, [v])
    assert obj.get(proj.PROP_ORIGINALS) is not None
    mat = obj.material_slots[0].material
    assert mat is mats[0] and mat.name != "Plaster"
    groups = [n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeGroup"]
    assert len(groups) == 1
    mapping = next(n for n in groups[0].node_tree.nodes if n.bl_idname == "ShaderNodeMapping")
    loc0 = tuple(mapping.inputs["Location"].default_value)
    # the original material is still what shows where the photo does not reach
    assert any(n.bl_idname == "ShaderNodeBsdfPrincipled" for n in mat.node_tree.nodes)
    # a new solve moves the camera: re-running updates the projection instead of stacking copies
    v.camera.location.x += 0.5
    bpy.context.view_layer.update()
    proj.project_photos(scene, obj, [v])
    mat2 = obj.material_slots[0].material
    g2 = next(n for n in mat2.node_tree.nodes if n.bl_idname == "ShaderNodeGroup").node_tree
    mapping = next(n for n in g2.nodes if n.bl_idname == "ShaderNodeMapping")
    assert tuple(mapping.inputs["Location"].default_value) != pytest.approx(loc0)
    assert len([m for m in bpy.data.materials if m.get(proj.PROP_PROJECTED)]) == 1
    # save / reload keeps the projection (the depth map is packed)
    size = v.size
    path = str(tmp_path / "projected.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Building"]
    depth = next(i for i in bpy.data.images if i.name.startswith(proj.DEPTH_PREFIX))
    assert depth.packed_file is not None and tuple(depth.size) == size
    assert obj.material_slots[0].material.get(proj.PROP_PROJECTED)
    assert proj.remove_projection(obj)
    assert obj.material_slots[0].material.name == "Plaster"


def test_operators_project_and_bake_from_a_solved_photo(mods, sample_scene, tmp_path):
    d, scene, obj, views, truth = sample_scene
    headless = mods["headless"]
    assert not bpy.ops.linepose.project_photo.poll()  # no photo yet
    photo = headless.add_photo(scene, os.path.join(d, "photo.jpg"))
    headless.import_pairs(scene, photo, os.path.join(d, "photo_pairs.json"))
    headless.solve_photo(scene, photo)
    headless.create_or_update_camera(scene, photo)
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = photo.camera
    assert not bpy.ops.linepose.project_photo.poll()  # a camera is active, not a mesh
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.linepose.project_photo() == {'FINISHED'}
    assert obj.material_slots[0].material.get(mods["projection"].PROP_PROJECTED)
    assert bpy.ops.linepose.remove_projection() == {'FINISHED'}
    assert obj.material_slots[0].material.name == "Plaster"
    out = str(tmp_path / "op.png")
    assert bpy.ops.linepose.bake_texture(filepath=out, size=64, save_mask=True, apply_material=True) == {'FINISHED'}
    assert os.path.isfile(out) and os.path.isfile(str(tmp_path / "op_mask.png"))
    tex = [n for n in obj.material_slots[0].material.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage"]
    assert tex and os.path.samefile(bpy.path.abspath(tex[0].image.filepath), out)


# --- bad input ----------------------------------------------------------------------------------------------

def _snapshot(obj):
    return {"materials": sorted(m.name for m in bpy.data.materials),
            "images": sorted(i.name for i in bpy.data.images),
            "groups": sorted(g.name for g in bpy.data.node_groups),
            "slots": [s.material.name if s.material else None for s in obj.material_slots],
            "uv": [u.name for u in obj.data.uv_layers]}


def test_bad_input_reports_and_changes_nothing(mods, sample_scene, tmp_path):
    d, scene, obj, views, truth = sample_scene
    bake, proj = mods["bake"], mods["projection"]
    v = views["photo"]
    before = _snapshot(obj)
    with pytest.raises(bake.BakeError, match="does not exist"):
        bake.bake_photos(scene, obj, [v], str(tmp_path / "nope" / "t.png"), bake.BakeOptions(size=32))
    with pytest.raises(bake.BakeError, match="between 16 and 16384"):
        bake.bake_photos(scene, obj, [v], str(tmp_path / "t.png"), bake.BakeOptions(size=4))
    with pytest.raises(bake.BakeError, match="no UV map 'Missing'"):
        bake.bake_photos(scene, obj, [v], str(tmp_path / "t.png"), bake.BakeOptions(size=32, uv_map="Missing"))
    with pytest.raises(bake.BakeError, match="mesh"):
        bake.bake_photos(scene, v.camera, [v], str(tmp_path / "t.png"), bake.BakeOptions(size=32))
    no_cam = proj.PhotoView(name="lonely", image=v.image, camera=None)
    with pytest.raises(proj.ProjectionError, match="no camera"):
        bake.bake_photos(scene, obj, [no_cam], str(tmp_path / "t.png"), bake.BakeOptions(size=32))
    with pytest.raises(proj.ProjectionError, match="no camera"):
        proj.project_photos(scene, obj, [v, no_cam])
    missing = bpy.data.images.new("gone", 4, 4)
    missing.source = 'FILE'
    missing.filepath = str(tmp_path / "gone.jpg")
    gone = proj.PhotoView(name="gone", image=missing, camera=v.camera)
    before_gone = _snapshot(obj)
    with pytest.raises(proj.ProjectionError, match="cannot be read"):
        proj.project_photos(scene, obj, [gone])
    assert _snapshot(obj) == before_gone
    bpy.data.images.remove(missing)
    assert _snapshot(obj) == before
    assert not os.path.exists(str(tmp_path / "t.png"))
    # a mesh without UV map: a clear error, unless Smart UV Project is asked for
    obj.data.uv_layers.remove(obj.data.uv_layers[0])
    before = _snapshot(obj)
    with pytest.raises(bake.BakeError, match="no UV map"):
        bake.bake_photos(scene, obj, [v], str(tmp_path / "t.png"), bake.BakeOptions(size=32))
    assert _snapshot(obj) == before
    res = bake.bake_photos(scene, obj, [v], str(tmp_path / "t.png"), bake.BakeOptions(size=32, smart_uv=True))
    assert len(obj.data.uv_layers) == 1 and res.coverage > 0.2
    # a photo without camera is refused before Smart UV Project would add a UV map
    obj.data.uv_layers.remove(obj.data.uv_layers[0])
    with pytest.raises(proj.ProjectionError, match="no camera"):
        bake.bake_photos(scene, obj, [no_cam], str(tmp_path / "t2.png"), bake.BakeOptions(size=32, smart_uv=True))
    assert len(obj.data.uv_layers) == 0
    # Edit Mode
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    with pytest.raises(bake.BakeError, match="Object Mode"):
        bake.bake_photos(scene, obj, [v], str(tmp_path / "t2.png"), bake.BakeOptions(size=32, smart_uv=True))
    assert not bpy.ops.linepose.bake_texture.poll()
    bpy.ops.object.mode_set(mode='OBJECT')
    assert len(obj.data.uv_layers) == 0 and not os.path.exists(str(tmp_path / "t2.png"))
    # the operator: disabled without a LinePose photo that has a camera
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    assert not bpy.ops.linepose.bake_texture.poll()  # no LinePose photo with a camera in the scene
