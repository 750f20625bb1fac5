"""Sweep mode: a gamma sweep with Monte Carlo runs, answered at once or as a background job.

Start's callback (``started``) checks the fields, then answers a small sweep itself
(:func:`app.compute.sweep.inline_fits`, :func:`~app.compute.sweep.run_inline`: one batch of
the engine within :data:`~app.compute.sweep.INLINE_SECONDS`, one web process's
:func:`~app.jobs.inline.inline_slot`): the table, the plot, the bar and the message come
in that one answer, with no job, no poll and no relay. Any other sweep it hands to the
background job through ``sweep-handoff`` (``{"id": the Start click}``), which runs
``background=True`` with the manager of :mod:`app.jobs.background`, so no web worker is
held while it computes. Versions of the job reach the browser by four routes, each into
its own store:

* ``sweep-pending``: the placeholder that ``started`` writes at once on Start;
* ``sweep-live``: what the job publishes after each chunk (Dash's ``progress=``,
  polled every :data:`POLL_MS`);
* ``sweep-result``, relayed by ``finished`` into ``sweep-final``: its result;
* ``sweep-final`` again: ``cancelled``, when Cancel is pressed (Dash kills the
  job; the rows done so far are kept).

They can arrive in any order, so ``draw`` shows the most advanced version of
the sweep of the latest Start click (:func:`current_job`: ended beats running,
more rows beat fewer) and copies it to ``sweep-store`` for the export panel.
The job runs the package's batch engine on chunks of consecutive (γ, run)
pairs (:func:`app.compute.sweep.step_job`, :func:`~consensus.analysis.experiments.sweep_pairs`):
its rows are :func:`~consensus.analysis.experiments.gamma_sweep`'s for the same
seed, run for run, at about the package's speed (docs/PERFORMANCE.md, section
10); the first chunk is small, so the first progress comes soon. The answer at once
runs the same pairs as one batch, as ``gamma_sweep`` does: the same rows.
A per-agent rule (no γ) sweeps one of its own parameters instead, chosen in
the parameter dropdown (:mod:`app.compute.sweep_per_agent`): always the job, with the same
budgets and progress, its runs those of :func:`~consensus.analysis.parameter_sweep.parameter_sweep`.
A job stops at :data:`SWEEP_SECONDS`, or when nobody has read its progress
for :data:`ABANDON_SECONDS` (the page is gone), and at most
:func:`app.jobs.background.max_jobs` run at once per machine.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
from dash import Input, Output, Patch, State, get_relative_path, no_update

from consensus import ConsensusError
from consensus.distributed.rules import is_distributed
from consensus.drawing import sweep_figures

from .. import ids
from ..compute import sweep as compute_sweep
from ..compute import sweep_per_agent as per_agent
from ..compute.sweep import (SWEEP_SECONDS, axis_symbol, axis_values, current_job, inline_fits,
                             is_job, new_job, progress, published, run_inline, run_job,
                             sweep_title)
from ..jobs.background import job_slot, progress_unread
from ..jobs.inline import inline_slot
from ..messages import describe, error, info, ok
from ..compute.paper_markers import (REPRODUCTION_PATH, REPRODUCTION_ROUTE, paper_frame,
                             paper_note, section_link)
from ..state import graph_from_store
from ..limits.validation import callback

__all__ = ["register", "job_frame", "job_figure", "paper_aside", "final_message", "axis_fields",
           "table_columns", "answer_at_once", "handoff_id", "figure_update", "POLL_MS"]

logger = logging.getLogger(__name__)

#: How often the browser polls the job's progress (ms).
POLL_MS = 250


def job_frame(job) -> pd.DataFrame:
    if job.get("parameter"):
        return per_agent.job_frame(job)
    return pd.DataFrame(job["rows"], columns=["gamma", "tau0", "min_interval", "n_events", "T1"])


def job_figure(job, title: str):
    """The sweep plot of ``job`` (a published job: rows, rule, and the paper's example it
    ran on, if any), with the paper's markers where the paper has values; a per-agent
    rule's sweep is :func:`app.compute.sweep_per_agent.job_figure`."""
    if job.get("parameter"):
        return per_agent.job_figure(job, title)
    paper = job.get("paper") if isinstance(job.get("paper"), str) else None
    note = paper_note(paper, str(job.get("rule")))
    return sweep_figures.sweep_figure(job_frame(job).astype(float), title=title,
                          paper=paper_frame(paper, str(job.get("rule"))),
                          paper_label=f"paper (Table {note[0]})" if note else "paper")


