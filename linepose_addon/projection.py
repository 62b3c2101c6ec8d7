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

The projection material shows ``Σ wᵢ cᵢ / Σ wᵢ`` as emission where ``Σ wᵢ > 0`` and the object's original
material (or a fill colour) elsewhere, in Material Preview and in renders. Re-running after a new solve rebuilds
the depth maps and matrices. The bake (``bake.py``) uses the same node groups.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from .properties import LinePoseError

FAR_DEPTH = 60000.0  # depth written where no geometry is seen (fits a half float)
PROP_ORIGINALS = "linepose_original_materials"
PROP_FAKE = "linepose_kept_materials"   # originals we gave a fake user so they survive save/reload
PROP_PROJECTED = "linepose_projection"
GROUP_PREFIX = "LinePose Projection"
DEPTH_PREFIX = "LinePose Depth"


class ProjectionError(LinePoseError):
    """The projection cannot be built (no camera, no image, not a mesh, ...); the message says why."""


@dataclass
class ProjectionOptions:
    """Parameters of the visibility test and of the blending weights (see the module docstring)."""

    rel_bias: float = 0.015      # depth test tolerance, fraction of the depth
    abs_bias: float = 0.02       # depth test tolerance, metres
    feather_px: float = 12.0     # seam feathering width in photo pixels (frame border, depth edges)
    edge_rel: float = 0.02       # a depth step above edge_rel·depth + edge_abs between neighbours is an edge
    edge_abs: float = 0.05
    min_cos: float = 0.05        # no photo below this cosine of the view angle
    ramp_cos: float = 0.25       # weights ramp from 0 at min_cos to full at ramp_cos
    power: float = 2.0           # exponent of the resolution-on-surface weight


@dataclass
class PhotoView:
    """One photo and the camera that took it."""

    name: str
    image: bpy.types.Image
    camera: bpy.types.Object

    @property
    def size(self) -> tuple[int, int]:
        return int(self.image.size[0]), int(self.image.size[1])


def check_view(view: PhotoView) -> None:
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


def view_from_photo(photo) -> PhotoView:
    """A ``PhotoView`` of a ``LinePosePhoto`` (ProjectionError if it has no image or camera)."""
    view = PhotoView(name=photo.name, image=photo.image, camera=photo.camera)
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


# --- projection matrix ------------------------------------------------------------------------------------

def camera_matrix(view: PhotoView, depsgraph=None) -> np.ndarray:
    """(4, 4) world -> clip matrix of the view's camera at the photo's size (Blender's own camera model)."""
    w, h = view.size
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    cam = view.camera
    P = cam.calc_matrix_camera(depsgraph, x=w, y=h, scale_x=1.0, scale_y=1.0)
    V = cam.matrix_world.normalized().inverted()
    return np.array(P @ V, dtype=np.float64)


