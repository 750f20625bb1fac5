"""Budgets of the long commands: ``--max-wall``, and output paths checked before a run.

``--max-wall SECONDS`` (default :data:`DEFAULT_MAX_WALL`; ``inf`` for none) is handed
to the engine, which stops with status ``"budget"`` and keeps what it did (the event
loop looks at the clock once per instant, a sweep before every chunk). Some work has
no instant to look at the clock between: the multiprecision oracle's diagnostics
(mpmath's eigensolver on a large graph), one window of continuous control's
``T1`` search. :func:`hard_stop` bounds those: a timer :data:`GRACE` after the
budget raises :class:`BudgetStop` in the command, which prints one line naming
what was running and exits with :data:`EXIT_BUDGET`. A signal waits for the
Python interpreter, and one call into compiled code (LAPACK's dense eigensolver on
a few thousand agents, minutes) does not return to it: a watchdog thread
:data:`LAST_GRACE` later prints the same line and ends the process (``os._exit``,
the same exit code).

:func:`check_output` refuses a FIFO (writing one blocks until someone reads it), a
directory, a missing folder or an unwritable file with one line, before anything runs.
"""

from __future__ import annotations

import math
import os
import stat
import sys
import time
from contextlib import contextmanager

from ..errors import ParameterError

__all__ = ["DEFAULT_MAX_WALL", "GRACE", "LAST_GRACE", "EXIT_BUDGET", "BudgetStop", "add_arguments",
           "max_wall", "check_output", "hard_stop", "warm_event_loop"]

#: ``--max-wall`` when not given (seconds): ten minutes.
DEFAULT_MAX_WALL = 600.0

#: Seconds past the budget before :func:`hard_stop` interrupts work that did not stop
#: by itself: at least 2 s, and a tenth of the budget.
GRACE = 2.0

#: Seconds after the signal before the watchdog ends the process: at least 10 s, and a
#: tenth of the budget.
LAST_GRACE = 10.0

#: Exit code of a command stopped by its budget with no result to print.
EXIT_BUDGET = 3


class BudgetStop(BaseException):
    """The budget ran out inside work that does not look at the clock.

    A :class:`BaseException`, like :class:`KeyboardInterrupt`, so that no
    ``except Exception`` on the way swallows it.
    """


def add_arguments(q, progress: bool = True) -> None:
    """``--max-wall`` (and ``--progress``) on a subcommand's parser."""
    q.add_argument("--max-wall", default=None, metavar="SECONDS",
                   help=f"wall-clock budget: the run stops with status 'budget' and prints "
                        f"what it did (default {DEFAULT_MAX_WALL:g} s; 'inf' for none)")
    if progress:
        q.add_argument("--progress", action="store_true",
                       help="a progress line on stderr (default: on a terminal, after 3 s)")


def max_wall(args) -> float | None:
    """``--max-wall`` as seconds (None: no budget)."""
    text = getattr(args, "max_wall", None)
    if text is None:
        return DEFAULT_MAX_WALL
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"--max-wall: {text!r} is not a number of seconds") from None
    if not v > 0:
        raise ParameterError(f"--max-wall: must be positive (or inf), got {text}")
    return None if math.isinf(v) else v


