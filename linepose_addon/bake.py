# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake the projected photo(s) into the object's own UV layout (headless-safe: no UI calls).

One Cycles EMIT bake (CPU) of a temporary material that blends every photo's projection group (see
projection.py: perspective-correct, occlusion-aware, weighted by visibility, view angle and resolution on the
surface, feathered seams). Texels no photo sees get a sentinel value in the float bake and become the fill
colour; the coverage mask (optional PNG) marks the texels inside UV islands that some photo covers. The result
is written as an 8-bit sRGB PNG (colours are converted from scene-linear with the sRGB curve, so a pixel of an
sRGB photo comes back with the value it had). The object's materials, the render / bake settings, the
selection and the active UV map are restored afterwards, also on failure.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import bpy
import numpy as np

from .jobs import BlenderJob, Progress, run_inline
from .texture.colour import srgb_bytes, srgb_decode, srgb_encode
from .texture.common import BakeError, ProjectionOptions
from .texture.materials import new_node_material
from .texture.nodes import blend_nodes, iter_build_views, remove_unused_groups
from .texture.uv import ensure_uv_map, smart_uv_project, uv_island_mask
from .texture.views import PhotoView, check_view

__all__ = [
    "SENTINEL",
    "BakeError",
    "BakeOptions",
    "BakeResult",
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

SENTINEL = 1000.0  # emitted where no photo sees the surface (photo colours are <= 1)


@dataclass
class BakeOptions:
    size: int = 2048                         # image width = height, texels
    margin: int = 16                         # texels of edge extension around UV islands
    fill_color: tuple = (0.5, 0.5, 0.5, 1.0)  # sRGB colour of texels no photo sees
    uv_map: str | None = None                # default: the active render UV map
    smart_uv: bool = False                   # create a UV map with Smart UV Project when there is none
    samples: int = 1                         # Cycles samples per texel
    mask_path: str | None = None             # also save the coverage mask (white = covered) here
    projection: ProjectionOptions = field(default_factory=ProjectionOptions)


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
    """BakeError unless Cycles can bake the mesh ``obj`` as it is (faces, Object Mode, in the view layer)."""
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
    _check_path(out_path, "texture")
    _check_path(opt.mask_path, "mask")
    _check_bakeable(obj)


def _bake_material(groups, target):
    mat = new_node_material("LinePose Bake (temporary)")
    nt = mat.node_tree
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    color, uncovered = blend_nodes(nt, groups)
    # colour + uncovered · SENTINEL: > SENTINEL/2 exactly where no photo sees the texel
    add = nt.nodes.new("ShaderNodeVectorMath")
    add.operation = 'MULTIPLY_ADD'
    nt.links.new(uncovered, add.inputs[0])
    add.inputs[1].default_value = (SENTINEL,) * 3
    nt.links.new(color, add.inputs[2])
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Strength"].default_value = 1.0
    nt.links.new(add.outputs[0], em.inputs["Color"])
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = target
    tex.location = (-300, 300)
    for n in nt.nodes:
        n.select = False
    tex.select = True
    nt.nodes.active = tex
    return mat


class _State:
    """Everything the bake touches, to put back afterwards."""

    def __init__(self, scene, obj):
        self.scene, self.obj = scene, obj
        r, c, b = scene.render, scene.cycles, scene.render.bake
        self.render = {"engine": r.engine}
        self.cycles = {k: getattr(c, k) for k in ("device", "samples", "use_denoising", "use_adaptive_sampling")}
        self.bake = {k: getattr(b, k) for k in ("margin", "use_clear", "target", "use_selected_to_active",
                                                 "margin_type")}
        self.slots = [(s.link, s.material) for s in obj.material_slots]
        self.n_data_mats = len(obj.data.materials)
        vl = bpy.context.view_layer
        self.active = vl.objects.active
        self.selected = [o for o in vl.objects if o.select_get()]
        self.hide = (obj.hide_get(), obj.hide_render, obj.hide_viewport)
        self.active_uv = obj.data.uv_layers.active.name if obj.data.uv_layers.active else None
        self.image_editors = _image_editor_images()

    def restore(self):
        scene, obj = self.scene, self.obj
        scene.render.engine = self.render["engine"]
        for k, v in self.cycles.items():
            setattr(scene.cycles, k, v)
        for k, v in self.bake.items():
            setattr(scene.render.bake, k, v)
        if len(obj.data.materials) > self.n_data_mats:
            while len(obj.data.materials) > self.n_data_mats:
                obj.data.materials.pop()
            obj.data = obj.data  # the object's slot count follows its mesh's again (pop leaves it as it was)
        for slot, (link, mat) in zip(obj.material_slots, self.slots):
            slot.link = link
            slot.material = mat
        vl = bpy.context.view_layer
        for o in vl.objects:
            o.select_set(o in self.selected)
        vl.objects.active = self.active
        obj.hide_set(self.hide[0])
        obj.hide_render, obj.hide_viewport = self.hide[1], self.hide[2]
        if self.active_uv is not None and obj.data.uv_layers.get(self.active_uv) is not None:
            obj.data.uv_layers.active = obj.data.uv_layers[self.active_uv]
        # Cycles' bake puts the baked image (here the temporary target, removed afterwards) into the Image
        # Editor of its context, which then shows nothing: give every Image Editor back what it showed
        for space, image in self.image_editors:
            try:
                if space.image != image:
                    space.image = image
            except ReferenceError:  # the editor was closed meanwhile
                pass


def _image_editor_images() -> list:
    """(SpaceImageEditor, image it shows) for every Image Editor of every window (none in background mode)."""
    wm = getattr(bpy.context, "window_manager", None)
    shown = []
    for win in (wm.windows if wm is not None else ()):
        for area in win.screen.areas:
            if area.type == 'IMAGE_EDITOR':
                shown.append((area.spaces.active, area.spaces.active.image))
    return shown


def _save_png(name: str, codes: np.ndarray, path: str) -> bpy.types.Image:
    """Save (h, w, 3) uint8 sRGB codes as an 8-bit PNG through a byte image named ``name``."""
    h, w = codes.shape[:2]
    img = bpy.data.images.get(name)
    if img is not None and (tuple(img.size) != (w, h) or img.is_float or img.source != 'GENERATED'):
        bpy.data.images.remove(img)
        img = None
    if img is None:
        img = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=False)
    img.colorspace_settings.name = 'sRGB'
    lut = np.arange(256, dtype=np.float32) / np.float32(255.0)
    px = np.ones((h, w, 4), dtype=np.float32)
    px[..., :3] = lut[codes]
    img.pixels.foreach_set(px.ravel())
    img.filepath_raw = path
    img.file_format = 'PNG'
    img.save()
    return img