def project_points(A: np.ndarray, width: int, height: int, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points (M, 3) -> (photo pixels (M, 2) top-left origin y down, depth w (M,))."""
    X = np.asarray(X, dtype=np.float64)
    clip = X @ A[:3, :3].T + A[:3, 3]
    w = X @ A[3, :3] + A[3, 3]
    u = (clip[:, 0] / w + 1.0) * 0.5
    v = (clip[:, 1] / w + 1.0) * 0.5
    return np.stack([u * width, (1.0 - v) * height], axis=-1), w


# --- depth map ---------------------------------------------------------------------------------------------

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
            me.calc_loop_triangles()
            n_v, n_t = len(me.vertices), len(me.loop_triangles)
            if n_t:
                co = np.empty(n_v * 3, dtype=np.float64)
                me.vertices.foreach_get("co", co)
                idx = np.empty(n_t * 3, dtype=np.int64)
                me.loop_triangles.foreach_get("vertices", idx)
                M = np.array(inst.matrix_world, dtype=np.float64)
                co = co.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3]
                tris.append(co[idx.reshape(-1, 3)])
        finally:
            ob.to_mesh_clear()
    if not tris:
        return np.zeros((0, 3, 3))
    return np.concatenate(tris)


def _clip_near(clip: np.ndarray, near: float) -> np.ndarray:
    """Clip (T, 3, 4) clip-space triangles against w >= near; returns (T', 3, 4)."""
    inside = clip[..., 3] >= near
    full = clip[inside.all(axis=1)]
    part = clip[inside.any(axis=1) & ~inside.all(axis=1)]
    out = [full]
    for tri in part:
        poly = []
        for i in range(3):
            a, b = tri[i], tri[(i + 1) % 3]
            ia, ib = a[3] >= near, b[3] >= near
            if ia:
                poly.append(a)
            if ia != ib:
                s = (near - a[3]) / (b[3] - a[3])
                poly.append(a + s * (b - a))
        for k in range(1, len(poly) - 1):
            out.append(np.stack([poly[0], poly[k], poly[k + 1]])[None])
    return np.concatenate(out) if len(out) > 1 else full


def _raster(buf: np.ndarray, sx: np.ndarray, sy: np.ndarray, iw: np.ndarray, small: int = 8) -> None:
    """Min-depth rasterisation of screen triangles into ``buf`` (H, W; row 0 = bottom).

    sx, sy: (T, 3) pixel coordinates (x right, y up, pixel centres at +0.5); iw: (T, 3) 1/depth (linear in
    screen space). Pixel centres inside a triangle (edges included) get its depth if nearer.
    """
    H, W = buf.shape
    x0 = np.floor(sx.min(axis=1) - 0.5).astype(np.int64) + 1
    x1 = np.floor(sx.max(axis=1) - 0.5).astype(np.int64)
    y0 = np.floor(sy.min(axis=1) - 0.5).astype(np.int64) + 1
    y1 = np.floor(sy.max(axis=1) - 0.5).astype(np.int64)
    x0, y0 = np.maximum(x0, 0), np.maximum(y0, 0)
    x1, y1 = np.minimum(x1, W - 1), np.minimum(y1, H - 1)
    keep = (x1 >= x0) & (y1 >= y0)
    area = (sx[:, 1] - sx[:, 0]) * (sy[:, 2] - sy[:, 0]) - (sx[:, 2] - sx[:, 0]) * (sy[:, 1] - sy[:, 0])
    keep &= np.abs(area) > 1e-12
    idx = np.nonzero(keep)[0]
    if not len(idx):
        return
    bw, bh = x1 - x0 + 1, y1 - y0 + 1
    is_small = (bw <= small) & (bh <= small)

    def weights(px, py, t):
        # barycentric weights of pixel centres (px, py) in triangles t (broadcast)
        ax, ay = sx[t, 0], sy[t, 0]
        bx, by = sx[t, 1], sy[t, 1]
        cx, cy = sx[t, 2], sy[t, 2]
        a = area[t]
        l1 = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) / a
        l2 = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) / a
        return l1, l2, 1.0 - l1 - l2

    eps = -1e-7
    # small triangles: all at once on a small x small grid
    ts = idx[is_small[idx]]
    for start in range(0, len(ts), 65536):
        t = ts[start:start + 65536]
        gy, gx = np.mgrid[0:small, 0:small]
        px = x0[t, None] + gx.ravel()[None]
        py = y0[t, None] + gy.ravel()[None]
        valid = (px <= x1[t, None]) & (py <= y1[t, None])
        tt = t[:, None]
        l1, l2, l3 = weights(px + 0.5, py + 0.5, tt)
        inside = valid & (l1 >= eps) & (l2 >= eps) & (l3 >= eps)
        iwp = l1 * iw[tt, 0] + l2 * iw[tt, 1] + l3 * iw[tt, 2]
        inside &= iwp > 0
        d = 1.0 / np.where(inside, iwp, 1.0)
        np.minimum.at(buf, (py[inside], px[inside]), d[inside])
    # large triangles: one at a time over their bounding box; barycentrics and 1/depth are affine in (x, y)
    for t in idx[~is_small[idx]]:
        ax, ay, bx, by, cx, cy = sx[t, 0], sy[t, 0], sx[t, 1], sy[t, 1], sx[t, 2], sy[t, 2]
        a = area[t]
        xs = (np.arange(x0[t], x1[t] + 1, dtype=np.float64) + 0.5)[None, :]
        ys = (np.arange(y0[t], y1[t] + 1, dtype=np.float64) + 0.5)[:, None]
        l1 = (-(cy - by) / a) * xs + ((cx - bx) / a * ys + ((cy - by) * bx - (cx - bx) * by) / a)
        l2 = (-(ay - cy) / a) * xs + ((ax - cx) / a * ys + ((ay - cy) * cx - (ax - cx) * cy) / a)
        w0, w1, w2 = iw[t]
        iwp = w2 + l1 * (w0 - w2) + l2 * (w1 - w2)
        inside = (l1 >= eps) & (l2 >= eps) & (l1 + l2 <= 1.0 - eps) & (iwp > 0)
        sub = buf[y0[t]:y1[t] + 1, x0[t]:x1[t] + 1]
        np.copyto(sub, np.minimum(sub, 1.0 / np.where(inside, iwp, 1.0)), where=inside)


