"""Compare mode: several rules on the same graph and x(0)."""

from __future__ import annotations

import time

from dash import Input, Output, State, no_update

from consensus import ConsensusError, RULES
from consensus.drawing import figures as F

from .. import ids
from ..budget import COMPARE_AGENTS, cap_figure
from ..compute import (COMPARE_WALL_TIME, FIGURE_SECONDS, HEAVY_NICE, is_heavy,
                       run_simulation)
from ..messages import error, info
from ..state import graph_from_store
from ..validation import callback

__all__ = ["register", "compare_runs"]


#: The oracle line of Compare: precision, and the largest graph it is offered for.
ORACLE_DIGITS, ORACLE_AGENTS = 50, 50


def compare_runs(graph, rule_ids, gamma, x0, t_end, tol, budget=COMPARE_WALL_TIME, isolated=False,
                 oracle=False):
    """Run each applicable rule within one request's ``budget`` (seconds, shared).

    Each rule gets an equal share of what is left (at most the single-run
    cap); a rule stopped by it keeps its partial run (status ``"budget"``).
    ``oracle`` adds the first event-based rule once more at 50 digits
    (:func:`consensus.simulate` with ``digits``), on graphs of up to 50 agents:
    a line that should lie on top of the float64 one.
    Returns (results, skipped [(id, reason)]).
    """
    results, skipped = [], []
    todo = [(rid, None) for rid in dict.fromkeys(rule_ids or []) if rid in RULES]
    if oracle:
        first = next((rid for rid, _ in todo if RULES[rid].mode != "continuous"), None)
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
            results.append(run_simulation(graph, rid, gamma, "auto", x0, t_end, tol,
                                          max_wall_time=share, isolated=isolated, digits=digits))
        except ConsensusError as exc:
            skipped.append((name, str(exc)))
    return results, skipped


def compare_view(graph, rule_ids, gamma, x0, t_end, tol, mode, isolated=False, oracle=False):
    """(figure, table records, note text) of one Compare request (the figure as plotly
    JSON when ``isolated``, i.e. computed in a child process)."""
    results, skipped = compare_runs(graph, rule_ids, gamma, x0, t_end, tol, isolated=isolated,
                                    oracle=oracle)
    fig = cap_figure(F.compare_figure(results, mode=mode if mode in ("grid", "overlay") else "grid",
                                      max_agents=COMPARE_AGENTS))
    table = F.compare_table(results).to_dict("records")
    notes = []
    if skipped:
        notes.append("skipped: " + "; ".join(f"{r} ({why.split(';')[0]})" for r, why in skipped))
    stopped = [F.run_label(r) for r in results if r.status in ("budget", "max_events")]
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
        prevent_initial_call=True,
        message=(ids.COMPARE_MSG, "children"),
        heavy=True,
    )
    def compare(_n, mode, tab, store, x0, gamma, rule_ids, t_end, tol, oracle):
        if tab != "compare":
            return no_update, no_update, no_update
        try:
            graph = graph_from_store(store)
            if is_heavy(graph):    # runs and figure in a low-priority child with a deadline
                from ..isolate import run_with_deadline

                fig, table, notes = run_with_deadline(
                    compare_view, graph, rule_ids, gamma, x0, t_end, tol, mode, isolated=True,
                    timeout=COMPARE_WALL_TIME + FIGURE_SECONDS, nice=HEAVY_NICE, what="compare")
            else:
                fig, table, notes = compare_view(graph, rule_ids, gamma, x0, t_end, tol, mode,
                                                 oracle=bool(oracle))
        except ConsensusError as exc:
            return no_update, no_update, error(exc)
        return fig, table, (info(notes) if notes else "")
