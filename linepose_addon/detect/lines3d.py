# SPDX-License-Identifier: GPL-3.0-or-later
"""The model edges a photo would show, as straight 3D lines (pure NumPy).

A mesh edge is a candidate when it is on the boundary (one face) or non-manifold (three or more), when its two
faces meet at more than ``angle_deg``, when it is marked Sharp or Seam, or when its two faces have different
materials. The flat edges inside a smooth surface are not candidates; ``all_edges`` makes every edge one (the
user's selection, widened). Candidate edges that share a vertex and are collinear are chained into one line
(``core.chain.chain_edges``: a wall corner split into several edges is one line).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.chain import chain_edges

__all__ = ("CandidateOptions", "MeshEdges", "candidate_mask", "candidate_lines", "edge_faces")


@dataclass(frozen=True)
class CandidateOptions:
    """Which mesh edges are candidates (see the module docstring)."""

    angle_deg: float = 30.0        #: edges whose faces meet at more than this
    use_sharp: bool = True         #: edges marked Sharp
    use_seam: bool = True          #: edges marked Seam
    use_materials: bool = True     #: edges between faces of different materials
    all_edges: bool = False        #: every edge


@dataclass(frozen=True)
class MeshEdges:
    """One mesh in world coordinates, as the candidate test needs it.

    positions (V, 3) world; edges (E, 2) vertex rows; loop_edge, loop_face (Lp,): the edge and the face of each
    face corner (loop); face_normals (F, 3) world (unit); face_material (F,) int; sharp, seam (E,) bool;
    selected (E,) bool or None (only these edges are considered when given); name: the object's name.
    """

    name: str
    positions: np.ndarray
    edges: np.ndarray
    loop_edge: np.ndarray
    loop_face: np.ndarray
    face_normals: np.ndarray
    face_material: np.ndarray
    sharp: np.ndarray
    seam: np.ndarray
    selected: np.ndarray | None = None


def edge_faces(loop_edge: np.ndarray, loop_face: np.ndarray, n_edges: int) -> tuple[np.ndarray, np.ndarray,
                                                                                      np.ndarray]:
    """(count (E,), first face (E,), second face (E,)) of the faces around each edge (−1 where missing)."""
    le = np.asarray(loop_edge, dtype=np.int64)
    lf = np.asarray(loop_face, dtype=np.int64)
    count = np.bincount(le, minlength=n_edges)
    order = np.lexsort((lf, le))
    le, lf = le[order], lf[order]
    start = np.searchsorted(le, np.arange(n_edges))
    f0 = np.where(count >= 1, lf[np.minimum(start, len(lf) - 1)] if len(lf) else -1, -1)
    f1 = np.where(count >= 2, lf[np.minimum(start + 1, len(lf) - 1)] if len(lf) else -1, -1)
    return count, f0, f1


def candidate_mask(mesh: MeshEdges, opts: CandidateOptions | None = None) -> np.ndarray:
    """(E,) bool: the mesh's candidate edges (see the module docstring)."""
    opts = opts or CandidateOptions()
    n = len(mesh.edges)
    if opts.all_edges:
        mask = np.ones(n, dtype=bool)
    else:
        count, f0, f1 = edge_faces(mesh.loop_edge, mesh.loop_face, n)
        two = count == 2
        mask = count != 2
        if n and len(mesh.face_normals):
            n0 = mesh.face_normals[np.maximum(f0, 0)]
            n1 = mesh.face_normals[np.maximum(f1, 0)]
            cos = np.einsum("ij,ij->i", n0, n1)
            mask |= two & (cos < np.cos(np.radians(opts.angle_deg)))
            if opts.use_materials:
                mask |= two & (mesh.face_material[np.maximum(f0, 0)] != mesh.face_material[np.maximum(f1, 0)])
        if opts.use_sharp:
            mask |= np.asarray(mesh.sharp, dtype=bool)
        if opts.use_seam:
            mask |= np.asarray(mesh.seam, dtype=bool)
    if mesh.selected is not None:
        mask &= np.asarray(mesh.selected, dtype=bool)
    return mask


def candidate_lines(meshes, opts: CandidateOptions | None = None) -> tuple[np.ndarray, list[str]]:
    """(lines (L, 2, 3) world, source object name per line) of the candidate edges of ``meshes``, chained."""
    lines, names = [], []
    for mesh in meshes:
        edges = np.asarray(mesh.edges, dtype=np.int64)[candidate_mask(mesh, opts)]
        for p1, p2 in chain_edges(mesh.positions, edges.tolist()):
            lines.append((p1, p2))
            names.append(mesh.name)
    return np.array(lines, dtype=float).reshape(-1, 2, 3), names
