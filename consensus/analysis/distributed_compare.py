"""Centralised (the paper's) and per-agent rules on one axis: broadcasts to reach T1.

A centralised triggering instant makes every agent sample and send, so it
counts as ``m`` broadcasts; a per-agent event is one broadcast. Both counts
include the initial broadcast of all ``m`` agents at ``t = 0`` (the
centralised engine lists ``t = 0`` among its instants; the asynchronous
engine starts from ``xh = x(0)``, which is that same broadcast). ``T1`` is in
both cases the first ``t`` with ``||x(t) - xi^T x(0) 1|| <= tol``.

``etc-consensus reproduce --table 4|5 --per-agent [--runs 50] [--seed 0]`` (or
``python -m consensus.analysis.distributed_compare --table 4|5``) prints the table on the graph and ``x(0) ~ U[-5, 5]^m`` protocol of the
paper's Table 4 (Example 1) or Table 5 (Example 2).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from ..errors import RuleNotApplicableError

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


def _row(rid, kind, label, inst, bc, T1, mi, conv, drift=np.nan):
    """Means over the runs that reached ``T1`` (the others would be counted to ``t_end``)."""
    conv = np.asarray(conv, dtype=bool)
    ok = int(conv.sum())
    pick = (lambda v: float(np.mean(np.asarray(v, float)[conv])) if ok else np.nan)
    return {"rule": rid, "kind": kind, "parameters": label, "instants": pick(inst),
            "broadcasts": pick(bc), "T1": pick(T1),
            "min_inter_event": float(np.nanmin(mi)) if np.isfinite(mi).any() else np.nan,
            "converged": ok, "runs": int(len(conv)), "max_abs_drift": drift,
            "note": "" if ok else "no run reached T1"}


def compare_table(table: int, runs: int = 50, seed: int = 0, tol: float = 1e-4,
                  t_end: float = 200.0, ties: str = "simultaneous") -> pd.DataFrame:
    """Means over the ``runs`` draws of ``x(0)`` that reached ``T1`` (the same draws for
    every rule, those of :func:`~consensus.analysis.experiments.reproduce_table`).

    Columns: ``rule``, ``kind``, ``parameters``, ``instants`` and ``broadcasts`` to
    ``T1``, ``T1``, ``min_inter_event`` (centralised: the minimum interval;
    per-agent: the minimum over agents and runs), ``converged`` of ``runs``,
    ``max_abs_drift`` (per-agent: the largest ``|xi^T x(T1) - xi^T x(0)|``), ``note``.
    ``ties``: the per-agent runs' tie semantics (issue 21; the default, simultaneous, is
    :func:`~consensus.distributed.engine.simulate_distributed`'s).
    """
    from ..distributed.engine import check_ties, simulate_distributed
    from .experiments import initial_states
    from ..network.presets import example1, example2
    from ..centralised.simulate import simulate

    ties = check_ties(ties)
    graph = {4: example1, 5: example2}[int(table)]()
    x0s = initial_states(graph.n_agents, runs, seed)
    rows = []
    for rid in CENTRALISED[int(table)]:
        inst, bc, T1, mi, conv = [], [], [], [], []
        for x0 in x0s:
            # a table of means over runs is a sweep: no round-off twin (issue 24)
            r = simulate(graph, rid, x0, gamma=0.9, tol=tol, t_end=t_end, check_roundoff=False)
            i, b = centralised_broadcasts(r)
            inst.append(i)
            bc.append(b)
            T1.append(r.T1)
            mi.append(r.metrics.min_interval)
            conv.append(bool(np.isfinite(r.T1)))
        rows.append(_row(rid, "centralised", "gamma=0.9", inst, bc, T1, np.asarray(mi, float),
                         conv))
    for rid, params in DISTRIBUTED:
        label = ", ".join(f"{k}={v}" for k, v in params.items()) or "defaults"
        try:
            inst, bc, T1, mi, conv, drift = [], [], [], [], [], []
            used = None
            for x0 in x0s:
                r = simulate_distributed(graph, rid, x0, tol=tol, t_end=t_end,
                                         max_events=1_000_000, check_roundoff=False,
                                         ties=ties, **params)
                used = r.params
                i, b = distributed_broadcasts(r)
                inst.append(i)
                bc.append(b)
                T1.append(r.T1)
                mi.append(float(np.min(r.min_inter_event)))
                conv.append(r.status == "converged")
                drift.append(abs(r.drift))
            if "alpha" in used:
                label += f" (alpha={used['alpha']:.4g})"
            mi = np.asarray(mi, float)
            mi[~np.isfinite(mi)] = np.nan
            rows.append(_row(rid, "per-agent", label, inst, bc, T1, mi, conv, max(drift)))
        except RuleNotApplicableError as exc:
            row = _row(rid, "per-agent", label, [], [], [], np.array([np.nan]), [])
            row["note"] = str(exc).split(";")[0]
            rows.append(row)
    return pd.DataFrame(rows)


def _runs_cell(r) -> str:
    if int(r["runs"]) == 0:
        return str(r["note"])
    return f"{int(r['converged'])}/{int(r['runs'])}" + (f" ({r['note']})" if r["note"] else "")


def format_table(df: pd.DataFrame, table: int, runs: int, seed: int, tol: float,
                 fmt: str = "text") -> str:
    """``text`` (a Markdown table under a line saying the protocol), ``csv`` or ``json``."""
    if fmt == "csv":
        return df.to_csv(index=False)
    if fmt == "json":
        return df.to_json(orient="records")
    head = (f"Table {table} protocol ({'Example 1' if table == 4 else 'Example 2'}), {runs} runs, "
            f"x(0) ~ U[-5,5]^m (seed {seed}), tol {tol:g}; broadcasts to T1 (centralised "
            "instant = m broadcasts; the m initial broadcasts at t = 0 included); means over "
            "the runs that reached T1")
    lines = [head, "",
             "| rule | kind | parameters | instants to T1 | broadcasts to T1 | T1 | "
             "min inter-event | converged | max abs drift |", "|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        drift = f"{r['max_abs_drift']:.2g}" if np.isfinite(r["max_abs_drift"]) else "n/a"
        if not np.isfinite(r["broadcasts"]):
            lines.append(f"| {r['rule']} | {r['kind']} | {r['parameters']} | n/a | n/a | n/a | "
                         f"n/a | {_runs_cell(r)} | {drift} |")
            continue
        lines.append(f"| {r['rule']} | {r['kind']} | {r['parameters']} | {r['instants']:.2f} | "
                     f"{r['broadcasts']:.2f} | {r['T1']:.4f} | {r['min_inter_event']:.4g} | "
                     f"{int(r['converged'])}/{int(r['runs'])} | {drift} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m consensus.analysis.distributed_compare")
    ap.add_argument("--table", type=int, choices=(4, 5), required=True)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--format", choices=("text", "csv", "json"), default="text")
    args = ap.parse_args(argv)
    df = compare_table(args.table, args.runs, args.seed, args.tol)
    print(format_table(df, args.table, args.runs, args.seed, args.tol, args.format))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
