# SPDX-License-Identifier: GPL-3.0-or-later
"""Import / export a photo's pairs as ``linepose-pairs`` JSON (the solver's file format, solver/pairs_json.py):
version 1, or 2 when a line has samples or the lens has distortion."""

from __future__ import annotations

import os

import bpy
import numpy as np

from ...solver.pairs_json import PairsFile, dump_pairs, load_pairs
from ..properties import LinePoseError, PhotoError, image_size, photo_intrinsics
from .pairs import enabled_line_samples, set_line_samples
from .photos import add_photo
from .points import enabled_points, store_point


def _check_size_file(img_path: str, pf) -> tuple[int, int]:
    """Size of the image file by loading it (the caller then adds it as a photo)."""
    img = bpy.data.images.load(img_path, check_existing=True)
    w, h = int(img.size[0]), int(img.size[1])
    if (w, h) != (int(pf.width), int(pf.height)):
        if img.users == 0:
            bpy.data.images.remove(img)
        raise LinePoseError(f"The pairs file is for a {pf.width}x{pf.height} image, {img_path} is {w}x{h}")
    return w, h


def _photo_for_file(scene, photo, path: str, pf):
    """(photo, width, height): the given photo if its size matches the file, else (photo=None) a new photo of
    the file's image. LinePoseError / PhotoError (nothing added) when that is not possible."""
    if photo is not None:
        w, h = image_size(photo)
        if (w, h) != (int(pf.width), int(pf.height)):
            raise LinePoseError(f"{os.path.basename(path)} is for a {pf.width}x{pf.height} image, "
                                f"the photo is {w}x{h}")
        return photo, w, h
    if not pf.image_path:
        raise LinePoseError(f"{path} has no image_path: add the photo first, then import")
    img_path = pf.image_path
    if not os.path.isabs(img_path):
        img_path = os.path.join(os.path.dirname(os.path.abspath(path)), img_path)
    if not os.path.isfile(img_path):
        raise PhotoError(f"Image of {os.path.basename(path)} not found: {img_path}")
    w, h = _check_size_file(img_path, pf)
    return add_photo(scene, img_path), w, h


def _replace_pairs(photo, pf) -> None:
    """The photo's lines (with their samples), pairs and point pairs become the file's (uids 1..N, values kept
    exactly)."""
    photo.pairs.clear()
    photo.lines_2d.clear()
    photo.lines_3d.clear()
    photo.points.clear()
    samples = getattr(pf, "samples_2d", None)
    for i in range(len(pf.lines_2d)):
        a = photo.lines_2d.add()
        a.uid = i + 1
        a.p1, a.p2 = [float(v) for v in pf.lines_2d[i][0]], [float(v) for v in pf.lines_2d[i][1]]
        if samples is not None:
            set_line_samples(a, samples[i])
        b = photo.lines_3d.add()
        b.uid = i + 1
        b.p1, b.p2 = [float(v) for v in pf.lines_3d[i][0]], [float(v) for v in pf.lines_3d[i][1]]
        b.source = "import"
        pair = photo.pairs.add()
        pair.line_2d_uid = pair.line_3d_uid = i + 1
        pair.enabled = True
    for i in range(len(pf.points_2d)):
        pt = photo.points.add()
        pt.uid = i + 1
        store_point(pt, [float(v) for v in pf.points_2d[i]], [float(v) for v in pf.points_3d[i]])
        pt.source, pt.enabled = "import", True
    photo.active_line_2d_index = photo.active_line_3d_index = photo.active_pair_index = 0
    photo.active_point_index = 0


def import_pairs(scene, photo, path: str):
    """Replace the photo's lines, pairs and point pairs by those of a ``linepose-pairs`` file; returns the photo.

    With ``photo=None`` a new photo is added from the file's ``image_path`` (relative paths are taken from the
    JSON file's folder). The image size must match the file's ``width`` x ``height``; the file's intrinsics,
    when present, become the photo's (focal length in pixels, principal point, lens distortion k1..k3: a file
    without distortion means a pinhole lens). A line's image points beyond its two ends become its samples.
    The file's ``points`` become the photo's point pairs (values kept exactly). PairsFileError / LinePoseError
    on bad input; nothing changes then.
    """
    pf = load_pairs(path)
    K = pf.intrinsics
    if K is not None and abs(K.fx - K.fy) > 1e-9 * K.fx:
        raise LinePoseError(f"{os.path.basename(path)}: fx = {K.fx:g} and fy = {K.fy:g} differ; Blender cameras "
                            "have square pixels, so LinePose needs fx == fy")
    photo, w, h = _photo_for_file(scene, photo, path, pf)
    _replace_pairs(photo, pf)
    if K is not None:
        photo.focal_unit = 'PX'
        photo.focal_px = float(K.fx)
        photo.cx, photo.cy = float(K.cx), float(K.cy)
        photo.use_custom_principal_point = abs(K.cx - w / 2.0) > 1e-9 or abs(K.cy - h / 2.0) > 1e-9
        photo.k1, photo.k2, photo.k3 = (float(v) for v in K.distortion)
    photo.solved = False
    return photo


def export_pairs(photo, path: str) -> int:
    """Write the photo's enabled line pairs and point pairs as ``linepose-pairs`` (with the image path,
    relative to the JSON file's folder when possible, and the intrinsics as the Intrinsics panel holds them,
    k1..k3 included); a 2D line's samples are its image points. Returns the number of pairs written (lines +
    points)."""
    idx, S2, L3 = enabled_line_samples(photo)
    pidx, P2, P3 = enabled_points(photo)
    w, h = image_size(photo)
    K = photo_intrinsics(photo)
    img = photo.image
    image_path = os.path.normpath(bpy.path.abspath(img.filepath)) if img.filepath else None
    if image_path:  # relative to the JSON file when possible, so the pair of files can be moved together
        try:
            image_path = os.path.relpath(image_path, os.path.dirname(os.path.abspath(path)))
        except ValueError:  # another drive (Windows)
            pass
    L2 = np.array([s[[0, -1]] for s in S2], dtype=float).reshape(-1, 2, 2)
    extra = {"samples_2d": S2} if any(len(s) > 2 for s in S2) else {}
    pf = PairsFile(width=w, height=h, image_path=image_path, intrinsics=K, lines_2d=L2, lines_3d=L3,
                   points_2d=P2, points_3d=P3, **extra)
    dump_pairs(path, pf)
    return len(idx) + len(pidx)
