"""Editing the network: presets, nodes, edges, weights, deletion, layout, matrix, undo/redo."""

from __future__ import annotations

import json
import math

from dash import ClientsideFunction, Input, Output, State, ctx, no_update

from consensus import ConsensusError, ParameterError

from ..editor import editing, history
from .. import ids
from ..components.graph_editor import MATRIX_BASE_STYLE, PRESET_OPTIONS, PRESET_WHY, SEEDED_PRESETS, preset_fields
from ..compute.simulation import check_size, preset_graph, relayout
from ..editor.elements import elements
from ..editor.editing import matrix_rows
from ..messages import error, info, ok
from ..state import from_screen, graph_from_store, graph_to_store
from ..limits.validation import callback

__all__ = ["register", "apply_edit", "drawn_positions", "canvas_position", "matrix_marks",
           "matrix_message", "MAX_NAMED_CELLS", "MAX_MARKED_CELLS", "MAX_CANVAS_PX"]

#: Bad matrix cells named one by one in the message (all of them are counted).
MAX_NAMED_CELLS = 12
#: Bad matrix cells marked in the table (a real user edits one cell at a time; a forged
#: table of 40,000 bad cells gets the first ones marked and the count said).
MAX_MARKED_CELLS = 2000
#: Farthest a click on the drawing may be from the origin (cytoscape pixels).
MAX_CANVAS_PX = 1e6
#: Generated presets take a size and a seed; the paper's examples take neither.
_PAPER_PRESETS = frozenset({"example1", "example2"})


def drawn_positions(elems) -> dict:
    """Positions the user dragged nodes to (from cytoscape's ``elements``)."""
    out = {}
    for el in elems or []:
        data, pos = el.get("data") or {}, el.get("position")
        if not isinstance(data, dict) or not isinstance(pos, dict):
            continue
        if "source" not in data and "x" in pos and "y" in pos:
            try:
                xy = from_screen(pos)
            except (TypeError, ValueError):
                continue
            if all(map(math.isfinite, xy)):
                out[str(data.get("id"))] = xy
    return out


def canvas_position(tap) -> tuple[float, float]:
    """Graph coordinates of a click on the empty drawing (``CANVAS_TAP`` data, from the browser)."""
    try:
        x, y = tap["x"], tap["y"]
    except (KeyError, TypeError):
        raise ParameterError("drawing: a click without a position") from None
    for v in (x, y):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or abs(v) > MAX_CANVAS_PX:
            raise ParameterError(f"drawing: a click position must be finite numbers within "
                                 f"±{MAX_CANVAS_PX:g} px, got {str(v)[:30]!r}")
    return from_screen({"x": x, "y": y})


def _pairs(selected_edges):
    """(source, target) of the selected links (cytoscape's ``selectedEdgeData``)."""
    try:
        return [(str(e["source"]), str(e["target"])) for e in selected_edges or []]
    except (KeyError, TypeError):
        raise ConsensusError("selection: a selected link has no source or target") from None


#: Generated presets without randomness: a graph is one of them if it equals it at its size.
_PLAIN_PRESETS = ("ring", "star")


def shown_preset(graph, preset, n, seed):
    """What the preset box says for ``graph``: ``no_update`` while it is the preset named
    there (at the graph's size, with the seed box's seed), a paper example by its name, a
    ring or star of its size by theirs (a ``?graph=ring:40`` link), else ``"custom"``.
    ``n`` is not used: the size box shows the loaded graph's size (:func:`preset_size`)."""
    from ..compute.scenarios import same_graph

    size = graph.n_agents

    def same(name, *args):
        try:
            return same_graph(graph, preset_graph(name, *args))
        except (ConsensusError, TypeError, ValueError):
            return False

    if preset not in (None, "custom") and same(preset, size, seed):
        return no_update
    for name in sorted(_PAPER_PRESETS):
        if same(name):
            return name
    for name in _PLAIN_PRESETS:
        if same(name, size, 0):
            return name
    return "custom"


