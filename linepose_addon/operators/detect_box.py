# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines in a box the user drags on the photo (Image Editor): press, drag, release; Esc or right-click
cancels. The box is drawn while it is dragged; on release, Detect Lines runs on that part of the photo (as a
job, like the sidebar's Detect Lines). The mouse wheel and middle button still zoom and pan meanwhile.
"""

import bpy
import gpu

from ..overlay.common import region_to_image
from ..overlay.detections import DETECTION
from ..overlay.image_overlay import draw_segments
from ..properties import active_photo, image_size
from . import poll_photo, progress

_HINT = "Detect Lines: drag a box around the edges to find  ·  Esc / right-click: cancel"
_handles = []                  # the draw handler of the box being dragged (at most one)


def box_region(a, b, size, min_px=3.0):
    """The photo region (x0, y0, x1, y1) px of a box dragged from photo pixel ``a`` to ``b``, clipped to the photo
    of ``size`` (width, height); None when it is thinner than ``min_px`` or misses the photo."""
    w, h = size
    x0, x1 = sorted((min(max(a[0], 0.0), w), min(max(b[0], 0.0), w)))
    y0, y1 = sorted((min(max(a[1], 0.0), h), min(max(b[1], 0.0), h)))
    if x1 - x0 < min_px or y1 - y0 < min_px:
        return None
    return float(x0), float(y0), float(x1), float(y1)


def _draw_box(corners):
    if corners[0] is None or corners[1] is None:
        return
    (x0, y0), (x1, y1) = corners
    ring = [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]
    ui = bpy.context.preferences.view.ui_scale
    gpu.state.blend_set('ALPHA')
    draw_segments(ring, (0, 0, 0), 4.0 * ui, alpha=0.8)              # a dark rim, then the detections' cyan
    draw_segments(ring, DETECTION, 1.5 * ui)
    gpu.state.blend_set('NONE')


def _remove_handler():
    while _handles:
        bpy.types.SpaceImageEditor.draw_handler_remove(_handles.pop(), 'WINDOW')


class LINEPOSE_OT_detect_lines_box(bpy.types.Operator):
    """Drag a box on the photo: Detect Lines finds the straight edges inside it"""

    bl_idname = "linepose.detect_lines_box"
    bl_label = "Detect in Box"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        photo = poll_photo(cls, context)
        if photo is None:
            return False
        space = context.space_data
        if context.area is None or context.area.type != 'IMAGE_EDITOR' or space.image != photo.image:
            cls.poll_message_set("Show the photo in an Image Editor, then drag the box there")
            return False
        if progress.running():
            cls.poll_message_set(progress.BUSY)
            return False
        return True

    def invoke(self, context, _event):
        if context.window is None:
            self.report({'ERROR'}, "Detect in Box needs a window: use Detect Lines with a region instead")
            return {'CANCELLED'}
        self._corners = [None, None]           # region pixels of the press and the pointer
        self._area = context.area
        _remove_handler()
        _handles.append(bpy.types.SpaceImageEditor.draw_handler_add(_draw_box, (self._corners,), 'WINDOW',
                                                                    'POST_PIXEL'))
        context.workspace.status_text_set(_HINT)
        context.window.cursor_modal_set('CROSSHAIR')
        context.window_manager.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type in {'ESC', 'RIGHTMOUSE'} and event.value == 'PRESS':
            self._end(context)
            self.report({'INFO'}, "Detect in Box cancelled")
            return {'CANCELLED'}
        if event.type == 'MOUSEMOVE' and self._corners[0] is not None:
            self._corners[1] = self._mouse(event)
            self._area.tag_redraw()
        elif event.type == 'LEFTMOUSE' and event.value == 'PRESS':
            self._corners[0] = self._corners[1] = self._mouse(event)
        elif event.type == 'LEFTMOUSE' and event.value == 'RELEASE' and self._corners[0] is not None:
            return self._detect(context)
        return {'RUNNING_MODAL'} if event.type in {'MOUSEMOVE', 'LEFTMOUSE'} else {'PASS_THROUGH'}

    def _mouse(self, event):
        reg = self._window_region()
        return event.mouse_x - reg.x, event.mouse_y - reg.y

    def _window_region(self):
        return next(r for r in self._area.regions if r.type == 'WINDOW')

    def _detect(self, context):
        photo = active_photo(context)
        corners = list(self._corners)
        self._end(context)
        if photo is None or photo.image is None:
            self.report({'ERROR'}, "The photo is gone")
            return {'CANCELLED'}
        reg, size = self._window_region(), image_size(photo)
        region = box_region(region_to_image(reg, size, *corners[0]), region_to_image(reg, size, *corners[1]), size)
        if region is None:
            self.report({'WARNING'}, "The box is empty or outside the photo: drag across the edges to find")
            return {'CANCELLED'}
        with context.temp_override(area=self._area, region=reg):
            bpy.ops.linepose.detect_lines('INVOKE_DEFAULT', region=region)
        return {'FINISHED'}

    def _end(self, context):
        _remove_handler()
        context.window.cursor_modal_restore()
        progress.restore_status_bar(context.workspace)
        self._area.tag_redraw()


CLASSES = (LINEPOSE_OT_detect_lines_box,)


def unregister():
    _remove_handler()
