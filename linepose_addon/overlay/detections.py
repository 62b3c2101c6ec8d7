# SPDX-License-Identifier: GPL-3.0-or-later
"""Image Editor overlay of Detect Lines and Suggest Pairs (POST_PIXEL), drawn over the line tool's overlay:

- the detected edges, thin and dim (cyan), through their samples on a photo with a lens (curved as the photo
  shows them);
- the suggestions, thick orange, labelled with their number and match score (the best 30 of those long enough on
  screen, and the active one); the active one white-rimmed.

Drawn only when the editor shows the active photo's image; registered by this module's own hooks.
"""

import bpy

from ..properties import active_photo
from . import common
from .curves import polyline_segments
from .image_overlay import draw_segments, text

DETECTION = (0.35, 0.85, 1.0)
SUGGESTION = (1.0, 0.55, 0.1)
LABEL_MIN_PX = 70.0     #: suggestions shorter than this on screen get no label (the active one always does)
MAX_LABELS = 30
_handles = []


def _draw(context):
    space, region = context.space_data, context.region
    photo = active_photo(context)
    if photo is None or photo.image is None or space is None or space.image != photo.image:
        return
    if not len(photo.detections) and not len(photo.suggestions):
        return
    size = photo.image.size[:]
    if size[0] <= 0 or size[1] <= 0:
        return
    ui = context.preferences.view.ui_scale
    to_reg = common.image_to_region_map(region, size)
    import gpu

    gpu.state.blend_set('ALPHA')
    dets = [[to_reg(*q) for q in _through(d)] for d in photo.detections]
    draw_segments(_pieces(dets), DETECTION, 1.0 * ui, alpha=0.45)
    sug = [dets[s.detection] if 0 <= s.detection < len(dets) and len(photo.detections[s.detection].samples)
           else [to_reg(*s.p1), to_reg(*s.p2)] for s in photo.suggestions]
    if sug:
        sug_segments = _pieces(sug)
        draw_segments(sug_segments, (0, 0, 0), 6.0 * ui, alpha=0.6)
        active = photo.active_suggestion_index
        if 0 <= active < len(sug):
            draw_segments(_pieces([sug[active]]), (1, 1, 1), 7.0 * ui, alpha=0.9)
        draw_segments(sug_segments, SUGGESTION, 3.5 * ui, alpha=0.95)
        shown = 0
        for i, (line, s) in enumerate(zip(sug, photo.suggestions)):   # best first
            a, b = line[0], line[-1]
            long_enough = (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 >= (LABEL_MIN_PX * ui) ** 2
            if i == active or (long_enough and shown < MAX_LABELS):
                text(0.5 * (a[0] + b[0]) + 6 * ui, 0.5 * (a[1] + b[1]) + 4 * ui, f"S{i + 1} {s.score:.0f}",
                     (1, 1, 1) if i == active else SUGGESTION, int(11 * ui))
                shown += i != active
    gpu.state.blend_set('NONE')


def _through(item):
    """The photo points a detection is drawn through: its samples along the curve the lens makes of it, else
    its two ends."""
    return [tuple(q.co) for q in item.samples] if len(item.samples) else [tuple(item.p1), tuple(item.p2)]


def _pieces(polylines):
    """The segments of region-pixel polylines, for ``draw_segments``."""
    return [seg for line in polylines for seg in polyline_segments(line)]


def draw_detections_overlay():
    try:
        _draw(bpy.context)
    except ReferenceError:          # data freed during a file load / undo: the next draw is fine
        pass


def register():
    _handles.append(bpy.types.SpaceImageEditor.draw_handler_add(draw_detections_overlay, (), 'WINDOW',
                                                                'POST_PIXEL'))


def unregister():
    while _handles:
        bpy.types.SpaceImageEditor.draw_handler_remove(_handles.pop(), 'WINDOW')
