"""``python -m benchmarks [--quick] [--out PATH]``: the benchmark runner.

Runs every case in this one process, our engine and its peers one after the
other, ``--reps`` times each, and reports medians and ratios (the machine is
shared and noisy: absolute times alone say little). Prints the tables and,
unless ``--quick`` (or with an explicit ``--out``), writes
``docs/PERFORMANCE.md``.
"""

from __future__ import annotations

import os

# Single-threaded BLAS for every engine and peer (and inherited by dask's worker
# processes): on this shared 2-core machine, OpenBLAS's 2-thread level-1 kernels
# (ddot on 1e5-vectors) were measured to stall by up to ~500x under load; all the
# engines compared here are single-threaded. Override with ETC_BENCH_BLAS_THREADS.
_BLAS = os.environ.get("ETC_BENCH_BLAS_THREADS", "1")
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = _BLAS

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from consensus import make_rule, simulate  # noqa: E402
from consensus.network.presets import (EXAMPLE1_X0, EXAMPLE2_X0, example1, example2,  # noqa: E402
                               random_strongly_connected)

from . import engine_floor, event_loop, montecarlo, nullvector, peers, sparse, startup  # noqa: E402
from .machine import machine_info  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "docs" / "PERFORMANCE.md"


# --------------------------------------------------------------------------- machine
# --------------------------------------------------------------------------- helpers
def _median(fn, reps):
    ts, out = [], None
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def _fmt(v, digits=3):
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    if not np.isfinite(v):
        return "n/a"
    if v == 0:
        return "0"
    if abs(v) >= 1000 or abs(v) < 1e-3:
        return f"{v:.2e}"
    return f"{v:.{digits}g}"


def _table(headers, rows):
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(_fmt(c) if not isinstance(c, str) else c for c in r) + " |" for r in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------------- 1. peers
def peer_cases(quick):
    g200 = random_strongly_connected(200, mean_in_degree=3.0, seed=1)
    x200 = np.random.default_rng(0).uniform(-5, 5, 200)
    cases = [("Example 1", example1(), "thm5", EXAMPLE1_X0),
             ("Example 1", example1(), "cor3", EXAMPLE1_X0),
             ("Example 2", example2(), "thm7", EXAMPLE2_X0),
             ("200-agent random digraph", g200, "thm5", x200)]
    return cases[:1] if quick else cases


def bench_peers(quick, reps):
    rows = []
    dts = (1e-4,) if quick else (1e-4, 1e-5)
    for label, g, rid, x0 in peer_cases(quick):
        rule = make_rule(rid, gamma=0.9)
        g.diagnostics.summary() if g.n_agents <= 400 else None
        simulate(g, rule, x0)  # warm caches (diagnostics, rule constants, compiled loop)
        floor = event_loop.floor_seconds(g, x0)  # one numpy L @ x and two dots
        t_ours, res = _median(lambda: simulate(g, rule, x0), reps)
        exact = res.event_times
        n_ev = len(exact) - 1
        entries = [("ours (exact)", t_ours, exact, res.T1)]
        t, (ev, T1) = _median(lambda: peers.solve_ivp_peer(g, rule, x0), reps)
        entries.append(("solve_ivp DOP853 1e-10", t, ev, T1))
        for dt in dts:
            t, (ev, T1) = _median(lambda: peers.euler_peer(g, rule, x0, dt), reps)
            entries.append((f"Euler dt={dt:g}", t, ev, T1))
        for name, t, ev, T1 in entries:
            k = min(21, len(ev), len(exact))
            err = float(np.max(np.abs(ev[:k] - exact[:k]))) if k > 1 else float("nan")
            per = t / max(len(ev) - 1, 1)
            rows.append([f"{label}, {rid}", name, len(ev) - 1, t * 1e3, per * 1e6,
                         floor * 1e6, per / floor, t / t_ours, err, abs(T1 - res.T1)])
        print(f"  peers: {label} {rid}: {n_ev} events, ours {t_ours * 1e3:.2f} ms", flush=True)
    return rows


