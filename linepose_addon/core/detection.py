# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines: the straight edge segments of a photo, stored in the photo (``photo.detections``).

The pixels are read once from the bpy Image (``snapping.image_array``: row 0 = top) and, for an 8-bit sRGB
image, decoded to linear light first: a camera's anti-aliased edge is symmetric in linear light, so its gradient
peak (the sub-pixel edge) is not pulled towards the brighter side. The detector itself is pure NumPy
(``linepose_addon.detect.segments``).
"""

from __future__ import annotations

import numpy as np

from ..detect.segments import Detections, DetectOptions, detect_steps
from ..image_pixels import image_array
from ..jobs import Progress, run_inline
from ..properties import LinePoseError, image_size
from ..texture.colour import srgb_decode


def photo_pixels(photo) -> np.ndarray:
    """(H, W, 3) float32 linear RGB of the photo's image, row 0 = top. PhotoError if it has none / is unreadable."""
    image_size(photo)
    img = photo.image
    a = image_array(img)
    if not getattr(img, "is_float", False) and img.colorspace_settings.name in ("sRGB", "sRGB OETF"):
        # 8-bit values: decode through a table of the 256 levels
        a = _SRGB_TABLE[np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8)]
    return a


_SRGB_TABLE = srgb_decode(np.arange(256) / 255.0).astype(np.float32)


def options_from_settings(settings) -> DetectOptions:
    """``DetectOptions`` from a ``LinePoseDetectSettings`` (or the defaults when None)."""
    if settings is None:
        return DetectOptions()
    return DetectOptions(min_contrast=float(settings.min_contrast), min_length_px=float(settings.min_length_px))


def _check_region(region, w: int, h: int):
    if region is None:
        return None
    try:
        x0, y0, x1, y1 = (float(v) for v in region)
    except (TypeError, ValueError):
        raise LinePoseError(f"Region must be (x0, y0, x1, y1) in pixels, got {region!r}") from None
    x0, x1 = sorted((x0, x1))
    y0, y1 = sorted((y0, y1))
    if x1 - x0 < 3 or y1 - y0 < 3 or x1 <= 0 or y1 <= 0 or x0 >= w or y0 >= h:
        raise LinePoseError(f"Region ({x0:.0f}, {y0:.0f})–({x1:.0f}, {y1:.0f}) px has no part of the {w}x{h} photo")
    return x0, y0, x1, y1


def store_detections(photo, D: Detections) -> None:
    """Replace ``photo.detections`` with ``D`` (strongest first)."""
    photo.detections.clear()
    for i in range(len(D)):
        item = photo.detections.add()
        item.p1, item.p2 = D.p1[i].tolist(), D.p2[i].tolist()
        item.strength, item.contrast = float(D.strength[i]), float(D.contrast[i])
    photo.detect_seconds = float(D.seconds)


def stored_detections(photo) -> Detections:
    """The photo's stored detections as a ``Detections`` record (their edge points are not stored: ``points``
    is empty)."""
    n = len(photo.detections)
    p1 = np.empty(2 * n)
    p2 = np.empty(2 * n)
    st = np.empty(n)
    co = np.empty(n)
    photo.detections.foreach_get("p1", p1)
    photo.detections.foreach_get("p2", p2)
    photo.detections.foreach_get("strength", st)
    photo.detections.foreach_get("contrast", co)
    p1, p2 = p1.reshape(-1, 2), p2.reshape(-1, 2)
    length = np.hypot(*(p2 - p1).T)
    w, h = image_size(photo)
    return Detections(p1, p2, st, co, length, np.zeros(n), np.zeros((0, 2)), np.zeros(n + 1, dtype=np.int64),
                      (h, w))


