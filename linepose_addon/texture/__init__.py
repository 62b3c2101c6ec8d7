# SPDX-License-Identifier: GPL-3.0-or-later
"""The parts behind ``projection.py`` (the live projection material) and ``bake.py`` (the texture bake).

- ``raster``     pure NumPy: projecting points, near-plane clipping, depth / coverage rasterisation, depth edges
- ``colour``     pure NumPy: the sRGB transfer functions of the baked PNG
- ``texels``     pure NumPy: the texels of a UV layout as surface points, the margin around the islands
- ``sampling``   pure NumPy: what one photo sees of the texels (the projection node group's terms)
- ``lens``       pure NumPy (and solver.distortion): where a pinhole point lies in the distorted photo, the fold
- ``leveling``   pure NumPy: exposure and colour gains between photos, local (seam) corrections
- ``composite``  pure NumPy: view selection and the blend of several photos at the texels
- ``common``     what every part shares: the errors, ``ProjectionOptions``, the names of the data it leaves
- ``views``      a photo and its camera (``PhotoView``), its world -> clip matrix, its depth map image
- ``nodes``      the shader-node builder: one projection node group per photo, the blend of several
- ``materials``  the projection material on an object and the bookkeeping of its original materials
- ``uv``         the UV map to bake into (Smart UV Project if asked) and its island mask
- ``png``        writing the baked texture (Blender's colour conversion) and the coverage mask as PNG

This package imports nothing itself, so the pure modules load without bpy.
"""
