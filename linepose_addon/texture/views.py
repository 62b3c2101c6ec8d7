# SPDX-License-Identifier: GPL-3.0-or-later
"""A photo and the camera that took it (``PhotoView``): checks, its world -> clip matrix, its depth map (as an
image for the shader, as arrays for the bake), its lens, its pixels as NumPy arrays."""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..properties import LinePoseError, lens_intrinsics
from .common import DEPTH_PREFIX, FAR_DEPTH, ProjectionError, ProjectionOptions
from .lens import Lens, fold_message, lens_of
from .raster import depth_buffer, depth_edge_distance, min_filter3, perspective_coefficients
from .sampling import PhotoPixels, ViewCamera


@dataclass
class PhotoView:
    """One photo and the camera that took it; ``distortion`` (k1, k2, k3) is the lens the photo was taken
    through (Blender's POLYNOMIAL model, solver/distortion.py): the projection samples the photo as it is,
    through it. (0, 0, 0): a pinhole photo."""

    name: str
    image: bpy.types.Image
    camera: bpy.types.Object
    distortion: tuple = (0.0, 0.0, 0.0)

    @property
    def size(self) -> tuple[int, int]:
        return int(self.image.size[0]), int(self.image.size[1])


def check_view(view: PhotoView) -> None:
    """ProjectionError, saying what to do, if the view has no readable image or no perspective camera."""
    if view.image is None:
        raise ProjectionError(f"Photo '{view.name}' has no image")
    w, h = view.size
    if w <= 0 or h <= 0:
        path = bpy.path.abspath(view.image.filepath) if view.image.filepath else view.image.name
        raise ProjectionError(f"Image of photo '{view.name}' cannot be read (missing on disk?): {path}")
    cam = view.camera
    if cam is None or cam.type != 'CAMERA':
        raise ProjectionError(f"Photo '{view.name}' has no camera yet: solve it and create its camera first")
    if cam.data.type != 'PERSP':
        raise ProjectionError(f"Camera '{cam.name}' of photo '{view.name}' is not a perspective camera")
    view_lens(view)


def view_lens(view: PhotoView, A: np.ndarray | None = None) -> Lens | None:
    """The view's ``Lens`` (None: pinhole). ProjectionError if its coefficients are not numbers or fold the
    image over inside the camera's frame. ``A``: the view's world -> clip matrix, if at hand."""
    try:
        lens = lens_of(view.distortion)
    except (TypeError, ValueError) as exc:
        raise ProjectionError(f"Photo '{view.name}': {exc}") from None
    if lens is None:
        return None
    _V, coefficients = view_parts(view, camera_matrix(view) if A is None else A)
    msg = fold_message(lens, coefficients)
    if msg is not None:
        raise ProjectionError(f"Photo '{view.name}' cannot be projected: {msg}")
    return lens


def photo_lens(photo) -> tuple[float, float, float]:
    """The lens (k1, k2, k3) a ``LinePosePhoto``'s camera was made with: its last solve's (the coefficients
    the pose was solved with, which the camera's background and the overlays show), else its current ones
    (``properties.lens_intrinsics``). ProjectionError when they fold the image over."""
    if photo.solved:
        return (float(photo.solved_k1), float(photo.solved_k2), float(photo.solved_k3))
    try:
        return tuple(float(v) for v in lens_intrinsics(photo).distortion)
    except LinePoseError as exc:
        raise ProjectionError(str(exc)) from None


def view_from_photo(photo) -> PhotoView:
    """A ``PhotoView`` of a ``LinePosePhoto`` with its lens (ProjectionError if it has no image or camera, or
    a lens that folds the image over)."""
    view = PhotoView(name=photo.name, image=photo.image, camera=photo.camera)
    if photo.image is not None and photo.camera is not None:
        view.distortion = photo_lens(photo)
    check_view(view)
    return view


def views_from_scene(scene, *, only_active: bool = False) -> list[PhotoView]:
    """Every photo of the scene that has a readable image and a camera (or just the active one)."""
    settings = scene.linepose
    photos = list(settings.photos)
    if only_active:
        i = settings.active_photo_index
        photos = [photos[i]] if 0 <= i < len(photos) else []
    views = []
    for photo in photos:
        if photo.camera is not None and photo.image is not None:
            views.append(view_from_photo(photo))
    if not views:
        raise ProjectionError("No photo with an image and a solved camera: solve a photo and create its camera")
    return views


def view_matrix(view: PhotoView) -> np.ndarray:
    """(4, 4) world -> camera-local matrix of the view's camera (Blender axes: x right, y up, looking down -z)."""
    return np.array(view.camera.matrix_world.normalized().inverted(), dtype=np.float64)


def camera_matrix(view: PhotoView, depsgraph=None) -> np.ndarray:
    """(4, 4) world -> clip matrix of the view's camera at the photo's size (Blender's own camera model)."""
    w, h = view.size
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    P = view.camera.calc_matrix_camera(depsgraph, x=w, y=h, scale_x=1.0, scale_y=1.0)
    return np.array(P, dtype=np.float64) @ view_matrix(view)


def view_parts(view: PhotoView, A: np.ndarray):
    """Split the view's world -> clip matrix ``A`` into the rigid view transform and the perspective
    coefficients: (V (4, 4) world -> camera-local, (ax, bx, ay, by), see ``raster.perspective_coefficients``).
    ProjectionError if the camera model is not a plain perspective."""
    V = view_matrix(view)
    try:
        return V, perspective_coefficients(A @ np.linalg.inv(V))
    except ValueError:
        raise ProjectionError(f"Camera '{view.camera.name}' is not a plain perspective camera") from None