# --------------------------------------------------------------------------- 2. Monte Carlo
def bench_mc(quick, reps):
    out = {}
    if quick:
        t, _ = _median(lambda: montecarlo.tables_batch(runs=5, tables=(1, 3)), 1)
        out["tables_quick"] = t
        b, per_run, _ = montecarlo.thm6_runs(runs=500, scalar_runs=20)
        out["thm6"] = (500, b, per_run)
        return out
    batch = [montecarlo.tables_batch() for _ in range(reps)]
    out["tables_batch"] = {n: float(np.median([b[n] for b in batch])) for n in batch[0]}
    out["continuous"] = float(np.median([montecarlo.continuous_seconds() for _ in range(reps)]))
    scalar, cont = montecarlo.tables_scalar(skip_continuous=True)
    out["tables_scalar"] = scalar
    b6 = [montecarlo.thm6_runs(runs=10_000, scalar_runs=500) for _ in range(reps)]
    out["thm6"] = (10_000, float(np.median([b[0] for b in b6])), float(np.median([b[1] for b in b6])))
    print("  Monte Carlo done", flush=True)
    try:
        out["dask"] = montecarlo.dask_throughput()
    except Exception as exc:  # report, do not die: the rest of the run is still useful
        out["dask"] = {"error": repr(exc)}
    print("  dask done", flush=True)
    return out


# --------------------------------------------------------------------------- 3. sparse
def bench_sparse(quick, reps):
    rows, diag = [], {}
    sizes = (2_000,) if quick else (10_000, 100_000)
    events = 100 if quick else 1000
    for m in sizes:
        gt = sparse.spanning_tree_digraph(m, 5.0, seed=0)
        gs = sparse.strongly_connected_digraph(m, 5.0, seed=0)
        todo = ((gt, "thm9"),) if quick else ((gs, "thm6"), (gt, "thm8"), (gt, "thm9"))
        for g, rid in todo:
            r = sparse.per_event_cost(g, rid, events=events, reps=max(reps, 3))
            rows.append(r)
            print(f"  sparse m={m} {rid}: {r['per_event'] * 1e3:.2f} ms/event, "
                  f"{r['ratio']:.1f} mat-vecs", flush=True)
        slow, fast = sparse.from_edges_seconds(gt)
        diag[f"from_edges_{m}"] = (slow, fast)
    if not quick:
        g = sparse.spanning_tree_digraph(10_000, 5.0, seed=0)
        items = _itemised_diagnostics(g)  # every cached property summary() needs, then the rest
        diag["itemised_1e4"] = items
        diag["summary_1e4"] = sum(items.values())
        print("  diagnostics done", flush=True)
    return rows, diag


def _itemised_diagnostics(graph):
    from consensus import Graph

    g = Graph(graph.laplacian.copy())
    d = g.diagnostics
    items = {}
    for name, fn in [("sccs (condensation)", lambda: d.sccs),
                     ("blocks + xi", lambda: d.xi),
                     ("lambda2 (rho2 of every SCC)", lambda: [b.rho2 for b in d.blocks]),
                     ("beta_m (rho_hat of every SCC)", lambda: [b.rho_hat for b in d.blocks]),
                     ("lambda_m", lambda: d.lambda_m), ("norm_L", lambda: d.norm_L),
                     ("mus", lambda: d.mus), ("beta2 (all eigenvalues of Q, dense)", lambda: d.beta2)]:
        t = time.perf_counter()
        fn()
        items[name] = time.perf_counter() - t
    t = time.perf_counter()
    d.summary()
    items["summary() itself, everything above cached"] = time.perf_counter() - t
    return items


