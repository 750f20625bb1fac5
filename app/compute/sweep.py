"""The Sweep tab's job: a gamma sweep (or a per-agent rule's parameter sweep) in chunks.

A job is a plain dict (JSON, so that it can travel to the browser's stores): the
rule, the swept values, the runs per value, the rows done so far and its state.
:func:`step_job` advances it by one chunk of consecutive (value, run) pairs on the
package's batch engine (:func:`~consensus.analysis.experiments.sweep_pairs`), so its rows
are :func:`~consensus.analysis.experiments.gamma_sweep`'s for the same seed, run for run;
:func:`run_job` is the whole job as the background callback runs it
(:mod:`app.callbacks.sweep`), publishing after each chunk. Chunks aim at
:data:`CHUNK_SECONDS`; the first one is small, so the first progress comes soon
(docs/PERFORMANCE.md, section 10). A job stops at :data:`SWEEP_SECONDS`, or when nobody
has read its progress for :data:`ABANDON_SECONDS` (the page is gone).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from consensus import RULES, make_rule
from consensus.analysis.experiments import initial_states, sweep_means, sweep_pairs
from consensus.distributed.rules import is_distributed
from consensus.drawing.text import plain

from ..limits.field_ranges import number_between, whole_number
from ..state import graph_from_store
from . import sweep_per_agent as per_agent
from .paper_markers import paper_graph
from .simulation import MAX_EVENTS, check_size

__all__ = ["new_job", "sweep_fields", "count_fields", "first_chunk", "next_chunk", "step_job", "run_job",
           "published", "progress", "axis_values", "axis_symbol", "sweep_title", "current_job", "is_job",
           "CHUNK_SECONDS", "SWEEP_SECONDS", "ABANDON_SECONDS", "FINAL_STATES", "MAX_STEPS", "MAX_RUNS"]


#: Wall-clock seconds one chunk of the sweep aims at: the job publishes its progress
#: after each one (Dash polls every :data:`POLL_MS`).
CHUNK_SECONDS = 0.5


#: The first chunk: at most this many (gamma, run) pairs...
FIRST_CHUNK_RUNS = 64


#: ...and at most this many agent-runs (a 200-agent graph starts with 5 runs), so that the
#: first progress arrives within about a second.
FIRST_CHUNK_AGENT_RUNS = 1024


#: A chunk grows this many times while its cost model is unknown (one chunk measured)...
CHUNK_GROWTH = 4


#: ...and at most this many times once two chunks have measured it.
MAX_GROWTH = 16


#: A chunk slower than this (s) makes the next one smaller (progress, Cancel and the
#: abandoned-page check all wait for the chunk in progress).
CHUNK_CEILING = 2.0


#: Largest chunk (pairs): one batch of the engine beyond this gains nothing (measured:
#: 4,096 pairs cost 11 µs each on Example 1, a single batch of 15,000 pairs 10 µs each).
MAX_CHUNK_RUNS = 8192


#: Wall-clock budget per run: a chunk of ``n`` runs may take ``n`` times this at most
#: (runs still going then stop with status "budget" and are counted as stopped early).
RUN_SECONDS = 0.4


MAX_STEPS = 99


MAX_RUNS = 500


MAX_SEED = 2**63 - 1


#: Wall-clock budget of one whole sweep: a background job never runs longer than
#: about this (plus one chunk), whatever the steps and runs asked for.
SWEEP_SECONDS = 120.0


#: A sweep whose progress nobody has read for this long stops (its page was
#: closed or reloaded; Dash polls every POLL_MS).
ABANDON_SECONDS = 15.0


#: The states a job can end in.
FINAL_STATES = ("done", "cancelled", "budget", "failed", "abandoned")


#: The per-run metrics a job keeps of the gamma in progress.
_RUN_KEYS = ("min_interval", "n_events", "T1", "status")


def sweep_fields(gmin, gmax, steps, runs, seed) -> tuple[float, float, int, int, int]:
    """The sweep's fields as typed, checked: each error names the field and its range."""
    return (number_between("γ from", gmin, 0, 1, open_interval=True),
            number_between("γ to", gmax, 0, 1, open_interval=True),
            *count_fields(steps, runs, seed))


