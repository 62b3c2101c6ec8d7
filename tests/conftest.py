# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared pytest set-up.

- The repository root is put on ``sys.path`` so ``import solver`` works in the plain-Python solver tests.
- Blender's user directories are pointed at a fresh temporary directory *before* anything imports ``bpy``
  (the ``bpy`` wheel reads them at import), so tests never touch the real user's preferences/extensions.
- ``linepose`` (session fixture): builds the extension zip with tools/build_extension.py, installs and enables
  it through Blender's real path (``bpy.ops.extensions.package_install_files(repo="user_default",
  enable_on_install=True)``) and returns the add-on module ``bl_ext.user_default.linepose``.
- ``scene`` (function fixture): an empty file (``wm.read_homefile(use_empty=True)``, which keeps the add-on
  enabled) and its scene.
- tests/gui/ runs only with ``LINEPOSE_GUI_TESTS=1``; otherwise its tests are skipped.
"""

import importlib
import os
import shutil
import sys
import tempfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

_USER_DIR = tempfile.mkdtemp(prefix="linepose-blender-user-")
if "bpy" not in sys.modules:  # (inside a running Blender the folders are fixed already: leave them alone)
    os.environ["BLENDER_USER_RESOURCES"] = _USER_DIR
    for _var, _sub in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                       ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "datafiles")):
        os.environ[_var] = os.path.join(_USER_DIR, _sub)

ADDON_MODULE = "bl_ext.user_default.linepose"


def pytest_collection_modifyitems(config, items):
    if os.environ.get("LINEPOSE_GUI_TESTS") == "1":
        return
    skip = pytest.mark.skip(reason="GUI tests run only with LINEPOSE_GUI_TESTS=1")
    gui_dir = os.path.join(ROOT, "tests", "gui") + os.sep
    for item in items:
        if str(item.fspath).startswith(gui_dir):
            item.add_marker(skip)


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_USER_DIR, ignore_errors=True)


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory):
    """Path of a freshly built dist zip (built into a temporary directory)."""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    try:
        import build_extension
    finally:
        sys.path.pop(0)
    return build_extension.build(ROOT, str(tmp_path_factory.mktemp("dist")))


@pytest.fixture(scope="session")
def linepose(extension_zip):
    """The installed and enabled add-on module ``bl_ext.user_default.linepose``."""
    import bpy

    if ADDON_MODULE not in bpy.context.preferences.addons:
        result = bpy.ops.extensions.package_install_files(
            filepath=extension_zip, repo="user_default", enable_on_install=True)
        assert result == {'FINISHED'}, result
    assert ADDON_MODULE in bpy.context.preferences.addons
    return importlib.import_module(ADDON_MODULE)


@pytest.fixture
def scene(linepose):
    """An empty file's scene, with the add-on enabled."""
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene
