"""The paper's two networks, its initial values, and graph generators.

``example1`` and ``example2`` are the Laplacians of Section 5. The generators
build the families a lecturer or a student reaches for first; each takes a
size and, where random, a seed, and returns a :class:`~consensus.network.graph.Graph`.
"""

from __future__ import annotations

import numpy as np

from ..errors import GraphError, ParameterError
from .graph import Graph

__all__ = [
    "example1", "example2", "EXAMPLE1_X0", "EXAMPLE2_X0", "paper_example", "paper_initial_state",
    "PRESETS", "GENERATORS", "SEEDED", "preset",
    "directed_ring", "star", "random_spanning_tree_digraph",
    "random_strongly_connected", "random_symmetric", "path_graph", "complete_graph",
]

#: Section 5, Example 1: a strongly connected asymmetric network of 4 agents.
EXAMPLE1_L = np.array([
    [-2, 2, 0, 0],
    [0, -4, 4, 0],
    [0, 3, -7, 4],
    [4, 0, 5, -9],
], dtype=float)

#: Section 5, Example 2: 7 agents, two SCCs {1..4} and {5,6,7} (the root).
EXAMPLE2_L = np.array([
    [-9, 2, 0, 0, 7, 0, 0],
    [0, -8, 4, 0, 0, 0, 4],
    [0, 3, -10, 4, 0, 0, 3],
    [4, 0, 5, -14, 0, 5, 0],
    [0, 0, 0, 0, -6, 6, 0],
    [0, 0, 0, 0, 0, -7, 7],
    [0, 0, 0, 0, 5, 4, -9],
], dtype=float)

#: Section 5: the initial value of Example 1's Figure 2.
EXAMPLE1_X0 = (3.1470, 4.0580, -3.7300, 4.1340)
#: Section 5: the initial value of Example 2's Figure 3.
EXAMPLE2_X0 = (1.3240, -4.0250, -2.2150, 0.4690, 4.5750, 4.6490, -3.4240)

_RING4 = {"1": (0.0, 1.0), "2": (1.0, 0.0), "3": (0.0, -1.0), "4": (-1.0, 0.0)}


def example1() -> Graph:
    """Example 1 of Section 5 (Tables 1-4, Figure 2).

    >>> example1().diagnostics.T0(0.9)   # Section 5: T0 = 0.1
    0.1
    """
    return Graph(EXAMPLE1_L, positions=_RING4, name="example1")


def example2() -> Graph:
    """Example 2 of Section 5 (Table 5, Figure 3): reducible, K = 2.

    >>> round(example2().diagnostics.T0(0.9), 4)   # Section 5: T0 = 0.0643
    0.0643
    """
    # Drawn as a canvas is shaped (taller than wide): the root SCC {5, 6, 7} above the
    # square {1, 2, 3, 4}, every link clear of the nodes it does not join, 1.4 x 2.2 units
    # so that fitted its labels are 0.84 of Example 1's in normal mode (issue 17: the strip
    # of 5.1 x 2 units it was filled a third of the canvas, labels 5 px, and presenting its
    # 18 px weights sat on nodes; tests/browser/test_drawing_fit_browser.py).
    pos = {"1": (-0.9, 0.85), "4": (1.0, 0.85), "2": (-0.7, -0.8), "3": (0.8, -0.8),
           "5": (-1.1, 2.6), "6": (1.1, 2.6), "7": (-0.1, 1.55)}
    pos = {k: (0.65 * x, 0.65 * y) for k, (x, y) in pos.items()}
    return Graph(EXAMPLE2_L, positions=pos, name="example2")


def paper_example(graph) -> str | None:
    """``"example1"`` / ``"example2"`` when ``graph`` *is* that example of Section 5 (its
    Laplacian, agent for agent), else None.

    An edited Example 1 keeps its name but is no longer the paper's network, so the
    paper's x(0) is not its x(0); a graph read from a file that has the paper's
    Laplacian is the paper's network, whatever its name.

    >>> paper_example(example2()), paper_example(directed_ring(4))
    ('example2', None)
    """
    for name, laplacian in (("example1", EXAMPLE1_L), ("example2", EXAMPLE2_L)):
        if graph.n_agents == laplacian.shape[0]:
            lap = graph.laplacian
            lap = lap.toarray() if hasattr(lap, "toarray") else np.asarray(lap)
            if np.array_equal(lap, laplacian):
                return name
    return None


