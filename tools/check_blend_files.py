# SPDX-License-Identifier: GPL-3.0-or-later
"""Check that .blend files open cleanly in the Blender of this ``bpy``: no "newer Blender" warning, nothing
missing. ``make demo`` runs it on its output with the oldest Blender the manifest claims.

    python tools/check_blend_files.py FILE [FILE ...] [--camera] [--baked OBJECT]

For each file, in this process (``bpy`` must be importable):

- the file header's version (the Blender that wrote the file) is not newer than this Blender;
- ``wm.open_mainfile`` succeeds and prints or reports no warning or error (Blender writes "File written by
  newer Blender binary ..., expect loss of data!" at C level, so the process's own stdout/stderr are read);
- ``bpy.data.version`` is not newer than ``bpy.app.version``;
- every image the file uses has pixels (packed, or found on disk);
- with ``--camera``: the scene has a camera; with ``--baked OBJECT``: OBJECT's material shows an image texture
  with pixels.

Prints one line per file and exits 1 if any check failed (2 for bad arguments).
"""

import argparse
import ctypes
import gzip
import os
import re
import sys
import tempfile

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
GZIP_MAGIC = b"\x1f\x8b"


def header_version(path: str) -> int:
    """The version in the file header, e.g. 402 for Blender 4.2 ("BLENDER-v402", "BLENDER17-01v0500")."""
    with open(path, "rb") as fh:
        head = fh.read(64)
    if head.startswith(ZSTD_MAGIC):
        import zstandard  # a dependency of every bpy wheel

        with open(path, "rb") as fh:
            head = zstandard.ZstdDecompressor().stream_reader(fh).read(64)
    elif head.startswith(GZIP_MAGIC):
        with gzip.open(path, "rb") as fh:
            head = fh.read(64)
    m = re.match(rb"BLENDER(?:[-_][vV](\d{3})|\d\d-\d\d[vV](\d{4}))", head)
    if not m:
        raise ValueError(f"{path}: not a .blend file header: {head[:17]!r}")
    return int(m.group(1) or m.group(2))


def open_capturing(path: str) -> str:
    """``wm.open_mainfile(path)``; returns everything written to stdout / stderr meanwhile (C level too)."""
    import bpy

    libc = ctypes.CDLL(None)
    with tempfile.TemporaryFile() as tmp:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path), load_ui=False)
        finally:
            libc.fflush(None)
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        tmp.seek(0)
        return tmp.read().decode("utf-8", errors="replace")


def _image_ok(img) -> bool:
    return img.packed_file is not None or (img.has_data or img.size[0] > 0)


def check(path: str, camera: bool = False, baked: str | None = None) -> list[str]:
    """The problems found in ``path`` (empty: it opens cleanly)."""
    import bpy

    here = bpy.app.version[0] * 100 + bpy.app.version[1]
    problems = []
    written = header_version(path)
    if written > here:
        problems.append(f"written by Blender {written // 100}.{written % 100}, newer than {bpy.app.version_string}")
    try:
        log = open_capturing(path)
    except RuntimeError as exc:
        return problems + [f"does not open: {str(exc).strip()}"]
    noise = dict.fromkeys(ln.strip() for ln in log.splitlines()
                          if re.search(r"warning|error|newer|loss of data", ln, re.I))
    problems += [f"on open: {ln}" for ln in noise]
    if tuple(bpy.data.version[:2]) > tuple(bpy.app.version[:2]):
        problems.append(f"bpy.data.version {tuple(bpy.data.version)} is newer than {tuple(bpy.app.version)}")
    scene = bpy.context.scene
    if camera and (scene.camera is None or scene.camera.type != 'CAMERA'):
        problems.append("the scene has no camera")
    used = [img for img in bpy.data.images if img.users and img.source in {'FILE', 'GENERATED'}]
    problems += [f"image '{img.name}' has no pixels ({img.filepath})" for img in used if not _image_ok(img)]
    if baked is not None:
        problems += _check_baked(baked)
    return problems


def _check_baked(name: str) -> list[str]:
    import bpy

    obj = bpy.data.objects.get(name)
    if obj is None:
        return [f"no object '{name}'"]
    images = [n.image for slot in obj.material_slots if slot.material and slot.material.node_tree
              for n in slot.material.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage" and n.image]
    if not any(_image_ok(img) for img in images):
        return [f"'{name}' shows no image texture with pixels"]
    return []


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="check_blend_files.py", description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", help=".blend files")
    p.add_argument("--camera", action="store_true", help="the scene must have a camera")
    p.add_argument("--baked", help="this object must show a baked image texture")
    a = p.parse_args(argv)
    import bpy

    bad = 0
    for f in a.files:
        if not os.path.isfile(f):
            print(f"{f}: not found", file=sys.stderr)
            return 2
        problems = check(f, a.camera, a.baked)
        v = header_version(f)
        if problems:
            bad += 1
            print(f"{f} (written by Blender {v // 100}.{v % 100}): does NOT open cleanly in Blender "
                  f"{bpy.app.version_string}:", *problems, sep="\n  ")
        else:
            print(f"{f} (written by Blender {v // 100}.{v % 100}): opens in Blender {bpy.app.version_string} "
                  "without a warning")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
