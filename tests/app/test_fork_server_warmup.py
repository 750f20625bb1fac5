"""The fork server that sweep jobs start from is started by a process's first request.

Its imports take 1-2 s; started when the Sweep tab opened, a quick first Start still
waited for them (docs/PERFORMANCE.md, section 10). Each web process must start it once,
on its own first request (a gunicorn worker forked from a ``--preload`` master included),
and never at import or app creation, where the master would own it.
"""

from __future__ import annotations

import os

import pytest

import app.jobs.background as background
from app.server import create_app


@pytest.fixture
def calls(monkeypatch):
    seen = []
    monkeypatch.setattr(background, "warm_fork_server", lambda *a, **k: seen.append(os.getpid()))
    return seen


def test_not_at_creation_once_at_the_first_request(calls):
    app = create_app()
    assert calls == []
    client = app.server.test_client()
    assert client.get("/health").status_code == 200
    assert calls == [os.getpid()]
    client.get("/health")
    client.get("/")
    assert calls == [os.getpid()]


def test_again_in_a_forked_worker(calls, monkeypatch):
    app = create_app()
    client = app.server.test_client()
    client.get("/health")
    real = os.getpid()
    monkeypatch.setattr(background.os, "getpid", lambda: real + 1)   # as after gunicorn's fork
    client.get("/health")
    client.get("/health")
    assert calls == [real, real + 1]


def test_a_sweep_job_starts_with_the_event_loop_loaded():
    """Each sweep job is a fork of the fork server: the compiled event loop is loaded there
    once (app.jobs.warm_loop, last in PRELOAD), not by every job before its first batch
    (0.78 s of a 9 x 50 sweep's 0.8 s in a cold process). Where numba is absent there is
    nothing to load and the job says so."""
    import json
    import subprocess
    import sys
    import textwrap
    from pathlib import Path

    code = textwrap.dedent("""
        import json
        import multiprocess as mp
        from app.jobs.background import PRELOAD, START_METHOD

        def probe(q):
            from consensus.centralised import compiled
            q.put([compiled.is_ready(), compiled.numba_available()])

        ctx = mp.get_context(START_METHOD)
        ctx.set_forkserver_preload(list(PRELOAD))
        q = ctx.Queue()
        p = ctx.Process(target=probe, args=(q,))
        p.start()
        print(json.dumps(q.get(timeout=120)))
        p.join(30)
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).resolve().parents[2],
                         capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    ready, available = json.loads(out.stdout.strip().splitlines()[-1])
    assert ready == available
