# SPDX-License-Identifier: GPL-3.0-or-later
"""THE camera test: the Blender camera built from a solve sees every paired 3D endpoint exactly where the
solver's own projection puts it.

Two measurements per case (landscape, portrait, off-centre principal point in both orientations):

1. ``bpy_extras.object_utils.world_to_camera_view`` (normalised frame coordinates, origin bottom-left),
   converted to project pixels (``x = u * W``, ``y = (1 - v) * H``), vs ``solver.geometry.project_points``
   with the solved pose: max difference < 0.01 px.
2. A real Cycles render of small emissive discs (parallel to the image plane, so the projected centre is the
   disc's centroid) at paired 3D endpoints; the intensity-weighted centroid of each blob in the rendered
   linear EXR (pixel (i, j) counted from the bottom-left has its centre at x = i + 0.5, y = H - j - 0.5) vs the
   solver projection: agreement < 0.01 px as well (1024 samples, fixed seed; the measured max is printed).
"""

import math
import os

import bpy
import lp_helpers
import numpy as np
import pytest
from mathutils import Matrix, Vector

CASES = {
    # name: (width, height, fx, cx, cy)  (cx/cy None = image centre)
    "landscape": (960, 720, 800.0, None, None),
    "portrait": (720, 960, 900.0, None, None),
    "offcentre-landscape": (800, 600, 700.0, 431.5, 276.25),
    "offcentre-portrait": (600, 800, 750.0, 262.0, 437.5),
}


@pytest.mark.parametrize("case", list(CASES))
def test_world_to_camera_view_matches_solver(linepose, scene, synthetic_photo, case):
    width, height, fx, cx, cy = CASES[case]
    sp = synthetic_photo(width, height, fx, cx=cx, cy=cy, n_lines=10, seed=list(CASES).index(case) + 1)
    photo, prob = sp.photo, sp.problem
    res = linepose.linepose_addon.headless.solve_photo(scene, photo)
    assert res.rms_px < 1e-3
    cam = linepose.linepose_addon.camera.create_or_update_camera(scene, photo)
    assert scene.camera == cam
    assert (scene.render.resolution_x, scene.render.resolution_y) == (width, height)

    X = prob.lines_3d.reshape(-1, 3)  # every paired 3D endpoint
    geometry = __import__(linepose.solver.__name__ + ".geometry", fromlist=["project_points"])
    expected = geometry.project_points(res.rotation, res.translation, res.intrinsics, X)
    got = lp_helpers.blender_pixels(scene, cam, X)
    err = float(np.max(np.abs(got - expected)))
    print(f"\n[camera] {case}: world_to_camera_view vs solver max |d| = {err:.2e} px over {len(X)} endpoints")
    assert err < 0.01, err


def test_matrix_world_is_documented_conversion(linepose):
    camera = linepose.linepose_addon.camera
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    Q, _ = np.linalg.qr(A)
    R = Q * np.sign(np.linalg.det(Q))
    t = rng.normal(size=3)
    M = np.array(camera.pose_to_blender_matrix_world(R, t))
    C = -R.T @ t
    np.testing.assert_allclose(M[:3, 3], C, atol=1e-6)
    np.testing.assert_allclose(M[:3, :3], R.T @ np.diag([1.0, -1.0, -1.0]), atol=1e-6)
    # the camera looks down its -Z: the world point C + R^T e_z (1 m in front in CV terms) is at local (0,0,-1)
    local = np.linalg.inv(M) @ np.append(C + R.T @ np.array([0.0, 0.0, 1.0]), 1.0)
    np.testing.assert_allclose(local[:3], [0.0, 0.0, -1.0], atol=1e-6)
    R2, t2 = camera.blender_matrix_world_to_pose(Matrix(M.tolist()))
    np.testing.assert_allclose(np.array(R2), R, atol=1e-6)
    np.testing.assert_allclose(np.array(t2), t, atol=1e-5)


def test_shift_signs(linepose, scene):
    """Principal point right of the centre -> frame moved left (shift_x < 0); principal point above the centre
    (smaller pixel y) -> frame moved down (shift_y < 0). Portrait photos fit the sensor vertically."""
    camera = linepose.linepose_addon.camera
    S = linepose.solver
    cam = bpy.data.objects.new("c", bpy.data.cameras.new("c"))
    scene.collection.objects.link(cam)
    camera.apply_intrinsics(cam, scene, S.Intrinsics(width=800, height=600, fx=700.0, cx=480.0, cy=240.0))
    assert math.isclose(cam.data.shift_x, (400 - 480) / 800, rel_tol=1e-6) and cam.data.shift_x < 0
    assert math.isclose(cam.data.shift_y, (240 - 300) / 800, rel_tol=1e-6) and cam.data.shift_y < 0
    assert cam.data.sensor_fit == 'HORIZONTAL'
    camera.apply_intrinsics(cam, scene, S.Intrinsics(width=600, height=800, fx=700.0))
    assert cam.data.sensor_fit == 'VERTICAL' and cam.data.shift_x == 0.0 and cam.data.shift_y == 0.0
    assert math.isclose(cam.data.lens, 700.0 * cam.data.sensor_height / 800, rel_tol=1e-6)
    with pytest.raises(ValueError, match="fx == fy"):
        camera.apply_intrinsics(cam, scene, S.Intrinsics(width=600, height=800, fx=700.0, fy=710.0))