def raster_mask(sx: np.ndarray, sy: np.ndarray, H: int, W: int) -> np.ndarray:
    """(H, W) bool: pixel centres inside (or on an edge of) any of the screen triangles (T, 3) — scanline
    spans of all triangles at once (row 0 = bottom, pixel centres at +0.5)."""
    if len(sx) == 0:
        return np.zeros((H, W), dtype=bool)
    r0 = np.maximum(np.ceil(sy.min(axis=1) - 0.5).astype(np.int64), 0)
    r1 = np.minimum(np.floor(sy.max(axis=1) - 0.5).astype(np.int64), H - 1)
    n = np.maximum(r1 - r0 + 1, 0)
    tri = np.repeat(np.arange(len(sx)), n)
    row = r0[tri] + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
    yc = row + 0.5
    xl = np.full(len(row), np.inf)
    xr = np.full(len(row), -np.inf)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        x0, y0, x1, y1 = sx[tri, a], sy[tri, a], sx[tri, b], sy[tri, b]
        lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
        span = (yc >= lo) & (yc <= hi)
        dy = np.where(y1 != y0, y1 - y0, 1.0)
        x = np.where(y1 != y0, x0 + (yc - y0) * (x1 - x0) / dy, np.minimum(x0, x1))
        xe = np.where(y1 != y0, x, np.maximum(x0, x1))
        xl = np.where(span, np.minimum(xl, np.minimum(x, xe)), xl)
        xr = np.where(span, np.maximum(xr, np.maximum(x, xe)), xr)
    c0 = np.maximum(np.ceil(xl - 0.5), 0)
    c1 = np.minimum(np.floor(xr - 0.5), W - 1)
    ok = np.isfinite(xl) & (c1 >= c0)
    row, c0, c1 = row[ok], c0[ok].astype(np.int64), c1[ok].astype(np.int64)
    m = H * (W + 1)
    cover = (np.bincount(row * (W + 1) + c0, minlength=m)
             - np.bincount(row * (W + 1) + c1 + 1, minlength=m)).reshape(H, W + 1)
    return np.cumsum(cover, axis=1)[:, :W] > 0


def _min3(a: np.ndarray) -> np.ndarray:
    p = np.pad(a, 1, mode="edge")
    out = a.copy()
    H, W = a.shape
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            np.minimum(out, p[dy:dy + H, dx:dx + W], out=out)
    return out


def depth_edge_distance(depth: np.ndarray, opts: ProjectionOptions) -> np.ndarray:
    """(H, W) distance in pixels (chessboard, capped at feather_px) to the nearest depth discontinuity."""
    H, W = depth.shape
    edge = np.zeros((H, W), dtype=bool)
    for axis in (0, 1):
        d = np.abs(np.diff(depth, axis=axis))
        m = np.minimum(np.take(depth, range(depth.shape[axis] - 1), axis=axis),
                       np.take(depth, range(1, depth.shape[axis]), axis=axis))
        step = d > opts.edge_rel * m + opts.edge_abs
        if axis == 0:
            edge[:-1] |= step
            edge[1:] |= step
        else:
            edge[:, :-1] |= step
            edge[:, 1:] |= step
    cap = int(np.ceil(opts.feather_px))
    dist = np.full((H, W), float(cap), dtype=np.float32)
    cur = edge
    for k in range(cap):
        dist[cur & (dist > k)] = k
        p = np.pad(cur, 1)
        cur = (p[1:-1, 1:-1] | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
               | p[:-2, :-2] | p[:-2, 2:] | p[2:, :-2] | p[2:, 2:])
    return dist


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
    tris = scene_triangles(depsgraph, exclude)
    buf = np.full((h, w), np.inf, dtype=np.float64)
    if len(tris):
        near = max(float(view.camera.data.clip_start) * 0.5, 1e-4)
        hom = np.concatenate([tris, np.ones(tris.shape[:2] + (1,))], axis=-1)
        clip = hom @ A.T
        clip = clip[~(clip[..., 3] < near).all(axis=1)]
        clip = _clip_near(clip, near)
        wv = clip[..., 3]
        sx = (clip[..., 0] / wv + 1.0) * 0.5 * w
        sy = (clip[..., 1] / wv + 1.0) * 0.5 * h
        # drop triangles entirely outside the frame
        out = ((sx.max(1) < 0) | (sx.min(1) > w) | (sy.max(1) < 0) | (sy.min(1) > h))
        _raster(buf, sx[~out], sy[~out], 1.0 / wv[~out])
    buf = np.minimum(buf, FAR_DEPTH)
    depth = _min3(buf)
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


# --- shader nodes ----------------------------------------------------------------------------------------

class _Builder:
    """Small helper to wire math nodes: inputs are sockets or numbers."""

    def __init__(self, nt):
        self.nt = nt
        self.x = 0

    def node(self, kind, **attrs):
        n = self.nt.nodes.new(kind)
        for k, v in attrs.items():
            setattr(n, k, v)
        n.location = (self.x, 0)
        self.x += 40
        n.hide = True
        return n

    def _feed(self, sock, value):
        if isinstance(value, bpy.types.NodeSocket):
            self.nt.links.new(value, sock)
        else:
            sock.default_value = value

    def math(self, op, a, b=0.0, c=0.0, clamp=False):
        n = self.node("ShaderNodeMath", operation=op, use_clamp=clamp)
        self._feed(n.inputs[0], a)
        self._feed(n.inputs[1], b)
        self._feed(n.inputs[2], c)
        return n.outputs[0]

    def vmath(self, op, a, b=(0.0, 0.0, 0.0), scale=None):
        n = self.node("ShaderNodeVectorMath", operation=op)
        self._feed(n.inputs[0], a)
        self._feed(n.inputs[1], b)
        if scale is not None:
            self._feed(n.inputs["Scale"], scale)
        out = "Value" if op in {"DOT_PRODUCT", "LENGTH", "DISTANCE"} else "Vector"
        return n.outputs[out]

    def clamp01(self, a):
        return self.math("MAXIMUM", a, 0.0, clamp=True)


def _group_interface(ng):
    ng.interface.new_socket("Color", in_out='OUTPUT', socket_type='NodeSocketColor')
    ng.interface.new_socket("Weight", in_out='OUTPUT', socket_type='NodeSocketFloat')


def _view_parts(view: PhotoView, depsgraph=None):
    """Split the world->clip matrix into the rigid view transform and the perspective coefficients.

    Returns (V (4, 4) world->camera-local, (ax, bx, ay, by)) with ``u = ax·X/Z + bx``, ``v = ay·Y/Z + by`` for
    camera-local (X, Y, Z) (Z < 0 in front). ProjectionError if the camera model is not a plain perspective.
    """
    V = np.array(view.camera.matrix_world.normalized().inverted(), dtype=np.float64)
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    w, h = view.size
    Pm = np.array(view.camera.calc_matrix_camera(depsgraph, x=w, y=h, scale_x=1.0, scale_y=1.0), dtype=np.float64)
    if (abs(Pm[0, 1]) > 1e-6 or abs(Pm[0, 3]) > 1e-6 or abs(Pm[1, 0]) > 1e-6 or abs(Pm[1, 3]) > 1e-6
            or abs(Pm[3, 2] + 1.0) > 1e-6 or np.abs(Pm[3, [0, 1, 3]]).max() > 1e-6):
        raise ProjectionError(f"Camera '{view.camera.name}' is not a plain perspective camera")
    # x_clip / w = (p00 X + p02 Z) / (-Z) = -p00 X/Z - p02 ; u = (x_clip/w + 1) / 2
    return V, (-0.5 * Pm[0, 0], 0.5 * (1.0 - Pm[0, 2]), -0.5 * Pm[1, 1], 0.5 * (1.0 - Pm[1, 2]))


