# SPDX-License-Identifier: GPL-3.0-or-later
"""What the parts of the texture pipeline share: the errors, the projection's parameters, the names of the data
they leave in the .blend file."""

from __future__ import annotations

from dataclasses import dataclass

from ..properties import LinePoseError

FAR_DEPTH = 60000.0  # depth written where no geometry is seen (fits a half float)
PROP_ORIGINALS = "linepose_original_materials"   # object property: its slots' materials before the projection
PROP_FAKE = "linepose_kept_materials"   # originals we gave a fake user so they survive save/reload
PROP_PROJECTED = "linepose_projection"           # material property: a projection material LinePose made
GROUP_PREFIX = "LinePose Projection"             # node group "<prefix> <photo>"
DEPTH_PREFIX = "LinePose Depth"                  # depth image "<prefix> <photo>"


class ProjectionError(LinePoseError):
    """The projection cannot be built (no camera, no image, not a mesh, ...); the message says why."""


class BakeError(ProjectionError):
    """The bake cannot run as asked (no UV map, bad size, unwritable path, ...); the message says why."""


@dataclass
class ProjectionOptions:
    """Parameters of the visibility test and of the blending weights (see projection.py's docstring)."""

    rel_bias: float = 0.015      # depth test tolerance, fraction of the depth
    abs_bias: float = 0.02       # depth test tolerance, metres
    feather_px: float = 12.0     # seam feathering width in photo pixels (frame border, depth edges)
    edge_rel: float = 0.02       # a depth step above edge_rel·depth + edge_abs between neighbours is an edge
    edge_abs: float = 0.05
    min_cos: float = 0.05        # no photo below this cosine of the view angle
    ramp_cos: float = 0.25       # weights ramp from 0 at min_cos to full at ramp_cos
    power: float = 2.0           # exponent of the resolution-on-surface weight
    sharpness: float = 4.0       # view selection in the bake (composite.py); 1 = the plain blend of the weights
    handover: float = 1 / 128    # the bake's hand-over band between photos, half-width in texture widths (0: none)
