"""A class of 30 on one small server (issue 18): the lecture's load, measured against gunicorn.

Starts the deployment's gunicorn (``dashload.gunicorn_command``: 4 workers of 4 threads,
``--preload``) on 127.0.0.1 and drives, with the bodies the browser's renderer sends:

* **students**: 30 threads, each changing γ on Example 1 (the Simulate panels'
  callback, ``gamma-slider.value``) every 1-2 s (uniform think time between the answer
  and the next change), γ on the slider's 0.001 grid;
* **sweeps**: 2 threads, each starting the γ sweep of the Sweep tab (99 γ × 500 runs on
  a 200-agent directed ring, the dashboard's largest) through Dash's background-callback
  protocol (the start, then a poll every second as the renderer does, with the page's
  signed ``endId``) and starting it again when it ends;
* **exports**: 1 thread exporting the States figure as PNG (kaleido) back to back.

Two phases: the students alone, then the students with the sweeps and the exports;
then the heaviest answers the dashboard gives (``dashload.heavy_bodies``), one at a time.
Each reports the students' p50/p95/max latency and errors; the server's RSS (master and
workers, and PSS) is read at boot, after each phase and after an idle pause. Bounded:
every phase is at most ``MAX_PHASE`` seconds and every thread stops with it.

    python tests/load/classroom.py --students 30 --seconds 60 --json classroom.json

docs/RELIABILITY.md has the figures measured on this 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dashload  # noqa: E402  (the server, the payloads and the summaries)

MAX_STUDENTS, MAX_PHASE = 100, 600.0


def end_id(base: str) -> str:
    """The page's signed ``endId`` (Dash's per-page-load token of background handles)."""
    with urllib.request.urlopen(base + "/", timeout=30) as r:
        html = r.read().decode()
    cfg = re.search(r'<script id="_dash-config" type="application/json">(.*?)</script>', html, re.S)
    return json.loads(cfg.group(1))["end_id"]


def _post(base, body, query=""):
    data = json.dumps(body).encode()
    req = urllib.request.Request(base + "/_dash-update-component" + query, data=data, method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=dashload.REQUEST_TIMEOUT) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def _dep(payloads, needle):
    deps = dashload._get_json(payloads.base + "/_dash-dependencies")
    found = [d for d in deps if needle in d["output"] and not d.get("clientside_function")]
    if not found:
        raise RuntimeError(f"no callback for {needle!r}")
    return found[0]


class Classroom(dashload.Payloads):
    """The payloads of :mod:`dashload`, plus the sweep's start and the figure export."""

    def __init__(self, base):
        super().__init__(base)
        self.base = base
        self.deps["sweep"] = _dep(self, "sweep-result.data")
        self.deps["export"] = _dep(self, "export-fig-download.data")
        from app.state import graph_to_store
        from consensus.network import presets

        self.ring = graph_to_store(presets.directed_ring(200))

    def student(self, rng):
        gamma = round(rng.randrange(10, 990) / 1000, 3)
        return self.body("simulate", ["gamma-slider.value"], **{"gamma-slider__value": gamma})

    def sweep(self, n):
        return self.body("sweep", ["sweep-handoff.data"], **{
            "sweep-handoff__data": {"id": n}, "graph-store__data": self.ring, "sweep-rule__value": "thm5",
            "sweep-gmin__value": 0.01, "sweep-gmax__value": 0.99, "sweep-steps__value": 99,
            "sweep-runs__value": 500, "sweep-seed__value": 0})

    def export(self, n):
        return self.body("export", ["export-fig-btn.n_clicks"], **{
            "export-fig-btn__n_clicks": n, "export-figure__value": "traj", "export-format__value": "png",
            "stats__data": [{"quantity": "T1"}]})


