"""Pure graph edits behind the editor's buttons: each takes a Graph and returns a new one.

All of them rebuild through :meth:`consensus.Graph.from_edges`, so every
invariant (no self-loops, non-negative finite weights, unique labels) is the
package's, and a bad edit raises its ``ConsensusError`` with a message.
"""

from __future__ import annotations

import math

from consensus import Graph, GraphError, ParameterError

__all__ = ["rebuild", "add_node", "add_edge", "set_weight", "delete", "with_positions",
           "from_matrix_rows", "matrix_rows", "parse_weight"]


def parse_weight(value) -> float:
    """A positive finite weight from a form field."""
    try:
        w = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"weight: must be a positive number, got {value!r}") from None
    if not math.isfinite(w) or w <= 0:
        raise ParameterError(f"weight: must be a positive finite number, got {value!r}")
    return w


def rebuild(graph: Graph, edges, labels=None, positions=None) -> Graph:
    """Graph with ``edges`` = [(source label, target label, weight)] on ``labels``."""
    labels = list(graph.labels if labels is None else labels)
    if not labels:
        raise GraphError("graph: cannot delete every agent")
    pos = dict(graph.positions if positions is None else positions)
    pos = {k: v for k, v in pos.items() if k in labels}
    return Graph.from_edges(list(edges), labels=labels, positions=pos, name=graph.name)


def _label_edges(graph: Graph):
    lab = graph.labels
    return [(lab[s], lab[t], w) for s, t, w in graph.edges()]


def add_node(graph: Graph, position=None) -> tuple[Graph, str]:
    """Add an isolated agent with the next free integer label; returns (graph, label)."""
    used = set(graph.labels)
    k = graph.n_agents + 1
    while str(k) in used:
        k += 1
    label = str(k)
    pos = dict(graph.positions)
    if position is None:
        xs = [p[0] for p in pos.values()] or [0.0]
        ys = [p[1] for p in pos.values()] or [0.0]
        position = (max(xs) + 0.8, sum(ys) / len(ys))
    pos[label] = (float(position[0]), float(position[1]))
    return rebuild(graph, _label_edges(graph), list(graph.labels) + [label], pos), label


def add_edge(graph: Graph, source: str, target: str, weight=1.0) -> Graph:
    """Add (or re-weight) the link ``source -> target`` (target listens to source)."""
    w = parse_weight(weight)
    source, target = str(source), str(target)
    for name, v in (("source", source), ("target", target)):
        if v not in graph.labels:
            raise GraphError(f"{name}: no agent {v!r}")
    if source == target:
        raise GraphError(f"edge: self-loop at agent {source!r} is not allowed")
    edges = [e for e in _label_edges(graph) if (e[0], e[1]) != (source, target)]
    edges.append((source, target, w))
    return rebuild(graph, edges)


def set_weight(graph: Graph, pairs, weight) -> Graph:
    """Set the weight of the existing links ``pairs`` = [(source, target)]."""
    w = parse_weight(weight)
    pairs = {(str(s), str(t)) for s, t in pairs}
    if not pairs:
        raise GraphError("weight: select an edge first (click it)")
    edges = [(s, t, w if (s, t) in pairs else x) for s, t, x in _label_edges(graph)]
    return rebuild(graph, edges)


def delete(graph: Graph, nodes=(), pairs=()) -> Graph:
    """Remove the agents ``nodes`` (with their links) and the links ``pairs``."""
    nodes = {str(v) for v in nodes}
    pairs = {(str(s), str(t)) for s, t in pairs}
    if not nodes and not pairs:
        raise GraphError("delete: select nodes or edges first (click, or shift-click for several)")
    labels = [v for v in graph.labels if v not in nodes]
    edges = [(s, t, w) for s, t, w in _label_edges(graph)
             if s not in nodes and t not in nodes and (s, t) not in pairs]
    return rebuild(graph, edges, labels)


def with_positions(graph: Graph, positions: dict) -> Graph:
    """Same graph, with the drawing positions of the given agents updated."""
    if not positions:
        return graph
    pos = dict(graph.positions)
    pos.update({k: v for k, v in positions.items() if k in graph.labels})
    return graph.with_(positions=pos)


def matrix_rows(graph: Graph) -> list[dict]:
    """Adjacency matrix as DataTable rows: row i, column j holds a_ij (link j -> i)."""
    adj = graph.adjacency
    adj = adj.toarray() if hasattr(adj, "toarray") else adj
    rows = []
    for i, lab in enumerate(graph.labels):
        row = {"agent": lab}
        row.update({graph.labels[j]: (float(adj[i, j]) if adj[i, j] else 0) for j in range(graph.n_agents)})
        rows.append(row)
    return rows


def from_matrix_rows(graph: Graph, rows) -> Graph:
    """Rebuild ``graph`` from edited DataTable rows (see :func:`matrix_rows`)."""
    labels = list(graph.labels)
    if len(rows) != len(labels):
        raise GraphError(f"matrix: {len(rows)} rows for {len(labels)} agents")
    edges = []
    for i, row in enumerate(rows):
        for j, src in enumerate(labels):
            cell = row.get(src, 0)
            if cell in (None, ""):
                cell = 0
            try:
                w = float(cell)
            except (TypeError, ValueError):
                raise GraphError(f"matrix: a[{labels[i]}, {src}] = {cell!r} is not a number") from None
            if i == j:
                if w != 0:
                    raise GraphError(f"matrix: diagonal a[{src}, {src}] must be 0 (no self-loops)")
                continue
            if not math.isfinite(w) or w < 0:
                raise GraphError(f"matrix: a[{labels[i]}, {src}] = {cell!r} must be a finite number >= 0")
            if w:
                edges.append((src, labels[i], w))
    return rebuild(graph, edges)
