"""Benchmarks of the asynchronous exact engine for per-agent rules (issue 13).

``python -m benchmarks.distributed [--quick] [--json]`` prints the section;
``python -m benchmarks`` includes it (section 6). Three measurements:

1. scale: ``m`` agents on a connected sparse random undirected graph of mean
   degree 6 (a ring plus ``2 m`` random chords), ``dfj-dist`` and
   ``seyboth``, up to ``n`` broadcasts; run in a fresh subprocess so its peak
   RSS (``ru_maxrss``) is the run's own (graph build included);
2. the floor: a numba loop that, for the *same* broadcast sequence, only
   touches the ``deg(j)`` neighbours of the broadcasting agent (one multiply-add
   per neighbour, no root) and does one heap pop and one push; ours / floor is
   the per-broadcast overhead of computing exact crossings;
3. the fixed-step Euler peer (:mod:`benchmarks.distributed_peer`) at
   ``h = 1e-3`` against ours on 10^3, 10^4, 10^5 agents over ``t in [0, 1]``:
   time per broadcast, and the error of each agent's first broadcast time.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np
import scipy.sparse as sp

__all__ = ["sparse_graph", "run_scale", "floor_time", "euler_vs_exact", "section"]


def sparse_graph(m: int, seed: int = 0):
    """Connected undirected graph: ring + ``2 m`` random chords (mean degree ~6), weights 1.

    A :class:`~consensus.distributed.rules.SparseNetwork` (``Graph`` caps at 2e5 agents)."""
    from consensus.distributed.rules import SparseNetwork

    rng = np.random.default_rng(seed)
    i = np.arange(m)
    src = np.concatenate([i, rng.integers(0, m, 2 * m)])
    dst = np.concatenate([(i + 1) % m, rng.integers(0, m, 2 * m)])
    keep = src != dst
    src, dst = src[keep], dst[keep]
    A = sp.coo_matrix((np.ones(len(src)), (src, dst)), shape=(m, m)).tocsr()
    A = ((A + A.T) > 0).astype(float).tocsr()
    return SparseNetwork(A, name=f"ring+chords {m}", symmetric=True)


def _rule(rid, alpha=0.05):
    from consensus.distributed.rules import make_distributed_rule

    return make_distributed_rule(rid, alpha=alpha) if rid == "seyboth" else make_distributed_rule(rid)


def run_scale(m: int, n: int, rid: str, seed: int = 0) -> dict:
    """One large run in this process; returns timings, counts and peak RSS."""
    from consensus.distributed.engine import simulate_distributed

    # compile (or load the cache) on a small graph first: not part of the timing
    simulate_distributed(sparse_graph(100), _rule(rid), seed=1, max_events=100, check=False,
                         check_roundoff=False)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    g = sparse_graph(m, seed)
    t_graph = time.perf_counter() - t0
    x0 = np.random.default_rng(seed).uniform(-5, 5, m)
    res = simulate_distributed(g, _rule(rid), x0, t_end=1e9, tol=1e-300, max_events=n,
                               check=False, check_roundoff=False)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # MB (Linux: kB)
    mean_deg = float(np.diff(g.adjacency.indptr).mean())
    t_floor = floor_time(g, res.broadcast_agents)
    return {"m": m, "rule": rid, "broadcasts": res.n_broadcasts, "status": res.status,
            "sim_s": res.wall_time, "cpu_s": res.extras["cpu_time"], "graph_s": t_graph,
            "load_before": load0, "load_after": os.getloadavg()[0], "t_reached": res.t_final,
            "per_broadcast_us": 1e6 * res.wall_time / max(res.n_broadcasts, 1),
            "floor_s": t_floor, "ratio": res.wall_time / t_floor, "peak_rss_mb": peak,
            "mean_degree": mean_deg, "backend": res.backend,
            "min_inter_event": float(np.min(res.min_inter_event))}


def _floor_kernel():
    import numba

    from consensus.distributed.engine import kernels

    K = kernels("numba")
    sift_down = K._sift_down
    CNXT, CPOS = K.CNXT, K.CPOS

    @numba.njit(cache=False)
    def floor(indptr, indices, agents, m):
        val = np.zeros(m)
        S = np.zeros((m, 8))   # the engine's agent rows: the heap slot lives there
        H = np.empty((m, 2))
        for i in range(m):
            H[i, 0] = 1.0 + (i * 0.618033988749895) % 1.0
            H[i, 1] = i
            S[i, CPOS] = i
        for i in range((m - 2) // 4, -1, -1):
            sift_down(H, S, i, m)
        acc = 0.0
        for k in range(agents.shape[0]):
            j = agents[k]
            t = H[0, 0]
            for p in range(indptr[j], indptr[j + 1]):
                r = indices[p]
                val[r] = val[r] * 0.5 + t
            # one heap operation: the root's key moves to a later time
            H[0, 0] = t + 1.0 + val[j] * 1e-9
            S[int(H[0, 1]), CNXT] = H[0, 0]
            sift_down(H, S, 0, m)
            acc += val[j]
        return acc

    return floor


def floor_time(g, agents) -> float:
    """Seconds of the floor loop over the same broadcast sequence (best of 3)."""
    from consensus.distributed.rules import adjacency_csr

    A = adjacency_csr(g)
    AT = A.T.tocsr()
    f = _floor_kernel()
    ip, ix = AT.indptr.astype(np.int64), AT.indices.astype(np.int64)
    f(ip, ix, agents[:10], A.shape[0])
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        f(ip, ix, agents, A.shape[0])
        best = min(best, time.perf_counter() - t0)
    return best


def _first_times(agents, times, m):
    first = np.full(m, np.nan)
    order = np.argsort(agents, kind="stable")
    a = agents[order]
    idx = np.flatnonzero(np.r_[True, a[1:] != a[:-1]])
    first[a[idx]] = times[order][idx]
    return first


def euler_vs_exact(m: int, rid: str = "seyboth", h: float = 1e-3, T: float = 1.0) -> dict:
    from consensus.distributed.engine import simulate_distributed

    from .distributed_peer import euler_peer

    g = sparse_graph(m, 1)
    x0 = np.random.default_rng(2).uniform(-5, 5, m)
    rule = _rule(rid)
    # compile (or load the cache) first: not part of the timing
    simulate_distributed(sparse_graph(100), rule, seed=1, max_events=100, check=False,
                         check_roundoff=False)
    res = simulate_distributed(g, rule, x0, t_end=T, tol=1e-300, max_events=10 ** 8, check=False,
                             check_roundoff=False)
    t0 = time.perf_counter()
    a, t = euler_peer(g, rule, x0, h, T, resolved=res.params)
    te = time.perf_counter() - t0
    f_ex = _first_times(res.broadcast_agents, res.broadcast_times, m)
    f_eu = _first_times(a, t, m)
    both = np.isfinite(f_ex) & np.isfinite(f_eu)
    err = np.abs(f_ex[both] - f_eu[both])
    return {"m": m, "rule": rid, "h": h, "T": T, "ours_s": res.wall_time,
            "ours_n": res.n_broadcasts, "euler_s": te, "euler_n": int(len(t)),
            "ours_us": 1e6 * res.wall_time / max(res.n_broadcasts, 1),
            "euler_us": 1e6 * te / max(len(t), 1),
            "err_median": float(np.median(err)) if len(err) else float("nan"),
            "err_max": float(np.max(err)) if len(err) else float("nan"),
            "agents_compared": int(both.sum())}


def _subprocess_scale(m, n, rid, timeout=900):
    code = ("import json,sys; from benchmarks.distributed import run_scale; "
            f"print(json.dumps(run_scale({m}, {n}, {rid!r})))")
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout, cwd=root, env=env)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


_VERSION_RUN = """
import json, os, resource, time
import numpy as np
from benchmarks.distributed import sparse_graph, _rule
from consensus.distributed.engine import simulate_distributed
m, n, rid = {m}, {n}, {rid!r}
simulate_distributed(sparse_graph(100), _rule(rid), seed=1, max_events=100, check=False, check_roundoff=False)
g = sparse_graph(m, 0)
x0 = np.random.default_rng(0).uniform(-5, 5, m)
load0 = os.getloadavg()[0]
res = simulate_distributed(g, _rule(rid), x0, t_end=1e9, tol=1e-300, max_events=n, check=False, check_roundoff=False)
print(json.dumps({{"m": m, "rule": rid, "broadcasts": res.n_broadcasts, "sim_s": res.wall_time,
                  "cpu_s": res.extras["cpu_time"], "load_before": load0,
                  "load_after": os.getloadavg()[0],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  "last_time": float(res.broadcast_times[-1]),
                  "last_agent": int(res.broadcast_agents[-1])}}))
