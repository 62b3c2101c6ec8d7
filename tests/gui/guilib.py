# SPDX-License-Identifier: GPL-3.0-or-later
"""What the blender-gui scripts of tests/gui share: areas / regions / context overrides and a step runner.

Steps run one after the other from timers (the UI draws and real X input arrives in between); an exception in
a step is printed (the pytest side fails on any "Traceback" in the console) and the finish step runs anyway.
"""

import traceback

import bpy
import gui


def recorder(tag, out, steps):
    """(log, shot) for a script: log(msg) prints "<tag>: msg" and appends it to ``steps``; shot(name) saves a
    numbered screenshot of the whole screen in ``out`` and logs it."""
    import os

    def log(msg):
        print(f"{tag}:", msg, flush=True)
        steps.append(msg)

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
