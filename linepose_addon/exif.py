# SPDX-License-Identifier: GPL-3.0-or-later
"""Focal length from a JPEG's EXIF, in pure Python (no bpy, no PIL).

:func:`read_focal` returns ``(focal_mm, focal_35mm)`` from the Exif tags FocalLength (0x920A, RATIONAL) and
FocalLengthIn35mmFilm (0xA405, SHORT); either is None when absent. Anything that is not a readable JPEG/EXIF
gives ``(None, None)``, never an exception.

:func:`sensor_width_from_35mm` turns the 35 mm equivalent into the sensor size along the image's larger side
(the LinePose convention for ``sensor_width_mm``). The 35 mm equivalent is defined on the diagonal (CIPA
DC-008): ``f_px = f35 * hypot(w, h) / hypot(36, 24)``, hence ``sensor = focal_mm * max(w, h) / f_px``. For a
3:2 photo that is exactly the 36 mm width of a full-frame sensor.
"""

from __future__ import annotations

import math
import struct

TAG_EXIF_IFD = 0x8769
TAG_FOCAL_LENGTH = 0x920A
TAG_FOCAL_35MM = 0xA405
_DIAG_35MM = math.hypot(36.0, 24.0)


def read_focal_file(path: str) -> tuple[float | None, float | None]:
    """:func:`read_focal` of the first 256 kB of the file at ``path`` ((None, None) if unreadable)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(262144)
    except OSError:
        return None, None
    return read_focal(data)


def read_focal(data: bytes) -> tuple[float | None, float | None]:
    """(focal_mm, focal_35mm) from JPEG bytes; None for each tag that is missing or unreadable."""
    tiff = _exif_tiff(data)
    if tiff is None:
        return None, None
    try:
        return _focal_from_tiff(tiff)
    except (struct.error, IndexError, ValueError, ZeroDivisionError):
        return None, None


def sensor_width_from_35mm(focal_mm: float, focal_35mm: float, width: int, height: int) -> float:
    """Sensor size (mm) along the larger image side that makes ``focal_mm`` match the 35 mm equivalent."""
    f_px = focal_35mm * math.hypot(width, height) / _DIAG_35MM
    return focal_mm * max(width, height) / f_px


def _exif_tiff(data: bytes) -> bytes | None:
    """The TIFF block of the first APP1 'Exif' segment of a JPEG, or None."""
    if len(data) < 4 or data[:2] != b"\xff\xd8":
        return None
    pos = 2
    n = len(data)
    while pos + 4 <= n:
        if data[pos] != 0xFF:
            return None
        marker = data[pos + 1]
        if marker == 0xFF:  # fill byte
            pos += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:  # markers without a length
            pos += 2
            continue
        if marker in (0xDA, 0xD9):  # start of scan / end of image: no more metadata
            return None
        (length,) = struct.unpack(">H", data[pos + 2:pos + 4])
        if length < 2:
            return None
        seg = data[pos + 4:pos + 2 + length]
        if marker == 0xE1 and seg[:6] == b"Exif\x00\x00":
            return seg[6:]
        pos += 2 + length
    return None


_TYPE_SIZES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 7: 1, 9: 4, 10: 8}


def _focal_from_tiff(tiff: bytes) -> tuple[float | None, float | None]:
    if tiff[:4] == b"II*\x00":
        e = "<"
    elif tiff[:4] == b"MM\x00*":
        e = ">"
    else:
        return None, None
    (ifd0,) = struct.unpack(e + "I", tiff[4:8])
    tags0 = _read_ifd(tiff, ifd0, e)
    found = {}
    found.update({k: v for k, v in tags0.items() if k in (TAG_FOCAL_LENGTH, TAG_FOCAL_35MM)})
    if TAG_EXIF_IFD in tags0:
        found.update(_read_ifd(tiff, int(tags0[TAG_EXIF_IFD]), e))
    focal = found.get(TAG_FOCAL_LENGTH)
    f35 = found.get(TAG_FOCAL_35MM)
    focal = float(focal) if focal is not None and focal > 0 else None
    f35 = float(f35) if f35 is not None and f35 > 0 else None
    return focal, f35


def _read_ifd(tiff: bytes, offset: int, e: str) -> dict[int, float]:
    """Numeric scalar tags of one IFD (first value of each), keyed by tag."""
    if offset <= 0 or offset + 2 > len(tiff):
        return {}
    (count,) = struct.unpack(e + "H", tiff[offset:offset + 2])
    out: dict[int, float] = {}
    for i in range(count):
        p = offset + 2 + 12 * i
        if p + 12 > len(tiff):
            break
        tag, typ, n = struct.unpack(e + "HHI", tiff[p:p + 8])
        size = _TYPE_SIZES.get(typ)
        if size is None or n < 1:
            continue
        if size * n <= 4:
            vp = p + 8
        else:
            (vp,) = struct.unpack(e + "I", tiff[p + 8:p + 12])
        if typ == 3:
            (v,) = struct.unpack(e + "H", tiff[vp:vp + 2])
        elif typ in (4, 9):
            (v,) = struct.unpack(e + ("I" if typ == 4 else "i"), tiff[vp:vp + 4])
        elif typ in (5, 10):
            num, den = struct.unpack(e + ("II" if typ == 5 else "ii"), tiff[vp:vp + 8])
            if den == 0:
                continue
            v = num / den
        elif typ in (1, 7):
            v = tiff[vp]
        else:
            continue
        out[tag] = v
    return out
