# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators present after install/enable; disabling the add-on removes every class, handler and
``Scene.linepose``; enabling it again brings everything back."""

import importlib

import addon_utils
import bpy
import pytest

ADDON = "bl_ext.user_default.linepose"

CORE_OPERATORS = {
    # idname: changes data (so it must be undoable)
    "add_photo": True, "add_photo_from_image": True, "remove_photo": True,
    "add_lines_3d": True, "remove_line_3d": True, "remove_line_2d": True,
    "pair": True, "unpair": True, "solve": True, "create_camera": True, "look_through": True,
    "import_pairs": True, "export_pairs": False,
}


def _all_classes(linepose):
    pkg = linepose.linepose_addon
    classes = []
    for name in pkg.MODULES:
        mod = importlib.import_module(f"{pkg.__name__}.{name}")
        classes.extend(getattr(mod, "CLASSES", ()))
    return classes


def _addon_handlers():
    found = []
    for name in dir(bpy.app.handlers):
        lst = getattr(bpy.app.handlers, name)
        if isinstance(lst, list):
            found.extend(f for f in lst if getattr(f, "__module__", "").startswith(ADDON))
    return found


@pytest.mark.usefixtures("linepose")
def test_core_operators_present_and_undoable():
    for op, undo in CORE_OPERATORS.items():
        cls = getattr(bpy.types, f"LINEPOSE_OT_{op}", None)
        assert cls is not None, op
        assert hasattr(bpy.ops.linepose, op)
        assert ('UNDO' in cls.bl_options) == undo, op
        assert cls.__doc__ and cls.__doc__.strip(), f"{op} needs a description (tooltip)"


@pytest.mark.parametrize("op, message", [
    ("solve", "No photo: add a photo first"),
    ("remove_photo", "No photo"),
    ("pair", "No photo"),
    ("create_camera", "No photo"),
    ("export_pairs", "No photo"),
])
@pytest.mark.usefixtures("scene")
def test_disabled_operators_say_why(op, message):
    assert not getattr(bpy.ops.linepose, op).poll()
    with pytest.raises(RuntimeError, match=message):
        getattr(bpy.ops.linepose, op)()


@pytest.mark.usefixtures("scene")
def test_poll_messages_with_a_photo():
    img = bpy.data.images.new("img", 64, 48)
    assert bpy.ops.linepose.add_photo_from_image(image=img.name) == {'FINISHED'}
    with pytest.raises(RuntimeError, match="No enabled pairs"):
        bpy.ops.linepose.solve()
    with pytest.raises(RuntimeError, match="not solved yet"):
        bpy.ops.linepose.create_camera()
    with pytest.raises(RuntimeError, match="Enter Edit Mode"):
        bpy.ops.linepose.add_lines_3d()
    with pytest.raises(RuntimeError, match="No active 2D line"):
        bpy.ops.linepose.pair()


@pytest.mark.usefixtures("scene")
def test_unregister_removes_everything_and_register_restores(linepose):
    classes = _all_classes(linepose)
    assert classes and all(c.is_registered for c in classes)
    assert hasattr(bpy.types.Scene, "linepose")
    had_handlers = bool(_addon_handlers())

    addon_utils.disable(ADDON, default_set=True)
    try:
        assert ADDON not in bpy.context.preferences.addons
        assert not any(c.is_registered for c in classes)
        assert not hasattr(bpy.types.Scene, "linepose")
        assert not hasattr(bpy.types, "LINEPOSE_OT_solve")
        assert _addon_handlers() == []
        assert linepose.linepose_addon._registered == []
        overlay = importlib.import_module(f"{ADDON}.linepose_addon.overlay")
        assert getattr(overlay, "_handles", []) == []
        kc = bpy.context.window_manager.keyconfigs.addon
        if kc is not None:
            assert not [kmi for km in kc.keymaps for kmi in km.keymap_items if kmi.idname.startswith("linepose.")]
    finally:
        addon_utils.enable(ADDON, default_set=True)
    assert ADDON in bpy.context.preferences.addons
    assert hasattr(bpy.types.Scene, "linepose") and hasattr(bpy.types, "LINEPOSE_OT_solve")
    assert bool(_addon_handlers()) == had_handlers
    bpy.ops.wm.read_homefile(use_empty=True)
    img = bpy.data.images.new("img", 64, 48)
    assert bpy.ops.linepose.add_photo_from_image(image=img.name) == {'FINISHED'}
    assert len(bpy.context.scene.linepose.photos) == 1
