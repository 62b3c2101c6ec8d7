# SPDX-License-Identifier: GPL-3.0-or-later
"""Connected components of a graph given by its edge list, vectorised (no loop over nodes or edges).

Union-find by rounds: every edge hooks the larger of its two roots onto the smaller (``np.minimum.at``), then
the parent pointers are jumped until every node points at its root. Roots only ever move to smaller indices,
so there are no cycles; the number of rounds grows with the logarithm of the components' size.
"""

from __future__ import annotations

import numpy as np

__all__ = ("components",)


def _compress(parent: np.ndarray) -> np.ndarray:
    while True:
        pp = parent[parent]
        if np.array_equal(pp, parent):
            return parent
        parent = pp


def components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Component labels (n,) of the graph with nodes 0..n-1 and edges (a[i], b[i]).

    Labels are 0..k-1, numbered in the order of each component's smallest node.
    """
    parent = np.arange(n, dtype=np.int64)
    a = np.asarray(a, dtype=np.int64).ravel()
    b = np.asarray(b, dtype=np.int64).ravel()
    while len(a):
        ra, rb = parent[a], parent[b]
        lo, hi = np.minimum(ra, rb), np.maximum(ra, rb)
        live = lo != hi
        if not live.any():
            break
        a, b, lo, hi = a[live], b[live], lo[live], hi[live]
        np.minimum.at(parent, hi, lo)
        parent = _compress(parent)
    _, labels = np.unique(parent, return_inverse=True)
    return labels.astype(np.int64)
