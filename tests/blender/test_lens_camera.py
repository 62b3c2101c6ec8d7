# SPDX-License-Identifier: GPL-3.0-or-later
"""The camera of a photo taken through a distorting lens (issue 10): Look Through Camera lines up across the
frame, corners included.

A Blender camera is pinhole, so LinePose shows such a photo as a Movie Clip background undistorted by the clip's
tracking camera (``camera.set_clip_intrinsics``, Render Undistorted), which libmv reads in its own pixels (centres
at whole numbers, rows from the bottom). Measured on a photo of dots at the solver's DISTORTED projections of
known 3D points whose pinhole projections cover the whole frame out to 8 px from its corners, after a solve of
the photo's lines (samples along curved edges) with the known k1, k2:

1. ``world_to_camera_view`` of the points through the Blender camera vs the solver's pinhole projection
   (< 0.01 px, as tests/blender/test_camera.py);
2. those Blender camera pixels, distorted by the clip's tracking camera in libmv's pixels (what Render Undistorted
   inverts), vs the solver's distorted projection, i.e. where the dots are on the photo (< 0.001 px).

Blender's own undistortion of the background is measured in the real window (tests/gui/gui_lens.py): the
compositor's Movie Distortion node, the only one headless, shifts its output by a version-dependent offset
(0 to 3 px between 4.2 and 5.2), so it cannot be the ruler here.

Plus: k1..k3 copied from a Movie Clip's tracking camera (the operator), and its bad input (another lens model).
"""

from importlib import import_module

import bpy
import lp_helpers
import numpy as np
import pytest

CASES = {
    # name: (width, height, fx, cx, cy, (k1, k2, k3))
    "landscape-offcentre": (640, 480, 520.0, 331.5, 228.25, (-0.2, 0.04, 0.0)),
    "portrait": (480, 640, 600.0, None, None, (-0.12, 0.0, 0.01)),
}
DOT_SIGMA_PX = 1.0   # the dots of the photo (the GUI test looks at them)
MARGIN_PX = 8.0


def _modules(linepose):
    return (import_module(linepose.solver.__name__ + ".synthetic"),
            import_module(linepose.solver.__name__ + ".distortion"),
            import_module(linepose.solver.__name__ + ".geometry"))


def _frame_grid(K, nx=7, ny=6):
    """Pinhole pixels (N, 2) on a grid over the frame, out to MARGIN_PX from its edges (the corners too)."""
    xs = np.linspace(MARGIN_PX, K.width - MARGIN_PX, nx)
    ys = np.linspace(MARGIN_PX, K.height - MARGIN_PX, ny)
    return np.array([(x, y) for y in ys for x in xs])


def _dots_image(path, K, uv):
    """A float EXR of K's size, black with Gaussian dots centred on ``uv`` (N, 2) (LinePose pixels)."""
    W, H = K.width, K.height
    xs = np.arange(W) + 0.5
    ys = H - np.arange(H) - 0.5                   # Blender's rows count from the bottom
    a = np.zeros((H, W), dtype=float)
    for x, y in uv:
        a += np.exp(-((ys[:, None] - y) ** 2 + (xs[None, :] - x) ** 2) / (2 * DOT_SIGMA_PX ** 2))
    img = bpy.data.images.new("dots", W, H, float_buffer=True)
    px = np.ones((H, W, 4), dtype=np.float32)
    px[..., :3] = a[..., None]
    img.pixels.foreach_set(px.ravel())
    img.filepath_raw = path
    img.file_format = 'OPEN_EXR'
    img.save()
    bpy.data.images.remove(img)


