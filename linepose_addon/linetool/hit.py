# SPDX-License-Identifier: GPL-3.0-or-later
"""What lies under the mouse, in region pixels (pure geometry; no bpy).

Grab radii are in region pixels, so they are the same at every zoom. An endpoint within ``ENDPOINT_HIT_PX``
wins over a line body within ``LINE_HIT_PX``; among endpoints (or among bodies) the nearest wins, and at equal
distance the later one (drawn on top).
"""

ENDPOINT_HIT_PX = 10.0   # grab radius of an endpoint or a point marker, region pixels
LINE_HIT_PX = 6.0        # click distance selecting a line, region pixels
MIN_DRAG_PX = 5.0        # shorter drags are clicks; shorter new lines are dropped


def distance(p, q) -> float:
    """Distance between two region points (x, y)."""
    return ((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2) ** 0.5


def dist_point_segment(p, a, b) -> float:
    """Distance from point ``p`` to the segment ``a``-``b`` (all (x, y)); a degenerate segment is its point."""
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    ll = dx * dx + dy * dy
    t = 0.0 if ll <= 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / ll))
    qx, qy = ax + t * dx, ay + t * dy
    return ((px - qx) ** 2 + (py - qy) ** 2) ** 0.5


def line_under(lines, m):
    """(uid, end) of the line part under the region point ``m``: end 1 / 2 for an endpoint, 0 for the body;
    (None, None) if none. ``lines``: iterable of (uid, a, b) with a, b the endpoints in region pixels."""
    best_uid, best_end, best_d = None, None, ENDPOINT_HIT_PX
    body_uid, body_d = None, LINE_HIT_PX
    for uid, a, b in lines:
        for end, q in ((1, a), (2, b)):
            d = distance(q, m)
            if d <= best_d:
                best_uid, best_end, best_d = uid, end, d
        d = dist_point_segment(m, a, b)
        if d <= body_d:
            body_uid, body_d = uid, d
    if best_uid is not None:
        return best_uid, best_end
    if body_uid is not None:
        return body_uid, 0
    return None, None


def point_under(points, m):
    """uid of the nearest marker within ``ENDPOINT_HIT_PX`` of the region point ``m``, or None.
    ``points``: iterable of (uid, q) with q in region pixels."""
    best, best_d = None, ENDPOINT_HIT_PX
    for uid, q in points:
        d = distance(q, m)
        if d <= best_d:
            best, best_d = uid, d
    return best


def is_drag(press, m) -> bool:
    """True once the mouse has moved at least ``MIN_DRAG_PX`` from where the button went down."""
    return not distance(m, press) < MIN_DRAG_PX

