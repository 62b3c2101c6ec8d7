# SPDX-License-Identifier: GPL-3.0-or-later
"""Which editors show the photo and the camera (linepose_addon/editors.py) without a window: the free part of a
region beside an overlapping sidebar, the fit, and what Look Through / Add Photo say when no editor is open.
In a real window (tests/gui/test_gui_ux.py) the Image Editor and the 3D Viewport are framed for real."""

import importlib
import os

import bpy
import pytest
from lp_helpers import SAMPLE


@pytest.fixture
def editors(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.editors")


def test_free_rect_leaves_out_overlapping_sidebar_toolbar_and_headers(editors):
    win = (100, 50, 800, 600)          # x, y, width, height of the main region in window pixels
    # sidebar drawn over the right 200 px (Region Overlap), toolbar over the left 40, tool header at the top
    others = [('UI', 700, 50, 200, 600), ('TOOLS', 100, 50, 40, 600), ('TOOL_HEADER', 100, 624, 800, 26)]
    r = editors.free_rect(win, others)
    assert (r.x0, r.y0, r.x1, r.y1) == (40, 0, 600, 574)
    # the same regions beside the main region (no overlap) and hidden ones (1 px) leave it whole
    beside = [('UI', 900, 50, 200, 600), ('TOOLS', 60, 50, 40, 600), ('UI', 899, 50, 1, 600)]
    r = editors.free_rect(win, beside)
    assert (r.x0, r.y0, r.x1, r.y1) == (0, 0, 800, 600)
    # a sidebar covering nearly everything: the whole region is used rather than a sliver
    r = editors.free_rect(win, [('UI', 180, 50, 720, 600)])
    assert (r.width, r.height) == (800, 600)


def test_fit_centres_and_fits_with_a_margin(editors):
    free = editors.Rect(40, 0, 600, 574)
    s, (cx, cy) = editors.fit((1280, 960), free, margin=0.04)
    assert (cx, cy) == (320, 287)
    assert 1280 * s <= 560 * 0.92 + 1e-9 and 960 * s <= 574 * 0.92 + 1e-9
    assert max(1280 * s / (560 * 0.92), 960 * s / (574 * 0.92)) == pytest.approx(1.0)


def test_zoom_factor_round_trip(editors):
    for zoom in (-30.0, 0.0, 29.0, 250.0):
        assert editors._zoom_from_factor(editors._zoom_factor(zoom)) == pytest.approx(zoom)


@pytest.fixture
def solved(linepose, scene):
    headless = importlib.import_module(linepose.__name__ + ".linepose_addon.headless")
    photo = headless.add_photo(scene, os.path.join(SAMPLE, "photo.jpg"))
    headless.import_pairs(scene, photo, os.path.join(SAMPLE, "photo_pairs.json"))
    headless.solve_photo(scene, photo)
    headless.create_or_update_camera(scene, photo, make_active=False)
    return photo


def _areas(kind):
    return [a for w in bpy.context.window_manager.windows for a in w.screen.areas if a.type == kind]


def test_look_through_switches_every_3d_viewport_and_says_so(scene, solved, capfd):
    """Point 1: the button makes the window's 3D Viewports look through the camera, whichever editor it was
    clicked in (here: no editor at all), and the report says how many."""
    views = _areas('VIEW_3D')
    assert views, "the test needs the startup file's 3D Viewport"
    for a in views:
        a.spaces.active.region_3d.view_perspective = 'ORTHO'
    scene.camera = None
    capfd.readouterr()
    assert bpy.ops.linepose.look_through() == {'FINISHED'}
    assert scene.camera == solved.camera
    assert all(a.spaces.active.region_3d.view_perspective == 'CAMERA' for a in views)
    out = capfd.readouterr().out
    assert f"Looking through '{solved.camera.name}' in the 3D Viewport" in out


def test_look_through_without_a_3d_viewport_says_why(scene, solved, capfd):
    for a in _areas('VIEW_3D'):
        a.type = 'OUTLINER'
    capfd.readouterr()
    assert bpy.ops.linepose.look_through() == {'FINISHED'}
    assert scene.camera == solved.camera
    assert "no 3D Viewport is open" in capfd.readouterr().out


def test_adding_or_choosing_a_photo_shows_it_in_the_image_editors(scene, capfd):
    """Point 2: Add Photo and a click in the photo list put the photo into the Image Editors (unless pinned);
    the framing beside the sidebar is checked in the real window by tests/gui/test_gui_ux.py."""
    area = _areas('VIEW_3D')[0]
    area.type = 'IMAGE_EDITOR'
    space = area.spaces.active
    capfd.readouterr()
    assert bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo.jpg")) == {'FINISHED'}
    settings = scene.linepose
    assert space.image == settings.photos[0].image
    assert "open an Image Editor" not in capfd.readouterr().out
    assert bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo2.jpg")) == {'FINISHED'}
    assert space.image == settings.photos[1].image
    settings.active_photo_index = 0                      # a click in the photo list
    assert space.image == settings.photos[0].image
    space.use_image_pin = True                           # a pinned editor keeps its image
    settings.active_photo_index = 1
    assert space.image == settings.photos[0].image
    area.type = 'OUTLINER'                               # no Image Editor: the report says where to look
    capfd.readouterr()
    bpy.ops.linepose.add_photo(filepath=os.path.join(SAMPLE, "photo.jpg"))
    assert "open an Image Editor to draw lines on it" in capfd.readouterr().out
