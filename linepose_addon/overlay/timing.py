# SPDX-License-Identifier: GPL-3.0-or-later
"""Latency probe: time from a handled mouse move to the end of the overlay draw that shows its result.

The line tool calls :func:`mark_event` with the time it received the event (before updating lines / solving);
the Image Editor overlay calls :func:`frame_drawn` at the end of its draw. ``SAMPLES`` holds seconds.
"""

import time

SAMPLES = []
DRAW_SAMPLES = []      # duration of the overlay draw callback itself
_pending = [None]
MAX_SAMPLES = 2000


def mark_event(t_event=None):
    if _pending[0] is None:            # keep the oldest unanswered event: that is the lag the user sees
        _pending[0] = time.perf_counter() if t_event is None else t_event


def frame_drawn():
    t0 = _pending[0]
    if t0 is None:
        return
    _pending[0] = None
    SAMPLES.append(time.perf_counter() - t0)
    if len(SAMPLES) > MAX_SAMPLES:
        del SAMPLES[: len(SAMPLES) - MAX_SAMPLES]


def draw_done(seconds):
    DRAW_SAMPLES.append(seconds)
    if len(DRAW_SAMPLES) > MAX_SAMPLES:
        del DRAW_SAMPLES[: len(DRAW_SAMPLES) - MAX_SAMPLES]


def reset():
    SAMPLES.clear()
    DRAW_SAMPLES.clear()
    _pending[0] = None


def summary():
    """{"n", "mean_ms", "p95_ms", "max_ms", "draw_mean_ms"} of the samples so far (empty dict if none)."""
    if not SAMPLES:
        return {}
    s = sorted(SAMPLES)
    n = len(s)
    out = {"n": n, "mean_ms": 1000.0 * sum(s) / n, "p95_ms": 1000.0 * s[min(n - 1, int(0.95 * n))],
           "max_ms": 1000.0 * s[-1]}
    if DRAW_SAMPLES:
        out["draw_mean_ms"] = 1000.0 * sum(DRAW_SAMPLES) / len(DRAW_SAMPLES)
    return out
