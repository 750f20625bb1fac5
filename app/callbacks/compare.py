"""Compare mode: several rules on the same graph and x(0)."""

from __future__ import annotations

import time

from dash import Input, Output, State, no_update

from consensus import ConsensusError, ParameterError, RULES
from consensus.analysis.distributed_compare import centralised_broadcasts, distributed_broadcasts
from consensus.drawing import figures as F
from consensus.drawing import compare_figures
from consensus.distributed.rules import DIST_RULES

from .. import ids
from ..limits.response_budget import COMPARE_AGENTS, COMPARE_POINTS, COMPARE_TRACE_POINTS, cap_figure
from ..compute.simulation import (COMPARE_WALL_TIME, FIGURE_SECONDS, HEAVY_NICE, is_heavy,
                       run_simulation)
from ..compute.distributed import PARAMETERS, parse_parameters, run_distributed, status_text
from ..messages import error, info
from ..state import graph_from_store
from ..limits.validation import callback

__all__ = ["register", "compare_runs", "compare_records", "compare_view", "per_agent_parameters",
           "parameters_note", "TABLE_COLUMNS"]

#: The Compare table's columns; "broadcasts" is the common axis of centralised and per-agent
#: rules (a centralised instant counts as m broadcasts, :mod:`consensus.analysis.distributed_compare`).
TABLE_COLUMNS = ("rule", "theorem", "min interval", "events", "broadcasts", "T1", "decided", "status")


#: The oracle line of Compare: precision, and the largest graph it is offered for.
ORACLE_DIGITS, ORACLE_AGENTS = 50, 50


def per_agent_parameters(graph, rule_ids, values) -> dict:
    """``rule id -> parameters`` of each per-agent rule among ``rule_ids``: the parameter
    row's ``values`` (``name -> text``, blank = the rule's default for this graph) checked
    against the graph's admissible ranges (:func:`app.compute.distributed.parse_parameters`,
    :func:`consensus.distributed.admissible.check_parameters`; the sources' ranges, e.g.
    ``sigma in (0, 1)``, ``0 < alpha < lambda_2``). Raises ``ParameterError`` naming the
    rule, the parameter and its admissible range on the first bad value."""
    out = {}
    for rid in dict.fromkeys(rule_ids or []):
        if rid not in DIST_RULES:
            continue
        try:
            out[rid] = parse_parameters(graph, rid, values or {})
        except ParameterError as exc:
            raise ParameterError(f"per-agent parameters ({rid}): {exc}") from None
    return out


def compare_runs(graph, rule_ids, gamma, x0, t_end, tol, budget=COMPARE_WALL_TIME, isolated=False,
                 oracle=False, values=None):
    """Run each applicable rule within one request's ``budget`` (seconds, shared).

    Each rule gets an equal share of what is left (at most the single-run
    cap); a rule stopped by it keeps its partial run (status ``"budget"``).
    ``oracle`` adds the first event-based rule once more at 50 digits
    (:func:`consensus.simulate` with ``digits``), on graphs of up to 50 agents:
    a line that should lie on top of the float64 one. The per-agent rules run
    with ``values``, the parameter row's fields (:func:`per_agent_parameters`:
    every value is checked before anything runs; a bad one raises ``ParameterError``).
    Returns (results, skipped [(id, reason)]).
    """
    per_agent_parameters(graph, rule_ids, values)
    results, skipped = [], []
    todo = [(rid, None) for rid in dict.fromkeys(rule_ids or [])
            if rid in RULES or rid in DIST_RULES]
    if oracle:
        first = next((rid for rid, _ in todo if rid in RULES and RULES[rid].mode != "continuous"),
                     None)
        if first is None:
            skipped.append(("oracle", "choose an event-based rule to compare at 50 digits"))
        elif graph.n_agents > ORACLE_AGENTS:
            skipped.append(("oracle", f"the 50-digit line is offered for graphs of up to "
                                      f"{ORACLE_AGENTS} agents (this one has {graph.n_agents})"))
        else:
            todo.append((first, ORACLE_DIGITS))
    deadline = time.perf_counter() + float(budget)
    for k, (rid, digits) in enumerate(todo):
        share = (deadline - time.perf_counter()) / (len(todo) - k)
        name = rid if digits is None else f"{rid} @{digits} digits"
        if share <= 0.01:
            skipped.append((name, "the request's time budget was used up"))
            continue
        try:
            if rid in DIST_RULES:    # per-agent: the parameter row's values (checked above)
                results.append(run_distributed(graph, rid, values or {}, x0, t_end, tol,
                                               max_wall_time=share))
                continue
            # the run and its round-off check (issue 24) share the rule's part of the budget
            results.append(run_simulation(graph, rid, gamma, "auto", x0, t_end, tol,
                                          max_wall_time=share if digits else share / 2,
                                          isolated=isolated, digits=digits))
        except ConsensusError as exc:
            skipped.append((name, str(exc)))
    return results, skipped


def _is_per_agent(res) -> bool:
    return getattr(res.rule, "mode", "") == "distributed"


def _fmt(v) -> str:
    return F._fmt(v) if v is not None else "/"


