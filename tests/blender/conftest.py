# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures of the add-on tests (bpy wheel).

- ``extension_zip`` (session): a freshly built dist zip (``addon_session.build_zip``, i.e.
  tools/build_extension.py) in a temporary directory.
- ``linepose`` (session): that zip installed and enabled through Blender's real path
  (``addon_session.install_zip``: ``bpy.ops.extensions.package_install_files(repo="user_default",
  enable_on_install=True)``); the add-on module ``bl_ext.user_default.linepose``.
- ``scene`` (function): an empty file (``wm.read_homefile(use_empty=True)``, which keeps the add-on enabled) and
  its scene.
- ``sample`` (function): a copy of examples/sample in ``tmp_path`` with its building.blend open; the folder.
- ``synthetic_photo`` (function): a factory, ``synthetic_photo(width, height, fx, n_lines=..., seed=...)``, that
  adds a photo of a ``solver.synthetic`` problem with its lines paired (``lp_helpers.synthetic_photo``).
"""

import functools
import importlib
import os

import addon_session
import lp_helpers
import pytest

ADDON_MODULE = "bl_ext.user_default.linepose"


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory):
    """Path of a freshly built dist zip (built into a temporary directory)."""
    return addon_session.build_zip(str(tmp_path_factory.mktemp("dist")))


@pytest.fixture(scope="session")
def linepose(extension_zip):
    """The installed and enabled add-on module ``bl_ext.user_default.linepose``."""
    import bpy

    if ADDON_MODULE not in bpy.context.preferences.addons:
        assert addon_session.install_zip(extension_zip, "user_default") == ADDON_MODULE
    assert ADDON_MODULE in bpy.context.preferences.addons
    return importlib.import_module(ADDON_MODULE)


@pytest.fixture
def scene(linepose):
    """An empty file's scene, with the add-on enabled."""
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    assert linepose.__name__ in bpy.context.preferences.addons
    return bpy.context.scene


@pytest.fixture
def sample(linepose, tmp_path):
    """Path of a copy of examples/sample (tests never write into the repository) whose building.blend is open."""
    import bpy

    d = lp_helpers.copy_sample(tmp_path)
    bpy.ops.wm.open_mainfile(filepath=os.path.join(d, "building.blend"))
    assert linepose.__name__ in bpy.context.preferences.addons
    return d


@pytest.fixture
def synthetic_photo(linepose, scene):
    """``synthetic_photo(width, height, fx, *, cx=None, cy=None, n_lines=0, n_points=0, seed=0, min_px=60.0,
    add_lines=True, name="synthetic")`` -> ``lp_helpers.SyntheticPhoto`` (the photo and its problem)."""
    return functools.partial(lp_helpers.synthetic_photo, linepose, scene)
