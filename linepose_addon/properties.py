# SPDX-License-Identifier: GPL-3.0-or-later
"""LinePose data model: everything is stored under one ``Scene.linepose`` pointer and saved in the .blend.

Conventions (see DEVELOPERS.md):

- 2D line endpoints are photo pixels: origin at the top-left corner, x right, y down, the centre of the
  top-left pixel is (0.5, 0.5).
- 3D line endpoints are Blender world coordinates in metres (object transforms already applied).
- Point pairs (``LinePosePhoto.points``): ``p2d`` in photo pixels like the 2D lines, ``p3d`` in world metres.
- ``rotation`` / ``translation`` are the computer-vision pose world->camera ``x_c = R X + t`` (camera x right,
  y down, z forward); ``rotation`` is stored row-major. The Blender camera is derived from them in
  :func:`linepose_addon.camera.pose_to_blender_matrix_world`.
- Focal length in millimetres refers to ``sensor_width_mm`` spanning the LARGER image side (Blender's
  ``sensor_fit='AUTO'`` rule): ``f_px = focal_mm * max(width, height) / sensor_width_mm``.
"""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..solver import Intrinsics, InvalidInputError
from .prop_callbacks import active_photo_changed, is_camera_object


class LinePoseSample(bpy.types.PropertyGroup):
    """A point of the photo edge under a 2D line (photo pixels, distorted: as the photo shows it)."""

    co: FloatVectorProperty(name="Point", size=2, description="Photo pixels (top-left origin, y down)")


class LinePoseLine2D(bpy.types.PropertyGroup):
    uid: IntProperty(name="UID", description="Identifier of the line, unique within its photo", default=0)
    p1: FloatVectorProperty(name="Start", size=2, description="Start point in photo pixels (top-left origin, y down)")
    p2: FloatVectorProperty(name="End", size=2, description="End point in photo pixels (top-left origin, y down)")
    select: BoolProperty(name="Select", default=False)
    # the edge points the snapper found along the line, ordered from p1 to p2 (the first is p1, the last p2);
    # empty for a line drawn without snapping. They count only while their ends still equal p1 and p2 (moving
    # an end by hand makes them stale): see core.pairs.line_samples.
    samples: CollectionProperty(type=LinePoseSample, name="Samples",
                                description="Points of the photo edge along the line, p1 first, p2 last")


class LinePoseLine3D(bpy.types.PropertyGroup):
    uid: IntProperty(name="UID", description="Identifier of the line, unique within its photo", default=0)
    p1: FloatVectorProperty(name="Start", size=3, subtype='XYZ', unit='LENGTH',
                            description="Start point in world coordinates")
    p2: FloatVectorProperty(name="End", size=3, subtype='XYZ', unit='LENGTH',
                            description="End point in world coordinates")
    source: StringProperty(name="Source", description="Name of the object the line was taken from")


class LinePosePair(bpy.types.PropertyGroup):
    line_2d_uid: IntProperty(name="2D Line", description="UID of the photo line")
    line_3d_uid: IntProperty(name="3D Line", description="UID of the world line")
    enabled: BoolProperty(name="Enabled", default=True, description="Use this pair when solving")
    residual_px: FloatProperty(name="Residual", subtype='PIXEL', default=0.0,
                               description="Distance of the reprojected 3D line to the photo line after the last solve")
    inlier: BoolProperty(name="Inlier", default=False, description="The last solve kept this pair")