"""


def versions(before: str, m: int = 10 ** 6, n: int = 2 * 10 ** 6, rounds: int = 2,
             rules=("dfj-dist", "seyboth")) -> list[dict]:
    """The same scale runs on an older checkout ``before`` (a directory holding its
    ``consensus/`` and ``benchmarks/``, e.g. from ``git archive REV consensus benchmarks``)
    and on this tree, alternating, each in a fresh subprocess; rows carry ``version``."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rows = []
    for k in range(rounds):
        for rid in rules:
            for version, path in (("before", os.path.abspath(before)), ("after", root)):
                env = dict(os.environ, PYTHONPATH=path)
                proc = subprocess.run([sys.executable, "-c", _VERSION_RUN.format(m=m, n=n, rid=rid)],
                                      capture_output=True, text=True, timeout=1800, cwd=path,
                                      env=env)
                if proc.returncode != 0:
                    raise RuntimeError(proc.stderr[-2000:])
                row = json.loads(proc.stdout.strip().splitlines()[-1])
                row.update(version=version, round=k + 1)
                rows.append(row)
    return rows


def versions_table(rows) -> str:
    out = ["| round | rule | version | broadcasts | sim [s] | CPU [s] | per broadcast [us] | "
           "peak RSS [MB] | load avg before/after | last broadcast (agent, t) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['round']} | {r['rule']} | {r['version']} | {r['broadcasts']:,} | "
                   f"{_f(r['sim_s'])} | {_f(r['cpu_s'])} | "
                   f"{_f(1e6 * r['sim_s'] / max(r['broadcasts'], 1))} | {r['peak_rss_mb']:.0f} | "
                   f"{r['load_before']:.1f} / {r['load_after']:.1f} | "
                   f"({r['last_agent']}, {r['last_time']:.15g}) |")
    return "\n".join(out)


