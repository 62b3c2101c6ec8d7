# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake the photo(s) into the object's own UV layout (headless-safe: no UI calls, nothing in the scene changed).

How it works
------------
The bake evaluates, with NumPy, the same projection the live projection material shows (projection.py and
texture/sampling.py), at every texel instead of every shading point:

1. **Texels.** The UV triangles of the evaluated mesh are rasterised at the texel centres
   (``texture.texels``): each texel inside a UV island gets its world-space surface point and true normal —
   where Cycles' bake would evaluate a shader.
2. **Photos.** For every photo: its depth map (occlusion), then at every texel whether it sees it, its colour
   there and its weights (``texture.sampling``: frame-border and depth-edge feathering, view angle, resolution
   on the surface), term for term as the projection node group computes them.
3. **Leveling** (``BakeOptions.leveling``, on by default; ``texture.leveling``): per-photo colour gains from
   the texels two photos both see, one photo kept as the reference, and smooth local corrections where they
   overlap, so a darker or bluer photo no longer leaves its region darker or a seam where it meets another.
4. **View selection and blend** (``texture.composite``): the photo that sees a texel best dominates it
   (``ProjectionOptions.sharpness``); ``BakeResult.dominant`` tells which photo that is.
5. **Writing.** Texels no photo sees get the fill colour, the UV islands are extended by ``margin`` texels
   ("Extend" margin), and the texture is saved as an 8-bit sRGB PNG through Blender's own colour conversion
   (so a pixel of an sRGB photo comes back with the value it had); the coverage mask is optional.

These are the steps of :func:`bake_steps`, a job (``linepose_addon.jobs``) the UI runs with progress, one step
per timer tick, each well under a second at 2048² (the photos' evaluation runs on worker threads, and goes on
between the steps); Esc at any step leaves nothing behind. :func:`bake_photos` runs it to its end.

