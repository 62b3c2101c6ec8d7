# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool of the Image Editor, apart from its operator (``operators/draw.py``, ``operators/draw_modes.py``).

- :mod:`.state`: what the running tool shows to panels, overlays and the file-load reset (no bpy);
- :mod:`.keys`: which tool action an event asks for, while idle and while dragging (no bpy);
- :mod:`.hit`: what lies under the mouse, in region pixels (no bpy);
- :mod:`.history`: the tool's own undo history of snapshots, used in Edit Mode (no bpy);
- :mod:`.photo`: the tool's reads and edits of a photo (hit tests, selection, delete, snap, live solve,
  snapshots), through :mod:`linepose_addon.headless` wherever it has the function.
"""