# --------------------------------------------------------------------------- 5. dashboard
def bench_dashboard(quick, reps):
    from . import dashboard

    why = dashboard.available()
    if why:
        return None, why
    g200 = random_strongly_connected(200, mean_in_degree=3.0, seed=1)
    cases = [("Example 1", example1(), EXAMPLE1_X0, "thm5"), ("Example 2", example2(), EXAMPLE2_X0, "thm7"),
             ("200-agent random digraph", g200, np.random.default_rng(0).uniform(-5, 5, 200), "thm5")]
    rows = []
    for label, g, x0, rid in cases:
        lat = dashboard.gamma_change_latency(g, x0, rid, reps=reps)
        rows.append((label, rid, lat))
        print(f"  dashboard {label}: {lat['total'] * 1e3:.0f} ms", flush=True)
    return rows, None


def bench_browser(n=10):
    """End to end in headless Chromium (benchmarks/browser_latency.py), if a browser is here."""
    import shutil

    from . import browser_latency

    if not Path(browser_latency.CHROMIUM).exists() or shutil.which("chromedriver") is None:
        return None, "no /usr/bin/chromium + chromedriver on this machine"
    rows = []
    for graph, server in (("example1", "gunicorn"), ("example2", "gunicorn"), ("example1", "serve")):
        try:
            lat = browser_latency.measure(n, graph, server)
        except Exception as exc:  # noqa: BLE001 -- report, don't abort the whole run
            return rows or None, f"{type(exc).__name__}: {exc}"
        rows.append((graph, server, lat))
        print(f"  browser {graph} ({server}): plots {lat['plots']['median']:.0f} ms", flush=True)
    return rows, None


# --------------------------------------------------------------------------- report
def bench_startup(quick, reps):
    """Start-up of ``etc-consensus --help`` and ``info`` against a bare numpy import."""
    res = startup.measure(reps=3 if quick else max(reps, 11))
    for r in res["rows"]:
        verdict = "ok" if r["ok"] else "REGRESSION"
        print(f"  start-up {r['label']}: {r['ratio']:.2f}x the bare import "
              f"(target {r['target']:g}x) {verdict}", flush=True)
    return res


def bench_numerics(quick):
    """xi and the spectral quantities on three graph families (benchmarks/nullvector.py)."""
    return nullvector.measure(sizes=(2_000,) if quick else (10_000, 100_000))


