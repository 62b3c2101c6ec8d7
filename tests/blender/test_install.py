# SPDX-License-Identifier: GPL-3.0-or-later
"""The extension zip installs and enables through Blender's real path, holding only what it needs."""

import os
import sys
import zipfile

import bpy

ADDON_MODULE = "bl_ext.user_default.linepose"


def test_zip_holds_only_the_addon(extension_zip):
    with zipfile.ZipFile(extension_zip) as zf:
        names = zf.namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"__init__.py", "blender_manifest.toml", "LICENSE", "linepose_addon", "solver"}
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert os.path.basename(extension_zip) == "linepose-0.1.0.zip"


def test_installed_as_user_default_extension(linepose):
    assert linepose.__name__ == ADDON_MODULE
    assert ADDON_MODULE in bpy.context.preferences.addons
    path = os.path.realpath(linepose.__file__)
    repo = bpy.context.preferences.extensions.repos["User Default"]
    assert path.startswith(os.path.realpath(repo.directory) + os.sep)
    if "BLENDER_USER_EXTENSIONS" in os.environ:  # the tests' own temporary user folder, not the user's
        assert path.startswith(os.path.realpath(os.environ["BLENDER_USER_EXTENSIONS"]))
    assert f"{ADDON_MODULE}.solver" in sys.modules
    assert f"{ADDON_MODULE}.linepose_addon.properties" in sys.modules


def test_scene_pointer_and_data_model(scene):
    settings = scene.linepose
    photo = settings.photos.add()
    photo.name = "p"
    line = photo.lines_2d.add()
    line.p1 = (1.5, 2.5)
    assert tuple(line.p2) == (0.0, 0.0)
    assert photo.focal_unit == 'MM' and settings.snap_edges and not settings.live_solve
    assert tuple(photo.rotation) == (1, 0, 0, 0, 1, 0, 0, 0, 1)


def test_build_command_line(tmp_path):
    import subprocess

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    tool = os.path.join(root, "tools", "build_extension.py")
    ok = subprocess.run([sys.executable, tool, "--output-dir", str(tmp_path)], capture_output=True, text=True,
                        check=False, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.strip() == str(tmp_path / "linepose-0.1.0.zip")
    bad = subprocess.run([sys.executable, tool, "--output-dir", str(tmp_path), "--blender-ext", "/nonexistent.py"],
                         capture_output=True, text=True, check=False, timeout=300)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == ["build_extension: blender_ext.py not found: /nonexistent.py"]
