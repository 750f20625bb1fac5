"""CI smoke version of the load test: gunicorn with 2 workers, 5 clients x 3 requests.

No latency or memory thresholds here (the full run is in docs/RELIABILITY.md):
every request must get a correct callback answer, none a 5xx, and the real
server must answer its health route with the security headers.
"""

from __future__ import annotations

import json
import urllib.request

import pytest

import dashload


@pytest.fixture(scope="module")
def server():
    proc, base = dashload.start_server(workers=2)
    try:
        yield proc, base
    finally:
        log = dashload.stop_server(proc)
        assert "Traceback" not in log, log[-2000:]


def test_the_workers_share_what_the_master_loaded(server):
    """After the page's first answers, a worker's private memory is a small part of its
    RSS: the master gave such answers before the fork (gunicorn.conf.py's ``when_ready``,
    app/preload.py), so the modules, the compiled event loop and the caches they load are
    shared. Without it a worker's own first answers loaded them privately: 147 of its 225
    MiB were its own after the page's first requests, against 21 of 193 with it (issue 18)."""
    proc, base = server
    payloads = dashload.Payloads(base)
    results = dashload.run_clients(base, payloads, clients=4, requests=2)
    assert dashload.summarise(results)["errors"] == 0
    mem = dashload.server_memory(proc.pid)
    for rss, private in zip(mem["workers_mib"], mem["workers_private_mib"]):
        assert private < 0.4 * rss, mem


def test_health_and_headers_under_gunicorn(server):
    _, base = server
    with urllib.request.urlopen(base + "/health", timeout=10) as r:
        assert r.status == 200 and json.loads(r.read()) == {"status": "ok"}
    with urllib.request.urlopen(base + "/", timeout=10) as r:
        assert r.headers["X-Content-Type-Options"] == "nosniff"
        assert "frame-ancestors 'none'" in r.headers["Content-Security-Policy"]


def test_smoke_load_no_errors(server):
    proc, base = server
    payloads = dashload.Payloads(base)
    results = dashload.run_clients(base, payloads, clients=5, requests=3)
    report = dashload.summarise(results)
    assert report["requests"] == 15
    assert report["server_errors_5xx"] == 0
    assert report["errors"] == 0, report["error_kinds"]
    assert {k for k, _, _ in results} == set(dashload.KINDS)
    assert dashload.server_memory(proc.pid)["n_workers"] == 2


def test_oversized_upload_answered_under_gunicorn(server):
    """A body beyond MAX_CONTENT_LENGTH gets the upload message, not a reset or a 500."""
    from app import ids
    from app.server import MAX_REQUEST_BYTES

    _, base = server
    body = b'{"output": "x", "inputs": [{"id": "upload", "property": "contents", "value": "' \
        + b"A" * (MAX_REQUEST_BYTES + 1) + b'"}]}'
    req = urllib.request.Request(base + "/_dash-update-component", data=body, method="POST",
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        assert r.status == 200
        answer = json.loads(r.read())["response"]
    assert set(answer) == {ids.UPLOAD_MSG} and "5 MB" in json.dumps(answer)
