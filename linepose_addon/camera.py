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
"""

import bpy
from mathutils import Matrix, Vector

from ..solver import Intrinsics
from .properties import PhotoError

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
    """Show ``image`` as the (only LinePose) background image of the camera, stretched to the frame."""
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
    bg.frame_method = 'STRETCH'
    bg.alpha = 0.5
    bg.display_depth = 'FRONT'
    bg.show_background_image = True
    cam.show_background_images = True


def solved_intrinsics(photo) -> Intrinsics:
    """Intrinsics of the photo's last solve (PhotoError if it has not been solved)."""
    if not photo.solved:
        raise PhotoError(f"Photo '{photo.name}' has not been solved yet")
    from .properties import image_size

    w, h = image_size(photo)
    return Intrinsics(width=w, height=h, fx=photo.solved_fx, fy=photo.solved_fy,
                      cx=photo.solved_cx, cy=photo.solved_cy)


def create_or_update_camera(scene, photo, make_active: bool = True):
    """Create the photo's camera (or update the existing one) from its last solve; returns the camera object.

    Sets pose, intrinsics and render resolution, and the photo as background image; with ``make_active`` the
    camera becomes ``scene.camera``. PhotoError if the photo is not solved or has no readable image.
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
    set_background_image(cam_obj, photo.image)
    if make_active:
        scene.camera = cam_obj
    return cam_obj