def _preset(preset, n, seed):
    if preset in (None, "custom"):
        raise ParameterError("preset: choose a graph to load (the one drawn is a custom graph)")
    if preset not in _PAPER_PRESETS:      # nothing typed is ever replaced by a default
        n = editing.parse_preset_size(n)
        # a ring or star has no seed: its box is disabled, and what it holds is not checked
        seed = editing.parse_preset_seed(seed) if preset in SEEDED_PRESETS else 0
    g = preset_graph(preset, n, seed)
    return g, f"loaded {g.name or preset}: {g.n_agents} agents, {g.n_edges} links"


def apply_edit(trigger, graph, *, preset=None, n=None, seed=None, src=None, tgt=None, weight=None,
               selected_nodes=None, selected_edges=None, tapped=None, draw=False, pending=None,
               rows=None, layout=None, canvas=None):
    """The edit behind ``trigger`` (a component id) on ``graph``.

    Returns ``(new graph or None, message, new pending source)``; raises
    ``ConsensusError`` for an edit the package refuses, or a field outside its range
    (weight, preset size n, seed: the message names the field and the range).
    """
    if trigger == ids.PRESET_LOAD:
        g, text = _preset(preset, n, seed)
        return g, text, None
    if trigger == ids.NEW_GRAPH:
        return (editing.new_graph(), "new graph: one agent; click the empty drawing or + Node "
                                     "to add agents", None)
    if trigger == ids.ADD_NODE:
        g, lab = editing.add_node(graph)
        return g, f"added agent {lab}", pending
    if trigger == ids.CANVAS_TAP:
        if canvas is None:                # the store's empty start: no click yet
            return None, None, pending
        g, lab = editing.add_node(graph, canvas_position(canvas))
        return g, f"added agent {lab} where you clicked", pending
    if trigger == ids.ADD_EDGE:
        w = editing.parse_weight(weight)
        if src is None or tgt is None:
            raise ConsensusError("edge: choose both ends ('from' and 'to') first")
        return editing.add_edge(graph, src, tgt, w), f"link {src} → {tgt} (weight {w:g})", pending
    if trigger == ids.SET_WEIGHT:
        w = editing.parse_weight(weight)
        pairs = _pairs(selected_edges)
        return editing.set_weight(graph, pairs, w), f"weight set to {w:g} on {len(pairs)} link(s)", pending
    if trigger == ids.DELETE:
        try:
            nodes = [str(d["id"]) for d in selected_nodes or []]
        except (KeyError, TypeError):
            raise ConsensusError("selection: a selected agent has no id") from None
        pairs = _pairs(selected_edges)
        return editing.delete(graph, nodes, pairs), f"deleted {len(nodes)} agent(s), {len(pairs)} link(s)", None
    if trigger == ids.CYTO:
        if not draw or not tapped:
            return None, None, pending
        lab = str(tapped.get("id"))
        if not isinstance(pending, str) or pending not in graph.labels:
            return None, f"source {lab}: now click the target agent", lab
        if pending == lab:
            return None, "edge drawing cancelled", None
        w = editing.parse_weight(weight)
        return editing.add_edge(graph, pending, lab, w), f"link {pending} → {lab} (weight {w:g})", None
    if trigger == ids.MATRIX:
        if not isinstance(rows, list):
            raise ConsensusError("matrix: no rows to apply")
        return editing.from_matrix_rows(graph, rows), "matrix applied", pending
    if trigger == ids.LAYOUT:
        return relayout(graph, layout), (f"layout: {layout}" if layout != "keep" else None), pending
    return None, None, pending


def matrix_marks(bad) -> list[dict]:
    """The matrix's ``style_data_conditional``: its own style plus one mark per bad cell."""
    marks = [dict(s) for s in MATRIX_BASE_STYLE]
    marks += [{"if": {"row_index": e.row, "column_id": e.column},
               "backgroundColor": "#fde2e1", "color": "#8a1c1c", "fontWeight": 700,
               "border": "2px solid #d64545"} for e in bad[:MAX_MARKED_CELLS]]
    return marks


