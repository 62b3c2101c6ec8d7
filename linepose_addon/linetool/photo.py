# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool's reads and edits of a photo (``LinePosePhoto``; no bpy import, only its data).

Hit tests map the photo's lines and point markers into region pixels (:mod:`.hit` decides); selection makes one
item the only selected and active one; deleting, adding and moving points, solving go through
:mod:`linepose_addon.headless`. :func:`snapshot` / :func:`restore` are what the tool's :mod:`.history` holds.
:func:`bowed_lines` says which paired lines curve on the photo (the solve report and the Solve panel).
"""

import numpy as np

from ...solver import SolverError
from ...solver.distortion import undistort
from .. import headless, snapping
from ..bow import bow_test, bow_text
from ..image_pixels import image_array
from ..overlay.common import image_to_region
from ..properties import LensError, LinePoseError, lens_intrinsics, new_uid, photo_distortion
from . import hit

LIVE_MIN_PAIRS = 4       # live solve waits for this many enabled pairs (lines + points)


# --- what is under the mouse --------------------------------------------------------------------------------

def hit_test(photo, region, size, mx, my):
    """(uid, end) of the 2D line under the region point: end is 1 / 2 for an endpoint, 0 for the line body;
    (None, None) if none. ``size``: (width, height) of the photo."""
    lines = ((ln.uid, image_to_region(region, size, *ln.p1), image_to_region(region, size, *ln.p2))
             for ln in photo.lines_2d)
    return hit.line_under(lines, (mx, my))


def hit_test_point(photo, region, size, mx, my):
    """uid of the point pair whose photo marker is under the region point (within ENDPOINT_HIT_PX), or None."""
    return hit.point_under(((pt.uid, image_to_region(region, size, *pt.p2d)) for pt in photo.points), (mx, my))


# --- lookups and selection ----------------------------------------------------------------------------------

def _uid_index(items, uid):
    for i, item in enumerate(items):
        if item.uid == uid:
            return i
    return -1


def point_index(photo, uid):
    """Index of the point pair ``uid`` in ``photo.points``, or -1."""
    return _uid_index(photo.points, uid)


def line_index(photo, uid):
    """Index of the 2D line ``uid`` in ``photo.lines_2d``, or -1."""
    return _uid_index(photo.lines_2d, uid)


def line_by_uid(photo, uid):
    """The 2D line ``uid``, or None."""
    i = line_index(photo, uid)
    return photo.lines_2d[i] if i >= 0 else None


def point_by_uid(photo, uid):
    """The point pair ``uid``, or None."""
    i = point_index(photo, uid)
    return photo.points[i] if i >= 0 else None


def _select_only(photo, kind, uid):
    """Select only the item ``uid`` of ``photo.<kind>`` ("lines_2d" / "points") and make it the active one;
    everything in the other collection is deselected (uid None: deselect all)."""
    items, active, other = (photo.lines_2d, "active_line_2d_index", photo.points) if kind == "lines_2d" else \
        (photo.points, "active_point_index", photo.lines_2d)
    for i, item in enumerate(items):
        item.select = item.uid == uid
        if item.uid == uid:
            setattr(photo, active, i)
    for item in other:
        item.select = False


def select_point(photo, uid):
    """Make the point pair ``uid`` the only selected item (lines deselected) and the active point pair."""
    _select_only(photo, "points", uid)


def select_line(photo, uid):
    """Make the line with ``uid`` the only selected and the active one (uid None: deselect all, points too)."""
    _select_only(photo, "lines_2d", uid)


# --- edits --------------------------------------------------------------------------------------------------

def new_line(photo, p):
    """A new 2D line of zero length at photo pixel ``p``, selected and active. Returns it."""
    line = photo.lines_2d.add()
    line.uid = new_uid(photo.lines_2d)
    line.p1 = p
    line.p2 = p
    select_line(photo, line.uid)
    return line


def delete_line(photo, uid):
    """Remove a 2D line and the pairs using it (headless.remove_line_2d). Returns the number of pairs removed."""
    if line_index(photo, uid) < 0:
        return 0
    n = sum(1 for p in photo.pairs if p.line_2d_uid == uid)
    headless.remove_line_2d(photo, uid)
    return n


def delete_selected(photo):
    """Remove the selected 2D lines (with their pairs) and point pairs. Returns the status text, or "" if
    nothing was selected (then nothing changes). The active point pair index stays where it was, within the
    remaining ones."""
    sel = [line.uid for line in photo.lines_2d if line.select]
    sel_pts = [i for i, pt in enumerate(photo.points) if pt.select]
    if not sel and not sel_pts:
        return ""
    n_pairs = sum(delete_line(photo, uid) for uid in sel)
    active = photo.active_point_index
    for i in reversed(sel_pts):
        headless.remove_point_pair(photo, i)
    photo.active_point_index = min(active, max(len(photo.points) - 1, 0))
    parts = [f"{len(sel)} line(s)"] if sel else []
    parts += [f"{len(sel_pts)} point pair(s)"] if sel_pts else []
    parts += [f"{n_pairs} pair(s)"] if n_pairs else []
    return "Deleted " + " and ".join(parts)


def move_point(photo, uid, p, size):
    """Move the photo point of point pair ``uid`` to photo pixel ``p``, kept on the photo of ``size``."""
    x, y = p
    headless.set_point_2d(photo, point_index(photo, uid), (min(max(x, 0.0), size[0]), min(max(y, 0.0), size[1])))


def photo_lens(photo):
    """The photo's lens for snapping and the bow checks: a ``solver.Intrinsics`` with the current distortion
    (``properties.lens_intrinsics``), or None for a pinhole lens or coefficients that cannot be used."""
    try:
        K = lens_intrinsics(photo)
    except (LensError, LinePoseError, SolverError):
        return None
    return K if K.has_distortion else None


def snap_result(photo, line):
    """:func:`snapping.snap_on_image` of the line on the photo through the photo's lens (ValueError: no pixels)."""
    return snapping.snap_on_image(photo.image, tuple(line.p1), tuple(line.p2), lens=photo_lens(photo))