def paper_initial_state(graph) -> np.ndarray | None:
    """The paper's x(0) of Section 5 (:data:`EXAMPLE1_X0`, :data:`EXAMPLE2_X0`) when
    ``graph`` is one of its examples (:func:`paper_example`), else None.

    The default x(0) of a scenario without ``x0`` or ``seed``, in the CLI as in the
    dashboard (:meth:`consensus.readwrite.scenario.Scenario.initial_state`).

    >>> paper_initial_state(example1())
    array([ 3.147,  4.058, -3.73 ,  4.134])
    """
    name = paper_example(graph)
    if name is None:
        return None
    return np.array(EXAMPLE1_X0 if name == "example1" else EXAMPLE2_X0, dtype=float)


def _check_size(n, name, minimum=2):
    """``n`` as an int, refused when it is not a size or when building the generator
    ``name:n`` needs more memory than is available (:mod:`consensus.network.memory`)."""
    from .graph import MAX_AGENTS
    from .memory import generator_bytes, require
    from ..errors import LimitExceededError

    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < minimum:
        raise ParameterError(f"n: size must be an integer >= {minimum}, got {n!r}")
    if n > MAX_AGENTS:
        raise LimitExceededError(f"n: {n} agents is beyond the index range of {MAX_AGENTS}")
    require(generator_bytes(name, int(n)), f"{name}:{int(n)}")
    return int(n)


def _circle(n):
    ang = np.linspace(0.5 * np.pi, 2.5 * np.pi, n, endpoint=False)
    return {str(i + 1): (float(np.cos(a)), float(np.sin(a))) for i, a in enumerate(ang)}


def directed_ring(n: int = 6, weight: float = 1.0) -> Graph:
    """Agent i listens to agent i-1 (cyclically): strongly connected, asymmetric."""
    n = _check_size(n, "ring")
    edges = [((i - 1) % n, i, weight) for i in range(n)]
    pos = _circle(n) if n <= 400 else {}
    return Graph.from_edges(edges, n_agents=n, positions=pos, name=f"ring{n}")


def star(n: int = 6, weight: float = 1.0, directed: bool = True) -> Graph:
    """Hub agent 1 is heard by all others; with ``directed=False`` they answer back.

    The directed star is reducible (K = n SCCs) with the hub as its root.
    """
    n = _check_size(n, "star")
    edges = [(0, i, weight) for i in range(1, n)]
    if not directed:
        edges += [(i, 0, weight) for i in range(1, n)]
    pos = {"1": (0.0, 0.0)}
    pos.update({str(k + 2): v for k, v in enumerate(_circle(n - 1).values())})
    return Graph.from_edges(edges, n_agents=n, positions=pos if n <= 400 else {},
                            name=f"star{n}")


def _rng(seed):
    return np.random.default_rng(seed)


def random_spanning_tree_digraph(n: int = 8, extra_edges: int | None = None, seed: int = 0,
                                 weight_range=(0.5, 2.0)) -> Graph:
    """Random digraph with a spanning tree rooted at agent 1, usually reducible.

    A random tree (each agent ``i > 0`` listens to one earlier agent) plus
    ``extra_edges`` random forward links (from lower to higher index), so
    the graph is acyclic apart from nothing: every SCC but the root may be
    a single agent. Set ``extra_edges`` large to get larger SCCs is not
    possible here; use :func:`random_strongly_connected` for cycles.
    """
    n = _check_size(n, "tree")
    rng = _rng(seed)
    extra = n if extra_edges is None else int(extra_edges)
    lo, hi = weight_range
    edges = {}
    for i in range(1, n):
        edges[(int(rng.integers(0, i)), i)] = float(rng.uniform(lo, hi))
    for _ in range(extra):
        i, j = sorted(rng.choice(n, size=2, replace=False).tolist())
        # mostly forward links; occasionally a backward one creates cycles (SCCs)
        if rng.random() < 0.3:
            i, j = j, i
        if (i, j) not in edges:
            edges[(i, j)] = float(rng.uniform(lo, hi))
    triples = [(s, t, w) for (s, t), w in edges.items()]
    return Graph.from_edges(triples, n_agents=n, positions=_circle(n) if n <= 400 else {},
                            name=f"tree{n}-s{seed}")


