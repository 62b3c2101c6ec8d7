# SPDX-License-Identifier: GPL-3.0-or-later
"""Long work as steps (no bpy): a generator that yields what it does next and returns a result.

A job is a generator. Each item it yields is a :class:`Progress`: the ``fraction`` done so far (0..1) and a
``message`` naming the step that comes next. It returns its result (``StopIteration.value``). A job that waits
for work it started on worker threads yields the same Progress again every fraction of a second meanwhile, so
the UI gets its turn; a repeated Progress is reported once.

Whoever runs it may instead throw :class:`JobCancelled` into it at any yield (the user pressed Esc): the
generator's ``try / finally`` puts back everything it changed, then the exception comes out again. So every
yield must sit where stopping leaves nothing half done, and no step should block for long (well under a second):
the UI runs between steps.

- :func:`run_inline` runs a job to its end in the calling code (scripts, ``--background``, operators called from
  Python): ``progress(fraction, message)`` is called at each Progress;
- ``operators/progress.py`` runs it in the UI from a timer, one step per tick: the status bar shows the step and
  its percentage, Esc cancels, and its result report comes last.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Progress:
    """Yielded by a job before a step: how much is done (0..1) and what comes next."""

    fraction: float
    message: str


class JobCancelled(Exception):
    """Thrown into a job when the user cancels it (Esc); the job cleans up and lets it out again."""


def run_inline(steps, progress=None):
    """Run the job ``steps`` (a generator, see the module docstring) to its end; returns its result.

    ``progress(fraction, message)`` is called at each Progress (once for a repeated one). A step's error comes
    out of here (the job has cleaned up).
    """
    last = None
    while True:
        try:
            item = next(steps)
        except StopIteration as stop:
            return stop.value
        if progress is not None and item != last:
            progress(item.fraction, item.message)
        last = item


def resumed(first, steps):
    """The job ``steps`` whose first Progress ``first`` was already taken (e.g. to report bad input before
    starting it), with its result (which ``itertools.chain`` would drop)."""
    yield first
    return (yield from steps)


def percent(fraction) -> int:
    """A Progress fraction as a whole percentage, 0..100."""
    return int(round(100.0 * min(max(float(fraction), 0.0), 1.0)))
