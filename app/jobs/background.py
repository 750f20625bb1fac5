"""The manager of the dashboard's background callbacks (the gamma sweep).

Dash runs a ``background=True`` callback in a child process and hands its
progress and result to the browser's polls through a cache that every web
worker can read (https://dash.plotly.com/background-callbacks). Here that
cache is a diskcache directory on the local disk: all gunicorn workers of one
machine share it, and no external service (Redis, Celery) is needed.

The directory is ``$ETC_CONSENSUS_CACHE_DIR`` if set, else
``<tempdir>/etc-consensus-cache-<uid>``. diskcache stores values with pickle,
and Dash keeps there the secret it signs job handles with, so the directory
must be this user's alone: it is created with mode 0700, and a symbolic link,
or a directory owned by another user or open to group or others in any way,
is refused. Nothing from the browser is ever unpickled: the browser's values
arrive as JSON, the server itself pickles the job and its arguments for the
child process, and only the server's own results go into the cache. Entries
expire after :data:`EXPIRE_SECONDS`.

Job processes start from a ``forkserver`` (:class:`JobManager` uses its own
``multiprocess`` context; the library's default is left alone), not by
forking the web process. A web process may run several threads (Flask's
threaded development server behind ``etc-consensus serve``), and a child
forked while another thread holds a lock inherits it locked: we measured
exactly that deadlock, a sweep job stuck forever on the class-wide lock of
Python 3.11's ``functools.cached_property`` that a concurrent request was
holding. The fork server is single-threaded and preloads the sweep's modules
(:data:`PRELOAD`), so a job starts in about 50 ms after the first (about 1 s,
which starts the fork server and waits for its imports; :func:`warm_on_first_request`
starts it when a web process answers its first request, normally the page load, so
its imports are done long before anyone reaches Start).

:class:`JobManager` also kills only job processes: a signed handle names a
process id, which the system may have handed to another process by the time
a Cancel arrives. And it lets a job ask whether anyone still reads its
progress (:func:`progress_unread`): a page that was closed or reloaded stops
polling, and its sweep stops instead of running on to its budget.

At most :func:`max_jobs` jobs run at once per server, and a job takes its
slot *before* anything is forked (:meth:`JobManager.call_job_fn`): a Start
beyond the limit starts no process at all, and its answer ("busy") is written
at once (40 concurrent Starts once spawned 39 processes, +1.7 GB, for 2 jobs
that could run). The job itself then holds the slot it was given
(:func:`job_slot`).

Slots belong to the server that started them. The cache directory is shared by
every server this user runs on the machine (a lecture's, a second one, the test
suite's), so each slot names its server instance (:func:`server_instance`: the
process that built the app, under ``gunicorn --preload`` the master, so all its
workers are one instance) and a server counts only its own; a slot whose server or
job process is gone is free at once (a killed server's leftovers held a fresh
server's slots for minutes: issue 18).
"""

from __future__ import annotations

import contextvars
import os
import stat
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from consensus import LimitExceededError

__all__ = ["cache_dir", "manager", "server_instance", "job_manager_class", "job_slot", "max_jobs",
           "progress_unread", "warm_fork_server", "warm_on_first_request", "EXPIRE_SECONDS", "START_METHOD", "PRELOAD", "LEASE_SECONDS",
           "PENDING_SECONDS", "JOB_NICE", "yield_cpu"]

#: A finished job's result is dropped from the cache after this long unread.
EXPIRE_SECONDS = 600
#: How ``multiprocess`` (the library Dash's manager starts jobs with) starts ours.
START_METHOD = "forkserver"
#: Imported once by the fork server, so that each job starts warm (app.jobs.job_env first: one
#: BLAS thread per job, set before numpy is imported; app.jobs.warm_loop: the compiled
#: event loop, loaded once here instead of by every job; app.compute.sweep_warm last: one
#: tiny sweep through the job's code, for what its first chunk imports lazily).
PRELOAD = ("app.jobs.job_env", "app.callbacks.sweep", "app.jobs.warm_loop",
           "app.compute.sweep_warm")