def projection_group(view: PhotoView, depth_img: bpy.types.Image, A: np.ndarray,
                     opts: ProjectionOptions | None = None, *, weighted: bool = True) -> bpy.types.ShaderNodeTree:
    """The node group "LinePose Projection <photo>" with outputs Color (the photo at the shading point) and
    Weight (0 where the photo does not see the point; see the module docstring). Rebuilt on every call.

    ``weighted=False`` leaves out the resolution-on-surface factor (enough when one photo is shown alone: only
    ``Weight > 0`` matters then), which makes the shader cheaper.
    """
    from mathutils import Matrix

    opts = opts or ProjectionOptions()
    name = f"{GROUP_PREFIX} {view.name}"
    ng = bpy.data.node_groups.get(name)
    if ng is None:
        ng = bpy.data.node_groups.new(name, 'ShaderNodeTree')
        _group_interface(ng)
    ng.nodes.clear()
    b = _Builder(ng)
    w_px, h_px = view.size
    V, (ax, bx, ay, by) = _view_parts(view)
    C = np.array(view.camera.matrix_world.translation, dtype=np.float64)

    geo = b.node("ShaderNodeNewGeometry")
    P = geo.outputs["Position"]
    # camera-local position: one Mapping node (rigid transform)
    loc, rot, _scale = Matrix(V.tolist()).decompose()
    mapping = b.node("ShaderNodeMapping", vector_type='POINT')
    b._feed(mapping.inputs["Vector"], P)
    mapping.inputs["Location"].default_value = tuple(loc)
    mapping.inputs["Rotation"].default_value = tuple(rot.to_euler('XYZ'))
    mapping.inputs["Scale"].default_value = (1.0, 1.0, 1.0)
    sep = b.node("ShaderNodeSeparateXYZ")
    b._feed(sep.inputs[0], mapping.outputs[0])
    X, Y, Z = sep.outputs[0], sep.outputs[1], sep.outputs[2]
    u = b.math("MULTIPLY_ADD", b.math("DIVIDE", X, Z), ax, bx)
    v = b.math("MULTIPLY_ADD", b.math("DIVIDE", Y, Z), ay, by)
    uv = b.node("ShaderNodeCombineXYZ")
    b._feed(uv.inputs[0], u)
    b._feed(uv.inputs[1], v)
    uvv = uv.outputs[0]

    photo = b.node("ShaderNodeTexImage", image=view.image, interpolation='Linear', extension='EXTEND')
    b._feed(photo.inputs["Vector"], uvv)
    # CLIP: outside the frame the depth reads 0, which fails the visibility test below (the in-frame test)
    dtex = b.node("ShaderNodeTexImage", image=depth_img, interpolation='Closest', extension='CLIP')
    b._feed(dtex.inputs["Vector"], uvv)
    # grey colour -> float is the depth itself (R = G = B); alpha is the distance to depth edges
    d_map, edge_dist = dtex.outputs["Color"], dtex.outputs["Alpha"]

    # visibility: depth w = -Z must be in front (w > 0) and not behind the depth map:
    # w < d (1 + rel) + abs  <=>  Z > -d (1 + rel) - abs
    neg_thr = b.math("MULTIPLY_ADD", d_map, -(1.0 + opts.rel_bias), -opts.abs_bias)
    vis = b.math("MULTIPLY", b.math("GREATER_THAN", Z, neg_thr), b.math("LESS_THAN", Z, -1e-4))
    to_cam = b.vmath("NORMALIZE", b.vmath("SUBTRACT", tuple(C), P))
    cos = b.vmath("DOT_PRODUCT", geo.outputs["True Normal"], to_cam)
    if not weighted:
        # one photo alone: only Weight > 0 matters (same support as the weighted form below)
        weight = b.math("MULTIPLY", vis, b.math("GREATER_THAN", cos, opts.min_cos))
    else:
        # feathering: frame border (0 at the border) and depth edges (from 1/(F+1) on an edge pixel to 1 at
        # F pixels away; never 0, so the support is the same as without feathering)
        F = max(opts.feather_px, 1e-3)
        bu = b.math("MULTIPLY", b.math("MINIMUM", u, b.math("SUBTRACT", 1.0, u)), w_px / F, clamp=True)
        bv = b.math("MULTIPLY", b.math("MINIMUM", v, b.math("SUBTRACT", 1.0, v)), h_px / F, clamp=True)
        be = b.math("MULTIPLY_ADD", edge_dist, 1.0 / (F + 1.0), 1.0 / (F + 1.0), clamp=True)
        # view angle: ramp from min_cos to ramp_cos
        k = 1.0 / (opts.ramp_cos - opts.min_cos)
        ramp = b.math("MULTIPLY_ADD", cos, k, -opts.min_cos * k, clamp=True)
        weight = b.math("MULTIPLY", b.math("MULTIPLY", vis, b.math("MULTIPLY", bu, bv)),
                        b.math("MULTIPLY", be, ramp))
        # photo pixels per square metre of surface (/1e4): cos · (f / w)^2, raised to ``power``
        fx = abs(ax) * 2.0 * w_px
        ppm = b.math("DIVIDE", -fx / 100.0, Z)
        res = b.math("MULTIPLY", b.math("MAXIMUM", cos, 1e-6), b.math("MULTIPLY", ppm, ppm))
        weight = b.math("MULTIPLY", weight, b.math("POWER", res, opts.power))

    out = b.node("NodeGroupOutput")
    ng.links.new(photo.outputs["Color"], out.inputs["Color"])
    ng.links.new(weight, out.inputs["Weight"])
    return ng


