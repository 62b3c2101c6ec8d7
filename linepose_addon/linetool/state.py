# SPDX-License-Identifier: GPL-3.0-or-later
"""What the running line tool shows to the rest of the add-on (one tool runs at a time; no bpy here).

The panels read it (the Draw Lines button shows whether the tool runs), the Image Editor overlay reads it (hover
marks, end handles, the status line) and the overlay's file-load handler resets it. Only the tool writes it (and
its button, clicked while it runs, asks it to stop).

``STATE`` keys:

- ``running`` (bool): the tool's modal operator runs;
- ``hover_uid`` (int | None), ``hover_end`` (1 / 2 endpoint, 0 line body, None): the 2D line under the mouse;
- ``hover_point`` (int | None): uid of the point pair whose photo marker is under the mouse;
- ``last_snap`` (str): the tool's last message (snap result, live solve error, undo), shown on the photo;
- ``stop`` (bool): the tool's button was clicked while it runs (:func:`request_stop`): the tool ends at its next
  event.
"""

STATE = {"running": False, "hover_uid": None, "hover_end": None, "hover_point": None, "last_snap": "",
         "stop": False}


def start() -> None:
    """The tool starts: nothing hovered, no message."""
    STATE.update(running=True, hover_uid=None, hover_end=None, hover_point=None, last_snap="", stop=False)


def stop() -> None:
    """The tool ends (its last message is kept)."""
    STATE.update(running=False, hover_uid=None, hover_end=None, hover_point=None, stop=False)


def request_stop() -> None:
    """Ask the running tool to end (its button, clicked again)."""
    if STATE["running"]:
        STATE["stop"] = True


def reset() -> None:
    """After a file load: no tool, no message."""
    stop()
    STATE["last_snap"] = ""


def set_hover(uid, end, point) -> bool:
    """Record what is under the mouse (see the keys above). Returns True if it changed (the photo needs a
    redraw)."""
    if (uid, end, point) == (STATE["hover_uid"], STATE["hover_end"], STATE["hover_point"]):
        return False
    STATE.update(hover_uid=uid, hover_end=end, hover_point=point)
    return True


def say(message: str) -> None:
    """Show ``message`` on the photo (the overlay's "LinePose line tool — ..." line)."""
    STATE["last_snap"] = message
