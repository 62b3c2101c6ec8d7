# SPDX-License-Identifier: GPL-3.0-or-later
"""What the blender-gui scripts of tests/gui share: areas / regions / context overrides, a step runner, and the
pointer helpers that find and click sidebar buttons and drive the file browser.

Steps run one after the other from timers (the UI draws and real X input arrives in between); an exception in
a step is printed (the pytest side fails on any "Traceback" in the console) and the finish step runs anyway.
The pointer helpers are generators (``yield`` seconds to wait: the script's runner waits, the UI runs).

Button positions are not exposed to Python, so they are found the way a person's pointer would: the pointer
hovers over points of the sidebar and Ctrl+C copies the Python command of the button under it
(``bpy.ops.linepose.solve()``); Ctrl+Shift+C over a checkbox copies its data path.
"""

import os
import re
import traceback

import bpy
import gui

_LOG = [print]          # recorder() sets the script's log here
RETRIES = []            # clicks that had to be repeated (press)


def recorder(tag, out, steps):
    """(log, shot) for a script: log(msg) prints "<tag>: msg" and appends it to ``steps``; shot(name) saves a
    numbered screenshot of the whole screen in ``out`` and logs it."""
    import os

    def log(msg):
        print(f"{tag}:", msg, flush=True)
        steps.append(msg)

    _LOG[0] = log

    def shot(name):
        path = os.path.join(out, f"{len(steps):02d}_{name}.png")
        gui.shot(path)
        log(f"screenshot {os.path.basename(path)}")

    return log, shot


def install_and_load_sample(zip_path, sample_dir, log):
    """Install the built extension zip for real and replace the startup meshes by the sample model's objects."""
    import os

    res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    log(f"install {res}")
    for ob in list(bpy.context.scene.objects):
        if ob.type == 'MESH':
            bpy.data.objects.remove(ob)
    with bpy.data.libraries.load(os.path.join(sample_dir, "building.blend")) as (src, dst):
        dst.objects = [n for n in src.objects if n in ("Building", "GardenWall", "Ground")]
    for ob in dst.objects:
        bpy.context.scene.collection.objects.link(ob)


def area(kind):
    """The first area of this type in the window, or None."""
    return next((a for a in bpy.context.window_manager.windows[0].screen.areas if a.type == kind), None)


def region(area, kind='WINDOW'):
    return next(r for r in area.regions if r.type == kind)


def override(area, kind='WINDOW'):
    win = bpy.context.window_manager.windows[0]
    return bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region(area, kind))


def run_steps(steps, errors, finish, i=0):
    """Run steps[i] = (fn, seconds to wait after it), then the next one; on an exception record it, finish."""
    fn, delay = steps[i]
    try:
        fn()
    except Exception:
        errors.append(traceback.format_exc())
        traceback.print_exc()
        finish()
        return
    if i + 1 < len(steps):
        gui.later(lambda: run_steps(steps, errors, finish, i + 1), delay)


def two_editor_layout():
    """(generator) The window as the review scripts use it: Image Editor | 3D Viewport side by side, an Info
    editor at the bottom (the reports), no Properties / Outliner, both sidebars open."""
    for kind in ('PROPERTIES', 'OUTLINER', 'PROPERTIES'):
        a = area(kind)
        if a is not None:
            with override(a):
                bpy.ops.screen.area_close()
            yield 0.7
    area('DOPESHEET_EDITOR').type = 'INFO'
    with override(area('VIEW_3D')):
        bpy.ops.screen.area_split(direction='VERTICAL', factor=0.5)
    yield 0.7
    min((a for a in win().screen.areas if a.type == 'VIEW_3D'), key=lambda a: a.x).type = 'IMAGE_EDITOR'
    yield 0.7
    for a in (area('IMAGE_EDITOR'), area('VIEW_3D')):
        a.spaces.active.show_region_ui = True
    yield 1.0