def paper_aside(job, href: str = REPRODUCTION_ROUTE):
    """What the page says beside the paper's markers: why they differ, and where that is shown."""
    from dash import html

    note = paper_note(job.get("paper") if isinstance(job.get("paper"), str) else None,
                      str(job.get("rule")))
    if note is None:
        return None
    number, text, section = note
    return html.Span([
        html.B(f"◇ paper (Table {number}): "), text, " ",
        html.A(f"docs/REPRODUCTION.md, “{section.replace('`', '')}”", href=section_link(section, href),
               target="_blank", rel="noopener"),
    ], className="paper-note")


def final_message(job):
    """The message beside the sweep controls once a job has ended."""
    n_rows, n_gammas, sym = len(job["rows"]), len(axis_values(job)), axis_symbol(job)
    if job["state"] == "failed":
        return error(str(job.get("error") or "sweep: failed"))
    text = {"done": "done",
            "cancelled": f"cancelled after {n_rows} of {n_gammas} {sym} values",
            "abandoned": f"stopped after {n_rows} of {n_gammas} {sym} values: nobody was watching",
            "running": "running…",
            "budget": (f"stopped after {n_rows} of {n_gammas} {sym} values: a sweep may run "
                       f"{SWEEP_SECONDS:g} s at most (fewer steps or runs fit)")}[job["state"]]
    if job.get("stopped"):
        text += (f" · {job['stopped']} run(s) stopped early by the per-run budget "
                 + ("(counted as not reaching T1)" if job.get("parameter")
                    else "(their means use the partial runs)"))
    return (ok if job["state"] == "done" else info)(text)


def table_columns(job) -> list[dict]:
    """The table's columns: the centralised sweep's, or the swept parameter and the
    per-agent means (:data:`app.compute.sweep_per_agent.COLUMNS`)."""
    names = ([job["parameter"], *per_agent.COLUMNS] if job.get("parameter")
             else ["gamma", "tau0", "min_interval", "n_events", "T1"])
    return [{"name": c, "id": c} for c in names]


def _shape(job):
    """What fixes the γ sweep plot's traces, legend and annotations besides their values
    (:func:`~consensus.drawing.sweep_figures.sweep_figure`): the rule, the paper's table,
    whether τ0 is drawn and whether any run reached T1. None for a plot with nothing to
    patch: a per-agent sweep's, one without rows, a store the server did not write."""
    try:
        if not is_job(job) or job.get("parameter") or not job["rows"]:
            return None
        df = job_frame(job).astype(float)
        return (str(job.get("rule")), job.get("paper") if isinstance(job.get("paper"), str) else None,
                bool(df["tau0"].notna().any()), bool(df["T1"].notna().any()))
    except (TypeError, ValueError, KeyError):
        return None


def _values(column) -> list:
    """A column as the plot's values: floats, None where NaN (a gap, as plotly draws NaN)."""
    return [None if not np.isfinite(v) else float(v) for v in column.to_numpy(float)]


