"""The Simulate tab: trajectories | V(t) | statistics in one row, the intervals below.

The row is sized by CSS (``--plot-h``) so that at 1366×768 the γ control, the graph,
the trajectories with their triggers, V(t) and the statistics show without scrolling
(tests/browser/test_layout.py measures it).
"""

from __future__ import annotations

from dash import dash_table, dcc, html

from .. import ids
from ..compute.stats_view import AGENT_HEAD, tooltips

__all__ = ["plots_panel", "graph_config"]


def graph_config() -> dict:
    """The plotly config of every dashboard plot (camera button: SVG).

    The toolbar shows on hover only, and only its few buttons a lesson uses (save,
    zoom box, reset): the full bar was 200 px wide and covered the title of a plot a
    third of 1366 px wide ("Lyapunov V(t)"; issue 17, trap 4). Scroll and double-click
    still zoom and reset."""
    return {"displaylogo": False, "toImageButtonOptions": {"format": "svg", "scale": 1},
            "modeBarButtonsToRemove": ["lasso2d", "select2d", "zoomIn2d", "zoomOut2d",
                                       "autoScale2d", "pan2d", "toggleSpikelines",
                                       "hoverClosestCartesian", "hoverCompareCartesian"],
            "responsive": True, "displayModeBar": "hover"}


def _graph(id_, figure=None):
    return dcc.Graph(id=id_, figure=figure or {}, config=graph_config(), className="plot",
                     style={"height": "100%", "width": "100%"})


def plots_panel(figs=None, stats=None, chooser=None):
    """The Simulate tab; ``chooser`` (the agents chooser) sits beside the intervals plot."""
    figs = figs or {}
    table = dash_table.DataTable(
        id=ids.STATS, data=stats or [], columns=[{"name": "quantity", "id": "quantity"},
                                                 {"name": "value", "id": "value"}],
        style_cell={"fontFamily": "inherit", "fontSize": "var(--table-font)",
                    "padding": "1px 8px", "textAlign": "left"},
        style_data={"whiteSpace": "normal", "height": "auto"},  # a stop reason wraps in its cell
        # no header row ("quantity", "value" say nothing the rows do not): its height
        # holds the decision horizon's row within 1366x768 (issue 24)
        css=[{"selector": "tr:has(> th)", "rule": "display: none;"}],
        style_cell_conditional=[{"if": {"column_id": "value"}, "textAlign": "right",
                                 "fontVariantNumeric": "tabular-nums"},
                                {"if": {"column_id": "quantity"}, "whiteSpace": "nowrap"}],
        # the per-agent rows' small table: its heading row (app/compute/stats_view.py)
        style_data_conditional=[{"if": {"filter_query": '{quantity} = "%s"' % AGENT_HEAD["quantity"]},
                                 "color": "var(--muted)", "fontStyle": "italic"}],
        # a label shortened for the room: its full name (the CLI's, the CSV's) on hover
        tooltip_conditional=tooltips(), tooltip_delay=300, tooltip_duration=None,
    )
    cells = [
        html.Div(_graph(ids.FIG_TRAJ, figs.get("traj")), className="cell plot-cell"),
        html.Div(_graph(ids.FIG_LYAP, figs.get("lyap")), className="cell plot-cell"),
        html.Div([html.H4("Statistics", className="stats-title"), table,
                  html.Div(id=ids.SIM_MSG, className="msg-slot")],
                 className="cell stats-cell", id="stats-cell"),
        html.Div(_graph(ids.FIG_INT, figs.get("int")), className="cell plot-cell wide-cell"),
    ]
    if chooser is not None:
        cells.append(html.Div(chooser, className="cell side-cell"))
    return html.Div(cells, className="plots-grid")
