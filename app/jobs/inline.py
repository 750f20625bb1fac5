"""One small sweep at a time per web process, answered in its Start request.

A sweep small enough (:func:`app.compute.sweep.inline_fits`) runs in the web worker that
received the click instead of a background job: no fork, no poll, one answer
(docs/PERFORMANCE.md, section 11). Its batch has a wall-clock budget the engine keeps
(:data:`app.compute.sweep.INLINE_SECONDS`), and at most one runs at once in each web
process (:func:`inline_slot`): a second Start arriving meanwhile in the same process goes
to the background job, which has its own per-machine limit
(:func:`app.jobs.background.max_jobs`) and yields the CPU (nice 10). So a class's
γ changes never queue behind more than one quarter-second sweep per worker.

The slot is a non-blocking semaphore kept in the Flask app's ``extensions`` (per
process, like the heavy slot of :mod:`app.limits.validation`), not module state; outside
a request (tests, scripts) there is no slot to share and the sweep may always run.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

__all__ = ["inline_slot"]

_KEY = "etc_consensus_inline_sweep"


@contextmanager
def inline_slot():
    """Yield True while holding this web process's inline-sweep slot, False when another
    request holds it (never waits); True outside a request."""
    import flask

    if not flask.has_app_context():
        yield True
        return
    # dict.setdefault is atomic: two first requests racing keep one semaphore
    sem = flask.current_app.extensions.setdefault(_KEY, threading.BoundedSemaphore(1))
    if not sem.acquire(blocking=False):
        yield False
        return
    try:
        yield True
    finally:
        sem.release()