def students(base, room, n, seconds, seed, stop):
    """``n`` students for ``seconds``: (latency s, error or None) per γ change."""
    results, lock = [], threading.Lock()
    deadline = time.perf_counter() + min(seconds, MAX_PHASE)

    def one(i):
        rng = random.Random(seed * 7919 + i)
        time.sleep(rng.uniform(0, 2))                 # the class does not start in step
        while time.perf_counter() < deadline and not stop.is_set():
            body = room.student(rng)
            t = time.perf_counter()
            try:
                status, raw = _post(base, body)
                err = dashload._check(status, raw, "stats")
            except Exception as exc:  # noqa: BLE001 -- counted, not fatal
                err = f"{type(exc).__name__}: {exc}"
            with lock:
                results.append(("gamma", time.perf_counter() - t, err))
            time.sleep(rng.uniform(1.0, 2.0))

    threads = [threading.Thread(target=one, args=(i,), daemon=True) for i in range(n)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(min(seconds, MAX_PHASE) + dashload.REQUEST_TIMEOUT + 5)
    return results


def sweeper(base, room, stop, log, k):
    """Start the 99 × 500 sweep, poll it each second until it ends, start it again."""
    token = end_id(base)
    out = {"started": 0, "finished": 0, "refused": 0, "errors": []}
    n = 0
    while not stop.is_set():
        n += 1
        body = room.sweep(n)
        status, raw = _post(base, body, f"?endId={token}")
        try:
            handle = json.loads(raw)
        except ValueError:
            out["errors"].append(f"start: HTTP {status}")
            time.sleep(1)
            continue
        if "cacheKey" not in handle:          # answered at once: refused (slots) or an error
            if "sweep: the server is already running" in raw.decode(errors="replace"):
                out["refused"] += 1
            else:
                out["errors"].append(f"start: {raw[:120]!r}")
            time.sleep(2)
            continue
        out["started"] += 1
        query = f"?endId={token}&cacheKey={handle['cacheKey']}&job={handle['job']}"
        while not stop.is_set():
            time.sleep(1.0)
            status, raw = _post(base, body, query)
            if status == 204:
                continue
            if status != 200:
                out["errors"].append(f"poll: HTTP {status}")
                break
            if b'"response"' in raw:
                out["finished"] += 1
                break
    return out


def exporter(base, room, stop):
    lat, errors, n = [], [], 0
    while not stop.is_set():
        n += 1
        t = time.perf_counter()
        status, raw = _post(base, room.export(n))
        lat.append(time.perf_counter() - t)
        if status != 200 or b"saved " not in raw:
            errors.append(f"HTTP {status}: {raw[:120]!r}")
    return {"exports": len(lat), "errors": errors[:5],
            "p50_s": round(sorted(lat)[len(lat) // 2], 2) if lat else None,
            "max_s": round(max(lat), 2) if lat else None}


def run(n_students=30, seconds=60.0, workers=4, sweeps=2, exports=1, idle=20.0, seed=0,
        log=print, heavy_requests=16, max_requests=2000) -> dict:
    proc, base = dashload.start_server(workers, max_requests=max_requests)
    report = {"students": n_students, "seconds": seconds, "workers": workers, "sweeps": sweeps,
              "exports": exports, "cpus": os.cpu_count(), "max_requests": max_requests,
              "loadavg_at_start": [round(x, 2) for x in os.getloadavg()]}
    try:
        room = Classroom(base)
        report["memory_boot"] = dashload.server_memory(proc.pid)
        dashload.run_clients(base, room, workers * 2, requests=len(dashload.KINDS), seed=seed + 7)
        stop = threading.Event()
        report["alone"] = dashload.summarise(students(base, room, n_students, seconds, seed, stop))
        report["memory_after_alone"] = dashload.server_memory(proc.pid)
        log(f"alone: {json.dumps(report['alone'])}")
        heavy, heavy_out = [], {}

        def keep(name, fn, *args):
            heavy_out[name] = fn(*args)

        for k in range(sweeps):
            heavy.append(threading.Thread(target=keep, args=(f"sweep{k}", sweeper, base, room, stop, log, k),
                                          daemon=True))
        for k in range(exports):
            heavy.append(threading.Thread(target=keep, args=(f"export{k}", exporter, base, room, stop),
                                          daemon=True))
        for th in heavy:
            th.start()
        time.sleep(3)                                 # the sweeps under way
        report["loaded"] = dashload.summarise(students(base, room, n_students, seconds, seed + 1,
                                                       threading.Event()))
        report["loadavg_loaded"] = [round(x, 2) for x in os.getloadavg()]
        stop.set()
        for th in heavy:
            th.join(dashload.REQUEST_TIMEOUT)
        report["heavy"] = heavy_out
        report["memory_after_loaded"] = dashload.server_memory(proc.pid)
        log(f"loaded: {json.dumps(report['loaded'])}; heavy: {json.dumps(heavy_out)}")
        # the heaviest answers the dashboard gives (a 200-agent ring, thm9, t_end 1e12,
        # tol 1e-300: Simulate and Compare), each worker several times: what a worker's
        # memory must come back from
        lat = []
        for k in range(heavy_requests):
            name, body, want = dashload.heavy_bodies(room)[k % 2]
            t = time.perf_counter()
            status, raw = _post(base, body)
            lat.append((name, time.perf_counter() - t, dashload._check(status, raw, want)))
        report["heavy_requests"] = dashload.summarise(lat)
        report["memory_after_heavy"] = dashload.server_memory(proc.pid)
        time.sleep(min(idle, MAX_PHASE))
        report["memory_after_idle"] = dashload.server_memory(proc.pid)
        report["loadavg_at_end"] = [round(x, 2) for x in os.getloadavg()]
    finally:
        report["server_log_tail"] = dashload.stop_server(proc)[-2000:]
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--students", type=int, default=30)
    p.add_argument("--seconds", type=float, default=60.0, help="length of each phase")
    p.add_argument("--workers", type=int, default=4)
    p.add_argument("--sweeps", type=int, default=2)
    p.add_argument("--exports", type=int, default=1)
    p.add_argument("--idle", type=float, default=20.0, help="pause before the last memory reading")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--heavy", type=int, default=16, help="heaviest requests after the lecture")
    p.add_argument("--max-requests", type=int, default=2000,
                   help="gunicorn's max_requests (the deployment's 2000; 0: workers never recycled)")
    p.add_argument("--json", help="write the report here")
    a = p.parse_args(argv)
    report = run(min(a.students, MAX_STUDENTS), a.seconds, a.workers, min(a.sweeps, 4),
                 min(a.exports, 2), a.idle, a.seed, log=lambda s: print(s, file=sys.stderr, flush=True),
                 heavy_requests=min(a.heavy, 64), max_requests=max(a.max_requests, 0))
    text = json.dumps(report, indent=2)
    if a.json:
        Path(a.json).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
