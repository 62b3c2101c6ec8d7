# SPDX-License-Identifier: GPL-3.0-or-later
"""What is selected in the meshes in Edit Mode, in world coordinates: the one reader of the edit-mesh selection.

3D lines (``lines.add_lines_3d_from_edit_mesh``), point pairs (``points.selected_vertex``) and the
"Pair with Selected Edge" operator all read the selection here, so they agree on what counts: visible (not
hidden) selected vertices and edges of every mesh object in Edit Mode in the view layer, with the object's
transform applied.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeshSelection:
    """The selection of one mesh object in Edit Mode.

    ``positions`` (V, 3): world positions of the vertices the selection uses (the selected vertices first, in
    mesh order, then any other end of a selected edge); ``vertices`` (S,): rows of ``positions`` that are
    selected vertices; ``edges`` (E, 2): rows of ``positions`` at the two ends of each selected edge.
    """

    name: str
    positions: np.ndarray
    vertices: np.ndarray
    edges: np.ndarray

    @property
    def points(self) -> np.ndarray:
        """(S, 3) world positions of the selected vertices."""
        return self.positions[self.vertices]


def edit_mesh_objects(context) -> list:
    """The mesh objects in Edit Mode in the context's view layer (the scene's first one without a view layer)."""
    layer = getattr(context, "view_layer", None) or context.scene.view_layers[0]
    return [o for o in layer.objects if o.type == 'MESH' and o.mode == 'EDIT']


def _read(obj) -> MeshSelection:
    import bmesh

    bm = bmesh.from_edit_mesh(obj.data)
    verts = [v for v in bm.verts if v.select and not v.hide]
    edges = [e for e in bm.edges if e.select and not e.hide]
    row: dict = {}  # BMVert -> row of positions
    for v in verts:
        row[v] = len(row)
    for e in edges:
        for v in e.verts:
            row.setdefault(v, len(row))
    co = np.array([v.co for v in row], dtype=float).reshape(-1, 3)
    mw = np.array(obj.matrix_world, dtype=float)
    return MeshSelection(name=obj.name, positions=co @ mw[:3, :3].T + mw[:3, 3],
                         vertices=np.arange(len(verts), dtype=np.int64),
                         edges=np.array([(row[e.verts[0]], row[e.verts[1]]) for e in edges],
                                        dtype=np.int64).reshape(-1, 2))


def read_selection(context) -> list[MeshSelection]:
    """The selection of every mesh object in Edit Mode (see :func:`edit_mesh_objects`), one per object."""
    return [_read(obj) for obj in edit_mesh_objects(context)]


def selected_points(context) -> np.ndarray:
    """(M, 3) world positions of the selected vertices of all meshes in Edit Mode."""
    pts = [s.points for s in read_selection(context)]
    return np.concatenate(pts) if pts else np.zeros((0, 3))
