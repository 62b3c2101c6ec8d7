# SPDX-License-Identifier: GPL-3.0-or-later
"""Set-up shared by the whole suite (tests/blender/conftest.py holds the add-on fixtures).

- Blender's user directories are pointed at a fresh temporary directory *before* anything imports ``bpy``
  (the ``bpy`` wheel reads them at import), so tests never touch the real user's preferences/extensions
  (``addon_session.isolated_user_dirs``, the same as the example scripts; removed at exit).
- tests/gui/ runs only with ``LINEPOSE_GUI_TESTS=1``; otherwise its tests are skipped.

``import solver`` and ``import addon_session`` work through ``pythonpath`` in tests/pytest.ini.
"""

import os
import sys

import addon_session
import pytest

if "bpy" not in sys.modules:  # (inside a running Blender the folders are fixed already: leave them alone)
    addon_session.isolated_user_dirs(prefix="linepose-blender-user-")

GUI_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "gui") + os.sep


def pytest_collection_modifyitems(items):
    if os.environ.get("LINEPOSE_GUI_TESTS") == "1":
        return
    skip = pytest.mark.skip(reason="GUI tests run only with LINEPOSE_GUI_TESTS=1")
    for item in items:
        if str(item.fspath).startswith(GUI_DIR):
            item.add_marker(skip)
