# SPDX-License-Identifier: GPL-3.0-or-later
"""LinePose operators, one module per family; each module has a ``CLASSES`` tuple (see linepose_addon.MODULES)."""
