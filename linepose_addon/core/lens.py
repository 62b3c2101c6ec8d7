# SPDX-License-Identifier: GPL-3.0-or-later
"""The photo's lens from a Movie Clip's tracking camera (issue 10).

Blender's camera tracker describes a lens with the same POLYNOMIAL model LinePose uses (k1, k2, k3 on
coordinates normalised by the focal length about the principal point), so a clip of the same camera, once
calibrated or solved in the Movie Clip Editor, hands its lens to the photo as it is. Its principal point is in
the clip's pixels (libmv's: centres at whole numbers, rows from the bottom); ``camera.clip_intrinsics`` converts.
"""

from ..camera import clip_intrinsics
from ..properties import LinePoseError, checked_intrinsics, focal_px, image_size


def lens_from_clip(photo, clip, intrinsics: bool = False) -> tuple[float, float, float]:
    """Copy k1, k2, k3 of ``clip``'s tracking camera into the photo (with ``intrinsics`` also its focal length
    in pixels and principal point); returns the coefficients.

    LinePoseError, with nothing changed, when the clip is missing or unreadable, is not the photo's size, uses
    another lens model than Polynomial, or its coefficients fold the photo over inside the frame
    (``properties.LensError``).
    """
    if clip is None:
        raise LinePoseError("No Movie Clip: load the photo (or a clip of the same camera) in the Movie Clip Editor")
    f, cx, cy, k = clip_intrinsics(clip)
    w, h = image_size(photo)
    cw, ch = int(clip.size[0]), int(clip.size[1])
    if (cw, ch) != (w, h):
        raise LinePoseError(f"Movie Clip '{clip.name}' is {cw} x {ch} px, the photo {w} x {h} px: its lens is "
                            "measured on frames of another size")
    if intrinsics:
        checked_intrinsics(photo, w, h, f, f, cx, cy, k)
    else:
        cx0, cy0 = (photo.cx, photo.cy) if photo.use_custom_principal_point else (None, None)
        checked_intrinsics(photo, w, h, focal_px(photo, w, h), None, cx0, cy0, k)
    photo.k1, photo.k2, photo.k3 = k
    if intrinsics:
        photo.focal_unit, photo.focal_px = 'PX', f
        photo.use_custom_principal_point = True
        photo.cx, photo.cy = cx, cy
    return k

