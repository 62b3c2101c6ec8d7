# SPDX-License-Identifier: GPL-3.0-or-later
"""The editors of the open windows that show LinePose's photo and camera (UI only; nothing here in background).

- :func:`show_photo`: every Image Editor of the windows (unless its image is pinned) shows the photo, and those
  that were showing something else are framed: the whole photo fitted into the part of the editor that its
  sidebar and toolbar leave free (Blender's Frame All fits the whole region, also under an overlapping sidebar).
- :func:`look_through`: every 3D Viewport of the windows looks through the camera, framed the same way.

Both take a context for its window manager and return what they changed, so the operators can report it. The
photo is framed at once (the Image Editor's zoom and pan follow from its region's size and the image); the camera
frame is fitted after the next redraw (it is measured on the screen), from a timer (:func:`later`) that leaves the
view alone if it was changed meanwhile (a script or the user framing it their own way keeps that).
"""

from dataclasses import dataclass

import bpy

_OVERLAPPING = {'UI', 'TOOLS', 'TOOL_HEADER', 'HEADER', 'ASSET_SHELF', 'ASSET_SHELF_HEADER'}
FIT_MARGIN = 0.04          # share of the free width / height left around a framed photo or camera frame


@dataclass(frozen=True)
class Rect:
    """A rectangle in pixels: left, bottom, right, top."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self):
        return self.x1 - self.x0

    @property
    def height(self):
        return self.y1 - self.y0

    @property
    def centre(self):
        return 0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1)


def free_rect(window, others) -> Rect:
    """The part of the main region ``window`` (x, y, width, height in window pixels) that the regions ``others``
    [(type, x, y, width, height)] drawn over it leave free, in the main region's own pixels.

    A region overlaps when it lies inside the main region's span (Blender's "Region Overlap"); a sidebar or
    toolbar narrows the free part from its side, a header lowers / raises it. Hidden regions (1 px) are ignored.
    """
    wx, wy, ww, wh = window
    x0, y0, x1, y1 = 0.0, 0.0, float(ww), float(wh)
    for kind, x, y, w, h in others:
        if kind not in _OVERLAPPING or w <= 1 or h <= 1:
            continue
        rx0, ry0, rx1, ry1 = x - wx, y - wy, x - wx + w, y - wy + h
        if rx1 <= 0 or rx0 >= ww or ry1 <= 0 or ry0 >= wh:
            continue                                  # beside the main region, not over it
        if h >= 0.5 * wh:                             # a side bar
            if rx0 + rx1 > ww:                        # on the right half
                x1 = min(x1, rx0)
            else:
                x0 = max(x0, rx1)
        elif ry0 + ry1 > wh:                          # a bar at the top
            y1 = min(y1, ry0)
        else:
            y0 = max(y0, ry1)
    if x1 - x0 < 0.25 * ww or y1 - y0 < 0.25 * wh:    # nearly all covered: use the whole region
        return Rect(0.0, 0.0, float(ww), float(wh))
    return Rect(x0, y0, x1, y1)


def fit(size, free: Rect, margin=FIT_MARGIN):
    """(scale, (cx, cy)) that shows a ``size`` = (w, h) picture whole and centred in ``free``."""
    w, h = size
    s = min(free.width * (1 - 2 * margin) / max(w, 1e-9), free.height * (1 - 2 * margin) / max(h, 1e-9))
    return s, free.centre


def _main_region(area):
    return next((r for r in area.regions if r.type == 'WINDOW'), None)


def area_free_rect(area) -> Rect:
    """:func:`free_rect` of an area's main region."""
    win = _main_region(area)
    others = [(r.type, r.x, r.y, r.width, r.height) for r in area.regions if r.type != 'WINDOW']
    return free_rect((win.x, win.y, win.width, win.height), others)


def _areas(context, kind):
    """(window, area) of every area of type ``kind`` in the open windows (none in background mode)."""
    wm = getattr(context, "window_manager", None)
    for window in (wm.windows if wm is not None else ()):
        for area in window.screen.areas:
            if area.type == kind:
                yield window, area


def later(fn, *args, delay=0.0):
    """Run ``fn(*args)`` after the current event (or ``delay`` s later, after a redraw): the regions then have
    their sizes and views. Errors about editors closed meanwhile are dropped."""
    def run():
        try:
            fn(*args)
        except (ReferenceError, RuntimeError):
            pass
        return None
    bpy.app.timers.register(run, first_interval=delay)


# --- the photo in the Image Editors --------------------------------------------------------------------------

def frame_image(window, area) -> None:
    """Fit the Image Editor's image into the free part of its main region, centred (Frame All, then the zoom and
    pan that keep it out from under the sidebar)."""
    space = area.spaces.active
    region = _main_region(area)
    if space.image is None or region is None or region.width <= 1:
        return
    w, h = space.image.size[:]
    if w <= 0 or h <= 0:
        return
    with bpy.context.temp_override(window=window, screen=window.screen, area=area, region=region):
        bpy.ops.image.view_all(fit_view=True)          # zoom to fit the region, image centred in it
        free = area_free_rect(area)
        zoom, (cx, cy) = fit((w, h), free)
        bpy.ops.image.view_zoom_ratio(ratio=zoom)
        # the view centre is in image pixels from the image centre: move it so the image centre lands on the
        # free part's centre
        dx, dy = cx - region.width / 2.0, cy - region.height / 2.0
        bpy.ops.image.view_pan(offset=(-dx / zoom, -dy / zoom))
    area.tag_redraw()


