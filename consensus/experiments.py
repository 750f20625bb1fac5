"""Experiments of Section 5: Monte Carlo runs, gamma sweeps and the paper's tables.

The paper's protocol: ``x(0) ~ U[-5, 5]^m``, 50 runs, averages of the
per-run metrics. Runs are seeded (``numpy.random.default_rng(seed)`` draws
all initial states at once), so every number here is reproducible.

Work can be spread over any :class:`concurrent.futures.Executor`
(``executor.map`` over chunks of runs); without one it runs in-process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .graph import Graph
from .paper import GAMMAS, table_spec
from .presets import preset
from .rules import make_rule
from .simulate import simulate

__all__ = ["monte_carlo", "MonteCarloResult", "gamma_sweep", "reproduce_table", "initial_states"]


def initial_states(n_agents: int, runs: int, seed=0, low=-5.0, high=5.0) -> np.ndarray:
    """``runs`` initial states ``x(0) ~ U[low, high]^m``, shape ``(runs, m)``."""
    return np.random.default_rng(seed).uniform(low, high, size=(int(runs), n_agents))


@dataclass(frozen=True)
class MonteCarloResult:
    """Per-run metrics of a Monte Carlo experiment, and their means."""

    rule: str
    gamma: float
    runs: pd.DataFrame  # one row per run

    @property
    def mean(self) -> dict:
        cols = ["min_interval", "n_events", "T1", "mean_interval", "max_interval"]
        return {c: float(self.runs[c].mean()) for c in cols}

    def to_pandas(self) -> pd.DataFrame:
        return self.runs.copy()


def _run_chunk(args):
    graph, rule_id, params, x0s, sim_kwargs = args
    rule = make_rule(rule_id, **params)
    rows = []
    for x0 in x0s:
        res = simulate(graph, rule, x0, **sim_kwargs)
        m = res.metrics
        rows.append({"n_events": m.n_events, "min_interval": m.min_interval,
                     "mean_interval": m.mean_interval, "max_interval": m.max_interval,
                     "T1": m.T1, "status": res.status, "consensus_value": m.consensus_value})
    return rows


def monte_carlo(graph: Graph, rule: str, runs: int = 50, seed=0, gamma: float = 0.9,
                executor=None, chunks: int | None = None, x0s=None, **params) -> MonteCarloResult:
    """Run ``rule`` from ``runs`` random initial states (the paper's protocol).

    ``executor`` may be any :class:`concurrent.futures.Executor`; the runs are
    split into ``chunks`` (default: 2 per worker, or 1 in-process).
    """
    sim_keys = {"t_end", "tol", "max_events", "max_wall_time"}
    sim_kwargs = {k: params.pop(k) for k in list(params) if k in sim_keys}
    make_rule(rule, gamma=gamma, **params)  # validate before fanning out
    if x0s is None:
        x0s = initial_states(graph.n_agents, runs, seed)
    x0s = np.asarray(x0s, dtype=float)
    n_chunks = chunks or (1 if executor is None else 2 * getattr(executor, "_max_workers", 2))
    parts = [p for p in np.array_split(x0s, max(1, min(n_chunks, len(x0s)))) if len(p)]
    tasks = [(graph, rule, dict(gamma=gamma, **params), p, sim_kwargs) for p in parts]
    mapper = map if executor is None else executor.map
    rows = [row for chunk in mapper(_run_chunk, tasks) for row in chunk]
    df = pd.DataFrame(rows)
    df.insert(0, "run", np.arange(len(df)))
    return MonteCarloResult(rule, float(gamma), df)


def gamma_sweep(graph: Graph, rule: str, gammas=GAMMAS, runs: int = 50, seed=0,
                executor=None, **params) -> pd.DataFrame:
    """Mean metrics of ``rule`` for each ``gamma`` (as in Tables 1-3), with ``tau0``.

    Every gamma uses the same initial states (common random numbers).
    """
    x0s = initial_states(graph.n_agents, runs, seed)
    d = graph.diagnostics
    out = []
    for g in gammas:
        mc = monte_carlo(graph, rule, gamma=g, executor=executor, x0s=x0s, **params)
        row = {"gamma": float(g), "tau0": d.tau0(g, params.get("a"))}
        row.update({k: mc.mean[k] for k in ("min_interval", "n_events", "T1")})
        row["min_interval_min"] = float(mc.runs["min_interval"].min())
        out.append(row)
    return pd.DataFrame(out)


def reproduce_table(n: int, runs: int = 50, seed=0, executor=None, tol: float = 1e-4) -> pd.DataFrame:
    """Table ``n`` (1..5) of Section 5: our means beside the paper's values and the differences.

    ``tol`` is the T1 tolerance (the paper states 1e-4; see docs/REPRODUCTION.md
    for why Table 1 agrees with 1e-3 instead).
    """
    spec = table_spec(n)
    graph = preset(spec["graph"])
    rows = []
    if spec["kind"] == "gamma":
        gammas = [r["gamma"] for r in spec["rows"]]
        ours = gamma_sweep(graph, spec["rule"], gammas, runs=runs, seed=seed, executor=executor,
                           tol=tol)
        for paper_row, (_, our) in zip(spec["rows"], ours.iterrows()):
            row = {"gamma": paper_row["gamma"]}
            for key in ("tau0", "min_interval", "n_events", "T1"):
                row[key] = float(our[key])
                row[f"paper_{key}"] = paper_row[key]
                row[f"diff_{key}"] = float(our[key]) - paper_row[key]
            rows.append(row)
    else:
        x0s = initial_states(graph.n_agents, runs, seed)
        for paper_row in spec["rows"]:
            mc = monte_carlo(graph, paper_row["rule"], gamma=spec["gamma"], x0s=x0s,
                             executor=executor, tol=tol)
            mean = mc.mean
            row = {"rule": paper_row["rule"]}
            for key in ("min_interval", "n_events", "T1"):
                val = mean[key]
                if paper_row["rule"] == "continuous" and key != "T1":
                    val = None
                pv = paper_row[key]
                row[key] = val
                row[f"paper_{key}"] = pv
                row[f"diff_{key}"] = (val - pv) if (val is not None and pv is not None) else None
            rows.append(row)
    return pd.DataFrame(rows)