def matrix_message(bad) -> str:
    """One message naming the bad cells (up to :data:`MAX_NAMED_CELLS`, all counted)."""
    named = "; ".join(e.text for e in bad[:MAX_NAMED_CELLS])
    more = len(bad) - MAX_NAMED_CELLS
    if more > 0:
        named += f"; and {more} more"
    marked = "marked in red" if len(bad) <= MAX_MARKED_CELLS else \
        f"the first {MAX_MARKED_CELLS} marked in red"
    return (f"matrix: {len(bad)} bad cell{'s' if len(bad) != 1 else ''} ({marked}): {named}. "
            "Nothing was applied: the drawing still shows the last good graph.")


def register(app) -> None:
    @callback(
        app,
        Output(ids.GRAPH_STORE, "data"),
        Output(ids.EDITOR_MSG, "children"),
        Output(ids.PRESET_MSG, "children"),
        Output(ids.MATRIX_MSG, "children"),
        Output(ids.PENDING_SOURCE, "data"),
        Output(ids.MATRIX, "style_data_conditional", allow_duplicate=True),
        Input(ids.PRESET_LOAD, "n_clicks"),
        Input(ids.NEW_GRAPH, "n_clicks"),
        Input(ids.ADD_NODE, "n_clicks"),
        Input(ids.CANVAS_TAP, "data"),
        Input(ids.ADD_EDGE, "n_clicks"),
        Input(ids.SET_WEIGHT, "n_clicks"),
        Input(ids.DELETE, "n_clicks"),
        Input(ids.CYTO, "tapNodeData"),
        Input(ids.MATRIX, "data_timestamp"),
        Input(ids.LAYOUT, "value"),
        State(ids.GRAPH_STORE, "data"),
        State(ids.CYTO, "elements"),
        State(ids.PRESET, "value"), State(ids.PRESET_N, "value"), State(ids.PRESET_SEED, "value"),
        State(ids.EDGE_SRC, "value"), State(ids.EDGE_TGT, "value"), State(ids.EDGE_WEIGHT, "value"),
        State(ids.CYTO, "selectedNodeData"), State(ids.CYTO, "selectedEdgeData"),
        State(ids.DRAW_EDGE, "value"), State(ids.PENDING_SOURCE, "data"),
        State(ids.MATRIX, "data"),
        prevent_initial_call=True,
        message=(ids.EDITOR_MSG, "children"),
    )
    def edit_graph(_p, _new, _n, canvas, _e, _w, _d, tapped, _ts, layout, store, elems, preset, n, seed,
                   src, tgt, weight, sel_nodes, sel_edges, draw, pending, rows):
        trigger = ctx.triggered_id
        target = ids.MATRIX if trigger == ids.MATRIX else (
            ids.PRESET if trigger == ids.PRESET_LOAD else ids.EDITOR_MSG)
        msgs = {ids.EDITOR_MSG: no_update, ids.PRESET: no_update, ids.MATRIX: no_update}
        marks = no_update
        try:
            graph = editing.with_positions(graph_from_store(store), drawn_positions(elems))
            if trigger == ids.MATRIX:
                bad = editing.matrix_cell_errors(graph, rows if isinstance(rows, list) else [])
                if bad:
                    return (no_update, no_update, no_update, error(matrix_message(bad)), no_update,
                            matrix_marks(bad))
                marks = matrix_marks([])
            new, text, pending = apply_edit(
                trigger, graph, preset=preset, n=n, seed=seed, src=src, tgt=tgt, weight=weight,
                selected_nodes=sel_nodes, selected_edges=sel_edges, tapped=tapped,
                draw=bool(draw), pending=pending, rows=rows, layout=layout, canvas=canvas)
            if new is not None:
                check_size(new)   # the dashboard's node/edge cap; the last good graph is kept
        except ConsensusError as exc:
            msgs[target] = error(exc)
            return (no_update, msgs[ids.EDITOR_MSG], msgs[ids.PRESET], msgs[ids.MATRIX], no_update,
                    no_update)
        if text:
            msgs[target] = ok(text) if new is not None else info(text)
        if new is not None and trigger != ids.MATRIX:
            msgs[ids.MATRIX] = ""         # an earlier matrix complaint no longer applies
        data = graph_to_store(new) if new is not None else no_update
        return data, msgs[ids.EDITOR_MSG], msgs[ids.PRESET], msgs[ids.MATRIX], pending, marks

    @callback(
        app,
        Output(ids.PRESET, "value", allow_duplicate=True),
        Output(ids.PRESET_N, "value"),     # the loaded graph's size (it said 6 on any graph)
        Input(ids.GRAPH_STORE, "data"),
        State(ids.PRESET, "value"), State(ids.PRESET_N, "value"), State(ids.PRESET_SEED, "value"),
        prevent_initial_call=True,
    )
    def preset_box(store, preset, n, seed):
        try:
            graph = graph_from_store(store)
            return shown_preset(graph, preset, n, seed), graph.n_agents
        except ConsensusError:
            return no_update, no_update

    # in the browser (no round trip: a size typed right after choosing a ring lands in an
    # enabled box); the table is :func:`preset_fields`' for every preset of the box
    table = {o["value"]: list(preset_fields(o["value"])) for o in PRESET_OPTIONS}
    app.clientside_callback(
        "function (preset) { var t = %s; return t[preset] || t.custom; }" % json.dumps(table),
        Output(ids.PRESET_N, "disabled"),
        Output(ids.PRESET_SEED, "disabled"),
        Output(PRESET_WHY, "children"),
        Output(PRESET_WHY, "title"),
        Input(ids.PRESET, "value"),
    )

    @callback(
        app,
        Output(ids.CYTO, "elements"),
        Output(ids.EDGE_SRC, "options"),
        Output(ids.EDGE_TGT, "options"),
        Output(ids.MATRIX, "data"),
        Output(ids.MATRIX, "columns"),
        Output(ids.MATRIX, "style_data_conditional"),
        Input(ids.GRAPH_STORE, "data"),
        prevent_initial_call=True,
    )
    def show_graph(store):
        graph = graph_from_store(store)
        opts = [{"label": v, "value": v} for v in graph.labels]
        cols = [{"name": "", "id": "agent", "editable": False}] + [
            {"name": v, "id": v, "type": "numeric"} for v in graph.labels]
        return elements(graph), opts, opts, matrix_rows(graph), cols, matrix_marks([])

    @callback(
        app,
        Output(ids.HISTORY_STORE, "data"),
        Input(ids.GRAPH_STORE, "data"),
        State(ids.HISTORY_STORE, "data"),
        prevent_initial_call=True,
    )
    def record_history(store, hist):
        new = history.record(hist, store)
        return no_update if new is None else new

    @callback(
        app,
        Output(ids.GRAPH_STORE, "data", allow_duplicate=True),
        Output(ids.HISTORY_STORE, "data", allow_duplicate=True),
        Output(ids.EDITOR_MSG, "children", allow_duplicate=True),
        Input(ids.UNDO, "n_clicks"),
        Input(ids.REDO, "n_clicks"),
        State(ids.HISTORY_STORE, "data"),
        State(ids.GRAPH_STORE, "data"),
        prevent_initial_call=True,
        message=(ids.EDITOR_MSG, "children"),
    )
    def undo_redo(_u, _r, hist, store):
        back = ctx.triggered_id == ids.UNDO
        try:
            graph, data, new = (history.undo if back else history.redo)(hist, store)
        except ConsensusError as exc:
            return no_update, no_update, error(exc)
        left = len(new["past"] if back else new["future"])
        verb = "undone" if back else "redone"
        return data, new, ok(f"{verb}: {graph.n_agents} agents, {graph.n_edges} links "
                             f"({left} more to {'undo' if back else 'redo'})")

    app.clientside_callback(
        ClientsideFunction(namespace="editor", function_name="historyButtons"),
        Output(ids.UNDO, "disabled"),
        Output(ids.REDO, "disabled"),
        Input(ids.HISTORY_STORE, "data"),
    )
