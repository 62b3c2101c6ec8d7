# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole LinePose pipeline, headless: line pairs -> camera -> projection -> bake -> PNG + .blend.

Under Blender::

    blender --background SCENE.blend --python examples/texture_from_photo.py -- \\
        --object Building --photo P.jpg --pairs P.json [--photo P2.jpg --pairs P2.json ...] \\
        --bake-size 2048 --out-image TEXTURE.png --save OUT.blend

With the ``bpy`` wheel (Python 3.11)::

    python examples/texture_from_photo.py --blend SCENE.blend --object Building --photo P.jpg --pairs P.json \\
        --bake-size 2048 --out-image TEXTURE.png --save OUT.blend

Without ``--photo``/``--pairs`` it runs on the shipped sample (examples/sample/, both photos). Each photo is
solved from its pairs (the pairs file's intrinsics are used when present), gets its camera, and all photos are
baked together into the object's existing UV map (``--uv-map``, or Smart UV Project with ``--smart-uv`` when
it has none); the object's world transform is honoured. ``--auto-pairs`` adds the pairs that the photo's
detected edges suggest (from its pairs, or from ``--initial-camera NAME``, one per photo, for a photo without
pairs); ``--export-pairs OUT.json`` (one per photo) writes the pairs each final solve used (see
examples/auto_pairs_options.py). The saved .blend holds the photos, their cameras and
the object showing the baked texture (``--keep-projection``: the live projection material instead).

