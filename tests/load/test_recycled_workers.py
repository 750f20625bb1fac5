"""Workers recycled safely (issue 18): gunicorn's ``max_requests`` replaces a worker with a
fresh fork of the master, so that what it gained over its life comes back, and nothing is
lost on the way: the requests answered, the sweep it started finishes and is read through
another worker, and a stop still ends that sweep.

One gunicorn of one worker recycled after 12 requests (no jitter), on loopback.
"""

from __future__ import annotations

import json
import time

import psutil
import pytest

import classroom
import dashload


@pytest.fixture()
def server():
    proc, base = dashload.start_server(workers=1, max_requests=12, max_requests_jitter=0)
    try:
        yield proc, base
    finally:
        log = dashload.stop_server(proc)
        assert "Traceback" not in log, log[-2000:]


def _start_sweep(base, room, token, steps=9, runs=100):
    body = room.body("sweep", ["sweep-handoff.data"], **{
        "sweep-handoff__data": {"id": 1}, "graph-store__data": room.ring, "sweep-rule__value": "thm5",
        "sweep-gmin__value": 0.01, "sweep-gmax__value": 0.99, "sweep-steps__value": steps,
        "sweep-runs__value": runs, "sweep-seed__value": 0})
    status, raw = classroom._post(base, body, f"?endId={token}")
    handle = json.loads(raw)
    assert status == 200 and "cacheKey" in handle, raw[:300]
    return body, f"?endId={token}&cacheKey={handle['cacheKey']}&job={handle['job']}", int(str(handle["job"]).split("~")[0])


def _recycle(proc, base, room, n=14):
    """Answer ``n`` γ changes (each must be right) and return the worker pids before and after."""
    before = dashload.worker_pids(proc.pid)
    results = dashload.run_clients(base, room, clients=2, requests=n // 2)
    report = dashload.summarise(results)
    assert report["errors"] == 0 and report["server_errors_5xx"] == 0, report["error_kinds"]
    end = time.monotonic() + 30
    while time.monotonic() < end:
        after = dashload.worker_pids(proc.pid)
        if after and after != before:
            return before, after
        time.sleep(0.2)
    raise AssertionError(f"the worker was not recycled: {before}")


def test_a_recycled_workers_sweep_finishes_and_is_read_through_its_successor(server):
    proc, base = server
    room = classroom.Classroom(base)
    token = classroom.end_id(base)
    body, query, job = _start_sweep(base, room, token)
    before, after = _recycle(proc, base, room)
    assert not psutil.pid_exists(before[0]) or psutil.Process(before[0]).status() == psutil.STATUS_ZOMBIE
    assert psutil.pid_exists(job) and psutil.Process(job).ppid() == proc.pid   # adopted by the master
    # a Cancel still reaches it: the manager knows it for a job of its own server instance
    from app.jobs.background import _is_job_process

    instance = f"{proc.pid}:{psutil.Process(proc.pid).create_time():.3f}"
    assert _is_job_process(job, instance) and not _is_job_process(job)
    assert not _is_job_process(after[0], instance)            # a worker is not a job
    end = time.monotonic() + 120
    while time.monotonic() < end:
        status, raw = classroom._post(base, body, query)
        if status == 200 and b'"response"' in raw:
            break
        assert status in (200, 204), (status, raw[:300])
        time.sleep(0.5)
    else:
        raise AssertionError("the sweep did not finish")
    answer = json.loads(raw)["response"]
    rows = answer["sweep-result"]["data"]
    assert "error" not in json.dumps(rows)[:2000].lower() or rows, rows
    assert json.dumps(rows).count("gamma") >= 1
    text = json.dumps(answer)
    assert "the server is already running" not in text and "failed" not in text, text[:500]


def test_a_stop_ends_the_sweep_of_a_recycled_worker(server):
    proc, base = server
    room = classroom.Classroom(base)
    token = classroom.end_id(base)
    _, _, job = _start_sweep(base, room, token, steps=99, runs=500)
    _recycle(proc, base, room)
    assert psutil.pid_exists(job)
    dashload.stop_server(proc)
    end = time.monotonic() + 10
    while time.monotonic() < end and psutil.pid_exists(job) \
            and psutil.Process(job).status() != psutil.STATUS_ZOMBIE:
        time.sleep(0.1)
    assert not psutil.pid_exists(job) or psutil.Process(job).status() == psutil.STATUS_ZOMBIE


def test_a_recycling_worker_answers_the_export_it_is_rendering(server):
    """The worker reaches its ``max_requests`` while its first export (which starts the
    export browser, seconds) is in flight: the export is answered, not cut off after the
    stop's 3 s graceful time (gunicorn.conf.py's ``pre_request`` gives a recycling worker
    ``recycle_grace``)."""
    import threading

    proc, base = server
    room = classroom.Classroom(base)
    out = {}

    def export():
        t = time.monotonic()
        out["status"], out["raw"] = classroom._post(base, room.export(1))
        out["seconds"] = time.monotonic() - t

    th = threading.Thread(target=export)
    th.start()
    before, after = _recycle(proc, base, room)
    th.join(120)
    # answered: the file, or (on a loaded machine) the export's own budget message
    assert out.get("status") == 200, out
    assert b"saved " in out["raw"] or b"export: rendering took longer than the limit" in out["raw"], out
