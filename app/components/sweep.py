"""The Sweep tab: a gamma sweep with Monte Carlo runs (Tables 1-3), or for a per-agent
rule a sweep of one of its parameters (the parameter field, hidden otherwise)."""

from __future__ import annotations

from dash import dash_table, dcc, html

from .. import ids
from .common import field, msg_slot
from .plots import graph_config

__all__ = ["sweep_panel"]


def sweep_panel(rule_opts, rule="thm5"):
    return html.Div([
        html.Div([
            field("rule", dcc.Dropdown(id=ids.SWEEP_RULE, options=rule_opts, value=rule,
                                       clearable=False, searchable=False, maxHeight=360),
                  className="sweep-rule"),
            html.Div([
                html.Label("parameter", htmlFor=ids.SWEEP_PARAM, className="field-label",
                           title="the per-agent rule's parameter to sweep (the others keep "
                                 "their defaults for this graph)"),
                dcc.Dropdown(id=ids.SWEEP_PARAM, options=[], value=None, clearable=False,
                             searchable=False, style={"minWidth": "8em"}),
                html.Span("", id=ids.SWEEP_PARAM_RANGE, className="field-hint",
                          style={"fontSize": "13px", "color": "#52606d"}),
            ], id=ids.SWEEP_PARAM_FIELD, className="field", style={"display": "none"}),
            html.Div([
                html.Label("γ from", id=ids.SWEEP_FROM_LABEL, htmlFor=ids.SWEEP_GMIN,
                           className="field-label"),
                dcc.Input(id=ids.SWEEP_GMIN, type="number", value=0.1, step="any", className="num"),
            ], className="field"),
            field("to", dcc.Input(id=ids.SWEEP_GMAX, type="number", value=0.9, step="any",
                                  className="num")),
            field("steps", dcc.Input(id=ids.SWEEP_STEPS, type="number", value=9,
                                     step="any", className="num")),
            field("runs", dcc.Input(id=ids.SWEEP_RUNS, type="number", value=10,
                                    step="any", className="num"),
                  title="Monte Carlo runs per γ (per value of a per-agent rule's parameter), "
                        "x(0) ~ U[-5, 5]"),
            field("seed", dcc.Input(id=ids.SWEEP_SEED, type="number", value=0, step="any",
                                    className="num")),
        ], className="row fields"),
        html.Div([
            html.Button("Start sweep", id=ids.SWEEP_START, className="btn btn-primary"),
            html.Button("Cancel", id=ids.SWEEP_CANCEL, className="btn btn-danger", disabled=True),
            html.Progress(id=ids.SWEEP_PROGRESS, value="0", max="1", className="progress"),
            html.Span("", id=ids.SWEEP_LABEL, className="play-label"),
            msg_slot(ids.SWEEP_MSG),
        ], className="row tight"),
        dcc.Graph(id=ids.FIG_SWEEP, figure={}, config=graph_config(), className="plot",
                  style={"height": "380px"}),
        dcc.Store(id=ids.SWEEP_AXIS, data="gamma"),
        # {"id": the Start click}: the sweep the Start request did not answer, for the job
        dcc.Store(id=ids.SWEEP_HANDOFF, data=None),
        # why the paper's markers differ from ours (app/compute/paper_markers.py), beside the plot
        html.Div(id=ids.SWEEP_PAPER_NOTE, className="sweep-paper-note",
                 style={"fontSize": "14px", "margin": "4px 0 10px", "maxWidth": "70em"}),
        dash_table.DataTable(id=ids.SWEEP_TABLE, data=[], columns=[
            {"name": c, "id": c} for c in ("gamma", "tau0", "min_interval", "n_events", "T1")],
            style_cell={"fontFamily": "inherit", "fontSize": 14, "padding": "5px 10px",
                        "textAlign": "right"},
            style_header={"fontWeight": 600, "backgroundColor": "#f5f7fa"}),
    ], className="tab-body")