def show_photo(context, photo, frame=True) -> int:
    """Show the photo's image in every Image Editor of the windows whose image is not pinned; those that showed
    another image (or none) are framed (:func:`frame_image`). Returns how many editors show it now."""
    img = getattr(photo, "image", None)
    if img is None:
        return 0
    shown = 0
    for window, area in _areas(context, 'IMAGE_EDITOR'):
        space = area.spaces.active
        if space.image != img:
            if getattr(space, "use_image_pin", False):
                continue
            space.image = img
            if frame:
                frame_image(window, area)
        shown += 1
    return shown


# --- the camera in the 3D Viewports --------------------------------------------------------------------------

def _frame_corners(scene, cam, region, r3d):
    """The camera frame's corners in region pixels ((4, 2) list) as the view shows them, or None."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    pts = [location_3d_to_region_2d(region, r3d, cam.matrix_world @ v) for v in cam.data.view_frame(scene=scene)]
    return None if any(p is None for p in pts) else [(p[0], p[1]) for p in pts]


def _zoom_factor(zoom):
    """Blender's camera-view zoom (``view_camera_zoom``) as the scale of the frame on the screen (BKE's
    zoom_to_fac: the frame is this many times half the region's size)."""
    return ((2 ** 0.5) + zoom / 50.0) ** 2 / 4.0


def _zoom_from_factor(fac):
    return 50.0 * (2.0 * fac ** 0.5 - 2 ** 0.5)


def _camera_view(r3d):
    return r3d.view_perspective, round(r3d.view_camera_zoom, 4), tuple(round(v, 6) for v in r3d.view_camera_offset)


def frame_camera(window, area, scene, cam) -> None:
    """Centre the camera frame in the 3D Viewport (View → Cameras → Frame Camera Bounds); after the redraw,
    :func:`_fit_camera_frame` fits it into the part of the region its sidebar and toolbar leave free (unless the
    view was changed meanwhile)."""
    region = _main_region(area)
    r3d = area.spaces.active.region_3d
    if region is None or r3d is None or region.width <= 1:
        return
    with bpy.context.temp_override(window=window, screen=window.screen, area=area, region=region):
        bpy.ops.view3d.view_center_camera()
    area.tag_redraw()
    later(_fit_camera_frame, area, scene, cam, _camera_view(r3d), delay=0.15)


def _fit_camera_frame(area, scene, cam, view) -> None:
    """Scale and move the centred camera frame into the free part of the region.

    The frame and the camera's shift scale with the zoom factor about the region's centre while the view offset
    is 0 (as Frame Camera Bounds leaves it); an offset d moves the frame by -2·d·factor·(region size) pixels
    (BKE_camera_params_from_view3d, BKE_camera_params_compute_viewplane).
    """
    region = _main_region(area)
    r3d = area.spaces.active.region_3d
    if region is None or r3d is None or _camera_view(r3d) != view:
        return
    corners = _frame_corners(scene, cam, region, r3d)
    if corners is None:
        return
    xs, ys = [p[0] for p in corners], [p[1] for p in corners]
    fw, fh = max(xs) - min(xs), max(ys) - min(ys)
    if fw <= 1 or fh <= 1:
        return
    s, (tx, ty) = fit((fw, fh), area_free_rect(area))
    fac = _zoom_factor(r3d.view_camera_zoom) * s
    zoom = max(-30.0, min(600.0, _zoom_from_factor(fac)))
    fac = _zoom_factor(zoom)
    s = fac / _zoom_factor(r3d.view_camera_zoom)
    rcx, rcy = region.width / 2.0, region.height / 2.0
    mx = rcx + (0.5 * (max(xs) + min(xs)) - rcx) * s
    my = rcy + (0.5 * (max(ys) + min(ys)) - rcy) * s
    ox, oy = r3d.view_camera_offset
    r3d.view_camera_zoom = zoom
    r3d.view_camera_offset = (ox - (tx - mx) / (2.0 * fac * region.width), oy - (ty - my) / (2.0 * fac * region.height))
    area.tag_redraw()


def look_through(context, cam) -> int:
    """Every 3D Viewport of the windows looks through ``cam`` (the scene camera, or the viewport's own camera
    when it has "Local Camera" on), framed (:func:`frame_camera`). Returns how many viewports do."""
    n = 0
    scene = context.scene
    for window, area in _areas(context, 'VIEW_3D'):
        space = area.spaces.active
        if space.region_3d is None:
            continue
        if getattr(space, "use_local_camera", False):
            space.camera = cam
        space.region_3d.view_perspective = 'CAMERA'
        frame_camera(window, area, scene, cam)
        n += 1
    return n