Why not a Cycles bake of the projection material: at 2048² a Cycles bake costs seconds whatever it shades, and
the projection shader of each photo adds as much again, so two photos took about four plain EMIT bakes. The
NumPy evaluation touches each texel once per photo that sees it, and it hands the leveling every photo's colour
and weight at every texel, which a bake pass of three colour channels cannot. Nothing in the scene is changed:
no render settings, materials or selection are touched (only the PNG is written and loaded as an image).
"""

from __future__ import annotations

import dataclasses
import os
import time
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import bpy
import numpy as np

from .jobs import Progress, run_inline
from .texture.colour import srgb_bytes, srgb_decode, srgb_encode
from .texture.common import BakeError, ProjectionOptions
from .texture.composite import blend_views, concat_blends, selection_weights, smooth_weights
from .texture.leveling import Leveling, LevelOptions, block_of, level_photos, unlevelled
from .texture.materials import new_node_material
from .texture.png import save_linear_png, save_mask, save_texture
from .texture.sampling import concat_texels, texels_between, view_texels
from .texture.texels import TexelGeometry, extend_margin, footprint_points, texel_geometry
from .texture.uv import ensure_uv_map, smart_uv_project, uv_island_mask
from .texture.views import PhotoView, check_view, photo_pixels, view_camera

__all__ = [
    "BakeError",
    "BakeOptions",
    "BakeResult",
    "LevelOptions",
    "Leveling",
    "bake_photos",
    "bake_steps",
    "ensure_uv_map",
    "save_linear_png",
    "smart_uv_project",
    "srgb_bytes",
    "srgb_decode",
    "srgb_encode",
    "textured_material",
    "uv_island_mask",
]


@dataclass
class BakeOptions:
    size: int = 2048                         # image width = height, texels
    margin: int = 16                         # texels of edge extension around UV islands
    fill_color: tuple = (0.5, 0.5, 0.5, 1.0)  # sRGB colour of texels no photo sees
    uv_map: str | None = None                # default: the active render UV map
    smart_uv: bool = False                   # create a UV map with Smart UV Project when there is none
    samples: int = 1                         # points per texel: 1 = its centre; more are spread over it, averaged
    mask_path: str | None = None             # also save the coverage mask (white = covered) here
    projection: ProjectionOptions = field(default_factory=ProjectionOptions)
    leveling: LevelOptions = field(default_factory=LevelOptions)


@dataclass
class BakeResult:
    image: bpy.types.Image      # the baked texture (byte sRGB image, saved at ``path``)
    path: str
    mask_path: str | None
    coverage: float             # covered fraction of the texels inside UV islands
    n_island_texels: int
    covered: np.ndarray         # (size, size) bool, row 0 = bottom (Blender image order)
    islands: np.ndarray         # (size, size) bool, texels inside UV islands
    linear: np.ndarray          # (size, size, 3) float32, scene-linear baked colours (fill where uncovered)
    uv_map: str
    seconds: float
    dominant: np.ndarray        # (size, size) int16: index in ``views`` of the photo dominating each texel, -1
    leveling: Leveling          # gains / status per photo (``leveling.summary()``: one line for a report)


def _check_path(path: str | None, what: str) -> None:
    """BakeError if an image is to be written at ``path`` (None: not at all) and its folder does not allow it."""
    if path is None:
        return
    if not path:
        raise BakeError(f"No file path given for the {what} image")
    d = os.path.dirname(os.path.abspath(path)) or "."
    if not os.path.isdir(d):
        raise BakeError(f"Folder for the {what} image does not exist: {d}")
    if not os.access(d, os.W_OK):
        raise BakeError(f"Folder for the {what} image is not writable: {d}")


def _check_bakeable(obj) -> None:
    """BakeError unless the mesh ``obj`` can be baked as it is (faces, Object Mode, in the view layer)."""
    if len(obj.data.polygons) == 0:
        raise BakeError(f"Object '{obj.name}' has no faces to bake")
    if obj.mode != 'OBJECT':
        raise BakeError(f"Object '{obj.name}' is in {obj.mode.title()} Mode: switch to Object Mode to bake")
    if bpy.context.view_layer.objects.get(obj.name) is None:
        raise BakeError(f"Object '{obj.name}' is not in the active view layer")


def _check(obj, views, out_path, opt: BakeOptions):
    """BakeError / ProjectionError for anything that would make the bake fail, before anything is changed."""
    if obj is None or obj.type != 'MESH':
        raise BakeError("Select a mesh object to bake the photo texture into")
    if not views:
        raise BakeError("No photo to bake: solve a photo and create its camera first")
    for view in views:
        check_view(view)
    if not (16 <= int(opt.size) <= 16384):
        raise BakeError(f"Bake size must be between 16 and 16384 texels, got {opt.size}")
    if opt.margin < 0:
        raise BakeError(f"Bake margin must be >= 0, got {opt.margin}")
    names = [v.name for v in views]
    if opt.leveling.reference is not None and opt.leveling.reference not in names:
        raise BakeError(f"Reference photo '{opt.leveling.reference}' is not among the photos baked "
                        f"({', '.join(names)})")
    _check_path(out_path, "texture")
    _check_path(opt.mask_path, "mask")
    _check_bakeable(obj)


def _mesh_triangles(obj, uv_map: str, depsgraph) -> tuple[np.ndarray, np.ndarray]:
    """(uv (T, 3, 2), world positions (T, 3, 3)) of the triangles of ``obj``'s evaluated mesh."""
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        me.calc_loop_triangles()
        n = len(me.loop_triangles)
        layer = me.uv_layers.get(uv_map)
        if layer is None:
            raise BakeError(f"The evaluated mesh of '{obj.name}' has no UV map '{uv_map}' (a modifier drops it?)")
        loops = np.empty(n * 3, dtype=np.int64)
        me.loop_triangles.foreach_get("loops", loops)
        verts = np.empty(n * 3, dtype=np.int64)
        me.loop_triangles.foreach_get("vertices", verts)
        uv = np.empty(len(me.loops) * 2, dtype=np.float64)
        layer.uv.foreach_get("vector", uv)
        co = np.empty(len(me.vertices) * 3, dtype=np.float64)
        me.vertices.foreach_get("co", co)
    finally:
        ev.to_mesh_clear()
    M = np.array(obj.matrix_world, dtype=np.float64)
    co = co.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3]
    return uv.reshape(-1, 2)[loops].reshape(n, 3, 2), co[verts].reshape(n, 3, 3)


def _depsgraph():
    """The current evaluated depsgraph (fetched again at every step: the scene may change between steps)."""
    bpy.context.view_layer.update()
    return bpy.context.evaluated_depsgraph_get()


def _texels(obj, uv_map: str, opt: BakeOptions) -> tuple[TexelGeometry, np.ndarray | None]:
    """The texel geometry of ``obj`` in ``uv_map`` and, for ``samples`` > 1, the footprint offsets."""
    uv, world = _mesh_triangles(obj, uv_map, _depsgraph())
    geom = texel_geometry(uv, world, int(opt.size))
    return geom, footprint_points(geom, uv, world, int(opt.samples)) if opt.samples > 1 else None


