# SPDX-License-Identifier: GPL-3.0-or-later
"""Straight edges of a photo and the line pairs they suggest: pure NumPy, no bpy (Blender ships only NumPy).

- ``edges``      sub-pixel edge points of a whole image (Gaussian-derivative gradients, colour structure tensor,
                 non-maximum suppression with parabolic sub-pixel positions)
- ``components`` connected components of a graph given by its edge list (vectorised union-find)
- ``segments``   the detector's driver: edge points grouped into straight segments, in steps:
  ``records``    its options and result (``DetectOptions``, ``Detections``, ranked by strength)
  ``linking``    neighbouring edge points linked into chains
  ``fitting``    total-least-squares lines of labelled points from their moments
  ``splitting``  chains cut until straight (Douglas–Peucker), crossing edges unbent
  ``merging``    straight pieces on one line joined across gaps
  ``ranking``    the record: segments on their lines, short ones dropped, strongest first
  ``samples``    the points along a detection that a 2D line made from it carries
- ``lines3d``    the candidate model edges of a mesh (boundary, sharp, Sharp / Seam marks, material borders),
                 chained into straight 3D lines
- ``visibility`` the pieces of 3D lines a camera sees (depth test against a depth buffer)
- ``matching``   projected visible 3D lines matched with detected segments (angle, distance, overlap)
- ``grow``       the loop: match, solve robustly, match again with a tighter tolerance
- ``align``      a camera placed by hand brought close to the photo first, in two steps:
  ``vanishing``  rotation from vanishing points (minimised by ``nelder_mead``)
  ``translation`` translation from three-line hypotheses and their consensus
  (``align_options``: the tuning both read)
- ``lens``       matching on a photo with a known lens: the detections seen through a pinhole camera

The Blender side (reading photos and meshes, writing detections and suggestions into the photo) is in
``linepose_addon/core/detection.py`` and ``core/suggestion.py``; scripts use ``headless.detect_lines`` /
``headless.suggest_pairs`` / ``headless.auto_pairs``.
Conventions: photo pixels, top-left origin, x right, y down, the centre of the top-left pixel at (0.5, 0.5);
image arrays (H, W) or (H, W, C) with row 0 the TOP row.
"""
