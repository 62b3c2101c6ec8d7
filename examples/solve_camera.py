# SPDX-License-Identifier: GPL-3.0-or-later
"""Solve a photo's camera from its line pairs and save the scene with that camera as the active camera.

Under Blender (4.2 or later)::

    blender --background SCENE.blend --python examples/solve_camera.py -- \\
        --photo P.jpg --pairs P.json --save OUT.blend

With a ``bpy`` wheel (4.2 or later: ``pip install bpy``, in the Python version that wheel needs)::

    python examples/solve_camera.py --blend SCENE.blend --photo P.jpg --pairs P.json --save OUT.blend

``P.json`` is a ``linepose-pairs/1`` file (see README.md). Intrinsics, from strongest to weakest: the command
line (``--focal-mm`` with ``--sensor-mm``, or ``--focal-px``; ``--estimate-focal`` lets the solver refine the
focal length), the pairs file's ``intrinsics``, the ``--initial-camera``'s lens, the photo's EXIF focal length,
else 50 mm on a 36 mm sensor (with a warning).

Lens distortion (examples/lens_options.py): ``--distortion K1[,K2[,K3]]`` (Blender's Polynomial model; default:
the pairs file's), ``--estimate-distortion k1|k1k2`` to estimate it with the pose from the lines' curvature.

Fewer clicks (examples/auto_pairs_options.py): ``--auto-pairs`` detects the photo's straight edges and adds the
pairs the model's visible edges suggest, solving again in rounds, from the given pairs (4 are enough) or, with
``--initial-camera NAME``, from a camera object placed by hand (then no pairs file is needed); ``--model NAME``
names the mesh objects to suggest from; ``--export-pairs OUT.json`` writes every pair the final solve used.

The saved .blend holds the photo (``--pack-image`` packs it into the file), its lines and pairs, the solve
results, and the camera (pose, lens, sensor, shift, render size, photo as background).

How the add-on is made available: an enabled LinePose extension is used as it is. Otherwise the extension
zip (``--addon-zip``, or built from this repository with tools/build_extension.py) is installed through
Blender's real path, ``bpy.ops.extensions.package_install_files``: with the wheel into ``user_default`` of a
temporary user folder (set before ``bpy`` is imported), under Blender into a temporary local repository
that is removed again at the end, so your Blender set-up is not changed. ``--from-repo`` (or a failed
install) registers the add-on straight from this source tree instead. (examples/addon_session.py does this.)

Bad input: one line on stderr, exit status 2.
"""

import argparse
import importlib
import importlib.util
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PROG = "solve_camera.py"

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


def fail(msg: str) -> None:
    print(f"{PROG}: error: {msg}", file=sys.stderr, flush=True)
    sys.exit(2)


def parse_args(argv: list[str]) -> argparse.Namespace:
    if "--" in argv:
        argv = argv[argv.index("--") + 1:]
    elif in_blender():
        argv = []
    else:
        argv = argv[1:]
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("--blend", help="scene to open (under Blender: default the file Blender was started with)")
    p.add_argument("--photo", required=True, help="the photo (JPEG, PNG, ...)")
    p.add_argument("--pairs", help="linepose-pairs/1 JSON file of the photo (optional with --auto-pairs "
                                   "--initial-camera)")
    p.add_argument("--save", required=True, help="where to write the .blend with the solved camera")
    p.add_argument("--focal-mm", type=float, help="focal length in mm (with --sensor-mm)")
    p.add_argument("--sensor-mm", type=float, help="sensor size along the photo's larger side, mm (default 36)")
    p.add_argument("--focal-px", type=float, help="focal length in pixels")
    p.add_argument("--estimate-focal", action="store_true", help="let the solver estimate the focal length")
    p.add_argument("--pack-image", action="store_true", help="pack the photo into the saved .blend")
    p.add_argument("--addon-zip", help="install this extension zip instead of building one")
    p.add_argument("--from-repo", action="store_true", help="register the add-on from this source tree")
    p.add_argument("--quiet", action="store_true", help="print only the saved path")
    auto_pairs_options.add_arguments(p)
    lens_options.add_arguments(p)

    def error(message):  # argparse's own errors: also one line and exit 2
        fail(message)

    p.error = error
    a = p.parse_args(argv)
    auto_pairs_options.check(a, fail)
    lens_options.check(a, fail)
    if not a.pairs and not a.initial_camera:
        fail("give --pairs, or --auto-pairs with --initial-camera")
    if a.focal_mm is not None and a.focal_px is not None:
        fail("give either --focal-mm or --focal-px, not both")
    for name in ("focal_mm", "sensor_mm", "focal_px"):
        v = getattr(a, name)
        if v is not None and not v > 0:
            fail(f"--{name.replace('_', '-')} must be positive, got {v}")
    return a


