# SPDX-License-Identifier: GPL-3.0-or-later
"""LinePose operators, one module per family; each module has a ``CLASSES`` tuple (see linepose_addon.MODULES).

Operators stay thin: they read properties, call a function of :mod:`linepose_addon.headless` and report.
A user mistake (``LinePoseError``) or a solver failure (``SolverError``) becomes ``self.report({'ERROR'}, msg)``
and ``{'CANCELLED'}``; the headless functions guarantee that nothing was changed in that case.
"""

from ...solver import SolverError
from ..properties import LinePoseError, active_photo

USER_ERRORS = (LinePoseError, SolverError)


def report_error(op, exc) -> set:
    op.report({'ERROR'}, str(exc))
    return {'CANCELLED'}


def has_enabled_pairs(photo) -> bool:
    """Any enabled line pair or point pair (both count for the solver)."""
    return any(p.enabled for p in photo.pairs) or any(p.enabled for p in photo.points)


def poll_photo(cls, context, *, need_image=True, require=None):
    """The active photo, or None after setting the poll message that explains why.

    ``require``: optional ``(predicate(photo) -> bool, message)`` the photo must also satisfy.
    """
    scene = getattr(context, "scene", None)
    if scene is None or not hasattr(scene, "linepose"):
        cls.poll_message_set("No scene")
        return None
    photo = active_photo(context)
    if photo is None:
        cls.poll_message_set("No photo: add a photo first")
        return None
    if need_image and photo.image is None:
        cls.poll_message_set("The active photo has no image")
        return None
    if require is not None and not require[0](photo):
        cls.poll_message_set(require[1])
        return None
    return photo


_ACTIVE = {
    "lines_2d": ("active_line_2d_index", "No active 2D line: draw or select a line on the photo"),
    "lines_3d": ("active_line_3d_index", "No active 3D line: add lines from mesh edges in Edit Mode"),
    "pairs": ("active_pair_index", "No active pair"),
}


def active_item(photo, collection: str):
    """The active item of ``photo.<collection>`` ("lines_2d", "lines_3d" or "pairs"), or None."""
    items = getattr(photo, collection)
    i = getattr(photo, _ACTIVE[collection][0])
    return items[i] if 0 <= i < len(items) else None


def poll_active(cls, context, *collections) -> bool:
    """True if there is an active photo with an active item in each of ``collections``; otherwise sets the
    poll message saying what is missing."""
    photo = poll_photo(cls, context, need_image=False)
    if photo is None:
        return False
    for name in collections:
        if active_item(photo, name) is None:
            cls.poll_message_set(_ACTIVE[name][1])
            return False
    return True