def blend_nodes(nt, groups, x=-600, y=0):
    """Add the groups to ``nt`` and blend them: returns (color socket = Σwc/Σw, uncovered socket = Σw <= 0)."""
    b = _Builder(nt)
    b.x = x
    nodes = []
    for ng in groups:
        g = b.node("ShaderNodeGroup")
        g.node_tree = ng
        g.location = (x, y)
        y -= 60
        nodes.append(g)
    if len(nodes) == 1:
        g = nodes[0]
        return g.outputs["Color"], b.math("LESS_THAN", g.outputs["Weight"], 1e-20)
    total_w, total_c = None, None
    for g in nodes:
        col = b.vmath("SCALE", g.outputs["Color"], scale=g.outputs["Weight"])
        total_c = col if total_c is None else b.vmath("ADD", total_c, col)
        total_w = g.outputs["Weight"] if total_w is None else b.math("ADD", total_w, g.outputs["Weight"])
    inv = b.math("DIVIDE", 1.0, b.math("MAXIMUM", total_w, 1e-20))
    color = b.vmath("SCALE", total_c, scale=inv)
    return color, b.math("LESS_THAN", total_w, 1e-20)


# --- the projection material on an object ---------------------------------------------------------------

def _check_mesh(obj):
    if obj is None or obj.type != 'MESH':
        raise ProjectionError("Select a mesh object to project the photo onto")


def build_views(scene, views, opts: ProjectionOptions | None = None, depsgraph=None):
    """Depth image + node group for every view (after checking them all); returns the groups. The
    resolution weight is only built when there are several views."""
    for view in views:
        check_view(view)
    if depsgraph is None:
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
    groups = []
    for view in views:
        A = camera_matrix(view, depsgraph)
        img = depth_image(view, depsgraph, opts=opts, A=A)
        groups.append(projection_group(view, img, A, opts, weighted=len(views) > 1))
    return groups


