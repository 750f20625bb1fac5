"""Centralised (the paper's) and per-agent rules on one axis: broadcasts to reach T1.

A centralised triggering instant makes every agent sample and send, so it
counts as ``m`` broadcasts; a per-agent event is one broadcast. Both counts
include the initial broadcast of all ``m`` agents at ``t = 0`` (the
centralised engine lists ``t = 0`` among its instants; the asynchronous
engine starts from ``xh = x(0)``, which is that same broadcast). ``T1`` is in
both cases the first ``t`` with ``||x(t) - xi^T x(0) 1|| <= tol``.

``python -m consensus.distributed_compare --table 4|5 [--runs 50] [--seed 0]``
prints the table on the graph and ``x(0) ~ U[-5, 5]^m`` protocol of the
paper's Table 4 (Example 1) or Table 5 (Example 2).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from .errors import RuleNotApplicableError

__all__ = ["centralised_broadcasts", "distributed_broadcasts", "compare_table", "format_table"]

#: Centralised rules of Tables 4 and 5 (the paper's rows, continuous control left out).
CENTRALISED = {4: ("thm5", "cor3", "thm6", "thm9"), 5: ("thm7", "cor6", "thm8", "thm9")}
#: Per-agent rules in the comparison (dfj-* need undirected graphs: n/a on both examples).
DISTRIBUTED = (("seyboth", {}), ("seyboth-dyn", {}), ("seyboth", {"c1": 0.1}),
               ("seyboth", {"period": 0.05}), ("dfj-dist", {}), ("dfj-dyn", {}))


def centralised_broadcasts(res) -> tuple[int, int]:
    """``(instants, broadcasts)`` up to ``T1`` of a centralised run (``m`` per instant)."""
    n = int(res.metrics.n_events)
    return n, n * res.graph.n_agents


def distributed_broadcasts(res) -> tuple[int, int]:
    """``(distinct instants, broadcasts)`` up to ``T1`` of a per-agent run, the ``m``
    initial broadcasts at ``t = 0`` included."""
    T = res.T1 if np.isfinite(res.T1) else res.t_final
    n = res.broadcasts_until(T)
    inst = int(len(np.unique(res.broadcast_times[:n])))
    return inst + 1, n + res.n_agents


def compare_table(table: int, runs: int = 50, seed: int = 0, tol: float = 1e-4,
                  t_end: float = 200.0) -> pd.DataFrame:
    """Means over ``runs`` draws of ``x(0)`` (the same draws for every rule).

    Columns: ``rule``, ``kind``, ``instants`` and ``broadcasts`` to ``T1``, ``T1``,
    ``min_inter_event`` (centralised: the minimum interval; per-agent: the
    minimum over agents and runs), ``converged`` (runs that reached ``T1``).
    """
    from .async_engine import simulate_distributed
    from .analysis.experiments import initial_states
    from .presets import example1, example2
    from .simulate import simulate

    graph = {4: example1, 5: example2}[int(table)]()
    x0s = initial_states(graph.n_agents, runs, seed)
    rows = []
    for rid in CENTRALISED[int(table)]:
        inst, bc, T1, mi, ok = [], [], [], [], 0
        for x0 in x0s:
            r = simulate(graph, rid, x0, gamma=0.9, tol=tol, t_end=t_end)
            i, b = centralised_broadcasts(r)
            inst.append(i)
            bc.append(b)
            T1.append(r.T1)
            mi.append(r.metrics.min_interval)
            ok += bool(np.isfinite(r.T1))
        rows.append({"rule": rid, "kind": "centralised", "parameters": "gamma=0.9",
                     "instants": np.mean(inst), "broadcasts": np.mean(bc),
                     "T1": np.nanmean(T1), "min_inter_event": np.nanmin(mi), "converged": ok})
    for rid, params in DISTRIBUTED:
        label = ", ".join(f"{k}={v}" for k, v in params.items()) or "defaults"
        try:
            inst, bc, T1, mi, ok = [], [], [], [], 0
            used = None
            for x0 in x0s:
                r = simulate_distributed(graph, rid, x0, tol=tol, t_end=t_end,
                                         max_events=1_000_000, **params)
                used = r.params
                i, b = distributed_broadcasts(r)
                inst.append(i)
                bc.append(b)
                T1.append(r.T1)
                mi.append(float(np.min(r.min_inter_event)))
                ok += r.status == "converged"
            if "alpha" in used:
                label += f" (alpha={used['alpha']:.4g})"
            rows.append({"rule": rid, "kind": "per-agent", "parameters": label,
                         "instants": np.mean(inst), "broadcasts": np.mean(bc),
                         "T1": np.nanmean(T1), "min_inter_event": np.min(mi), "converged": ok})
        except RuleNotApplicableError as exc:
            rows.append({"rule": rid, "kind": "per-agent", "parameters": label,
                         "instants": np.nan, "broadcasts": np.nan, "T1": np.nan,
                         "min_inter_event": np.nan, "converged": 0,
                         "note": str(exc).split(";")[0]})
    return pd.DataFrame(rows)


def format_table(df: pd.DataFrame, table: int, runs: int, seed: int, tol: float) -> str:
    head = (f"Table {table} protocol ({'Example 1' if table == 4 else 'Example 2'}), {runs} runs, "
            f"x(0) ~ U[-5,5]^m (seed {seed}), tol {tol:g}; broadcasts to T1 (centralised "
            "instant = m broadcasts; the m initial broadcasts at t = 0 included)")
    lines = [head, "",
             "| rule | kind | parameters | instants to T1 | broadcasts to T1 | T1 | "
             "min inter-event | converged |", "|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        if not np.isfinite(r["broadcasts"]):
            lines.append(f"| {r['rule']} | {r['kind']} | {r['parameters']} | n/a | n/a | n/a | "
                         f"n/a | {r.get('note', '')} |")
            continue
        lines.append(f"| {r['rule']} | {r['kind']} | {r['parameters']} | {r['instants']:.2f} | "
                     f"{r['broadcasts']:.2f} | {r['T1']:.4f} | {r['min_inter_event']:.4g} | "
                     f"{int(r['converged'])}/{runs} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m consensus.distributed_compare")
    ap.add_argument("--table", type=int, choices=(4, 5), required=True)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-4)
    args = ap.parse_args(argv)
    df = compare_table(args.table, args.runs, args.seed, args.tol)
    print(format_table(df, args.table, args.runs, args.seed, args.tol))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
