# SPDX-License-Identifier: GPL-3.0-or-later
"""3D lines from the Edit Mode selection (world coordinates), and removing 2D / 3D lines with their pairs."""

from __future__ import annotations

import numpy as np

from ..properties import LinePoseError, new_uid
from .chain import chain_edges
from .items import index_of
from .selection import edit_mesh_objects, read_selection


def _lines_from_selection(context) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """(p1, p2, source) of the lines the Edit Mode selection makes: the collinear chains of selected edges,
    else the line through exactly two selected vertices. LinePoseError if there is none."""
    if not edit_mesh_objects(context):
        raise LinePoseError("No mesh in Edit Mode: select a mesh object, enter Edit Mode and select edges")
    found, loose = [], []
    for sel in read_selection(context):
        found.extend((p1, p2, sel.name) for p1, p2 in chain_edges(sel.positions, sel.edges.tolist()))
        loose.extend((p, sel.name) for p in sel.points)
    if found:
        return found
    if len(loose) != 2:
        raise LinePoseError(f"No edge selected: select mesh edges, or exactly two vertices "
                            f"({len(loose)} vertices selected)")
    (p1, s1), (p2, s2) = loose
    if np.linalg.norm(p2 - p1) <= 1e-9:
        raise LinePoseError("The two selected vertices are at the same place")
    return [(p1, p2, s1 if s1 == s2 else f"{s1}+{s2}")]


def _same_line(p1, p2, q1, q2) -> bool:
    return ((np.allclose(p1, q1, atol=1e-6) and np.allclose(p2, q2, atol=1e-6))
            or (np.allclose(p1, q2, atol=1e-6) and np.allclose(p2, q1, atol=1e-6)))


def add_lines_3d_from_edit_mesh(context, photo) -> list[int]:
    """Add the selected edges of the meshes in Edit Mode as 3D lines of ``photo`` (world coordinates).

    A chain of collinear selected edges becomes ONE line. With no edge selected, exactly two selected vertices
    make one line. Lines already present (same endpoints) are not added twice. Returns the new uids.
    LinePoseError if no mesh is in Edit Mode or nothing usable is selected (nothing is added then).
    """
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    found = _lines_from_selection(context)
    existing = [(np.array(ln.p1), np.array(ln.p2)) for ln in photo.lines_3d]
    uids = []
    for p1, p2, source in found:
        if any(_same_line(p1, p2, q1, q2) for q1, q2 in existing):
            continue
        line = photo.lines_3d.add()
        line.uid = new_uid(photo.lines_3d)
        line.p1, line.p2, line.source = p1.tolist(), p2.tolist(), source
        existing.append((p1, p2))
        uids.append(line.uid)
    if uids:
        photo.active_line_3d_index = len(photo.lines_3d) - 1
    return uids


def _remove_line(photo, kind: str, uid: int) -> None:
    """Remove the line ``uid`` of ``photo.lines_<kind>`` (kind "2d" / "3d") and every pair using it."""
    lines = getattr(photo, f"lines_{kind}")
    i = index_of(lines, uid)
    if i < 0:
        raise LinePoseError(f"No {kind.upper()} line with uid {uid}")
    key = f"line_{kind}_uid"
    for k in reversed(range(len(photo.pairs))):
        if getattr(photo.pairs[k], key) == uid:
            photo.pairs.remove(k)
    lines.remove(i)
    active = f"active_line_{kind}_index"
    setattr(photo, active, min(getattr(photo, active), max(len(lines) - 1, 0)))
    photo.active_pair_index = min(photo.active_pair_index, max(len(photo.pairs) - 1, 0))


def remove_line_3d(photo, uid: int) -> None:
    """Remove a 3D line and every pair using it."""
    _remove_line(photo, "3d", uid)


def remove_line_2d(photo, uid: int) -> None:
    """Remove a 2D line and every pair using it."""
    _remove_line(photo, "2d", uid)
