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

A small sweep needs no job: :func:`run_inline` answers it in the Start request itself,
as *one* batch of the engine (so its rows are ``gamma_sweep``'s, which runs one batch too)
under a wall-clock budget the engine keeps (:data:`INLINE_SECONDS`). Which sweeps try:
:func:`inline_fits`, an estimate of the work from one run of the engine
(:data:`INLINE_WORK`); a sweep that does not fit, or whose batch the budget cut, is
the background job's, from its start (docs/PERFORMANCE.md, section 11).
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
           "inline_fits", "run_inline", "INLINE_SECONDS", "INLINE_WORK", "INLINE_PAIR_AGENTS",
           "INLINE_PROBE_SECONDS",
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


#: Wall-clock budget (s) of the engine's batch when a sweep is answered in the Start
#: request (:func:`run_inline`): the engine stops every run still going at this time, and
#: the sweep then goes to the background job instead. A web worker is never held longer
#: by a sweep than this (plus the request's own ~40 ms: checks, the figure).
INLINE_SECONDS = 0.25


#: Work (pairs x agents x the probe run's events) up to which a sweep is tried in the
#: Start request. The probe runs at the smallest γ, so its events overestimate a run's
#: mean 2-3 times. Measured for 9 γ x 50 runs (seed 7, one batch, machine loaded, load
#: average 5): Example 1 thm5 0.27 M, 40-130 ms; Example 1 thm9 0.42 M, 58 ms; Example 2
#: thm8 0.96 M, 79 ms, thm7 0.60 M, 137 ms; a ring of 6, 0.80 M, 212 ms; a ring of 10,
#: 4.7 M, 600 ms (the job's). Beyond the engine's budget the sweep goes to the job anyway.
INLINE_WORK = 1_000_000


#: Pairs x agents beyond which no probe is run: the sweep is the job's at once.
INLINE_PAIR_AGENTS = 8192


#: Wall-clock budget (s) of the probe run of :func:`inline_fits`.
INLINE_PROBE_SECONDS = 0.02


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


def inline_fits(job: dict, graph=None) -> bool:
    """Whether ``job`` is small enough to try in the Start request (:func:`run_inline`).

    A γ sweep of ``P`` (γ, run) pairs on ``n`` agents fits when ``P n`` is at most
    :data:`INLINE_PAIR_AGENTS` and ``P n e`` at most :data:`INLINE_WORK`, ``e`` the
    events of one run of the engine at the first γ and the first x(0) (the smallest
    γ, the most events for the error-norm rules of Theorems 5-9), within
    :data:`INLINE_PROBE_SECONDS`. A per-agent rule's sweep never does (its runs are
    the asynchronous engine's, one by one).
    """
    if job.get("parameter"):
        return False
    graph = graph if graph is not None else check_size(graph_from_store(job["graph"]))
    pairs = len(job["gammas"]) * job["runs"]
    if pairs * graph.n_agents > INLINE_PAIR_AGENTS:
        return False
    x0s = initial_states(graph.n_agents, 1, job["seed"])
    (probe,) = sweep_pairs(graph, job["rule"], job["gammas"][:1], x0s, 0, 1,
                           max_wall_time=INLINE_PROBE_SECONDS, max_events=MAX_EVENTS)
    if probe["status"] in ("budget", "max_events"):
        return False
    return pairs * graph.n_agents * max(1, int(probe["n_events"])) <= INLINE_WORK


def run_inline(job: dict, seconds: float = INLINE_SECONDS, graph=None) -> dict | None:
    """``job`` done in one batch of the engine within ``seconds``, or None.

    All (γ, run) pairs advance as one batch, as :func:`~consensus.analysis.experiments.gamma_sweep`
    runs them (:func:`~consensus.analysis.experiments.sweep_pairs` from 0 to the end), so the
    rows are ``gamma_sweep``'s for the same seed, and those of the background job
    (:func:`run_job`, the same pairs in chunks). ``seconds`` is the batch's wall-clock budget,
    kept by the engine: when it stopped any run, the partial runs are dropped and the
    answer is None (the caller hands the sweep to the background job, which starts over).
    """
    graph = graph if graph is not None else check_size(graph_from_store(job["graph"]))
    runs, gammas = job["runs"], job["gammas"]
    x0s = initial_states(graph.n_agents, runs, job["seed"])
    metrics = sweep_pairs(graph, job["rule"], gammas, x0s, 0, len(gammas) * runs,
                          max_wall_time=seconds, max_events=MAX_EVENTS)
    if any(m["status"] == "budget" for m in metrics):
        return None
    kept = [{k: m[k] for k in _RUN_KEYS} for m in metrics]
    rows = [_row(graph, job, g, kept[i * runs:(i + 1) * runs]) for i, g in enumerate(gammas)]
    return {**job, "rows": rows, "partial": [], "state": "done",
            "stopped": sum(m["status"] == "max_events" for m in metrics)}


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
