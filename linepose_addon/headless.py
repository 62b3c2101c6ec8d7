# SPDX-License-Identifier: GPL-3.0-or-later
"""Plain functions behind the LinePose operators; headless scripts (examples/*.py) call these too.

Nothing here touches the UI: every function takes the scene / photo it works on, raises a specific exception
with a readable message for bad input (``LinePoseError`` and its subclasses for the add-on side, the solver's
``SolverError`` family for the solver side) and changes nothing in that case. Conventions: see
linepose_addon/properties.py and linepose_addon/camera.py.
"""

from __future__ import annotations

import math
import os

import bpy
import numpy as np

from ..solver import SolverError, solve_pose
from . import exif
from .camera import create_or_update_camera
from .properties import LinePoseError, PhotoError, active_photo, image_size, new_uid, photo_intrinsics

__all__ = [
    "LinePoseError",
    "PhotoError",
    "SolverError",
    "active_photo",
    "add_lines_3d_from_edit_mesh",
    "add_photo",
    "add_point_pair",
    "add_point_pair_from_edit_mesh",
    "apply_exif",
    "create_or_update_camera",
    "enabled_pairs",
    "enabled_points",
    "export_pairs",
    "import_pairs",
    "pair_lines",
    "point_values",
    "remove_line_2d",
    "remove_line_3d",
    "remove_photo",
    "remove_point_pair",
    "selected_vertex",
    "set_point_2d",
    "solve_photo",
    "unpair",
]

#: Selected edges whose directions differ by less than this (radians) and share a vertex form one line.
COLLINEAR_ANGLE = math.radians(0.1)


# --- photos -------------------------------------------------------------------------------------------------

def _image_bytes(image) -> bytes | None:
    if image.packed_file is not None:
        return bytes(image.packed_file.data[:262144])
    path = bpy.path.abspath(image.filepath) if image.filepath else ""
    if path and os.path.isfile(path):
        with open(path, "rb") as fh:
            return fh.read(262144)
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


def add_photo(scene, filepath: str | None = None, image=None, name: str | None = None):
    """Add a photo from an image file (loaded, or reused if already loaded) or an existing ``bpy.types.Image``.

    Reads the EXIF focal length when there is one; the new photo becomes the active one. LinePoseError if the
    file is missing or not an image (nothing is added then).
    """
    settings = scene.linepose
    created = None
    if image is None:
        if not filepath:
            raise LinePoseError("No image given: choose an image file or a loaded image")
        path = bpy.path.abspath(filepath)
        if not os.path.isfile(path):
            raise PhotoError(f"Image file not found: {path}")
        existing = {bpy.path.abspath(im.filepath): im for im in bpy.data.images if im.filepath}
        image = existing.get(path)
        if image is None:
            try:
                image = created = bpy.data.images.load(path, check_existing=True)
            except RuntimeError as exc:
                raise PhotoError(f"Cannot load image {path}: {exc}") from None
    w, h = int(image.size[0]), int(image.size[1])
    if w <= 0 or h <= 0:
        what, where = image.name, bpy.path.abspath(image.filepath) if image.filepath else image.name
        if created is not None:
            bpy.data.images.remove(created)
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


# --- 3D lines ------------------------------------------------------------------------------------------------

def _edit_meshes(context):
    layer = getattr(context, "view_layer", None) or context.scene.view_layers[0]
    return [o for o in layer.objects if o.type == 'MESH' and o.mode == 'EDIT']