def compare_records(results) -> list[dict]:
    """The Compare table: the paper's columns and ``broadcasts`` to ``T1`` (a centralised
    instant counts as m broadcasts; the m initial broadcasts at t = 0 included:
    :func:`consensus.analysis.distributed_compare.centralised_broadcasts` / ``distributed_broadcasts``)."""
    central = [r for r in results if not _is_per_agent(r)]
    rows = iter(compare_figures.compare_table(central).to_dict("records"))
    out = []
    for res in results:
        if _is_per_agent(res):
            inst, bc = distributed_broadcasts(res)
            mie = res.min_inter_event
            out.append({"rule": res.rule.id, "theorem": res.rule.source + " (per-agent)",
                        "min interval": _fmt(float(mie.min())) if res.n_broadcasts else "/",
                        "events": str(inst), "broadcasts": str(bc), "T1": _fmt(res.T1),
                        "decided": compare_figures.decided_cell(res),
                        "status": status_text(res)})
        else:
            row = next(rows)
            row["broadcasts"] = "/" if res.is_continuous else str(centralised_broadcasts(res)[1])
            out.append(row)
    return [{c: r.get(c, "") for c in TABLE_COLUMNS} for r in out]


def parameters_note(results) -> str:
    """What each per-agent run used: ``seyboth: c0 = 0, c1 = 0.3, alpha = 0.2`` (``h``
    only for a sampled run), so the figure and the table can be read against the row."""
    from ..compute.distributed import SYMBOLS

    parts = []
    for res in results:
        if not _is_per_agent(res):
            continue
        used = [f"{SYMBOLS[k]} = {float(v):.4g}" for k, v in res.params.items()
                if k in PARAMETERS and v is not None]
        parts.append(f"{res.rule.id}: {', '.join(used) or 'defaults'}")
    return "; ".join(parts)


def compare_view(graph, rule_ids, gamma, x0, t_end, tol, mode, isolated=False, oracle=False,
                 values=None):
    """(figure, table records, note text) of one Compare request (the figure as plotly
    JSON when ``isolated``, i.e. computed in a child process). Every run, per-agent ones
    included (with the parameter row's ``values``), is drawn in the one figure
    (:func:`consensus.drawing.compare_figures.compare_figure`) within the point budgets
    (:func:`app.limits.response_budget.cap_figure`)."""
    results, skipped = compare_runs(graph, rule_ids, gamma, x0, t_end, tol, isolated=isolated,
                                    oracle=oracle, values=values)
    fig = cap_figure(compare_figures.compare_figure(results, mode=mode if mode in ("grid", "overlay")
                                      else "grid", max_agents=COMPARE_AGENTS),
                     COMPARE_POINTS, floor=COMPARE_TRACE_POINTS)
    table = compare_records(results)
    notes = []
    used = parameters_note(results)
    if used:
        notes.append(f"per-agent rules, with the parameter row's values (blank = the default "
                     f"for this graph): {used}; broadcasts to T1: a centralised instant counts "
                     f"as m broadcasts")
    if skipped:
        notes.append("skipped: " + "; ".join(f"{r} ({why.split(';')[0]})" for r, why in skipped))
    stopped = [r.rule.id if _is_per_agent(r) else F.run_label(r) for r in results
               if r.status in ("budget", "max_events")]
    if stopped:
        notes.append("stopped early by the request's budget (shown up to there): " + ", ".join(stopped))
    return (fig.to_plotly_json() if isolated else fig), table, " · ".join(notes)


def register(app) -> None:
    @callback(
        app,
        Output(ids.FIG_COMPARE, "figure"),
        Output(ids.COMPARE_TABLE, "data"),
        Output(ids.COMPARE_MSG, "children"),
        Input(ids.COMPARE_RUN, "n_clicks"),
        Input(ids.COMPARE_MODE, "value"),
        Input(ids.TABS, "value"),
        Input(ids.GRAPH_STORE, "data"),
        Input(ids.X0_STORE, "data"),
        Input(ids.GAMMA_SLIDER, "value"),
        State(ids.COMPARE_RULES, "value"),
        State(ids.T_END, "value"),
        State(ids.TOL, "value"),
        State(ids.COMPARE_ORACLE, "value"),
        *[State(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        prevent_initial_call=True,
        message=(ids.COMPARE_MSG, "children"),
        heavy=True,
    )
    def compare(_n, mode, tab, store, x0, gamma, rule_ids, t_end, tol, oracle=None,
                *dist_values):
        # a bad per-agent parameter: its name and range beside the Compare controls, and
        # the last good figure and table stay (no_update)
        if tab != "compare":
            return no_update, no_update, no_update
        values = dict(zip(PARAMETERS, dist_values))
        try:
            graph = graph_from_store(store)
            per_agent_parameters(graph, rule_ids, values)    # before any run, in any process
            if is_heavy(graph):    # runs and figure in a low-priority child with a deadline
                from ..limits.isolate import run_with_deadline

                fig, table, notes = run_with_deadline(
                    compare_view, graph, rule_ids, gamma, x0, t_end, tol, mode, isolated=True,
                    values=values, timeout=COMPARE_WALL_TIME + FIGURE_SECONDS, nice=HEAVY_NICE,
                    what="compare")
            else:
                fig, table, notes = compare_view(graph, rule_ids, gamma, x0, t_end, tol, mode,
                                                 oracle=bool(oracle), values=values)
        except ConsensusError as exc:
            return no_update, no_update, error(exc)
        return fig, table, (info(notes) if notes else "")