def detect_lines_steps(photo, *, region=None, options: DetectOptions | None = None, store: bool = True):
    """:func:`detect_lines` as a job (``jobs``): reading the photo, each band of it, grouping the edge points;
    the detections are stored only at the end, so a cancelled job leaves the photo as it was."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    w, h = image_size(photo)
    reg = _check_region(region, w, h)
    yield Progress(0.0, "Reading the photo")
    pixels = photo_pixels(photo)
    steps = detect_steps(pixels, options, region=reg)
    while True:
        try:
            fraction = next(steps)
        except StopIteration as stop:
            D = stop.value
            break
        yield Progress(0.05 + 0.95 * fraction, "Grouping edges" if fraction >= 0.9 else "Finding edges")
    if store:
        store_detections(photo, D)
    return D


def detect_lines(photo, *, region=None, options: DetectOptions | None = None, store: bool = True,
                 progress=None) -> Detections:
    """The straight edge segments of the photo (or of ``region`` (x0, y0, x1, y1) px), strongest first.

    With ``store`` they replace ``photo.detections`` (the overlay and Suggest Pairs read them there). Returns the
    full record, edge points included. ``progress(fraction, message)`` is told each step. PhotoError (nothing
    changed) when the photo has no readable image, LinePoseError for a region outside it.
    """
    return run_inline(detect_lines_steps(photo, region=region, options=options, store=store), progress)


def _segments(photo) -> tuple[np.ndarray, np.ndarray]:
    n = len(photo.detections)
    p1, p2 = np.empty(2 * n), np.empty(2 * n)
    photo.detections.foreach_get("p1", p1)
    photo.detections.foreach_get("p2", p2)
    return p1.reshape(-1, 2), p2.reshape(-1, 2)


def detection_at(photo, p, tol_px: float) -> int | None:
    """Index of the strongest stored detection passing within ``tol_px`` of the photo pixel ``p``, or None."""
    if not len(photo.detections):
        return None
    a, b = _segments(photo)
    q = np.asarray(p, dtype=float).reshape(1, 2)
    d = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    s = np.clip(np.einsum("ij,ij->i", q - a, d) / L2, 0.0, 1.0)
    dist = np.hypot(*(a + s[:, None] * d - q).T)
    near = np.nonzero(dist <= tol_px)[0]
    return int(near[0]) if len(near) else None           # stored strongest first


def detection_along(photo, p1, p2, tol_px: float, max_angle_deg: float = 5.0) -> int | None:
    """Index of the strongest stored detection that the drawn segment p1-p2 follows (both drawn ends within
    ``tol_px`` of its line, directions within ``max_angle_deg``, overlapping it), or None."""
    if not len(photo.detections):
        return None
    a, b = _segments(photo)
    seg = np.array([p1, p2], dtype=float)
    v = seg[1] - seg[0]
    lv = float(np.hypot(*v))
    if lv < 1e-9:
        return None
    d = b - a
    L = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
    u = d / L[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    off = np.maximum(np.abs(np.einsum("ij,ij->i", seg[0] - a, n)), np.abs(np.einsum("ij,ij->i", seg[1] - a, n)))
    par = np.abs(u @ (v / lv)) >= np.cos(np.radians(max_angle_deg))
    t1, t2 = np.einsum("ij,ij->i", seg[0] - a, u), np.einsum("ij,ij->i", seg[1] - a, u)
    overlap = np.minimum(np.maximum(t1, t2), L) - np.maximum(np.minimum(t1, t2), 0.0)
    ok = np.nonzero((off <= tol_px) & par & (overlap > 0.3 * np.minimum(L, lv)))[0]
    return int(ok[0]) if len(ok) else None


def line_from_detection(photo, index: int, p1=None, p2=None):
    """Set a new 2D line on stored detection ``index``: its ends, or the drawn ends ``p1``, ``p2`` moved onto its
    line (the drawn extent kept). Returns (p1, p2) photo pixels."""
    if not 0 <= index < len(photo.detections):
        raise LinePoseError(f"No detected line at index {index} ({len(photo.detections)} detected)")
    det = photo.detections[index]
    a, b = np.array(det.p1, dtype=float), np.array(det.p2, dtype=float)
    if p1 is None or p2 is None:
        return tuple(a), tuple(b)
    u = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
    q1 = a + ((np.asarray(p1, dtype=float) - a) @ u) * u
    q2 = a + ((np.asarray(p2, dtype=float) - a) @ u) * u
    return tuple(q1), tuple(q2)
