# SPDX-License-Identifier: GPL-3.0-or-later
"""LinePose extension entry point.

Thin on purpose: Blender imports this package as ``bl_ext.<repo>.linepose`` and calls
``register`` / ``unregister``; everything lives in :mod:`.linepose_addon`.
"""

from .linepose_addon import register, unregister

__all__ = ["register", "unregister"]