_POLL = 0.1  # s: the longest a step waits for the worker threads before the UI gets its turn


def _parts(n: int) -> np.ndarray:
    """Bounds of the parts of n texels that worker threads take one each (one per CPU, at most 8)."""
    return np.linspace(0, n, max(1, min(os.cpu_count() or 1, 8)) + 1).astype(int)


def _wait(futures, progress: Progress):
    """Wait for ``futures`` (work on worker threads), yielding ``progress`` again every ``_POLL`` s meanwhile so
    the UI gets its turn (the workers go on)."""
    while wait(futures, timeout=_POLL).not_done:
        yield progress


def _view_steps(views, geom: TexelGeometry, opt: BakeOptions, offsets, span: tuple[float, float]):
    """What every photo sees of the texels (``sampling.ViewTexels``), as steps: a Progress before each photo
    (``span``: the fractions they spread over); returns the list.

    The NumPy work runs on worker threads, one part of the texels each (NumPy releases the GIL in its loops),
    while this thread reads the next photo and makes its depth map (bpy stays on this thread), and on between
    the steps while the UI runs. Cancelled, the parts not started are dropped and the running ones waited for.
    """
    bounds = _parts(len(geom.index))
    parts = [geom.part(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:])]
    pending = []
    pool = ThreadPoolExecutor(max_workers=len(parts))
    try:
        for k, view in enumerate(views):
            step = Progress(span[0] + (span[1] - span[0]) * k / len(views), f"photo {k + 1}/{len(views)} ({view.name})")
            yield step
            cam = view_camera(view, _depsgraph(), opts=opt.projection)
            pixels = photo_pixels(view)
            pixels.packed(), pixels.clip_map()  # (made once here, not by each thread)
            pending.append([pool.submit(view_texels, part, cam, pixels, opt.projection,
                                        None if offsets is None else offsets[:, :, lo:hi])
                            for part, lo, hi in zip(parts, bounds[:-1], bounds[1:])])
        yield from _wait([f for futures in pending for f in futures], step)  # (the last photo's step goes on)
        return [concat_texels([f.result() for f in futures], list(bounds[:-1])) for futures in pending]
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _level(views, geom: TexelGeometry, seen, opt: BakeOptions) -> Leveling:
    names = [v.name for v in views]
    lo = opt.leveling
    if not lo.enabled or len(views) < 2:
        return unlevelled(names, "off" if not lo.enabled else "alone")
    lo = dataclasses.replace(lo, grid=max(1, min(lo.grid, geom.size // 8)))  # blocks of at least 8 x 8 texels
    return level_photos(names, seen, block_of(geom.rows, geom.cols, geom.size, lo.grid), lo)


def _selection(geom: TexelGeometry, seen, opts: ProjectionOptions) -> list:
    """Every photo's blending weight at the texels it sees (view selection and hand-over: ``composite``)."""
    weights = selection_weights(len(geom.index), seen, opts.sharpness)
    return smooth_weights(weights, seen, geom.index, geom.size, int(round(opts.handover * geom.size)))


def _blend(geom: TexelGeometry, seen, weights, leveling: Leveling):
    """The levelled blend of the photos at every texel, a part of the texels per worker thread."""
    bounds = _parts(len(geom.index))

    def part(lo, hi):
        views, parts_w = [], []
        for v, w in zip(seen, weights):
            a, b = np.searchsorted(v.index, [lo, hi])
            views.append(texels_between(v, lo, hi))
            parts_w.append(w[a:b])
        sub = geom.part(lo, hi)
        rows, cols = sub.rows, sub.cols
        factors = [leveling.factor(i, rows[v.index], cols[v.index], geom.size) for i, v in enumerate(views)]
        return blend_views(hi - lo, views, parts_w, factors)

    with ThreadPoolExecutor(max_workers=len(bounds) - 1) as pool:
        return concat_blends(list(pool.map(part, bounds[:-1], bounds[1:])))


@dataclass
class _Texture:
    """The bake's texels as images, before they are written: scene-linear pixels (fill, margin) and masks."""

    px: np.ndarray              # (size, size, 4) float32
    covered: np.ndarray         # (size, size) bool
    islands: np.ndarray         # (size, size) bool
    dominant: np.ndarray        # (size, size) int16


def _texture(geom: TexelGeometry, blend, opt: BakeOptions) -> _Texture:
    """The blended texels in the image, the fill colour elsewhere, the islands extended by the margin."""
    size = geom.size
    fill = srgb_decode(np.asarray(opt.fill_color[:3], dtype=np.float64)).astype(np.float32)
    px = np.empty((size * size, 4), dtype=np.float32)
    px[:, :3] = fill
    px[:, 3] = 1.0
    px[geom.index[blend.covered], :3] = blend.colour[:, blend.covered].T
    px = px.reshape(size, size, 4)
    islands = geom.mask()
    extend_margin(px, islands, opt.margin)
    covered = np.zeros(size * size, dtype=bool)
    covered[geom.index[blend.covered]] = True
    dominant = np.full(size * size, -1, dtype=np.int16)
    dominant[geom.index] = blend.dominant
    return _Texture(px=px, covered=covered.reshape(size, size), islands=islands,
                    dominant=dominant.reshape(size, size))


def bake_steps(scene, obj, views: list[PhotoView], out_path: str, options: BakeOptions | None = None):
    """:func:`bake_photos` as a job (:mod:`linepose_addon.jobs`): a Progress before each step (texels, each
    photo, leveling, view selection, blend, margin, writing); returns the BakeResult.

    BakeError / ProjectionError for bad input, raised before anything is changed. Failing or cancelled
    (JobCancelled) at any step, it puts everything back (also a UV map Smart UV Project made for it) and leaves
    no file or image behind (nothing else is ever changed).
    """
    opt = options or BakeOptions()
    t0 = time.perf_counter()
    _check(obj, views, out_path, opt)
    had_uv = set(obj.data.uv_layers.keys())
    uv_map = ensure_uv_map(obj, opt.uv_map, smart_uv=opt.smart_uv)
    try:
        yield Progress(0.02, "texels")
        geom, offsets = _texels(obj, uv_map, opt)
        seen = yield from _view_steps(views, geom, opt, offsets, (0.1, 0.6))
        yield Progress(0.6, "leveling")
        leveling = _level(views, geom, seen, opt)
        yield Progress(0.7, "view selection")
        weights = _selection(geom, seen, opt.projection)
        yield Progress(0.75, "blending")
        blend = _blend(geom, seen, weights, leveling)
        yield Progress(0.8, "margin")
        tex = _texture(geom, blend, opt)
        yield Progress(0.85, "writing images")
        image = save_texture(scene, tex.px, out_path)
    except BaseException:
        if uv_map not in had_uv and obj.data.uv_layers.get(uv_map) is not None:
            obj.data.uv_layers.remove(obj.data.uv_layers[uv_map])
        raise
    mask_path = save_mask(tex.covered, opt.mask_path)
    n_isl = int(tex.islands.sum())
    return BakeResult(image=image, path=out_path, mask_path=mask_path,
                      coverage=float(tex.covered.sum()) / max(n_isl, 1), n_island_texels=n_isl,
                      covered=tex.covered, islands=tex.islands, linear=tex.px[..., :3], uv_map=uv_map,
                      seconds=time.perf_counter() - t0, dominant=tex.dominant, leveling=leveling)


def bake_photos(scene, obj, views: list[PhotoView], out_path: str, options: BakeOptions | None = None,
                progress=None) -> BakeResult:
    """Bake ``views`` into ``obj``'s UV layout, save the PNG at ``out_path``; see the module docstring.

    ``progress(fraction, message)`` is called before each step and at the end ("done") if given. BakeError /
    ProjectionError for bad input, raised before anything is changed. (:func:`bake_steps` is the same as a job.)
    """
    res = run_inline(bake_steps(scene, obj, views, out_path, options), progress)
    if progress is not None:
        progress(1.0, "done")
    return res


def textured_material(obj, image, uv_map: str, name: str | None = None) -> bpy.types.Material:
    """A material showing ``image`` through ``uv_map`` (emission, as photos carry their own lighting), assigned
    to every slot of ``obj``."""
    mat = new_node_material(name or f"{obj.name} Photo Texture")
    nt = mat.node_tree
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    em = nt.nodes.new("ShaderNodeEmission")
    em.location = (-200, 0)
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = image
    tex.location = (-500, 0)
    uvn = nt.nodes.new("ShaderNodeUVMap")
    uvn.uv_map = uv_map
    uvn.location = (-700, 0)
    nt.links.new(uvn.outputs[0], tex.inputs["Vector"])
    nt.links.new(tex.outputs["Color"], em.inputs["Color"])
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    if not obj.material_slots:
        obj.data.materials.append(mat)
    for slot in obj.material_slots:
        slot.material = mat
    return mat
