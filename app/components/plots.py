"""The four linked panels of the Simulate tab."""

from __future__ import annotations

from dash import dash_table, dcc, html

from .. import ids

__all__ = ["plots_panel"]

def _config() -> dict:
    return {"displaylogo": False, "toImageButtonOptions": {"format": "svg", "scale": 1},
            "modeBarButtonsToRemove": ["lasso2d", "select2d"]}


def _graph(id_, figure=None):
    return dcc.Graph(id=id_, figure=figure or {}, config=_config(), className="plot",
                     style={"height": "330px"})


def plots_panel(figs=None, stats=None):
    figs = figs or {}
    table = dash_table.DataTable(
        id=ids.STATS, data=stats or [], columns=[{"name": "quantity", "id": "quantity"},
                                                 {"name": "value", "id": "value"}],
        style_cell={"fontFamily": "inherit", "fontSize": 15, "padding": "6px 10px",
                    "textAlign": "left"},
        style_data={"whiteSpace": "normal", "height": "auto"},  # a stop reason wraps in its cell
        style_header={"fontWeight": 600, "backgroundColor": "#f5f7fa"},
        style_cell_conditional=[{"if": {"column_id": "value"}, "textAlign": "right",
                                 "fontVariantNumeric": "tabular-nums"}],
    )
    return html.Div([
        html.Div(_graph(ids.FIG_TRAJ, figs.get("traj")), className="cell"),
        html.Div(_graph(ids.FIG_LYAP, figs.get("lyap")), className="cell"),
        html.Div(_graph(ids.FIG_INT, figs.get("int")), className="cell"),
        html.Div([html.H4("Statistics", className="stats-title"), table,
                  html.Div(id=ids.SIM_MSG, className="msg-slot")], className="cell stats-cell"),
    ], className="plots-grid")
