# SPDX-License-Identifier: GPL-3.0-or-later
"""Edge chaining (linepose_addon/core/chain.py, pure NumPy): selected edges -> straight lines.

Random polylines along known lines (edges in random order and direction, noise edges in other directions)
against the lines they were made from; bends, crossings, drift, zero-length and disjoint collinear edges.
Imported through the installed extension (the ``linepose`` fixture).
"""

import importlib
import math

import numpy as np
import pytest


@pytest.fixture(scope="module")
def chain(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.core.chain")


def _as_set(lines, decimals=9):
    """Lines as a set of unordered endpoint pairs (rounded)."""
    return {tuple(sorted((tuple(np.round(a, decimals)), tuple(np.round(b, decimals))))) for a, b in lines}


def test_random_chains_become_one_line_each(chain):
    rng = np.random.default_rng(1)
    P, edges, want = [], [], []
    for _ in range(6):                                   # 6 lines, 2-7 collinear edges each
        o, d = rng.normal(size=3) * 5, rng.normal(size=3)
        d /= np.linalg.norm(d)
        s = np.sort(rng.uniform(-3, 3, size=rng.integers(3, 9)))
        base = len(P)
        P.extend(o + si * d for si in s)
        edges.extend((base + i, base + i + 1) for i in range(len(s) - 1))
        want.append((o + s[0] * d, o + s[-1] * d))
    base = len(P)
    for _ in range(4):                                   # noise edges from chain vertices, off any line
        P.append(P[rng.integers(base)] + rng.normal(size=3))
        edges.append((int(rng.integers(base)), len(P) - 1))
    P = np.array(P)
    noise = [(P[a], P[b]) for a, b in edges[-4:]]
    order = rng.permutation(len(edges))
    shuffled = [edges[k] if rng.random() < 0.5 else edges[k][::-1] for k in order]
    got = chain.chain_edges(P, shuffled)
    assert _as_set(got) == _as_set(want + noise)
    assert len(got) == len(want) + len(noise)


def test_lines_come_in_the_order_of_their_first_edge(chain):
    P = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0, 2, 0]], float)
    got = chain.chain_edges(P, [(3, 4), (1, 2), (0, 3), (0, 1)])
    # (3,4) + (0,3) along y, then (1,2) + (0,1) along x
    assert _as_set(got[:1]) == _as_set([(P[0], P[4])]) and _as_set(got[1:]) == _as_set([(P[0], P[2])])


def test_bend_crossing_zero_length_and_disjoint(chain):
    P = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0],            # 0-1-2 straight, 2-3 bends
                  [1, -1, 0], [1, 1, 0],                                  # 4-1-5 crosses at 1
                  [5, 0, 0], [6, 0, 0],                                   # collinear with 0-2, not touching
                  [6, 0, 0]], float)                                     # 8 = 7: a zero-length edge
    got = chain.chain_edges(P, [(0, 1), (1, 2), (2, 3), (4, 1), (1, 5), (6, 7), (7, 8)])
    assert _as_set(got) == _as_set([(P[0], P[2]), (P[2], P[3]), (P[4], P[5]), (P[6], P[7])])
    assert chain.chain_edges(P, []) == []
    assert chain.chain_edges(P, [(7, 8)]) == []


def test_collinear_tolerance_and_drift(chain):
    ang = chain.COLLINEAR_ANGLE
    assert math.isclose(ang, math.radians(0.1))

    def polyline(turn, n):
        """n unit edges, each turning by ``turn`` radians in the xy plane from the previous one."""
        pts = [np.zeros(3)]
        for k in range(n):
            pts.append(pts[-1] + [math.cos(k * turn), math.sin(k * turn), 0.0])
        return np.array(pts), [(k, k + 1) for k in range(n)]

    P, e = polyline(0.1 * ang, 2)          # within the tolerance and straight to 1e-4 of the length: one line
    got = chain.chain_edges(P, e)
    assert len(got) == 1 and _as_set(got) == _as_set([(P[0], P[2])])
    P, e = polyline(2.0 * ang, 2)          # beyond the tolerance: two lines
    assert len(chain.chain_edges(P, e)) == 2
    P, e = polyline(0.9 * ang, 40)         # each step within the tolerance, but the chain drifts off a line:
    got = chain.chain_edges(P, e)          # its edges are kept as they are
    assert _as_set(got) == _as_set([(P[k], P[k + 1]) for k in range(40)])
