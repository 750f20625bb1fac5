"""Round-off of the float64 engine against the oracle on random reducible graphs (issue 24).

``python -m benchmarks.roundoff --cost`` measures the check's cost instead (CPU time with
the check over without, Examples 1-2: docs/PERFORMANCE.md section 12); ``--cost --phases``
where that time goes (the twins and their kernels); ``--cost --threads [--agents M]
[--events N] --repeats R`` the per-agent check with its first twin beside the run against
after it, on a large random graph (wall and CPU time).

``python -m benchmarks.roundoff [--cases N] [--start S] [--digits D]`` runs ``N``
cases of :func:`random_case` (the protocol of issue 24: 2-3 SCCs of 2-3 agents,
dyadic weights, Corollary 6 / Theorem 7 / Theorem 8, gamma 0.6, t_end 400) and
prints, per case and in total: whether the engine's noise twin handed the run
to the oracle, whether the engine's instants agree with the oracle at ``D``
digits to 1e-9 at every instant to ``T1``, and the same for float64 alone
(``check_roundoff=False``, the engine before issue 24). The slow test
``tests/centralised/test_roundoff.py`` asserts the first agreement on 300 cases.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from consensus import Graph, simulate

__all__ = ["random_case", "compare_case", "first_apart", "THM8_EDGES", "THM8_X0", "COR6_EDGES",
           "COR6_X0"]

#: Agreement demanded at every instant (relative), issue 24's "Done when".
TOL = 1e-9
RULES = ("cor6", "thm7", "thm8")

#: The issue's engine error: Theorem 8, gamma 0.6, t_end 400 (float64 left the oracle at
#: instant 88: 48.0139 against 48.1209, T1 70.9038 against 70.8325).
THM8_EDGES = [(2, 0, .75), (0, 1, .25), (1, 2, .25), (1, 3, 1.75), (4, 3, 1.25), (3, 4, .75),
              (7, 5, 1.25), (4, 6, .75), (5, 6, 1.5), (6, 7, .75)]
THM8_X0 = [3.813, 4.165, -4.937, -1.974, 1.203, -1.087, 1.951, -1.517]
#: The issue's sensitive model: Corollary 6 (ulp twins of x(0) leave the model from ~181).
COR6_EDGES = [(2, 0, 1.0), (0, 1, .5), (1, 2, .25), (0, 3, .25), (4, 3, 1.75), (3, 4, .5),
              (6, 5, .25), (3, 6, .5), (5, 6, .5)]
COR6_X0 = [0.382, -1.567, -1.309, -1.255, 4.874, 1.328, 1.743]


def random_case(seed):
    """One reducible case of the issue's protocol: ``(edges, x0, rule)``."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(2, 4, size=rng.integers(2, 4))
    starts = np.cumsum(np.r_[0, sizes[:-1]])
    edges = {}

    def w():
        return float(rng.integers(1, 9)) / 4

    for s, n in zip(starts, sizes):
        ring = [int(s + i) for i in range(n)]
        for i in range(n):
            edges[(ring[i], ring[(i + 1) % n])] = w()
        if n == 3 and rng.random() < 0.5:  # a chord
            i, j = rng.choice(3, size=2, replace=False)
            edges[(ring[i], ring[j])] = w()
    for k in range(1, len(sizes)):  # SCC k listens to an earlier SCC (one or two links)
        for _ in range(int(rng.integers(1, 3))):
            src_scc = int(rng.integers(0, k))
            src = int(starts[src_scc] + rng.integers(0, sizes[src_scc]))
            dst = int(starts[k] + rng.integers(0, sizes[k]))
            edges[(src, dst)] = w()
    m = int(sizes.sum())
    x0 = np.round(rng.uniform(-5, 5, size=m), 3)
    rule = RULES[seed % 3]
    return [(s, t, wt) for (s, t), wt in edges.items()], x0, rule



def first_apart(a, b, tol):
    """First instant (``n_events`` count) where ``a`` leaves ``b`` by more than ``tol``, or None."""
    n = min(len(a), len(b))
    rel = np.abs(a[:n] - b[:n]) / np.where(b[:n] > 0, b[:n], 1.0)
    bad = np.flatnonzero(rel > tol)
    if len(bad):
        return int(bad[0]) + 1
    return None if len(a) == len(b) else n + 1