class LinePosePointPair(bpy.types.PropertyGroup):
    """A photo pixel and the world point it shows (e.g. a mesh vertex clicked on the photo)."""

    uid: IntProperty(name="UID", description="Identifier of the point pair, unique within its photo", default=0)
    p2d: FloatVectorProperty(name="Photo Point", size=2,
                             description="Position on the photo in pixels (top-left origin, y down)")
    p3d: FloatVectorProperty(name="World Point", size=3, subtype='XYZ', unit='LENGTH',
                             description="The point in world coordinates")
    source: StringProperty(name="Source", description="Where the world point came from (object name, import)")
    enabled: BoolProperty(name="Enabled", default=True, description="Use this point pair when solving")
    residual_px: FloatProperty(name="Residual", subtype='PIXEL', default=0.0,
                               description="Distance of the reprojected world point to the photo point after the "
                                           "last solve")
    inlier: BoolProperty(name="Inlier", default=False, description="The last solve kept this point pair")
    select: BoolProperty(name="Select", default=False)
    # p2d / p3d are single precision; ``exact`` keeps the double values they were set from ("u v x y z", repr)
    # so imported / typed coordinates survive a save and an export bit for bit. It is used only while p2d / p3d
    # still round to those values (any edit of p2d / p3d makes it stale): see headless.point_values.
    exact: StringProperty(name="Exact Values", options={'HIDDEN'})


class LinePoseDetection(bpy.types.PropertyGroup):
    """A straight edge segment found on the photo (``headless.detect_lines``), strongest first."""

    p1: FloatVectorProperty(name="Start", size=2, description="Start point in photo pixels (top-left origin, y down)")
    p2: FloatVectorProperty(name="End", size=2, description="End point in photo pixels (top-left origin, y down)")
    strength: FloatProperty(name="Strength", description="Contrast times length of the edge")
    contrast: FloatProperty(name="Contrast", description="Mean intensity step across the edge (0..1, linear)")
    # on a photo with lens distortion: points along the (curved) edge, p1 first, p2 last, that a 2D line made
    # from it takes as its samples; empty on a pinhole photo (the edge is the straight p1-p2)
    samples: CollectionProperty(type=LinePoseSample, name="Samples",
                                description="Points of the photo edge along the detection, p1 first, p2 last")


class LinePoseSuggestion(bpy.types.PropertyGroup):
    """A suggested pair: a detected segment and the model edge it shows (``headless.suggest_pairs``)."""

    p1: FloatVectorProperty(name="Start", size=2, description="Start of the detected segment, photo pixels")
    p2: FloatVectorProperty(name="End", size=2, description="End of the detected segment, photo pixels")
    w1: FloatVectorProperty(name="World Start", size=3, subtype='XYZ', unit='LENGTH',
                            description="Point of the model edge under the segment's start (world)")
    w2: FloatVectorProperty(name="World End", size=3, subtype='XYZ', unit='LENGTH',
                            description="Point of the model edge under the segment's end (world)")
    source: StringProperty(name="Source", description="Object the model edge belongs to")
    score: FloatProperty(name="Score", description="Match score (overlap x contrast, weighted by distance)")
    distance_px: FloatProperty(name="Distance", subtype='PIXEL',
                               description="Distance of the segment from the projected model edge")
    detection: IntProperty(name="Detection", default=-1, description="Index of the detection it was made from")


class LinePoseRejected(bpy.types.PropertyGroup):
    """A suggestion the user rejected: not suggested again (same segment on the same model edge)."""

    p1: FloatVectorProperty(name="Start", size=2)
    p2: FloatVectorProperty(name="End", size=2)
    w1: FloatVectorProperty(name="World Start", size=3)
    w2: FloatVectorProperty(name="World End", size=3)


class LinePoseDetectSettings(bpy.types.PropertyGroup):
    """Options of Detect Lines and Suggest Pairs (Scene.linepose.detect)."""

    min_contrast: FloatProperty(name="Min Contrast", default=0.02, min=0.001, max=1.0,
                                description="Smallest intensity step that is an edge (0..1, linear)")
    min_length_px: FloatProperty(name="Min Length", default=12.0, min=3.0, subtype='PIXEL',
                                 description="Shortest segment kept")
    edge_angle: FloatProperty(name="Edge Angle", default=0.5235988, min=0.0, max=3.14159, subtype='ANGLE',
                              description="Model edges whose faces meet at more than this are candidates")
    use_sharp: BoolProperty(name="Sharp", default=True, description="Edges marked Sharp are candidates")
    use_seam: BoolProperty(name="Seam", default=True, description="Edges marked Seam are candidates")
    use_materials: BoolProperty(name="Material Borders", default=True,
                                description="Edges between faces of different materials are candidates")
    all_edges: BoolProperty(name="All Edges", default=False,
                            description="Every edge of the objects is a candidate, not only the ones a photo shows")
    use_selected: BoolProperty(name="Selected Objects", default=False,
                               description="Suggest from the selected mesh objects instead of the paired ones")


