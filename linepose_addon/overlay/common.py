# SPDX-License-Identifier: GPL-3.0-or-later
"""What both overlays and the panels share: pair numbering and colours (no gpu here)."""

PALETTE = (
    (0.95, 0.55, 0.10), (0.20, 0.75, 0.95), (0.55, 0.90, 0.25), (0.95, 0.35, 0.75),
    (1.00, 0.85, 0.20), (0.55, 0.45, 1.00), (0.20, 0.90, 0.70), (1.00, 0.55, 0.55),
    (0.75, 0.60, 0.35), (0.40, 0.65, 1.00), (0.85, 1.00, 0.45), (0.95, 0.65, 1.00),
)
UNPAIRED = (1.00, 1.00, 1.00)
HALO = (0.0, 0.0, 0.0)
REPROJECTED = (0.10, 1.00, 1.00)
OUTLIER = (1.00, 0.15, 0.15)
ACTIVE = (1.00, 1.00, 1.00)


def line_style(color, *, enabled=True, active=False, emphasised=False, ui=1.0):
    """How a photo line is drawn: [(layer, colour, width px, alpha)], lowest layer first.

    ``color``: the pair's colour, or None for an unpaired line — white on a dark halo twice as wide as the pair
    colours' rim, so it shows on bright photos (white paper, sky) as on dark ones. The active line gets a white
    rim, a hovered / selected one a wider halo; a disabled pair is dimmed.
    """
    core = 2.5 * ui
    if color is None:
        rim = (8.5 if emphasised else 7.5) * ui
        layers = [(1, HALO, rim, 0.9)] if not active else []
        core_style = (3, UNPAIRED, 3.0 * ui, 1.0)
    else:
        rim = (6.5 if emphasised else 5.5) * ui
        layers = [(1, HALO, rim, 0.8)] if not active else []
        core_style = (3, tuple(color[:3]), core, 1.0 if enabled else 0.45)
    if active:
        layers = [(1, HALO, 9.0 * ui, 0.8), (2, ACTIVE, 5.5 * ui, 1.0)]
        if color is None:                  # white on white rim: a dark core keeps the active unpaired line seen
            core_style = (3, HALO, 2.0 * ui, 1.0)
    return layers + [core_style]


def result_style(residual, inlier, enabled):
    """(colour, label) of a reprojected pair after a solve: residual in the reprojection colour, outliers red, a
    disabled pair (it took no part in the solve) "off" in the reprojection colour, never "outlier"."""
    if not enabled:
        return REPROJECTED, "off"
    if inlier:
        return REPROJECTED, f"{residual:.2f} px"
    return OUTLIER, f"{residual:.2f} px outlier"


def pair_color(index):
    """Colour of pair number ``index + 1``."""
    return PALETTE[index % len(PALETTE)]


#: point pair colours: none of them near REPROJECTED (cyan) or OUTLIER (red), so a point and its reprojection
#: never look alike
POINT_PALETTE = (
    (1.00, 0.85, 0.20), (0.55, 0.90, 0.25), (0.95, 0.35, 0.75), (0.95, 0.55, 0.10),
    (0.65, 0.50, 1.00), (0.85, 1.00, 0.45), (0.95, 0.65, 1.00), (0.80, 0.65, 0.40),
)


def point_color(index):
    """Colour of point pair number ``index + 1`` (on the photo and in the 3D Viewport)."""
    return POINT_PALETTE[index % len(POINT_PALETTE)]


def point_label(index):
    """The name shown for point pair ``index``: "P1", "P2", ..."""
    return f"P{index + 1}"


def circle_segments(x, y, r, n=16):
    """A circle of radius ``r`` around (x, y) as ``n`` segments."""
    import math

    pts = [(x + r * math.cos(2 * math.pi * k / n), y + r * math.sin(2 * math.pi * k / n)) for k in range(n)]
    return [(pts[k], pts[(k + 1) % n]) for k in range(n)]


def cross_segments(x, y, r, diagonal=False):
    """A '+' (or an 'x' when ``diagonal``) of half size ``r`` at (x, y) as two segments."""
    if diagonal:
        return [((x - r, y - r), (x + r, y + r)), ((x - r, y + r), (x + r, y - r))]
    return [((x - r, y), (x + r, y)), ((x, y - r), (x, y + r))]


def pair_maps(photo):
    """({line_2d_uid: pair index}, {line_3d_uid: pair index}); the pair number shown is index + 1.

    A line used by several pairs maps to its first one.
    """
    by2, by3 = {}, {}
    for i, pair in enumerate(photo.pairs):
        by2.setdefault(pair.line_2d_uid, i)
        by3.setdefault(pair.line_3d_uid, i)
    return by2, by3


def region_to_image(region, size, x, y):
    """Region pixel (x, y) -> photo pixel (top-left origin, y down). size = (width, height) of the photo.

    The Image Editor's view space is the image's UV space (0..1, v up): x = u * width, y = (1 - v) * height.
    """
    u, v = region.view2d.region_to_view(x, y)
    return u * size[0], (1.0 - v) * size[1]


def image_to_region(region, size, px, py):
    """Photo pixel -> region pixel (not clipped: may lie outside the region)."""
    return region.view2d.view_to_region(px / size[0], 1.0 - py / size[1], clip=False)


def image_to_region_map(region, size):
    """The Image Editor's photo pixel -> region pixel map as a function of (px, py), for many points: the view is
    a zoom and a pan, so two :func:`image_to_region` calls give it exactly."""
    w, h = float(size[0]), float(size[1])
    x0, y0 = image_to_region(region, size, 0.0, 0.0)
    x1, y1 = image_to_region(region, size, w, h)
    sx, sy = (x1 - x0) / w, (y1 - y0) / h
    return lambda px, py: (x0 + sx * px, y0 + sy * py)