def linepose_tabs():
    """(generator) The Image Editor's and the 3D Viewport's sidebars on the LinePose tab (set until it sticks:
    the sidebars know their tabs once drawn)."""
    for _ in range(10):
        for a in (area('IMAGE_EDITOR'), area('VIEW_3D')):
            region(a, 'UI').active_panel_category = "LinePose"
            a.tag_redraw()
        yield 0.5
        if all(region(a, 'UI').active_panel_category == "LinePose" for a in (area('IMAGE_EDITOR'), area('VIEW_3D'))):
            break


def screen_of(reg, size, px):
    """Photo pixel -> X screen pixel of the Image Editor's main region ``reg`` (photo of ``size`` (w, h))."""
    w, h = size
    return gui.to_screen(reg, *reg.view2d.view_to_region(px[0] / w, 1.0 - px[1] / h, clip=False))


def board_mesh(cb, uv=False):
    """The printed board of tests/blender/chessboard.py (``cb``) as a mesh object "Board" linked to the scene:
    COLS x ROWS quads of SQUARE metres in z = 0; with ``uv`` a UV map "UVMap" over the board."""
    nx, ny = cb.COLS + 1, cb.ROWS + 1
    verts = [(i * cb.SQUARE, j * cb.SQUARE, 0.0) for j in range(ny) for i in range(nx)]
    faces = [(j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i)
             for j in range(cb.ROWS) for i in range(cb.COLS)]
    me = bpy.data.meshes.new("Board")
    me.from_pydata(verts, [], faces)
    if uv:
        layer = me.uv_layers.new(name="UVMap")
        for loop in me.loops:
            x, y, _z = verts[loop.vertex_index]
            layer.data[loop.index].uv = (x / (cb.COLS * cb.SQUARE), y / (cb.ROWS * cb.SQUARE))
    ob = bpy.data.objects.new("Board", me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def run_generator(gen, errors, finish):
    """Run a scenario generator: each value it yields is the seconds to wait before going on; at its end or on
    an exception (recorded in ``errors`` and printed) ``finish()`` runs."""
    try:
        delay = next(gen)
    except StopIteration:
        finish()
        return
    except Exception:
        errors.append(traceback.format_exc())
        traceback.print_exc()
        finish()
        return
    gui.later(lambda: run_generator(gen, errors, finish), delay)


def win():
    return bpy.context.window_manager.windows[0]


# --- reports (an Info editor at the bottom of the window) ---------------------------------------------------

def reports():
    """All reports so far, one per line (copied from the Info editor)."""
    info = area('INFO')
    wm = bpy.context.window_manager
    wm.clipboard = ""
    with override(info):
        bpy.ops.info.select_all(action='SELECT')
        bpy.ops.info.report_copy()
        bpy.ops.info.select_all(action='DESELECT')
    return wm.clipboard.splitlines()


def new_reports(before):
    return reports()[len(before):]


# --- finding buttons with the pointer ------------------------------------------------------------------------

def probe(x, y, keys="ctrl+c"):
    """Hover at screen (x, y), press keys; returns the clipboard (the button's Python command / data path)."""
    wm = bpy.context.window_manager
    wm.clipboard = ""
    gui._x("mousemove", int(x), int(y), "sleep", 0.12, "key", keys)
    yield 0.4
    return wm.clipboard


def sidebar_x(a, frac):
    ui = region(a, 'UI')
    return ui.x + int(ui.width * frac)


def scan(a, frac=0.35, step=12, keys="ctrl+c", pattern=r"bpy\.ops\.linepose\.(\w+)", y_range=None, dx=None):
    """Screen positions of the buttons in area a's sidebar: {match: (x, y centre)} along one column (at frac of
    the sidebar's width, or dx pixels from its left edge)."""
    ui = region(a, 'UI')
    x = sidebar_x(a, frac) if dx is None else ui.x + dx
    top = win().height - (ui.y + ui.height)          # screen y of the region's top edge
    lo, hi = y_range or (top + 8, top + ui.height - 8)
    hits = {}
    for y in range(int(lo), int(hi), step):
        clip = yield from probe(x, y, keys)
        m = re.search(pattern, clip or "")
        if m:
            hits.setdefault(m.group(1), []).append(y)
    found = {k: (x, (min(v) + max(v)) // 2) for k, v in hits.items()}
    _LOG[0](f"scan {a.type} x={x}: {sorted(found.items(), key=lambda kv: kv[1][1])}")
    return found


def scroll(a, direction, pages=8):
    """Scroll area a's sidebar to its end ('DOWN') or top ('UP') with View2D's page scroll (the scrolling is
    not under test; real wheel events on the virtual screen scroll only a few pixels each)."""
    op = bpy.ops.view2d.scroll_down if direction == 'DOWN' else bpy.ops.view2d.scroll_up
    for _ in range(pages):
        with override(a, 'UI'):
            op(page=True)
        yield 0.15
    yield 0.5


def scan_bottom(a):
    """Scroll area a's sidebar to its end and find the buttons there (Solve, Camera & Texture, Import /
    Export)."""
    yield from scroll(a, 'DOWN')
    return (yield from scan(a))


def click(pos, button=1):
    gui.click(int(pos[0]), int(pos[1]), button)
    yield 0.8


def press(pos, what, done):
    """Click at pos until done() says the click had its effect (up to 3 clicks; retries are recorded: on the
    virtual screen a click right after a burst of pointer probes is sometimes not taken)."""
    for _attempt in range(3):
        # like a hand: the pointer rests on the button a moment, the button is held ~0.1 s
        gui._x("mousemove", int(pos[0]), int(pos[1]), "sleep", 0.35, "mousedown", 1, "sleep", 0.1, "mouseup", 1)
        yield 1.0
        for _ in range(5):
            if done():
                return
            yield 0.3
        RETRIES.append(what)
        _LOG[0](f"click on {what} had no effect; clicking again")
        gui.move(int(pos[0]) - 40, int(pos[1]) + 40)
        yield 0.6
    raise RuntimeError(f"clicking {what} had no effect")


def press_op(pos, name, before):
    """Click an operator button; done when a report or the operator's log line arrived in the Info editor."""
    yield from press(pos, name, lambda: len(reports()) > len(before))


def need(found, name):
    if name not in found:
        raise RuntimeError(f"button linepose.{name} not found in the sidebar")
    return found[name]


# --- the file browser (shown full-window) ----------------------------------------------------------------------

def file_browser():
    for a in win().screen.areas:
        if a.type == 'FILE_BROWSER':
            return a
    return None


def choose_file(path, **op_props):
    """In the open file browser: set the folder and file name (as if typed), the operator's options, then click
    its confirm button (found with the pointer in the browser's execute bar)."""
    for _ in range(10):
        if file_browser() is not None:
            break
        yield 0.5
    fb = file_browser()
    if fb is None:
        raise RuntimeError("the file browser did not open")
    sp = fb.spaces.active
    sp.params.directory = os.path.dirname(path).encode()
    sp.params.filename = os.path.basename(path)
    for k, v in op_props.items():
        setattr(sp.active_operator, k, v)
    yield 0.6
    ex = region(fb, 'EXECUTE')
    y = win().height - (ex.y + ex.height // 2)
    for dx in range(20, 400, 15):
        clip = yield from probe(ex.x + ex.width - dx, y)
        if "file.execute" in (clip or ""):
            yield from press((ex.x + ex.width - dx, y), "file browser confirm", lambda: file_browser() is None)
            return
    raise RuntimeError("no confirm button in the file browser")


def wait_closed():
    for _ in range(20):
        if file_browser() is None:
            return
        yield 0.5
    raise RuntimeError("the file browser stayed open")


def file_op(pos, what, path):
    """Click a button that opens the file browser, choose path there, confirm; returns the new reports."""
    before = reports()
    yield from press(pos, what, lambda: file_browser() is not None)
    yield 1.0
    yield from choose_file(path)
    yield from wait_closed()
    yield 1.0
    return new_reports(before)