#: A slot whose job is older than this is free whatever its process does (a
#: sweep's own budget is 120 s); guards against a recycled process id.
LEASE_SECONDS = 180
#: A slot reserved for a job whose process has not started yet is free again after this.
PENDING_SECONDS = 30
_SLOTS_KEY = "etc-consensus:job-slots"
#: In a job process: (cache directory, progress key, result key, server instance) of the
#: job, set by _run_job.
_JOB = contextvars.ContextVar("etc_consensus_job", default=None)
#: Set while a refused job runs in the web process just to answer "busy".
_BUSY = contextvars.ContextVar("etc_consensus_busy", default=None)


def cache_dir() -> Path:
    """The cache directory, created private to this user (see the module docstring)."""
    path = Path(os.environ.get("ETC_CONSENSUS_CACHE_DIR")
                or Path(tempfile.gettempdir()) / f"etc-consensus-cache-{os.getuid()}")
    if not path.is_symlink():
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = path.lstat()
    if (not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid()
            or st.st_mode & (stat.S_IRWXG | stat.S_IRWXO)):
        raise PermissionError(f"background cache {path}: must be a directory (not a link) owned "
                              f"by this user, with no access for group or others (chmod 700 it, "
                              f"or set ETC_CONSENSUS_CACHE_DIR)")
    return path


def server_instance() -> str:
    """This process as a server instance: ``"<pid>:<start time>"`` (a recycled pid is
    another instance). The app's manager takes it when the app is built."""
    import psutil

    return f"{os.getpid()}:{psutil.Process().create_time():.3f}"


