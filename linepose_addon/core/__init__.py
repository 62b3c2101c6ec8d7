# SPDX-License-Identifier: GPL-3.0-or-later
"""The plain functions behind the operators, one module per concern (``headless.py`` is their front door).

- ``photos``     add / remove photos, read the EXIF focal length into the intrinsics
- ``selection``  THE reader of what is selected in meshes in Edit Mode (world coordinates)
- ``chain``      merge selected edges into straight lines (pure NumPy, no bpy)
- ``lines``      3D lines from the Edit Mode selection, removing 2D / 3D lines with their pairs
- ``pairs``      pairing 2D with 3D lines, the enabled pairs as arrays
- ``points``     point pairs (photo pixel <-> world point), kept in double precision
- ``solving``    solve a photo's camera and write the ``PoseResult`` back into the photo
- ``pairs_io``   import / export ``linepose-pairs/1`` JSON files
- ``items``      uid look-up and removal in a photo's collections (shared by the above)

Scripts and operators import these through :mod:`linepose_addon.headless`. This package imports nothing
itself, so the pure modules (``chain``) load without bpy's data being touched.
"""
