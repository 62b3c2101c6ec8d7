# SPDX-License-Identifier: GPL-3.0-or-later
"""Sidebar panel "Detect & Suggest" (Image Editor and 3D Viewport, LinePose tab, inside Pairs): Detect Lines,
the candidate model edges, Suggest Pairs / Auto Pairs and the list of suggestions with Accept / Reject per row."""

import bpy

from .properties import active_photo


class LINEPOSE_UL_suggestions(bpy.types.UIList):
    """One suggestion: its number, score, distance and object, with Accept / Reject buttons."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.label(text=f"S{index + 1}  {item.score:.0f}  {item.distance_px:.1f} px  {item.source}")
        op = row.operator("linepose.accept_suggestions", text="", icon='CHECKMARK')
        op.index = index
        op = row.operator("linepose.reject_suggestion", text="", icon='X')
        op.index = index


class _DetectPanel:
    bl_region_type = 'UI'
    bl_category = "LinePose"
    bl_label = "Detect & Suggest"

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "linepose", None) is not None

    def draw(self, context):
        layout = self.layout
        photo = active_photo(context)
        if photo is None:
            layout.label(text="Add a photo to start", icon='INFO')
            return
        opts = context.scene.linepose.detect
        row = layout.row(align=True)
        row.operator("linepose.detect_lines", icon='VIEWZOOM')
        row.operator("linepose.clear_detections", text="", icon='TRASH')
        if context.area.type == 'IMAGE_EDITOR':
            row = layout.row(align=True)
            row.operator("linepose.detect_lines", text="In View", icon='ZOOM_SELECTED').in_view = True
            row.operator("linepose.detect_lines_box", text="In Box", icon='SELECT_SET')
        if len(photo.detections):
            layout.label(text=f"{len(photo.detections)} edges in {photo.detect_seconds:.2f} s")
        col = layout.column(align=True)
        col.prop(opts, "min_contrast")
        col.prop(opts, "min_length_px")
        box = layout.box()
        box.label(text="Model edges")
        box.prop(opts, "edge_angle")
        row = box.row(align=True)
        row.prop(opts, "use_sharp", toggle=True)
        row.prop(opts, "use_seam", toggle=True)
        row.prop(opts, "use_materials", toggle=True)
        row = box.row(align=True)
        row.prop(opts, "all_edges")
        row.prop(opts, "use_selected")
        row = layout.row(align=True)
        row.operator("linepose.suggest_pairs", icon='LIGHT_SUN')
        op = row.operator("linepose.suggest_pairs", text="From Camera", icon='CAMERA_DATA')
        op.from_camera = True
        layout.operator("linepose.auto_pairs", icon='AUTO')
        if len(photo.suggestions):
            layout.template_list("LINEPOSE_UL_suggestions", "", photo, "suggestions", photo,
                                 "active_suggestion_index", rows=4)
            row = layout.row(align=True)
            op = row.operator("linepose.accept_suggestions", text="Accept All", icon='CHECKMARK')
            op.index = -1
            op = row.operator("linepose.reject_suggestion", text="Reject", icon='X')
            op.index = -1


class LINEPOSE_PT_image_detect(_DetectPanel, bpy.types.Panel):
    bl_idname = "LINEPOSE_PT_image_detect"
    bl_space_type = 'IMAGE_EDITOR'
    bl_parent_id = "LINEPOSE_PT_image_pairs"


class LINEPOSE_PT_view3d_detect(_DetectPanel, bpy.types.Panel):
    bl_idname = "LINEPOSE_PT_view3d_detect"
    bl_space_type = 'VIEW_3D'
    bl_parent_id = "LINEPOSE_PT_view3d_pairs"


CLASSES = (LINEPOSE_UL_suggestions, LINEPOSE_PT_image_detect, LINEPOSE_PT_view3d_detect)
