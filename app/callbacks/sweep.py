"""Sweep mode: a gamma sweep with Monte Carlo runs, as a Dash background callback.

The sweep runs in a background job (``background=True``, with the manager of
:mod:`app.background`), so no web worker is held while it computes. Versions
of the job reach the browser by four routes, each into its own store:

* ``sweep-pending``: the placeholder that ``started`` writes at once on Start;
* ``sweep-live``: what the job publishes after each :data:`CHUNK_SECONDS` chunk
  (Dash's ``progress=``);
* ``sweep-result``, relayed by ``finished`` into ``sweep-final``: its result;
* ``sweep-final`` again: ``cancelled``, when Cancel is pressed (Dash kills the
  job; the rows done so far are kept).

They can arrive in any order, so ``draw`` shows the most advanced version of
the sweep of the latest Start click (:func:`current_job`: ended beats running,
more rows beat fewer) and copies it to ``sweep-store`` for the export panel.
A job stops at :data:`SWEEP_SECONDS`, or when nobody has read its progress
for :data:`ABANDON_SECONDS` (the page is gone), and at most
:func:`app.background.max_jobs` run at once per machine.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd
from dash import Input, Output, State, ctx, no_update

from consensus import RULES, ConsensusError, ParameterError, make_rule
from consensus.drawing import figures as F
from consensus.analysis.experiments import initial_states, monte_carlo
from consensus.analysis.paper import TABLES
from consensus.text import plain

from .. import ids
from ..compute import MAX_EVENTS, check_size
from ..background import job_slot, progress_unread
from ..messages import describe, error, info, ok
from ..state import graph_from_store
from ..validation import callback

__all__ = ["register", "new_job", "step_job", "run_job", "published", "progress", "job_frame",
           "paper_frame", "CHUNK_SECONDS", "SWEEP_SECONDS"]

logger = logging.getLogger(__name__)

CHUNK_SECONDS = 0.25
#: Monte Carlo runs per batch inside one tick.
BATCH = 5
MAX_STEPS = 99
MAX_RUNS = 500
#: Wall-clock budget of one batch (all its runs together), so that one tick holds a
#: worker for at most about CHUNK_SECONDS + BATCH_SECONDS.
BATCH_SECONDS = 2.0
#: Wall-clock budget of one whole sweep: a background job never runs longer than
#: about this (plus one chunk), whatever the steps and runs asked for.
SWEEP_SECONDS = 120.0
#: A sweep whose progress nobody has read for this long stops (its page was
#: closed or reloaded; Dash polls every 0.5 s).
ABANDON_SECONDS = 15.0
#: The states a job can end in.
FINAL_STATES = ("done", "cancelled", "budget", "failed", "abandoned")


def new_job(store, rule_id, gmin, gmax, steps, runs, seed, job_id=0) -> dict:
    """Validate the sweep parameters and describe the job (JSON-ready).

    ``job_id`` tells one sweep of a page from the next (the Start button's
    click count, which every callback of the sweep sees).
    """
    try:
        gmin, gmax, steps, runs, seed = float(gmin), float(gmax), int(steps), int(runs), int(seed or 0)
    except (TypeError, ValueError, OverflowError):     # Infinity: int() overflows
        raise ParameterError("sweep: γ range, steps, runs and seed must be finite numbers") from None
    if not (0 < gmin < 1 and 0 < gmax < 1):
        raise ParameterError("gamma: sweep range must lie in the open interval (0, 1)")
    if not (1 <= steps <= MAX_STEPS):
        raise ParameterError(f"steps: must be between 1 and {MAX_STEPS}")
    if not (1 <= runs <= MAX_RUNS):
        raise ParameterError(f"runs: must be between 1 and {MAX_RUNS}")
    if not (0 <= seed < 2**63):
        raise ParameterError(f"seed: must be a whole number from 0 to 2^63 - 1, got {seed}")
    make_rule(rule_id, gamma=gmin).check_applicable(check_size(graph_from_store(store)).diagnostics)
    gammas = np.linspace(gmin, gmax, steps).round(6).tolist() if steps > 1 else [gmin]
    return {"graph": store, "rule": rule_id, "gammas": gammas, "runs": runs, "seed": seed,
            "rows": [], "partial": [], "stopped": 0, "state": "running", "id": job_id}


def step_job(job: dict, budget: float = CHUNK_SECONDS, graph=None) -> dict:
    """Advance ``job`` by batches of :data:`BATCH` runs until ``budget`` seconds are spent.

    Every gamma uses the same initial states (common random numbers, as in
    :func:`consensus.analysis.experiments.gamma_sweep`); the runs of the gamma in
    progress are kept in ``job["partial"]``, so a chunk may end inside a gamma.
    ``graph`` is ``job["graph"]`` already built (:func:`run_job` builds it once:
    rebuilding it and its spectra took 0.1 s of every 0.25 s chunk at 200 agents).
    """
    graph = graph if graph is not None else check_size(graph_from_store(job["graph"]))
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


def run_job(job: dict, set_progress=None, chunk: float = CHUNK_SECONDS,
            budget: float = SWEEP_SECONDS, unread=None, patience: float = ABANDON_SECONDS) -> dict:
    """Run ``job`` to the end in chunks, publishing after each one.

    ``set_progress(published(job))`` is called after every chunk (Dash's
    progress hook in the dashboard). The sweep stops with state ``"budget"``
    once ``budget`` seconds are spent, and with state ``"abandoned"`` once
    ``unread()`` (is the last publication still unread?) has said yes for
    ``patience`` seconds: nobody polls, the page is gone. The rows done so
    far are kept either way.
    """
    start = time.perf_counter()
    unread_since = None
    graph = check_size(graph_from_store(job["graph"]))
    while job["state"] == "running":
        job = step_job(job, budget=chunk, graph=graph)
        now = time.perf_counter()
        if job["state"] == "running" and now - start > budget:
            job = {**job, "state": "budget"}
        if job["state"] == "running" and unread is not None:
            unread_since = (unread_since or now) if unread() else None
            if unread_since is not None and now - unread_since > patience:
                job = {**job, "state": "abandoned"}
        if set_progress is not None:
            set_progress(published(job))
    return job


def published(job: dict) -> dict:
    """What the browser is sent of a job: its rows and counts, not the graph."""
    keep = ("id", "rule", "gammas", "runs", "seed", "rows", "stopped", "state")
    return {**{k: job[k] for k in keep}, "name": job["graph"].get("name") or "",
            "done_runs": progress(job)[0]}


def progress(job) -> tuple[int, int]:
    """Runs done and runs in total."""
    done = job.get("done_runs")
    if done is None:
        done = len(job["rows"]) * job["runs"] + len(job.get("partial", []))
    return int(done), len(job["gammas"]) * job["runs"]


def job_frame(job) -> pd.DataFrame:
    return pd.DataFrame(job["rows"], columns=["gamma", "tau0", "min_interval", "n_events", "T1"])


def paper_frame(graph_name: str, rule_id: str):
    """The published Table 1-3 rows for this graph and rule, if any."""
    for spec in TABLES.values():
        if spec["kind"] == "gamma" and spec["graph"] == graph_name and spec["rule"] == rule_id:
            return pd.DataFrame(spec["rows"])
    return None


def final_message(job):
    """The message beside the sweep controls once a job has ended."""
    n_rows, n_gammas = len(job["rows"]), len(job["gammas"])
    if job["state"] == "failed":
        return error(str(job.get("error") or "sweep: failed"))
    text = {"done": "done",
            "cancelled": f"cancelled after {n_rows} of {n_gammas} γ values",
            "abandoned": f"stopped after {n_rows} of {n_gammas} γ values: nobody was watching",
            "running": "running…",
            "budget": (f"stopped after {n_rows} of {n_gammas} γ values: a sweep may run "
                       f"{SWEEP_SECONDS:g} s at most (fewer steps or runs fit)")}[job["state"]]
    if job.get("stopped"):
        text += (f" · {job['stopped']} run(s) stopped early by the per-run budget "
                 f"(their means use the partial runs)")
    return (ok if job["state"] == "done" else info)(text)


def _rank(job) -> tuple:
    """Order of the versions of one sweep that reach the browser: an ended job beats one
    still running (an in-flight poll may deliver progress after Cancel), more rows beat
    fewer, and a placeholder (no runs done) comes last."""
    return (job["state"] in FINAL_STATES, len(job["rows"]), int(job.get("done_runs") or 0))


def current_job(n_start, *versions):
    """The most advanced version of the sweep started by click ``n_start``, or None."""
    mine = [j for j in versions if _is_job(j) and j.get("id") == n_start]
    return max(mine, key=_rank) if mine else None


def _drawn(job):
    df = job_frame(job)
    df.astype(float)                              # raises on rows the server did not write
    n, total = progress(job)
    name = job.get("name") or ""
    title = (f"γ sweep of {plain(job['rule'])} on {plain(name) or 'the current graph'} "
             f"({job['runs']} runs per γ)")
    fig = F.sweep_figure(df, title=title, paper=paper_frame(name, job["rule"]))
    state = "" if job["state"] == "done" else f" · {job['state']}"
    return fig, df.round(4).to_dict("records"), str(n), str(total), f"{len(df)} / {len(job['gammas'])} γ{state}"


#: The stores that versions of a sweep reach the browser in (module docstring).
_VERSIONS = (ids.SWEEP_PENDING, ids.SWEEP_LIVE, ids.SWEEP_FINAL)
_PARAMS = (State(ids.GRAPH_STORE, "data"), State(ids.SWEEP_RULE, "value"),
           State(ids.SWEEP_GMIN, "value"), State(ids.SWEEP_GMAX, "value"),
           State(ids.SWEEP_STEPS, "value"), State(ids.SWEEP_RUNS, "value"),
           State(ids.SWEEP_SEED, "value"))


def register(app) -> None:
    """Five small callbacks around one background job (module docstring)."""

    @callback(
        app,
        Output(ids.SWEEP_RESULT, "data"),
        Input(ids.SWEEP_START, "n_clicks"),
        *_PARAMS,
        background=True,
        progress=[Output(ids.SWEEP_LIVE, "data")],
        running=[(Output(ids.SWEEP_START, "disabled"), True, False),
                 (Output(ids.SWEEP_CANCEL, "disabled"), False, True)],
        cancel=[Input(ids.SWEEP_CANCEL, "n_clicks")],
        interval=500,
        prevent_initial_call=True,
    )
    def sweep(set_progress, n_start, store, rule_id, gmin, gmax, steps, runs, seed):
        """The background job: run the whole sweep, publishing as it goes."""
        try:
            job = new_job(store, rule_id, gmin, gmax, steps, runs, seed, n_start)
        except ConsensusError:
            return no_update                      # `started` shows the message
        last = [published(job)]

        def publish(p):
            last[0] = p
            set_progress(p)

        try:
            with job_slot():                      # at most max_jobs() sweeps at once per machine
                return published(run_job(job, publish, unread=progress_unread))
        except ConsensusError as exc:
            return {**last[0], "state": "failed", "error": describe(exc)}
        except Exception as exc:                  # noqa: BLE001 -- a job must end with an answer
            logger.exception("sweep job failed")
            return {**last[0], "state": "failed",
                    "error": f"sweep: stopped by an internal error ({type(exc).__name__}); "
                             f"the rows done so far are kept"}

    @callback(
        app,
        Output(ids.SWEEP_FINAL, "data", allow_duplicate=True),
        Input(ids.SWEEP_RESULT, "data"),
        prevent_initial_call=True,
    )
    def finished(result):
        """Relay the job's result (a callback that reads an output of the background job
        waits for the job to end, so ``draw`` reads this copy instead)."""
        return result if _is_job(result) else no_update

    @callback(
        app,
        Output(ids.SWEEP_PENDING, "data"),
        Output(ids.SWEEP_MSG, "children", allow_duplicate=True),
        Input(ids.SWEEP_START, "n_clicks"),
        *_PARAMS,
        prevent_initial_call=True,
        message=(ids.SWEEP_MSG, "children"),
    )
    def started(n_start, store, rule_id, gmin, gmax, steps, runs, seed):
        """At once, beside the background job: validate, and clear the plot."""
        try:
            return published(new_job(store, rule_id, gmin, gmax, steps, runs, seed, n_start)), no_update
        except ConsensusError as exc:
            return no_update, error(exc)

    @callback(
        app,
        Output(ids.FIG_SWEEP, "figure"),
        Output(ids.SWEEP_TABLE, "data"),
        Output(ids.SWEEP_PROGRESS, "value"),
        Output(ids.SWEEP_PROGRESS, "max"),
        Output(ids.SWEEP_LABEL, "children"),
        Output(ids.SWEEP_MSG, "children", allow_duplicate=True),
        Output(ids.SWEEP_STORE, "data"),
        *[Input(v, "data") for v in _VERSIONS],
        State(ids.SWEEP_START, "n_clicks"),
        prevent_initial_call=True,
        message=(ids.SWEEP_MSG, "children"),
    )
    def draw(pending, live, final, n_start):
        """Draw the most advanced version of the current sweep, whichever arrived last."""
        job = current_job(n_start, pending, live, final)
        if job is None:
            return (no_update,) * 7
        try:
            return (*_drawn(job), final_message(job), job)
        except (TypeError, ValueError, KeyError):      # a store the server did not write
            return (no_update,) * 7

    @callback(
        app,
        Output(ids.SWEEP_FINAL, "data", allow_duplicate=True),
        Input(ids.SWEEP_CANCEL, "n_clicks"),
        *[State(v, "data") for v in _VERSIONS],
        State(ids.SWEEP_START, "n_clicks"),
        prevent_initial_call=True,
    )
    def cancelled(_n, pending, live, final, n_start):
        """Cancel (Dash kills the job itself): keep the rows done so far."""
        job = current_job(n_start, pending, live, final)
        if job is None or job["state"] != "running":
            return no_update
        return {**job, "state": "cancelled"}


def _is_job(job) -> bool:
    """Whether ``job`` has the shape :func:`published` gives (stores come from the browser)."""
    keys = ("rule", "gammas", "runs", "rows", "state")
    return (isinstance(job, dict) and all(k in job for k in keys) and isinstance(job["rows"], list)
            and isinstance(job["gammas"], list) and isinstance(job["runs"], int)
            and job["state"] in ("running", *FINAL_STATES)
            and all(isinstance(r, dict) for r in job["rows"]))