class LinePosePhoto(bpy.types.PropertyGroup):
    # ``name`` is PropertyGroup's own StringProperty.
    image: PointerProperty(name="Image", type=bpy.types.Image, description="The photograph")

    # Intrinsics.
    focal_unit: EnumProperty(
        name="Focal Unit",
        items=(
            ('MM', "Millimetres", "Focal length in mm with the sensor width (of the larger image side) in mm"),
            ('PX', "Pixels", "Focal length in pixels"),
        ),
        default='MM',
    )
    focal_mm: FloatProperty(name="Focal Length", default=50.0, min=0.01, soft_max=5000.0, subtype='DISTANCE_CAMERA',
                            description="Focal length in millimetres")
    sensor_width_mm: FloatProperty(name="Sensor Width", default=36.0, min=0.01, soft_max=200.0,
                                   subtype='DISTANCE_CAMERA',
                                   description="Sensor size along the larger image side, in millimetres")
    focal_px: FloatProperty(name="Focal Length (px)", default=1000.0, min=0.01, subtype='PIXEL',
                            description="Focal length in pixels")
    use_custom_principal_point: BoolProperty(name="Custom Principal Point", default=False,
                                             description="Use cx, cy instead of the image centre")
    cx: FloatProperty(name="cx", subtype='PIXEL', description="Principal point x in pixels (from the left)")
    cy: FloatProperty(name="cy", subtype='PIXEL', description="Principal point y in pixels (from the top)")
    estimate_focal: BoolProperty(name="Estimate Focal Length", default=False,
                                 description="Let the solver estimate the focal length too")
    exif_focal_mm: FloatProperty(name="EXIF Focal Length", default=0.0, subtype='DISTANCE_CAMERA',
                                 description="Focal length read from the JPEG's EXIF (0 = none)")
    exif_focal_35mm: FloatProperty(name="EXIF 35 mm Equivalent", default=0.0, subtype='DISTANCE_CAMERA',
                                   description="35 mm equivalent focal length read from the EXIF (0 = none)")
    # The lens' radial distortion (Blender's POLYNOMIAL model, the camera tracker's): pinhole pixel -> photo pixel
    # p_d = c + f x_n (1 + k1 r^2 + k2 r^4 + k3 r^6), x_n = (p_u - c) / f (see solver/distortion.py).
    k1: FloatProperty(name="k1", default=0.0, soft_min=-1.0, soft_max=1.0, precision=5, step=0.1,
                      description="Radial distortion k1 (negative: barrel, positive: pincushion)")
    k2: FloatProperty(name="k2", default=0.0, soft_min=-1.0, soft_max=1.0, precision=5, step=0.1,
                      description="Radial distortion k2 (the r^4 term)")
    k3: FloatProperty(name="k3", default=0.0, soft_min=-1.0, soft_max=1.0, precision=5, step=0.1,
                      description="Radial distortion k3 (the r^6 term)")
    estimate_distortion: EnumProperty(
        name="Estimate Distortion",
        items=(
            ('NONE', "None", "Use k1, k2, k3 as they are"),
            ('K1', "k1", "Estimate k1 with the pose, from the curvature of the snapped lines (k2, k3 kept)"),
            ('K1K2', "k1 + k2", "Estimate k1 and k2 with the pose (k3 kept); needs long curved lines"),
        ),
        default='NONE',
        description="Let the solver estimate the lens distortion from the lines' curvature",
    )

    # Lines and pairs.
    lines_2d: CollectionProperty(type=LinePoseLine2D)
    active_line_2d_index: IntProperty(name="Active 2D Line", default=0)
    lines_3d: CollectionProperty(type=LinePoseLine3D)
    active_line_3d_index: IntProperty(name="Active 3D Line", default=0)
    pairs: CollectionProperty(type=LinePosePair)
    active_pair_index: IntProperty(name="Active Pair", default=0)
    points: CollectionProperty(type=LinePosePointPair)
    active_point_index: IntProperty(name="Active Point Pair", default=0)

    detections: CollectionProperty(type=LinePoseDetection)
    detect_seconds: FloatProperty(name="Detection Time", description="How long the last detection took (s)")
    suggestions: CollectionProperty(type=LinePoseSuggestion)
    active_suggestion_index: IntProperty(name="Active Suggestion", default=0)
    rejected: CollectionProperty(type=LinePoseRejected)

    camera: PointerProperty(name="Camera", type=bpy.types.Object, poll=is_camera_object,
                            description="The Blender camera of this photo")

    # Last solve.
    solved: BoolProperty(name="Solved", default=False)
    rms_px: FloatProperty(name="RMS", subtype='PIXEL', default=0.0)
    n_inliers: IntProperty(name="Inliers", default=0)
    iterations: IntProperty(name="Iterations", default=0)
    method: StringProperty(name="Method")
    rotation: FloatVectorProperty(name="Rotation", size=9, default=(1, 0, 0, 0, 1, 0, 0, 0, 1),
                                  description="World->camera rotation R (row-major), x_c = R X + t")
    translation: FloatVectorProperty(name="Translation", size=3, description="World->camera translation t")
    solved_fx: FloatProperty(name="fx", subtype='PIXEL')
    solved_fy: FloatProperty(name="fy", subtype='PIXEL')
    solved_cx: FloatProperty(name="cx", subtype='PIXEL')
    solved_cy: FloatProperty(name="cy", subtype='PIXEL')
    std_position: FloatVectorProperty(name="σ Position", size=3, subtype='XYZ', unit='LENGTH',
                                      description="Standard deviation of the camera position")
    std_angles: FloatVectorProperty(name="σ Angles (°)", size=3,
                                    description="Standard deviation of omega, phi, kappa in degrees")
    std_focal: FloatProperty(name="σ Focal", subtype='PIXEL', description="Standard deviation of the focal length")
    solved_k1: FloatProperty(name="k1", precision=5, description="k1 of the last solve (estimated or as given)")
    solved_k2: FloatProperty(name="k2", precision=5, description="k2 of the last solve (estimated or as given)")
    solved_k3: FloatProperty(name="k3", precision=5, description="k3 of the last solve (estimated or as given)")
    std_k1: FloatProperty(name="σ k1", precision=5, description="Standard deviation of k1 (0: held fixed)")
    std_k2: FloatProperty(name="σ k2", precision=5, description="Standard deviation of k2 (0: held fixed)")
    std_k3: FloatProperty(name="σ k3", precision=5, description="Standard deviation of k3 (0: held fixed)")