def _distorted_photo(linepose, scene, tmp_path, case):
    """A photo of dots through the case's lens, with the lens typed in and its lines paired with samples;
    (photo, problem, 3D dots (N, 3))."""
    width, height, fx, cx, cy, k = CASES[case]
    synthetic, distortion, _geometry = _modules(linepose)
    K = linepose.solver.Intrinsics(width=width, height=height, fx=fx, cx=cx, cy=cy).with_distortion(k)
    prob = synthetic.random_problem(np.random.default_rng(list(CASES).index(case) + 5), 16, sigma=0.0, K=K,
                                    samples=(8, 12), kind="parallel3")
    # 3D dots whose pinhole projections are the frame grid, 6-20 m in front of the true camera
    uv_pin = _frame_grid(K)
    depth = np.linspace(6.0, 20.0, len(uv_pin))
    xc = np.column_stack([(uv_pin[:, 0] - K.cx) / K.fx, (uv_pin[:, 1] - K.cy) / K.fy, np.ones(len(uv_pin))])
    X = (xc * depth[:, None] - prob.t) @ prob.R
    path = str(tmp_path / f"{case}.exr")
    _dots_image(path, K, distortion.distort(K, uv_pin))

    photo = linepose.linepose_addon.headless.add_photo(scene, path)
    photo.focal_unit, photo.focal_px = 'PX', fx
    photo.use_custom_principal_point = cx is not None
    photo.cx, photo.cy = K.cx, K.cy
    photo.k1, photo.k2, photo.k3 = k
    lp_helpers.add_paired_lines(photo, prob.lines_2d, prob.lines_3d)
    for line, s in zip(photo.lines_2d, prob.samples_2d, strict=True):
        linepose.linepose_addon.headless.set_line_samples(line, s)
    return photo, prob, X


def _libmv_distort(tc, height, uv):
    """Pinhole LinePose pixels (N, 2) -> distorted ones through the clip's tracking camera as libmv reads it:
    its pixels have their centres at whole numbers and rows counted from the bottom."""
    ppx, ppy = tc.principal_point_pixels
    f = tc.focal_length_pixels
    x, y = uv[:, 0] - 0.5, height - uv[:, 1] - 0.5
    xn, yn = (x - ppx) / f, (y - ppy) / f
    r2 = xn * xn + yn * yn
    s = 1.0 + tc.k1 * r2 + tc.k2 * r2 ** 2 + tc.k3 * r2 ** 3
    xd, yd = ppx + f * xn * s, ppy + f * yn * s
    return np.column_stack([xd + 0.5, height - yd - 0.5])


@pytest.mark.parametrize("case", list(CASES))
def test_camera_and_undistorted_background(linepose, scene, tmp_path, case):
    """The camera sees the 3D points where the solver's pinhole projection puts them, and the background clip's
    tracking camera, read in libmv's pixels, distorts them to where the solver's lens puts them on the photo."""
    _synthetic, distortion, geometry = _modules(linepose)
    photo, prob, X = _distorted_photo(linepose, scene, tmp_path, case)
    res = linepose.linepose_addon.headless.solve_photo(scene, photo)
    assert res.rms_px < 1e-3
    np.testing.assert_allclose(res.intrinsics.distortion, prob.K.distortion, atol=1e-12)
    cam = linepose.linepose_addon.camera.create_or_update_camera(scene, photo)

    bgs = list(cam.data.background_images)
    assert [b.source for b in bgs] == ['MOVIE_CLIP'], "the distorted photo is shown as one Movie Clip"
    bg = bgs[0]
    assert bg.clip_user.use_render_undistorted and cam.data.show_background_images and bg.show_background_image
    assert bpy.path.abspath(bg.clip.filepath) == bpy.path.abspath(photo.image.filepath)
    tc = bg.clip.tracking.camera
    assert tc.distortion_model == 'POLYNOMIAL' and tuple(bg.clip.size) == (prob.K.width, prob.K.height)

    got_cam = lp_helpers.blender_pixels(scene, cam, X)
    pinhole = geometry.project_points_pinhole(res.rotation, res.translation, res.intrinsics, X)
    err_cam = float(np.max(np.abs(got_cam - pinhole)))
    on_photo = distortion.distort(res.intrinsics, pinhole)
    err_clip = float(np.max(np.hypot(*(_libmv_distort(tc, prob.K.height, got_cam) - on_photo).T)))
    print(f"\n[lens camera] {case}: world_to_camera_view vs solver pinhole max {err_cam:.2e} px; the clip's lens "
          f"(libmv pixels) vs solver distortion max {err_clip:.2e} px over {len(X)} points, corners included")
    assert err_cam < 0.01, err_cam
    assert err_clip < 1e-3, err_clip


