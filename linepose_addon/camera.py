# SPDX-License-Identifier: GPL-3.0-or-later
"""From a solved pose + intrinsics to a Blender camera that sees exactly what the photo shows.

Conventions
-----------
Solver (computer vision): world->camera ``x_c = R X + t``; camera axes x right, y down, z forward (the
viewing direction); camera centre ``C = -R^T t``. Pixels: origin at the image's top-left corner, x right,
y down; ``u = fx * x_c/z_c + cx``, ``v = fy * y_c/z_c + cy``.

Blender: a camera object looks down its local -Z axis with local +Y up and +X right. Its ``matrix_world``
maps camera-local coordinates to world coordinates.

So the CV camera axes expressed in Blender camera-local axes are ``x_cv = x_bl, y_cv = -y_bl, z_cv = -z_bl``,
i.e. ``x_cv = D x_bl`` with ``D = diag(1, -1, -1)``, and world = ``R^T (x_cv - t) = R^T D x_bl + C``::

    matrix_world = | R^T D   C |
                   |   0     1 |

:func:`pose_to_blender_matrix_world` is the one place in LinePose where this conversion happens.

Intrinsics -> Blender camera (:func:`apply_intrinsics`), with ``S = max(width, height)``:

- render resolution = photo size at 100 %, square pixels;
- sensor fit = HORIZONTAL for landscape/square photos, VERTICAL for portrait ones, so the sensor size always
  spans the larger side (what ``AUTO`` does), ``lens = fx * sensor / S``;
- ``shift_x = (width/2 - cx) / S`` (a positive shift moves the frame right, so the principal point lies left of
  the image centre) and ``shift_y = (cy - height/2) / S`` (a positive shift moves the frame up; pixel y grows
  downward, so the principal point lies below the centre). Blender measures shifts in units of the fitted
  sensor side, which is the larger side here.

Lens distortion: a Blender camera is pinhole, so it sees the UNDISTORTED photo. When the photo's lens distorts,
the camera's background is the photo as a Movie Clip whose tracking camera carries the intrinsics and k1..k3
(:func:`set_clip_intrinsics`), shown with Render Undistorted: Blender undistorts it on the fly and the model lines
up with it across the frame. Blender undistorts clips in libmv's pixel coordinates (pixel centres at whole numbers,
rows counted from the bottom), so the principal point in the clip's pixels is ``(cx - 0.5, height - cy - 0.5)``
(tests/blender/test_lens_camera.py checks these parameters, read as libmv reads them, against the solver's lens;
tests/gui/gui_lens.py has Blender undistort a photo of dots through them and finds each dot within 0.02 px of
where the camera sees its 3D point, corners included).
"""

import os

import bpy
from mathutils import Matrix, Vector

from ..solver import Intrinsics
from .properties import LinePoseError, PhotoError, checked_intrinsics, image_size

_FLIP_YZ = Matrix(((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0)))


def pose_to_blender_matrix_world(R, t) -> Matrix:
    """Blender camera ``matrix_world`` (4x4) for the CV pose world->camera ``x_c = R X + t``.

    R: (3, 3) rotation (any nested sequence or array), t: (3,) translation. See the module docstring.
    """
    Rt = Matrix([[float(R[i][j]) for j in range(3)] for i in range(3)]).transposed()
    C = -(Rt @ Vector([float(t[i]) for i in range(3)]))
    M = (Rt @ _FLIP_YZ).to_4x4()
    M.translation = C
    return M


def blender_matrix_world_to_pose(M):
    """Inverse of :func:`pose_to_blender_matrix_world`: (R as 3 row tuples, t as a tuple) from a camera's
    ``matrix_world`` (scale is ignored)."""
    rot = M.to_3x3().normalized() @ _FLIP_YZ  # = R^T
    R = rot.transposed()
    C = M.to_translation()
    t = -(R @ C)
    return tuple(tuple(R[i]) for i in range(3)), tuple(t)


