# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``--auto-pairs`` / ``--initial-camera`` / ``--export-pairs`` options shared by solve_camera.py and
texture_from_photo.py (loaded by its path, like addon_session.py).

- ``--auto-pairs``: after the photo's pairs are read, detect its straight edges, suggest pairs from the model
  edges its camera sees, and solve again, in rounds (``headless.auto_pairs``); the camera comes from the given
  pairs, or from ``--initial-camera``;
- ``--initial-camera NAME``: a camera object of the .blend placed by hand (5° and a tenth of the distance off is
  fine): the rounds start from it (a photo needs no pairs file then); its lens gives the focal length when
  nothing else does;
- ``--model NAME``: the mesh objects whose edges are suggested (repeat; default: the paired objects, else the
  selected ones, else the active one);
- ``--export-pairs OUT.json``: write every pair the final solve used (``linepose-pairs`` JSON).
"""

import os


def add_arguments(p, *, per_photo: bool = False) -> None:
    """Add the options to an argparse parser; ``per_photo``: --initial-camera / --export-pairs repeat, one
    per --photo."""
    many = {"action": "append", "default": []} if per_photo else {}
    each = " (one per --photo, in order)" if per_photo else ""
    p.add_argument("--auto-pairs", action="store_true",
                   help="detect the photo's edges and add the pairs they suggest, solving again in rounds")
    p.add_argument("--initial-camera", metavar="NAME", **many,
                   help="camera object placed by hand that --auto-pairs starts from" + each)
    p.add_argument("--model", metavar="NAME", action="append", default=None,
                   help="mesh object whose edges --auto-pairs suggests (repeat)")
    p.add_argument("--export-pairs", metavar="OUT.json", **many,
                   help="write every pair the final solve used (linepose-pairs JSON)" + each)


def check(a, fail, n_photos: int | None = None) -> None:
    """Bad combinations -> ``fail(message)``."""
    cams = a.initial_camera if isinstance(a.initial_camera, list) else [a.initial_camera] * bool(a.initial_camera)
    outs = a.export_pairs if isinstance(a.export_pairs, list) else [a.export_pairs] * bool(a.export_pairs)
    if cams and not a.auto_pairs:
        fail("--initial-camera needs --auto-pairs")
    if n_photos is not None and len(cams) > n_photos:
        fail(f"{len(cams)} --initial-camera for {n_photos} photos")
    if n_photos is not None and len(outs) > n_photos:
        fail(f"{len(outs)} --export-pairs for {n_photos} photos")
    for out in outs:
        d = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(d):
            fail(f"output folder does not exist: {d}")


def initial_camera(bpy, name: str | None):
    """The camera object ``name`` of the open .blend (None for None); ValueError if there is none."""
    if not name:
        return None
    cam = bpy.data.objects.get(name)
    if cam is None or cam.type != 'CAMERA':
        have = ", ".join(o.name for o in bpy.data.objects if o.type == 'CAMERA') or "none"
        raise ValueError(f"no camera object '{name}' in the scene (cameras: {have})")
    return cam


def focal_from_camera(photo, cam) -> None:
    """The photo's focal length from a hand-placed camera's lens and sensor (when nothing else gave one)."""
    photo.focal_unit = 'MM'
    photo.focal_mm = cam.data.lens
    photo.sensor_width_mm = cam.data.sensor_width


def run(headless, scene, photo, cam, models, log):
    """``headless.auto_pairs`` from the photo's pairs (after a solve) or from ``cam``; returns its AutoResult."""
    if cam is not None:
        photo.camera = cam
    elif not photo.solved:
        headless.solve_photo(scene, photo)
    out = headless.auto_pairs(scene, photo, rounds=3, objects=models, from_camera=cam is not None)
    log(f"{photo.name}: auto pairs: {out.added} pairs added in {out.rounds} rounds "
        f"({', '.join(f'{s:.2f}' for s in out.seconds)} s{', aligned from the camera' if out.aligned else ''})")
    return out


def export(headless, photo, path, log) -> None:
    n = headless.export_pairs(photo, os.path.abspath(path))
    log(f"{photo.name}: {n} pairs written to {path}")
