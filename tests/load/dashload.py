"""Load and soak test of the dashboard under gunicorn (loopback only, bounded).

Starts ``gunicorn app.wsgi:server`` on 127.0.0.1 with several workers and
drives N concurrent clients x M real callback requests each, then (optionally)
a timed soak, reporting errors, p50/p95 latency and the server's memory
(RSS of the gunicorn master + workers from /proc).

The requests are the ones the browser sends: the bodies are built from the
server's own ``/_dash-dependencies`` (callback map) and ``/_dash-layout``
(initial property values), in the format captured from headless Chromium's
network log (``output``, ``outputs``, ``inputs``, ``state``, ``changedPropIds``).
Each client cycles through

* ``gamma``: the Simulate panels after a new gamma (``gamma-slider.value``);
* ``diagnostics``: the diagnostics card after the same change;
* ``rule``: the Simulate panels after choosing another rule (``rule.value``);
* ``formula``: the rule's formula (``rule.value``);
* ``compare``: Compare rules, Run clicked (5 rules on the graph).

Full run (docs/RELIABILITY.md)::

    python tests/load/dashload.py --clients 50 --requests 20 --soak 120 --workers 4

The CI smoke version is tests/load/test_load_smoke.py (5 clients x 3 requests).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:       # run as a script from a checkout: its app and consensus
    sys.path.insert(0, str(ROOT))
from app.preload import CallbackBodies  # noqa: E402  (the bodies the renderer sends)

HOST = "127.0.0.1"          # loopback only: never bind or drive anything else
KINDS = ("gamma", "diagnostics", "rule", "formula", "compare")
RULES = ("thm5", "cor3", "thm6", "thm9", "continuous")
#: Hard bounds, whatever the arguments say.
MAX_CLIENTS, MAX_REQUESTS, MAX_SOAK = 200, 200, 600.0
REQUEST_TIMEOUT = 60.0


# ---------------------------------------------------------------- the server

def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def gunicorn_command(port: int, workers: int, timeout: int = 30, max_requests: int = 2000,
                     max_requests_jitter: int | None = None) -> list[str]:
    """The deployment's settings (gunicorn.conf.py's defaults, which the image's CMD reads) as flags,
    with a loopback bind; tests/test_deployment.py keeps the two equal. Run from the checkout,
    gunicorn also reads ./gunicorn.conf.py (its hooks: the fast stop, the answers before the
    fork, the recycled workers' jobs), the flags win."""
    jitter = max_requests // 4 if max_requests_jitter is None else max_requests_jitter
    return [sys.executable, "-m", "gunicorn", "--bind", f"{HOST}:{port}", "--workers", str(workers),
            "--threads", "4", "--timeout", str(timeout), "--preload", "--log-level", "warning",
            "--max-requests", str(max_requests), "--max-requests-jitter", str(jitter),
            "app.wsgi:server"]


def start_server(workers: int, port: int | None = None, timeout_s: float = 60.0, **flags):
    """gunicorn in a subprocess; returns (process, base URL) once /health answers. ``flags``
    go to :func:`gunicorn_command`."""
    port = port or free_port()
    proc = subprocess.Popen(gunicorn_command(port, workers, **flags), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    base = f"http://{HOST}:{port}"
    end = time.time() + timeout_s
    while time.time() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"gunicorn exited: {proc.stdout.read().decode(errors='replace')}")
        try:
            with urllib.request.urlopen(base + "/health", timeout=2) as r:
                if r.status == 200 and len(worker_pids(proc.pid)) == workers:
                    return proc, base
        except (urllib.error.URLError, ConnectionError, OSError):
            pass
        time.sleep(0.2)
    stop_server(proc)
    raise RuntimeError("gunicorn did not answer /health in time")


def stop_server(proc) -> str:
    """Stop the gunicorn master we started (by its pid) and return its log."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)     # graceful: in-flight requests finish first
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read().decode(errors="replace") if proc.stdout else ""


def worker_pids(master: int) -> list[int]:
    """The master's worker processes: its gunicorn children. The master also adopts its
    descendants' orphans (gunicorn.conf.py's ``on_starting``): the sweep jobs of recycled
    workers (forks of a fork server) and the export browser's crash handlers, which detach
    from the browser's tree and end with it; those are not workers."""
    try:
        text = Path(f"/proc/{master}/task/{master}/children").read_text()
    except OSError:
        return []
    out = []
    for p in text.split():
        try:
            cmd = Path(f"/proc/{p}/cmdline").read_bytes()
        except OSError:
            continue
        if b"gunicorn" in cmd and b"multiprocess.forkserver" not in cmd:
            out.append(int(p))
    return out