def test_pinhole_photo_keeps_its_image_background(linepose, scene, tmp_path):
    """Once the lens is pinhole again, the Movie Clip background goes and the image comes back."""
    photo, _prob, _X = _distorted_photo(linepose, scene, tmp_path, "portrait")
    linepose.linepose_addon.headless.solve_photo(scene, photo)
    cam = linepose.linepose_addon.camera.create_or_update_camera(scene, photo)
    assert [b.source for b in cam.data.background_images] == ['MOVIE_CLIP']
    photo.k1 = photo.k2 = photo.k3 = 0.0
    for line in photo.lines_2d:
        line.samples.clear()
    linepose.linepose_addon.headless.solve_photo(scene, photo)
    cam = linepose.linepose_addon.camera.create_or_update_camera(scene, photo)
    assert [b.source for b in cam.data.background_images] == ['IMAGE']
    assert cam.data.background_images[0].image == photo.image


def _clip_with_lens(tmp_path, size=(320, 240), model='POLYNOMIAL'):
    path = str(tmp_path / "clip.png")
    img = bpy.data.images.new("clipimg", *size)
    img.filepath_raw = path
    img.file_format = 'PNG'
    img.save()
    clip = bpy.data.movieclips.load(path)
    tc = clip.tracking.camera
    tc.units = 'PIXELS'
    tc.focal_length_pixels = 300.0
    tc.principal_point_pixels = (150.0, 130.0)
    tc.distortion_model = model
    if model == 'POLYNOMIAL':
        tc.k1, tc.k2, tc.k3 = -0.11, 0.02, -0.003
    return clip, img


def test_lens_from_movie_clip(linepose, scene, tmp_path):
    """The operator copies the tracking camera's k1..k3 (and nothing else); another lens model is a report
    and changes nothing."""
    clip, img = _clip_with_lens(tmp_path)
    photo = linepose.linepose_addon.headless.add_photo(scene, image=img)
    photo.focal_unit, photo.focal_px = 'PX', 280.0
    assert bpy.ops.linepose.lens_from_clip(clip=clip.name) == {'FINISHED'}
    assert (photo.k1, photo.k2, photo.k3) == pytest.approx((-0.11, 0.02, -0.003), abs=1e-7)
    assert photo.focal_px == 280.0 and not photo.use_custom_principal_point

    before = lp_helpers.state(scene)
    k_before = (photo.k1, photo.k2, photo.k3)
    clip.tracking.camera.distortion_model = 'DIVISION'
    with pytest.raises(RuntimeError, match="Polynomial"):
        bpy.ops.linepose.lens_from_clip(clip=clip.name)
    assert lp_helpers.state(scene) == before and (photo.k1, photo.k2, photo.k3) == k_before
    with pytest.raises(RuntimeError, match="No Movie Clip"):
        bpy.ops.linepose.lens_from_clip(clip="nope")
    assert lp_helpers.state(scene) == before and (photo.k1, photo.k2, photo.k3) == k_before


def test_lens_from_movie_clip_with_intrinsics(linepose, scene, tmp_path):
    """With "Intrinsics too" the focal length and principal point come along (the clip's y-up, whole-number
    pixel centres converted); a clip of another size than the photo is refused."""
    clip, img = _clip_with_lens(tmp_path)
    photo = linepose.linepose_addon.headless.add_photo(scene, image=img)
    assert bpy.ops.linepose.lens_from_clip(clip=clip.name, intrinsics=True) == {'FINISHED'}
    assert photo.focal_unit == 'PX' and photo.focal_px == pytest.approx(300.0)
    assert photo.use_custom_principal_point
    assert (photo.cx, photo.cy) == pytest.approx((150.5, 240 - 130.0 - 0.5))

    other, _img2 = _clip_with_lens(tmp_path / "..", size=(200, 100))
    before = lp_helpers.state(scene)
    with pytest.raises(RuntimeError, match="200 x 100"):
        bpy.ops.linepose.lens_from_clip(clip=other.name)
    assert lp_helpers.state(scene) == before