def figure_update(job, before=None):
    """The sweep plot of ``job`` for a page that shows the plot of ``before`` (its
    ``sweep-store``): when both plots have the same traces (:func:`_shape`), a
    :class:`~dash.Patch` of the traces' values and the title only (the layout, the
    template and the paper's markers stay in the browser: 1 kB instead of 8, and no
    figure built on the server, 30 of a small sweep's 80 ms there); else the whole figure
    (:func:`job_figure`)."""
    shape = _shape(job)
    if shape is None or shape != _shape(before):
        return job_figure(job, sweep_title(job))
    df = job_frame(job).astype(float).sort_values("gamma")     # as sweep_figure orders them
    x = _values(df["gamma"])
    patch = Patch()
    for i, col in enumerate(["n_events", "min_interval", *(["tau0"] if shape[2] else []), "T1"]):
        patch["data"][i]["x"] = x
        patch["data"][i]["y"] = _values(df[col])
    patch["layout"]["title"]["text"] = sweep_title(job)
    return patch


def _drawn(job, before=None):
    df = job_frame(job)
    df.astype(float)                              # raises on rows the server did not write
    n, total = progress(job)
    fig = figure_update(job, before)
    state = "" if job["state"] == "done" else f" · {job['state']}"
    records = [{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for k, v in r.items()} for r in df.round(4).to_dict("records")]
    return (fig, records, str(n), str(total),
            f"{len(df)} / {len(axis_values(job))} {axis_symbol(job)}{state}")


#: The from/to values of a γ sweep when the fields switch back to γ.
GAMMA_SPAN = (0.1, 0.9)


def axis_fields(graph, rule_id, parameter, axis, vmin, vmax) -> tuple:
    """What the fields show for the chosen rule: ``(parameter options, parameter, its
    field's style, the from-label, its title, the range text, from, to, axis)``.

    A centralised rule sweeps γ (the parameter field hidden); a per-agent rule one of
    its parameters, with its admissible range on ``graph``. ``axis`` is what the
    from/to fields held (``"gamma"`` or a parameter): they keep the values typed while
    the swept quantity stays the same and the values stay admissible, and get the
    quantity's default span otherwise (:func:`app.compute.sweep_per_agent.default_span`).
    """
    if not is_distributed(rule_id):
        keep = axis == "gamma"
        return ([], None, {"display": "none"}, "γ from", "γ in (0, 1)", "",
                no_update if keep else GAMMA_SPAN[0], no_update if keep else GAMMA_SPAN[1],
                "gamma")
    p = per_agent.chosen_parameter(rule_id, parameter)
    title = per_agent.span_title(graph, rule_id, p)
    try:
        rng = per_agent.parameter_ranges(graph, rule_id)[p].text()
    except (ConsensusError, KeyError):
        rng = ""
    try:
        per_agent.span_fields(graph, rule_id, p, vmin, vmax)
        keep = axis == p
    except ConsensusError:
        keep = False
    try:
        lo, hi = (no_update, no_update) if keep else per_agent.default_span(graph, rule_id, p)
    except ConsensusError:
        lo, hi = no_update, no_update
    return (per_agent.parameter_options(rule_id), p, {}, f"{per_agent.SYMBOLS[p]} from", title,
            f"{per_agent.SYMBOLS[p]} ∈ {rng}" if rng else "", lo, hi, p)


def answer_at_once(job) -> dict | None:
    """``job`` done in the Start request, or None (it is the background job's): when it is
    small (:func:`app.compute.sweep.inline_fits`), this web process's inline slot is free
    (:func:`app.jobs.inline.inline_slot`) and the engine finished every run within its
    budget (:func:`app.compute.sweep.run_inline`)."""
    from ..compute.simulation import check_size

    graph = check_size(graph_from_store(job["graph"]))
    if not inline_fits(job, graph):
        return None
    with inline_slot() as free:
        return run_inline(job, compute_sweep.INLINE_SECONDS, graph) if free else None


def handoff_id(handoff):
    """The Start click a ``sweep-handoff`` store names, or None (a store the server did
    not write)."""
    if isinstance(handoff, dict) and isinstance(handoff.get("id"), int) \
            and not isinstance(handoff.get("id"), bool):
        return handoff["id"]
    return None


