# SPDX-License-Identifier: GPL-3.0-or-later
"""The line tool's reads and edits of a photo (``LinePosePhoto``; no bpy import, only its data).

Hit tests map the photo's lines and point markers into region pixels (:mod:`.hit` decides); selection makes one
item the only selected and active one; deleting, adding and moving points, solving go through
:mod:`linepose_addon.headless`. :func:`snapshot` / :func:`restore` are what the tool's :mod:`.history` holds.
:func:`bowed_lines` says which paired lines curve on the photo (the solve report and the Solve panel).
"""

from ...solver import SolverError
from .. import headless, snapping
from ..overlay.common import image_to_region
from ..properties import LinePoseError, new_uid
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


def snap_line(scene, photo, line, warn=None):
    """Snap a line of ``photo`` to the nearest image edge if Scene.linepose.snap_edges. Returns the reason text;
    ``warn(text)`` is called too when the line was kept as drawn or its edge bows (worth a report)."""
    if not scene.linepose.snap_edges or photo.image is None:
        return ""
    try:
        res = snapping.snap_on_image(photo.image, tuple(line.p1), tuple(line.p2))
    except ValueError as exc:
        return str(exc)
    if res.snapped:
        line.p1 = tuple(res.p1)
        line.p2 = tuple(res.p2)
        msg = f"line {line.uid} {res.reason}, moved {max(res.shift_px):.1f} px"
    else:
        msg = f"line {line.uid} kept as drawn: {res.reason}"
    if warn is not None and (not res.snapped or snapping.bow_text(res.bow)):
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

_BOWS = {}             # (image name, size, line ends) -> snapping.Bow | None: values, not object identities
_BOWS_MAX = 2048


def _has_lens_distortion(photo) -> bool:
    """True once the photo's lens has distortion coefficients (issue 10: ``k1..k3`` typed or applied, or
    ``solved_k1..k3`` estimated by the last solve): its straight lines are then expected to curve on the photo
    (the check would need the undistorted points)."""
    names = ("k1", "k2", "k3") + (("solved_k1", "solved_k2", "solved_k3") if getattr(photo, "solved", False) else ())
    return any(abs(getattr(photo, k, 0.0)) > 0.0 for k in names)


def line_bow(photo, line, compute=True):
    """The :class:`snapping.Bow` of the photo edge along the 2D ``line`` (None: no edge points there, or not
    computed yet when ``compute`` is False). Cached by the image and the line's ends."""
    img = photo.image
    key = (img.name_full, tuple(img.size), tuple(round(v, 3) for v in (*line.p1, *line.p2)))
    if key in _BOWS or not compute:
        return _BOWS.get(key)
    try:
        bow = snapping.edge_bow(snapping.image_array(img), tuple(line.p1), tuple(line.p2))
    except ValueError:              # the image has no pixels
        bow = None
    if len(_BOWS) >= _BOWS_MAX:
        _BOWS.pop(next(iter(_BOWS)))
    _BOWS[key] = bow
    return bow


def bowed_lines(photo, compute=True):
    """[(pair number, Bow)] of the enabled pairs whose 2D line bows on the photo (a significant
    :func:`snapping.bow_test`: the lens is not pinhole there), largest bow first. Empty when the photo has no
    image or its lens already has distortion coefficients. ``compute`` False: only lines already checked."""
    if photo.image is None or photo.image.size[0] <= 0 or _has_lens_distortion(photo):
        return []
    lines = {ln.uid: ln for ln in photo.lines_2d}
    out = []
    for i, pair in enumerate(photo.pairs):
        line = lines.get(pair.line_2d_uid)
        if not pair.enabled or line is None:
            continue
        bow = line_bow(photo, line, compute)
        if bow is not None and bow.significant:
            out.append((i + 1, bow))
    return sorted(out, key=lambda nb: -abs(nb[1].sagitta_px))


def bow_advice(bowed, can_estimate: bool) -> str:
    """The solve report's words for :func:`bowed_lines` ("" if none). ``can_estimate``: the photo can estimate
    its lens distortion (issue 10)."""
    if not bowed:
        return ""
    numbers = ", ".join(str(n) for n, _b in sorted(bowed, key=lambda nb: nb[0])[:6]) + (" …" if len(bowed) > 6 else "")
    worst = max(abs(b.sagitta_px) for _n, b in bowed)
    what = f"the lines of pair{'s' if len(bowed) > 1 else ''} {numbers} bow up to {worst:.1f} px: the lens distorts"
    if can_estimate:
        return f"{what}, estimate its distortion and solve again"
    return f"{what}, the pose may be off"


def clear_bows() -> None:
    _BOWS.clear()


# --- snapshots for the tool's history -----------------------------------------------------------------------

_SNAP_COLLECTIONS = ("lines_2d", "pairs", "points")
_SNAP_INDICES = ("active_line_2d_index", "active_pair_index", "active_point_index")


def _item_state(item):
    out = []
    for prop in item.bl_rna.properties:
        key = prop.identifier
        if key in ("rna_type",) or prop.is_readonly:
            continue
        value = getattr(item, key)
        out.append((key, tuple(value) if getattr(prop, "is_array", False) else value))
    return tuple(out)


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
            it = coll.add()
            for key, value in state:
                setattr(it, key, value)
    for key, value in zip(_SNAP_INDICES, indices):
        setattr(photo, key, value)
