"""The Sweep tab for a per-agent rule: a Monte Carlo sweep of one of its parameters.

The per-agent rules (:mod:`consensus.distributed.rules`) have no ``γ``; the
tab sweeps one of their own parameters instead (``σ`` of Dimarogonas,
Frazzoli & Johansson 2012; ``c0``, ``c1``, ``α`` of Seyboth, Dimarogonas &
Johansson 2013; ``β``, ``θ`` of the dynamic versions; the period ``h``),
the others at their defaults for the graph. Pure functions: the background
job of :mod:`app.callbacks.sweep` calls :func:`new_job` and :func:`step_job`.

A job runs consecutive (value, run) pairs in chunks
(:func:`consensus.analysis.parameter_sweep.sweep_runs`, the pairs in
:func:`~consensus.analysis.parameter_sweep.parameter_sweep`'s order, every
value from the same initial states), each run an exact asynchronous
:func:`~consensus.distributed.engine.simulate_distributed` within the dashboard's
budgets (``max_events`` broadcasts, a wall-time budget per run, the
sweep's deadline), so its rows are ``parameter_sweep``'s for the same seed.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from consensus import ParameterError
from consensus.analysis.experiments import initial_states
from consensus.analysis.parameter_sweep import (DEFAULT_PARAMETER, check_sweep, default_values,
                                                sweep_row, sweep_runs, sweepable_parameters)
from consensus.drawing import sweep_figures

from .distributed import SYMBOLS, _dashboard_message, parameter_ranges
from ..limits.field_ranges import shown
from ..limits.caps import check_size
from ..state import graph_from_store

__all__ = ["COLUMNS", "parameter_options", "chosen_parameter", "span_title", "default_span",
           "span_fields", "new_job", "warm_engine", "step_job", "job_frame", "job_figure",
           "FIRST_CHUNK"]

#: The table's columns after the swept parameter's.
COLUMNS = ("broadcasts", "T1", "reached", "zeno", "diverged", "min_inter_event", "mean_abs_drift")
#: Runs in a job's first chunk (each run is one call of the engine: progress comes soon).
FIRST_CHUNK = 8
#: A chunk grows at most this many times from one to the next.
GROWTH = 4
#: Each run's end time and tolerance (the centralised sweep's:
#: :func:`~consensus.centralised.batch.simulate_batch`'s defaults).
T_END, TOL = 50.0, 1e-4


def parameter_options(rule_id) -> list[dict]:
    """The parameter dropdown's options for ``rule_id`` (``σ (sigma)``, ...)."""
    return [{"label": f"{SYMBOLS[p]} ({p})", "value": p} for p in sweepable_parameters(rule_id)]


def chosen_parameter(rule_id, parameter) -> str:
    """``parameter`` if ``rule_id`` has it, else the rule's default (``σ`` or ``α``)."""
    return parameter if parameter in sweepable_parameters(rule_id) else DEFAULT_PARAMETER[rule_id]


def span_title(graph, rule_id, parameter) -> str:
    """The from/to fields' hover text: the parameter's admissible range on this graph."""
    try:
        r = parameter_ranges(graph, rule_id)[parameter]
    except (KeyError, ParameterError):
        return ""
    where = f" = ({r.low:g}, {r.bound})" if r.bound else ""
    return (f"{parameter}: admissible {r.text()}{where} on this graph; the other parameters "
            f"keep their defaults" + (f" ({r.note})" if r.note else ""))


def default_span(graph, rule_id, parameter) -> tuple[float, float]:
    """The from/to values offered when the parameter is chosen (10 %..90 % of a bounded range)."""
    vals = default_values(graph, rule_id, parameter, steps=2)
    return vals[0], vals[-1]


def span_fields(graph, rule_id, parameter, vmin, vmax) -> tuple[float, float]:
    """The from/to fields as numbers in the parameter's admissible range on ``graph``, or
    a ``ParameterError`` naming the field (``α from``, ``α to``), the range and the value."""
    rng = parameter_ranges(graph, rule_id).get(parameter)
    if rng is None:
        raise ParameterError(f"parameter: rule {rule_id} sweeps one of "
                             f"{', '.join(sweepable_parameters(rule_id))}, got {parameter!r}")
    out, sym = [], SYMBOLS[parameter]
    for label, value in ((f"{sym} from", vmin), (f"{sym} to", vmax)):
        try:
            v = float(value) if not isinstance(value, bool) else math.nan
        except (TypeError, ValueError):
            v = math.nan
        if not rng.contains(v):
            where = f" = (0, {rng.bound})" if rng.bound else ""
            raise ParameterError(f"{label}: {parameter} must lie in {rng.text()}{where} on this "
                                 f"graph, got {shown(value)}")
        out.append(v)
    return out[0], out[1]