def _instance_alive(instance: str) -> bool:
    """Whether the server instance ``"<pid>:<start time>"`` still runs."""
    import psutil

    try:
        pid, started = str(instance).split(":", 1)
        return abs(psutil.Process(int(pid)).create_time() - float(started)) < 1e-3
    except (ValueError, psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
        return False


def manager():
    """A :func:`job_manager_class` instance on :func:`cache_dir`, for this server instance."""
    import diskcache
    import multiprocess

    multiprocess.get_context(START_METHOD).set_forkserver_preload(list(PRELOAD))
    mgr = job_manager_class()(diskcache.Cache(str(cache_dir())), expire=EXPIRE_SECONDS)
    mgr.instance = server_instance()
    return mgr


def warm_fork_server(wait: bool = False):
    """Start this process's fork server (and its :data:`PRELOAD` imports) in a thread, now.

    The first job of a web process otherwise pays for it: 1 s on an idle machine,
    3 s measured under load, before the sweep's first progress. The dashboard
    calls this on each web process's first request (:func:`warm_on_first_request`),
    so the server is warm by the time Start is pressed. Idempotent (``ensure_running`` holds the library's own lock
    and returns at once when the server is alive); the fork server is
    multiprocess's own per-process state, not ours. Returns the thread.
    """
    import threading

    import multiprocess.forkserver

    multiprocess.get_context(START_METHOD).set_forkserver_preload(list(PRELOAD))

    def start():
        try:
            multiprocess.forkserver.ensure_running()
        except Exception:  # noqa: BLE001 -- the first job will start it (and say why not)
            pass

    thread = threading.Thread(target=start, name="warm-fork-server", daemon=True)
    thread.start()
    if wait:
        thread.join()
    return thread


def warm_on_first_request(server) -> None:
    """Start the fork server when this web process answers its first request.

    ``ensure_running`` only launches the fork server; its :data:`PRELOAD` imports then
    take 1–2 s, and the first job waits for them. Warming when the Sweep tab opened
    left too little of that time before a quick Start (the first sweep after start-up
    showed progress after 1.23 s, a warm one after 0.77 s; docs/PERFORMANCE.md, section
    10), so the warm-up moves to the first request of the process, normally the page
    load. Not at import or in :func:`app.server.create_app`: under ``gunicorn --preload``
    the app is built in the master, and a fork server started there would be shared by
    every forked worker (nor at the master's own answers before the fork,
    :mod:`app.preload`). The set of process ids it has run in is the hook's own (a
    worker's first request runs it once per process); it holds no user data.
    """
    from flask import request

    from app.preload import is_warm_up

    warmed: set[int] = set()

    @server.before_request
    def _warm_fork_server_once():
        pid = os.getpid()
        if pid not in warmed and not is_warm_up(request):   # not in the master before the fork
            warmed.add(pid)
            warm_fork_server()


def job_manager_class():
    """``JobManager``: Dash's ``DiskcacheManager``, jobs from a fork server, guarded kills."""
    from dash import DiskcacheManager

    class JobManager(DiskcacheManager):
        def call_job_fn(self, key, job_fn, args, context):
            import multiprocess

            limit = max_jobs()
            token = f"pending:{key}"
            instance = getattr(self, "instance", None) or server_instance()
            if not _reserve(self.handle, token, limit, instance):
                # no process: the job function runs here only to write its "busy" answer
                # (its job_slot() raises at once), which the first poll then reads
                busy = contextvars.copy_context()
                busy.run(_answer_busy, job_fn, key, self._make_progress_key(key), args,
                         context, limit)
                return 0
            proc = multiprocess.get_context(START_METHOD).Process(
                target=_run_job, args=(job_fn, self.handle.directory, key,
                                       self._make_progress_key(key), args, context, instance))
            try:
                proc.start()
            except BaseException:
                _release(self.handle, token)
                raise
            _rekey(self.handle, token, proc.pid)
            return proc.pid

        def terminate_job(self, job):
            if job is not None and str(job).isdigit() and int(job) > 0 \
                    and _is_job_process(int(job), getattr(self, "instance", None)):
                import psutil

                try:
                    super().terminate_job(job)
                except psutil.NoSuchProcess:
                    pass  # it ended between the check and the kill: nothing left to stop

        def job_running(self, job):
            return str(job).isdigit() and int(job) > 0 and super().job_running(job)

    return JobManager


def _answer_busy(job_fn, key, progress_key, args, context, limit):
    _BUSY.set(limit)
    job_fn(key, progress_key, args, context)


def _live_slots(cache, now):
    """The slots still held, ``{owner: (taken at, server instance)}``: live job processes
    within their lease and recent reservations, of servers that still run."""
    import psutil

    out = {}
    for owner, held in dict(cache.get(_SLOTS_KEY, {})).items():
        if not (isinstance(held, (tuple, list)) and len(held) == 2):
            continue                        # an entry of an older version: no owner, free
        t, instance = float(held[0]), str(held[1])
        age = now - t
        if not _instance_alive(instance):
            continue                        # its server is gone: free at once
        if str(owner).startswith("pending:"):
            if age < PENDING_SECONDS:
                out[owner] = (t, instance)
        elif age < LEASE_SECONDS and psutil.pid_exists(int(owner)):
            out[int(owner)] = (t, instance)
    return out


def _reserve(cache, owner, limit, instance) -> bool:
    """Take one of server ``instance``'s slots for ``owner`` in one transaction; False
    when that server's are all taken (other servers' slots are theirs)."""
    with cache.transact():
        now = time.time()
        slots = _live_slots(cache, now)
        free = sum(1 for _, inst in slots.values() if inst == instance) < limit
        if free:
            slots[owner] = (now, instance)
        cache.set(_SLOTS_KEY, slots)
    return free


def _rekey(cache, token, pid) -> None:
    """The reservation ``token`` now belongs to the started process ``pid``."""
    with cache.transact():
        slots = dict(cache.get(_SLOTS_KEY, {}))
        if token in slots:                  # else the job has taken it over already
            slots[int(pid)] = slots.pop(token)
            cache.set(_SLOTS_KEY, slots)


def _release(cache, owner) -> None:
    with cache.transact():
        slots = dict(cache.get(_SLOTS_KEY, {}))
        slots.pop(owner, None)
        cache.set(_SLOTS_KEY, slots)


#: The niceness of a job process: a sweep takes the CPU the web workers leave (at nice 10
#: a competing web worker gets about 90% of a core against it, CFS weights 1024 : 110), so
#: a class's γ changes are answered first and the sweeps use the time between them
#: (issue 18). Not 19 (98%): a sweep then crawls whenever anything else runs.
JOB_NICE = 10


def yield_cpu(nice: int = JOB_NICE) -> int:
    """Lower this process's CPU priority to ``nice`` (never raises it); its new niceness."""
    try:
        now = os.nice(0)
        return os.nice(max(0, int(nice) - now)) if now < nice else now
    except (AttributeError, OSError):          # no os.nice (Windows): priority unchanged
        return 0


def _run_job(job_fn, directory, key, progress_key, args, context, instance):
    """A job process's entry point: yield the CPU to the web workers (:func:`yield_cpu`),
    note where its progress goes, then run Dash's job."""
    yield_cpu()
    _JOB.set((directory, progress_key, key, instance))
    job_fn(key, progress_key, args, context)


FORK_SERVER_MARK = "multiprocess.forkserver"


def _is_job_process(pid: int, instance: str | None = None) -> bool:
    """Whether ``pid`` is one of our jobs: this user's child of a ``multiprocess`` fork
    server, or, given the server ``instance`` (``"<pid>:<start time>"`` of the process
    that built the app: gunicorn's master), such a job whose web worker was recycled
    (gunicorn's ``max_requests``): its fork server gone, it runs on as a child of the
    master, which adopts it (:func:`app.jobs.shutdown.adopt_orphans`). A job is a fork of
    its fork server, so it carries the fork server's command line; the fork server itself
    is a web worker's child, never the master's."""
    import psutil

    try:
        proc = psutil.Process(pid)
        parent = proc.parent()
        if parent is None or proc.uids().real != os.getuid():
            return False
        if FORK_SERVER_MARK in " ".join(parent.cmdline()):
            return True
        return (instance is not None and FORK_SERVER_MARK in " ".join(proc.cmdline())
                and f"{parent.pid}:{parent.create_time():.3f}" == instance)
    except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
        return False


def progress_unread():
    """In a job: whether the progress it published last is still unread; None elsewhere.

    Dash's poll (every ``interval`` of the callback) deletes the entry it reads.
    """
    job = _JOB.get()
    if job is None:
        return None
    import diskcache

    directory, progress_key = job[0], job[1]
    with diskcache.Cache(directory) as cache:
        return progress_key in cache


def max_jobs() -> int:
    """Background jobs that may run at once on one server.

    ``$ETC_CONSENSUS_MAX_JOBS``, else the number of cores (at least 2). Every
    job is CPU-bound, so more than that would only slow every user down,
    the Simulate tab included.
    """
    env = os.environ.get("ETC_CONSENSUS_MAX_JOBS", "").strip()
    if env:
        try:
            value = int(env)
        except ValueError:
            raise LimitExceededError(f"ETC_CONSENSUS_MAX_JOBS: must be a whole number, got {env!r}") from None
        if value < 1:
            raise LimitExceededError(f"ETC_CONSENSUS_MAX_JOBS: must be at least 1, got {value}")
        return value
    return max(2, os.cpu_count() or 2)


@contextmanager
def job_slot(limit: int | None = None):
    """Hold one of this server's :func:`max_jobs` job slots while the block runs.

    The slots live in the shared cache (one dict, changed inside a diskcache
    transaction, so every worker and job process sees one count). A slot is
    free again when its job ends, or when its process is gone (Cancel kills
    the job, which never reaches its ``finally``), or after
    :data:`LEASE_SECONDS`. Raises :class:`~consensus.LimitExceededError` when
    all slots are taken.
    """
    import diskcache

    refused = _BUSY.get()
    limit = (refused or max_jobs()) if limit is None else limit
    message = (f"sweep: the server is already running {limit} sweep{'s' if limit != 1 else ''}, "
               f"its limit; try again in a moment")
    if refused is not None:                 # refused before any process was started
        raise LimitExceededError(message)
    job = _JOB.get()            # in a job: the manager's own directory, whatever the env says
    cache = diskcache.Cache(job[0] if job else str(cache_dir()))
    me = os.getpid()
    try:
        with cache.transact():              # the slot call_job_fn took before the fork?
            slots = _live_slots(cache, time.time())
            token = f"pending:{job[2]}" if job else None
            held = job is not None and (me in slots or token in slots)
            if token in slots:
                slots[me] = slots.pop(token)
                cache.set(_SLOTS_KEY, slots)
        if not held and not _reserve(cache, me, limit, job[3] if job else server_instance()):
            raise LimitExceededError(message)
        try:
            yield
        finally:
            _release(cache, me)
    finally:
        cache.close()
