"""Compare mode: several rules on the same graph and x(0)."""

from __future__ import annotations

from dash import Input, Output, State, no_update

from consensus import ConsensusError, RULES
from consensus import figures as F

from .. import ids
from ..compute import run_simulation
from ..messages import error, info
from ..state import graph_from_store

__all__ = ["register", "compare_runs"]


def compare_runs(graph, rule_ids, gamma, x0, t_end, tol):
    """Run each applicable rule; returns (results, skipped [(id, reason)])."""
    results, skipped = [], []
    for rid in rule_ids or []:
        if rid not in RULES:
            continue
        try:
            results.append(run_simulation(graph, rid, gamma, "auto", x0, t_end, tol))
        except ConsensusError as exc:
            skipped.append((rid, str(exc)))
    return results, skipped


def register(app) -> None:
    @app.callback(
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
        prevent_initial_call=True,
    )
    def compare(_n, mode, tab, store, x0, gamma, rule_ids, t_end, tol):
        if tab != "compare":
            return no_update, no_update, no_update
        try:
            graph = graph_from_store(store)
            results, skipped = compare_runs(graph, rule_ids, gamma, x0, t_end, tol)
        except ConsensusError as exc:
            return no_update, no_update, error(exc)
        fig = F.compare_figure(results, mode=mode)
        table = F.compare_table(results).to_dict("records")
        msg = info("skipped: " + "; ".join(f"{r} ({why.split(';')[0]})" for r, why in skipped)) \
            if skipped else ""
        return fig, table, msg