def compare_case(edges, x0, rule, digits=60):
    """One case: the engine, float64 alone and the oracle. Returns a dict of the outcome."""
    g = Graph.from_edges(edges)
    kw = dict(gamma=0.6, t_end=400.0)
    t = time.perf_counter()
    plain = simulate(g, rule, x0, check_roundoff=False, **kw)
    t_plain = time.perf_counter() - t
    t = time.perf_counter()
    run = simulate(g, rule, x0, **kw)
    t_run = time.perf_counter() - t
    ref = simulate(g, rule, x0, digits=digits, **kw)
    more = simulate(g, rule, x0, digits=digits + 30, **kw)
    # the reference is compared only up to where it is insensitive to its own precision
    limit = first_apart(np.asarray(ref.event_times), np.asarray(more.event_times), 1e-12)
    n = len(ref.event_times) if limit is None else limit - 1
    ref_t = np.asarray(ref.event_times)[:n]
    p = run.extras["precision"]
    return {"rule": rule, "m": g.n_agents, "n_events": len(ref.event_times),
            "escalated": p["escalated"], "estimate": p["error_estimate"],
            "reference_limit": limit,
            "engine_off": first_apart(np.asarray(run.event_times)[:n], ref_t, TOL),
            "float64_off": first_apart(np.asarray(plain.event_times)[:n], ref_t, TOL),
            "t_plain": t_plain, "t_run": t_run}


def _cpu_pair(on, off, repeats):
    """Median CPU seconds of ``on()`` and of ``off()``, the calls interleaved (on, off, on,
    off, ...), so that a change of the machine's load falls on both alike; one untimed call
    of each first (the process's first run imports and builds what later runs reuse)."""
    on()
    off()
    a, b = [], []
    for _ in range(repeats):
        for fn, out in ((on, a), (off, b)):
            c = time.process_time()
            fn()
            out.append(time.process_time() - c)
    return float(np.median(a)), float(np.median(b))


def cost(repeats=31):
    """The round-off check's cost (docs/PERFORMANCE.md section 12): CPU time of a run with
    the check over one without, the calls interleaved in one process (on, off, on, ...;
    before 2026-12-24 the ``repeats`` calls with the check ran before those without), on
    Examples 1 and 2 (the
    paper's x(0), gamma 0.9, t_end 50): the ten centralised rules of Tables 4-5 and the
    two Seyboth rules per agent. Prints one line per case and the medians."""
    import os

    from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate_distributed

    cases = [(example1(), EXAMPLE1_X0, r) for r in ("thm1", "thm5", "cor3", "thm6", "thm9")]
    cases += [(example2(), EXAMPLE2_X0, r) for r in ("thm4", "thm7", "cor6", "thm8", "thm9")]
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    ratios = []
    for g, x0, rid in cases:
        on, off = _cpu_pair(lambda: simulate(g, rid, x0, gamma=0.9),
                            lambda: simulate(g, rid, x0, gamma=0.9, check_roundoff=False), repeats)
        ratios.append(on / off)
        print(f"{g.name} {rid:5s} check on {on * 1e3:7.2f} ms, off {off * 1e3:7.2f} ms: {on / off:.2f}x")
    print(f"centralised: {min(ratios):.2f}-{max(ratios):.2f}x, median {np.median(ratios):.2f}x")
    per = []
    simulate_distributed(example1(), "seyboth", EXAMPLE1_X0)       # numba: compile first
    for g, x0 in ((example1(), EXAMPLE1_X0), (example2(), EXAMPLE2_X0)):
        for rid in ("seyboth", "seyboth-dyn"):
            for tol in (1e-4, 1e-10):
                on, off = _cpu_pair(
                    lambda: simulate_distributed(g, rid, x0, tol=tol),
                    lambda: simulate_distributed(g, rid, x0, tol=tol, check_roundoff=False),
                    repeats)
                res = simulate_distributed(g, rid, x0, tol=tol)
                per.append(on / off)
                print(f"{g.name} {rid:11s} tol {tol:g}: on {on * 1e3:7.2f} ms, off "
                      f"{off * 1e3:7.2f} ms: {on / off:.2f}x ({res.horizon_summary()})")
    print(f"per agent: {min(per):.2f}-{max(per):.2f}x, median {np.median(per):.2f}x")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return ratios, per