def count_fields(steps, runs, seed) -> tuple[int, int, int]:
    """The steps, runs and seed fields (every sweep has them), checked."""
    return (whole_number("steps", steps, 1, MAX_STEPS),
            whole_number("runs", runs, 1, MAX_RUNS),
            whole_number("seed", seed, 0, MAX_SEED, "2^63 - 1"))


def new_job(store, rule_id, gmin, gmax, steps, runs, seed, job_id=0, parameter=None,
            ties=None) -> dict:
    """Validate the sweep parameters and describe the job (JSON-ready).

    ``job_id`` tells one sweep of a page from the next (the Start button's
    click count, which every callback of the sweep sees). For a per-agent rule
    ``gmin``, ``gmax`` are the span of ``parameter`` (:func:`app.compute.sweep_per_agent.new_job`),
    and ``ties`` its runs' tie semantics (the per-agent row's field).
    """
    if is_distributed(rule_id):
        steps, runs, seed = count_fields(steps, runs, seed)
        return per_agent.new_job(store, rule_id, parameter, gmin, gmax, steps, runs, seed, job_id,
                                 ties)
    gmin, gmax, steps, runs, seed = sweep_fields(gmin, gmax, steps, runs, seed)
    graph = check_size(graph_from_store(store))
    make_rule(rule_id, gamma=gmin).check_applicable(graph.diagnostics)
    gammas = np.linspace(gmin, gmax, steps).round(6).tolist() if steps > 1 else [gmin]
    return {"graph": store, "rule": rule_id, "gammas": gammas, "runs": runs, "seed": seed,
            "rows": [], "partial": [], "stopped": 0, "state": "running", "id": job_id,
            "chunk": first_chunk(graph.n_agents, runs), "paper": paper_graph(graph)}


