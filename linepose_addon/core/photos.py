# SPDX-License-Identifier: GPL-3.0-or-later
"""Photos: add one from a file or a loaded image (reading its EXIF focal length), remove one."""

from __future__ import annotations

import os

import bpy

from .. import exif
from ..properties import LinePoseError, PhotoError, image_size

_EXIF_BYTES = 262144  # the first 256 kB hold the EXIF block (as in exif.read_focal_file)


def _image_bytes(image) -> bytes | None:
    if image.packed_file is not None:
        return bytes(image.packed_file.data[:_EXIF_BYTES])
    path = bpy.path.abspath(image.filepath) if image.filepath else ""
    if path and os.path.isfile(path):
        with open(path, "rb") as fh:
            return fh.read(_EXIF_BYTES)
    return None


def apply_exif(photo) -> bool:
    """Read the photo's EXIF focal length (pure Python) into ``exif_focal_mm`` / ``exif_focal_35mm`` and, when
    present, into the intrinsics (mm; sensor width from the 35 mm equivalent). True if a focal length was found."""
    data = _image_bytes(photo.image)
    focal, f35 = exif.read_focal(data) if data else (None, None)
    photo.exif_focal_mm = focal or 0.0
    photo.exif_focal_35mm = f35 or 0.0
    if focal is None and f35 is None:
        return False
    w, h = image_size(photo)
    photo.focal_unit = 'MM'
    if focal is not None and f35 is not None:
        photo.focal_mm = focal
        photo.sensor_width_mm = exif.sensor_width_from_35mm(focal, f35, w, h)
    elif f35 is not None:
        photo.focal_mm = f35
        photo.sensor_width_mm = exif.sensor_width_from_35mm(f35, f35, w, h)
    else:
        photo.focal_mm = focal
    return True


def _load_image(filepath: str | None):
    """(image, True if it was loaded now) for an image file; an image already loaded from it is reused."""
    if not filepath:
        raise LinePoseError("No image given: choose an image file or a loaded image")
    path = bpy.path.abspath(filepath)
    if not os.path.isfile(path):
        raise PhotoError(f"Image file not found: {path}")
    existing = {bpy.path.abspath(im.filepath): im for im in bpy.data.images if im.filepath}
    image = existing.get(path)
    if image is not None:
        return image, False
    try:
        return bpy.data.images.load(path, check_existing=True), True
    except RuntimeError as exc:
        raise PhotoError(f"Cannot load image {path}: {exc}") from None


def add_photo(scene, filepath: str | None = None, image=None, name: str | None = None):
    """Add a photo from an image file (loaded, or reused if already loaded) or an existing ``bpy.types.Image``.

    Reads the EXIF focal length when there is one; the new photo becomes the active one. LinePoseError if the
    file is missing or not an image (nothing is added then).
    """
    settings = scene.linepose
    created = False
    if image is None:
        image, created = _load_image(filepath)
    w, h = int(image.size[0]), int(image.size[1])
    if w <= 0 or h <= 0:
        what, where = image.name, bpy.path.abspath(image.filepath) if image.filepath else image.name
        if created:
            bpy.data.images.remove(image)
        raise PhotoError(f"Image '{what}' has no pixels (missing on disk or not an image): {where}")
    photo = settings.photos.add()
    photo.name = name or image.name
    photo.image = image
    photo.cx, photo.cy = w / 2.0, h / 2.0
    apply_exif(photo)
    settings.active_photo_index = len(settings.photos) - 1
    return photo


def remove_photo(scene, index: int | None = None) -> None:
    """Remove a photo (default: the active one) with its lines and pairs; its camera object is kept."""
    settings = scene.linepose
    i = settings.active_photo_index if index is None else index
    if not 0 <= i < len(settings.photos):
        raise LinePoseError(f"No photo at index {i} ({len(settings.photos)} photos)")
    settings.photos.remove(i)
    settings.active_photo_index = min(max(i - 1, 0), max(len(settings.photos) - 1, 0))
