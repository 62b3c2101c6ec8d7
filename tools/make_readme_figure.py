#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Make docs/solve_sample.png for the README: ``python tools/make_readme_figure.py`` (bpy wheel, ~10 s).

Left: the sample photo with its 2D lines (yellow) and the paired 3D lines projected through the solved Blender
camera (cyan). Right: a Cycles render of the sample scene through that camera, blended 50 % with the photo.
The 3D lines are projected with ``bpy_extras.object_utils.world_to_camera_view`` (the Blender camera), not
with the solver, so the picture shows what Blender sees.
"""

import importlib.util
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# examples/solve_camera.py (its solve() and the add-on session it loads), loaded by its path: examples/ is a
# folder of scripts, not a package on sys.path
_spec = importlib.util.spec_from_file_location("solve_camera", os.path.join(ROOT, "examples", "solve_camera.py"))
solve_camera = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(solve_camera)
SAMPLE = os.path.join(ROOT, "examples", "sample")


def _line(img, p, q, color, width=2.0):
    """Draw an anti-aliased-ish line into img (H, W, 3), pixel coordinates top-left origin."""
    H, W, _ = img.shape
    p, q = np.asarray(p, float), np.asarray(q, float)
    n = int(np.ceil(np.linalg.norm(q - p) * 2)) + 1
    for s in np.linspace(0.0, 1.0, n):
        x, y = p + s * (q - p)
        x0, x1 = int(max(x - width, 0)), int(min(x + width + 1, W))
        y0, y1 = int(max(y - width, 0)), int(min(y + width + 1, H))
        for yy in range(y0, y1):
            for xx in range(x0, x1):
                d = np.hypot(xx + 0.5 - x, yy + 0.5 - y)
                a = np.clip(width - d, 0.0, 1.0)
                if a > 0:
                    img[yy, xx] = img[yy, xx] * (1 - a) + np.asarray(color) * a


def main():
    solve_camera.addon_session.isolated_user_dirs()
    import bpy  # (after the user folders are set)

    out_png = os.path.join(ROOT, "docs", "solve_sample.png")
    args = solve_camera.parse_args(["x", "--blend", os.path.join(SAMPLE, "building.blend"),
                                    "--photo", os.path.join(SAMPLE, "photo.jpg"),
                                    "--pairs", os.path.join(SAMPLE, "photo_pairs.json"), "--save", "unused"])
    with solve_camera.addon_session.AddonSession() as session:
        photo = solve_camera.solve(args, session.module)
        _figure(bpy, photo, out_png)
    print(out_png)


def _figure(bpy, photo, out_png):
    """The photo with its 2D lines and the projected 3D lines, next to a Cycles render blended with the photo."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    scene = bpy.context.scene
    cam = photo.camera
    W, H = photo.image.size
    px = np.array(photo.image.pixels[:], dtype=float).reshape(H, W, 4)[::-1, :, :3]  # top row first

    left = px.copy()
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    for pair in photo.pairs:
        a = l2[pair.line_2d_uid]
        _line(left, a.p1, a.p2, (1.0, 0.85, 0.1), 4.0)
    for pair in photo.pairs:
        b = l3[pair.line_3d_uid]
        ends = []
        for P in (b.p1, b.p2):
            u, v, _ = world_to_camera_view(scene, cam, Vector(P))
            ends.append((u * W, (1 - v) * H))
        _line(left, ends[0], ends[1], (0.1, 0.9, 1.0), 1.8)

    scene.render.engine = 'CYCLES'
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.render.resolution_percentage = 50
    scene.render.image_settings.file_format = 'PNG'
    tmp = os.path.join(tempfile.mkdtemp(), "render.png")
    scene.render.filepath = tmp
    bpy.ops.render.render(write_still=True)
    r = bpy.data.images.load(tmp)
    rw, rh = r.size
    rend = np.array(r.pixels[:], dtype=float).reshape(rh, rw, 4)[::-1, :, :3]
    rend = np.repeat(np.repeat(rend, 2, axis=0), 2, axis=1)[:H, :W]
    right = 0.5 * rend + 0.5 * px

    gap = np.ones((H, 16, 3))
    fig = np.concatenate([left, gap, right], axis=1)
    fig = fig[:, ::2][::2]  # half size for the README
    h, w, _ = fig.shape
    img = bpy.data.images.new("figure", w, h)
    rgba = np.concatenate([fig, np.ones((h, w, 1))], axis=2)[::-1]
    img.pixels[:] = rgba.ravel()
    img.filepath_raw = out_png
    img.file_format = 'PNG'
    img.save()


if __name__ == "__main__":
    main()
