# SPDX-License-Identifier: GPL-3.0-or-later
"""Straight edges of a photo and the line pairs they suggest: pure NumPy, no bpy (Blender ships only NumPy).

- ``edges``      sub-pixel edge points of a whole image (Gaussian-derivative gradients, colour structure tensor,
                 non-maximum suppression with parabolic sub-pixel positions)
- ``components`` connected components of a graph given by its edge list (vectorised union-find)
- ``segments``   edge points grouped into straight segments (``Detections``, ranked by strength), their samples
- ``lines3d``    the candidate model edges of a mesh (boundary, sharp, Sharp / Seam marks, material borders),
                 chained into straight 3D lines
- ``visibility`` the pieces of 3D lines a camera sees (depth test against a depth buffer)
- ``matching``   projected visible 3D lines matched with detected segments (angle, distance, overlap)
- ``grow``       the loop: match, solve robustly, match again with a tighter tolerance
- ``align``      a camera placed by hand brought close to the photo first (rotation from vanishing points,
                 translation from three-line hypotheses)

The Blender side (reading photos and meshes, writing detections and suggestions into the photo) is in
``linepose_addon/core/detection.py`` and ``core/suggestion.py``; scripts use ``headless.detect_lines`` /
``headless.suggest_pairs`` / ``headless.auto_pairs``.
Conventions: photo pixels, top-left origin, x right, y down, the centre of the top-left pixel at (0.5, 0.5);
image arrays (H, W) or (H, W, C) with row 0 the TOP row.
"""