def apply_snap(line, res) -> None:
    """A snap result into the line: its ends and samples when it snapped; else the samples are dropped (a line
    kept as drawn is measured by its two ends)."""
    if res.snapped:
        headless.set_line_samples(line, res.samples if res.samples is not None else [res.p1, res.p2])
        line.p1, line.p2 = tuple(res.p1), tuple(res.p2)
    else:
        line.samples.clear()


def snap_line(scene, photo, line, warn=None):
    """Snap a line of ``photo`` to the nearest image edge (through the photo's lens, or along a curve) if
    Scene.linepose.snap_edges; the edge points become the line's samples. Returns the reason text; ``warn(text)``
    is called too when the line was kept as drawn or its edge bows (worth a report). Without snapping the line's
    samples are dropped (it is measured by its ends)."""
    if not scene.linepose.snap_edges or photo.image is None:
        line.samples.clear()
        return ""
    try:
        res = snap_result(photo, line)
    except ValueError as exc:
        return str(exc)
    apply_snap(line, res)
    if res.snapped:
        msg = f"line {line.uid} {res.reason}, moved {max(res.shift_px):.1f} px"
    else:
        msg = f"line {line.uid} kept as drawn: {res.reason}"
    if warn is not None and (not res.snapped or bow_text(res.bow) or "still bows" in res.reason):
        warn(msg)
    return msg


# --- live solve ---------------------------------------------------------------------------------------------

def enabled_pair_count(photo):
    """Enabled line pairs + enabled point pairs (the solver counts both toward its minimum)."""
    return sum(1 for p in photo.pairs if p.enabled) + sum(1 for p in photo.points if p.enabled)


def line_is_paired(photo, uid):
    """True if an enabled pair uses the 2D line ``uid`` (moving it changes the solve)."""
    return any(p.line_2d_uid == uid and p.enabled for p in photo.pairs)


def live_solve(scene, photo):
    """Solve the photo again (live mode). Returns an error text or "" (errors never raise: the user is dragging)."""
    if enabled_pair_count(photo) < LIVE_MIN_PAIRS:
        return f"live solve needs {LIVE_MIN_PAIRS} enabled pairs"
    try:
        headless.solve_photo(scene, photo, use_last_pose=True)
    except (SolverError, LinePoseError, ValueError) as exc:
        return str(exc)
    return ""


# --- lines that curve on the photo ---------------------------------------------------------------------------

_BOWS = {}             # (image, size, line ends, samples, lens) -> bow.Bow | None: values, not identities
_BOWS_MAX = 2048


def _has_lens_distortion(photo) -> bool:
    """True once the photo's lens has distortion coefficients (issue 10: ``k1..k3`` typed, copied or applied, or
    estimated by the last solve): its straight lines are then expected to curve on the photo, and what is checked
    is the bow left once they are undistorted."""
    return any(abs(v) > 0.0 for v in photo_distortion(photo))


def _bow_of(photo, line, lens):
    """The bow of the line: through a lens, of its undistorted samples (or, without samples, of the edge points
    along the curve the lens makes of it); on a pinhole photo, of the edge points along it."""
    samples = headless.line_samples(line)
    if lens is not None and len(samples) >= 5:
        return bow_test(undistort(lens, samples), frame_diagonal_px=float(np.hypot(lens.width, lens.height)))
    try:
        return snapping.edge_bow(image_array(photo.image), tuple(line.p1), tuple(line.p2), lens=lens)
    except ValueError:              # the image has no pixels
        return None