class LinePoseSettings(bpy.types.PropertyGroup):
    photos: CollectionProperty(type=LinePosePhoto)
    active_photo_index: IntProperty(name="Active Photo", default=0, update=active_photo_changed)
    snap_edges: BoolProperty(name="Snap to Edges", default=True,
                             description="Refine drawn line endpoints to image edges")
    live_solve: BoolProperty(name="Live Solve", default=False,
                             description="Solve again whenever a line or pair changes")
    detect: PointerProperty(type=LinePoseDetectSettings)


CLASSES = (LinePoseSample,
           LinePoseLine2D, LinePoseLine3D, LinePosePair, LinePosePointPair, LinePoseDetection, LinePoseSuggestion,
           LinePoseRejected, LinePoseDetectSettings, LinePosePhoto, LinePoseSettings)


def register():
    bpy.types.Scene.linepose = PointerProperty(type=LinePoseSettings)


def unregister():
    if hasattr(bpy.types.Scene, "linepose"):
        del bpy.types.Scene.linepose


# --- helpers ---------------------------------------------------------------------------------------------------

class LinePoseError(Exception):
    """A user mistake or unusable input on the add-on side; the message is meant for the user."""


class PhotoError(LinePoseError):
    """A photo cannot be used as it is (no image, image not loadable); the message says why."""


