"""Memory that comes back: a web worker returns what a heavy answer took (issue 18).

A gunicorn worker booted at 131-143 MB ended at 205-695 MB after heavy requests and
never came down: the arrays of a 200-agent run (tens of MB) are freed by numpy, but
glibc keeps the pages. Two of glibc's own settings, applied once per process
(:func:`configure_allocator`, from :func:`app.server.create_app`, so before gunicorn
forks its workers):

* ``M_MMAP_THRESHOLD`` fixed at 1 MiB: an allocation above it gets its own mapping,
  returned to the system when it is freed (glibc otherwise raises the threshold after
  each large free, up to 32 MB, and the next large arrays land in the heap, where a
  fragment left on top keeps the whole heap);
* ``M_TRIM_THRESHOLD`` 4 MiB: the top of the heap is given back beyond that much;
* ``M_ARENA_MAX`` 2: a worker's request threads (gunicorn's ``--threads 4``) share two
  heaps instead of one each (glibc's default allows 8 per core), so memory one thread
  freed is found by the next instead of staying in its own arena (the usual
  ``MALLOC_ARENA_MAX=2`` of threaded Python servers).

And after a request, at most once every :data:`TRIM_EVERY` seconds and only when the
process holds :data:`TRIM_ABOVE` times its boot size or more, ``malloc_trim(0)``
returns the free pages inside the heap too (:func:`trim_after_requests`). Not glibc
(macOS, musl): nothing is done. The figures are in docs/RELIABILITY.md
(``python tests/load/classroom.py``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
import time

__all__ = ["configure_allocator", "trim_after_requests", "rss_bytes", "TRIM_EVERY", "TRIM_ABOVE",
           "MMAP_THRESHOLD", "TRIM_THRESHOLD", "ARENA_MAX"]

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD, _M_ARENA_MAX = -1, -3, -8
MMAP_THRESHOLD = 1024 * 1024
TRIM_THRESHOLD = 4 * 1024 * 1024
ARENA_MAX = 2
#: Seconds between two trims of one process.
TRIM_EVERY = 5.0
#: A trim is tried when the process's RSS is this many times its size at boot.
TRIM_ABOVE = 1.15


def _libc():
    if not ctypes.util.find_library("c"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"))
        libc.mallopt, libc.malloc_trim             # glibc only
    except (OSError, AttributeError):
        return None
    return libc


def configure_allocator() -> bool:
    """Fix glibc's mmap and trim thresholds and its number of arenas for this process (and
    the ones it forks); False where the allocator is not glibc's."""
    libc = _libc()
    if libc is None:
        return False
    return bool(libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and \
        bool(libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)) and \
        bool(libc.mallopt(_M_ARENA_MAX, ARENA_MAX))


def rss_bytes() -> int:
    """This process's resident set size (Linux ``/proc``; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def trim_after_requests(server) -> None:
    """After each request of ``server`` (a Flask app): ``malloc_trim(0)`` when due (see the
    module docstring). The boot size is read in each process at its first request."""
    libc = _libc()
    if libc is None:
        return
    lock = threading.Lock()
    state = {"pid": None, "boot": 0, "last": 0.0}

    from flask import request

    from .preload import is_warm_up

    @server.teardown_request
    def _trim(_exc=None):
        if is_warm_up(request):          # the master's answers before the fork (app.preload)
            return
        now = time.monotonic()
        if now - state["last"] < TRIM_EVERY and state["pid"] == os.getpid():
            return
        if not lock.acquire(blocking=False):
            return
        try:
            if state["pid"] != os.getpid():          # a forked worker: its own boot size
                state.update(pid=os.getpid(), boot=rss_bytes(), last=now)
                return
            state["last"] = now
            if rss_bytes() > TRIM_ABOVE * state["boot"]:
                libc.malloc_trim(0)
        finally:
            lock.release()