def threads(agents=(100_000,), events=1_000_000, repeats=5, rule="seyboth"):
    """The check beside the run (``roundoff_threads=2``) against after it (``1``) and
    without it, per agent (docs/PERFORMANCE.md section 12): a ring plus ``2 m`` random
    chords (:func:`benchmarks.distributed.sparse_graph`, mean degree 6) of each size in
    ``agents``, ``rule`` (seyboth: alpha 0.05), ``events`` broadcasts at most, t_end 50,
    tol 1e-4, x(0) ~ U[-5, 5]. Per size, ``repeats`` rounds of the three calls in turn
    (the order rotated each round), after one untimed call of each; prints the medians
    of wall and process CPU seconds (both threads) and the paired ratios."""
    import os

    from benchmarks.distributed import _rule, sparse_graph
    from consensus import simulate_distributed

    print(f"load average {os.getloadavg()} at the start; CPUs usable "
          f"{len(os.sched_getaffinity(0))}")
    rows_out = []
    for m in agents:
        g = sparse_graph(int(m))
        x0 = np.random.default_rng(1).uniform(-5, 5, int(m))
        r = _rule(rule)
        calls = {"off": dict(check_roundoff=False), "seq": dict(roundoff_threads=1),
                 "conc": dict(roundoff_threads=2)}

        def one(kw):
            w, c = time.perf_counter(), time.process_time()
            res = simulate_distributed(g, r, x0, t_end=50.0, max_events=int(events), **kw)
            return time.perf_counter() - w, time.process_time() - c, res

        for kw in calls.values():
            res = one(kw)[2]
        got = {k: [] for k in calls}
        names = list(calls)
        for i in range(repeats):
            for k in names[i % 3:] + names[:i % 3]:
                got[k].append(one(calls[k])[:2])
        med = {k: np.median(np.asarray(v), axis=0) for k, v in got.items()}
        pair = {k: np.median([a[0] / b[0] for a, b in zip(got[k], got["off"])]) for k in
                ("seq", "conc")}
        cpair = {k: np.median([a[1] / b[1] for a, b in zip(got[k], got["off"])]) for k in
                 ("seq", "conc")}
        h = res.horizon
        print(f"m={int(m)} {res.n_broadcasts} broadcasts ({res.status}), horizon "
              f"{'decided' if h['instant'] is None else h['instant']}: wall off "
              f"{med['off'][0]:.3f} s, after {med['seq'][0]:.3f} s ({pair['seq']:.2f}x), beside "
              f"{med['conc'][0]:.3f} s ({pair['conc']:.2f}x); CPU off {med['off'][1]:.3f} s, after "
              f"{med['seq'][1]:.3f} s ({cpair['seq']:.2f}x), beside {med['conc'][1]:.3f} s "
              f"({cpair['conc']:.2f}x); load {os.getloadavg()[0]:.2f}", flush=True)
        rows_out.append((int(m), med, pair, cpair))
    print(f"load average {os.getloadavg()} at the end")
    return rows_out


def thread_pairs(agents, events, repeats, centralised=False):
    """What set the thresholds of the automatic choice (``TWIN_THREAD_AGENTS``,
    docs/PERFORMANCE.md section 12): wall time of the twin beside the run over after it,
    paired and interleaved (the order swapped every pair), per size in ``agents``.

    Per agent (the kernels alone: ``engine._run`` of the run and of the first twin against
    ``engine._run_beside_first_twin``; seyboth, alpha 0.05, on the ring-plus-chords graph,
    ``events`` broadcasts at most, t_end 50, tol 1e-4, no set-up); centralised (the whole
    ``simulate`` call with ``roundoff_threads`` 1 and 2: thm9, gamma 0.9, on
    ``random_strongly_connected(m, mean_in_degree=3)``, ``events`` events, tol 1e-300)."""
    import os

    from benchmarks.distributed import _rule, sparse_graph
    from consensus.distributed import engine
    from consensus.distributed.horizon import first_twin_x0
    from consensus.network.presets import random_strongly_connected, random_symmetric

    print(f"load average {os.getloadavg()} at the start; CPUs usable "
          f"{len(os.sched_getaffinity(0))}")
    for m in agents:
        m = int(m)
        x0 = np.random.default_rng(1 if not centralised else 2).uniform(-5, 5, m)
        if centralised:
            g = random_strongly_connected(m, mean_in_degree=3.0, seed=5)
            kw = dict(gamma=0.9, tol=1e-300, t_end=1e12, max_events=int(events))

            def seq():
                return simulate(g, "thm9", x0, roundoff_threads=1, **kw)

            def conc():
                return simulate(g, "thm9", x0, roundoff_threads=2, **kw)
        else:
            g = sparse_graph(m) if m >= 50 else random_symmetric(m, p=0.5, seed=1)
            rule = _rule("seyboth")
            A = engine.adjacency_csr(g)
            setup = engine._Setup(g, rule, A, rule.resolve(g, A, check=False),
                                  engine.kernels("auto"))
            run = dict(t_end=50.0, tol=1e-4, max_events=int(events), max_wall_time=None,
                       zeno_patience=40, zeno_ratio=0.9, check_t1=True, ties="simultaneous")

            def seq():
                r = engine._run(setup, x0, **run)
                engine._run(setup, first_twin_x0(x0), **run,
                            twin=len(r.broadcast_times) + 2 * m + 1)
                return r

            def conc():
                return engine._run_beside_first_twin(setup, x0, run)[0]
        seq(), conc()
        ws, wc = [], []
        for i in range(repeats):
            for f, acc in ((seq, ws), (conc, wc)) if i % 2 == 0 else ((conc, wc), (seq, ws)):
                t = time.perf_counter()
                f()
                acc.append(time.perf_counter() - t)
        q = np.asarray(wc) / np.asarray(ws)
        print(f"m={m:7d}: after {np.median(ws) * 1e3:9.2f} ms, beside {np.median(wc) * 1e3:9.2f} "
              f"ms, paired beside/after median {np.median(q):.2f} (min {q.min():.2f}); load "
              f"{os.getloadavg()[0]:.2f}", flush=True)
    print(f"load average {os.getloadavg()} at the end")