def line_bow(photo, line, compute=True, lens=None):
    """The :class:`..bow.Bow` of the photo edge along the 2D ``line`` (None: no edge points there, or not
    computed yet when ``compute`` is False); ``lens``: the photo's distorting lens (:func:`photo_lens`), the bow
    is then that of the undistorted line. Cached by the image, the line's ends and samples, and the lens."""
    img = photo.image
    key = (img.name_full, tuple(img.size), tuple(round(v, 3) for v in (*line.p1, *line.p2)),
           len(line.samples), None if lens is None else (lens.fx, lens.cx, lens.cy, lens.distortion))
    if key in _BOWS or not compute:
        return _BOWS.get(key)
    bow = _bow_of(photo, line, lens)
    if len(_BOWS) >= _BOWS_MAX:
        _BOWS.pop(next(iter(_BOWS)))
    _BOWS[key] = bow
    return bow


def bowed_lines(photo, compute=True):
    """[(pair number, Bow)] of the enabled pairs whose 2D line bows on the photo (a significant
    :func:`..bow.bow_test`: the lens is not pinhole there), largest bow first. Once the photo's lens has
    distortion coefficients, the bow left once the line is undistorted (its samples, else its edge points): none
    when the coefficients are right. Empty when the photo has no image. ``compute`` False: only lines already
    checked."""
    if photo.image is None or photo.image.size[0] <= 0:
        return []
    lens = photo_lens(photo) if _has_lens_distortion(photo) else None
    if lens is None and _has_lens_distortion(photo):
        return []                   # coefficients that cannot be used: the solve says so
    lines = {ln.uid: ln for ln in photo.lines_2d}
    out = []
    for i, pair in enumerate(photo.pairs):
        line = lines.get(pair.line_2d_uid)
        if not pair.enabled or line is None:
            continue
        bow = line_bow(photo, line, compute, lens)
        if bow is not None and bow.significant:
            out.append((i + 1, bow))
    return sorted(out, key=lambda nb: -abs(nb[1].sagitta_px))


def bow_advice(bowed, can_estimate: bool, undistorted: bool = False) -> str:
    """The solve report's words for :func:`bowed_lines` ("" if none). ``can_estimate``: Estimate Distortion can
    do more than it does now (so the advice points at it); ``undistorted``: the photo's lens already has
    distortion coefficients (the bows are what is left once the lines are undistorted)."""
    if not bowed:
        return ""
    numbers = ", ".join(str(n) for n, _b in sorted(bowed, key=lambda nb: nb[0])[:6]) + (" …" if len(bowed) > 6 else "")
    worst = max(abs(b.sagitta_px) for _n, b in bowed)
    pairs = f"pair{'s' if len(bowed) > 1 else ''} {numbers}"
    if undistorted:
        what = f"the lines of {pairs} still bow up to {worst:.1f} px once undistorted: the distortion is off"
        todo = "set Estimate Distortion (Lens Distortion) to k1 + k2 and solve again"
    else:
        what = f"the lines of {pairs} bow up to {worst:.1f} px: the lens distorts"
        todo = "set Estimate Distortion (Lens Distortion) to k1 and solve again"
    return f"{what}, {todo}" if can_estimate else f"{what}, the pose may be off"


def clear_bows() -> None:
    _BOWS.clear()


# --- snapshots for the tool's history -----------------------------------------------------------------------

_SNAP_COLLECTIONS = ("lines_2d", "pairs", "points")
_SNAP_INDICES = ("active_line_2d_index", "active_pair_index", "active_point_index")


def _item_state(item):
    """(key, value) of every property of a collection item; a collection in it (a 2D line's samples) as a tuple
    of its items' states."""
    out = []
    for prop in item.bl_rna.properties:
        key = prop.identifier
        if key == "rna_type":
            continue
        if prop.type == 'COLLECTION':
            out.append((key, _Items(tuple(_item_state(sub) for sub in getattr(item, key)))))
            continue
        if prop.is_readonly:
            continue
        value = getattr(item, key)
        out.append((key, tuple(value) if getattr(prop, "is_array", False) else value))
    return tuple(out)


class _Items(tuple):
    """The states of the items of a collection inside an item (restored by adding them again)."""


def _set_state(item, state):
    for key, value in state:
        if isinstance(value, _Items):
            coll = getattr(item, key)
            coll.clear()
            for sub in value:
                _set_state(coll.add(), sub)
        else:
            setattr(item, key, value)


def snapshot(photo):
    """The photo's 2D lines, pairs and point pairs (every property) and active indices, as plain values."""
    return (tuple(tuple(_item_state(it) for it in getattr(photo, c)) for c in _SNAP_COLLECTIONS),
            tuple(getattr(photo, k) for k in _SNAP_INDICES))


def restore(photo, snap):
    """Put the photo's 2D lines, pairs and point pairs back to a :func:`snapshot`."""
    items, indices = snap
    for name, states in zip(_SNAP_COLLECTIONS, items):
        coll = getattr(photo, name)
        coll.clear()
        for state in states:
            _set_state(coll.add(), state)
    for key, value in zip(_SNAP_INDICES, indices):
        setattr(photo, key, value)