def _kib(path: str, field: str) -> int:
    try:
        for line in Path(path).read_text().splitlines():
            if line.startswith(field):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def server_memory(master: int) -> dict:
    """RSS (MiB) of the master, of each worker, and their total; PSS total too; and each
    worker's RSS split into its anonymous pages (``RssAnon``: heap, arrays, caches) and
    its file pages (``RssFile``: shared libraries and modules paged in), and its private
    memory (USS: ``Private_Clean`` + ``Private_Dirty``).

    RSS counts the pages a worker shares with the master (``--preload``,
    copy-on-write) once per process; PSS splits them, so its total is the
    real footprint. A freshly forked worker's RSS leaves out the file pages it has not
    touched yet (the master's libraries are not in its page tables until it faults them
    in): its growth from boot includes shared code paged in, which ``RssFile`` shows.
    """
    workers = worker_pids(master)
    per = [_kib(f"/proc/{p}/status", "VmRSS:") / 1024 for p in workers]
    anon = [_kib(f"/proc/{p}/status", "RssAnon:") / 1024 for p in workers]
    files = [_kib(f"/proc/{p}/status", "RssFile:") / 1024 for p in workers]
    uss = [(_kib(f"/proc/{p}/smaps_rollup", "Private_Clean:")
            + _kib(f"/proc/{p}/smaps_rollup", "Private_Dirty:")) / 1024 for p in workers]
    m = _kib(f"/proc/{master}/status", "VmRSS:") / 1024
    pss = sum(_kib(f"/proc/{p}/smaps_rollup", "Pss:") for p in [master, *workers]) / 1024
    return {"master_mib": round(m, 1), "workers_mib": [round(x, 1) for x in per],
            "workers_anon_mib": [round(x, 1) for x in anon],
            "workers_file_mib": [round(x, 1) for x in files],
            "workers_private_mib": [round(x, 1) for x in uss],
            "total_mib": round(m + sum(per), 1), "pss_total_mib": round(pss, 1),
            "n_workers": len(workers), "worker_pids": workers}


# ---------------------------------------------------------------- the payloads

def _get_json(url):
    with urllib.request.urlopen(url, timeout=REQUEST_TIMEOUT) as r:
        return json.loads(r.read())


class Payloads(CallbackBodies):
    """Request bodies for the driven callbacks, from the live callback map and layout
    (the bodies are built as the master's own answers before the fork build them:
    :class:`app.preload.CallbackBodies`)."""

    def __init__(self, base: str):
        super().__init__(_get_json(base + "/_dash-dependencies"), _get_json(base + "/_dash-layout"))

    def request(self, kind: str, rng: random.Random) -> tuple[dict, str]:
        """(body, output id that must be in the answer) for one request of ``kind``."""
        gamma = round(rng.uniform(0.1, 0.95), 3)
        rule = rng.choice(RULES)
        if kind == "gamma":
            return self.body("simulate", ["gamma-slider.value"], **{"gamma-slider__value": gamma}), "stats"
        if kind == "diagnostics":
            return self.body("diagnostics", ["gamma-slider.value"],
                             **{"gamma-slider__value": gamma}), "diagnostics"
        if kind == "rule":
            return self.body("simulate", ["rule.value"], **{"rule__value": rule,
                                                             "gamma-slider__value": gamma}), "stats"
        if kind == "formula":
            return self.body("formula", ["rule.value"], **{"rule__value": rule}), "rule-formula"
        if kind == "compare":
            return self.body("compare", ["compare-run.n_clicks"], **{
                "compare-run__n_clicks": rng.randint(1, 99), "tabs__value": "compare",
                "gamma-slider__value": gamma, "compare-rules__value": list(RULES)}), "compare-table"
        raise ValueError(kind)


# ---------------------------------------------------------------- the clients