def apply_intrinsics(cam_obj, scene, K: Intrinsics) -> None:
    """Set the camera's lens, sensor and shift, and the scene's render resolution, from ``K`` (see module doc).

    Blender cameras have one focal length, so ``K.fx`` must equal ``K.fy`` (ValueError otherwise).
    """
    cam = cam_obj.data
    w, h = int(K.width), int(K.height)
    if w <= 0 or h <= 0:
        raise ValueError(f"image size must be positive, got {w}x{h}")
    fx, fy = float(K.fx), float(K.fy)
    if abs(fx - fy) > 1e-9 * max(abs(fx), 1.0):
        raise ValueError(f"Blender cameras need fx == fy, got fx={fx:g} fy={fy:g}")
    S = float(max(w, h))

    render = scene.render
    render.resolution_x = w
    render.resolution_y = h
    render.resolution_percentage = 100
    render.pixel_aspect_x = 1.0
    render.pixel_aspect_y = 1.0

    cam.type = 'PERSP'
    sensor = cam.sensor_width if cam.sensor_width > 0 else 36.0
    cam.sensor_fit = 'HORIZONTAL' if w >= h else 'VERTICAL'
    cam.sensor_width = sensor
    cam.sensor_height = sensor
    cam.lens_unit = 'MILLIMETERS'
    cam.lens = fx * sensor / S
    cam.shift_x = (w / 2.0 - float(K.cx)) / S
    cam.shift_y = (float(K.cy) - h / 2.0) / S


def set_background_image(cam_obj, image) -> None:
    """Show ``image`` as the (only LinePose) background image of the camera, stretched to the frame (the photo
    as it is: for a pinhole lens)."""
    cam = cam_obj.data
    bg = None
    for item in cam.background_images:
        if item.source == 'IMAGE' and (item.image is image or item.image is None):
            bg = item
            break
    if bg is None:
        bg = cam.background_images.new()
    bg.source = 'IMAGE'
    bg.image = image
    _show(cam, bg)


def _show(cam, bg) -> None:
    bg.frame_method = 'STRETCH'
    bg.alpha = 0.5
    bg.display_depth = 'FRONT'
    bg.show_background_image = True
    cam.show_background_images = True


def image_file(image) -> str | None:
    """The absolute path of the image's file on disk, or None (generated, or missing)."""
    if image is None or image.source != 'FILE' or not image.filepath:
        return None
    path = os.path.normpath(bpy.path.abspath(image.filepath, library=image.library))
    return path if os.path.isfile(path) else None


def photo_clip(image):
    """The Movie Clip of the photo's image file (the existing one for that file, else a new one), or None when
    the image has no file on disk (a Movie Clip needs one)."""
    path = image_file(image)
    if path is None:
        return None
    for clip in bpy.data.movieclips:
        if clip.filepath and os.path.normpath(bpy.path.abspath(clip.filepath, library=clip.library)) == path:
            return clip
    return bpy.data.movieclips.load(path)


def set_clip_intrinsics(clip, K: Intrinsics) -> None:
    """The clip's tracking camera = K: focal length in pixels, principal point in the clip's pixels (libmv's:
    pixel centres at whole numbers, rows from the bottom: ``(cx - 0.5, height - cy - 0.5)``), POLYNOMIAL k1..k3."""
    tc = clip.tracking.camera
    tc.units = 'PIXELS'
    tc.pixel_aspect = 1.0
    if tc.sensor_width <= 0:
        tc.sensor_width = 36.0
    tc.focal_length_pixels = float(K.fx)
    tc.principal_point_pixels = (float(K.cx) - 0.5, K.height - float(K.cy) - 0.5)
    tc.distortion_model = 'POLYNOMIAL'
    tc.k1, tc.k2, tc.k3 = (float(v) for v in K.distortion)


def clip_intrinsics(clip) -> tuple[float, float, float, float, tuple[float, float, float]]:
    """(fx, cx, cy, distortion) in LinePose pixels from a Movie Clip's tracking camera (the inverse of
    :func:`set_clip_intrinsics`); LinePoseError if its model is not POLYNOMIAL or it has no focal length."""
    tc = clip.tracking.camera
    w, h = int(clip.size[0]), int(clip.size[1])
    if w <= 0 or h <= 0:
        raise LinePoseError(f"Movie Clip '{clip.name}' cannot be read (missing on disk?)")
    if tc.distortion_model != 'POLYNOMIAL':
        raise LinePoseError(f"Movie Clip '{clip.name}' uses the {tc.distortion_model.title()} lens model; "
                            "LinePose reads the Polynomial one (k1, k2, k3)")
    f = float(tc.focal_length_pixels)
    if not f > 0:
        raise LinePoseError(f"Movie Clip '{clip.name}' has no focal length in its tracking camera")
    px, py = tc.principal_point_pixels
    return f, float(px) + 0.5, h - float(py) - 0.5, (float(tc.k1), float(tc.k2), float(tc.k3))


