"""Large sparse graphs: per-event cost against one sparse mat-vec, memory, diagnostics.

The graphs are built here as CSR matrices directly (``consensus.Graph(L)``):
``Graph.from_edges`` validates edge by edge in Python, which is measured
separately (:func:`from_edges_seconds`).
"""

from __future__ import annotations

import cProfile
import io
import pstats
import resource
import time
import tracemalloc

import numpy as np
import scipy.sparse as sp

from consensus import Graph, make_rule, simulate

__all__ = ["spanning_tree_digraph", "strongly_connected_digraph", "per_event_cost",
           "diagnostics_seconds", "from_edges_seconds"]


def _laplacian(m, rows, cols, rng, weight_range=(0.5, 2.0)):
    keep = rows != cols
    adj = sp.csr_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(m, m))
    adj.sum_duplicates()
    adj.data = rng.uniform(*weight_range, size=adj.nnz)
    deg = np.asarray(adj.sum(axis=1)).ravel()
    return (adj - sp.diags(deg)).tocsr()


def spanning_tree_digraph(m, mean_in_degree=5.0, seed=0) -> Graph:
    """A random tree rooted at agent 1 (agent i > 1 listens to a random earlier agent)
    plus uniformly random links up to ``mean_in_degree``: one giant SCC, a few
    hundred singleton SCCs, and a spanning tree."""
    rng = np.random.default_rng(seed)
    child = np.arange(1, m)
    parent = (rng.random(m - 1) * child).astype(np.int64)
    n_extra = int(round((mean_in_degree - 1.0) * m))
    rows = np.concatenate([child, rng.integers(0, m, n_extra)])   # i listens to j: a_ij
    cols = np.concatenate([parent, rng.integers(0, m, n_extra)])
    return Graph(_laplacian(m, rows, cols, rng), name=f"tree+random{m}")


def strongly_connected_digraph(m, mean_in_degree=5.0, seed=0) -> Graph:
    """A directed ring through a random permutation plus random links: strongly connected."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(m)
    n_extra = int(round((mean_in_degree - 1.0) * m))
    rows = np.concatenate([perm, rng.integers(0, m, n_extra)])
    cols = np.concatenate([np.roll(perm, 1), rng.integers(0, m, n_extra)])
    return Graph(_laplacian(m, rows, cols, rng), name=f"scc{m}")


def _median_seconds(fn, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def per_event_cost(graph, rule_id, events=1000, gamma=0.9, seed=0, reps=1):
    """Seconds per event of ``simulate`` (1,000 events, recording agent 1 only) against
    one sparse mat-vec ``L @ x``, with tracemalloc's peak and the setup (diagnostics) time."""
    rule = make_rule(rule_id, gamma=gamma)
    x0 = np.random.default_rng(seed).uniform(-5, 5, graph.n_agents)
    t = time.perf_counter()
    rule.prepare(graph, x0)  # SCCs, xi, blocks: the graph analysis the rule needs
    setup = time.perf_counter() - t
    kw = dict(t_end=1e12, tol=1e-300, max_events=events + 1, record_agents=[0])
    simulate(graph, rule, x0, **dict(kw, max_events=3))  # warm
    tracemalloc.start()
    t = time.perf_counter()
    res = simulate(graph, rule, x0, **kw)
    first = time.perf_counter() - t
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    lap = graph.laplacian
    n_mv = 20 if graph.n_agents >= 50_000 else 100
    walls, cpus, mv_walls, mv_cpus = [first], [], [], []
    for _ in range(reps):  # run and mat-vecs interleaved, so that both see the same load
        c, t = time.process_time(), time.perf_counter()
        simulate(graph, rule, x0, **kw)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
        c, t = time.process_time(), time.perf_counter()
        for _ in range(n_mv):
            lap @ x0
        mv_walls.append((time.perf_counter() - t) / n_mv)
        mv_cpus.append((time.process_time() - c) / n_mv)
    n_ev = len(res.event_times) - 1
    wall, cpu = float(np.median(walls[1:])), float(np.median(cpus))
    matvec, matvec_cpu = float(np.median(mv_walls)), float(np.median(mv_cpus))
    per_event = wall / max(n_ev, 1)
    per_event_cpu = cpu / max(n_ev, 1)
    return {"m": graph.n_agents, "nnz": int(lap.nnz), "rule": rule_id, "events": n_ev,
            "status": res.status, "wall": wall, "per_event": per_event, "matvec": matvec,
            "ratio": per_event / matvec, "cpu": cpu, "per_event_cpu": per_event_cpu,
            "matvec_cpu": matvec_cpu, "ratio_cpu": per_event_cpu / matvec_cpu, "peak_mb": peak / 2**20, "setup": setup,
            "n_scc": graph.diagnostics.n_scc,
            "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def diagnostics_seconds(graph, profile=False):
    """Seconds of ``graph.diagnostics.summary()`` on a fresh graph (and its cProfile top)."""
    g = Graph(graph.laplacian.copy(), name=graph.name)  # fresh: nothing cached (a copy:
    # Graph() of another sparse Graph's read-only L raises in eliminate_zeros)
    prof = cProfile.Profile() if profile else None
    t = time.perf_counter()
    if prof:
        prof.enable()
    g.diagnostics.summary()
    if prof:
        prof.disable()
    wall = time.perf_counter() - t
    top = ""
    if prof:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(14)
        top = buf.getvalue()
    return wall, top


def from_edges_seconds(graph):
    """Seconds of ``Graph.from_edges`` on the same links, against ``Graph(L)`` from CSR."""
    coo = sp.coo_matrix(graph.adjacency)
    triples = list(zip(coo.col.tolist(), coo.row.tolist(), coo.data.tolist()))
    t = time.perf_counter()
    Graph.from_edges(triples, n_agents=graph.n_agents)
    slow = time.perf_counter() - t
    lap = graph.laplacian.copy()
    t = time.perf_counter()
    Graph(lap)
    fast = time.perf_counter() - t
    return slow, fast
