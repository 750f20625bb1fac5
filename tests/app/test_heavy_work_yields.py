"""Heavy work yields the CPU to the class's interactive answers (issue 18): a sweep's job
process and the export browser run at a lower priority than the web workers."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from app.jobs import background


def _record_nice(key, progress_key, args, context):
    Path(args[0]).write_text(str(os.nice(0)))


def test_a_sweep_job_runs_at_the_jobs_niceness(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(cache))
    out = tmp_path / "nice.txt"
    mgr = background.manager()
    pid = mgr.call_job_fn("k1", _record_nice, [str(out)], {})
    assert pid > 0
    end = time.time() + 60
    while not out.exists() and time.time() < end:
        time.sleep(0.05)
    assert int(out.read_text()) == max(background.JOB_NICE, os.nice(0))
    assert os.nice(0) < background.JOB_NICE          # the web process itself is untouched


def test_yield_cpu_never_raises_the_priority():
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    q = ctx.Queue()

    def child():
        os.nice(5)
        q.put((background.yield_cpu(3), background.yield_cpu(12), os.nice(0)))

    p = ctx.Process(target=child)
    p.start()
    got = q.get(timeout=30)
    p.join(30)
    base = os.nice(0)
    assert got == (base + 5, max(12, base + 5), max(12, base + 5))


@pytest.mark.skipif(not __import__("shutil").which("nice"), reason="no nice(1) here")
def test_the_export_browser_starts_under_nice():
    from consensus.drawing import renderer

    cls = renderer._browser_cls([])
    # the command choreographer runs (its own part stubbed: it needs a browser found on
    # disk): nice -n BROWSER_NICE <chromium> ... MARKER_FLAG
    from choreographer.browsers.chromium import Chromium

    class Probe(cls):
        def __init__(self):
            pass

    def base_cli(self):
        return ["/usr/bin/chromium", "--headless"]

    orig = Chromium.get_cli
    try:
        Chromium.get_cli = base_cli
        cli = Probe().get_cli()
    finally:
        Chromium.get_cli = orig
    assert cli[:3] == [__import__("shutil").which("nice"), "-n", str(renderer.BROWSER_NICE)]
    assert cli[3] == "/usr/bin/chromium" and renderer.MARKER_FLAG in cli