def _post(base, body):
    data = json.dumps(body).encode()
    req = urllib.request.Request(base + "/_dash-update-component", data=data, method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=REQUEST_TIMEOUT) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def _check(status, raw, want):
    """None if the answer is a correct callback response, else what is wrong."""
    if status != 200:
        return f"HTTP {status}"
    try:
        resp = json.loads(raw)["response"]
    except (ValueError, KeyError, TypeError):
        return "not a Dash callback response"
    if want not in resp:
        return f"{want} missing from the response"
    if want == "stats" and not resp["stats"].get("data"):
        return "empty statistics"
    if "msg-error" in json.dumps(resp.get("sim-msg", "")) + json.dumps(resp.get("compare-msg", "")):
        return "error message in a valid request's answer"
    return None


def run_clients(base, payloads, clients, requests=None, seconds=None, seed=0):
    """``clients`` threads, each sending ``requests`` requests (or looping for ``seconds``).

    Returns a list of (kind, latency seconds, error or None).
    """
    clients = min(int(clients), MAX_CLIENTS)
    requests = None if requests is None else min(int(requests), MAX_REQUESTS)
    deadline = None if seconds is None else time.perf_counter() + min(float(seconds), MAX_SOAK)
    results, lock = [], threading.Lock()

    def client(cid):
        rng = random.Random(seed * 1_000_003 + cid)
        k = 0
        while True:
            if requests is not None and k >= requests:
                break
            if deadline is not None and time.perf_counter() >= deadline:
                break
            if k >= MAX_REQUESTS * 100:
                break
            kind = KINDS[(cid + k) % len(KINDS)]
            body, want = payloads.request(kind, rng)
            t = time.perf_counter()
            try:
                status, raw = _post(base, body)
                err = _check(status, raw, want)
            except Exception as exc:  # noqa: BLE001 -- every failure is counted, none is fatal
                err = f"{type(exc).__name__}: {exc}"
            dt = time.perf_counter() - t
            with lock:
                results.append((kind, dt, err))
            k += 1

    with ThreadPoolExecutor(max_workers=clients) as pool:
        list(pool.map(client, range(clients)))
    return results


def heavy_bodies(payloads):
    """The heaviest requests the UI allows (issue 11): a 200-agent ring (the cap) under thm9
    with t_end 1e12 and tol 1e-300, in Simulate, and in Compare with five rules."""
    from app.state import graph_to_store
    from consensus.network import presets
    from consensus import random_x0

    heavy = {"graph-store__data": graph_to_store(presets.directed_ring(200)),
             "x0-store__data": [round(float(v), 4) for v in random_x0(200, 0)],
             "rule__value": "thm9", "t-end__value": 1e12, "tol__value": 1e-300}
    sim = payloads.body("simulate", ["t-end.value"], **heavy)
    cmp_ = payloads.body("compare", ["compare-run.n_clicks"], **{
        **heavy, "compare-run__n_clicks": 1, "tabs__value": "compare",
        "compare-rules__value": ["thm5", "cor3", "thm6", "thm9", "continuous"]})
    return [("heavy-simulate", sim, "stats"), ("heavy-compare", cmp_, "compare-table")]


def run_attacker(base, payloads, stop, attackers=1):
    """``attackers`` threads sending :func:`heavy_bodies` back to back until ``stop`` is set.

    Returns a list of (kind, latency seconds, error or None); an answer counts as correct
    when it is a 200 callback response: with its outputs, or (kind ``...-refused``) with only
    a budget message (a heavy request stopped at its deadline).
    """
    bodies = heavy_bodies(payloads)
    results, lock = [], threading.Lock()

    def attacker(aid):
        k = aid
        while not stop.is_set():
            kind, body, want = bodies[k % len(bodies)]
            t = time.perf_counter()
            try:
                status, raw = _post(base, body)
                err = None if status == 200 else f"HTTP {status}"
                if err is None and want not in json.loads(raw).get("response", {}):
                    kind += "-refused"
            except Exception as exc:  # noqa: BLE001
                err = f"{type(exc).__name__}: {exc}"
            with lock:
                results.append((kind, time.perf_counter() - t, err))
            k += 1

    threads = [threading.Thread(target=attacker, args=(i,), daemon=True)
               for i in range(min(int(attackers), 4))]
    for t in threads:
        t.start()
    return threads, results


