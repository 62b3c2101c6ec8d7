# SPDX-License-Identifier: GPL-3.0-or-later
"""The photo's lens (issue 10): set from values (scripts) or from a Movie Clip's tracking camera.

Blender's camera tracker describes a lens with the same POLYNOMIAL model LinePose uses (k1, k2, k3 on
coordinates normalised by the focal length about the principal point), so a clip of the same camera, once
calibrated or solved in the Movie Clip Editor, hands its lens to the photo as it is. Its principal point is in
the clip's pixels (libmv's: centres at whole numbers, rows from the bottom); ``camera.clip_intrinsics`` converts.
"""

import math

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
        photo.k1, photo.k2, photo.k3 = k
    else:
        set_lens(photo, k)
    if intrinsics:
        photo.focal_unit, photo.focal_px = 'PX', f
        photo.use_custom_principal_point = True
        photo.cx, photo.cy = cx, cy
    return k



#: ``set_lens``'s ``estimate`` (the solver's names) -> LinePosePhoto.estimate_distortion
ESTIMATE_ITEMS = {None: 'NONE', "none": 'NONE', "k1": 'K1', "k1k2": 'K1K2'}


def set_lens(photo, distortion=None, estimate: str | None = None) -> tuple[float, float, float]:
    """Set the photo's lens: ``distortion`` = (k1[, k2[, k3]]) (missing ones 0; None keeps the photo's) and
    ``estimate`` = None / "none" | "k1" | "k1k2" (Estimate Distortion; None keeps the photo's). Returns the
    photo's (k1, k2, k3).

    LinePoseError, with nothing changed: more than 3 coefficients, a value that is not a finite number, an
    unknown ``estimate``, or coefficients that fold the photo over inside the frame (``LensError``).
    """
    if estimate is not None and estimate not in ESTIMATE_ITEMS:
        raise LinePoseError(f"estimate must be one of none, k1, k1k2, got {estimate!r}")
    k = (photo.k1, photo.k2, photo.k3)
    if distortion is not None:
        vals = list(distortion)
        if not 1 <= len(vals) <= 3:
            raise LinePoseError(f"distortion takes 1 to 3 coefficients (k1, k2, k3), got {len(vals)}")
        try:
            vals = [float(v) for v in vals]
        except (TypeError, ValueError):
            raise LinePoseError(f"distortion coefficients must be numbers, got {distortion!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise LinePoseError(f"distortion coefficients must be finite, got {vals}")
        k = tuple(vals + [0.0] * (3 - len(vals)))
        w, h = image_size(photo)
        cx, cy = (photo.cx, photo.cy) if photo.use_custom_principal_point else (None, None)
        checked_intrinsics(photo, w, h, focal_px(photo, w, h), None, cx, cy, k)
    photo.k1, photo.k2, photo.k3 = k
    if estimate is not None:
        photo.estimate_distortion = ESTIMATE_ITEMS[estimate]
    return k


def lens_summary(photo) -> str:
    """The last solve's lens in words, "k1 -0.26377 ± 0.00091, k2 0.01000" (± for the estimated coefficients;
    the zero ones left out); "" for a pinhole lens."""
    k = (photo.solved_k1, photo.solved_k2, photo.solved_k3)
    sd = (photo.std_k1, photo.std_k2, photo.std_k3)
    return ", ".join(f"{n} {v:.5f}" + (f" ± {s:.5f}" if s > 0 else "")
                     for n, v, s in zip(("k1", "k2", "k3"), k, sd, strict=True) if v or s)