def new_job(store, rule_id, parameter, vmin, vmax, steps, runs, seed, job_id=0,
            ties=None) -> dict:
    """Validate a per-agent sweep and describe its job (JSON-ready); ``steps``, ``runs``
    and ``seed`` are already checked (:func:`app.callbacks.sweep.sweep_fields`). ``ties``:
    the per-agent row's field (blank: simultaneous; issue 21), used by every run."""
    from .distributed import parse_parameters

    graph = check_size(graph_from_store(store))
    ties = parse_parameters(graph, rule_id, {"ties": ties}).get("ties", "simultaneous")
    parameter = chosen_parameter(rule_id, parameter)
    vmin, vmax = span_fields(graph, rule_id, parameter, vmin, vmax)
    values = np.linspace(vmin, vmax, steps).round(6).tolist() if steps > 1 else [vmin]
    try:
        _, parameter, values, _ = check_sweep(graph, rule_id, parameter, values)
    except ParameterError as exc:
        raise ParameterError(_dashboard_message(exc)) from None
    return {"graph": store, "rule": rule_id, "parameter": parameter, "values": values,
            "runs": runs, "seed": seed, "rows": [], "partial": [], "stopped": 0,
            "state": "running", "id": job_id, "chunk": min(runs * len(values), FIRST_CHUNK),
            "paper": None, "ties": ties}


def _json_row(row: dict) -> dict:
    """NaN (no run reached T1) as None, so that the browser's stores hold plain JSON."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in row.items()}


def warm_engine(rule_id) -> None:
    """Load the engine's compiled kernels before any run is timed.

    numba loads them from its cache at the first call in a process (about a
    second; each job is a fresh process), inside the run's wall-time clock:
    the first run of a job was stopped by its per-run budget. A two-agent run
    loads them; afterwards it costs microseconds.
    """
    from consensus.distributed.engine import simulate_distributed
    from consensus.network.presets import path_graph

    simulate_distributed(path_graph(2), rule_id, [0.0, 1.0], t_end=1e-3, max_events=2,
                         check_roundoff=False)


def step_job(job: dict, budget: float, graph=None, deadline: float | None = None,
             target: float | None = None, run_seconds: float = 0.4,
             max_events: int = 20_000) -> dict:
    """Advance a per-agent ``job`` by chunks of runs until ``budget`` seconds are spent.

    A chunk is ``job["chunk"]`` consecutive (value, run) pairs; each run gets
    ``run_seconds`` of wall time at most (capped by ``deadline``, a
    ``time.perf_counter()`` value) and ``max_events`` broadcasts (the engine is
    loaded first, off the clock: :func:`warm_engine`). After each
    chunk the next one is sized to take about ``target`` seconds (default
    ``budget``) at the cost per run just measured, growing at most
    :data:`GROWTH` times. ``budget=0`` runs one chunk.
    """
    graph = graph if graph is not None else check_size(graph_from_store(job["graph"]))
    target = budget if target is None else target
    rows, partial = list(job["rows"]), list(job.get("partial", []))
    stopped = int(job.get("stopped", 0))
    runs, values, parameter = job["runs"], job["values"], job["parameter"]
    size = max(1, int(job.get("chunk") or FIRST_CHUNK))
    x0s = initial_states(graph.n_agents, runs, job["seed"])
    total = len(values) * runs
    if not rows and not partial:
        warm_engine(job["rule"])
    start = time.perf_counter()
    while len(rows) < len(values):
        done = len(rows) * runs + len(partial)
        stop = min(total, done + size)
        t0 = time.perf_counter()
        metrics = sweep_runs(graph, job["rule"], parameter, values, x0s, done, stop,
                             t_end=T_END, tol=TOL, max_events=max_events,
                             max_wall_time=run_seconds, deadline=deadline,
                             ties=job.get("ties") or "simultaneous")
        per_run = (time.perf_counter() - t0) / max(1, stop - done)
        size = max(1, min(GROWTH * size, int(target / max(per_run, 1e-6)))) if target > 0 else size
        stopped += sum(m["status"] in ("budget", "max_events") for m in metrics)
        partial += metrics
        while len(partial) >= runs:
            rows.append(_json_row(sweep_row(parameter, values[len(rows)], partial[:runs])))
            partial = partial[runs:]
        if time.perf_counter() - start >= budget:
            break
    finished = len(rows) >= len(values)
    return {**job, "rows": rows, "partial": partial, "stopped": stopped, "chunk": size,
            "state": "done" if finished else "running"}


def job_frame(job) -> pd.DataFrame:
    """The job's rows: the swept parameter's column, then :data:`COLUMNS` (NaN where no run
    reached ``T1``)."""
    return pd.DataFrame(job["rows"], columns=[job["parameter"], *COLUMNS]).astype(float)


def job_figure(job, title: str):
    """Mean broadcasts to ``T1`` and mean ``T1`` against the parameter (and the fraction of
    runs that reached ``T1`` where some did not)."""
    return sweep_figures.parameter_sweep_figure(job_frame(job), job["parameter"], title=title)
