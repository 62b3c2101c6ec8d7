# SPDX-License-Identifier: GPL-3.0-or-later
"""A rough camera brought close to the photo before any pair is matched (pure NumPy).

A camera placed by hand can be several degrees and a tenth of its distance off: the model's edges then land tens
of pixels from their images, among the many parallel edges of a textured facade, where matching by distance
fails. :func:`align_pose` corrects the pose in two steps that each use what does not repeat:

1. **Rotation from vanishing points** (:mod:`.vanishing`): the rotation that makes the detected segments point
   at the vanishing points of the model's main edge directions; it needs no correspondence at all.
2. **Translation from three lines** (:mod:`.translation`): with R known, three model edges and the segments
   they may be seen as fix t linearly; hypotheses of three are scored by the edges they explain. If the best
   explains less than ``good_support`` of the seen edges, the search is tried again with candidates parallel to
   the edges as projected, and again around the best so far (``restarts``); the better result is kept.

The options are :class:`~.align_options.AlignOptions`; the names of the steps are importable from here too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...solver import Intrinsics
from .align_options import AlignOptions
from .records import Detections
from .translation import translation_search
from .vanishing import main_directions, rotation_from_vanishing_points
from .visibility import VisibleLines

__all__ = ("AlignOptions", "AlignResult", "align_pose", "main_directions", "rotation_from_vanishing_points",
           "translation_search")


@dataclass(frozen=True)
class AlignResult:
    """rotation, translation: the aligned pose; vp_score: the rotation step's score (share of the segments'
    length pointing at a vanishing point); support: the share of the seen model edges' length the best
    translation hypothesis explains; hypotheses: how many were scored; line (k,), segment (k,): the 3D lines
    and segments it explains (one per seen piece), the pairs a first solve can start from."""

    rotation: np.ndarray
    translation: np.ndarray
    vp_score: float
    support: float
    hypotheses: int
    line: np.ndarray
    segment: np.ndarray


def align_pose(D: Detections, lines_3d: np.ndarray, V: VisibleLines, K: Intrinsics, R, t,
               opts: AlignOptions | None = None) -> AlignResult:
    """Correct the rough pose (R, t): rotation from vanishing points, then translation from the seen model
    pieces ``V`` of ``lines_3d`` (see the module docstring). The camera centre is kept while the rotation
    moves."""
    opts = opts or AlignOptions()
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    A, B = L3[V.line, 0], L3[V.line, 1]
    ends = np.stack([A + V.s0[:, None] * (B - A), A + V.s1[:, None] * (B - A)], axis=1)
    dirs = main_directions(ends, V.length, opts.max_directions)
    C = -R.T @ t
    R1, vp = rotation_from_vanishing_points(D, dirs, K, R, opts)
    radius = opts.radius_frac * float(np.median(np.linalg.norm(ends.reshape(-1, 3) - C, axis=1)))
    best, start = None, -R1 @ C
    for _attempt in range(opts.restarts + 1):
        for vanishing in (True, False):     # two ways of choosing the candidates; the better-supported wins
            found = translation_search(D, ends, R1, start, K, radius, opts, vanishing)
            if best is None or found.support > best.support:
                best = found
            if best.support >= opts.good_support:
                break
        if best.support >= opts.good_support:
            break
        start = best.translation            # search again around the best so far: other candidates rank first
    return AlignResult(R1, best.translation, vp, best.support, best.hypotheses, V.line[best.pieces], best.segments)
