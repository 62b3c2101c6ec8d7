# SPDX-License-Identifier: GPL-3.0-or-later
"""Callbacks of the add-on's RNA properties (``poll=``, ``update=``, ``get=``, ``set=``).

This module must import nothing, ``bpy`` above all. The ``bpy`` wheel of Blender 4.2 keeps one reference to
every PropertyGroup class after ``unregister_class``; through the class's annotations it keeps each callback
alive, and with it the callback's module globals (which Python does not clear at exit once the module object
itself is gone). Blender 4.2 and 4.5 shut themselves down only when the ``bpy`` module is freed at interpreter
exit, so a callback whose globals hold ``bpy`` stops that shutdown, and the process crashes in a static
destructor after Python has ended (SIGSEGV at exit). Callbacks defined
here hold only this module's globals, which reach nothing of Blender; a callback that needs ``bpy`` or another
add-on module imports it inside its body.
tests/blender/test_clean_exit.py checks that registering and unregistering the add-on leaves a clean exit.
"""


def is_camera_object(_self, obj) -> bool:
    """``poll`` of a PointerProperty to Object: only camera objects can be picked."""
    return obj.type == 'CAMERA'


def active_photo_changed(settings, context) -> None:
    """``update`` of ``LinePoseSettings.active_photo_index``: the Image Editors show the photo chosen in the list."""
    from .editors import show_photo

    i = settings.active_photo_index
    if 0 <= i < len(settings.photos):
        show_photo(context, settings.photos[i])