def scene_triangles(depsgraph, exclude=()) -> np.ndarray:
    """(T, 3, 3) world-space triangles of every evaluated mesh instance visible in renders."""
    tris = []
    skip = {o.name for o in exclude}
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in {'MESH', 'CURVE', 'SURFACE', 'META', 'FONT', 'CURVES'} or ob.name in skip:
            continue
        orig = ob.original
        if orig.hide_render or not orig.visible_get():
            continue
        try:
            me = ob.to_mesh()
        except RuntimeError:
            continue
        if me is None:
            continue
        try:
            tris.extend(_mesh_triangles(me, inst.matrix_world))
        finally:
            ob.to_mesh_clear()
    if not tris:
        return np.zeros((0, 3, 3))
    return np.concatenate(tris)


def _mesh_triangles(me, matrix_world) -> list[np.ndarray]:
    """[(T, 3, 3)] world triangles of an evaluated mesh (empty list if it has none)."""
    me.calc_loop_triangles()
    n_v, n_t = len(me.vertices), len(me.loop_triangles)
    if not n_t:
        return []
    co = np.empty(n_v * 3, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    idx = np.empty(n_t * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("vertices", idx)
    M = np.array(matrix_world, dtype=np.float64)
    co = co.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3]
    return [co[idx.reshape(-1, 3)]]


def depth_map(view: PhotoView, depsgraph=None, *, opts: ProjectionOptions | None = None, exclude=(),
              A: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(depth (H, W), edge distance (H, W)) of the scene seen by the view's camera, rows from the bottom.

    Depth is ``w`` (distance along the viewing axis), ``FAR_DEPTH`` where nothing is seen, min-filtered 3×3.
    """
    opts = opts or ProjectionOptions()
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    if A is None:
        A = camera_matrix(view, depsgraph)
    w, h = view.size
    near = max(float(view.camera.data.clip_start) * 0.5, 1e-4)
    buf = np.minimum(depth_buffer(scene_triangles(depsgraph, exclude), A, w, h, near), FAR_DEPTH)
    depth = min_filter3(buf)
    return depth.astype(np.float32), depth_edge_distance(depth, opts)


def _store_image(name: str, rgba: np.ndarray) -> bpy.types.Image:
    h, w = rgba.shape[:2]
    img = bpy.data.images.get(name)
    if img is not None and (tuple(img.size) != (w, h) or not img.is_float):
        bpy.data.images.remove(img)
        img = None
    if img is None:
        img = bpy.data.images.new(name, width=w, height=h, alpha=True, float_buffer=True)
    img.colorspace_settings.is_data = True
    img.alpha_mode = 'CHANNEL_PACKED'  # alpha is data (edge distance), never multiplied into the colour
    if hasattr(img, "use_half_precision"):
        img.use_half_precision = True  # depth to ~0.1 %, edge distances (small integers) exact
    img.pixels.foreach_set(rgba.astype(np.float32).ravel())
    img.update()
    img.file_format = 'OPEN_EXR'
    try:
        img.pack()  # saved inside the .blend, so the projection survives a reload
    except RuntimeError:
        pass
    return img


def depth_image(view: PhotoView, depsgraph=None, *, opts: ProjectionOptions | None = None,
                A: np.ndarray | None = None) -> bpy.types.Image:
    """The float image (RGB = depth, A = distance to depth edges) the projection group reads."""
    depth, dist = depth_map(view, depsgraph, opts=opts, A=A)
    rgba = np.empty(depth.shape + (4,), dtype=np.float32)
    rgba[..., :3] = depth[..., None]
    rgba[..., 3] = dist
    return _store_image(f"{DEPTH_PREFIX} {view.name}", rgba)


def view_camera(view: PhotoView, depsgraph=None, *, opts: ProjectionOptions | None = None) -> ViewCamera:
    """What the bake's sampler needs of a view: its camera and its depth map (the arrays ``depth_image`` stores
    for the shader)."""
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    A = camera_matrix(view, depsgraph)
    V, coefficients = view_parts(view, A)
    lens = view_lens(view, A)
    depth, edge = depth_map(view, depsgraph, opts=opts, A=A)
    w, h = view.size
    return ViewCamera(V=V, coefficients=coefficients,
                      centre=np.array(view.camera.matrix_world.translation, dtype=np.float64), width=w, height=h,
                      depth=depth, edge=edge, lens=lens)


_LINEAR_SPACES = {"Linear", "Linear Rec.709", "Linear CIE-XYZ E", "Linear CIE-XYZ D65", "Non-Color", "Raw",
                  "Generic Data", "Scene Linear"}


def photo_pixels(view: PhotoView) -> PhotoPixels:
    """The photo's pixels as the projection shader reads them: sRGB byte images as their codes (decoded after
    interpolation), float and data images as they are (scene-linear); other colour spaces are read as sRGB."""
    img = view.image
    w, h = view.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    rgb = px.reshape(h, w, 4)[..., :3]
    space = img.colorspace_settings.name
    if img.is_float or img.colorspace_settings.is_data or space in _LINEAR_SPACES:
        return PhotoPixels(rgb=np.ascontiguousarray(rgb), srgb=False)
    codes = np.empty((h, w, 3), dtype=np.uint8)
    np.multiply(rgb, 255.0, out=rgb)
    np.add(rgb, 0.5, out=rgb)
    codes[...] = rgb
    return PhotoPixels(rgb=codes, srgb=True)
