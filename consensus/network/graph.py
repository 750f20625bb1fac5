"""Directed weighted graphs in the paper's convention.

Convention (Yi, Lu & Chen, Section 2): ``a_ij > 0`` means a link from agent
``j`` to agent ``i`` -- agent ``i`` listens to agent ``j``. The Laplacian is
``L = A - D`` with ``D = diag(sum_j a_ij)``, so ``L`` has a non-positive
diagonal and zero row sums, and the closed loop is ``x' = L x(t_k)``.

A :class:`Graph` is immutable and validates itself on construction. It holds
``L`` densely for small graphs and as a ``scipy.sparse`` CSR matrix for large
ones (see :data:`SPARSE_THRESHOLD`); every consumer works with either.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Iterable, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from ..errors import GraphError, LimitExceededError

if TYPE_CHECKING:  # networkx loads only with from_networkx / to_networkx
    import networkx as nx

__all__ = ["Graph", "MAX_AGENTS", "SPARSE_THRESHOLD"]

#: Graphs with more agents than this keep ``L`` as a sparse CSR matrix.
SPARSE_THRESHOLD = 400
#: The largest number of agents the package's index arithmetic holds (``i * m + j`` in
#: int64, 32-bit sparse indices per row). There is no smaller cap: ``Graph``, the readers
#: and the CLI take any graph that fits the machine's memory (the CLI estimates a large
#: allocation first, :mod:`consensus.network.memory`); the dashboard keeps its own caps
#: (``app.limits.caps``), far below.
MAX_AGENTS = 2**31 - 1
#: Relative tolerance for "rows sum to zero" and "matrix is symmetric".
_RTOL = 1e-9


def _as_float_matrix(matrix, what: str):
    """Return ``matrix`` as a float ndarray or CSR matrix, with shape checks."""
    if sp.issparse(matrix):
        mat = sp.csr_matrix(matrix, dtype=float, copy=True)  # the source may be read-only
        data = mat.data
    else:
        try:
            mat = np.asarray(matrix, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GraphError(f"{what}: cells must be numbers ({exc})") from None
        data = mat
    if mat.ndim != 2:
        raise GraphError(f"{what}: expected a 2-D matrix, got {mat.ndim} dimension(s)")
    rows, cols = mat.shape
    if rows != cols:
        raise GraphError(f"{what}: matrix must be square, got {rows} rows x {cols} columns")
    if rows == 0:
        raise GraphError(f"{what}: the graph has 0 agents")
    if rows > MAX_AGENTS:
        raise LimitExceededError(
            f"{what}: {rows} agents is beyond the index range of {MAX_AGENTS}"
        )
    bad = ~np.isfinite(data)
    if np.any(bad):
        if sp.issparse(mat):
            coo = mat.tocoo()
            k = int(np.flatnonzero(~np.isfinite(coo.data))[0])
            i, j = int(coo.row[k]), int(coo.col[k])
        else:
            i, j = (int(v) for v in np.argwhere(bad)[0])
        raise GraphError(f"{what}: entry ({i}, {j}) is not finite ({mat[i, j]})")
    return mat


def _check_weight_range(mat, what):
    """Weights (off-diagonal entries) must be 0 or in the range of :mod:`consensus.limits`."""
    from ..limits import check_weights

    if sp.issparse(mat):
        coo = mat.tocoo()
        keep = coo.row != coo.col
        rows, cols, vals = coo.row[keep], coo.col[keep], coo.data[keep]
    else:
        rows, cols = np.nonzero(mat)
        keep = rows != cols
        rows, cols = rows[keep], cols[keep]
        vals = mat[rows, cols]
    check_weights(vals, what, where=lambda k: f"weight ({int(rows[k])}, {int(cols[k])})")


def _first_offdiag_negative(adj):
    if sp.issparse(adj):
        coo = adj.tocoo()
        mask = (coo.data < 0) & (coo.row != coo.col)
        if mask.any():
            k = int(np.flatnonzero(mask)[0])
            return int(coo.row[k]), int(coo.col[k]), float(coo.data[k])
        return None
    off = adj.copy()
    np.fill_diagonal(off, 0.0)
    idx = np.argwhere(off < 0)
    if len(idx):
        i, j = (int(v) for v in idx[0])
        return i, j, float(adj[i, j])
    return None


def _edges_array(edges):
    """``edges`` as an ``(E, 3)`` float array when they are plain numbers, else None."""
    if isinstance(edges, np.ndarray):
        arr = edges
    else:
        edges = edges if isinstance(edges, (list, tuple)) else list(edges)
        if not edges or any(not isinstance(e, (list, tuple, np.ndarray)) or len(e) not in (2, 3)
                            for e in edges[:1]):
            return None
        try:
            arr = np.array(edges, dtype=float)
        except (TypeError, ValueError):
            return None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        return None
    if arr.shape[1] == 2:
        arr = np.column_stack([arr, np.ones(len(arr))])
    return arr


@dataclass(frozen=True, eq=False)
class Graph:
    """A directed weighted graph, stored as its Laplacian ``L = A - D``.

    Build one with :meth:`from_adjacency`, :meth:`from_laplacian`,
    :meth:`from_edges` or :meth:`from_networkx`; the constructor itself takes
    a Laplacian.

    Parameters
    ----------
    laplacian : array_like or scipy.sparse matrix, shape (m, m)
        Off-diagonal entries ``L_ij = a_ij >= 0`` and zero row sums.
    labels : sequence of str, optional
        One label per agent (default ``"1" .. "m"``, the paper's numbering).
    positions : mapping, optional
        ``label -> (x, y)`` for drawing.
    name : str, optional

    Examples
    --------
    >>> g = Graph.from_adjacency([[0, 2], [1, 0]])
    >>> g.laplacian
    array([[-2.,  2.],
           [ 1., -1.]])
    >>> g.n_agents, g.n_edges
    (2, 2)
    """

    laplacian: np.ndarray | sp.csr_matrix
    labels: tuple[str, ...] = ()
    positions: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self):
        lap = _as_float_matrix(self.laplacian, "laplacian")
        m = lap.shape[0]
        bad = _first_offdiag_negative(lap)
        if bad is not None:
            i, j, v = bad
            raise GraphError(
                f"laplacian: off-diagonal entry ({i}, {j}) = {v:g} is negative; "
                "weights must be >= 0 (L = A - D)"
            )
        _check_weight_range(lap, "laplacian")
        rowsum = np.asarray(lap.sum(axis=1)).ravel()
        scale = np.asarray(abs(lap).sum(axis=1)).ravel() + 1.0
        off = np.flatnonzero(np.abs(rowsum) > _RTOL * scale)
        if len(off):
            i = int(off[0])
            raise GraphError(
                f"laplacian: row {i} sums to {rowsum[i]:.6g}, not 0; "
                "a Laplacian L = A - D has zero row sums"
            )
        if m > SPARSE_THRESHOLD and not sp.issparse(lap):
            lap = sp.csr_matrix(lap)
        elif m <= SPARSE_THRESHOLD and sp.issparse(lap):
            lap = lap.toarray()
        if sp.issparse(lap):
            lap.sum_duplicates()
            lap.eliminate_zeros()
            lap.data.setflags(write=False)
        else:
            lap = lap + 0.0  # own copy, normalise -0.0
            lap.setflags(write=False)
        labels = tuple(str(v) for v in self.labels) if self.labels else tuple(
            str(i + 1) for i in range(m)
        )
        if len(labels) != m:
            raise GraphError(f"labels: {len(labels)} labels for {m} agents")
        if len(set(labels)) != m:
            dup = next(v for v in labels if labels.count(v) > 1)
            raise GraphError(f"labels: duplicate agent label {dup!r}")
        object.__setattr__(self, "laplacian", lap)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "positions", dict(self.positions or {}))

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_laplacian(cls, laplacian, **kwargs) -> "Graph":
        """Build from a Laplacian ``L = A - D`` (negative diagonal, zero row sums)."""
        return cls(laplacian, **kwargs)

    @classmethod
    def from_adjacency(cls, adjacency, **kwargs) -> "Graph":
        """Build from a weighted adjacency matrix; ``a_ij`` weights the link j -> i.

        Raises
        ------
        GraphError
            For a non-square or non-finite matrix, a negative weight or a
            self-loop (non-zero diagonal).
        """
        adj = _as_float_matrix(adjacency, "adjacency")
        diag = adj.diagonal()
        loops = np.flatnonzero(diag != 0)
        if len(loops):
            i = int(loops[0])
            raise GraphError(
                f"adjacency: self-loop at agent {i} (a_{i}{i} = {diag[i]:g}); "
                "the diagonal must be 0"
            )
        bad = _first_offdiag_negative(adj)
        if bad is not None:
            i, j, v = bad
            raise GraphError(f"adjacency: weight ({i}, {j}) = {v:g} is negative")
        _check_weight_range(adj, "adjacency")
        deg = np.asarray(adj.sum(axis=1)).ravel()
        lap = adj - (sp.diags(deg, format="csr") if sp.issparse(adj) else np.diag(deg))
        return cls(lap, **kwargs)

    @classmethod
    def from_edges(
        cls,
        edges: Iterable[Sequence],
        n_agents: int | None = None,
        labels: Sequence[str] | None = None,
        **kwargs,
    ) -> "Graph":
        """Build from ``(source, target, weight)`` triples: source -> target.

        Agent ``target`` listens to ``source``, so ``a[target, source] = weight``.
        Sources and targets are integer indices (0-based) when ``labels`` is
        not given, otherwise labels.

        >>> Graph.from_edges([(0, 1, 2.0), (1, 0, 1.0)]).laplacian
        array([[-1.,  1.],
               [ 2., -2.]])
        """
        if n_agents is not None and n_agents > MAX_AGENTS:
            raise LimitExceededError(f"edges: {n_agents} agents is beyond the index range of {MAX_AGENTS}")
        if labels is None:
            fast = _edges_array(edges)
            if fast is not None:
                return cls._from_edge_array(fast, n_agents, **kwargs)
        edges = list(edges)
        index = None
        if labels is not None:
            labels = [str(v) for v in labels]
            index = {lab: i for i, lab in enumerate(labels)}
            n_agents = len(labels)
        rows, cols, vals, seen = [], [], [], set()
        for k, edge in enumerate(edges):
            if len(edge) not in (2, 3):
                raise GraphError(f"edge {k}: expected (source, target[, weight]), got {edge!r}")
            src, dst = edge[0], edge[1]
            w = edge[2] if len(edge) == 3 else 1.0
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise GraphError(f"edge {k}: weight {w!r} is not a number") from None
            if index is not None:
                if str(src) not in index or str(dst) not in index:
                    unknown = src if str(src) not in index else dst
                    raise GraphError(f"edge {k}: unknown node id {unknown!r}")
                i, j = index[str(dst)], index[str(src)]
            else:
                try:
                    i, j = int(dst), int(src)
                except (TypeError, ValueError):
                    raise GraphError(f"edge {k}: node ids must be integers, got {edge!r}") from None
                if i != float(dst) or j != float(src) or i < 0 or j < 0:
                    raise GraphError(f"edge {k}: node ids must be non-negative integers, got {edge!r}")
                if n_agents is not None and (i >= n_agents or j >= n_agents):
                    raise GraphError(f"edge {k}: unknown node id {max(i, j)} (only {n_agents} agents)")
            if not np.isfinite(w):
                raise GraphError(f"edge {k}: weight {w} is not finite")
            if w < 0:
                raise GraphError(f"edge {k}: weight {w:g} is negative")
            if i == j:
                raise GraphError(f"edge {k}: self-loop at node {edge[0]!r}")
            if (i, j) in seen:
                raise GraphError(f"edge {k}: duplicate edge {edge[0]!r} -> {edge[1]!r}")
            seen.add((i, j))
            if w == 0:
                continue
            rows.append(i)
            cols.append(j)
            vals.append(w)
        if n_agents is None:
            n_agents = (max(max(rows), max(cols)) + 1) if rows else 0
        if n_agents <= 0:
            raise GraphError("edges: the graph has 0 agents")
        if n_agents > MAX_AGENTS:
            raise LimitExceededError(f"edges: {n_agents} agents is beyond the index range of {MAX_AGENTS}")
        adj = sp.csr_matrix((vals, (rows, cols)), shape=(n_agents, n_agents))
        if n_agents <= SPARSE_THRESHOLD:
            adj = adj.toarray()
        return cls.from_adjacency(adj, labels=labels or (), **kwargs)

    @classmethod
    def _from_edge_array(cls, arr, n_agents, **kwargs) -> "Graph":
        """Vectorised :meth:`from_edges` for an ``(E, 3)`` float array of 0-based edges."""
        src, dst, w = arr[:, 0], arr[:, 1], arr[:, 2]
        ids = arr[:, :2]
        bad = np.flatnonzero((ids < 0).any(axis=1) | (ids != np.floor(ids)).any(axis=1))
        if len(bad):
            k = int(bad[0])
            raise GraphError(f"edge {k}: node ids must be non-negative integers, got {tuple(arr[k, :2])}")
        src, dst = src.astype(np.int64), dst.astype(np.int64)
        if n_agents is None:
            n_agents = int(max(src.max(), dst.max())) + 1 if len(arr) else 0
        return cls._from_index_arrays(src, dst, w, n_agents, **kwargs)

    @classmethod
    def _from_index_arrays(cls, src, dst, w, n_agents, **kwargs) -> "Graph":
        """The graph of links ``src[k] -> dst[k]`` of weight ``w[k]`` (int64 0-based agent
        indices, float weights): one pass of checks, then one CSR build (which sums
        duplicates: a duplicate shows as fewer entries, and only then is it looked for)."""
        if n_agents <= 0:
            raise GraphError("edges: the graph has 0 agents")
        if n_agents > MAX_AGENTS:
            raise LimitExceededError(f"edges: {n_agents} agents is beyond the index range of {MAX_AGENTS}")
        checks = (
            (~np.isfinite(w), "weight {w} is not finite"),
            (w < 0, "weight {w:g} is negative"),
            (src == dst, "self-loop at node {s}"),
            ((src >= n_agents) | (dst >= n_agents), "unknown node id {big} (only {n} agents)"),
        )
        for mask, msg in checks:
            hit = np.flatnonzero(mask)
            if len(hit):
                k = int(hit[0])
                raise GraphError(f"edge {k}: " + msg.format(w=w[k], s=int(src[k]), n=n_agents,
                                                          big=int(max(src[k], dst[k]))))
        adj = sp.csr_matrix((w, (dst, src)), shape=(n_agents, n_agents))
        if adj.nnz != len(w):
            key = dst * n_agents + src
            order = np.argsort(key, kind="stable")
            dup = np.flatnonzero(np.diff(key[order]) == 0)
            k = int(order[dup[0] + 1])
            raise GraphError(f"edge {k}: duplicate edge {int(src[k])} -> {int(dst[k])}")
        adj.eliminate_zeros()          # a link of weight 0 is no link
        if n_agents <= SPARSE_THRESHOLD:
            adj = adj.toarray()
        return cls.from_adjacency(adj, **kwargs)

    @classmethod
    def from_networkx(cls, graph: nx.DiGraph, weight: str = "weight", **kwargs) -> "Graph":
        """Build from a networkx graph whose edge ``u -> v`` means v listens to u.

        Undirected graphs are read as symmetric digraphs. Node positions are
        taken from a ``pos`` node attribute, or from ``x`` and ``y``, if present.
        """
        import networkx as nx

        if not isinstance(graph, (nx.Graph,)):
            raise GraphError(f"expected a networkx graph, got {type(graph).__name__}")
        if graph.is_multigraph():
            raise GraphError("networkx graph: multigraphs (duplicate edges) are not supported")
        nodes = list(graph.nodes)
        if not nodes:
            raise GraphError("networkx graph: the graph has 0 agents")
        labels = [str(v) for v in nodes]
        if len(set(labels)) != len(labels):
            raise GraphError("networkx graph: node ids collide when written as text")
        g = graph if graph.is_directed() else graph.to_directed()
        edges = [(str(u), str(v), d.get(weight, 1.0)) for u, v, d in g.edges(data=True)]
        positions = {}
        for v, d in graph.nodes(data=True):
            pos = d.get("pos")
            if pos is None and "x" in d and "y" in d:
                pos = (d["x"], d["y"])
            if pos is not None:
                try:
                    positions[str(v)] = (float(pos[0]), float(pos[1]))
                except (TypeError, ValueError, IndexError):
                    pass
        kwargs.setdefault("positions", positions)
        kwargs.setdefault("name", str(graph.graph.get("name", "")))
        return cls.from_edges(edges, labels=labels, **kwargs)

    # ------------------------------------------------------------------ views
    @cached_property
    def diagnostics(self):
        """Lazy, cached :class:`~consensus.network.diagnostics.Diagnostics` of this graph."""
        from .diagnostics import Diagnostics

        return Diagnostics(self)

    @property
    def n_agents(self) -> int:
        """Number of agents ``m``."""
        return self.laplacian.shape[0]

    @property
    def is_sparse(self) -> bool:
        """Whether ``L`` is held as a sparse matrix."""
        return sp.issparse(self.laplacian)

    @property
    def adjacency(self):
        """The weighted adjacency matrix ``A = L - diag(L)`` (``a_ij``: link j -> i)."""
        lap = self.laplacian
        if sp.issparse(lap):
            return (lap - sp.diags(lap.diagonal())).tocsr()
        return lap - np.diag(np.diag(lap))

    def dense_laplacian(self) -> np.ndarray:
        """``L`` as a dense array (a copy for sparse graphs)."""
        return self.laplacian.toarray() if self.is_sparse else np.asarray(self.laplacian)

    @property
    def n_edges(self) -> int:
        """Number of directed links (non-zero off-diagonal entries)."""
        adj = self.adjacency
        return int(adj.count_nonzero() if sp.issparse(adj) else np.count_nonzero(adj))

    def edges(self) -> list[tuple[int, int, float]]:
        """The links as ``(source, target, weight)`` triples, 0-based."""
        coo = sp.coo_matrix(self.adjacency)
        out = [(int(j), int(i), float(w)) for i, j, w in zip(coo.row, coo.col, coo.data) if w != 0]
        return sorted(out)

    def to_networkx(self) -> nx.DiGraph:
        """A ``networkx.DiGraph`` with an edge ``j -> i`` (weight ``a_ij``) per link."""
        import networkx as nx

        g = nx.DiGraph(name=self.name)
        for k, lab in enumerate(self.labels):
            attrs = {"pos": self.positions[lab]} if lab in self.positions else {}
            g.add_node(k, label=lab, **attrs)
        g.add_weighted_edges_from(self.edges())
        return g

    @property
    def is_symmetric(self) -> bool:
        """Whether ``a_ij = a_ji`` for all pairs (an undirected graph)."""
        lap = self.laplacian
        diff = abs(lap - lap.T)
        dmax = diff.max() if sp.issparse(diff) else np.max(diff)
        return bool(dmax <= _RTOL * (abs(lap).max() + 1.0))

    def with_(self, **changes) -> "Graph":
        """A copy with some fields replaced (the graph itself is immutable)."""
        fields = dict(laplacian=self.laplacian, labels=self.labels,
                      positions=self.positions, name=self.name)
        fields.update(changes)
        return Graph(**fields)

    def __repr__(self) -> str:
        kind = "sparse" if self.is_sparse else "dense"
        nm = f" {self.name!r}" if self.name else ""
        return f"<Graph{nm}: {self.n_agents} agents, {self.n_edges} links, {kind}>"

