# SPDX-License-Identifier: GPL-3.0-or-later
"""Look-up and removal in a photo's collections (lines by uid, pairs and point pairs by index)."""

from __future__ import annotations

from ..properties import LinePoseError


def index_of(collection, uid: int) -> int:
    """Index of the item with ``uid`` in ``collection``, or -1."""
    for i, item in enumerate(collection):
        if item.uid == uid:
            return i
    return -1


def remove_at(photo, collection: str, active: str, what: str, index: int | None) -> None:
    """Remove item ``index`` (default: the active one) of ``photo.<collection>``; the next one becomes active.

    ``active`` names the photo's active-index property, ``what`` the item in the error message. LinePoseError
    (nothing removed) for an index out of range.
    """
    items = getattr(photo, collection)
    i = getattr(photo, active) if index is None else index
    if not 0 <= i < len(items):
        raise LinePoseError(f"No {what} at index {i} ({len(items)} {what}s)")
    items.remove(i)
    setattr(photo, active, min(max(i, 0), max(len(items) - 1, 0)))
