# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines: the straight edge segments of a photo, stored in the photo (``photo.detections``).

The pixels are read once from the bpy Image (``image_pixels.image_array``: row 0 = top) and, for an 8-bit sRGB
image, decoded to linear light first: a camera's anti-aliased edge is symmetric in linear light, so its gradient
peak (the sub-pixel edge) is not pulled towards the brighter side. The detector itself is pure NumPy
(``linepose_addon.detect.segments``).

On a photo with lens distortion (``properties.lens_intrinsics``: typed, or the last solve's estimate) the
segments are straight in undistorted pixels and follow the curve in the photo: each stored detection keeps its
ends (photo px) and ``samples`` along the curve (``detect.segments.detection_samples``), which a 2D line made
from it takes over. On a pinhole photo ``samples`` stay empty and the detection is the straight p1-p2. The
click and drag tests (:func:`detection_at`, :func:`detection_along`) and :func:`line_from_detection` work in
the lens's undistorted pixels, where a detection is straight.
"""

from __future__ import annotations

import numpy as np

from ...solver.distortion import distort
from ..detect.lens import undistort_or_keep
from ..detect.segments import Detections, DetectOptions, detect_steps, detection_samples
from ..image_pixels import image_array
from ..jobs import Progress, run_inline
from ..properties import LinePoseError, image_size, lens_intrinsics
from ..texture.colour import srgb_decode
from .pairs import set_line_samples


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
    """Replace ``photo.detections`` with ``D`` (strongest first); grouped through a lens (``D.lens``), each
    keeps its samples along the curve."""
    photo.detections.clear()
    curved = D.lens is not None and len(D.points) > 0
    for i in range(len(D)):
        item = photo.detections.add()
        item.p1, item.p2 = D.p1[i].tolist(), D.p2[i].tolist()
        item.strength, item.contrast = float(D.strength[i]), float(D.contrast[i])
        if curved:
            for q in detection_samples(D, i):
                item.samples.add().co = tuple(q)
    photo.detect_seconds = float(D.seconds)


def sample_lists(D: Detections, stored: bool) -> list[np.ndarray]:
    """The points (M_i, 2) photo px a 2D line made from each detection of ``D`` carries: from a fresh record
    (edge points kept) :func:`detection_samples`, from :func:`stored_detections` the stored samples; the two
    ends where there are none."""
    out = []
    for i in range(len(D)):
        pts = D.samples(i) if stored else detection_samples(D, i)
        out.append(pts if len(pts) >= 2 else np.stack([D.p1[i], D.p2[i]]))
    return out


def _stored_samples(photo) -> tuple[np.ndarray, np.ndarray]:
    """(points (P, 2), offsets (N + 1,)) of the stored detections' samples."""
    counts = np.array([len(d.samples) for d in photo.detections], dtype=np.int64)
    pts = [np.array([tuple(q.co) for q in d.samples], dtype=float).reshape(-1, 2) for d in photo.detections]
    points = np.concatenate(pts) if pts else np.zeros((0, 2))
    return points, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def stored_detections(photo) -> Detections:
    """The photo's stored detections as a ``Detections`` record: ``points`` are their stored samples (none on
    a pinhole photo: the edge points are not stored), ``lens`` the photo's lens when they have samples."""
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
    points, offsets = _stored_samples(photo)
    lens = _lens(photo) if len(points) else None
    return Detections(p1, p2, st, co, length, np.zeros(n), points, offsets, (h, w), lens=lens)


def _lens(photo):
    """The photo's lens (``lens_intrinsics``) when it has distortion, else None (also when its coefficients
    fold the image: then the photo is treated as pinhole here, and the solve reports them)."""
    try:
        K = lens_intrinsics(photo)
    except LinePoseError:
        return None
    return K if K.has_distortion else None


def detect_lines_steps(photo, *, region=None, options: DetectOptions | None = None, store: bool = True):
    """:func:`detect_lines` as a job (``jobs``): reading the photo, each band of it, grouping the edge points;
    the detections are stored only at the end, so a cancelled job leaves the photo as it was."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    w, h = image_size(photo)
    reg = _check_region(region, w, h)
    K = lens_intrinsics(photo)
    yield Progress(0.0, "Reading the photo")
    pixels = photo_pixels(photo)
    steps = detect_steps(pixels, options, region=reg, lens=K if K.has_distortion else None)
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
    changed) when the photo has no readable image, LinePoseError for a region outside it, LensError for
    coefficients that fold the image. On a photo with lens distortion the segments are straight in its
    undistorted pixels (module docstring).
    """
    return run_inline(detect_lines_steps(photo, region=region, options=options, store=store), progress)


def _segments(photo) -> tuple[np.ndarray, np.ndarray]:
    """The stored detections' ends (N, 2), (N, 2) in the undistorted pixels of the photo's lens."""
    n = len(photo.detections)
    p1, p2 = np.empty(2 * n), np.empty(2 * n)
    photo.detections.foreach_get("p1", p1)
    photo.detections.foreach_get("p2", p2)
    return _pinhole(photo, p1.reshape(-1, 2)), _pinhole(photo, p2.reshape(-1, 2))


def _pinhole(photo, uv) -> np.ndarray:
    """Photo pixels (..., 2) in the undistorted pixels of the photo's lens (as given on a pinhole photo)."""
    return undistort_or_keep(_lens(photo), uv)


def detection_at(photo, p, tol_px: float) -> int | None:
    """Index of the strongest stored detection passing within ``tol_px`` of the photo pixel ``p``, or None."""
    if not len(photo.detections):
        return None
    a, b = _segments(photo)
    q = _pinhole(photo, np.asarray(p, dtype=float).reshape(1, 2))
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
    seg = _pinhole(photo, np.array([p1, p2], dtype=float))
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


def line_from_detection(photo, index: int, p1=None, p2=None, *, line=None):
    """A 2D line on stored detection ``index``: its ends, or the drawn ends ``p1``, ``p2`` moved onto it (the
    drawn extent kept). Returns (p1, p2) photo pixels. With ``line`` (a ``LinePoseLine2D``), its ends are set,
    and on a photo with lens distortion its samples too: the detection's samples within the extent, so the
    solver measures the line along the curve."""
    if not 0 <= index < len(photo.detections):
        raise LinePoseError(f"No detected line at index {index} ({len(photo.detections)} detected)")
    pts = detection_line(photo, index, p1, p2)
    if line is not None:
        line.p1, line.p2 = tuple(pts[0]), tuple(pts[-1])
        set_line_samples(line, pts)
    return tuple(pts[0]), tuple(pts[-1])


def detection_line(photo, index: int, p1=None, p2=None) -> np.ndarray:
    """(M, 2) photo px: the points of a 2D line on stored detection ``index`` (:func:`line_from_detection`):
    its ends and samples, or, for drawn ends, those moved onto it (along its straight line in the undistorted
    pixels of the lens) and the samples between them."""
    det = photo.detections[index]
    a, b = np.array(det.p1, dtype=float), np.array(det.p2, dtype=float)
    samples = np.array([tuple(q.co) for q in det.samples], dtype=float).reshape(-1, 2)
    K = _lens(photo) if len(samples) else None
    full = samples if len(samples) >= 2 else np.stack([a, b])
    if p1 is None or p2 is None:
        return full
    if K is None:
        u = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
        q1 = a + ((np.asarray(p1, dtype=float) - a) @ u) * u
        q2 = a + ((np.asarray(p2, dtype=float) - a) @ u) * u
        return np.stack([q1, q2])
    au, bu = _pinhole(photo, np.stack([a, b]))
    u = (bu - au) / max(float(np.hypot(*(bu - au))), 1e-12)
    t1, t2 = (_pinhole(photo, np.array([p1, p2], dtype=float)) - au) @ u
    ts = (_pinhole(photo, full) - au) @ u
    inner = full[(ts > min(t1, t2)) & (ts < max(t1, t2))]
    ends = distort(K, au + np.array([t1, t2])[:, None] * u)
    if t2 < t1:
        inner = inner[::-1]
    return np.concatenate([ends[:1], inner, ends[1:]])