Lens distortion (examples/lens_options.py): ``--distortion K1[,K2[,K3]]`` gives every photo that lens (Blender's
Polynomial model; default: each pairs file's), ``--estimate-distortion k1|k1k2`` estimates it with each pose.

Several photos are levelled to one another before they are blended (exposure and white balance, from the
surface they both see; see linepose_addon/texture/leveling.py): ``--reference`` names the photo whose colours
are kept (default: the first ``--photo``), ``--no-level`` blends them as they are. Each photo's gains are
printed.

The add-on is installed exactly as examples/solve_camera.py does it (examples/addon_session.py's
``AddonSession``): if it is not enabled, the zip is built from this repository with tools/build_extension.py
(or ``--addon-zip`` is used) and installed with ``bpy.ops.extensions.package_install_files`` (with the wheel
into a temporary user folder, under Blender into a temporary repository removed at the end), so your Blender
set-up is not changed.
Bad input: one line on stderr, exit status 2.
"""

import argparse
import importlib
import importlib.util
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLE = os.path.join(HERE, "sample")
PROG = "texture_from_photo"

# the add-on session (examples/addon_session.py), loaded by its path: ``blender --python`` does not put this
# script's folder on sys.path
_spec = importlib.util.spec_from_file_location("addon_session", os.path.join(HERE, "addon_session.py"))
addon_session = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(addon_session)
in_blender = addon_session.in_blender
_spec = importlib.util.spec_from_file_location("auto_pairs_options", os.path.join(HERE, "auto_pairs_options.py"))
auto_pairs_options = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(auto_pairs_options)
_spec = importlib.util.spec_from_file_location("lens_options", os.path.join(HERE, "lens_options.py"))
lens_options = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lens_options)


def _args(argv):
    if "--" in argv:
        argv = argv[argv.index("--") + 1:]
    elif in_blender():
        argv = []
    else:
        argv = argv[1:]
    p = argparse.ArgumentParser(prog="texture_from_photo.py",
                                description="Solve photos from line pairs and bake them into a mesh's texture.")
    p.add_argument("--blend", help="scene to open (default under Blender: the file it was started with; "
                                   "with the wheel: the sample's building.blend)")
    p.add_argument("--object", default="Building", help="mesh object to texture (default: Building)")
    p.add_argument("--photo", action="append", default=[], help="photo file (repeat for several photos)")
    p.add_argument("--pairs", action="append", default=[], help="linepose-pairs/1 file, one per --photo")
    p.add_argument("--bake-size", type=int, default=2048)
    p.add_argument("--margin", type=int, default=16)
    p.add_argument("--uv-map", default=None)
    p.add_argument("--smart-uv", action="store_true", help="make a UV map when the mesh has none")
    p.add_argument("--fill", default="0.5,0.5,0.5", help="sRGB fill colour of texels no photo sees, r,g,b")
    p.add_argument("--out-image", default=None, help="baked texture PNG (default: <save>_texture.png)")
    p.add_argument("--mask", default=None, help="also save the coverage mask PNG here")
    p.add_argument("--save", default=None, help="output .blend (default: ./textured.blend)")
    p.add_argument("--no-level", action="store_true", help="blend the photos as they are (no colour leveling)")
    p.add_argument("--reference", default=None,
                   help="the --photo (path or file name) whose colours are kept; the others are levelled to it "
                        "(default: the first)")
    p.add_argument("--keep-projection", action="store_true",
                   help="leave the live projection material on the object instead of the baked texture")
    p.add_argument("--addon-zip", default=None, help="use this extension zip instead of building one")
    p.add_argument("--from-repo", action="store_true", help="register the add-on from this source tree")
    auto_pairs_options.add_arguments(p, per_photo=True)
    lens_options.add_arguments(p)

    def error(message):  # argparse's own errors: also one line and exit 2
        fail(message)

    p.error = error
    a = p.parse_args(argv)
    if not a.photo and not a.pairs:
        a.photo = [os.path.join(SAMPLE, "photo.jpg"), os.path.join(SAMPLE, "photo2.jpg")]
        a.pairs = [os.path.join(SAMPLE, "photo_pairs.json"), os.path.join(SAMPLE, "photo2_pairs.json")]
    auto_pairs_options.check(a, fail, len(a.photo))
    lens_options.check(a, fail)
    cameras_for_all = a.auto_pairs and len(a.initial_camera) == len(a.photo)
    if len(a.photo) != len(a.pairs) and not (cameras_for_all and not a.pairs):
        p.error(f"give one --pairs per --photo (got {len(a.photo)} photos, {len(a.pairs)} pairs files), or "
                "--auto-pairs with one --initial-camera per photo")
    try:
        a.fill = tuple(float(v) for v in a.fill.split(",")) + (1.0,)
        assert len(a.fill) == 4
    except (ValueError, AssertionError):
        p.error(f"--fill must be r,g,b, got {a.fill!r}")
    if a.reference is not None and not any(a.reference in (f, os.path.basename(f)) or
                                           os.path.abspath(a.reference) == os.path.abspath(f) for f in a.photo):
        p.error(f"--reference {a.reference!r} is none of the photos ({', '.join(map(os.path.basename, a.photo))})")
    a.save = os.path.abspath(a.save or "textured.blend")
    a.out_image = os.path.abspath(a.out_image or os.path.splitext(a.save)[0] + "_texture.png")
    return a


def _reference(a, views):
    """The name of the view ``--reference`` names (a photo file, its base name or the photo's name)."""
    if a.reference is None:
        return views[0].name
    for path, view in zip(a.photo, views):
        if a.reference in (view.name, path, os.path.basename(path), os.path.abspath(path)):
            return view.name
    fail(f"--reference {a.reference!r} is none of the photos ({', '.join(v.name for v in views)})")


def fail(msg):
    print(f"{PROG}: error: {msg}", file=sys.stderr, flush=True)
    sys.exit(2)


def main(argv):
    if not in_blender():
        addon_session.isolated_user_dirs()
    a = _args(argv)
    for f in a.photo + a.pairs + ([a.blend] if a.blend else []):
        if not os.path.isfile(f):
            fail(f"file not found: {f}")
    for f in (a.save, a.out_image) + ((a.mask,) if a.mask else ()):
        d = os.path.dirname(os.path.abspath(f))
        if not os.path.isdir(d):
            fail(f"output folder does not exist: {d}")

    try:
        session = addon_session.AddonSession(a.addon_zip, a.from_repo, prog=PROG)
    except FileNotFoundError as exc:  # --addon-zip
        fail(str(exc))
    try:
        print(f"LinePose: {session.how}", flush=True)
        return run(a, session.module)
    finally:
        session.close()


def _solve_photo(a, i, bpy, headless, scene, photo_path):
    """Add photo ``i``, read its pairs, solve it (with --auto-pairs: add the suggested pairs), give it its
    camera, export its pairs (--export-pairs). Returns (photo, PoseResult)."""
    def log(msg):
        print(msg, flush=True)

    cam = auto_pairs_options.initial_camera(bpy, a.initial_camera[i] if i < len(a.initial_camera) else None)
    photo = headless.add_photo(scene, os.path.abspath(photo_path))
    if i < len(a.pairs):
        headless.import_pairs(scene, photo, os.path.abspath(a.pairs[i]))
    elif cam is not None and photo.exif_focal_mm <= 0 and photo.exif_focal_35mm <= 0:
        auto_pairs_options.focal_from_camera(photo, cam)
    lens_options.apply(headless, photo, a, log)
    if a.auto_pairs:
        res = auto_pairs_options.run(headless, scene, photo, cam, a.model or [a.object], log).result
    else:
        res = headless.solve_photo(scene, photo)
    headless.create_or_update_camera(scene, photo)
    if i < len(a.export_pairs):
        auto_pairs_options.export(headless, photo, a.export_pairs[i], log)
    return photo, res


def run(a, addon):
    import bpy

    name = addon.__name__
    headless = importlib.import_module(name + ".linepose_addon.headless")
    projection = importlib.import_module(name + ".linepose_addon.projection")
    bake = importlib.import_module(name + ".linepose_addon.bake")
    props = importlib.import_module(name + ".linepose_addon.properties")
    solver = importlib.import_module(name + ".solver")
    user_errors = (props.LinePoseError, solver.SolverError)

    blend = a.blend or (None if in_blender() else os.path.join(SAMPLE, "building.blend"))
    if blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(blend))
    scene = bpy.context.scene
    obj = bpy.data.objects.get(a.object)
    if obj is None or obj.type != 'MESH':
        have = ", ".join(o.name for o in bpy.data.objects if o.type == 'MESH') or "none"
        fail(f"no mesh object '{a.object}' in the scene (meshes: {have})")

    t0 = time.perf_counter()
    views = []
    try:
        for i, photo_path in enumerate(a.photo):
            photo, res = _solve_photo(a, i, bpy, headless, scene, photo_path)
            n_in = int(res.inliers.sum())
            print(f"{photo.name}: solved from {len(res.inliers)} pairs, RMS {res.rms_px:.3f} px, "
                  f"{n_in} inliers, camera '{photo.camera.name}' at "
                  f"({', '.join(f'{v:.3f}' for v in res.camera_center)})", flush=True)
            views.append(projection.view_from_photo(photo))
        scene.camera = views[0].camera
        bpy.context.view_layer.update()
        level = bake.LevelOptions(enabled=not a.no_level, reference=_reference(a, views))
        opt = bake.BakeOptions(size=a.bake_size, margin=a.margin, fill_color=a.fill, uv_map=a.uv_map,
                               smart_uv=a.smart_uv, mask_path=a.mask, leveling=level)
        result = bake.bake_photos(scene, obj, views, a.out_image, opt,
                                  progress=lambda f, m: print(f"  bake {int(100 * f):3d} % {m}", flush=True))
        for line in result.leveling.photos:
            print(f"leveling: {line.describe()}", flush=True)
        if a.keep_projection:
            projection.project_photos(scene, obj, views, fill_color=a.fill)
        else:
            bake.textured_material(obj, result.image, result.uv_map)
    except (*user_errors, ValueError) as exc:
        fail(str(exc))
    print(f"baked {len(views)} photo(s) into '{obj.name}' ({result.uv_map}, {a.bake_size}x{a.bake_size}): "
          f"{100 * result.coverage:.1f} % of the texels covered, bake {result.seconds:.1f} s, "
          f"total {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"texture: {a.out_image}", flush=True)
    if a.mask:
        print(f"mask: {a.mask}", flush=True)
    bpy.ops.wm.save_as_mainfile(filepath=a.save, relative_remap=True)
    print(f"saved: {a.save}", flush=True)
    return 0


if __name__ == "__main__":
    code = main(sys.argv)
    if code:
        sys.exit(code)
