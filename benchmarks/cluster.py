"""``python -m benchmarks.cluster``: ``etc-consensus sweep`` in-process against a dask cluster.

The user's path both ways: :func:`consensus.cli.commands.main` with ``sweep ... --json``,
once in-process and once with ``--scheduler`` pointing at a ``LocalCluster`` of
``--workers`` worker processes (one thread each, loopback), alternately, ``--reps``
times. A second ``Client`` records the cluster's task stream (dask's own record of
each task's compute time), from which come:

* the throughput (runs per second of the whole command, connection, scatter and the
  two probe blocks run in the client included) in-process and on the cluster;
* the per-task overhead ``o = (span * W - sum of compute) / N`` over the ``N`` tasks of
  the cluster phase (``span``: first task start to last task end; ``W`` workers):
  scheduling, transfer, (de)serialisation and the idle tail, per task;
* the extrapolation to ``W`` = 10 and 100 workers,
  ``T(W) = T_fixed + N (c + o) / W`` with ``c`` the mean compute of a task and
  ``T_fixed`` the command's time outside the cluster phase (measured), for the same
  sweep cut into at least ``W`` tasks.

Prints a markdown section (docs/PERFORMANCE.md, section 12), with ``uptime``'s load.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from contextlib import redirect_stdout  # noqa: E402

__all__ = ["measure", "section", "main"]


def _load() -> str:
    return "{:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _sweep(argv) -> dict:
    from consensus.cli.commands import main

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["sweep", *argv, "--json"])
    if code != 0:
        raise SystemExit(f"sweep failed with exit code {code}")
    return json.loads(buf.getvalue())


def measure(graph="scc:10000:1", rule="thm9", gammas="0.5,0.9", runs=40, chunk=2.0,
            workers=2, reps=2) -> dict:
    """Alternate in-process and cluster sweeps; return the figures (see the module)."""
    from dask.distributed import Client, LocalCluster, get_task_stream

    argv = ["--graph", graph, "--rule", rule, "--gammas", gammas, "--runs", str(runs),
            "--chunk-seconds", str(chunk), "--max-wall", "inf"]
    out = {"graph": graph, "rule": rule, "gammas": gammas, "runs": runs, "chunk": chunk,
           "workers": workers, "local": [], "cluster": [], "loads": [_load()]}
    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                      host="127.0.0.1", dashboard_address=None) as cluster, \
            Client(cluster) as client:
        out["startup"] = time.perf_counter() - t0
        addr = cluster.scheduler_address
        for _ in range(reps):
            here = _sweep(argv)
            out["local"].append(here["wall_time"])
            out["loads"].append(_load())
            with get_task_stream(client) as ts:
                there = _sweep([*argv, "--scheduler", addr])
            out["loads"].append(_load())
            tasks = [t for t in ts.data if str(t.get("key", "")).startswith("run_pairs")]
            comp = [sum(s["stop"] - s["start"] for s in t["startstops"]
                        if s["action"] == "compute") for t in tasks]
            starts = [min(s["start"] for s in t["startstops"]) for t in tasks]
            stops = [max(s["stop"] for s in t["startstops"]) for t in tasks]
            span = max(stops) - min(starts)
            out["cluster"].append({"wall": there["wall_time"], "tasks": len(tasks),
                                   "compute": sum(comp), "mean_task": statistics.fmean(comp),
                                   "span": span,
                                   "overhead": (span * workers - sum(comp)) / len(tasks)})
            out["same_rows"] = here["rows"] == there["rows"]
            out["runs_total"] = here["runs_done"]
    return out


def section(r: dict) -> str:
    """The markdown section of :func:`measure`'s figures."""
    n = r["runs_total"]
    local = statistics.median(r["local"])
    cl = r["cluster"]
    wall = statistics.median(c["wall"] for c in cl)
    o = statistics.median(c["overhead"] for c in cl)
    c_task = statistics.median(c["mean_task"] for c in cl)
    span = statistics.median(c["span"] for c in cl)
    N = int(statistics.median(c["tasks"] for c in cl))
    compute = statistics.median(c["compute"] for c in cl)
    fixed = wall - span
    W = r["workers"]
    c_run = local / n                    # a run's time in one process (fixed costs in: an
    rows = []                            # upper bound)
    for w in (10, 100):
        for scale in (1, 100):
            runs = n * scale
            tasks = min(max(N * scale, w), runs)        # a task holds one run at least
            t = fixed + -(-tasks // w) * (runs * c_run / tasks + o)
            rows.append((w, runs, t, runs / t, (runs / t) / (n / local)))
    cmd = (f"python -m benchmarks.cluster --graph {r['graph']} --rule {r['rule']} "
           f"--gammas {r['gammas']} --runs {r['runs']} --chunk {r['chunk']:g} --workers {W}")
    L = ["## 12. Sweeps on a dask cluster (`etc-consensus sweep --scheduler`)\n",
         f"`{cmd}`: the same `etc-consensus sweep ... --json` in-process and with "
         f"`--scheduler` on a `LocalCluster` of {W} worker processes (1 thread each, "
         f"127.0.0.1), alternately, {len(r['local'])} times each, medians; "
         f"{n} runs of `{r['rule']}` on `{r['graph']}` (10^4 agents, about 500 instants a "
         f"run) per sweep, in tasks of about {r['chunk']:g} s (`--chunk-seconds`). Load "
         f"average (1, 5, 15 min) before and after each run: {'; '.join(r['loads'])} "
         f"(2 cores shared with other sessions). Rows identical in-process and on the "
         f"cluster: **{r['same_rows']}**. Cluster start-up {r['startup']:.1f} s, not "
         f"counted.\n",
         "| | runs | seconds | runs/s | vs in-process |", "|---|---|---|---|---|",
         f"| in-process (measured) | {n} | {local:.1f} | {n / local:.2f} | 1.00 |",
         f"| {W} workers (measured) | {n} | {wall:.1f} | {n / wall:.2f} | "
         f"{local / wall:.2f} |"]
    for w, runs, t, thr, ratio in rows:
        L.append(f"| {w} workers (extrapolated) | {runs:,} | {t:.1f} | {thr:.1f} | "
                 f"{ratio:.1f} |")
    L += ["",
          f"Measured per task: {c_task:.2f} s of compute (dask's task stream; {N} tasks) and "
          f"**{o * 1e3:.0f} ms of overhead**, `o = (span x W - compute) / N` (span "
          f"{span:.1f} s from the first task's start to the last one's end: scheduling, "
          f"transfer, (de)serialisation, the idle tail). Outside the cluster phase the "
          f"command spent `T_fixed` = {fixed:.1f} s (connecting, the graph scattered once, "
          f"the two probe blocks run in the client, the table). The workers' compute, "
          f"{compute:.1f} s for the cluster's share of the runs, is about "
          f"{compute / max(1e-9, (n - 2) * c_run):.1f}x the in-process time of the same "
          f"runs: two workers and the other sessions share 2 cores, so 2 workers here are "
          f"no faster than one process.", "",
          f"Extrapolation, for workers with a core each: `T(W) = T_fixed + ceil(N'/W) "
          f"(R c / N' + o)`, with `c` = {c_run:.3f} s a run in one process (the in-process "
          f"sweep's time per run, its fixed costs included: an upper bound), `R` runs cut "
          f"into `N' = min(max(N, W), R)` tasks (the same sweep, and one of 100 times the runs), "
          f"`T_fixed` and `o` as measured. It assumes the scheduler keeps up (here at most "
          f"{100 / max(c_task, 1e-9):.0f} tasks a second at 100 workers; dask's documentation "
          f"puts its overhead per task below a millisecond) and that the graph's broadcast ({'~1 MB'} here, to "
          f"each worker once) stays within `T_fixed`. The fixed part does not shrink with "
          f"workers: a sweep of {n} runs gains little beyond 10 workers; one of "
          f"{100 * n:,} runs keeps 100 workers busy.", ""]
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.cluster")
    p.add_argument("--graph", default="scc:10000:1")
    p.add_argument("--rule", default="thm9")
    p.add_argument("--gammas", default="0.5,0.9")
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--chunk", type=float, default=2.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--reps", type=int, default=2)
    a = p.parse_args(argv)
    r = measure(a.graph, a.rule, a.gammas, a.runs, a.chunk, a.workers, a.reps)
    print(json.dumps(r), file=sys.stderr)
    print(section(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