def _failed(n_start, rule_id, exc) -> dict:
    """A job that could not start (its fields changed between Start and the hand-off)."""
    return {"id": n_start, "rule": rule_id if isinstance(rule_id, str) else "", "gammas": [],
            "runs": 1, "rows": [], "stopped": 0, "state": "failed", "error": describe(exc),
            "name": "", "paper": None, "done_runs": 0}


#: The stores that versions of a sweep reach the browser in (module docstring).
_VERSIONS = (ids.SWEEP_PENDING, ids.SWEEP_LIVE, ids.SWEEP_FINAL)
#: What a drawn sweep sets besides its message: what ``draw`` sets, and the Start
#: request's answer for a sweep done at once.
_VIEW_OUTPUTS = (Output(ids.FIG_SWEEP, "figure", allow_duplicate=True),
                 Output(ids.SWEEP_TABLE, "data", allow_duplicate=True),
                 Output(ids.SWEEP_PROGRESS, "value", allow_duplicate=True),
                 Output(ids.SWEEP_PROGRESS, "max", allow_duplicate=True),
                 Output(ids.SWEEP_LABEL, "children", allow_duplicate=True),
                 Output(ids.SWEEP_STORE, "data", allow_duplicate=True))
_PARAMS = (State(ids.GRAPH_STORE, "data"), State(ids.SWEEP_RULE, "value"),
           State(ids.SWEEP_GMIN, "value"), State(ids.SWEEP_GMAX, "value"),
           State(ids.SWEEP_STEPS, "value"), State(ids.SWEEP_RUNS, "value"),
           State(ids.SWEEP_SEED, "value"), State(ids.SWEEP_PARAM, "value"),
           # a per-agent rule's runs use the tie semantics of the per-agent row (issue 21)
           State(ids.DIST_FIELDS["ties"], "value"))


