# SPDX-License-Identifier: GPL-3.0-or-later
"""Long work as steps (bpy only to run a BlenderJob): a generator that yields what it does next, returns a result.

A job is a generator. Each item it yields is either

- a :class:`Progress` (``fraction`` done so far, 0..1, and a ``message`` naming the step that comes next), or
- a :class:`BlenderJob`: a step that Blender itself runs as one of its jobs (Cycles' bake), which the runner
  runs (blocking, or started and waited for) before resuming the generator (it throws the step's error in);

and it returns its result (``StopIteration.value``). Whoever runs it may instead throw :class:`JobCancelled`
into it at any yield (the user pressed Esc): the generator's ``try / finally`` puts back everything it changed,
then the exception comes out again. So every yield must sit where stopping leaves nothing half done.

- :func:`run_inline` runs a job to its end in the calling code (scripts, ``--background``, operators called from
  Python): a BlenderJob runs blocking, ``progress(fraction, message)`` is called at each Progress;
- ``operators/progress.py`` runs it in the UI from a timer, one step per tick: the status bar shows the step and
  its percentage, Blender's own progress bar shows a BlenderJob, Esc cancels, and its result report comes last.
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


@dataclass(frozen=True)
class BlenderJob:
    """A step Blender runs as one of its own jobs: its operator ``operator`` ("object.bake") with ``kwargs``.

    Run blocking (:meth:`run_inline`: EXEC, its error is the operator's RuntimeError), or by the UI as Blender's
    job (INVOKE: Blender's progress bar in the status bar, Esc cancels), which then waits for the app handlers
    ``done_handler`` / ``cancel_handler`` (names in ``bpy.app.handlers``) before resuming the job.
    ``job_type`` is its name for ``bpy.app.is_job_running``.
    """

    operator: str
    kwargs: dict
    job_type: str
    done_handler: str
    cancel_handler: str

    def op(self):
        import bpy

        mod, name = self.operator.split(".")
        return getattr(getattr(bpy.ops, mod), name)

    def run_inline(self) -> None:
        self.op()(**self.kwargs)


def run_inline(steps, progress=None):
    """Run the job ``steps`` (a generator, see the module docstring) to its end; returns its result.

    ``progress(fraction, message)`` is called at each Progress. A BlenderJob runs blocking; its error is thrown
    into the job (which cleans up) and comes out of here.
    """
    try:
        item = next(steps)
        while True:
            if isinstance(item, BlenderJob):
                try:
                    item.run_inline()
                except Exception as exc:  # the step's own error: the job cleans up and re-raises it
                    item = steps.throw(exc)
                    continue
            elif progress is not None:
                progress(item.fraction, item.message)
            item = next(steps)
    except StopIteration as stop:
        return stop.value


def percent(fraction) -> int:
    """A Progress fraction as a whole percentage, 0..100."""
    return int(round(100.0 * min(max(float(fraction), 0.0), 1.0)))
