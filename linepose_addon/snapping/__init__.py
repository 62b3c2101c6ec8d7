# SPDX-License-Identifier: GPL-3.0-or-later
"""Sub-pixel edge snapping for drawn 2D segments (pure NumPy; no bpy import), straight or through a lens.

Conventions (the project's, see DEVELOPERS.md): pixel coordinates have their origin at the top-left corner of
the image, x right, y down; the centre of the top-left pixel is (0.5, 0.5). Image arrays handled here are
``(H, W)`` gray or ``(H, W, C)`` colour float arrays whose row 0 is the TOP row of the image (Blender stores
``Image.pixels`` bottom row first; :func:`..image_pixels.image_array` flips it once and caches the result).

The method, one part per module:

- :mod:`.band`: the edge points in a band around the drawn segment (sub-pixel, Canny / Devernay, colour edges by
  the structure tensor) and the lens warp: the frame in which a world edge is straight.
- :mod:`.straight`: the strongest straight edge among them (RANSAC, then a Tukey-weighted total-least-squares
  line), the drawn endpoints projected onto it; the segment as drawn, with the reason, when there is no clear edge.
- :mod:`.curve`: an edge that bows, followed along its curve (a lens not known yet).
- :mod:`.samples`: the samples a snapped line keeps of its edge points (``SnapResult.samples``), which the solver
  measures the line by (issue 10).
- :mod:`.segment`: :func:`refine_segment`, which chooses among them; :mod:`.result`: :class:`SnapResult`.
- :mod:`.line_bow`: :func:`edge_bow`, the bow of the edge along a line already drawn.

Curvature (:mod:`..bow`, its own module): a straight edge seen through a lens that is not pinhole curves. The
edge points near the fitted line are tested for a bow (:func:`..bow.bow_near_line`); a significant one goes into
``SnapResult.bow``, which the solve report repeats: the pose of a pinhole camera cannot fit such lines (see
:func:`edge_bow` for a line already drawn).
"""

from .line_bow import edge_bow
from .result import SnapResult
from .samples import edge_samples
from .segment import refine_segment, snap_on_image

__all__ = ("SnapResult", "edge_bow", "edge_samples", "refine_segment", "snap_on_image")
