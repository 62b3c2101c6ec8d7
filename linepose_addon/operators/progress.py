# SPDX-License-Identifier: GPL-3.0-or-later
"""Run a LinePose job (:mod:`linepose_addon.jobs`) in the UI, Blender's way: ``start(title, steps, done)``.

The modal operator ``linepose.run_job`` runs one step of the job per timer tick, so the window keeps drawing and
taking input between steps:

- the status bar shows "LinePose <title>: <next step>" with a progress bar and "Esc: cancel", beside the report
  banner and Blender's own job progress (the cursor shows the percentage while one of LinePose's steps runs);
- a :class:`~linepose_addon.jobs.BlenderJob` (Cycles' bake) runs as Blender's own job: its progress bar in the
  status bar, the interface free meanwhile, Esc cancels it; the job resumes when Blender's app handler says it
  ended (``object_bake_complete`` / ``object_bake_cancel``);
- Esc between steps cancels: :class:`~linepose_addon.jobs.JobCancelled` is thrown into the job, which puts
  everything back; undo is refused while a job runs (it would swap the data under it);
- the job's own result report comes last: after the one of Blender's operator (Cycles' "Baking map saved to
  internal image", posted when that operator's modal handler ends), so it is the one the user sees.

One job runs at a time (:func:`running`). A file load drops a running job: its data goes with the old file.
"""

import traceback

import bpy
from bpy.app.handlers import persistent

from ..jobs import BlenderJob, JobCancelled, percent
from ..linetool.state import STATE
from . import USER_ERRORS

TICK = 0.05                      # seconds between steps
_CURRENT = []                    # the running _Job
_PENDING = []                    # handed from start() to the operator's invoke
_ABANDONED = []                  # jobs dropped while Blender ran a step for them (kept, never resumed)


class _Job:
    """A job being run: its generator, what it says it does, and the Blender job it waits for."""

    def __init__(self, title, steps, done):
        self.title, self.steps, self.done = title, steps, done
        self.fraction, self.message = 0.0, "starting"
        self.waiting = None          # the BlenderJob Blender runs now
        self.ended = None            # "done" / "cancelled", from Blender's handlers
        self.settle = 0              # ticks since Blender's job ended (its operator reports first)
        self._listeners = []

    # -- Blender's job
    def _listen(self, item):
        def on_done(*_args):
            self.ended = self.ended or "done"

        def on_cancel(*_args):
            self.ended = "cancelled"

        for name, fn in ((item.done_handler, on_done), (item.cancel_handler, on_cancel)):
            getattr(bpy.app.handlers, name).append(fn)
            self._listeners.append((name, fn))

    def stop_listening(self):
        while self._listeners:
            name, fn = self._listeners.pop()
            handlers = getattr(bpy.app.handlers, name)
            if fn in handlers:
                handlers.remove(fn)

    def _start_blender_job(self, context, item):
        """Start ``item`` as Blender's job (from a 3D Viewport if there is one: Cycles would otherwise show its
        target in the Image Editor it was started from). Returns the job's next item if Blender refused."""
        self._listen(item)
        try:
            with _blender_job_context(context):
                res = item.op()('INVOKE_DEFAULT', **item.kwargs)
        except RuntimeError as exc:
            self.stop_listening()
            return self.steps.throw(exc)
        if 'RUNNING_MODAL' not in res:
            self.stop_listening()
            return self.steps.throw(RuntimeError("Blender did not start the job (is another bake running?)"))
        self.waiting, self.ended, self.settle = item, None, 0
        return None

    # -- one tick
    def tick(self, context):
        """Run the next step. Raises StopIteration (with the result) at the end, or the job's error."""
        if self.waiting is not None:
            if self.ended is None or bpy.app.is_job_running(self.waiting.job_type):
                return
            self.settle += 1
            if self.settle < 2:              # Blender's own operator ends (and reports) at the next event
                return
            ended, self.waiting, self.ended = self.ended, None, None
            self.stop_listening()
            item = self.steps.throw(JobCancelled()) if ended == "cancelled" else self._blocking(context, None)
        else:
            item = self._blocking(context, None)
        while isinstance(item, BlenderJob):
            item = self._start_blender_job(context, item)
            if item is None:
                return
        self.fraction, self.message = item.fraction, item.message

    def _blocking(self, context, value):
        """One of LinePose's own steps (it blocks): the cursor shows the percentage meanwhile."""
        wm = context.window_manager
        wm.progress_begin(0, 100)
        wm.progress_update(percent(self.fraction))
        try:
            return self.steps.send(value)
        finally:
            wm.progress_end()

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


class _blender_job_context:
    """A context override with a 3D Viewport's main region, if the window has one."""

    def __init__(self, context):
        self.ctx = None
        win = context.window
        area = next((a for a in win.screen.areas if a.type == 'VIEW_3D'), None) if win is not None else None
        region = next((r for r in area.regions if r.type == 'WINDOW'), None) if area is not None else None
        if region is not None:
            self.ctx = context.temp_override(window=win, area=area, region=region)

    def __enter__(self):
        if self.ctx is not None:
            self.ctx.__enter__()

    def __exit__(self, *exc):
        if self.ctx is not None:
            return self.ctx.__exit__(*exc)
        return False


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
        """Blender ends the operator (its area or window closed): the job is cancelled, or, while Blender still
        runs a step of it, cancelled once that step ends."""
        job = _CURRENT[0] if _CURRENT else None
        if job is not None and job.waiting is None:
            job.cancel()
        elif job is not None:
            _finish_when_blender_is_done(job)
        self._end(context, {'CANCELLED'}, keep_listening=True)

    def _end(self, context, result, keep_listening=False):
        job = _CURRENT.pop() if _CURRENT else None
        if job is not None and not keep_listening:
            job.stop_listening()
        if getattr(self, "_timer", None) is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        _restore_status_bar(context.workspace)
        return result


def _finish_when_blender_is_done(job):
    """The runner is gone while Blender still runs a step of ``job``: cancel the job from a timer once that
    step has ended."""
    def check():
        if job.ended is None:
            return 0.5
        job.stop_listening()
        try:
            job.steps.throw(JobCancelled())
        except (JobCancelled, StopIteration, ReferenceError, *USER_ERRORS):
            pass
        return None
    bpy.app.timers.register(check, first_interval=0.5)


def _restore_status_bar(workspace):
    """The line tool's keys if it runs, else Blender's own status bar."""
    from .draw import draw_status_bar as tool_status

    workspace.status_text_set(tool_status if STATE["running"] else None)


@persistent
def _on_load_pre(*_args):
    """A file is about to load: a running job is dropped (cancelled now if it can be; if Blender runs a step of
    it, kept aside: its data goes with the old file)."""
    _PENDING.clear()
    while _CURRENT:
        job = _CURRENT.pop()
        job.stop_listening()
        if job.waiting is None:
            try:
                job.cancel()
            except ReferenceError:
                pass
        else:
            _ABANDONED.append(job)


CLASSES = (LINEPOSE_OT_run_job,)


def register():
    if _on_load_pre not in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister():
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    for job in _CURRENT + _ABANDONED:
        job.stop_listening()
    _CURRENT.clear()
    _PENDING.clear()
