"""The dashboard's own size caps and their check: the caps of a hostile source.

What the editor, the upload, the matrix, share links and the browser's graph store
accept, so drawing and diagnostics stay interactive and a request cannot take the
server's memory. The package itself has no such caps (issue 20: ``Graph``, the
readers and the CLI take any graph that fits the machine); the dashboard applies
these, :data:`MAX_UPLOAD_BYTES` and :data:`MAX_NODES` before a graph is built
(``load_graph(..., max_bytes=, max_agents=)``), :func:`check_size` after.
"""

from __future__ import annotations

from consensus.errors import LimitExceededError

__all__ = ["MAX_NODES", "MAX_EDGES", "MAX_UPLOAD_BYTES", "check_size", "load_untrusted"]

MAX_NODES = 200
MAX_EDGES = 2_000
#: Largest graph file the dashboard's upload takes (bytes; a gzip file: its content).
MAX_UPLOAD_BYTES = 5 * 1024 * 1024


def load_untrusted(data, filename=None, format=None):
    """:func:`consensus.readwrite.io.load_graph` under the dashboard's caps: the bytes
    (:data:`MAX_UPLOAD_BYTES`) and the agents (:data:`MAX_NODES`, before the graph is
    built), then :func:`check_size`."""
    from consensus.readwrite.io import load_graph

    try:
        graph = load_graph(data, filename=filename, format=format, max_bytes=MAX_UPLOAD_BYTES,
                           max_agents=MAX_NODES)
    except LimitExceededError as exc:
        raise LimitExceededError(str(exc).replace("the cap of", "the dashboard's cap of")
                                 + " (the etc-consensus CLI takes larger graphs)") from None
    return check_size(graph)


def check_size(graph):
    """``graph`` if it is within the dashboard's caps, else ``LimitExceededError``.

    Parameters
    ----------
    graph : consensus.network.graph.Graph

    Raises
    ------
    LimitExceededError
        Naming ``graph`` and the cap (agents beyond :data:`MAX_NODES`, links beyond
        :data:`MAX_EDGES`).
    """
    if graph.n_agents > MAX_NODES:
        raise LimitExceededError(f"graph: {graph.n_agents} agents is beyond the dashboard's cap of "
                                 f"{MAX_NODES} (the etc-consensus CLI takes larger graphs)")
    if graph.n_edges > MAX_EDGES:
        raise LimitExceededError(f"graph: {graph.n_edges} links is beyond the dashboard's cap of "
                                 f"{MAX_EDGES} (the etc-consensus CLI takes larger graphs)")
    return graph
