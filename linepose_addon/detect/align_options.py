# SPDX-License-Identifier: GPL-3.0-or-later
"""The tuning of the rough-camera alignment (:func:`.align.align_pose`): both of its steps read it."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ("AlignOptions",)

@dataclass(frozen=True)
class AlignOptions:
    """Tuning of :func:`align_pose`."""

    vp_tolerances_deg: tuple = (4.0, 2.0, 1.0, 0.5)   #: vanishing-point tolerance, coarse to fine
    max_directions: int = 8         #: main 3D directions of the model used
    min_segment_px: float = 20.0    #: shortest segment that votes
    max_evals: int = 120            #: Nelder–Mead evaluations per tolerance
    search_px: float = 300.0        #: how far a segment may be from a model edge's projection, px
    max_angle_deg: float = 3.0      #: largest angle between a candidate segment and the way to its vanishing point
    max_projected_angle_deg: float = 4.0  #: or between a candidate and the piece as projected (second try)
    good_support: float = 0.3       #: a translation explaining this share of the seen edges needs no second try
    restarts: int = 2               #: searches again around the best translation while it explains less
    candidates_per_line: int = 25   #: candidates per model edge (longest and strongest first)
    radius_frac: float = 0.15       #: the translation is searched within this share of the distance per axis
    hypothesis_lines: int = 14      #: the seen model edges with the fewest candidates make the hypotheses
    hypothesis_candidates: int = 5  #: each with its strongest candidates
    hypothesis_min_px: float = 60.0  #: shortest seen model edge that makes hypotheses, px
    max_hypotheses: int = 10000     #: translation hypotheses scored at most (a random share of them beyond)
    hypothesis_finalists: int = 8   #: the best distinct hypotheses judged with the segments' extent
    inlier_px: float = 1.5          #: a candidate explains a piece within this at both ends, px