# --- a real render ------------------------------------------------------------------------------------------

RENDER_CASES = {
    # small images keep Cycles cheap; same shapes as above (landscape, portrait, off-centre)
    "landscape": (192, 144, 170.0, None, None),
    "portrait": (144, 192, 180.0, None, None),
    "offcentre-landscape": (192, 144, 160.0, 101.5, 66.25),
    "offcentre-portrait": (144, 192, 170.0, 66.0, 104.5),
}
MARKER_RADIUS_PX = 2.5


def _emission_material():
    mat = bpy.data.materials.new("marker")
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Strength"].default_value = 1.0
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    return mat


def _disc(name, radius, mat):
    import bmesh

    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_circle(bm, cap_ends=True, segments=48, radius=radius)
    bm.to_mesh(me)
    bm.free()
    me.materials.append(mat)
    return bpy.data.objects.new(name, me)


def _pick_markers(prob, res, K, geometry, n=8, min_sep=14.0, margin=8.0):
    """Paired 3D endpoints whose projections are inside the frame and far enough from each other."""
    X = prob.lines_3d.reshape(-1, 3)
    uv = geometry.project_points(res.rotation, res.translation, res.intrinsics, X)
    z = X @ res.rotation[2] + res.translation[2]
    chosen = []
    for i in range(len(X)):
        x, y = uv[i]
        if not (margin < x < K.width - margin and margin < y < K.height - margin) or z[i] <= 0:
            continue
        if all(np.hypot(*(uv[i] - uv[j])) > min_sep for j in chosen):
            chosen.append(i)
        if len(chosen) == n:
            break
    return X[chosen], uv[chosen], z[chosen]


@pytest.mark.parametrize("case", list(RENDER_CASES))
def test_cycles_render_matches_solver(linepose, scene, synthetic_photo, case, tmp_path):
    width, height, fx, cx, cy = RENDER_CASES[case]
    from importlib import import_module

    # short segments (>= 12 px) on these small frames
    seed = 11 + list(RENDER_CASES).index(case)
    sp = synthetic_photo(width, height, fx, cx=cx, cy=cy, n_lines=24, seed=seed, min_px=12.0)
    photo, prob, K = sp.photo, sp.problem, sp.problem.K
    res = linepose.linepose_addon.headless.solve_photo(scene, photo)
    cam = linepose.linepose_addon.camera.create_or_update_camera(scene, photo)
    geometry = import_module(linepose.solver.__name__ + ".geometry")
    X, uv, z = _pick_markers(prob, res, K, geometry)
    assert len(X) >= 4, "not enough separated markers in the frame"

    mat = _emission_material()
    rot = cam.matrix_world.to_3x3()
    for i, (p, depth) in enumerate(zip(X, z, strict=True)):
        ob = _disc(f"m{i}", MARKER_RADIUS_PX * depth / res.intrinsics.fx, mat)
        ob.matrix_world = Matrix.Translation(Vector(p)) @ rot.to_4x4()
        scene.collection.objects.link(ob)
    scene.world = None  # black background: only the markers emit light

    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 1024
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    scene.cycles.seed = 1
    scene.render.threads_mode = 'FIXED'
    scene.render.threads = 2
    scene.render.film_transparent = False
    scene.view_settings.view_transform = 'Standard'
    scene.render.image_settings.file_format = 'OPEN_EXR'
    scene.render.image_settings.color_depth = '32'
    out = str(tmp_path / f"{case}.exr")
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    assert os.path.isfile(out)

    img = bpy.data.images.load(out)
    W, H = img.size
    assert (W, H) == (width, height)
    px = np.array(img.pixels[:], dtype=float).reshape(H, W, 4)[:, :, :3].mean(axis=2)
    errs = []
    win = math.ceil(MARKER_RADIUS_PX + 4)
    for x, y in uv:
        col, row_top = int(x), int(y)
        j0, j1 = max(col - win, 0), min(col + win + 1, W)
        r0, r1 = max(row_top - win, 0), min(row_top + win + 1, H)  # rows from the top
        rows_bottom = slice(H - r1, H - r0)
        patch = px[rows_bottom, j0:j1]
        jj, ii = np.meshgrid(np.arange(j0, j1), np.arange(H - r1, H - r0))
        wsum = patch.sum()
        assert wsum > 5.0, f"no marker rendered near ({x:.1f}, {y:.1f})"
        mx = float((patch * (jj + 0.5)).sum() / wsum)
        my = float((patch * (H - ii - 0.5)).sum() / wsum)
        errs.append(math.hypot(mx - x, my - y))
    err = max(errs)
    print(f"\n[render] {case}: Cycles marker centroid vs solver projection max {err:.3f} px, "
          f"mean {np.mean(errs):.3f} px over {len(errs)} markers")
    assert err < 0.01, errs