class LensError(LinePoseError):
    """The photo's distortion coefficients cannot be used (they fold the image over inside the frame)."""


def image_size(photo) -> tuple[int, int]:
    """(width, height) in pixels of the photo's image; PhotoError if there is none or it cannot be read."""
    img = photo.image
    if img is None:
        raise PhotoError(f"Photo '{photo.name}' has no image")
    w, h = int(img.size[0]), int(img.size[1])
    if w <= 0 or h <= 0:
        path = bpy.path.abspath(img.filepath) if img.filepath else img.name
        raise PhotoError(f"Image of photo '{photo.name}' cannot be read (missing on disk?): {path}")
    return w, h


def photo_intrinsics(photo) -> Intrinsics:
    """The photo's camera intrinsics as a ``solver.Intrinsics`` (from its settings and image size)."""
    w, h = image_size(photo)
    f = focal_px(photo, w, h)
    cx, cy = (photo.cx, photo.cy) if photo.use_custom_principal_point else (None, None)
    return checked_intrinsics(photo, w, h, f, f, cx, cy, (photo.k1, photo.k2, photo.k3))


def focal_px(photo, w: int, h: int) -> float:
    """The photo's focal length in pixels for a ``w`` x ``h`` image (from millimetres: see the module doc)."""
    if photo.focal_unit == 'MM':
        return photo.focal_mm * max(w, h) / photo.sensor_width_mm
    return photo.focal_px


def checked_intrinsics(photo, w, h, fx, fy, cx, cy, k) -> Intrinsics:
    """``Intrinsics``; LensError (a LinePoseError) when the distortion coefficients fold the image."""
    K = Intrinsics(width=w, height=h, fx=fx, fy=fy, cx=cx, cy=cy)
    k = tuple(float(v) for v in k)
    if not any(k):
        return K
    try:
        return K.with_distortion(k)
    except InvalidInputError as exc:
        raise LensError(f"Lens of photo '{photo.name}': {exc}") from None


def photo_distortion(photo) -> tuple[float, float, float]:
    """The photo's current lens distortion (k1, k2, k3): the last solve's estimate while Estimate Distortion is
    on and the photo is solved, else the coefficients typed (or copied, or applied) in its Intrinsics."""
    if photo.solved and photo.estimate_distortion != 'NONE':
        return (photo.solved_k1, photo.solved_k2, photo.solved_k3)
    return (photo.k1, photo.k2, photo.k3)


def lens_intrinsics(photo) -> Intrinsics:
    """:func:`photo_intrinsics` with the photo's current distortion (:func:`photo_distortion`): what snapping and
    the line checks undistort with. LensError when the coefficients fold the image."""
    K = photo_intrinsics(photo)
    k = photo_distortion(photo)
    if tuple(K.distortion) == tuple(float(v) for v in k):
        return K
    return checked_intrinsics(photo, K.width, K.height, K.fx, K.fy, K.cx, K.cy, k)


def active_photo(context):
    """The active ``LinePosePhoto`` of the context's scene, or None."""
    scene = getattr(context, "scene", None)
    settings = getattr(scene, "linepose", None) if scene is not None else None
    if settings is None or not settings.photos:
        return None
    i = settings.active_photo_index
    if 0 <= i < len(settings.photos):
        return settings.photos[i]
    return None


def new_uid(collection) -> int:
    """A uid not used by any item of ``collection`` (1 + the largest one, starting at 1)."""
    return max((item.uid for item in collection), default=0) + 1
