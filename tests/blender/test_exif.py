# SPDX-License-Identifier: GPL-3.0-or-later
"""EXIF focal length (and 35 mm equivalent) from JPEG bytes, and how Add Photo uses it."""

import math
import os
import struct

import bpy
import pytest
from lp_helpers import SAMPLE


def _tiff(endian, focal=None, f35=None, in_ifd0=False):
    """A little TIFF/EXIF block: IFD0 -> Exif IFD with FocalLength (RATIONAL) / FocalLengthIn35mmFilm (SHORT)."""
    e = "<" if endian == "II" else ">"
    head = (b"II*\x00" if endian == "II" else b"MM\x00*") + struct.pack(e + "I", 8)
    tags = []
    if focal is not None:
        tags.append((0x920A, 5, 1, None, struct.pack(e + "II", int(round(focal * 100)), 100)))
    if f35 is not None:
        tags.append((0xA405, 3, 1, struct.pack(e + "HH", f35, 0), None))
    make = (0x010F, 2, 6, None, b"Maker\x00")  # an ASCII tag stored out of line, to skip

    def ifd(entries, start):
        n = len(entries)
        data_off = start + 2 + 12 * n + 4
        body, extra = struct.pack(e + "H", n), b""
        for tag, typ, count, inline, blob in entries:
            if inline is not None:
                body += struct.pack(e + "HHI", tag, typ, count) + inline
            else:
                body += struct.pack(e + "HHII", tag, typ, count, data_off + len(extra))
                extra += blob
        return body + struct.pack(e + "I", 0) + extra

    if in_ifd0:
        return head + ifd([make, *tags], 8)
    ifd0_len = len(ifd([make, (0x8769, 4, 1, b"\0\0\0\0", None)], 8))
    exif_start = 8 + ifd0_len
    ifd0 = ifd([make, (0x8769, 4, 1, struct.pack(e + "I", exif_start), None)], 8)
    return head + ifd0 + ifd(tags, exif_start)


def _jpeg_with_exif(tiff):
    with open(os.path.join(SAMPLE, "photo.jpg"), "rb") as fh:
        jpg = fh.read()
    assert jpg[:2] == b"\xff\xd8"
    app0 = b"\xff\xe0" + struct.pack(">H", 16) + b"JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    app1 = b"\xff\xe1" + struct.pack(">H", 2 + 6 + len(tiff)) + b"Exif\x00\x00" + tiff
    return jpg[:2] + app0 + app1 + jpg[2:]


@pytest.mark.parametrize("endian", ["II", "MM"])
def test_read_focal_both_byte_orders(linepose, endian):
    exif = linepose.linepose_addon.exif
    assert exif.read_focal(_jpeg_with_exif(_tiff(endian, 4.25, 26))) == (4.25, 26.0)
    assert exif.read_focal(_jpeg_with_exif(_tiff(endian, 50.0, None))) == (50.0, None)
    assert exif.read_focal(_jpeg_with_exif(_tiff(endian, None, 28))) == (None, 28.0)
    assert exif.read_focal(_jpeg_with_exif(_tiff(endian, 35.0, 52, in_ifd0=True))) == (35.0, 52.0)


def test_read_focal_garbage_is_none(linepose):
    exif = linepose.linepose_addon.exif
    with open(os.path.join(SAMPLE, "photo.jpg"), "rb") as fh:
        plain = fh.read()
    assert exif.read_focal(plain) == (None, None)  # Blender-rendered JPEG: no EXIF
    assert exif.read_focal(b"") == (None, None)
    assert exif.read_focal(b"\x89PNG\r\n\x1a\n" + b"\0" * 100) == (None, None)
    broken = _jpeg_with_exif(_tiff("II", 4.25, 26))[:60]  # cut inside the EXIF block
    assert exif.read_focal(broken) == (None, None)


def test_sensor_width_from_35mm(linepose):
    exif = linepose.linepose_addon.exif
    # a 3:2 full-frame photo: 36 mm along the long side
    assert math.isclose(exif.sensor_width_from_35mm(50.0, 50.0, 6000, 4000), 36.0, rel_tol=1e-12)
    # a phone: 4.25 mm, 26 mm equivalent, 4:3
    s = exif.sensor_width_from_35mm(4.25, 26.0, 4032, 3024)
    assert 5.5 < s < 6.0


def test_add_photo_uses_exif(scene, tmp_path):
    path = os.path.join(str(tmp_path), "phone.jpg")
    with open(path, "wb") as fh:
        fh.write(_jpeg_with_exif(_tiff("MM", 4.25, 26)))
    assert bpy.ops.linepose.add_photo(filepath=path) == {'FINISHED'}
    photo = scene.linepose.photos[0]
    w, h = photo.image.size
    assert w > 0 and h > 0  # the EXIF block did not break the JPEG
    assert math.isclose(photo.exif_focal_mm, 4.25, rel_tol=1e-6)
    assert math.isclose(photo.exif_focal_35mm, 26.0)
    assert photo.focal_unit == 'MM' and math.isclose(photo.focal_mm, 4.25, rel_tol=1e-6)
    from bl_ext.user_default.linepose.linepose_addon.properties import photo_intrinsics

    K = photo_intrinsics(photo)
    assert math.isclose(K.fx, 26.0 * math.hypot(w, h) / math.hypot(36, 24), rel_tol=1e-5)
