# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender side of LinePose.

Every module named in ``MODULES`` (relative to this package) is imported at registration and may define:

- ``CLASSES``: a tuple of bpy classes, registered in order (and unregistered in reverse order);
- ``register()`` / ``unregister()``: optional hooks for everything that is not a class (properties on
  ``bpy.types`` pointers, draw handlers, app handlers, keymaps), called after / before its classes.

Other parts add their module names to ``MODULES``; the order matters only in that ``properties`` comes first
(operators and panels use its types).
"""

import importlib

MODULES = (
    "properties",
    "operators.photos",
    "operators.lens",
    "operators.lines",
    "operators.pairs",
    "operators.points",
    "operators.solve",
    "operators.camera_ops",
    "operators.io",
    "operators.texture",
    "operators.detect",
    "operators.detect_box",
    "operators.progress",
    "overlay",
    "overlay.detections",
    "operators.draw",
    "operators.ui_ops",
    "panels",
    "panels_detect",
)

_registered = []  # (module, classes) in registration order


def _modules():
    for name in MODULES:
        yield importlib.import_module("." + name, __package__)


def register():
    import bpy

    if _registered:  # registered twice without unregister (e.g. a reload): start clean
        unregister()
    try:
        for module in _modules():
            classes = tuple(getattr(module, "CLASSES", ()))
            done = []
            try:
                for cls in classes:
                    bpy.utils.register_class(cls)
                    done.append(cls)
                hook = getattr(module, "register", None)
                if hook is not None:
                    hook()
            except Exception:
                for cls in reversed(done):
                    bpy.utils.unregister_class(cls)
                raise
            _registered.append((module, classes))
    except Exception:
        unregister()
        raise


def unregister():
    import bpy

    while _registered:
        module, classes = _registered.pop()
        hook = getattr(module, "unregister", None)
        if hook is not None:
            hook()
        for cls in reversed(classes):
            if getattr(cls, "is_registered", True):
                bpy.utils.unregister_class(cls)