def _set_focal(a, photo, cam, log) -> None:
    """Intrinsics, from strongest to weakest: the command line, the pairs file, the initial camera's lens, the
    EXIF, else 50 mm on a 36 mm sensor (with a warning)."""
    from_file = photo.focal_unit == 'PX'
    if a.focal_px is not None:
        photo.focal_unit, photo.focal_px = 'PX', a.focal_px
    elif a.focal_mm is not None:
        photo.focal_unit, photo.focal_mm = 'MM', a.focal_mm
        photo.sensor_width_mm = a.sensor_mm or 36.0
    elif a.sensor_mm is not None:
        fail("--sensor-mm needs --focal-mm")
    elif not from_file and cam is not None:
        auto_pairs_options.focal_from_camera(photo, cam)
    elif not from_file and photo.exif_focal_mm <= 0 and photo.exif_focal_35mm <= 0 and not a.estimate_focal:
        log(f"{PROG}: warning: no focal length given (command line, pairs file or EXIF): "
            "assuming 50 mm on a 36 mm sensor; use --focal-mm/--focal-px or --estimate-focal")
    photo.estimate_focal = bool(a.estimate_focal)


def solve(a, addon, log=print):
    """Open the scene, add the photo, import its pairs, solve (with --auto-pairs: add the suggested pairs),
    create the camera, save. Returns the photo."""
    import bpy

    headless = importlib.import_module(addon.__name__ + ".linepose_addon.headless")
    solver = importlib.import_module(addon.__name__ + ".solver")
    user_errors = (headless.LinePoseError, solver.SolverError, ValueError)

    if a.blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(a.blend))
    scene = bpy.context.scene
    try:
        cam = auto_pairs_options.initial_camera(bpy, a.initial_camera)
        photo = headless.add_photo(scene, os.path.abspath(a.photo))
        if a.pairs:
            headless.import_pairs(scene, photo, os.path.abspath(a.pairs))
        _set_focal(a, photo, cam, log)
        lens_options.apply(headless, photo, a, log)
        if a.auto_pairs:
            res = auto_pairs_options.run(headless, scene, photo, cam, a.model, log).result
        else:
            res = headless.solve_photo(scene, photo)
        cam = headless.create_or_update_camera(scene, photo, make_active=True)
        if a.export_pairs:
            auto_pairs_options.export(headless, photo, a.export_pairs, log)
    except user_errors as exc:
        fail(str(exc))
    C = res.camera_center
    log(f"{photo.name}: {len(res.inliers)} pairs, RMS {res.rms_px:.3f} px, {photo.n_inliers} inliers, "
        f"method {res.method}; camera '{cam.name}' at ({C[0]:.3f}, {C[1]:.3f}, {C[2]:.3f}), "
        f"f {res.intrinsics.fx:.2f} px = {cam.data.lens:.3f} mm on {cam.data.sensor_width:g} mm"
        f"{lens_options.report(headless, photo)}")
    if a.pack_image and photo.image.packed_file is None:
        photo.image.pack()
    return photo


def main(argv: list[str]) -> int:
    if not in_blender():
        addon_session.isolated_user_dirs()
    a = parse_args(argv)
    files = (("photo", a.photo),) + ((("pairs file", a.pairs),) if a.pairs else ()) + \
        ((("scene", a.blend),) if a.blend else ())
    for label, f in files:
        if not os.path.isfile(f):
            fail(f"{label} not found: {f}")
    if not in_blender() and not a.blend:
        fail("--blend SCENE.blend is required with the bpy wheel")
    save = os.path.abspath(a.save)
    if not os.path.isdir(os.path.dirname(save)):
        fail(f"output folder does not exist: {os.path.dirname(save)}")

    import bpy

    log = (lambda *_: None) if a.quiet else (lambda msg: print(msg, flush=True))
    try:
        session = addon_session.AddonSession(a.addon_zip, a.from_repo, prog=PROG)
    except FileNotFoundError as exc:  # --addon-zip
        fail(str(exc))
    try:
        log(f"LinePose: {session.how}")
        solve(a, session.module, log)
        bpy.ops.wm.save_as_mainfile(filepath=save, relative_remap=True)
    finally:
        session.close()
    print(f"saved: {save}", flush=True)
    return 0


if __name__ == "__main__":
    code = main(sys.argv)
    if code:
        sys.exit(code)
