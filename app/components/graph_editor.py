"""The graph card: presets, cytoscape drawing, editing tools, files, matrix (playback: .playback)."""

from __future__ import annotations

from types import MappingProxyType

import dash_cytoscape as cyto
from dash import dash_table, dcc, html

from consensus.readwrite.io import FORMATS

from .. import ids
from ..editor.elements import elements, stylesheet
from ..editor.editing import matrix_rows
from .common import card, field, msg_slot
from .playback import playback_row

__all__ = ["graph_card", "PRESET_OPTIONS", "LAYOUT_OPTIONS", "MATRIX_BASE_STYLE", "FORMAT_LABELS",
           "PRESET_WHY", "SEEDED_PRESETS", "preset_fields"]

#: The note beside the preset's size n and seed when the chosen preset does not use them.
PRESET_WHY = "preset-why"
#: Presets that take a size n, and those that also take a seed.
_SIZED = frozenset({"ring", "star", "tree", "scc", "sym"})
SEEDED_PRESETS = _SEEDED = frozenset({"tree", "scc", "sym"})

PRESET_OPTIONS = (
    {"label": "Example 1 (paper, 4 agents, strongly connected)", "value": "example1"},
    {"label": "Example 2 (paper, 7 agents, reducible K = 2)", "value": "example2"},
    {"label": "Directed ring", "value": "ring"},
    {"label": "Directed star (hub = root)", "value": "star"},
    {"label": "Random digraph with spanning tree", "value": "tree"},
    {"label": "Random strongly connected", "value": "scc"},
    {"label": "Random symmetric (undirected)", "value": "sym"},
    # what the box says once the graph is edited or uploaded (issue 17, trap 6: it kept
    # saying "Example 1"); not one to load
    {"label": "Custom graph (edited or uploaded)", "value": "custom", "disabled": True},
)

LAYOUT_OPTIONS = (
    {"label": "keep positions", "value": "keep"},
    {"label": "circle", "value": "circular"},
    {"label": "spring", "value": "spring"},
    {"label": "Kamada-Kawai", "value": "kamada_kawai"},
    {"label": "shell (by SCC)", "value": "shell"},
    {"label": "spectral", "value": "spectral"},
)


#: The matrix's own styling; marks of bad cells are appended to it (app/callbacks/graph_editor.py).
MATRIX_BASE_STYLE = ({"if": {"column_id": "agent"}, "fontWeight": 600, "backgroundColor": "#f5f7fa"},)

#: What each graph file format is, for the Download menu.
FORMAT_LABELS = MappingProxyType({"csv": "CSV adjacency matrix", "edgelist": "CSV edge list",
                                  "graphml": "GraphML", "gml": "GML", "json": "JSON node-link"})


def _matrix(graph):
    cols = [{"name": "", "id": "agent", "editable": False}] + [
        {"name": lab, "id": lab, "type": "numeric"} for lab in graph.labels]
    return dash_table.DataTable(
        id=ids.MATRIX, data=matrix_rows(graph), columns=cols, editable=True,
        style_table={"overflowX": "auto"},
        style_cell={"fontFamily": "inherit", "fontSize": 13, "textAlign": "center",
                    "minWidth": "38px", "padding": "3px"},
        style_header={"fontWeight": 600, "backgroundColor": "#f5f7fa"},
        style_data_conditional=[dict(s) for s in MATRIX_BASE_STYLE],
    )


def preset_fields(preset) -> tuple[bool, bool, str, str]:
    """``(size n disabled, seed disabled, note, its hover text)`` for the preset ``preset``
    chosen in the box: the paper's examples and a custom graph have their own size (the
    size box shows it, disabled), a ring or a star no randomness (issue 17, trap 6: the box
    said 6 whatever graph was loaded and did nothing for them)."""
    names = {"example1": "the paper's Example 1 has its own 4 agents",
             "example2": "the paper's Example 2 has its own 7 agents",
             "ring": "a directed ring has no randomness", "star": "a star has no randomness"}
    sized, seeded = preset in _SIZED, preset in _SEEDED
    if sized and seeded:
        return False, False, "", ""
    if sized:
        return (False, True, "seed: not used",
                f"{names[preset]}: the seed applies to the random presets")
    why = names.get(preset, "a custom graph is what is drawn (edit it, or choose a generated "
                            "preset to load one of size n)")
    return (True, True, "n, seed: not used",
            f"{why}: size n (it shows the drawn graph's) and seed apply to the generated presets")


def _labelled(text, control_id, control, title=None):
    """A visible label tied to its control (``for=``: the control's accessible name)."""
    return html.Div([html.Label(text, htmlFor=control_id, className="field-label", title=title),
                     control], className="labelled")


