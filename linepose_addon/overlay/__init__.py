# SPDX-License-Identifier: GPL-3.0-or-later
"""Draw handlers of LinePose: the Image Editor overlay (2D lines, reprojections, residuals) and the 3D Viewport
overlay (3D lines with pair numbers). Added on register, removed on unregister; they read everything from
``Scene.linepose`` on each draw, so they stay valid across file loads (a load_post handler also resets the line
tool's state and the photos' pixel cache)."""

import bpy
from bpy.app.handlers import persistent

_handles = []


def _safe(fn):
    def wrapped():
        try:
            fn()
        except ReferenceError:   # data freed during a file load / undo: the next draw is fine
            pass
    return wrapped


@persistent
def _on_load_post(*_args):
    from .. import image_pixels
    from ..linetool import photo, state
    from . import timing

    state.reset()
    image_pixels.clear_cache()
    photo.clear_bows()
    timing.reset()


def register():
    from .image_overlay import draw_image_overlay
    from .view3d_overlay import draw_view3d_labels, draw_view3d_lines

    _handles.append((bpy.types.SpaceImageEditor, bpy.types.SpaceImageEditor.draw_handler_add(
        _safe(draw_image_overlay), (), 'WINDOW', 'POST_PIXEL')))
    _handles.append((bpy.types.SpaceView3D, bpy.types.SpaceView3D.draw_handler_add(
        _safe(draw_view3d_lines), (), 'WINDOW', 'POST_VIEW')))
    _handles.append((bpy.types.SpaceView3D, bpy.types.SpaceView3D.draw_handler_add(
        _safe(draw_view3d_labels), (), 'WINDOW', 'POST_PIXEL')))
    if _on_load_post not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(_on_load_post)


def unregister():
    while _handles:
        space, handle = _handles.pop()
        space.draw_handler_remove(handle, 'WINDOW')
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
