#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the LinePose extension zip: ``python tools/build_extension.py`` -> dist/linepose-<version>.zip.

Uses Blender's own extension tool (``blender_ext.py``, shipped with Blender and with the ``bpy`` wheel):
``validate`` on the source tree, ``build`` from a staged copy of the add-on's files (so stray files in the
checkout never end up in the zip), then ``validate`` on the zip; finally checks that the zip holds only what
the add-on needs (``__init__.py``, ``blender_manifest.toml``, ``LICENSE``, ``linepose_addon/``,
``solver/``) and no caches. Prints the zip's path. Exit status 2 with one line on stderr on failure.

The tool is looked up in this order: ``--blender-ext PATH``, ``$LINEPOSE_BLENDER_EXT``, the running Blender
(when called from a script inside Blender), the installed ``bpy`` wheel (found without importing it),
``blender`` on PATH (``blender --command extension ...``).
"""

from __future__ import annotations

import argparse
import glob
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ALLOWED_TOP = {"__init__.py", "blender_manifest.toml", "LICENSE", "linepose_addon", "solver"}
REQUIRED = {"__init__.py", "blender_manifest.toml", "LICENSE", "linepose_addon/__init__.py", "solver/__init__.py"}


class BuildError(Exception):
    pass


def find_tool(explicit: str | None = None) -> list[str]:
    """The command prefix that runs Blender's extension CLI (``[python, blender_ext.py]`` or ``[blender, ...]``)."""
    path = explicit or os.environ.get("LINEPOSE_BLENDER_EXT")
    if path:
        if not os.path.isfile(path):
            raise BuildError(f"blender_ext.py not found: {path}")
        return [sys.executable, path]
    bpy = sys.modules.get("bpy")
    if bpy is not None and getattr(bpy.app, "binary_path", ""):  # inside Blender (blender --python ...)
        return [bpy.app.binary_path, "--factory-startup", "--command", "extension"]
    spec = importlib.util.find_spec("bpy")
    if spec is not None and spec.origin and os.path.isfile(spec.origin):
        pkg = os.path.dirname(spec.origin)
        hits = sorted(glob.glob(os.path.join(pkg, "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py")))
        if hits:
            return [sys.executable, hits[-1]]
    blender = shutil.which("blender")
    if blender:
        return [blender, "--factory-startup", "--command", "extension"]
    raise BuildError("Blender's extension tool not found: install the bpy wheel (pip install bpy==5.0.1), "
                     "put blender on PATH or set LINEPOSE_BLENDER_EXT")


def manifest_version(source_dir: str) -> tuple[str, str]:
    with open(os.path.join(source_dir, "blender_manifest.toml"), "rb") as fh:
        data = tomllib.load(fh)
    return data["id"], data["version"]


def _run(tool: list[str], step: str, args: list[str]) -> str:
    proc = subprocess.run(tool + [step] + args, check=False, capture_output=True, text=True)
    out = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0:
        last = out.splitlines()[-1] if out else f"exit status {proc.returncode}"
        raise BuildError(f"extension {step} failed: {last}")
    return out


def check_zip(zip_path: str) -> list[str]:
    """Names in the zip; BuildError if anything outside the allowed set (or a cache file) is in it."""
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
    bad = [n for n in names if n.split("/")[0] not in ALLOWED_TOP or "__pycache__" in n or n.endswith(".pyc")]
    if bad:
        raise BuildError(f"unexpected files in {zip_path}: {', '.join(bad[:5])}")
    missing = REQUIRED.difference(names)
    if missing:
        raise BuildError(f"missing in {zip_path}: {', '.join(sorted(missing))}")
    return names


def stage(source_dir: str, stage_dir: str) -> None:
    """Copy exactly the add-on's files (no caches, no dot-files) into ``stage_dir``."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".*")
    for name in sorted(ALLOWED_TOP):
        src = os.path.join(source_dir, name)
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(stage_dir, name), ignore=ignore)
        elif os.path.isfile(src):
            shutil.copy2(src, os.path.join(stage_dir, name))


def build(source_dir: str = ROOT, output_dir: str | None = None, tool: list[str] | None = None) -> str:
    """Validate, build (from a staged copy holding only the add-on's files) and check; returns the zip path."""
    tool = tool or find_tool()
    output_dir = output_dir or os.path.join(source_dir, "dist")
    os.makedirs(output_dir, exist_ok=True)
    ext_id, version = manifest_version(source_dir)
    zip_path = os.path.join(os.path.abspath(output_dir), f"{ext_id}-{version}.zip")
    if os.path.exists(zip_path):
        os.remove(zip_path)
    _run(tool, "validate", [source_dir])
    with tempfile.TemporaryDirectory(prefix="linepose-stage-") as staged:
        stage(source_dir, staged)
        _run(tool, "build", ["--source-dir", staged, "--output-filepath", zip_path])
    _run(tool, "validate", [zip_path])
    check_zip(zip_path)
    return zip_path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output-dir", default=None, help="where to write the zip (default: dist/)")
    ap.add_argument("--blender-ext", default=None, help="path to Blender's blender_ext.py")
    args = ap.parse_args(argv)
    try:
        zip_path = build(ROOT, args.output_dir, find_tool(args.blender_ext))
    except BuildError as exc:
        print(f"build_extension: {exc}", file=sys.stderr)
        return 2
    print(zip_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