def _tools(labels):
    """The editing rows: actions, drawing mode and layout, links and weights."""
    actions = html.Div([
        html.Button("New graph", id=ids.NEW_GRAPH, className="btn",
                    title="Start again from a single agent"),
        html.Button("+ Node", id=ids.ADD_NODE, className="btn",
                    title="Add an agent at a free spot (or click the empty drawing)"),
        html.Button("↶ Undo", id=ids.UNDO, className="btn", disabled=True,
                    title="Undo the last graph change (Ctrl+Z)", **{"aria-keyshortcuts": "Control+Z"}),
        html.Button("↷ Redo", id=ids.REDO, className="btn", disabled=True,
                    title="Redo (Ctrl+Shift+Z or Ctrl+Y)",
                    **{"aria-keyshortcuts": "Control+Shift+Z Control+Y"}),
        html.Button("Delete selected", id=ids.DELETE, className="btn btn-danger",
                    title="Delete the selected agents and links (Delete or Backspace)",
                    **{"aria-keyshortcuts": "Delete Backspace"}),
    ], className="row tight")
    mode = html.Div([
        dcc.Checklist(id=ids.DRAW_EDGE, options=[{"label": " draw links (click source, then target)",
                                                   "value": "on"}], value=[], className="inline-check"),
        dcc.Dropdown(id=ids.LAYOUT, options=[dict(o) for o in LAYOUT_OPTIONS], value="keep", clearable=False,
                     searchable=False, className="small-dd wide", placeholder="layout"),
    ], className="row tight")
    links = html.Div([
        dcc.Dropdown(id=ids.EDGE_SRC, options=labels, placeholder="from", clearable=False,
                     searchable=False, className="small-dd"),
        html.Span("→", className="arrow"),
        dcc.Dropdown(id=ids.EDGE_TGT, options=[dict(o) for o in labels], placeholder="to", clearable=False,
                     searchable=False, className="small-dd"),
        _labelled("weight", ids.EDGE_WEIGHT,
                  dcc.Input(id=ids.EDGE_WEIGHT, type="number", value=1, step="any", className="num"),
                  title="weight of the link: a number > 0"),
        html.Button("Add link", id=ids.ADD_EDGE, className="btn"),
        html.Button("Set weight of selected", id=ids.SET_WEIGHT, className="btn"),
    ], className="row tight")
    hint = html.Div("Click the empty drawing to add an agent · Delete/Backspace removes the selection "
                    "· Ctrl+Z / Ctrl+Shift+Z undo and redo", className="editor-hint")
    return html.Div([hint, actions, mode, links, msg_slot(ids.EDITOR_MSG)], className="tools")


def graph_card(graph):
    """The left-hand card: everything about the network.

    The editing tools (rows, files, matrix) sit in one ``.editor-tools`` container
    (id :data:`app.ids.EDITOR_TOOLS`) that presentation mode collapses; presets,
    drawing, legend and playback stay outside it.
    """
    from ..editor.history import initial
    from ..state import graph_to_store

    labels = [{"label": v, "value": v} for v in graph.labels]
    n_off, seed_off, note, why = preset_fields("example1")
    presets = html.Div([
        dcc.Dropdown(id=ids.PRESET, options=[dict(o) for o in PRESET_OPTIONS], value="example1", clearable=False,
                     searchable=False, className="grow"),
        _labelled("size n", ids.PRESET_N,
                  dcc.Input(id=ids.PRESET_N, type="number", value=graph.n_agents, step="any",
                            className="num", disabled=n_off),
                  title="agents of a generated preset: a whole number from 2 to 60"),
        _labelled("seed", ids.PRESET_SEED,
                  dcc.Input(id=ids.PRESET_SEED, type="number", value=0, step="any", className="num",
                            disabled=seed_off),
                  title="seed of a random preset: a whole number >= 0"),
        html.Button("Load", id=ids.PRESET_LOAD, className="btn btn-primary"),
        html.Span(note, id=PRESET_WHY, className="field-why preset-why", title=why),
    ], className="row tight presets")
    drawing = cyto.Cytoscape(
        id=ids.CYTO, elements=elements(graph), stylesheet=stylesheet(),
        layout={"name": "preset", "fit": True, "padding": 30},
        # the view is not refitted on every edit (a node added by a click stays under the
        # pointer); assets/editor.js refits only when something would be out of view
        autoRefreshLayout=False,
        style={"width": "100%", "height": "340px"}, boxSelectionEnabled=True,
        minZoom=0.3, maxZoom=3, className="cyto",
    )
    tools = _tools(labels)
    files = html.Div([
        dcc.Upload(id=ids.UPLOAD, children=html.Div(["⇪ Drop or ", html.A("choose a graph file")]),
                   className="upload", multiple=False,
                   accept=".csv,.txt,.graphml,.xml,.gml,.json"),
        dcc.Dropdown(id=ids.DOWNLOAD_FMT, options=[{"label": FORMAT_LABELS.get(f, f), "value": f}
                                                   for f in FORMATS],
                     value="csv", clearable=False, searchable=False, className="small-dd wide"),
        html.Button("⇩ Download", id=ids.DOWNLOAD_BTN, className="btn"),
        dcc.Download(id=ids.DOWNLOAD),
    ], className="row tight")
    matrix = html.Details([
        html.Summary("Adjacency matrix  a_ij  (row i listens to column j)"),
        _matrix(graph), msg_slot(ids.MATRIX_MSG),
    ], open=True, className="matrix")
    legend = html.Div([
        html.Span("fill = SCC", className="legend-item"),
        html.Span([html.Span(className="ring"), " root SCC"], className="legend-item"),
        html.Span("edge j → i: agent i listens to j", className="legend-item"),
    ], className="legend")
    editor_tools = html.Div([tools, field("Files", files, ids.UPLOAD_MSG), matrix],
                            className="editor-tools", id=ids.EDITOR_TOOLS)
    stores = [dcc.Store(id=ids.HISTORY_STORE, data=initial(graph_to_store(graph))),
              dcc.Store(id=ids.CANVAS_TAP, data=None)]
    return card("Network", *stores, presets, msg_slot(ids.PRESET_MSG), drawing, legend, playback_row(),
                editor_tools, className="graph-card")
