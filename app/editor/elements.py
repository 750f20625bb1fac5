"""Cytoscape elements and stylesheets from a Graph (pure, no Dash imports).

Edges point along the information flow ``j -> i`` (agent i listens to j),
carry their weight as a label, and nodes are filled with their SCC's colour;
the root SCC gets a thick red ring. During playback the fill is the agent's
state on a diverging colour scale instead.

Nodes, borders, labels and links shrink with the room between agents
(:func:`drawing_scale`): a 40-agent ring's nodes sit 20 px apart on the circle and
38 px nodes overlapped. Every element carries its sizes in its ``data`` (``size``,
``fs``, ...) and the stylesheet maps them, so a size never has to be looked up
elsewhere; labels too small to read (below :data:`MIN_LABEL_PX` on screen) are not
drawn, and a crowded drawing hides the links' weights (class ``dense``). The two links of
a pair (``i -> j`` and ``j -> i``) bow 60 px apart (cytoscape's default 40 put their weights
on each other on Example 1).
"""

from __future__ import annotations

import json

import numpy as np
from plotly.colors import sample_colorscale

from consensus.drawing.figures import ROOT_COLOUR, scc_colour

from ..state import ensure_positions, to_screen

__all__ = ["elements", "stylesheet", "STATE_SCALE", "state_colours", "drawing_scale",
           "NODE_PX", "MIN_LABEL_PX"]

STATE_SCALE = "RdBu_r"
#: A node's diameter on a roomy drawing (model px) and its label's size.
NODE_PX = 38.0
LABEL_FONT = 15.0
#: A node's widest extent, its root ring included (38 px + 2 x 4 px border).
_OUTER_PX = 46.0
#: Of the distance between two neighbouring agents, the part their nodes may fill.
_FILL = 0.92
#: The smallest scale (a 200-agent ring's dots of about 3 px).
_MIN_SCALE = 0.05
#: Below this scale the links' weight labels are hidden (they would lie on the nodes).
_DENSE = 0.6
#: Labels smaller than this on screen are not drawn (cytoscape's min-zoomed-font-size).
MIN_LABEL_PX = 6


def drawing_scale(points) -> float:
    """The factor (at most 1) by which the drawing's nodes, borders and labels shrink.

    ``points``: the agents' positions in model px (:func:`app.state.to_screen`). Two
    neighbouring nodes, root rings included, fill at most :data:`_FILL` of the distance
    between their centres, so they never overlap; :data:`_MIN_SCALE` at the least.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 1.0
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    gap = float(d.min())
    return float(np.clip(_FILL * gap / _OUTER_PX, _MIN_SCALE, 1.0))


def _sizes(f: float) -> dict:
    """The node data of scale ``f``: diameter, label size, label size during playback
    (two lines: label and x(t)), border and root ring widths."""
    size = NODE_PX * f
    return {"size": round(size, 2), "fs": round(min(LABEL_FONT, 0.55 * size), 2),
            "fs2": round(min(12.0, 0.32 * size), 2), "bw": round(2 * f, 2),
            "rbw": round(4 * f, 2)}


def elements(graph) -> list[dict]:
    """Cytoscape elements: one node per agent (preset position), one edge per link."""
    graph = ensure_positions(graph)
    d = graph.diagnostics
    scc_of = {}
    for k, members in enumerate(d.sccs):
        for i in members:
            scc_of[int(i)] = k
    roots = set(d.root_sccs)
    where = [to_screen(graph.positions[lab]) for lab in graph.labels]
    f = drawing_scale([(p["x"], p["y"]) for p in where])
    sizes = _sizes(f)
    link = {"ew": round(max(0.5, 2 * f), 2), "efs": round(12 * f, 2)}
    out = []
    for i, lab in enumerate(graph.labels):
        k = scc_of[i]
        cls = f"scc{k % 8}" + (" root" if k in roots else "")
        out.append({"data": {"id": lab, "label": lab, "scc": k + 1, **sizes},
                    "position": where[i], "classes": cls})
    for s, t, w in graph.edges():
        a, b = graph.labels[s], graph.labels[t]
        e = {"data": {"id": f"{a}\u2192{b}", "source": a, "target": b,
                      "weight": w, "label": f"{w:g}", **link}}
        if f < _DENSE:
            e["classes"] = "dense"
        out.append(e)
    return out


def _sel(label: str) -> str:
    return f"node[id = {json.dumps(label)}]"


def state_colours(values, lo: float, hi: float) -> list[str]:
    """Colours of ``values`` on :data:`STATE_SCALE` over ``[lo, hi]``."""
    span = (hi - lo) or 1.0
    frac = np.clip((np.asarray(values, dtype=float) - lo) / span, 0, 1)
    return sample_colorscale(STATE_SCALE, frac.tolist())


def stylesheet(state=None, labels=(), lo=0.0, hi=1.0) -> list[dict]:
    """The drawing's stylesheet; with ``state`` (one value per agent) nodes show it."""
    base = [
        {"selector": "node", "style": {
            "label": "data(label)", "text-valign": "center", "text-halign": "center",
            "width": "data(size)", "height": "data(size)", "font-size": "data(fs)",
            "font-weight": 600, "min-zoomed-font-size": MIN_LABEL_PX,
            "color": "#1f2933", "border-width": "data(bw)", "border-color": "#52606d",
            "background-color": "#e4e7eb"}},
        {"selector": "edge", "style": {
            "curve-style": "bezier", "target-arrow-shape": "triangle",
            "arrow-scale": 1.3, "width": "data(ew)", "line-color": "#9aa5b1",
            "target-arrow-color": "#9aa5b1", "label": "data(label)", "font-size": "data(efs)",
            "min-zoomed-font-size": MIN_LABEL_PX,
            "text-background-color": "#ffffff", "text-background-opacity": 0.9,
            "text-background-padding": 2, "color": "#3e4c59", "control-point-step-size": 60}},
        {"selector": "edge.dense", "style": {"label": ""}},
        {"selector": ".root", "style": {"border-width": "data(rbw)", "border-color": ROOT_COLOUR}},
        {"selector": ":selected", "style": {"overlay-color": "#0072B2", "overlay-opacity": 0.25,
                                             "line-color": "#0072B2", "target-arrow-color": "#0072B2"}},
        {"selector": ".source-pending", "style": {"border-style": "double", "border-width": 6,
                                                  "border-color": "#0072B2"}},
    ]
    base[2:2] = [{"selector": f".scc{k}", "style": {"background-color": scc_colour(k)}}
                 for k in range(8)]
    if state is not None:
        cols = state_colours(state, lo, hi)
        base += [{"selector": _sel(lab), "style": {"background-color": c,
                                                   "label": f"{lab}\n{v:.2f}",
                                                   "text-wrap": "wrap", "font-size": "data(fs2)"}}
                 for lab, c, v in zip(labels, cols, state)]
    return base
