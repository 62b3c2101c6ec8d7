# SPDX-License-Identifier: GPL-3.0-or-later
"""Project the photo(s) onto the selected mesh and bake them into its texture."""

import os

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatVectorProperty, IntProperty, StringProperty

from .. import bake, projection
from ..properties import active_photo
from . import USER_ERRORS, progress, report_error


def _poll_mesh_and_photo(cls, context):
    obj = context.active_object
    if obj is None or obj.type != 'MESH':
        cls.poll_message_set("Select a mesh object (the model to texture)")
        return False
    if obj.mode != 'OBJECT':
        cls.poll_message_set("Switch to Object Mode first")
        return False
    scene = context.scene
    if not hasattr(scene, "linepose") or not scene.linepose.photos:
        cls.poll_message_set("No photo: add a photo and solve its camera first")
        return False
    if not any(p.camera is not None and p.image is not None for p in scene.linepose.photos):
        cls.poll_message_set("No photo has a camera yet: solve a photo and create its camera")
        return False
    if progress.running():
        cls.poll_message_set(progress.BUSY)
        return False
    return True


def _views(context, all_photos):
    return projection.views_from_scene(context.scene, only_active=not all_photos)


class LINEPOSE_OT_project_photo(bpy.types.Operator):
    """Show the photo on the active mesh through its solved camera: perspective-correct, only where the camera
    sees the surface (hidden and back-facing parts keep their material or the fill colour)"""

    bl_idname = "linepose.project_photo"
    bl_label = "Project Photo"
    bl_options = {'REGISTER', 'UNDO'}

    all_photos: BoolProperty(name="All Photos", default=False,
                             description="Blend every photo that has a camera, not only the active one")
    keep_material: BoolProperty(name="Keep Material", default=True,
                                description="Where no photo sees the surface, show the original material "
                                            "(otherwise the fill colour)")
    fill_color: FloatVectorProperty(name="Fill Colour", subtype='COLOR', size=4, min=0.0, max=1.0,
                                    default=(0.5, 0.5, 0.5, 1.0))

    @classmethod
    def poll(cls, context):
        return _poll_mesh_and_photo(cls, context)

    def invoke(self, context, event):
        """From the UI: the projection runs as a job (a depth map per photo, with progress; Esc cancels)."""
        if context.window is None:
            return self.execute(context)
        obj = context.active_object
        try:
            views = _views(context, self.all_photos)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        steps = projection.project_steps(context.scene, obj, views, keep_material=self.keep_material,
                                         fill_color=tuple(self.fill_color))
        done = LINEPOSE_OT_project_photo._done        # (the operator itself is gone when the job ends)
        progress.start("Project Photo", steps, lambda _mats: ({'INFO'}, done(obj, views)))
        return {'FINISHED'}

    def execute(self, context):
        obj = context.active_object
        try:
            views = _views(context, self.all_photos)
            projection.project_photos(context.scene, obj, views, keep_material=self.keep_material,
                                      fill_color=tuple(self.fill_color))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        self.report({'INFO'}, self._done(obj, views))
        return {'FINISHED'}

    @staticmethod
    def _done(obj, views):
        return f"Projected {', '.join(v.name for v in views)} onto '{obj.name}'"


class LINEPOSE_OT_remove_projection(bpy.types.Operator):
    """Give the active mesh back the materials it had before Project Photo"""

    bl_idname = "linepose.remove_projection"
    bl_label = "Remove Projection"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.get(projection.PROP_ORIGINALS) is None:
            cls.poll_message_set("The active object has no photo projection")
            return False
        return True

    def execute(self, context):
        projection.remove_projection(context.active_object)
        self.report({'INFO'}, "Original materials restored")
        return {'FINISHED'}


_REFERENCE_ITEMS = []  # Blender needs the items of a dynamic enum kept alive by Python


def _reference_items(_self, context):
    scene = context.scene if context is not None else None
    names = [p.name for p in scene.linepose.photos if p.camera is not None] if scene is not None else []
    _REFERENCE_ITEMS[:] = [('ACTIVE', "Active Photo", "Keep the colours of the active photo")] + [
        (n, n, f"Keep the colours of {n}; level the others to it") for n in names]
    return _REFERENCE_ITEMS


def _reference(context, choice: str, views) -> str | None:
    """The name of the reference photo among ``views`` (the active photo for 'ACTIVE', if it is baked)."""
    names = [v.name for v in views]
    if choice != 'ACTIVE':
        return choice
    settings = context.scene.linepose
    i = settings.active_photo_index
    active = settings.photos[i].name if 0 <= i < len(settings.photos) else None
    return active if active in names else None


