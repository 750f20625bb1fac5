"""The compiled event loop (issue 23) against its floor, the numpy loop and the peers, in one run.

``python -m benchmarks.event_loop`` prints two markdown tables (docs/PERFORMANCE.md, sections
1 and 3), everything measured in this one process, side by side:

* **Section 1** (the paper's examples): per case, the *floor* -- one dense ``L @ x`` and
  two dot products in numpy, the least any exact loop driven from numpy must do per
  event -- then ``simulate`` on the compiled loop (the default), ``simulate`` on the
  numpy loop (``ETC_EVENT_LOOP=numpy``, the loop before issue 23), ``solve_ivp`` and
  forward Euler (``benchmarks/peers.py``). Warm: every callable once before the clock;
  median of ``--reps`` repetitions. *floor ratio* = time per event / floor.
* **Section 3** (large sparse graphs, ``benchmarks/sparse.py``): ``simulate`` per event on
  both loops, interleaved, with the sparse mat-vec of the same graph beside them.

``simulate`` runs as a user calls it, its round-off check (the noise twin) included.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, make_rule, simulate
from consensus.network.presets import random_strongly_connected

from . import peers, sparse

__all__ = ["floor_seconds", "section1_rows", "section3_rows", "main"]


def _median(fn, reps):
    ts = []
    out = None
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def floor_seconds(graph, x0, n=2000):
    """Seconds of one ``L @ x`` and two dot products in numpy (the graph's own ``L``)."""
    lap = graph.laplacian
    x = np.asarray(x0, dtype=float).copy()
    u = lap @ x
    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            u = lap @ x
            a = x @ u
            b = u @ u
        best = min(best, (time.perf_counter() - t) / n)
    del a, b
    return best


def _with_loop(loop, fn):
    old = os.environ.get("ETC_EVENT_LOOP")
    os.environ["ETC_EVENT_LOOP"] = loop
    try:
        return fn()
    finally:
        if old is None:
            os.environ.pop("ETC_EVENT_LOOP", None)
        else:
            os.environ["ETC_EVENT_LOOP"] = old


def cases():
    g200 = random_strongly_connected(200, mean_in_degree=3.0, seed=1)
    x200 = np.random.default_rng(0).uniform(-5, 5, 200)
    e1, e2 = example1(), example2()
    return [("Example 1", e1, "thm5", EXAMPLE1_X0), ("Example 1", e1, "thm7", EXAMPLE1_X0),
            ("Example 1", e1, "cor6", EXAMPLE1_X0), ("Example 1", e1, "cor3", EXAMPLE1_X0),
            ("Example 2", e2, "thm7", EXAMPLE2_X0), ("Example 2", e2, "cor6", EXAMPLE2_X0),
            ("200-agent random digraph", g200, "thm5", x200)]


def section1_rows(reps=7, quick=False):
    from consensus.centralised import compiled

    compiled.warm()
    rows = []
    for label, g, rid, x0 in (cases()[:2] if quick else cases()):
        rule = make_rule(rid, gamma=0.9)
        g.diagnostics.summary() if g.n_agents <= 400 else None
        fl = floor_seconds(g, x0)
        simulate(g, rule, x0)
        _with_loop("numpy", lambda: simulate(g, rule, x0))
        t_c, res = _median(lambda: simulate(g, rule, x0), reps)
        t_n, res_n = _with_loop("numpy", lambda: _median(lambda: simulate(g, rule, x0), reps))
        n_ev = len(res.event_times) - 1
        exact = res.event_times
        entries = [("ours, compiled loop", t_c, exact, res.T1),
                   ("ours, numpy loop (before)", t_n, res_n.event_times, res_n.T1)]
        peer_reps = max(1, reps // 2)
        t, (ev, T1) = _median(lambda: peers.solve_ivp_peer(g, rule, x0), peer_reps)
        entries.append(("solve_ivp DOP853 1e-10", t, ev, T1))
        dts = (1e-4,) if (quick or g.n_agents > 50) else (1e-4, 1e-5)
        for dt in dts:
            t, (ev, T1) = _median(lambda: peers.euler_peer(g, rule, x0, dt), peer_reps)
            entries.append((f"Euler dt={dt:g}", t, ev, T1))
        for name, t, ev, T1 in entries:
            k = min(21, len(ev), len(exact))
            err = float(np.max(np.abs(ev[:k] - exact[:k]))) if k > 1 else float("nan")
            nev = len(ev) - 1
            rows.append({"case": f"{label}, {rid}", "engine": name, "events": nev,
                         "ms": t * 1e3, "per_event_us": t / max(nev, 1) * 1e6,
                         "floor_us": fl * 1e6, "floor_ratio": t / max(nev, 1) / fl,
                         "ratio": t / t_c, "err": err, "T1_err": abs(T1 - res.T1)})
        print(f"  {label} {rid}: {n_ev} events, compiled {t_c * 1e3:.2f} ms "
              f"({t_c / n_ev * 1e6:.1f} us/event, floor {fl * 1e6:.2f} us), numpy loop "
              f"{t_n * 1e3:.2f} ms", flush=True)
    return rows


def section3_rows(quick=False, events=1000):
    from consensus.centralised import compiled

    compiled.warm()
    rows = []
    sizes = (10_000,) if quick else (10_000, 100_000)
    for m in sizes:
        gt = sparse.spanning_tree_digraph(m, 5.0, seed=0)
        gs = sparse.strongly_connected_digraph(m, 5.0, seed=0)
        for g, rid in ((gs, "thm6"), (gt, "thm8"), (gt, "thm9")):
            out = {}
            for loop in ("numpy", "auto", "numpy", "auto"):  # interleaved: the same load
                r = _with_loop(loop, lambda: sparse.per_event_cost(g, rid, events=events, reps=1))
                out.setdefault(loop, []).append(r)
            best = {k: min(v, key=lambda r: r["per_event_cpu"]) for k, v in out.items()}
            a, b = best["auto"], best["numpy"]
            rows.append({"m": m, "nnz": a["nnz"], "sccs": a["n_scc"], "rule": rid,
                         "events": a["events"], "status": a["status"],
                         "compiled_ms": a["per_event"] * 1e3, "numpy_ms": b["per_event"] * 1e3,
                         "compiled_cpu_ms": a["per_event_cpu"] * 1e3,
                         "numpy_cpu_ms": b["per_event_cpu"] * 1e3,
                         "matvec_ms": a["matvec"] * 1e3, "matvec_cpu_ms": a["matvec_cpu"] * 1e3,
                         "speedup_cpu": b["per_event_cpu"] / a["per_event_cpu"],
                         "ratio_cpu": a["per_event_cpu"] / a["matvec_cpu"],
                         "peak_mb": a["peak_mb"]})
            print(f"  m={m} {rid}: compiled {a['per_event_cpu'] * 1e3:.3f} ms/event CPU, numpy "
                  f"loop {b['per_event_cpu'] * 1e3:.3f}, mat-vec {a['matvec_cpu'] * 1e3:.3f}",
                  flush=True)
    return rows


def _fmt(v):
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return f"{v:,}"
    if v != v:
        return "n/a"
    if v == 0:
        return "0"
    return f"{v:.3g}"


def render1(rows):
    head = ["case", "engine", "events", "time [ms]", "per event [us]", "floor [us]",
            "floor ratio", "ratio to compiled", "event-time error (first 20)", "abs T1 error"]
    keys = ["case", "engine", "events", "ms", "per_event_us", "floor_us", "floor_ratio", "ratio",
            "err", "T1_err"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(out)


def render3(rows):
    head = ["m", "nnz(L)", "SCCs", "rule", "events", "status", "compiled [ms/event]",
            "numpy loop [ms/event]", "compiled CPU [ms/event]", "numpy loop CPU [ms/event]",
            "speed-up (CPU)", "mat-vec CPU [ms]", "compiled / mat-vec (CPU)", "peak [MB]"]
    keys = ["m", "nnz", "sccs", "rule", "events", "status", "compiled_ms", "numpy_ms",
            "compiled_cpu_ms", "numpy_cpu_ms", "speedup_cpu", "matvec_cpu_ms", "ratio_cpu",
            "peak_mb"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=7)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--skip", default="", help="comma-separated: 1, 3")
    args = p.parse_args(argv)
    skip = set(args.skip.split(",")) - {""}
    from .machine import machine_info  # noqa: F401 - the machine's table, when wanted

    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}", flush=True)
    t0 = time.perf_counter()
    r1 = [] if "1" in skip else section1_rows(args.reps, args.quick)
    r3 = [] if "3" in skip else section3_rows(args.quick)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"{time.perf_counter() - t0:.0f} s")
    if r1:
        print("\n" + render1(r1))
    if r3:
        print("\n" + render3(r3))


if __name__ == "__main__":
    main()