def first_chunk(n_agents: int, runs: int) -> int:
    """Pairs in the first chunk: small enough to show progress within about a second."""
    return max(1, min(runs, FIRST_CHUNK_RUNS, FIRST_CHUNK_AGENT_RUNS // max(1, n_agents)))


def next_chunk(size: int, seconds: float, target: float, smallest: int, before=None) -> int:
    """The next chunk's pairs after ``size`` pairs took ``seconds``.

    A chunk costs a fixed part (the Python of each event instant, paid once for
    the whole batch: on a 40-agent ring about 0.2 s whatever the runs) plus a
    part per run. ``before`` is the chunk before, ``(pairs, seconds)``: with it
    both parts are estimated, and the next chunk takes ``target`` seconds of
    per-run work, or as much as the fixed part where that alone exceeds the
    target (so the fixed part is at most half of any chunk). Without it the
    chunk grows by :data:`CHUNK_GROWTH` below ``target / 2``, and doubles up to
    :data:`CHUNK_CEILING` (a second point for the model). A chunk slower than
    that shrinks to the ceiling's worth, and no chunk grows beyond the ceiling's
    worth at its predecessor's cost per pair (an upper bound, the fixed part
    counted in). Growth is at most
    :data:`MAX_GROWTH` times; sizes stay within ``smallest`` .. :data:`MAX_CHUNK_RUNS`
    (``target = 0``: always ``smallest``).
    """
    if target <= 0:
        return int(smallest)
    if seconds >= CHUNK_CEILING:
        want = int(CHUNK_CEILING * size / seconds)
    elif before is not None and int(before[0]) != size:
        n0, t0 = int(before[0]), float(before[1])
        per_run = max((seconds - t0) / (size - n0), 1e-9)
        fixed = max(seconds - per_run * size, 0.0)
        want = min(int(max(target - fixed, fixed) / per_run), MAX_GROWTH * size)
    elif seconds < target / 2:
        want = CHUNK_GROWTH * size
    else:                                         # a second measurement, at twice the size
        want = 2 * size
    # never beyond what the ceiling allows at this chunk's own cost per pair (fixed part
    # included, so an upper bound): a noisy model must not make a chunk of a minute
    safe = int(CHUNK_CEILING * size / max(seconds, 1e-9))
    return int(max(smallest, min(want, safe, MAX_CHUNK_RUNS)))


def _row(graph, job, gamma, runs) -> dict:
    """The sweep's row at ``gamma``, as :func:`~consensus.analysis.experiments.gamma_sweep` computes it."""
    row = sweep_means(graph.diagnostics, gamma, pd.DataFrame(runs, columns=list(_RUN_KEYS)))
    tau0 = row["tau0"] if RULES[job["rule"]].family == "error_norm" else float("nan")
    return {"gamma": gamma, "tau0": float(tau0) if np.isfinite(tau0) else None,
            **{k: row[k] for k in ("min_interval", "n_events", "T1")}}


def step_job(job: dict, budget: float = CHUNK_SECONDS, graph=None, deadline: float | None = None,
             target: float | None = None) -> dict:
    """Advance ``job`` by chunks of the batch engine until ``budget`` seconds are spent.

    A chunk is ``job["chunk"]`` consecutive (gamma, run) pairs, run as *one*
    batch (:func:`consensus.analysis.experiments.sweep_pairs`, the pairs in
    :func:`~consensus.analysis.experiments.gamma_sweep`'s order, every gamma
    with the same initial states), so the rows are ``gamma_sweep``'s, run for
    run. After each chunk its size adapts to what it cost (:func:`next_chunk`:
    about ``target`` seconds' worth, default ``budget``; with ``budget=0`` a
    call runs one chunk, and with ``target=0`` too, every chunk has the first size). The runs of the gamma in progress are kept in
    ``job["partial"]``, so a chunk may end inside a gamma or span several.
    ``graph`` is ``job["graph"]`` already built (:func:`run_job` builds it once).
    ``deadline`` (a ``time.perf_counter()`` value) caps every chunk's wall time.
    """
    if job.get("parameter"):
        return per_agent.step_job(job, budget, graph, deadline, target, RUN_SECONDS, MAX_EVENTS)
    graph = graph if graph is not None else check_size(graph_from_store(job["graph"]))
    target = budget if target is None else target
    rows, partial = list(job["rows"]), list(job.get("partial", []))
    stopped = int(job.get("stopped", 0))
    runs, gammas = job["runs"], job["gammas"]
    smallest = first_chunk(graph.n_agents, runs)
    size = int(job.get("chunk") or smallest)
    x0s = initial_states(graph.n_agents, runs, job["seed"])
    total = len(gammas) * runs
    before = job.get("cost")                      # (pairs, seconds) of the chunk before
    start = time.perf_counter()
    while len(rows) < len(gammas):
        done = len(rows) * runs + len(partial)
        stop = min(total, done + size)
        if total - stop < size // 2:              # a small remainder joins this chunk
            stop = total
        wall = (stop - done) * RUN_SECONDS
        if deadline is not None:
            wall = max(1e-3, min(wall, deadline - time.perf_counter()))
        t0 = time.perf_counter()
        metrics = sweep_pairs(graph, job["rule"], gammas, x0s, done, stop,
                              max_wall_time=wall, max_events=MAX_EVENTS)
        cost = [stop - done, time.perf_counter() - t0]
        size = next_chunk(cost[0], cost[1], target, smallest, before)
        before = cost
        stopped += sum(m["status"] in ("budget", "max_events") for m in metrics)
        partial += [{k: m[k] for k in _RUN_KEYS} for m in metrics]
        while len(partial) >= runs:
            rows.append(_row(graph, job, gammas[len(rows)], partial[:runs]))
            partial = partial[runs:]
        if time.perf_counter() - start >= budget:
            break
    finished = len(rows) >= len(gammas)
    return {**job, "rows": rows, "partial": partial, "stopped": stopped, "chunk": size,
            "cost": before, "state": "done" if finished else "running"}


def run_job(job: dict, set_progress=None, chunk: float = CHUNK_SECONDS,
            budget: float = SWEEP_SECONDS, unread=None, patience: float = ABANDON_SECONDS) -> dict:
    """Run ``job`` to the end in chunks, publishing after each one.

    ``set_progress(published(job))`` is called after every chunk (Dash's
    progress hook in the dashboard); each chunk aims at ``chunk`` seconds of
    work (its first one is small: :func:`first_chunk`). The sweep stops with state ``"budget"``
    once ``budget`` seconds are spent, and with state ``"abandoned"`` once
    ``unread()`` (is the last publication still unread?) has said yes for
    ``patience`` seconds: nobody polls, the page is gone. The rows done so
    far are kept either way.
    """
    start = time.perf_counter()
    unread_since = None
    graph = check_size(graph_from_store(job["graph"]))
    while job["state"] == "running":
        job = step_job(job, budget=0.0, target=chunk, graph=graph, deadline=start + budget)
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
    keep = ("id", "rule", "gammas", "parameter", "values", "runs", "seed", "rows", "stopped",
            "state")
    return {**{k: job[k] for k in keep if k in job}, "name": job["graph"].get("name") or "",
            "paper": job.get("paper"),
            "done_runs": progress(job)[0]}


def progress(job) -> tuple[int, int]:
    """Runs done and runs in total."""
    done = job.get("done_runs")
    if done is None:
        done = len(job["rows"]) * job["runs"] + len(job.get("partial", []))
    return int(done), len(axis_values(job)) * job["runs"]


def axis_values(job) -> list:
    """The swept values: the γs, or a per-agent rule's parameter values."""
    return job["values"] if job.get("parameter") else job["gammas"]


def axis_symbol(job) -> str:
    """What the messages call the swept quantity: ``γ``, ``α``, ``σ``, ..."""
    return per_agent.SYMBOLS.get(job.get("parameter"), "?") if job.get("parameter") else "γ"


def sweep_title(job, runs: bool = True) -> str:
    """The plot's title: which sweep of which rule on which graph."""
    name = plain(job.get("name") or "") or "the current graph"
    what = f"{job['parameter']} sweep" if job.get("parameter") else "γ sweep"
    return (f"{what} of {plain(str(job.get('rule')))} on {name}"
            + (f" ({job['runs']} runs per {axis_symbol(job)})" if runs else ""))


def _rank(job) -> tuple:
    """Order of the versions of one sweep that reach the browser: an ended job beats one
    still running (an in-flight poll may deliver progress after Cancel), more rows beat
    fewer, and a placeholder (no runs done) comes last."""
    return (job["state"] in FINAL_STATES, len(job["rows"]), int(job.get("done_runs") or 0))


def current_job(n_start, *versions):
    """The most advanced version of the sweep started by click ``n_start``, or None."""
    mine = [j for j in versions if is_job(j) and j.get("id") == n_start]
    return max(mine, key=_rank) if mine else None


def is_job(job) -> bool:
    """Whether ``job`` has the shape :func:`published` gives (stores come from the browser)."""
    keys = ("rule", "values" if isinstance(job, dict) and job.get("parameter") else "gammas",
            "runs", "rows", "state")
    return (isinstance(job, dict) and all(k in job for k in keys) and isinstance(job["rows"], list)
            and isinstance(axis_values(job), list) and isinstance(job["runs"], int)
            and (job.get("parameter") is None or isinstance(job["parameter"], str))
            and job["state"] in ("running", *FINAL_STATES)
            and all(isinstance(r, dict) for r in job["rows"]))
