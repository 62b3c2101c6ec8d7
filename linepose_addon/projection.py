# SPDX-License-Identifier: GPL-3.0-or-later
"""Project photos onto a mesh through their cameras: perspective-correct per shading point, occlusion-aware.

How it works
------------
For each photo (a ``PhotoView``: the image and the Blender camera that sees it):

1. **Projection.** ``camera_matrix(view)`` = Blender's own projection of the camera
   (``Object.calc_matrix_camera`` at the photo's size: lens, sensor fit and shift included) times the inverse of
   its ``matrix_world`` (set by :func:`linepose_addon.camera.pose_to_blender_matrix_world`, the one pose
   conversion). A shader node group evaluates ``clip = A · [P_world, 1]`` at every shading point and divides by
   ``w`` (the depth along the viewing axis): ``u = (x/w + 1)/2``, ``v = (y/w + 1)/2`` — Blender's image space
   (origin bottom-left), i.e. photo pixel ``x = u·width``, ``y = (1 − v)·height`` (top-left origin, y down, as in
   DEVELOPERS.md). Nothing is interpolated per vertex, so large faces stay perspective-correct.
2. **Visibility.** A depth map of every visible mesh in the scene (the object itself included, so it
   shadows itself) is rasterised with NumPy through the same matrix at the photo's resolution, min-filtered over
   3×3 pixels so occluder edges are treated conservatively, and stored in a half-float image (RGB = depth,
   A = distance in pixels to the nearest depth discontinuity). The shader reads it at the point's photo pixel
   (closest pixel) and keeps the photo only where ``w <= depth·(1 + rel_bias) + abs_bias``; faces turned away
   from the camera (cosine of the true normal with the direction to the camera <= ``min_cos``) and points
   outside the frame or behind the camera get weight 0.
3. **Weights** (only built when several photos are blended; one photo alone only needs ``Weight > 0``):
   visibility × a ramp over the first ``feather_px`` pixels from the frame border and from depth discontinuities
   (so seams are feathered) × a ramp over grazing angles × ``(cosθ · (f/w)²)^power`` — the number of photo
   pixels per square metre of surface, i.e. the image resolution on the surface. Every factor is > 0 wherever
   the photo sees the point, so the blended coverage is exactly the union of the single-photo coverages.

**Lens.** A photo taken through a distorting lens (``PhotoView.distortion``, k1..k3 of the POLYNOMIAL model)
is read as it is, through the lens: the pinhole point of step 1 is distorted in math nodes (``texture/lens.py``)
and the ORIGINAL photo is sampled there; the depth map of step 2 stays pinhole and is read at the pinhole point.
A point gets the photo only inside the pinhole frame, inside the photo and inside the lens' fold radius. A lens
that folds the image over inside the frame is refused (ProjectionError). With k = 0 no lens nodes are made.

The projection material shows ``Σ wᵢ cᵢ / Σ wᵢ`` as emission where ``Σ wᵢ > 0`` and the object's original
material (or a fill colour) elsewhere, in Material Preview and in renders. Re-running after a new solve rebuilds
the depth maps and matrices. The bake (``bake.py``) evaluates the same terms with NumPy at the texels
(``texture/sampling.py``), then levels and selects between the photos.

Where the parts live
--------------------
This module is the front door of the names CONTRACTS.md lists ("texture"); the code is in
:mod:`linepose_addon.texture`: ``raster`` (pure NumPy: projecting points, near-plane clipping, the depth
rasteriser, depth edges), ``views`` (``PhotoView``, ``camera_matrix``, the depth map image of step 2), ``nodes``
(the node group of steps 1-3 and the blend of several), ``lens`` (pure NumPy: the lens in image space, its fold),
``materials`` (the projection material and the
bookkeeping of the originals) and ``common`` (errors, ``ProjectionOptions``, the names of the data left behind).
"""

from __future__ import annotations

from .texture.common import (
    DEPTH_PREFIX,
    FAR_DEPTH,
    GROUP_PREFIX,
    PROP_FAKE,
    PROP_ORIGINALS,
    PROP_PROJECTED,
    ProjectionError,
    ProjectionOptions,
)
from .texture.materials import project_photos, project_steps, remove_projection
from .texture.nodes import blend_nodes, build_views, projection_group
from .texture.raster import depth_edge_distance, project_points, raster_mask
from .texture.views import (
    PhotoView,
    camera_matrix,
    check_view,
    depth_image,
    depth_map,
    scene_triangles,
    view_from_photo,
    views_from_scene,
)

__all__ = [
    "DEPTH_PREFIX",
    "FAR_DEPTH",
    "GROUP_PREFIX",
    "PROP_FAKE",
    "PROP_ORIGINALS",
    "PROP_PROJECTED",
    "PhotoView",
    "ProjectionError",
    "ProjectionOptions",
    "blend_nodes",
    "build_views",
    "camera_matrix",
    "check_view",
    "depth_edge_distance",
    "depth_image",
    "depth_map",
    "project_photos",
    "project_points",
    "project_steps",
    "projection_group",
    "raster_mask",
    "remove_projection",
    "scene_triangles",
    "view_from_photo",
    "views_from_scene",
]
