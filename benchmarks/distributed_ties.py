"""The measured effect of the tie semantics (issue 21): ``python -m benchmarks.distributed_ties``.

Per graph and rule, continuous and sampled (``h = 0.05``), both ``ties`` modes of
:func:`consensus.distributed.engine.simulate_distributed`, ``x(0) ~ U[-5, 5]^m`` with
seed 0 (Examples 1 and 2: the paper's ``x(0)``):

* broadcasts to ``t = 4`` (``tol = 1e-300``: no convergence stop), and how many of
  them share their instant with another broadcast;
* ``T1`` (``||x - c 1|| <= 1e-4``, ``t_end = 50``) and the broadcasts up to it.

The table is docs/DISTRIBUTED.md's "Measured effect of the tie semantics".
"""

from __future__ import annotations

import numpy as np

from consensus.distributed.engine import simulate_distributed
from consensus.network.graph import Graph
from consensus.network.presets import (EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, path_graph,
                                       random_symmetric)

__all__ = ["ring6_chord", "cases", "measure", "table"]

MODES = ("simultaneous", "sequential")


def ring6_chord(weights: bool = False) -> Graph:
    """A 6-ring with the chord 0-3 (``weights``: unequal weights 0.6..1.9)."""
    A = np.zeros((6, 6))
    edges = [(k, (k + 1) % 6) for k in range(6)] + [(0, 3)]
    w = [1.0, 1.3, 0.7, 1.9, 0.6, 1.1, 1.6] if weights else [1.0] * 7
    for (i, j), v in zip(edges, w):
        A[i, j] = A[j, i] = v
    return Graph.from_adjacency(A)


def cases():
    four = ("dfj-dist", "seyboth", "dfj-dyn", "seyboth-dyn")
    return [("5-path", path_graph(5), None, four),
            ("6-ring + chord", ring6_chord(), None, four),
            ("6-ring + chord, weighted", ring6_chord(True), None, four),
            ("random_symmetric(40, seed=0)", random_symmetric(40, seed=0), None, four),
            ("Example 1", example1(), np.asarray(EXAMPLE1_X0, float), ("seyboth", "seyboth-dyn")),
            ("Example 2", example2(), np.asarray(EXAMPLE2_X0, float), ("seyboth", "seyboth-dyn"))]


def measure():
    rows = []
    for name, g, x0, rules in cases():
        for rid in rules:
            for h in (None, 0.05):
                row = {"graph": name, "rule": rid, "h": h}
                for mode in MODES:
                    kw = dict(seed=0) if x0 is None else {}
                    a = simulate_distributed(g, rid, x0, t_end=4.0, tol=1e-300, check_t1=False,
                                             period=h, ties=mode, max_events=10 ** 6,
                                             check_roundoff=False, **kw)
                    b = simulate_distributed(g, rid, x0, t_end=50.0, tol=1e-4, period=h,
                                             ties=mode, max_events=10 ** 6, check_roundoff=False,
                                             **kw)
                    row[mode] = {"to4": a.n_broadcasts, "shared": a.n_shared,
                                 "steps": int(a.steps.max()) + 1 if a.n_broadcasts else 0,
                                 "T1": b.T1, "to_T1": b.n_broadcasts}
                rows.append(row)
    return rows


def _f(v):
    return "n/a" if not np.isfinite(v) else f"{v:.5g}"


def table(rows) -> str:
    out = ["| graph | rule | h | broadcasts to t = 4, sim / seq | sharing an instant, sim / seq "
           "| T1 sim / seq | broadcasts to T1, sim / seq |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        s, q = r["simultaneous"], r["sequential"]
        out.append(f"| {r['graph']} | {r['rule']} | {r['h'] or '-'} | {s['to4']:,} / {q['to4']:,} | "
                   f"{s['shared']:,} / {q['shared']:,} | {_f(s['T1'])} / {_f(q['T1'])} | "
                   f"{s['to_T1']:,} / {q['to_T1']:,} |")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(measure()))
