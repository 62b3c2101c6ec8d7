# SPDX-License-Identifier: GPL-3.0-or-later
"""Merge selected mesh edges into straight lines (pure NumPy: no bpy).

Edges that share a vertex and whose directions differ by less than ``COLLINEAR_ANGLE`` form one chain; a chain
whose vertices all lie on one line (within 1e-4 of its length) becomes ONE line from its first to its last
vertex along that line. A chain that bends (e.g. many almost-collinear edges drifting off) keeps its edges.
"""

from __future__ import annotations

import math

import numpy as np

#: Selected edges whose directions differ by less than this (radians) and share a vertex form one line.
COLLINEAR_ANGLE = math.radians(0.1)


def _collinear_groups(edges: list[tuple[int, int]], d: list[np.ndarray]) -> list[list[int]]:
    """Edge indices grouped by union-find over shared, collinear vertices; groups ordered by first edge."""
    parent = list(range(len(edges)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    by_vertex: dict[int, list[int]] = {}
    for k, (a, b) in enumerate(edges):
        by_vertex.setdefault(a, []).append(k)
        by_vertex.setdefault(b, []).append(k)
    cos_tol = math.cos(COLLINEAR_ANGLE)
    for ks in by_vertex.values():
        for i in range(len(ks)):
            for j in range(i + 1, len(ks)):
                if abs(float(d[ks[i]] @ d[ks[j]])) >= cos_tol:
                    parent[find(ks[i])] = find(ks[j])
    groups: dict[int, list[int]] = {}
    for k in range(len(edges)):
        groups.setdefault(find(k), []).append(k)
    return sorted(groups.values(), key=min)


def chain_edges(P: np.ndarray, edges: list[tuple[int, int]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Merge edges sharing a vertex and collinear (``COLLINEAR_ANGLE``) into lines.

    Args:
        P: (V, 3) vertex positions.
        edges: vertex index pairs (rows of ``P``); zero-length edges are ignored.

    Returns:
        (p1 (3,), p2 (3,)) per line (copies), in the order of each line's first edge.
    """
    P = np.asarray(P, dtype=float)
    edges = [(a, b) for a, b in edges if np.linalg.norm(P[b] - P[a]) > 1e-9]
    d = [(P[b] - P[a]) / np.linalg.norm(P[b] - P[a]) for a, b in edges]
    lines = []
    for ks in _collinear_groups(edges, d):
        verts = sorted({v for k in ks for v in edges[k]})
        Q = P[verts]
        longest = max(ks, key=lambda k: np.linalg.norm(P[edges[k][1]] - P[edges[k][0]]))
        u = d[longest]
        s = (Q - Q[0]) @ u
        a, b = Q[int(np.argmin(s))], Q[int(np.argmax(s))]
        length = float(np.linalg.norm(b - a))
        off = Q - a - np.outer((Q - a) @ u, u)
        if len(ks) > 1 and float(np.max(np.linalg.norm(off, axis=1))) > 1e-4 * length + 1e-7:
            lines.extend((P[edges[k][0]].copy(), P[edges[k][1]].copy()) for k in ks)  # bends: keep edges
        else:
            lines.append((a.copy(), b.copy()))
    return lines
