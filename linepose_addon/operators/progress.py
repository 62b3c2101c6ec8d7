# SPDX-License-Identifier: GPL-3.0-or-later
"""Run a LinePose job (:mod:`linepose_addon.jobs`) in the UI, Blender's way: ``start(title, steps, done)``.

The modal operator ``linepose.run_job`` runs one step of the job per timer tick, so the window keeps drawing and
taking input between steps:

- the status bar shows "LinePose <title>: <next step>" with a progress bar and "Esc: cancel", beside the report
  banner and Blender's own running jobs (the cursor shows the percentage while a step runs);
- Esc between steps cancels: :class:`~linepose_addon.jobs.JobCancelled` is thrown into the job, which puts
  everything back; undo is refused while a job runs (it would swap the data under it);
- the job's own result report comes last, so it is the one the user sees.

One job runs at a time (:func:`running`). A file load drops a running job (cancelled: its data goes with the old
file).
"""

import traceback

import bpy
from bpy.app.handlers import persistent

from ..jobs import JobCancelled, percent
from ..linetool.state import STATE
from . import USER_ERRORS

TICK = 0.05                      # seconds between steps
_CURRENT = []                    # the running _Job
_PENDING = []                    # handed from start() to the operator's invoke


class _Job:
    """A job being run: its generator and what it says it does."""

    def __init__(self, title, steps, done):
        self.title, self.steps, self.done = title, steps, done
        self.fraction, self.message = 0.0, "starting"

    def tick(self, context):
        """Run the next step (it blocks; the cursor shows the percentage meanwhile). Raises StopIteration (with
        the result) at the end, or the job's error."""
        wm = context.window_manager
        wm.progress_begin(0, 100)
        wm.progress_update(percent(self.fraction))
        try:
            item = next(self.steps)
        finally:
            wm.progress_end()
        self.fraction, self.message = item.fraction, item.message

    def cancel(self):
        """Esc between steps: the job puts everything back. Returns the error to report, if any."""
        try:
            self.steps.throw(JobCancelled())
        except JobCancelled:
            return None
        except StopIteration:
            return None
        except USER_ERRORS as exc:
            return exc
        self.steps.close()
        return None


def draw_status_bar(header, _context):
    """The status bar while a job runs: its step and progress, then what Blender's status bar always shows."""
    layout = header.layout
    job = _CURRENT[0] if _CURRENT else None
    if job is not None:
        row = layout.row(align=True)
        row.label(text=f"LinePose {job.title}:", icon='TIME')
        sub = row.row()
        sub.ui_units_x = 12
        sub.progress(factor=job.fraction, type='BAR', text=f"{job.message} {percent(job.fraction)} %")
        row.separator(factor=1.5)
        row.label(text="Cancel", icon='EVENT_ESC')
    layout.separator_spacer()
    layout.template_reports_banner()
    layout.template_running_jobs()
    layout.separator_spacer()
    layout.template_status_info()


BUSY = "A LinePose job is running: wait for it, or press Esc to cancel it"   #: why nothing else starts meanwhile


def running() -> bool:
    """True while a LinePose job runs (another one cannot start)."""
    return bool(_CURRENT or _PENDING)


def start(title, steps, done):
    """Run the job ``steps`` (a generator of :mod:`linepose_addon.jobs`) in the UI, from the current operator's
    context. ``done(result)`` gives the report at its end: (report type set, message). Returns the result of
    invoking ``linepose.run_job``."""
    _PENDING[:] = [_Job(title, steps, done)]
    return bpy.ops.linepose.run_job('INVOKE_DEFAULT')


class LINEPOSE_OT_run_job(bpy.types.Operator):
    """Run a LinePose job with progress in the status bar (Esc cancels)"""

    bl_idname = "linepose.run_job"
    bl_label = "LinePose Job"
    bl_options = {'REGISTER', 'UNDO', 'INTERNAL'}

    def invoke(self, context, event):
        if not _PENDING or _CURRENT or context.window is None:
            _PENDING.clear()
            return {'CANCELLED'}
        _CURRENT[:] = [_PENDING.pop()]
        self._timer = context.window_manager.event_timer_add(TICK, window=context.window)
        context.window_manager.modal_handler_add(self)
        context.workspace.status_text_set(draw_status_bar)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        job = _CURRENT[0] if _CURRENT else None
        if job is None:                                   # dropped by a file load
            return self._end(context, {'CANCELLED'})
        if event.type == 'ESC' and event.value == 'PRESS':
            err = job.cancel()
            self.report({'ERROR'} if err else {'WARNING'}, str(err) if err else f"{job.title} cancelled: "
                        "nothing was changed")
            return self._end(context, {'CANCELLED'})
        if event.value == 'PRESS' and event.type in {'Z', 'Y'} and (event.ctrl or event.oskey):
            self.report({'WARNING'}, f"LinePose {job.title} is running: wait for it, or press Esc to cancel it")
            return {'RUNNING_MODAL'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        return self._tick(context, job)

    def _tick(self, context, job):
        try:
            job.tick(context)
        except StopIteration as stop:
            try:
                kind, message = job.done(stop.value)
            except Exception as exc:        # a bug in the report: the job itself is done
                traceback.print_exc()
                kind, message = {'ERROR'}, f"LinePose {job.title}: done, but: {exc}"
            self.report(kind, message)
            return self._end(context, {'FINISHED'})
        except JobCancelled:
            self.report({'WARNING'}, f"{job.title} cancelled: nothing was changed")
            return self._end(context, {'CANCELLED'})
        except USER_ERRORS as exc:
            self.report({'ERROR'}, str(exc))
            return self._end(context, {'CANCELLED'})
        except Exception as exc:            # a bug: say so, keep Blender going
            traceback.print_exc()
            self.report({'ERROR'}, f"LinePose {job.title} failed: {exc}")
            return self._end(context, {'CANCELLED'})
        context.workspace.status_text_set(draw_status_bar)       # redraws the status bar
        return {'PASS_THROUGH'}

    def cancel(self, context):
        """Blender ends the operator (its area or window closed): the job is cancelled."""
        job = _CURRENT[0] if _CURRENT else None
        if job is not None:
            job.cancel()
        self._end(context, {'CANCELLED'})

    def _end(self, context, result):
        if _CURRENT:
            _CURRENT.pop()
        if getattr(self, "_timer", None) is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        restore_status_bar(context.workspace)
        return result


def restore_status_bar(workspace):
    """The line tool's keys if it runs, else Blender's own status bar."""
    from .draw import draw_status_bar as tool_status

    workspace.status_text_set(tool_status if STATE["running"] else None)


@persistent
def _on_load_pre(*_args):
    """A file is about to load: a running job is dropped (cancelled: its data goes with the old file)."""
    _PENDING.clear()
    while _CURRENT:
        job = _CURRENT.pop()
        try:
            job.cancel()
        except ReferenceError:
            pass


CLASSES = (LINEPOSE_OT_run_job,)


def register():
    if _on_load_pre not in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister():
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    _CURRENT.clear()
    _PENDING.clear()