def render(info, peer_rows, mc, sparse_rows, diag, dash_rows, dash_why, quick, reps, wall,
           browser_rows=None, browser_why="not measured", startup_res=None, numerics_rows=None,
           distributed_text=None, exact_rows=None):
    L = []
    L.append("# Performance\n")
    L.append(f"Written by `python -m benchmarks{' --quick' if quick else ''}` "
             f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {wall:.0f} s). "
             "Every number below was measured in one process, our engine and its peers one after "
             f"the other, the median of {reps} repetition(s). The machine is shared with other "
             "sessions, so the *ratios* are the result; the absolute times move with the load.\n")
    L.append("## Machine\n")
    L.append(_table(["what", "value"], [
        ["cores (os.cpu_count / usable)", f"{info['cores']} / {info['usable']}"],
        ["CPU model (/proc/cpuinfo)", info["cpu"]],
        ["load average at the end (1, 5, 15 min)", info["load"]],
        ["Python", info["python"]], ["platform", info["platform"]],
        ["BLAS (threadpoolctl)", info["blas"]],
        ["BLAS threads for this run (ETC_BENCH_BLAS_THREADS)", _BLAS],
        ["OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE",
         f"{info['openblas_env']['OPENBLAS_CORETYPE']} / {info['openblas_env']['OPENBLAS_L2_SIZE']}"],
    ] + [[f"version: {k}", v] for k, v in info["versions"].items()]))
    L.append("")
    L.append("## 1. The exact engine against the tools people use instead\n")
    L.append("One run from the paper's initial state (Example 1: x(0) of Figure 2; Example 2: of "
             "Figure 3; the 200-agent strongly connected random digraph "
             "`random_strongly_connected(200, mean_in_degree=3, seed=1)`: x(0) ~ U[-5,5] with seed 0), "
             "gamma = 0.9, default a, until T1 (tol 1e-4). Peers (`benchmarks/peers.py`): "
             "`solve_ivp` (DOP853, rtol = atol = 1e-10) with the trigger condition of the "
             "event-triggered theorem as a terminal event and T1 as a second one, restarted at each "
             "trigger; forward Euler with the trigger checked at every step (vectorised a block of "
             "steps at a time). *event-time error* = max |t_k(peer) - t_k(ours)| over the first 20 "
             "events; *ratio* = peer time / our time; *floor* = one dense `L @ x` and two dot "
             "products in numpy, measured beside each case (`benchmarks/event_loop.py`), "
             "*floor ratio* = time per event / floor.\n")
    L.append(_table(["case", "engine", "events", "time [ms]", "per event [us]", "floor [us]",
                     "floor ratio", "ratio", "event-time error (first 20)", "abs T1 error"],
                    peer_rows))
    L.append("")
    L.append("Notes. The peers integrate x itself; on Example 2 the root SCC agrees to ~1e-11 of the state's scale after about event 69, where x - nu is round-off in x coordinates, so solve_ivp's last events and T1 carry that cancellation (its T1 error above); our engine works in deviation coordinates and matches the 50-digit oracle there (docs/REPRODUCTION.md, \"How exact is exact\"). Our event loop is compiled (`consensus/centralised/_loop_kernels.py`, numba; the same source runs as plain Python with identical events, `tests/centralised/test_compiled.py`); `python -m benchmarks.event_loop` puts it beside the numpy loop it replaced.\n")
    L.append("## 2. Vectorised Monte Carlo (`consensus.centralised.batch`)\n")
    if quick:
        L.append(f"Quick mode: Tables 1 and 3 with 5 runs each: {mc['tables_quick']:.3f} s; "
                 f"{mc['thm6'][0]} runs of Theorem 6 on Example 1 as one batch: {mc['thm6'][1]:.3f} s "
                 f"(scalar: {mc['thm6'][2] * 1e3:.2f} ms per run).\n")
    else:
        tb, ts = mc["tables_batch"], mc["tables_scalar"]
        rows = []
        for n in tb:
            rows.append([f"Table {n}", tb[n], ts[n], ts[n] / tb[n] if n <= 3 else float("nan")])
        cont = mc["continuous"]
        ev_batch = sum(tb.values()) - cont
        rows.append(["Tables 1-5, event-based rows (1,750 runs)", ev_batch, sum(ts.values()),
                     sum(ts.values()) / ev_batch])
        rows.append(["continuous rows of Tables 4-5 (100 runs, one batch)", cont, cont, 1.0])
        rows.append(["**Tables 1-5, all 1,850 runs**", sum(tb.values()), sum(ts.values()) + cont,
                     (sum(ts.values()) + cont) / sum(tb.values())])
        L.append("`reproduce_table(n)` with 50 runs (the paper's protocol) on the batch engine, against "
                 "the same simulations through the scalar `consensus.simulate` run by run. "
                 "Tables 4-5 columns: batch times include their continuous-control row, scalar times "
                 "exclude it (it is listed once, below).\n")
        L.append(_table(["work", "batch [s]", "scalar loop [s]", "speed-up"], rows))
        runs, b, per = mc["thm6"]
        L.append("")
        L.append(f"**{runs:,} runs of Example 1 under Theorem 6** (gamma 0.9) as one batch: "
                 f"**{b:.3f} s** (target < 2 s); the scalar engine takes {per * 1e3:.3f} ms per run "
                 f"(measured on 500 runs), i.e. {per * runs:.1f} s for {runs:,}: "
                 f"speed-up {per * runs / b:.0f}x.\n")
        target = sum(tb.values())
        L.append(f"Target 'all of Tables 1-5, 50 runs each, under 1 s': **{'met' if target < 1 else 'missed'}** "
                 f"({target:.2f} s). The event-based rows take {ev_batch:.2f} s; the 100 continuous-control "
                 f"runs take {cont:.2f} s: they have no events, so the batch propagates all of them "
                 "together on one 4,001-sample grid with a single propagator `expm(L dt)` and refines "
                 "each run's T1 as the root of its exact exponential, all runs at once "
                 "(`consensus.centralised.ball_entry`, from `consensus.centralised.simulate.continuous_T1`).\n")
        dk = mc.get("dask", {})
        L.append("## 4. Beyond one machine: dask.distributed\n")
        if "error" in dk:
            L.append(f"The dask measurement failed: `{dk['error']}`.\n")
        else:
            L.append(f"{dk['runs']:,} runs of Example 1 under {dk['rule']} (gamma 0.9): in-process one "
                     f"batch **{dk['inproc']:.2f} s** ({dk['runs'] / dk['inproc']:,.0f} runs/s); on a "
                     f"2-worker `LocalCluster` (processes, 1 thread each, 127.0.0.1, no dashboard), "
                     f"{dk['chunks']} chunks, each one batch, **{dk['dask']:.2f} s** "
                     f"({dk['runs'] / dk['dask']:,.0f} runs/s, {dk['inproc'] / dk['dask']:.2f}x the "
                     f"in-process throughput), cluster start-up {dk['startup']:.1f} s excluded; "
                     f"identical event counts: {dk['same_counts']}. On 2 cores a cluster can at best "
                     "double the throughput of one batch, and pays for pickling the graph and the "
                     "results; it is for sweeps larger than one machine (a `Client` connected to a "
                     "real scheduler takes the same code).\n")
        L.append("```python\nfrom dask.distributed import Client, LocalCluster\n"
                 "from consensus.analysis.experiments import monte_carlo\n"
                 "with LocalCluster(n_workers=2, processes=True, host='127.0.0.1', dashboard_address=None) as c, \\\n"
                 "        Client(c) as client:\n"
                 "    mc = monte_carlo(graph, 'thm6', runs=100_000, executor=client.get_executor(), chunks=8)\n```\n")
    L.append("## 3. Large sparse graphs\n")
    L.append("Graphs built as CSR directly (`benchmarks/sparse.py`): *tree+random* = random tree rooted "
             "at agent 1 plus uniform random links, mean in-degree 5 (a spanning tree, one giant SCC "
             "and some hundred singleton SCCs); *scc* = directed ring through a random permutation "
             "plus random links, mean in-degree 5 (strongly connected). `simulate` with "
             "`record_agents=[0]`, tol 1e-300 (no early stop), up to "
             f"{'100' if quick else '1,000'} events; *ratio* = time per event / one `L @ x`; "
             "peak = tracemalloc peak during the run; setup = `rule.prepare` (SCCs, xi, blocks), "
             "not included in the run time.\n")
    srows = [[r["m"], r["nnz"], r["n_scc"], r["rule"], r["events"], r["status"], r["wall"],
              r["per_event"] * 1e3, r["matvec"] * 1e3, r["ratio"], r["per_event_cpu"] * 1e3,
              r["matvec_cpu"] * 1e3, r["ratio_cpu"], r["peak_mb"], r["setup"]]
             for r in sparse_rows]
    L.append("Each run and its mat-vecs are timed interleaved, in wall-clock and in process CPU "
             "time; CPU time is the steadier of the two on a loaded machine.\n")
    L.append(_table(["m", "nnz(L)", "SCCs", "rule", "events", "status", "run [s]", "per event [ms]",
                     "mat-vec [ms]", "ratio", "per event CPU [ms]", "mat-vec CPU [ms]",
                     "ratio (CPU)", "peak [MB]", "setup [s]"], srows))
    L.append("")
    big = [r for r in sparse_rows if r["m"] >= 100_000 and r["rule"] in ("thm8", "thm9")]
    for r in big:
        est = r["per_event"] * 1000
        L.append(f"- m = 1e5, {r['rule']}: 1,000 events take {est:.2f} s wall "
                 f"({r['per_event_cpu'] * 1000:.2f} s CPU; runs that stop early "
                 f"are scaled to 1,000 events) (target < 5 s: "
                 f"**{'met' if est < 5 else 'missed'}**), peak traced memory {r['peak_mb']:.0f} MB, "
                 f"process max RSS {r['maxrss_mb']:.0f} MB (target < 1 GB: "
                 f"**{'met' if r['maxrss_mb'] < 1024 else 'missed'}**).")
    for m in (2_000, 10_000, 100_000):
        if f"from_edges_{m}" in diag:
            s, f = diag[f"from_edges_{m}"]
            L.append(f"- `Graph.from_edges` at m = {m:,}: {s:.2f} s against {f:.3f} s for `Graph(L)` "
                     f"from CSR ({s / f:.0f}x).")
    if "summary_1e4" in diag:
        s = diag["summary_1e4"]
        L.append(f"- Full diagnostics `graph.diagnostics.summary()` at m = 10^4 (tree+random): "
                 f"**{s:.1f} s** (target < 10 s: **{'met' if s < 10 else 'missed'}**). Itemised:")
        L.append("")
        L.append(_table(["property", "seconds"], [[k, v] for k, v in diag["itemised_1e4"].items()]))
    L.append("")
    L.append("## 5. Dashboard latency (server side)\n")
    if dash_rows is None:
        L.append(f"Not measured in this run ({dash_why}).\n")
    else:
        L.append("Each callback with the gamma slider as an Input, POSTed to `/_dash-update-component` "
                 "through Flask's test client (Dash dispatch and JSON serialisation included; no "
                 "network, no browser), median over gamma in {0.5, ..., 0.9}. The browser fires them "
                 "concurrently; *sum* is the serial worst case.\n")
        names = [k for k in dash_rows[0][2] if k != "total"]
        rows = [[f"{label}, {rid}"] + [lat[k] * 1e3 for k in names] + [lat["total"] * 1e3]
                for label, rid, lat in dash_rows]
        L.append(_table(["graph, rule"] + [f"{n} [ms]" for n in names] + ["sum [ms]"], rows))
        L.append("\nTarget: < 100 ms at the median for the paper's examples.\n")
    L.append("### End to end, in headless Chromium\n")
    if not browser_rows:
        L.append(f"Not measured in this run ({browser_why}).\n")
    else:
        L.append("`benchmarks/browser_latency.py`: Debian's Chromium (headless, software rendering, "
                 "`--disable-gpu`) on the same machine as the server, loopback. A new gamma is typed "
                 "in the numeric field and Enter pressed; times are from that keydown, measured in "
                 "the page (`performance.now()`): until the statistics table shows the new run, until "
                 "all three Simulate plots have fired `plotly_afterplot`, and until the last callback "
                 "response of the change (chained callbacks included) has arrived. Ten changes "
                 "after one warm-up; gunicorn with 2 workers (the Dockerfile's command) or "
                 "`etc-consensus serve` (Flask's threaded server).\n")
        rows = [[g.replace("example", "Example "), srv, lat["stats"]["median"], lat["stats"]["max"],
                 lat["plots"]["median"], lat["plots"]["max"], lat["request"]["median"]]
                for g, srv, lat in browser_rows]
        L.append(_table(["graph", "server", "table, median [ms]", "table, max [ms]",
                         "all plots, median [ms]", "all plots, max [ms]", "last response, median [ms]"],
                        rows))
        L.append("\nIssue 3's target: a control change redraws in well under half a second.\n")
    L.append("## 6. Start-up of the command line\n")
    if startup_res is None:
        L.append("Not measured in this run (skipped).\n")
    else:
        L += startup.render(startup_res)
    L.append("## 7. Large-graph numerics: xi and the spectra\n")
    if not numerics_rows:
        L.append("Not measured in this run (skipped).\n")
    else:
        L.append("`benchmarks/nullvector.py`, one run each. *xi method*: what "
                 "`consensus.network.linalg.solve_left_null` chose for the root SCC -- power iteration, "
                 "which gives up when its rate predicts more than 5,000 mat-vecs, then the sparse "
                 "LU (COLAMD, fill budget 20 x nnz) of L^T without its last row and column, then "
                 "GMRES preconditioned by the incomplete factor; *||L^T xi||* the achieved "
                 "residual (`graph.diagnostics.xi_residual`); *power alone* the former method, "
                 f"capped at {nullvector.POWER_CAP:,} mat-vecs; spectra as `graph.diagnostics` "
                 "computes them (lambda2: LOBPCG, then shift-invert Lanczos through a sparse LU "
                 "where LOBPCG is slow; beta_m, norm_L: Lanczos).\n")
        L += nullvector.render(numerics_rows)
        L.append("")
    if distributed_text:
        L.append(distributed_text)
    L.append("## 9. The exact engine: its floor at scale, and the multiprecision oracle\n")
    if not exact_rows:
        L.append("Not measured in this run (skipped).\n")
    else:
        L += engine_floor.render(exact_rows)
    L.append("## How to reproduce\n")
    L.append("`python -m benchmarks` (full, a few minutes; writes this file) or "
             "`python -m benchmarks --quick` (smoke, seconds; prints only). OPENBLAS_CORETYPE was "
             f"{info['openblas_env']['OPENBLAS_CORETYPE']} for this run; where it is set, unset it "
             "together with OPENBLAS_L2_SIZE in the benchmark command alone and check the kernel "
             "with threadpoolctl.\n")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke mode: a few seconds, prints only")
    ap.add_argument("--reps", type=int, default=None, help="repetitions per case (default 5; quick 1)")
    ap.add_argument("--out", default=None, help="write the report here (default docs/PERFORMANCE.md "
                                                  "in full mode, nothing in quick mode)")
    ap.add_argument("--skip", default="", help="comma list of sections to skip: "
                                          "peers,mc,sparse,dashboard,browser,startup,numerics,"
                                          "distributed,exact,sweep")
    args = ap.parse_args(argv)
    reps = args.reps or (1 if args.quick else 5)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    start = time.perf_counter()
    print(f"benchmarks: {'quick' if args.quick else 'full'} mode, {reps} repetition(s)", flush=True)
    peer_rows = bench_peers(args.quick, reps) if "peers" not in skip else []
    mc = bench_mc(args.quick, reps) if "mc" not in skip else {"tables_quick": float("nan"),
                                                              "thm6": (0, float("nan"), float("nan"))}
    sparse_rows, diag = bench_sparse(args.quick, 1 if args.quick else min(reps, 3)) \
        if "sparse" not in skip else ([], {})
    if args.quick or "dashboard" in skip:
        dash_rows, why = None, "skipped in this run" if not args.quick else "skipped in quick mode"
    else:
        dash_rows, why = bench_dashboard(args.quick, min(reps, 3))
    browser_rows, browser_why = (None, "skipped") if args.quick or "browser" in skip else bench_browser()
    startup_res = bench_startup(args.quick, reps) if "startup" not in skip else None
    numerics_rows = bench_numerics(args.quick) if "numerics" not in skip else None
    dist_text = None
    if "distributed" not in skip:
        from . import distributed

        dist_text = distributed.section(distributed.measure(args.quick), args.quick)
    exact_rows = engine_floor.measure(args.quick) if "exact" not in skip else None
    sweep_text = None
    if "sweep" not in skip:
        from . import sweep_weight

        sweep_text = sweep_weight.section(sweep_weight.measure(args.quick), args.quick, machine_info())
    info = machine_info()
    text = render(info, peer_rows, mc, sparse_rows, diag, dash_rows, why, args.quick, reps,
                  time.perf_counter() - start, browser_rows, browser_why, startup_res,
                  numerics_rows, dist_text, exact_rows)
    if sweep_text:                                  # section 10, before "How to reproduce"
        at = text.find("## How to reproduce")
        text = text[:at] + sweep_text.rstrip() + "\n\n" + text[at:]
    print()
    print(text)
    out = args.out or (None if args.quick else str(DEFAULT_OUT))
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text + "\n")
        print(f"\nwrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