def summarise(results) -> dict:
    lat = sorted(dt for _, dt, _ in results)
    errors = [e for _, _, e in results if e]

    def pct(xs, q):
        if not xs:
            return None
        return round(xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))] * 1000, 1)

    by_kind = {}
    for kind in [k for k in KINDS if any(r[0] == k for r in results)] + sorted(
            {r[0] for r in results} - set(KINDS)):
        xs = sorted(dt for k, dt, _ in results if k == kind)
        if xs:
            by_kind[kind] = {"n": len(xs), "p50_ms": pct(xs, 0.5), "p95_ms": pct(xs, 0.95)}
    return {"requests": len(results), "errors": len(errors),
            "error_kinds": sorted(set(errors))[:10],
            "server_errors_5xx": sum(1 for e in errors if e.startswith("HTTP 5")),
            "p50_ms": pct(lat, 0.5), "p95_ms": pct(lat, 0.95), "max_ms": pct(lat, 1.0),
            "mean_ms": round(statistics.fmean(lat) * 1000, 1) if lat else None, "by_kind": by_kind}


def run(clients=50, requests=20, soak=120.0, workers=4, seed=0, log=print, attackers=0) -> dict:
    """The whole test: start gunicorn, warm up, burst, soak, stop. Returns the report.

    With ``attackers``, that many threads send the heaviest allowed requests during the
    burst and the soak (:func:`run_attacker`); their answers are reported apart.
    """
    proc, base = start_server(workers)
    report = {"clients": clients, "requests_per_client": requests, "soak_s": soak, "workers": workers,
              "attackers": attackers,
              "cpus": os.cpu_count(), "python": sys.version.split()[0],
              "loadavg_at_start": [round(x, 2) for x in os.getloadavg()]}
    try:
        payloads = Payloads(base)
        report["memory_idle"] = server_memory(proc.pid)
        warm = run_clients(base, payloads, workers * 2, requests=len(KINDS), seed=seed + 7)
        report["warmup"] = summarise(warm)
        report["memory_warm"] = server_memory(proc.pid)
        log(f"warm: {report['memory_warm']['total_mib']} MiB")
        # service time without queueing: one client, each kind 4 times
        report["single_client"] = summarise(run_clients(base, payloads, 1, requests=4 * len(KINDS),
                                                        seed=seed + 3))
        log(f"single client: {json.dumps(report['single_client'])}")
        stop = threading.Event()
        attack = run_attacker(base, payloads, stop, attackers) if attackers else None
        t = time.perf_counter()
        report["burst"] = summarise(run_clients(base, payloads, clients, requests=requests, seed=seed))
        report["burst"]["wall_s"] = round(time.perf_counter() - t, 1)
        report["memory_before_soak"] = server_memory(proc.pid)
        log(f"burst: {json.dumps(report['burst'])}")
        if soak:
            t = time.perf_counter()
            report["soak"] = summarise(run_clients(base, payloads, clients, seconds=soak, seed=seed + 1))
            report["soak"]["wall_s"] = round(time.perf_counter() - t, 1)
            report["memory_after_soak"] = server_memory(proc.pid)
            before = report["memory_before_soak"]["total_mib"]
            after = report["memory_after_soak"]["total_mib"]
            report["soak_memory_growth_pct"] = round(100 * (after - before) / before, 2)
            log(f"soak: {json.dumps(report['soak'])}")
        if attack is not None:
            stop.set()
            for th in attack[0]:
                th.join(REQUEST_TIMEOUT)
            report["attacker"] = summarise(attack[1])
            log(f"attacker: {json.dumps(report['attacker'])}")
        report["loadavg_at_end"] = [round(x, 2) for x in os.getloadavg()]
    finally:
        report["server_log_tail"] = stop_server(proc)[-2000:]
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--clients", type=int, default=50)
    p.add_argument("--requests", type=int, default=20)
    p.add_argument("--soak", type=float, default=120.0, help="soak seconds (0: none)")
    p.add_argument("--workers", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="write the report here")
    p.add_argument("--attackers", type=int, default=0,
                   help="threads sending the heaviest allowed requests meanwhile (at most 4)")
    a = p.parse_args(argv)
    report = run(a.clients, a.requests, a.soak, a.workers, a.seed,
                 log=lambda s: print(s, file=sys.stderr, flush=True), attackers=a.attackers)
    text = json.dumps(report, indent=1)
    if a.json:
        Path(a.json).write_text(text + "\n")
    print(text)
    bad = (report["burst"]["errors"] or report.get("soak", {}).get("errors", 0)
           or report.get("attacker", {}).get("errors", 0))
    grew = report.get("soak_memory_growth_pct", 0) >= 10
    return 1 if (bad or grew) else 0


if __name__ == "__main__":
    sys.exit(main())