def random_strongly_connected(n: int = 8, mean_in_degree: float = 2.0, seed: int = 0,
                              weight_range=(0.5, 2.0)) -> Graph:
    """Random strongly connected digraph: a directed ring through a random
    permutation plus random extra links up to ``mean_in_degree``."""
    n = _check_size(n, "scc")
    rng = _rng(seed)
    lo, hi = weight_range
    perm = rng.permutation(n)
    src = [int(perm[k - 1]) for k in range(n)]
    dst = [int(perm[k]) for k in range(n)]
    n_extra = max(0, int(round((mean_in_degree - 1.0) * n)))
    if n_extra:
        es = rng.integers(0, n, size=2 * n_extra)
        et = rng.integers(0, n, size=2 * n_extra)
        src += es.tolist()
        dst += et.tolist()
    pairs = {}
    for s, t in zip(src, dst):
        if s != t and (s, t) not in pairs and len(pairs) < n + n_extra:
            pairs[(s, t)] = True
    w = rng.uniform(lo, hi, size=len(pairs))
    triples = [(s, t, float(x)) for (s, t), x in zip(pairs, w)]
    return Graph.from_edges(triples, n_agents=n, positions=_circle(n) if n <= 400 else {},
                            name=f"scc{n}-s{seed}")


def random_symmetric(n: int = 8, p: float = 0.4, seed: int = 0, weight_range=(0.5, 2.0)) -> Graph:
    """Random connected undirected weighted graph (a random tree plus G(n, p) links)."""
    n = _check_size(n, "sym")
    if not 0 <= p <= 1:
        raise ParameterError(f"p: edge probability must be in [0, 1], got {p}")
    rng = _rng(seed)
    lo, hi = weight_range
    adj = np.zeros((n, n))
    for i in range(1, n):
        j = int(rng.integers(0, i))
        adj[i, j] = adj[j, i] = rng.uniform(lo, hi)
    mask = np.triu(rng.random((n, n)) < p, 1) & (adj == 0)
    w = rng.uniform(lo, hi, size=(n, n))
    adj[mask] = w[mask]
    adj = np.triu(adj, 1)
    adj = adj + adj.T
    return Graph.from_adjacency(adj, positions=_circle(n) if n <= 400 else {},
                                name=f"sym{n}-s{seed}")


def path_graph(n: int = 5, weight: float = 1.0) -> Graph:
    """Undirected path 1 - 2 - ... - n (symmetric)."""
    n = _check_size(n, "path")
    edges = [(i, i + 1, weight) for i in range(n - 1)] + [(i + 1, i, weight) for i in range(n - 1)]
    pos = {str(i + 1): (float(i), 0.0) for i in range(n)} if n <= 400 else {}
    return Graph.from_edges(edges, n_agents=n, positions=pos, name=f"path{n}")


def complete_graph(n: int = 5, weight: float = 1.0) -> Graph:
    """Complete undirected graph on n agents (symmetric)."""
    n = _check_size(n, "complete")
    adj = np.full((n, n), float(weight))
    np.fill_diagonal(adj, 0.0)
    return Graph.from_adjacency(adj, positions=_circle(n) if n <= 400 else {}, name=f"K{n}")


#: Name -> zero-argument factory of the built-in graphs.
PRESETS = {"example1": example1, "example2": example2}

#: Short name -> generator, as written in a graph spec ``NAME:N[:SEED]`` (CLI, scenarios,
#: the dashboard); ``SEEDED`` take a seed.
GENERATORS = {"ring": directed_ring, "star": star, "tree": random_spanning_tree_digraph,
              "scc": random_strongly_connected, "sym": random_symmetric, "path": path_graph,
              "complete": complete_graph}
SEEDED = frozenset({"tree", "scc", "sym"})


def preset(name: str) -> Graph:
    """A built-in graph by name (``example1``, ``example2``)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise GraphError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}") from None