class LINEPOSE_OT_bake_texture(bpy.types.Operator):
    """Bake the projected photo(s) into the active mesh's UV layout and save the texture as PNG"""

    bl_idname = "linepose.bake_texture"
    bl_label = "Bake Texture"
    bl_options = {'REGISTER'}

    filepath: StringProperty(name="File Path", subtype='FILE_PATH', default="",
                             description="Where to save the baked texture (PNG)")
    filter_glob: StringProperty(default="*.png", options={'HIDDEN'})
    size: IntProperty(name="Size", default=2048, min=16, max=16384, description="Texture width = height, px")
    margin: IntProperty(name="Margin", default=16, min=0, max=256,
                        description="Texels of edge extension around the UV islands")
    all_photos: BoolProperty(name="All Photos", default=True,
                             description="Blend every photo that has a camera, not only the active one")
    fill_color: FloatVectorProperty(name="Fill Colour", subtype='COLOR', size=4, min=0.0, max=1.0,
                                    default=(0.5, 0.5, 0.5, 1.0),
                                    description="Colour of texels no photo sees")
    smart_uv: BoolProperty(name="Smart UV Project", default=False,
                           description="When the mesh has no UV map, make one with Smart UV Project")
    save_mask: BoolProperty(name="Save Coverage Mask", default=False,
                            description="Also save <name>_mask.png: white where a photo covers the texel")
    apply_material: BoolProperty(name="Use Baked Texture", default=False,
                                 description="Afterwards give the mesh a material showing the baked texture "
                                             "(otherwise its original materials are kept)")
    level: BoolProperty(name="Level Colours", default=True,
                        description="Bring the photos to one exposure and white balance (from the surface they "
                                    "share) and level the seams between them before blending")
    reference: EnumProperty(name="Reference", items=_reference_items,
                            description="The photo whose colours are kept; the others are levelled to it")
    as_job: BoolProperty(default=False, options={'HIDDEN', 'SKIP_SAVE'},
                         description="Run as a job with progress (set when started from the UI)")

    @classmethod
    def poll(cls, context):
        return _poll_mesh_and_photo(cls, context)

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = default_bake_path(context, context.active_object)
        if not context.active_object.data.uv_layers:
            self.smart_uv = True
        self.as_job = context.window is not None
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        obj = context.active_object
        path = bpy.path.abspath(self.filepath) if self.filepath else ""
        if path and not path.lower().endswith(".png"):
            path += ".png"
        if not path or os.path.isdir(path):
            self.report({'ERROR'}, "Choose a file name for the baked texture")
            return {'CANCELLED'}
        mask = os.path.splitext(path)[0] + "_mask.png" if self.save_mask else None
        try:
            views = _views(context, self.all_photos)
            level = bake.LevelOptions(enabled=self.level, reference=_reference(context, self.reference, views))
        except USER_ERRORS as exc:
            return report_error(self, exc)
        opt = bake.BakeOptions(size=self.size, margin=self.margin, fill_color=tuple(self.fill_color),
                               smart_uv=self.smart_uv, mask_path=mask, leveling=level)
        if self.as_job and context.window is not None:
            return self._start_job(context, obj, views, path, opt)
        wm = context.window_manager
        wm.progress_begin(0, 100)

        def on_progress(fraction, _message):
            wm.progress_update(int(100 * fraction))

        try:
            res = bake.bake_photos(context.scene, obj, views, path, opt, progress=on_progress)
        except USER_ERRORS as exc:
            return report_error(self, exc)
        finally:
            wm.progress_end()
        self.report(*self._done(obj, res, views, self.apply_material))
        return {'FINISHED'}

    def _start_job(self, context, obj, views, path, opt):
        """The bake as a job (``bake.bake_steps``): texels, each photo, leveling, blend, writing, with progress
        in the status bar; Esc cancels and leaves nothing behind; the result report comes last."""
        apply, done = self.apply_material, LINEPOSE_OT_bake_texture._done  # (the operator is gone at the end)
        progress.start("Bake Texture", bake.bake_steps(context.scene, obj, views, path, opt),
                       lambda res: done(obj, res, views, apply))
        return {'FINISHED'}

    @staticmethod
    def _done(obj, res, views, apply_material):
        """After the bake: the material if asked for; the report (type set, message): the bake and each photo's
        gains, a warning when a photo could not be levelled."""
        if apply_material:
            bake.textured_material(obj, res.image, res.uv_map)
        msg = (f"Baked {len(views)} photo(s) into {res.path}: {100 * res.coverage:.1f} % of the texels covered, "
               f"{res.seconds:.1f} s")
        lev = res.leveling
        if len(views) > 1:
            msg += ". Colours not levelled" if all(p.status == "off" for p in lev.photos) else ". " + lev.summary()
        left = [p for p in lev.photos if p.status not in ("reference", "levelled", "anchor", "off")]
        return ({'WARNING'} if left and len(views) > 1 else {'INFO'}), msg

    def draw(self, _context):
        layout = self.layout
        layout.use_property_split = True
        for prop in ("size", "margin", "all_photos", "fill_color", "smart_uv", "save_mask", "apply_material"):
            layout.prop(self, prop)
        col = layout.column(heading="Several Photos")
        col.prop(self, "level")
        sub = col.column()
        sub.active = self.level and self.all_photos
        sub.prop(self, "reference")


def default_bake_path(context, obj) -> str:
    """Where the Bake file browser opens: beside the .blend, or beside the active photo (or the first photo that
    has a file) while the .blend is unsaved, named after the object ("<object>_photo.png"). Just the name when
    neither is known."""
    name = bpy.path.clean_name(f"{obj.name}_photo") + ".png"
    if bpy.data.filepath:
        return os.path.join(os.path.dirname(bpy.data.filepath), name)
    photos = [active_photo(context)] + list(context.scene.linepose.photos)
    for photo in photos:
        img = getattr(photo, "image", None)
        if img is not None and img.filepath and not img.packed_file:
            folder = os.path.dirname(bpy.path.abspath(img.filepath))
            if os.path.isdir(folder):
                return os.path.join(folder, name)
    return name


CLASSES = (LINEPOSE_OT_project_photo, LINEPOSE_OT_remove_projection, LINEPOSE_OT_bake_texture)
