# SPDX-License-Identifier: GPL-3.0-or-later
"""Which line tool action an event asks for (no bpy: an event is anything with Blender's ``type``, ``value``,
``ctrl``, ``shift`` and ``alt``).

While idle (:func:`idle_action`):

==============  ==========================================================================
``leave``       Esc, or right-click (over the photo: the operator checks where the mouse is)
``hover``       mouse move: update what is highlighted under the mouse
``undo``        Ctrl+Z in Edit Mode (the tool's own history; in Object Mode Blender's undo runs)
``redo``        Ctrl+Shift+Z in Edit Mode
``add_point``   Ctrl+click: a point pair at the click with the selected mesh vertex
``press``       click / drag start (on an end or a point: move it; elsewhere: select or draw)
``press_new``   Shift+click / drag start: always draw a new line
``delete``      X or Delete without modifiers: delete the selected lines and point pairs
None            not the tool's: the event passes through (zoom, pan, sidebar, other keys)
==============  ==========================================================================

While dragging (:func:`drag_action`): ``cancel`` (Esc / right-click), ``move``, ``release`` (left button up),
``navigate`` (wheel, middle mouse, trackpad: they pass through) or ``swallow`` (anything else is ignored).
:data:`HINTS` is what the status bar shows while the tool runs.
"""

MOVES = frozenset({'MOUSEMOVE', 'INBETWEEN_MOUSEMOVE'})
NAVIGATION = frozenset({'WHEELUPMOUSE', 'WHEELDOWNMOUSE', 'MIDDLEMOUSE', 'TRACKPADPAN', 'TRACKPADZOOM'})
_CANCEL = frozenset({'ESC', 'RIGHTMOUSE'})
_DELETE = frozenset({'X', 'DEL'})


def _pressed(event, *types) -> bool:
    return event.value == 'PRESS' and event.type in types


def idle_action(event, edit_mode: bool):
    """The action (see the module docstring) of ``event`` while no drag runs; ``edit_mode``: a mesh is in Edit
    Mode (Ctrl+Z then steps through the tool's own history)."""
    if _pressed(event, *_CANCEL):
        return "leave"
    if event.type == 'MOUSEMOVE':
        return "hover"
    if _pressed(event, 'Z') and event.ctrl and not event.alt and edit_mode:
        return "redo" if event.shift else "undo"
    if _pressed(event, 'LEFTMOUSE'):
        if event.ctrl:
            return "add_point" if not (event.alt or event.shift) else None
        if event.alt:
            return None
        return "press_new" if event.shift else "press"
    if _pressed(event, *_DELETE) and not (event.ctrl or event.alt or event.shift):
        return "delete"
    return None


def drag_action(event) -> str:
    """The action (see the module docstring) of ``event`` during a drag."""
    if _pressed(event, *_CANCEL):
        return "cancel"
    if event.type in MOVES:
        return "move"
    if event.type == 'LEFTMOUSE' and event.value == 'RELEASE':
        return "release"
    if event.type in NAVIGATION:
        return "navigate"
    return "swallow"


#: the status bar while the tool runs, as Blender's modal tools show it: (what, icons of the keys) per action,
#: drawn as icons and short words so the report banner and the progress of jobs keep their place beside it
#: (icon names that exist from Blender 4.2 on)
HINTS = (
    ("Draw / move end", ("MOUSE_LMB_DRAG",)),
    ("New line", ("EVENT_SHIFT", "MOUSE_LMB_DRAG")),
    ("Select", ("MOUSE_LMB",)),
    ("Point pair", ("EVENT_CTRL", "MOUSE_LMB")),
    ("Delete", ("EVENT_X",)),
    ("Undo", ("EVENT_CTRL", "EVENT_Z")),
    ("Pan", ("MOUSE_MMB",)),
    ("Leave", ("EVENT_ESC", "MOUSE_RMB")),
)