def _chain_edges(P: np.ndarray, edges: list[tuple[int, int]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Merge selected edges sharing a vertex and collinear (``COLLINEAR_ANGLE``) into lines.

    P: (V, 3) world positions; edges: vertex index pairs. Returns (p1, p2) per line, each (3,).
    """
    edges = [(a, b) for a, b in edges if np.linalg.norm(P[b] - P[a]) > 1e-9]
    parent = list(range(len(edges)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    d = [(P[b] - P[a]) / np.linalg.norm(P[b] - P[a]) for a, b in edges]
    by_vertex: dict[int, list[int]] = {}
    for k, (a, b) in enumerate(edges):
        by_vertex.setdefault(a, []).append(k)
        by_vertex.setdefault(b, []).append(k)
    cos_tol = math.cos(COLLINEAR_ANGLE)
    for ks in by_vertex.values():
        for i in range(len(ks)):
            for j in range(i + 1, len(ks)):
                if abs(float(d[ks[i]] @ d[ks[j]])) >= cos_tol:
                    parent[find(ks[i])] = find(ks[j])
    groups: dict[int, list[int]] = {}
    for k in range(len(edges)):
        groups.setdefault(find(k), []).append(k)

    lines = []
    for ks in sorted(groups.values(), key=lambda g: min(g)):
        verts = sorted({v for k in ks for v in edges[k]})
        Q = P[verts]
        longest = max(ks, key=lambda k: np.linalg.norm(P[edges[k][1]] - P[edges[k][0]]))
        u = d[longest]
        s = (Q - Q[0]) @ u
        a, b = Q[int(np.argmin(s))], Q[int(np.argmax(s))]
        length = float(np.linalg.norm(b - a))
        off = Q - a - np.outer((Q - a) @ u, u)
        if len(ks) > 1 and float(np.max(np.linalg.norm(off, axis=1))) > 1e-4 * length + 1e-7:
            lines.extend((P[edges[k][0]].copy(), P[edges[k][1]].copy()) for k in ks)  # bends: keep edges
        else:
            lines.append((a.copy(), b.copy()))
    return lines


def add_lines_3d_from_edit_mesh(context, photo) -> list[int]:
    """Add the selected edges of the meshes in Edit Mode as 3D lines of ``photo`` (world coordinates).

    A chain of collinear selected edges becomes ONE line. With no edge selected, exactly two selected vertices
    make one line. Lines already present (same endpoints) are not added twice. Returns the new uids.
    LinePoseError if no mesh is in Edit Mode or nothing usable is selected (nothing is added then).
    """
    import bmesh

    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    objs = _edit_meshes(context)
    if not objs:
        raise LinePoseError("No mesh in Edit Mode: select a mesh object, enter Edit Mode and select edges")
    found: list[tuple[np.ndarray, np.ndarray, str]] = []
    loose: list[tuple[np.ndarray, str]] = []
    for obj in objs:
        bm = bmesh.from_edit_mesh(obj.data)
        bm.verts.ensure_lookup_table()
        mw = np.array(obj.matrix_world, dtype=float)
        co = np.array([v.co for v in bm.verts], dtype=float).reshape(-1, 3)
        P = co @ mw[:3, :3].T + mw[:3, 3]
        sel = [(e.verts[0].index, e.verts[1].index) for e in bm.edges if e.select and not e.hide]
        for p1, p2 in _chain_edges(P, sel):
            found.append((p1, p2, obj.name))
        loose.extend((P[v.index], obj.name) for v in bm.verts if v.select and not v.hide)
    if not found:
        if len(loose) != 2:
            raise LinePoseError(f"No edge selected: select mesh edges, or exactly two vertices "
                                f"({len(loose)} vertices selected)")
        (p1, s1), (p2, s2) = loose
        if np.linalg.norm(p2 - p1) <= 1e-9:
            raise LinePoseError("The two selected vertices are at the same place")
        found.append((p1, p2, s1 if s1 == s2 else f"{s1}+{s2}"))

    existing = [(np.array(ln.p1), np.array(ln.p2)) for ln in photo.lines_3d]

    def present(p1, p2):
        for q1, q2 in existing:
            if (np.allclose(p1, q1, atol=1e-6) and np.allclose(p2, q2, atol=1e-6)) or \
               (np.allclose(p1, q2, atol=1e-6) and np.allclose(p2, q1, atol=1e-6)):
                return True
        return False

    uids = []
    for p1, p2, source in found:
        if present(p1, p2):
            continue
        line = photo.lines_3d.add()
        line.uid = new_uid(photo.lines_3d)
        line.p1, line.p2, line.source = p1.tolist(), p2.tolist(), source
        existing.append((p1, p2))
        uids.append(line.uid)
    if uids:
        photo.active_line_3d_index = len(photo.lines_3d) - 1
    return uids


def _index_of(collection, uid: int) -> int:
    for i, item in enumerate(collection):
        if item.uid == uid:
            return i
    return -1


def _remove_line(photo, kind: str, uid: int) -> None:
    """Remove the line ``uid`` of ``photo.lines_<kind>`` (kind "2d" / "3d") and every pair using it."""
    lines = getattr(photo, f"lines_{kind}")
    i = _index_of(lines, uid)
    if i < 0:
        raise LinePoseError(f"No {kind.upper()} line with uid {uid}")
    key = f"line_{kind}_uid"
    for k in reversed(range(len(photo.pairs))):
        if getattr(photo.pairs[k], key) == uid:
            photo.pairs.remove(k)
    lines.remove(i)
    active = f"active_line_{kind}_index"
    setattr(photo, active, min(getattr(photo, active), max(len(lines) - 1, 0)))
    photo.active_pair_index = min(photo.active_pair_index, max(len(photo.pairs) - 1, 0))


def remove_line_3d(photo, uid: int) -> None:
    """Remove a 3D line and every pair using it."""
    _remove_line(photo, "3d", uid)


def remove_line_2d(photo, uid: int) -> None:
    """Remove a 2D line and every pair using it."""
    _remove_line(photo, "2d", uid)


# --- pairs ---------------------------------------------------------------------------------------------------

def pair_lines(photo, uid_2d: int, uid_3d: int) -> int:
    """Pair a 2D line with a 3D line; returns the pair's index (which becomes the active pair).

    A photo line shows one world line, so a 2D line already paired is re-paired (its pair now points to
    ``uid_3d``); one 3D line may be paired with several 2D lines (e.g. an edge interrupted by an occluder).
    """
    if _index_of(photo.lines_2d, uid_2d) < 0:
        raise LinePoseError(f"No 2D line with uid {uid_2d}")
    if _index_of(photo.lines_3d, uid_3d) < 0:
        raise LinePoseError(f"No 3D line with uid {uid_3d}")
    for i, pair in enumerate(photo.pairs):
        if pair.line_2d_uid == uid_2d:
            pair.line_3d_uid = uid_3d
            pair.enabled = True
            pair.residual_px, pair.inlier = 0.0, False
            photo.active_pair_index = i
            return i
    pair = photo.pairs.add()
    pair.line_2d_uid, pair.line_3d_uid, pair.enabled = uid_2d, uid_3d, True
    photo.active_pair_index = len(photo.pairs) - 1
    return photo.active_pair_index


def unpair(photo, index: int | None = None) -> None:
    """Remove a pair (default: the active one); the lines stay."""
    _remove_at(photo, "pairs", "active_pair_index", "pair", index)


def _remove_at(photo, collection: str, active: str, what: str, index: int | None) -> None:
    """Remove item ``index`` (default: the active one) of ``photo.<collection>``; the next one becomes active."""
    items = getattr(photo, collection)
    i = getattr(photo, active) if index is None else index
    if not 0 <= i < len(items):
        raise LinePoseError(f"No {what} at index {i} ({len(items)} {what}s)")
    items.remove(i)
    setattr(photo, active, min(max(i, 0), max(len(items) - 1, 0)))


def enabled_pairs(photo) -> tuple[list[int], np.ndarray, np.ndarray]:
    """(pair indices, lines_2d (N, 2, 2) px, lines_3d (N, 2, 3) world) of the enabled pairs."""
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    idx, a, b = [], [], []
    for i, pair in enumerate(photo.pairs):
        if not pair.enabled:
            continue
        s, w = l2.get(pair.line_2d_uid), l3.get(pair.line_3d_uid)
        if s is None or w is None:
            raise LinePoseError(f"Pair {i + 1} refers to a deleted line: unpair it")
        idx.append(i)
        a.append((tuple(s.p1), tuple(s.p2)))
        b.append((tuple(w.p1), tuple(w.p2)))
    return idx, np.array(a, dtype=float).reshape(-1, 2, 2), np.array(b, dtype=float).reshape(-1, 2, 3)


# --- point pairs ---------------------------------------------------------------------------------------------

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


def _set_point(pt, p2d: list[float], p3d: list[float]) -> None:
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
    _set_point(pt, a, b)
    pt.source, pt.enabled, pt.select = str(source), True, True
    photo.active_point_index = len(photo.points) - 1
    return photo.active_point_index


def selected_vertex(context) -> tuple[np.ndarray, str]:
    """(world position (3,), object name) of the ONE vertex selected in the meshes in Edit Mode (object
    transform applied). LinePoseError, saying what to do, if no mesh is in Edit Mode or not exactly one vertex
    is selected."""
    import bmesh

    objs = _edit_meshes(context)
    if not objs:
        raise LinePoseError("No mesh in Edit Mode: select a mesh, press Tab and select one vertex")
    found = []
    for obj in objs:
        bm = bmesh.from_edit_mesh(obj.data)
        mw = np.array(obj.matrix_world, dtype=float)
        for v in bm.verts:
            if v.select and not v.hide:
                found.append((mw[:3, :3] @ np.array(v.co, dtype=float) + mw[:3, 3], obj.name))
                if len(found) > 1:
                    break
        if len(found) > 1:
            break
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
    _set_point(pt, a, point_values(pt)[1].tolist())


def remove_point_pair(photo, index: int | None = None) -> None:
    """Remove a point pair (default: the active one)."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    _remove_at(photo, "points", "active_point_index", "point pair", index)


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


# --- solving -------------------------------------------------------------------------------------------------

def _finite(x, default=0.0):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return default
    return x if math.isfinite(x) else default


def solve_photo(scene, photo, *, use_last_pose: bool = False, threshold_px: float | None = None,
                method: str = "auto"):
    """Solve the photo's camera from its enabled line and point pairs with ``solver.solve_pose``; returns the
    PoseResult (points count toward the minimum number of pairs, e.g. 3 lines + 1 point).

    Writes the pose, intrinsics, RMS, inliers (lines + points), σ and per-pair / per-point residual and inlier
    flag into the photo (the
    camera object is updated separately, see :func:`create_or_update_camera`). ``use_last_pose`` starts from
    the previous solution. On any error (PhotoError, LinePoseError, SolverError) nothing is changed.
    """
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    K = photo_intrinsics(photo)
    idx, L2, L3 = enabled_pairs(photo)
    pidx, P2, P3 = enabled_points(photo)
    initial = None
    if use_last_pose and photo.solved:
        initial = (np.array(photo.rotation, dtype=float).reshape(3, 3), np.array(photo.translation, dtype=float))
    res = solve_pose(L2, L3, K, initial=initial, robust=True, estimate_focal=bool(photo.estimate_focal),
                     method=method, threshold_px=threshold_px,
                     points_2d=P2 if len(pidx) else None, points_3d=P3 if len(pidx) else None)
    p_res = np.asarray(res.point_residuals_px, dtype=float).ravel()
    p_in = np.asarray(res.point_inliers, dtype=bool).ravel()
    if len(p_res) != len(pidx) or len(p_in) != len(pidx):   # a method that does not use points ("seed")
        from ..solver.geometry import project_points

        p_res = np.linalg.norm(project_points(res.rotation, res.translation, res.intrinsics, P3) - P2, axis=1) \
            if len(pidx) else np.zeros(0)
        thr = 4.0 if threshold_px is None else float(threshold_px)
        p_in = p_res <= thr

    photo.solved = True
    photo.rms_px = _finite(res.rms_px)
    photo.n_inliers = int(np.count_nonzero(res.inliers)) + int(np.count_nonzero(p_in))
    photo.iterations = int(res.iterations)
    photo.method = str(res.method)
    photo.rotation = [float(v) for v in np.asarray(res.rotation, dtype=float).ravel()]
    photo.translation = [float(v) for v in np.asarray(res.translation, dtype=float).ravel()]
    Ki = res.intrinsics
    photo.solved_fx, photo.solved_fy, photo.solved_cx, photo.solved_cy = Ki.fx, Ki.fy, Ki.cx, Ki.cy
    std = res.std or {}
    pos = std.get("position_m")
    ang = std.get("angles_deg")
    photo.std_position = [_finite(v) for v in pos] if pos is not None else (0.0, 0.0, 0.0)
    photo.std_angles = [_finite(v) for v in ang] if ang is not None else (0.0, 0.0, 0.0)
    photo.std_focal = _finite(std.get("focal_px"))
    for pair in photo.pairs:
        pair.residual_px, pair.inlier = 0.0, False
    for k, i in enumerate(idx):
        photo.pairs[i].residual_px = _finite(res.residuals_px[k])
        photo.pairs[i].inlier = bool(res.inliers[k])
    for pt in photo.points:
        pt.residual_px, pt.inlier = 0.0, False
    for k, i in enumerate(pidx):
        photo.points[i].residual_px = _finite(p_res[k])
        photo.points[i].inlier = bool(p_in[k])
    return res


# --- JSON ----------------------------------------------------------------------------------------------------

def import_pairs(scene, photo, path: str):
    """Replace the photo's lines, pairs and point pairs by those of a ``linepose-pairs/1`` file; returns the photo.

    With ``photo=None`` a new photo is added from the file's ``image_path`` (relative paths are taken from the
    JSON file's folder). The image size must match the file's ``width`` x ``height``; the file's intrinsics,
    when present, become the photo's (focal length in pixels, principal point). The file's ``points`` become
    the photo's point pairs (values kept exactly). PairsFileError / LinePoseError on bad input; nothing changes
    then.
    """
    from ..solver.pairs_json import load_pairs

    pf = load_pairs(path)
    K = pf.intrinsics
    if K is not None and abs(K.fx - K.fy) > 1e-9 * K.fx:
        raise LinePoseError(f"{os.path.basename(path)}: fx = {K.fx:g} and fy = {K.fy:g} differ; Blender cameras "
                            "have square pixels, so LinePose needs fx == fy")
    if photo is None:
        if not pf.image_path:
            raise LinePoseError(f"{path} has no image_path: add the photo first, then import")
        img_path = pf.image_path
        if not os.path.isabs(img_path):
            img_path = os.path.join(os.path.dirname(os.path.abspath(path)), img_path)
        if not os.path.isfile(img_path):
            raise PhotoError(f"Image of {os.path.basename(path)} not found: {img_path}")
        w, h = _check_size_file(img_path, pf)
        photo = add_photo(scene, img_path)
    else:
        w, h = image_size(photo)
        if (w, h) != (int(pf.width), int(pf.height)):
            raise LinePoseError(f"{os.path.basename(path)} is for a {pf.width}x{pf.height} image, "
                                f"the photo is {w}x{h}")

    photo.pairs.clear()
    photo.lines_2d.clear()
    photo.lines_3d.clear()
    photo.points.clear()
    for i in range(len(pf.lines_2d)):
        a = photo.lines_2d.add()
        a.uid = i + 1
        a.p1, a.p2 = [float(v) for v in pf.lines_2d[i][0]], [float(v) for v in pf.lines_2d[i][1]]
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
        _set_point(pt, [float(v) for v in pf.points_2d[i]], [float(v) for v in pf.points_3d[i]])
        pt.source, pt.enabled = "import", True
    photo.active_line_2d_index = photo.active_line_3d_index = photo.active_pair_index = 0
    photo.active_point_index = 0
    if K is not None:
        photo.focal_unit = 'PX'
        photo.focal_px = float(K.fx)
        photo.cx, photo.cy = float(K.cx), float(K.cy)
        photo.use_custom_principal_point = abs(K.cx - w / 2.0) > 1e-9 or abs(K.cy - h / 2.0) > 1e-9
    photo.solved = False
    return photo


def _check_size_file(img_path: str, pf) -> tuple[int, int]:
    """Size of the image file by loading it (the caller then adds it as a photo)."""
    img = bpy.data.images.load(img_path, check_existing=True)
    w, h = int(img.size[0]), int(img.size[1])
    if (w, h) != (int(pf.width), int(pf.height)):
        if img.users == 0:
            bpy.data.images.remove(img)
        raise LinePoseError(f"The pairs file is for a {pf.width}x{pf.height} image, {img_path} is {w}x{h}")
    return w, h


def export_pairs(photo, path: str) -> int:
    """Write the photo's enabled line pairs and point pairs as ``linepose-pairs/1`` (with the image path,
    relative to the JSON file's folder when possible, and the intrinsics); returns the number of pairs written
    (lines + points)."""
    from ..solver.pairs_json import PairsFile, dump_pairs

    idx, L2, L3 = enabled_pairs(photo)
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
    pf = PairsFile(width=w, height=h, image_path=image_path, intrinsics=K, lines_2d=L2, lines_3d=L3,
                   points_2d=P2, points_3d=P3)
    dump_pairs(path, pf)
    return len(idx) + len(pidx)