def phases(repeats=31):
    """Where the check's time goes (docs/PERFORMANCE.md section 12), on the cases of
    :func:`cost`: medians over ``repeats`` calls with the check, CPU time.

    Centralised: the call, the noise twin (``consensus.centralised.compiled._twin``: since
    stop 32 the twin runs in the run's own loop call) and the twin's kernel (``run_runs``
    of the loop it takes).
    Per agent: the call without the check, and the kernels (``run_chunk``) of the run, of
    the first twin and of the later ones (the per-agent twins and the second twin, where
    a horizon is found), the twins' whole runs and the rest of the check (the comparison)."""
    import os

    from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate_distributed
    from consensus.centralised import compiled
    from consensus.centralised import simulate as csim
    from consensus.distributed import engine

    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    acc = {}

    def timed(name, fn):
        def wrapped(*a, **kw):
            c = time.process_time()
            try:
                return fn(*a, **kw)
            finally:
                acc.setdefault(name, []).append(time.process_time() - c)
        return wrapped

    cases = [(example1(), EXAMPLE1_X0, r) for r in ("thm1", "thm5", "cor3", "thm6", "thm9")]
    cases += [(example2(), EXAMPLE2_X0, r) for r in ("thm4", "thm7", "cor6", "thm8", "thm9")]
    K = compiled.kernels("python")
    real_rr, real_ra = K.run_runs, compiled._twin

    def rr(*a):
        if acc.get("in_twin"):
            return timed("twin kernel", real_rr)(*a)
        return real_rr(*a)

    def ra(*a, **kw):
        acc["in_twin"] = True
        try:
            return timed("twin", real_ra)(*a, **kw)
        finally:
            acc["in_twin"] = False

    K.run_runs, compiled._twin = rr, ra
    try:
        for g, x0, rid in cases:
            simulate(g, rid, x0, gamma=0.9)
            rows = []
            for _ in range(repeats):
                acc.clear()
                c = time.process_time()
                simulate(g, rid, x0, gamma=0.9)
                on = time.process_time() - c
                c = time.process_time()
                simulate(g, rid, x0, gamma=0.9, check_roundoff=False)
                off = time.process_time() - c
                rows.append((on, off, acc["twin"][0], sum(acc["twin kernel"])))
            on, off, tw, tk = np.median(rows, axis=0) * 1e3
            print(f"{g.name} {rid:5s} on {on:6.2f} off {off:6.2f} ms; twin {tw:6.2f} ms "
                  f"({tw / off:.2f} of off), its kernel {tk:6.2f} ms ({tk / tw:.0%} of the twin)")
    finally:
        K.run_runs, compiled._twin = real_rr, real_ra
    KD = engine.kernels("auto")
    real_chunk, real_run = KD.run_chunk, engine._run
    KD.run_chunk, engine._run = timed("kernel", real_chunk), timed("run", real_run)
    try:
        simulate_distributed(example1(), "seyboth", EXAMPLE1_X0)
        for g, x0 in ((example1(), EXAMPLE1_X0), (example2(), EXAMPLE2_X0)):
            for rid in ("seyboth", "seyboth-dyn"):
                for tol in (1e-4, 1e-10):
                    rows = []
                    for _ in range(repeats):
                        acc.clear()
                        c = time.process_time()
                        simulate_distributed(g, rid, x0, tol=tol)
                        on = time.process_time() - c
                        k, r = list(acc["kernel"]), list(acc["run"])   # the run, the twins
                        c = time.process_time()
                        simulate_distributed(g, rid, x0, tol=tol, check_roundoff=False)
                        off = time.process_time() - c
                        # the run's kernel, the first twin's, all the later twins' (the
                        # per-agent twins and the second one, where a horizon is found)
                        ks = ([k[0], k[1] if len(k) > 1 else 0.0, sum(k[2:])]
                              if len(k) == len(r) else [np.nan] * 3)
                        rows.append([on, off] + ks + [sum(r[1:]), len(r) - 1])
                    on, off, k0, k1, k2, twins, n_tw = np.median(rows, axis=0) * (
                        [1e3] * 6 + [1])
                    print(f"{g.name} {rid:11s} tol {tol:g}: on {on:6.2f} off {off:6.2f} ms; "
                          f"kernels: run {k0:.2f}, first twin {k1:.2f}, the {n_tw - 1:.0f} "
                          f"later twins {k2:.2f} ms ({(k1 + k2) / off:.2f} of off); the twins' "
                          f"runs {twins:.2f} ms, the rest of the check {on - off - twins:.2f} ms")
    finally:
        KD.run_chunk, engine._run = real_chunk, real_run
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.roundoff")
    ap.add_argument("--cases", type=int, default=300)
    ap.add_argument("--start", type=int, default=8)
    ap.add_argument("--digits", type=int, default=60)
    ap.add_argument("--cost", action="store_true",
                    help="measure the check's cost on Examples 1-2 instead (docs/PERFORMANCE.md)")
    ap.add_argument("--phases", action="store_true",
                    help="with --cost: where the check's time goes (twins and kernels)")
    ap.add_argument("--repeats", type=int, default=31)
    ap.add_argument("--threads", action="store_true",
                    help="with --cost: the per-agent check beside the run against after it "
                         "(--agents, --events; docs/PERFORMANCE.md section 12)")
    ap.add_argument("--agents", default="100000",
                    help="with --threads: agents, comma-separated sizes")
    ap.add_argument("--events", type=int, default=1_000_000,
                    help="with --threads: broadcasts at most (max_events)")
    ap.add_argument("--pairs", action="store_true",
                    help="with --cost --threads: the paired kernels that set the threshold")
    ap.add_argument("--centralised", action="store_true",
                    help="with --cost --threads --pairs: the centralised noise twin instead")
    args = ap.parse_args(argv)
    if args.cost and args.threads and args.pairs:
        return thread_pairs([int(a) for a in args.agents.split(",")], args.events,
                            args.repeats, args.centralised)
    if args.cost and args.threads:
        return threads([int(a) for a in args.agents.split(",")], args.events, args.repeats)
    if args.cost and args.phases:
        return phases(args.repeats)
    if args.cost:
        return cost(args.repeats)
    rows = []
    for seed in range(args.start, args.start + args.cases):
        r = compare_case(*random_case(seed), digits=args.digits)
        r["seed"] = seed
        rows.append(r)
        if r["escalated"] or r["engine_off"] or r["float64_off"]:
            print(f"seed {seed}: {r['rule']} m={r['m']} {r['n_events']} instants; handed to the "
                  f"oracle: {r['escalated']} (estimate {r['estimate']:.1e}); reference decided to "
                  f"{r['reference_limit'] or 'T1'}; engine leaves the "
                  f"oracle at {r['engine_off']}; float64 alone at {r['float64_off']}", flush=True)
    n = len(rows)
    print(f"{n} cases: handed to the oracle {sum(r['escalated'] for r in rows)}; engine off the "
          f"oracle {sum(r['engine_off'] is not None for r in rows)}; float64 alone off the oracle "
          f"{sum(r['float64_off'] is not None for r in rows)}")
    kept = [r for r in rows if not r["escalated"]]
    if kept:
        print(f"largest round-off estimate of a run kept in float64: "
              f"{max(r['estimate'] for r in kept):.1e}")
        ratio = np.median([r["t_run"] / r["t_plain"] for r in kept])
        print(f"median cost of the check where the run stays in float64: {ratio:.2f}x")
    return rows


if __name__ == "__main__":
    main()
