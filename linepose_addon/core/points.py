# SPDX-License-Identifier: GPL-3.0-or-later
"""Point pairs: a photo position (px) and a world point (m), e.g. the one vertex selected in Edit Mode.

The properties are single precision; each point pair also keeps the double values it was set from (``exact``)
and :func:`point_values` returns those while the stored values still round to them.
"""

from __future__ import annotations

import math

import numpy as np

from ..properties import LinePoseError, image_size, new_uid
from .items import remove_at
from .selection import edit_mesh_objects, read_selection


def _vec(values, n: int, what: str) -> list[float]:
    try:
        v = [float(x) for x in values]
    except (TypeError, ValueError):
        raise LinePoseError(f"{what} must be {n} numbers, got {values!r}") from None
    if len(v) != n:
        raise LinePoseError(f"{what} must be {n} numbers, got {len(v)}")
    if not all(math.isfinite(x) for x in v):
        raise LinePoseError(f"{what} must be finite, got {v}")
    return v


def _check_on_photo(photo, p2d: list[float]) -> None:
    w, h = image_size(photo)
    if not (0.0 <= p2d[0] <= w and 0.0 <= p2d[1] <= h):
        raise LinePoseError(f"Photo point ({p2d[0]:.1f}, {p2d[1]:.1f}) px is outside the {w}x{h} photo")


def store_point(pt, p2d: list[float], p3d: list[float]) -> None:
    """Set a point pair's ``p2d`` / ``p3d`` and remember their double values in ``exact``."""
    pt.p2d, pt.p3d = p2d, p3d
    pt.exact = " ".join(repr(float(v)) for v in (*p2d, *p3d))


def point_values(pt) -> tuple[np.ndarray, np.ndarray]:
    """(p2d (2,), p3d (3,)) of a point pair in double precision: for each of the two, the value it was set from
    while the stored single-precision ``p2d`` / ``p3d`` still rounds to it, else the stored value (edited since)."""
    a = np.array(pt.p2d, dtype=float)
    b = np.array(pt.p3d, dtype=float)
    try:
        ex = np.array([float(v) for v in pt.exact.split()], dtype=float)
    except ValueError:
        return a, b
    if ex.shape != (5,):
        return a, b
    if np.array_equal(ex[:2].astype(np.float32), a.astype(np.float32)):   # each part on its own: moving the
        a = ex[:2].copy()                                                    # photo point keeps the world one
    if np.array_equal(ex[2:].astype(np.float32), b.astype(np.float32)):
        b = ex[2:].copy()
    return a, b


def add_point_pair(photo, p2d, p3d, source: str = "") -> int:
    """Add a point pair: ``p2d`` (2,) photo pixels (top-left origin, y down, on the photo), ``p3d`` (3,) world
    metres. Returns its index (it becomes the active, selected point pair). LinePoseError for non-finite values
    or a photo point outside the image; nothing is added then."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    a = _vec(p2d, 2, "Photo point")
    b = _vec(p3d, 3, "World point")
    _check_on_photo(photo, a)
    for other in photo.points:
        other.select = False
    pt = photo.points.add()
    pt.uid = new_uid(photo.points)
    store_point(pt, a, b)
    pt.source, pt.enabled, pt.select = str(source), True, True
    photo.active_point_index = len(photo.points) - 1
    return photo.active_point_index


def selected_vertex(context) -> tuple[np.ndarray, str]:
    """(world position (3,), object name) of the ONE vertex selected in the meshes in Edit Mode (object
    transform applied). LinePoseError, saying what to do, if no mesh is in Edit Mode or not exactly one vertex
    is selected."""
    if not edit_mesh_objects(context):
        raise LinePoseError("No mesh in Edit Mode: select a mesh, press Tab and select one vertex")
    found = [(p, sel.name) for sel in read_selection(context) for p in sel.points]
    if len(found) != 1:
        what = "no vertex" if not found else "more than one vertex"
        raise LinePoseError(f"Select exactly one mesh vertex in Edit Mode for a point pair ({what} selected)")
    return found[0]


def add_point_pair_from_edit_mesh(context, photo, p2d) -> int:
    """A point pair from the single vertex selected in Edit Mode (world coordinates) and the photo position
    ``p2d`` (px). Returns its index. LinePoseError (nothing added) if not exactly one vertex is selected."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    a = _vec(p2d, 2, "Photo point")
    _check_on_photo(photo, a)
    X, source = selected_vertex(context)
    return add_point_pair(photo, a, X.tolist(), source)


def set_point_2d(photo, index: int, p2d) -> None:
    """Move the photo point of point pair ``index`` (px); the last solve's residual of it is then stale."""
    if not 0 <= index < len(photo.points):
        raise LinePoseError(f"No point pair at index {index} ({len(photo.points)} point pairs)")
    a = _vec(p2d, 2, "Photo point")
    _check_on_photo(photo, a)
    pt = photo.points[index]
    store_point(pt, a, point_values(pt)[1].tolist())


def remove_point_pair(photo, index: int | None = None) -> None:
    """Remove a point pair (default: the active one)."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    remove_at(photo, "points", "active_point_index", "point pair", index)


def enabled_points(photo) -> tuple[list[int], np.ndarray, np.ndarray]:
    """(point pair indices, points_2d (M, 2) px, points_3d (M, 3) world) of the enabled point pairs."""
    idx, a, b = [], [], []
    for i, pt in enumerate(photo.points):
        if pt.enabled:
            p2, p3 = point_values(pt)
            idx.append(i)
            a.append(p2)
            b.append(p3)
    return idx, np.array(a, dtype=float).reshape(-1, 2), np.array(b, dtype=float).reshape(-1, 3)
