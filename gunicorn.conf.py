"""gunicorn's settings for the dashboard: the image's ``CMD`` is
``gunicorn --config /app/gunicorn.conf.py app.wsgi:server`` and pins nothing else.

Every setting follows the environment, in gunicorn's own order (later wins):

1. the defaults below (the ones tests/load measured: 4 workers of 4 threads,
   30 s timeout, the app preloaded in the master);
2. ``WEB_CONCURRENCY``: the number of worker processes (the usual variable of
   PaaS hosts; gunicorn itself reads it only when no config sets ``workers``);
3. ``GUNICORN_CMD_ARGS``: any gunicorn flag, e.g. ``"--workers 8 --threads 2"``
   or ``"--bind 127.0.0.1:9000"``, read by gunicorn after this file;
4. flags on the command line (``docker run IMAGE gunicorn --config ... --workers 2 ...``).

Stopping (``docker stop``: SIGTERM, then SIGKILL after 10 s): workers get
:data:`graceful_timeout` to finish their requests, then the master kills them;
each worker, as it exits, kills the export browser and the sweep's job
processes it started (:func:`worker_exit`); the master then ends the jobs of workers
that were recycled (:func:`on_exit`). docs/RELIABILITY.md has the measured stop times.
"""

import os
import sys


def _whole(name, default, low, high):
    """``$name`` as a whole number in [low, high], else one line on stderr and exit 2."""
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not low <= value <= high:
        print(f"gunicorn.conf.py: {name} must be a whole number from {low} to {high}, got {text!r}",
              file=sys.stderr)
        raise SystemExit(2)
    return value


bind = ["0.0.0.0:8050"]
workers = _whole("WEB_CONCURRENCY", 4, 1, 64)
threads = 4
timeout = 30
#: Seconds a stopping worker has to finish its requests (every callback answers within
#: its 10 s budget or is cut off; a sweep runs in a job process, not in the request).
#: Below docker stop's 10 s, so a stop never ends in SIGKILL.
graceful_timeout = 3
preload_app = True
#: A worker is replaced by a fresh fork of the master after this many requests (plus up to
#: :data:`max_requests_jitter`, so that the workers do not all go at once): what a worker's
#: memory gained over its life comes back (issue 18). Its requests in flight are answered
#: first; its sweep jobs run on (:func:`worker_exit`). ``ETC_CONSENSUS_MAX_REQUESTS``, 0 for
#: never. A backstop, not the main defence (the answers before the fork are): a worker's
#: growth has flattened by 2,000 answers, and each recycle costs a new fork server and
#: export browser (at 500, a class's loaded p95 was 565 ms against 191 ms without:
#: docs/RELIABILITY.md, "A class of 30").
max_requests = _whole("ETC_CONSENSUS_MAX_REQUESTS", 2000, 0, 10 ** 9)
max_requests_jitter = max_requests // 4
loglevel = "warning"
#: No control socket (gunicorn >= 24 opens ~/.gunicorn/gunicorn.ctl, one path for every
#: gunicorn of the user: two servers would take each other's). Nothing here uses it.
control_socket_disable = True
#: gunicorn's heartbeat files in memory (the image's /tmp), not on a possibly slow disk.
worker_tmp_dir = "/dev/shm" if os.path.isdir("/dev/shm") else None


def recycle_grace() -> float:
    """Seconds a recycled worker gives its requests in flight before it exits, instead of
    :data:`graceful_timeout` (a stop's): the longest answer's own bounds, an export's
    (its browser's start, its wait for the browser and its render:
    ``consensus.drawing.renderer``'s ``START_SECONDS + QUEUE_SECONDS + RENDER_SECONDS``).
    With 3 s a recycling worker cut exports off ("Remote end closed connection without
    response")."""
    from consensus.drawing import renderer

    return renderer.START_SECONDS + renderer.QUEUE_SECONDS + renderer.RENDER_SECONDS


def pre_request(worker, req):
    """The request that makes ``worker`` reach its ``max_requests`` (gunicorn then stops
    accepting and exits once its requests in flight are answered): give those requests
    :func:`recycle_grace`. The master's own stop still ends every worker after
    :data:`graceful_timeout`."""
    if worker.nr + 1 >= worker.max_requests:
        grace = recycle_grace()
        if worker.cfg.graceful_timeout < grace:
            worker.cfg.set("graceful_timeout", int(grace))


def on_starting(server):
    """The master, before anything: it adopts its workers' orphans, so that a recycled
    worker's sweep jobs stay in the server's process tree (app/jobs/shutdown.py)."""
    from app.jobs.shutdown import adopt_orphans

    adopt_orphans()


def when_ready(server):
    """The master, its app loaded (``preload_app``) and its workers not yet forked: give the
    first answers once here, so that every worker shares what they load instead of loading
    it again (app/preload.py; docs/RELIABILITY.md, "A class of 30")."""
    if not server.cfg.preload_app:
        return
    try:
        from app.preload import answer_before_fork
        from app.wsgi import app

        report = answer_before_fork(app)
    except Exception as exc:                    # the server starts regardless
        server.log.warning("no answers before the fork: %s", exc)
        return
    if report.get("error") or any(s != 200 for s in report["statuses"]):
        server.log.warning("answers before the fork: %s", report)


def worker_exit(server, worker):
    """A worker is exiting (its requests answered or its graceful time up): end the export
    browser (kaleido's Chromium) and the sweep's fork server and job processes it started,
    then exit without the interpreter's 1-3 s teardown (app/jobs/shutdown.py). A worker
    recycled after its ``max_requests`` leaves its sweep jobs running: they finish under
    the master and any worker answers their polls. A worker that never booted exits the
    usual way, with the code that tells the master why."""
    try:
        from app.jobs.shutdown import end_children, exit_now, recycled
    except Exception as exc:                    # a stop must not fail on the clean-up
        server.log.warning("worker %s: no clean-up at exit: %s", worker.pid, exc)
        return
    end_children(keep_jobs=recycled(worker))
    if getattr(worker, "booted", False):
        exit_now(getattr(worker, "etc_exit_code", 0))


def worker_abort(worker):
    """A worker past its ``timeout`` (SIGABRT from the master) exits with code 1, as
    gunicorn's own exit would: ``worker_exit`` keeps it."""
    worker.etc_exit_code = 1


def on_exit(server):
    """The master's last step: gunicorn's ``Arbiter.halt`` calls this, its workers gone and
    its pid file removed, just before ``sys.exit(exit_status)``. Exit with that status now,
    without the interpreter's teardown of the preloaded app (0.8-3 s measured, the longest
    part of a stop). Where the caller is not ``halt`` (another gunicorn), the usual exit."""
    try:                                        # a recycled worker's sweep jobs, adopted
        from app.jobs.shutdown import end_children

        end_children()
    except Exception as exc:                    # noqa: BLE001 -- the stop goes on
        server.log.warning("no clean-up at exit: %s", exc)
    status = sys._getframe(1).f_locals.get("exit_status")
    if sys._getframe(1).f_code.co_name == "halt" and isinstance(status, int):
        from app.jobs.shutdown import exit_now

        exit_now(status)