def measure(quick: bool) -> dict:
    from consensus.distributed.engine import numba_available

    if not numba_available():
        return {"skipped": "numba not installed"}
    if quick:
        scale = [_subprocess_scale(10_000, 100_000, "dfj-dist")]
        peer = [euler_vs_exact(1000)]
    else:
        scale = [_subprocess_scale(10 ** 6, 10 ** 7, "dfj-dist"),
                 _subprocess_scale(10 ** 6, 10 ** 7, "seyboth")]
        peer = [euler_vs_exact(m) for m in (1000, 10_000, 100_000)]
    return {"scale": scale, "peer": peer}


def _f(v, d=3):
    if isinstance(v, float):
        if not np.isfinite(v):
            return "n/a"
        return f"{v:.{d}g}"
    return str(v)


def section(data: dict, quick: bool) -> str:
    L = ["## 8. Distributed (per-agent) triggering: the asynchronous exact engine\n"]
    if "skipped" in data:
        L.append(f"Skipped: {data['skipped']}.\n")
        return "\n".join(L)
    L.append("`benchmarks/distributed.py`. Graph: a ring plus 2m random chords, symmetrised "
             "(connected, mean degree ~6, weights 1); x(0) ~ U[-5,5]^m; `dfj-dist` with its "
             "defaults (sigma 0.5, a = 1/(2 max d_i)) and `seyboth` (c0 = 0, c1 = 1, alpha = 0.05, "
             "not checked against lambda_2 at this size). Each scale run is a fresh subprocess "
             "(numba kernel compiled or loaded from cache before the clock starts); *peak RSS* is "
             "its `ru_maxrss` (graph build, event log of agent/time/value and all state included). "
             "*floor* = a numba loop over the same broadcast sequence that only updates the deg(j) "
             "neighbours' entries (a multiply-add each) plus one heap operation (the root's key "
             "moved later, as the engine does); *ratio* = ours / floor.\n")
    rows = ["| agents | rule | broadcasts | status | sim [s] | per broadcast [us] | floor [s] | "
            "ratio | peak RSS [MB] | graph build [s] | simulated t | min inter-event | CPU [s] | "
            "load avg before/after |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["scale"]:
        rows.append(f"| {r['m']:,} | {r['rule']} | {r['broadcasts']:,} | {r['status']} | "
                    f"{_f(r['sim_s'])} | {_f(r['per_broadcast_us'])} | {_f(r['floor_s'])} | "
                    f"{_f(r['ratio'])} | {r['peak_rss_mb']:.0f} | {_f(r['graph_s'])} | "
                    f"{_f(r['t_reached'])} | {_f(r['min_inter_event'])} | {_f(r['cpu_s'])} | "
                    f"{r['load_before']:.1f} / {r['load_after']:.1f} |")
    L.append("\n".join(rows))
    L.append("")
    for r in data["scale"]:
        if r["m"] >= 10 ** 6 and r["broadcasts"] >= 10 ** 7:
            L.append(f"- {r['rule']}: {r['broadcasts']:,} broadcasts on {r['m']:,} agents in "
                     f"**{r['sim_s']:.1f} s** wall, {r['cpu_s']:.1f} s CPU (target < 60 s: "
                     f"**{'met' if r['sim_s'] < 60 else 'missed'}**; load average "
                     f"{r['load_before']:.1f} before, {r['load_after']:.1f} after on 2 cores), "
                     f"peak RSS {r['peak_rss_mb']:.0f} MB (target < 4 GB: "
                     f"**{'met' if r['peak_rss_mb'] < 4096 else 'missed'}**).")
    L.append("")
    L.append("Per broadcast the engine advances the broadcaster and its deg(j) listeners to t, "
             "sums the broadcaster's control over its row, moves each listener's by a_rj dxh, "
             "computes deg(j)+1 new crossings (closed form for dfj-dist; Newton from the left on "
             "the convex Seyboth slack), and updates the heap. Each agent's state, broadcast "
             "value and heap slot share one 64-byte row, so a listener costs one cache line "
             "plus its heap slot (read ahead for all listeners at once, so the misses overlap). "
             "Heap keys are lower bounds: a crossing that moves later costs no sift, the root "
             "is repaired (raised and sifted down) before it is used; the event order is that "
             "of an exact heap (`tests/distributed/test_async_engine.py` checks it against an argmin "
             "scheduler). The floor does one heap operation per broadcast; the engine about 1.6 "
             "root repairs and 2.6 sift-ups (counted on 2x10^4 agents). "
             "`python -m benchmarks.distributed --before DIR` runs an older checkout beside this "
             "one, alternating.\n")
    L.append("Euler peer (`benchmarks/distributed_peer.py`, h = 1e-3, every agent's condition "
             "checked at every step, the violated ones broadcast at that step) against ours, "
             "`seyboth`, t in [0, 1]. *error* = |first broadcast time (Euler) - (ours)| over the "
             "agents that broadcast in both.\n")
    rows = ["| agents | ours: broadcasts | ours [s] | ours per broadcast [us] | Euler: broadcasts | "
            "Euler [s] | Euler per broadcast [us] | error median | error max |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in data["peer"]:
        rows.append(f"| {r['m']:,} | {r['ours_n']:,} | {_f(r['ours_s'])} | {_f(r['ours_us'])} | "
                    f"{r['euler_n']:,} | {_f(r['euler_s'])} | {_f(r['euler_us'])} | "
                    f"{_f(r['err_median'])} | {_f(r['err_max'])} |")
    L.append("\n".join(rows))
    L.append("")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.distributed")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--before", metavar="DIR", default=None,
                    help="only compare this tree with an older checkout in DIR "
                         "(10^6 agents, 2e6 broadcasts, both rules, alternating)")
    args = ap.parse_args(argv)
    if args.before:
        rows = versions(args.before)
        print(json.dumps(rows) if args.json else versions_table(rows))
        return 0
    data = measure(args.quick)
    print(json.dumps(data) if args.json else section(data, args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