def save_linear_png(scene, img, path: str) -> None:
    """Save a float image holding scene-linear colours as an 8-bit sRGB PNG (Blender's own conversion, with
    the Standard view transform, no look, no dither; the scene's settings are put back)."""
    vs, ds, r = scene.view_settings, scene.display_settings, scene.render
    fmt = r.image_settings
    saved = [(vs, k, getattr(vs, k)) for k in ("view_transform", "look", "exposure", "gamma", "use_curve_mapping")
             if hasattr(vs, k)]
    if hasattr(vs, "use_white_balance"):
        saved.append((vs, "use_white_balance", vs.use_white_balance))
    saved += [(ds, "display_device", ds.display_device), (r, "dither_intensity", r.dither_intensity)]
    saved += [(fmt, k, getattr(fmt, k)) for k in ("file_format", "color_mode", "color_depth", "compression")]
    try:
        ds.display_device = 'sRGB'
        vs.view_transform = 'Standard'
        vs.look = 'None'
        vs.exposure, vs.gamma, vs.use_curve_mapping = 0.0, 1.0, False
        if hasattr(vs, "use_white_balance"):
            vs.use_white_balance = False
        r.dither_intensity = 0.0
        fmt.file_format = 'PNG'
        fmt.color_mode = 'RGB'
        fmt.color_depth = '8'
        fmt.compression = 15
        if img.colorspace_settings.name != 'Linear Rec.709':
            img.colorspace_settings.name = 'Linear Rec.709'
        img.save_render(path, scene=scene)
    finally:
        for owner, k, v in reversed(saved):
            setattr(owner, k, v)


def _bake_target(size: int) -> bpy.types.Image:
    """The temporary float image Cycles bakes into (SENTINEL where nothing is baked)."""
    target = bpy.data.images.new("LinePose Bake Target (temporary)", width=size, height=size, alpha=True,
                                 float_buffer=True)
    target.colorspace_settings.is_data = True
    target.generated_color = (SENTINEL, SENTINEL, SENTINEL, 0.0)
    return target


def _prepare_cycles(scene, obj, mat, uv_map: str, opt: BakeOptions) -> BlenderJob:
    """The settings of one Cycles CPU EMIT bake of ``obj`` with ``mat`` in every slot into ``uv_map`` (the
    caller's ``_State`` puts every setting touched here back); returns the bake operator to run."""
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = max(1, int(opt.samples))
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    bake = scene.render.bake
    bake.margin = int(opt.margin)
    bake.margin_type = 'EXTEND'
    bake.use_clear = True
    bake.target = 'IMAGE_TEXTURES'
    bake.use_selected_to_active = False
    if not obj.material_slots:
        obj.data.materials.append(None)
    for slot in obj.material_slots:
        slot.material = mat
    vl = bpy.context.view_layer
    obj.hide_set(False)
    obj.hide_render = False
    obj.hide_viewport = False
    for o in vl.objects:
        o.select_set(o == obj)
    vl.objects.active = obj
    obj.data.uv_layers.active = obj.data.uv_layers[uv_map]
    return BlenderJob("object.bake", dict(type='EMIT', margin=int(opt.margin), margin_type='EXTEND',
                                          use_clear=True, target='IMAGE_TEXTURES', uv_layer=uv_map),
                      job_type='OBJECT_BAKE', done_handler="object_bake_complete",
                      cancel_handler="object_bake_cancel")


