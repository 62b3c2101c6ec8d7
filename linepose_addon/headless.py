# SPDX-License-Identifier: GPL-3.0-or-later
"""Plain functions behind the LinePose operators; headless scripts (examples/*.py) call these too.

This is the front door: the functions live in :mod:`linepose_addon.core`, one module per concern (photos,
the Edit Mode selection, edge chaining, lines, pairs, point pairs, solving, JSON import / export), and are
re-exported here under the names CONTRACTS.md lists.

Nothing here touches the UI: every function takes the scene / photo it works on, raises a specific exception
with a readable message for bad input (``LinePoseError`` and its subclasses for the add-on side, the solver's
``SolverError`` family for the solver side) and changes nothing in that case. Conventions: see
linepose_addon/properties.py and linepose_addon/camera.py.
"""

from __future__ import annotations

# ``name as name``: reachable as ``headless.name`` (as before the split) but not part of ``__all__``
from ..solver import SolverError
from .camera import create_or_update_camera
from .core.chain import COLLINEAR_ANGLE as COLLINEAR_ANGLE
from .core.detection import detect_lines, detection_along, detection_at, line_from_detection
from .core.lens import lens_from_clip, lens_summary, set_lens
from .core.lines import add_lines_3d_from_edit_mesh, remove_line_2d, remove_line_3d
from .core.pairs import enabled_line_samples, enabled_pairs, line_samples, pair_lines, set_line_samples, unpair
from .core.pairs_io import export_pairs, import_pairs
from .core.photos import add_photo, apply_exif, remove_photo
from .core.points import (
    add_point_pair,
    add_point_pair_from_edit_mesh,
    enabled_points,
    point_values,
    remove_point_pair,
    selected_vertex,
    set_point_2d,
)
from .core.solving import solve_photo
from .core.suggestion import AutoResult, accept_suggestions, auto_pairs, reject_suggestion, suggest_pairs
from .properties import LinePoseError, PhotoError, active_photo
from .properties import image_size as image_size
from .properties import new_uid as new_uid
from .properties import photo_intrinsics as photo_intrinsics

__all__ = [
    "AutoResult",
    "LinePoseError",
    "PhotoError",
    "SolverError",
    "accept_suggestions",
    "active_photo",
    "add_lines_3d_from_edit_mesh",
    "add_photo",
    "add_point_pair",
    "add_point_pair_from_edit_mesh",
    "apply_exif",
    "auto_pairs",
    "create_or_update_camera",
    "detect_lines",
    "detection_along",
    "detection_at",
    "enabled_line_samples",
    "enabled_pairs",
    "enabled_points",
    "export_pairs",
    "import_pairs",
    "lens_from_clip",
    "lens_summary",
    "line_from_detection",
    "line_samples",
    "pair_lines",
    "point_values",
    "reject_suggestion",
    "remove_line_2d",
    "remove_line_3d",
    "remove_photo",
    "remove_point_pair",
    "selected_vertex",
    "set_lens",
    "set_line_samples",
    "set_point_2d",
    "solve_photo",
    "suggest_pairs",
    "unpair",
]
