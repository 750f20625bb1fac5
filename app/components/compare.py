"""The Compare tab: several rules on the same graph and x(0) (Tables 4-5).

At a projector's 1366×768 the figure is above the fold (issue 12): the rule
checklist, the mode, the oracle option, the Run button and the message sit in a
side column beside the figure (two compact columns of rules, each label cut to
the column with the full name on hover: :func:`app.components.rule_options.checklist_options`
gives every label a wrapping element with ``title=``), the table below.
``tests/browser/test_compare_layout_browser.py`` measures it, in the normal and
the presentation layout.
"""

from __future__ import annotations

from types import MappingProxyType

from dash import dash_table, dcc, html

from .. import ids
from .common import msg_slot
from .plots import graph_config

__all__ = ["compare_panel", "DEFAULT_COMPARE"]

DEFAULT_COMPARE = ("thm5", "cor3", "thm6", "thm9", "continuous")


#: What the Compare table's count columns are called on screen (issue 17, trap 2): both
#: count t = 0 (its instant; the m broadcasts of x(0)), unlike Simulate's "after t = 0".
COLUMN_NAMES = MappingProxyType({"events": "instants to T1 (t = 0 included)",
                                 "broadcasts": "broadcasts to T1 (t = 0 included)"})


def _controls(options, value):
    """The side column: rules, mode, oracle, Run, and the message slot beside them."""
    return html.Div([
        html.Div("Rules to compare", className="compare-side-title",
                 title="greyed: not applicable to this graph (the reason on hover); per-agent "
                       "rules run with the per-agent parameter row's values"),
        dcc.Checklist(id=ids.COMPARE_RULES, options=options, value=value, inline=False,
                      className="rule-checks compare-checks"),
        dcc.RadioItems(id=ids.COMPARE_MODE, options=[
            {"label": " small multiples", "value": "grid"},
            {"label": " overlay ‖x − ν1‖ + broadcasts", "value": "overlay"}], value="grid",
            inline=False, className="radio compare-mode"),
        html.Span(dcc.Checklist(id=ids.COMPARE_ORACLE, options=[{
            "label": " + first rule at 50 digits (oracle)", "value": "oracle"}], value=[],
            inline=False, className="radio compare-oracle"),
            title="the first event-based rule again in mpmath, 50 digits, every graph quantity "
                  "at that precision (its line should lie on the float64 one); graphs of up to "
                  "50 agents"),
        html.Button("Run comparison", id=ids.COMPARE_RUN, className="btn btn-primary compare-run"),
        msg_slot(ids.COMPARE_MSG),
    ], className="compare-side")


def compare_panel(options, value):
    return html.Div([
        html.Div([
            _controls(options, value),
            html.Div(dcc.Graph(id=ids.FIG_COMPARE, figure={}, config=graph_config(),
                               className="plot"), className="compare-figure"),
        ], className="compare-layout"),
        html.H4("Rules compared (layout of the paper's Tables 4–5; one run from the current x(0))",
                className="stats-title"),
        dash_table.DataTable(id=ids.COMPARE_TABLE, data=[], columns=[
            {"name": COLUMN_NAMES.get(c, c), "id": c}
            for c in ("rule", "theorem", "min interval", "events", "broadcasts", "T1", "decided", "status")],
            # long cells (a per-agent rule's source, a status naming an agent) wrap: the table
            # is never wider than the panel
            style_table={"width": "100%", "maxWidth": "100%"},
            style_cell={"fontFamily": "inherit", "fontSize": 15, "padding": "6px 10px",
                        "whiteSpace": "normal", "height": "auto"},
            style_header={"fontWeight": 600, "backgroundColor": "#f5f7fa"}),
    ], className="tab-body")
