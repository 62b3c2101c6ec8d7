# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool's own undo history (no bpy: it holds opaque, comparable snapshots).

While a mesh is in Edit Mode, Blender's Ctrl+Z restores only the mesh, never scene properties, so line and point
edits made then could not be undone. The tool therefore keeps the state after each of its own edits (a snapshot,
see :func:`linepose_addon.linetool.photo.snapshot`) and, in Edit Mode with the mouse over the photo, Ctrl+Z /
Ctrl+Shift+Z step through them. In Object Mode Blender's global undo is used as usual.
"""


class History:
    """Snapshots after each edit, and the one the photo is at.

    ``History(first)`` starts at the state when the tool started. :meth:`push` records an edit (the redo steps
    beyond the current one are dropped); :meth:`step` goes one back or forward.
    """

    def __init__(self, first):
        self._snaps = [first]
        self._i = 0

    def __len__(self):
        return len(self._snaps)

    @property
    def current(self):
        return self._snaps[self._i]

    def push(self, snap) -> None:
        """The state after an edit."""
        del self._snaps[self._i + 1:]
        self._snaps.append(snap)
        self._i = len(self._snaps) - 1

    def step(self, now, redo: bool):
        """The snapshot one step back (``redo`` False) or forward, to restore; None if there is none.

        ``now`` is the photo's state: if it differs from the current snapshot, the photo was changed from
        elsewhere (a panel, another operator) and the history starts again from ``now``.
        """
        if now != self._snaps[self._i]:
            self._snaps, self._i = [now], 0
        target = self._i + (1 if redo else -1)
        if not 0 <= target < len(self._snaps):
            return None
        self._i = target
        return self._snaps[target]
