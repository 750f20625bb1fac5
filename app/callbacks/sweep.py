"""Sweep mode: gamma sweep with Monte Carlo runs, computed in chunks.

Progress without a background-callback manager: the job lives in a
``dcc.Store``; each ``dcc.Interval`` tick computes the next gamma values
(as many as fit in :data:`CHUNK_SECONDS`) and writes them back, so the
progress bar moves, Cancel stops it, and any worker can serve any tick.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
from dash import Input, Output, State, ctx, no_update

from consensus import RULES, ConsensusError, ParameterError, make_rule
from consensus import figures as F
from consensus.experiments import initial_states, monte_carlo
from consensus.paper import TABLES

from .. import ids
from ..compute import MAX_EVENTS, check_size
from ..messages import error, info, ok
from ..state import graph_from_store

__all__ = ["register", "new_job", "step_job", "progress", "job_frame", "paper_frame", "CHUNK_SECONDS"]

CHUNK_SECONDS = 0.25
#: Monte Carlo runs per batch inside one tick.
BATCH = 5
MAX_STEPS = 99
MAX_RUNS = 500
#: Wall-clock budget of one batch (all its runs together), so that one tick holds a
#: worker for at most about CHUNK_SECONDS + BATCH_SECONDS.
BATCH_SECONDS = 2.0


def new_job(store, rule_id, gmin, gmax, steps, runs, seed) -> dict:
    """Validate the sweep parameters and describe the job (JSON-ready)."""
    try:
        gmin, gmax, steps, runs, seed = float(gmin), float(gmax), int(steps), int(runs), int(seed or 0)
    except (TypeError, ValueError):
        raise ParameterError("sweep: γ range, steps, runs and seed must be numbers") from None
    if not (0 < gmin < 1 and 0 < gmax < 1):
        raise ParameterError("gamma: sweep range must lie in the open interval (0, 1)")
    if not (1 <= steps <= MAX_STEPS):
        raise ParameterError(f"steps: must be between 1 and {MAX_STEPS}")
    if not (1 <= runs <= MAX_RUNS):
        raise ParameterError(f"runs: must be between 1 and {MAX_RUNS}")
    make_rule(rule_id, gamma=gmin).check_applicable(check_size(graph_from_store(store)).diagnostics)
    gammas = np.linspace(gmin, gmax, steps).round(6).tolist() if steps > 1 else [gmin]
    return {"graph": store, "rule": rule_id, "gammas": gammas, "runs": runs, "seed": seed,
            "rows": [], "partial": [], "stopped": 0, "state": "running"}


def step_job(job: dict, budget: float = CHUNK_SECONDS) -> dict:
    """Advance ``job`` by batches of :data:`BATCH` runs until ``budget`` seconds are spent.

    Every gamma uses the same initial states (common random numbers, as in
    :func:`consensus.experiments.gamma_sweep`); the runs of the gamma in
    progress are kept in ``job["partial"]`` so one tick never blocks for long.
    """
    graph = check_size(graph_from_store(job["graph"]))
    d = graph.diagnostics
    rows, partial = list(job["rows"]), list(job.get("partial", []))
    stopped = int(job.get("stopped", 0))
    x0s = initial_states(graph.n_agents, job["runs"], job["seed"])
    start = time.perf_counter()
    while len(rows) < len(job["gammas"]):
        g = job["gammas"][len(rows)]
        batch = x0s[len(partial):len(partial) + BATCH]
        # max_wall_time is per run: the batch as a whole gets BATCH_SECONDS
        mc = monte_carlo(graph, job["rule"], gamma=g, x0s=batch,
                         max_wall_time=BATCH_SECONDS / len(batch), max_events=MAX_EVENTS)
        partial += mc.runs[["min_interval", "n_events", "T1"]].to_dict("records")
        stopped += int(mc.runs["status"].isin(["budget", "max_events"]).sum())
        if len(partial) >= job["runs"]:
            df = pd.DataFrame(partial)
            tau0 = d.tau0(g) if RULES[job["rule"]].family == "error_norm" else float("nan")
            rows.append({"gamma": g, "tau0": float(tau0) if np.isfinite(tau0) else None,
                         "min_interval": float(df["min_interval"].mean()),
                         "n_events": float(df["n_events"].mean()), "T1": float(df["T1"].mean())})
            partial = []
        if time.perf_counter() - start > budget:
            break
    done = len(rows) >= len(job["gammas"])
    return {**job, "rows": rows, "partial": partial, "stopped": stopped,
            "state": "done" if done else "running"}


def progress(job) -> tuple[int, int]:
    """Runs done and runs in total."""
    return len(job["rows"]) * job["runs"] + len(job.get("partial", [])), len(job["gammas"]) * job["runs"]


def job_frame(job) -> pd.DataFrame:
    return pd.DataFrame(job["rows"], columns=["gamma", "tau0", "min_interval", "n_events", "T1"])


def paper_frame(graph_name: str, rule_id: str):
    """The published Table 1-3 rows for this graph and rule, if any."""
    for spec in TABLES.values():
        if spec["kind"] == "gamma" and spec["graph"] == graph_name and spec["rule"] == rule_id:
            return pd.DataFrame(spec["rows"])
    return None


def _outputs(job, msg):
    df = job_frame(job)
    n, total = progress(job)
    name = job["graph"].get("name") or ""
    title = f"γ sweep of {job['rule']} on {name or 'the current graph'} ({job['runs']} runs per γ)"
    fig = F.sweep_figure(df, title=title, paper=paper_frame(name, job["rule"]))
    table = df.round(4).to_dict("records")
    return (job, job["state"] != "running", str(n), str(total), f"{len(df)} / {len(job['gammas'])} γ", fig, table, msg,
            job["state"] != "running")


def register(app) -> None:
    @app.callback(
        Output(ids.SWEEP_STORE, "data"),
        Output(ids.SWEEP_INTERVAL, "disabled"),
        Output(ids.SWEEP_PROGRESS, "value"),
        Output(ids.SWEEP_PROGRESS, "max"),
        Output(ids.SWEEP_LABEL, "children"),
        Output(ids.FIG_SWEEP, "figure"),
        Output(ids.SWEEP_TABLE, "data"),
        Output(ids.SWEEP_MSG, "children"),
        Output(ids.SWEEP_CANCEL, "disabled"),
        Input(ids.SWEEP_START, "n_clicks"),
        Input(ids.SWEEP_CANCEL, "n_clicks"),
        Input(ids.SWEEP_INTERVAL, "n_intervals"),
        State(ids.SWEEP_STORE, "data"),
        State(ids.GRAPH_STORE, "data"),
        State(ids.SWEEP_RULE, "value"),
        State(ids.SWEEP_GMIN, "value"), State(ids.SWEEP_GMAX, "value"),
        State(ids.SWEEP_STEPS, "value"), State(ids.SWEEP_RUNS, "value"),
        State(ids.SWEEP_SEED, "value"),
        prevent_initial_call=True,
    )
    def sweep(_start, _cancel, _tick, job, store, rule_id, gmin, gmax, steps, runs, seed):
        trigger = ctx.triggered_id
        if trigger == ids.SWEEP_START:
            try:
                job = new_job(store, rule_id, gmin, gmax, steps, runs, seed)
            except ConsensusError as exc:
                return (no_update,) * 7 + (error(exc), no_update)
            return _outputs(job, info("running…"))
        if not job:
            return (no_update,) * 9
        if trigger == ids.SWEEP_CANCEL:
            job = {**job, "state": "cancelled"}
            return _outputs(job, info(f"cancelled after {len(job['rows'])} of {len(job['gammas'])} γ values"))
        if job.get("state") != "running":
            return (no_update, True) + (no_update,) * 7
        try:
            job = step_job(job)
        except ConsensusError as exc:
            job = {**job, "state": "failed"}
            return _outputs(job, error(exc))
        msg = ok("done") if job["state"] == "done" else info("running…")
        if job.get("stopped"):
            msg = info(f"{'done' if job['state'] == 'done' else 'running…'} · {job['stopped']} run(s) "
                       f"stopped early by the per-request budget (their means use the partial runs)")
        return _outputs(job, msg)