def set_clip_background(cam_obj, clip) -> None:
    """Show the Movie Clip as the camera's background, undistorted by its tracking camera (Render Undistorted);
    LinePose's image background of the same photo is removed."""
    cam = cam_obj.data
    bg = next((b for b in cam.background_images if b.source == 'MOVIE_CLIP' and b.clip is clip), None)
    for item in list(cam.background_images):
        if item.source == 'IMAGE' and item.image is not None and image_file(item.image) == _clip_path(clip):
            cam.background_images.remove(item)
    if bg is None:
        bg = cam.background_images.new()
        bg.source = 'MOVIE_CLIP'
        bg.clip = clip
    bg.use_camera_clip = False
    bg.clip_user.use_render_undistorted = True
    _show(cam, bg)


def _clip_path(clip) -> str:
    return os.path.normpath(bpy.path.abspath(clip.filepath, library=clip.library))


def _drop_clip_background(cam_obj, image) -> None:
    """Remove the Movie Clip background of the photo's file (the lens is pinhole again)."""
    path = image_file(image)
    cam = cam_obj.data
    for item in list(cam.background_images):
        if item.source == 'MOVIE_CLIP' and item.clip is not None and path is not None and _clip_path(item.clip) == path:
            cam.background_images.remove(item)


def set_photo_background(cam_obj, photo, K: Intrinsics) -> bool:
    """The photo as the camera's background: a Movie Clip shown undistorted by K's lens when K distorts, else the
    image. Returns False when the lens distorts but the image has no file for a Movie Clip (the image is shown
    as it is then, distorted)."""
    if K.has_distortion:
        clip = photo_clip(photo.image)
        if clip is not None:
            set_clip_intrinsics(clip, K)
            set_clip_background(cam_obj, clip)
            return True
    else:
        _drop_clip_background(cam_obj, photo.image)
    set_background_image(cam_obj, photo.image)
    return not K.has_distortion


def solved_intrinsics(photo) -> Intrinsics:
    """Intrinsics of the photo's last solve, its lens distortion included (PhotoError if it has not been solved)."""
    if not photo.solved:
        raise PhotoError(f"Photo '{photo.name}' has not been solved yet")
    w, h = image_size(photo)
    return checked_intrinsics(photo, w, h, photo.solved_fx, photo.solved_fy or photo.solved_fx, photo.solved_cx,
                              photo.solved_cy, (photo.solved_k1, photo.solved_k2, photo.solved_k3))


def create_or_update_camera(scene, photo, make_active: bool = True):
    """Create the photo's camera (or update the existing one) from its last solve; returns the camera object.

    Sets pose, intrinsics (pinhole: lens, sensor, shift) and render resolution, and the photo as background (a
    Movie Clip with Render Undistorted when the lens distorts, :func:`set_photo_background`); with
    ``make_active`` the camera becomes ``scene.camera``. PhotoError if the photo is not solved or has no readable
    image.
    """
    K = solved_intrinsics(photo)
    R = [photo.rotation[3 * i:3 * i + 3] for i in range(3)]
    M = pose_to_blender_matrix_world(R, photo.translation)

    cam_obj = photo.camera
    if cam_obj is None or cam_obj.type != 'CAMERA':
        name = f"LinePose {photo.name}"
        cam_obj = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        photo.camera = cam_obj
    if scene.objects.get(cam_obj.name) is None:
        scene.collection.objects.link(cam_obj)

    apply_intrinsics(cam_obj, scene, K)
    cam_obj.data.clip_end = max(cam_obj.data.clip_end, 1000.0)
    cam_obj.parent = None
    cam_obj.matrix_world = M
    set_photo_background(cam_obj, photo, K)
    if make_active:
        scene.camera = cam_obj
    return cam_obj