def register(app) -> None:
    """Seven small callbacks around one background job (module docstring), and the route
    of the document the paper's markers link to."""
    _serve_reproduction(app)

    @callback(
        app,
        Output(ids.SWEEP_RESULT, "data"),
        Input(ids.SWEEP_HANDOFF, "data"),
        *_PARAMS,
        background=True,
        progress=[Output(ids.SWEEP_LIVE, "data")],
        running=[(Output(ids.SWEEP_START, "disabled"), True, False),
                 (Output(ids.SWEEP_CANCEL, "disabled"), False, True)],
        cancel=[Input(ids.SWEEP_CANCEL, "n_clicks")],
        interval=POLL_MS,
        prevent_initial_call=True,
    )
    def sweep(set_progress, handoff, store, rule_id, gmin, gmax, steps, runs, seed,
              parameter=None, ties=None):
        """The background job: run the whole sweep, publishing as it goes."""
        n_start = handoff_id(handoff)
        if n_start is None:
            return no_update
        try:
            job = new_job(store, rule_id, gmin, gmax, steps, runs, seed, n_start, parameter, ties)
        except ConsensusError as exc:             # `started` checked them: a field changed since
            return _failed(n_start, rule_id, exc)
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
        return result if is_job(result) else no_update

    @callback(
        app,
        Output(ids.SWEEP_PENDING, "data"),
        Output(ids.SWEEP_MSG, "children", allow_duplicate=True),
        Output(ids.SWEEP_HANDOFF, "data"),
        *_VIEW_OUTPUTS,
        Input(ids.SWEEP_START, "n_clicks"),
        *_PARAMS,
        State(ids.SWEEP_STORE, "data"),
        running=[(Output(ids.SWEEP_START, "disabled"), True, False)],
        prevent_initial_call=True,
        message=(ids.SWEEP_MSG, "children"),
    )
    def started(n_start, store, rule_id, gmin, gmax, steps, runs, seed, parameter=None,
                ties=None, drawn=None):
        """Check the fields; answer a small sweep at once (the view, in this one answer;
        the plot a Patch of the one ``drawn`` where it can be, :func:`figure_update`), or
        clear the plot and hand the sweep to the background job."""
        try:
            job = new_job(store, rule_id, gmin, gmax, steps, runs, seed, n_start, parameter, ties)
        except ConsensusError as exc:
            return (no_update, error(exc), no_update, *(no_update,) * len(_VIEW_OUTPUTS))
        done = answer_at_once(job)
        if done is not None:
            shown = published(done)
            fig, records, value, top, label = _drawn(shown, drawn)
            return (no_update, final_message(shown), no_update, fig, records, value, top,
                    label, shown)
        return (published(job), no_update, {"id": n_start}, *(no_update,) * len(_VIEW_OUTPUTS))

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
        State(ids.SWEEP_STORE, "data"),
        prevent_initial_call=True,
        message=(ids.SWEEP_MSG, "children"),
    )
    def draw(pending, live, final, n_start, drawn=None):
        """Draw the most advanced version of the current sweep, whichever arrived last
        (the plot a Patch of the one ``drawn`` where it can be, :func:`figure_update`)."""
        job = current_job(n_start, pending, live, final)
        if job is None:
            return (no_update,) * 7
        try:
            return (*_drawn(job, drawn), final_message(job), job)
        except (TypeError, ValueError, KeyError):      # a store the server did not write
            return (no_update,) * 7

    @callback(
        app,
        Output(ids.SWEEP_PARAM, "options"),
        Output(ids.SWEEP_PARAM, "value"),
        Output(ids.SWEEP_PARAM_FIELD, "style"),
        Output(ids.SWEEP_FROM_LABEL, "children"),
        Output(ids.SWEEP_FROM_LABEL, "title"),
        Output(ids.SWEEP_PARAM_RANGE, "children"),
        Output(ids.SWEEP_GMIN, "value"),
        Output(ids.SWEEP_GMAX, "value"),
        Output(ids.SWEEP_AXIS, "data"),
        Input(ids.SWEEP_RULE, "value"),
        Input(ids.SWEEP_PARAM, "value"),
        Input(ids.GRAPH_STORE, "data"),
        State(ids.SWEEP_AXIS, "data"),
        State(ids.SWEEP_GMIN, "value"),
        State(ids.SWEEP_GMAX, "value"),
        prevent_initial_call=True,
    )
    def sweep_axis(rule_id, parameter, store, axis, vmin, vmax):
        """γ, or the per-agent rule's parameter: the fields, their range (:func:`axis_fields`)."""
        return axis_fields(graph_from_store(store), rule_id, parameter, axis, vmin, vmax)

    @callback(
        app,
        Output(ids.SWEEP_TABLE, "columns"),
        Input(ids.SWEEP_STORE, "data"),
        prevent_initial_call=True,
    )
    def table_header(job):
        """The table's columns follow the sweep drawn: γ's, or the swept parameter's."""
        return table_columns(job) if is_job(job) else no_update

    @callback(
        app,
        Output(ids.SWEEP_PAPER_NOTE, "children"),
        Input(ids.SWEEP_STORE, "data"),
        prevent_initial_call=True,
    )
    def paper_note_beside(job):
        """Beside the paper's markers: why they differ from ours, with a link to the finding."""
        if not is_job(job):
            return no_update
        return paper_aside(job, get_relative_path(REPRODUCTION_ROUTE))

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


def _serve_reproduction(app) -> None:
    """``REPRODUCTION_ROUTE``: docs/REPRODUCTION.md as plain text (the finding the sweep's
    paper markers link to), or 404 where the documents are not installed."""
    import flask

    def reproduction():
        if not REPRODUCTION_PATH.is_file():
            flask.abort(404)
        return flask.Response(REPRODUCTION_PATH.read_bytes(), mimetype="text/plain",
                              headers={"Cache-Control": "public, max-age=3600"})

    app.server.add_url_rule(REPRODUCTION_ROUTE, "reproduction_md", reproduction)


