"""A web process's exit: end every process it started, then leave at once.

A gunicorn worker starts, over its life, the export browser (kaleido's
Chromium and its helper processes), a ``multiprocess`` fork server with the
sweep's job processes under it, and multiprocess's resource tracker. Left to
themselves they outlive the worker (a sweep runs on to its 120 s budget) or
hold its exit up, and ``docker stop`` then waits for them until its SIGKILL.
gunicorn.conf.py's ``worker_exit`` calls :func:`end_children` and then
:func:`exit_now`; RELIABILITY.md has the measured stop times.

A worker recycled after its ``max_requests`` (:func:`recycled`) is not a stop: it leaves
its sweep jobs running. The master adopts them (:func:`adopt_orphans`, from
``on_starting``) and ends them at its own exit (``on_exit``).
"""

from __future__ import annotations

import logging
import os
import sys

__all__ = ["end_children", "exit_now", "adopt_orphans", "recycled"]

#: prctl(2)'s option that makes a process the reaper of its orphaned descendants.
_PR_SET_CHILD_SUBREAPER = 36


def recycled(worker) -> bool:
    """Whether gunicorn's ``worker`` is exiting because it served its ``max_requests``
    (gunicorn then starts another in its place), not because the server stops."""
    return getattr(worker, "nr", 0) >= getattr(worker, "max_requests", float("inf"))


def adopt_orphans() -> bool:
    """Make this process (gunicorn's master) the parent of its descendants' orphans (Linux's
    child subreaper; in a container the master is PID 1 and is so already). A recycled
    worker's sweep jobs then run on as the master's children, which its stop ends
    (:func:`end_children` in ``on_exit``) and a Cancel still reaches
    (:func:`app.jobs.background._is_job_process`). False where the system has no such
    call: the orphans then go to init and run to their own budget."""
    import ctypes
    import ctypes.util

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        return libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _job_trees(procs) -> set[int]:
    """The pids among ``procs`` that are sweep jobs (children of a fork server) or their
    descendants."""
    import psutil

    from .background import _is_job_process

    jobs = set()
    for p in procs:
        if _is_job_process(p.pid):             # the same test a Cancel passes
            jobs.add(p.pid)
            try:
                jobs.update(c.pid for c in p.children(recursive=True))
            except psutil.Error:
                continue
    return jobs


def end_children(wait: float = 0.5, keep_jobs: bool = False) -> int:
    """SIGTERM every descendant of this process, SIGKILL those still there after ``wait``
    seconds; returns how many there were. Only this process's own descendants are
    touched (psutil's process tree, no names matched). ``keep_jobs`` (a recycled worker):
    the sweep's job processes are left running (their results go to the shared cache,
    which every worker serves) and this process stops waiting for them at its exit.
    Chromium and the job processes end on SIGTERM; multiprocess's resource tracker ignores it and gets the SIGKILL.
    A process that has ended counts as gone while still a zombie: its parent (Chromium's
    own, or this one, which is about to exit) reaps it, and waiting for that cost 1 s."""
    import psutil

    if "consensus.drawing.renderer" in sys.modules:      # an export ran here: its own stop
        from consensus.drawing.renderer import renderer   # also removes Chromium's profile

        renderer().stop()
    try:
        kids = psutil.Process().children(recursive=True)
    except psutil.Error:
        return 0
    if keep_jobs:
        kept = _job_trees(kids)
        kids = [p for p in kids if p.pid not in kept]
        _forget_children(kept)
    for p in kids:
        try:
            p.terminate()
        except psutil.Error:
            pass
    alive = _wait(kids, wait)
    for p in alive:
        try:
            p.kill()
        except psutil.Error:
            pass
    _wait(alive, 1.0)
    return len(kids)


def _forget_children(pids) -> None:
    """Drop the processes ``pids`` from multiprocess's children of this process, whose
    ``atexit`` handler would otherwise wait for each to end."""
    if "multiprocess.process" not in sys.modules:
        return
    children = sys.modules["multiprocess.process"]._children
    for p in list(children):
        if getattr(p, "pid", None) in pids:
            children.discard(p)


def _wait(procs, timeout: float) -> list:
    """``procs`` still running (not ended, not zombies) after at most ``timeout`` seconds."""
    import time

    import psutil

    def running(p):
        try:
            return p.status() != psutil.STATUS_ZOMBIE
        except psutil.Error:
            return False

    end = time.monotonic() + timeout
    alive = [p for p in procs if running(p)]
    while alive and time.monotonic() < end:
        time.sleep(0.02)
        alive = [p for p in alive if running(p)]
    return alive


def exit_now(code: int = 0) -> None:
    """Run the ``atexit`` handlers (logging's flush, multiprocess's clean-up of its temporary
    folder), flush the standard streams and end the process without the interpreter's
    teardown (freeing every module of the dashboard took 1-3 s per process, measured, in
    the stop's critical path). Call only when nothing is left to do: requests answered,
    children ended (:func:`end_children`); the job cache (SQLite) is consistent at every commit."""
    import atexit

    try:
        atexit._run_exitfuncs()             # what a normal exit runs before the teardown
    except Exception:                       # noqa: BLE001 -- the exit goes on regardless
        pass
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)