def check_output(path, flag: str) -> None:
    """Refuse an output path that cannot take a file, before the run (one line naming ``flag``).

    Accepted: a new file in an existing, writable folder; an existing regular file one
    may write; a character device such as ``/dev/null``. Refused: a FIFO, a directory,
    a missing folder, an unwritable file or folder.
    """
    if path is None:
        return
    p = os.fspath(path)
    if not p:
        raise ParameterError(f"{flag}: empty path")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise ParameterError(f"{flag}: cannot write {p} ({exc.strerror})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise ParameterError(f"{flag}: {p} is a directory, not a file")
        if stat.S_ISFIFO(st.st_mode):
            raise ParameterError(f"{flag}: {p} is a FIFO (writing would block until it is "
                                 "read); give a regular file")
        if stat.S_ISSOCK(st.st_mode):
            raise ParameterError(f"{flag}: {p} is a socket; give a regular file")
        if not os.access(p, os.W_OK):
            raise ParameterError(f"{flag}: cannot write {p} (permission denied)")
        return
    folder = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(folder):
        raise ParameterError(f"{flag}: cannot write {p} (no folder {folder})")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ParameterError(f"{flag}: cannot write {p} (folder {folder} is not writable)")


def warm_event_loop(n_agents: int | None = None, n_runs: int = 1) -> None:
    """Compile (or load from numba's cache) the compiled event loop now, outside a
    budget's clock (before it starts, or in :meth:`_Clock.paused`): its one-time compile
    (17-35 s on a cold cache) is not the budgeted work, and a hard stop inside it would
    leave nothing in the cache. For the commands that run the event-based rules in
    float64 (not ``--digits``, not continuous control only); not when the batches of the
    command are small (``n_agents`` agents, ``n_runs`` runs in its largest batch: the
    CLI's simulate, a row of reproduce's Tables 4 and 5; ``n_agents`` None: always warm),
    which take the kernel's plain-Python form
    (:func:`consensus.centralised.compiled.plain_python_suffices`)."""
    from ..centralised import compiled

    if n_agents is not None and compiled.plain_python_suffices(n_agents, n_runs):
        return
    compiled.warm()


class _Clock:
    """What :func:`hard_stop` yields: :meth:`paused` takes work out of the budget."""

    def __init__(self, arm=None, disarm=None):
        self._arm, self._disarm = arm, disarm

    @contextmanager
    def paused(self):
        """The budget's clock stopped while the block runs (the compiled loop's one-time
        loading or compile, which is not the run's work), then started again with what
        was left of it."""
        if self._disarm is None:
            yield
            return
        left = self._disarm()
        try:
            yield
        finally:
            self._arm(left)


@contextmanager
def hard_stop(seconds: float | None, what: str):
    """Raise :class:`BudgetStop` in this (main) thread ``seconds`` + grace from now.

    ``what`` names the work in the message. No-op without a budget, off the main
    thread, or where ``signal.setitimer`` does not exist (Windows): there the
    engine's own budget is the only one. Yields a :class:`_Clock` whose ``paused()``
    takes a block out of the budget.
    """
    import signal
    import threading

    if seconds is None or not hasattr(signal, "setitimer") \
            or threading.current_thread() is not threading.main_thread():
        yield _Clock()
        return
    start = time.perf_counter()
    limit = seconds + max(GRACE, 0.1 * seconds)
    state = {"paused_for": 0.0, "watchdog": None}

    def _ring(signum, frame):
        raise BudgetStop(f"budget: {what} was stopped after "
                         f"{time.perf_counter() - start - state['paused_for']:.1f} s "
                         f"(--max-wall {seconds:g}) before it had a result to print")

    def _end():  # the main thread is inside compiled code: end the process
        sys.stderr.write(f"\netc-consensus: budget: {what} was stopped after "
                         f"{time.perf_counter() - start - state['paused_for']:.1f} s "
                         f"(--max-wall {seconds:g}) inside "
                         "a computation that cannot be interrupted; the process ended\n")
        sys.stderr.flush()
        os._exit(EXIT_BUDGET)

    def arm(left):
        state["watchdog"] = threading.Timer(left + max(LAST_GRACE, 0.1 * seconds), _end)
        state["watchdog"].daemon = True
        signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3))
        state["watchdog"].start()
        state["armed_at"], state["left"] = time.perf_counter(), left

    def disarm():
        state["watchdog"].cancel()
        signal.setitimer(signal.ITIMER_REAL, 0)
        now = time.perf_counter()
        state["paused_at"] = now
        return state["left"] - (now - state["armed_at"])

    def resume(left):
        state["paused_for"] += time.perf_counter() - state["paused_at"]
        arm(left)

    old = signal.signal(signal.SIGALRM, _ring)
    arm(limit)
    try:
        yield _Clock(resume, disarm)
    finally:
        state["watchdog"].cancel()
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def report_stop(exc: BudgetStop) -> int:
    """Print a :class:`BudgetStop`'s line on stderr; the exit code."""
    print(f"etc-consensus: {exc}", file=sys.stderr)
    return EXIT_BUDGET
