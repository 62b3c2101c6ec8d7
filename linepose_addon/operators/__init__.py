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


def poll_photo(cls, context, *, need_image=True):
    """The active photo, or None after setting the poll message that explains why."""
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
    return photo