def _cycles_steps(scene, obj, groups, uv_map: str, opt: BakeOptions):
    """The Cycles bake of the blended ``groups`` into a temporary float target (a job's steps, see
    :func:`bake_steps`); returns (pixels (size·size·4,) float32, the target, still to be removed). Everything
    the bake set is put back, also when it fails or is cancelled (then the target is removed too)."""
    size = int(opt.size)
    target = _bake_target(size)
    mat = _bake_material(groups, target)
    state = _State(scene, obj)
    try:
        try:
            yield _prepare_cycles(scene, obj, mat, uv_map, opt)
        except RuntimeError as exc:  # Cycles' own refusal (e.g. the object is not in the view layer)
            raise BakeError(f"Cycles could not bake '{obj.name}': {str(exc).strip()}") from None
        yield Progress(0.85, "writing images")
        px = np.empty(size * size * 4, dtype=np.float32)
        target.pixels.foreach_get(px)
    except BaseException:
        bpy.data.images.remove(target)
        raise
    finally:
        state.restore()
        bpy.data.materials.remove(mat)
    return px, target


def _save_texture(scene, target, px: np.ndarray, out_path: str) -> bpy.types.Image:
    """Write the baked scene-linear pixels ``px`` (size * size * 4) through ``target`` (then removed) as the sRGB
    PNG at ``out_path``; returns that PNG loaded as an image named after the file."""
    try:
        target.colorspace_settings.name = 'Linear Rec.709'
        target.pixels.foreach_set(px.ravel())
        save_linear_png(scene, target, out_path)
    finally:
        bpy.data.images.remove(target)
    image = bpy.data.images.load(out_path, check_existing=False)
    image.name = os.path.splitext(os.path.basename(out_path))[0]
    return image


def _save_mask(covered: np.ndarray, mask_path: str | None) -> str | None:
    """Save the coverage mask (white = covered) at ``mask_path`` if given; returns the path written or None."""
    if not mask_path:
        return None
    m = np.repeat(covered[..., None].astype(np.uint8) * np.uint8(255), 3, axis=-1)
    mimg = _save_png(os.path.splitext(os.path.basename(mask_path))[0], m, mask_path)
    bpy.data.images.remove(mimg)
    return mask_path


def bake_steps(scene, obj, views: list[PhotoView], out_path: str, options: BakeOptions | None = None):
    """:func:`bake_photos` as a job (:mod:`linepose_addon.jobs`): a Progress before each photo's depth map, the
    Cycles bake as a BlenderJob (Blender's own job in the UI), the writing; returns the BakeResult.

    BakeError / ProjectionError for bad input, raised before anything is changed. Failing or cancelled
    (JobCancelled) at any step, it puts everything back (also a UV map Smart UV Project made for it) and leaves
    no file, image, material or node group behind.
    """
    opt = options or BakeOptions()
    t0 = time.perf_counter()
    _check(obj, views, out_path, opt)
    had_uv = set(obj.data.uv_layers.keys())
    uv_map = ensure_uv_map(obj, opt.uv_map, smart_uv=opt.smart_uv)
    size = int(opt.size)
    groups = []
    try:
        building = iter_build_views(views, opt.projection)
        for i, view in enumerate(views):
            yield Progress(0.05 + 0.25 * i / len(views), f"depth map {i + 1}/{len(views)} ({view.name})")
            groups.append(next(building))
        yield Progress(0.3, "baking")
        px, target = yield from _cycles_steps(scene, obj, groups, uv_map, opt)
    except BaseException:
        if uv_map not in had_uv and obj.data.uv_layers.get(uv_map) is not None:
            obj.data.uv_layers.remove(obj.data.uv_layers[uv_map])
        raise
    finally:
        remove_unused_groups(groups)

    px = px.reshape(size, size, 4)
    linear = px[..., :3]  # (a view: the fill colour below shows in it too)
    uncovered = linear[..., 0] > SENTINEL * 0.5
    islands = uv_island_mask(obj, uv_map, size)
    covered = islands & ~uncovered
    # the fill colour where no photo sees the texel (emitted colours are >= 0 and the bake writes alpha = 1)
    px[uncovered, :3] = srgb_decode(np.asarray(opt.fill_color[:3], dtype=np.float64)).astype(np.float32)
    image = _save_texture(scene, target, px, out_path)
    mask_path = _save_mask(covered, opt.mask_path)
    n_isl = int(islands.sum())
    return BakeResult(image=image, path=out_path, mask_path=mask_path,
                      coverage=float(covered.sum()) / max(n_isl, 1), n_island_texels=n_isl, covered=covered,
                      islands=islands, linear=linear, uv_map=uv_map, seconds=time.perf_counter() - t0)


def bake_photos(scene, obj, views: list[PhotoView], out_path: str, options: BakeOptions | None = None,
                progress=None) -> BakeResult:
    """Bake ``views`` into ``obj``'s UV layout, save the PNG at ``out_path``; see the module docstring.

    ``progress(fraction, message)`` is called along the way if given. BakeError / ProjectionError for bad
    input, raised before anything is changed. (:func:`bake_steps` is the same as a job.)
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
