"""Serialise the per-user state kept in ``dcc.Store`` (graph, x0) and back.

The graph travels as the package's own JSON (``consensus.readwrite.io.dumps_graph(g,
"json")``, node-link with positions as ``x``/``y``) and is parsed back with
``consensus.readwrite.io.load_graph`` -- never eval'd or unpickled. Nothing here keeps
module-level mutable state.
"""

from __future__ import annotations

import numpy as np

from consensus import Graph
from consensus.network.presets import EXAMPLE1_X0, EXAMPLE2_X0
from consensus.readwrite.io import dumps_graph

from .limits.caps import load_untrusted

__all__ = ["graph_to_store", "graph_from_store", "ensure_positions", "paper_x0",
           "SCALE", "to_screen", "from_screen"]

#: Pixels per graph-coordinate unit on the drawing.
SCALE = 130.0


def ensure_positions(graph: Graph) -> Graph:
    """Give every agent a drawing position (server-side layout, no client work).

    Agents without one are placed by networkx's seeded spring layout, or on a
    circle for graphs without links.
    """
    labels = graph.labels
    if all(lab in graph.positions for lab in labels):
        return graph
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(graph.n_agents))
    g.add_edges_from((s, t) for s, t, _ in graph.edges())
    fixed = [i for i, lab in enumerate(labels) if lab in graph.positions]
    init = {i: graph.positions[labels[i]] for i in fixed}
    if graph.n_agents == 1:
        pos = {0: (0.0, 0.0)}
    else:
        pos = nx.spring_layout(g.to_undirected(), seed=0, pos=init or None,
                               fixed=fixed or None, k=1.2 / np.sqrt(graph.n_agents))
    new = dict(graph.positions)
    for i, lab in enumerate(labels):
        if lab not in new:
            new[lab] = (float(pos[i][0]), float(pos[i][1]))
    return graph.with_(positions=new)


def graph_to_store(graph: Graph) -> dict:
    """JSON-ready store value: ``{"json": node-link text, "name": str}``."""
    return {"json": dumps_graph(ensure_positions(graph), "json"), "name": graph.name}


#: The store's JSON text is a browser's copy, so it is checked like an upload; a graph
#: within the dashboard's caps (200 agents, 2,000 links) takes ~100 kB.
MAX_STORE_CHARS = 1_000_000


def graph_from_store(data: dict) -> Graph:
    """Inverse of :func:`graph_to_store` (raises ``ConsensusError`` on bad data).

    The store lives in the browser, so what comes back is untrusted: it must be
    well formed and within the dashboard's size caps before any work is done on it.
    """
    from consensus import GraphFormatError, LimitExceededError

    if not isinstance(data, dict) or not isinstance(data.get("json"), str):
        raise GraphFormatError("graph store: malformed (no graph JSON)")
    if len(data["json"]) > MAX_STORE_CHARS:
        raise LimitExceededError(f"graph store: {len(data['json'])} characters is beyond the "
                                 f"dashboard's cap of {MAX_STORE_CHARS}")
    g = load_untrusted(data["json"], filename="graph store", format="json")
    return g.with_(name=str(data.get("name") or ""))


def paper_x0(name: str, n_agents: int):
    """The paper's initial value for its example ``name``, if it fits, else None."""
    x0 = {"example1": EXAMPLE1_X0, "example2": EXAMPLE2_X0}.get(name)
    if x0 is None or len(x0) != n_agents:
        return None
    return list(x0)


def to_screen(xy) -> dict:
    """Graph coordinates (y up) to cytoscape pixels (y down)."""
    return {"x": float(xy[0]) * SCALE, "y": -float(xy[1]) * SCALE}


def from_screen(pos: dict) -> tuple[float, float]:
    """Cytoscape pixels back to graph coordinates."""
    return (float(pos["x"]) / SCALE, -float(pos["y"]) / SCALE)