def _surface_link(mat):
    if mat is None or not mat.use_nodes or mat.node_tree is None:
        return None, None
    nt = mat.node_tree
    outs = [n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    active = [n for n in outs if n.is_active_output] or outs
    if not active:
        return None, None
    out = active[0]
    sock = out.inputs["Surface"]
    return out, (sock.links[0].from_socket if sock.links else None)


def _projection_material(base, groups, fill_color, name):
    """A copy of ``base`` (or a new fill-colour material) showing the blended photos where they cover."""
    if base is not None and base.use_nodes and base.node_tree is not None:
        mat = base.copy()
    else:
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        mat.node_tree.nodes.clear()
    mat.name = name
    nt = mat.node_tree
    out, under = _surface_link(mat)
    if out is None:
        out = nt.nodes.new("ShaderNodeOutputMaterial")
    if under is None or base is None:
        fill = nt.nodes.new("ShaderNodeEmission")
        fill.inputs["Color"].default_value = tuple(fill_color[:3]) + (1.0,)
        fill.location = (out.location.x - 400, out.location.y - 200)
        under = fill.outputs[0]
    color, uncovered = blend_nodes(nt, groups, x=out.location.x - 900, y=out.location.y - 300)
    em = nt.nodes.new("ShaderNodeEmission")
    em.location = (out.location.x - 400, out.location.y - 350)
    nt.links.new(color, em.inputs["Color"])
    mix = nt.nodes.new("ShaderNodeMixShader")
    mix.location = (out.location.x - 200, out.location.y)
    nt.links.new(uncovered, mix.inputs["Fac"])
    nt.links.new(em.outputs[0], mix.inputs[1])
    nt.links.new(under, mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    mat[PROP_PROJECTED] = True
    return mat


def remove_projection(obj) -> bool:
    """Give ``obj`` its original materials back (True if it had a projection)."""
    names = obj.get(PROP_ORIGINALS)
    if names is None:
        return False
    names = list(names)
    slots = obj.material_slots
    for i, slot in enumerate(slots):
        old = slot.material
        orig = bpy.data.materials.get(names[i]) if i < len(names) and names[i] else None
        slot.material = orig
        if old is not None and old.get(PROP_PROJECTED) and old.users == 0:
            bpy.data.materials.remove(old)
    while len(obj.data.materials) > len(names):  # a slot added for a mesh without materials
        obj.data.materials.pop()
    for name in obj.get(PROP_FAKE, []):
        mat = bpy.data.materials.get(name)
        if mat is not None:
            mat.use_fake_user = False
    for key in (PROP_ORIGINALS, PROP_FAKE):
        if key in obj:
            del obj[key]
    return True


def project_photos(scene, obj, views, *, keep_material: bool = True, fill_color=(0.5, 0.5, 0.5, 1.0),
                   opts: ProjectionOptions | None = None) -> list[bpy.types.Material]:
    """Show the photos of ``views`` on ``obj`` (see the module docstring); returns the projection materials.

    ``keep_material``: where no photo sees the surface it keeps its original material; otherwise it shows
    ``fill_color``. Re-running replaces the previous projection. ProjectionError for bad input (nothing changed).
    """
    _check_mesh(obj)
    if not views:
        raise ProjectionError("No photo to project")
    groups = build_views(scene, views, opts)
    if obj.get(PROP_ORIGINALS) is not None:
        remove_projection(obj)
    originals = [slot.material.name if slot.material is not None else "" for slot in obj.material_slots]
    if not obj.material_slots:
        obj.data.materials.append(None)
    obj[PROP_ORIGINALS] = originals
    kept = []
    for name in originals:
        mat = bpy.data.materials.get(name) if name else None
        if mat is not None and not mat.use_fake_user:
            mat.use_fake_user = True  # the slot no longer uses it: keep it in the .blend for Remove Projection
            kept.append(name)
    obj[PROP_FAKE] = kept
    mats = []
    for i, slot in enumerate(obj.material_slots):
        base = slot.material if keep_material else None
        label = base.name if base is not None else "Fill"
        mat = _projection_material(base, groups, fill_color, f"{label} [LinePose {obj.name}]")
        slot.material = mat
        mats.append(mat)
    return mats
