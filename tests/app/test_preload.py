"""The master's answers before the fork (app/preload.py, issue 18).

Each check runs in a fresh interpreter: ``answer_before_fork`` freezes the garbage
collector's view of the process and loads the compiled event loop, which must not leak
into the test process.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT, capture_output=True,
                         text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_master_answers_without_starting_what_must_not_cross_the_fork():
    """The answers are real (HTTP 200, statistics in the Simulate answer), the event loop is
    loaded, the collector is frozen, and none of the per-process warm-ups ran: no fork
    server, no warm-up thread, no allocator boot size (a thread or a child started in the
    master would not survive the fork; a fork server there would be shared by every
    worker). The first request of a real client then starts them, as in a worker."""
    got = _run("""
        import gc, json, threading
        from app.server import create_app
        from app.preload import answer_before_fork, WARM_UP_ANSWERS
        import multiprocess.forkserver as fs
        from consensus.centralised import compiled

        app = create_app()
        report = answer_before_fork(app)
        before = {"fork_server": fs._forkserver._forkserver_pid,
                  "threads": sorted(t.name for t in threading.enumerate()),
                  "ready": compiled.is_ready() or not compiled.numba_available(),
                  "frozen": gc.get_freeze_count()}
        app.server.test_client().get("/_dash-layout")      # a real client's first request
        threading.Event().wait(0.5)
        after = {"fork_server": fs._forkserver._forkserver_pid is not None}
        print(json.dumps({"report": report, "before": before, "after": after,
                          "n": len(WARM_UP_ANSWERS)}))
    """)
    report, before = got["report"], got["before"]
    assert "error" not in report, report
    assert report["statuses"] == [200] * (got["n"] + 1), report
    assert before["fork_server"] is None
    assert "etc-event-loop-warm-up" not in before["threads"] and "warm-fork-server" not in before["threads"]
    assert before["ready"] and before["frozen"] > 10_000
    assert got["after"]["fork_server"]


def test_a_worker_answers_the_preloaded_scenario_as_a_fresh_process_does():
    """The master's recent-answers cache, which the workers inherit, holds Example 1's
    default answer: it must be the answer a process without the preload computes (the
    same bytes, statistics and figures)."""
    code = """
        import json
        from app.server import create_app
        from app.preload import answer_before_fork, CallbackBodies
        app = create_app()
        if {preload}:
            answer_before_fork(app)
        c = app.server.test_client()
        bodies = CallbackBodies(json.loads(c.get("/_dash-dependencies").data),
                                json.loads(c.get("/_dash-layout").data))
        r = c.post("/_dash-update-component", json=bodies.body("simulate", ["gamma-slider.value"]))
        print(json.dumps({{"status": r.status_code, "body": r.get_data(as_text=True)}}))
    """
    warm = _run(code.format(preload=True))
    cold = _run(code.format(preload=False))
    assert warm["status"] == cold["status"] == 200
    assert json.loads(warm["body"]) == json.loads(cold["body"])
    assert '"stats"' in warm["body"]


def test_a_client_cannot_mark_its_request_as_the_masters():
    """The marker is a WSGI environ key; a request's headers arrive as ``HTTP_*`` keys."""
    from flask import Flask, request

    from app.preload import WARM_UP_KEY, is_warm_up

    app = Flask(__name__)
    seen = []

    @app.route("/")
    def index():
        seen.append(is_warm_up(request))
        return "ok"

    client = app.test_client()
    client.get("/", headers={WARM_UP_KEY: "1", "Etc-Consensus-Warm-Up": "1"})
    client.get("/", environ_base={WARM_UP_KEY: True})
    assert seen == [False, True]
