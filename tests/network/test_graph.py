"""Graph construction and validation (consensus.network.graph)."""

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

from consensus import Graph, GraphError, LimitExceededError
from consensus.network.graph import MAX_AGENTS, SPARSE_THRESHOLD
from consensus.network.presets import EXAMPLE1_L, example1


def test_adjacency_convention_a_ij_is_link_j_to_i():
    # Section 2: a_ij > 0 means a link from j to i, L = A - D.
    g = Graph.from_adjacency([[0, 2, 0], [0, 0, 1], [3, 0, 0]])
    assert np.array_equal(g.laplacian, [[-2, 2, 0], [0, -1, 1], [3, 0, -3]])
    assert g.edges() == [(0, 2, 3.0), (1, 0, 2.0), (2, 1, 1.0)]


def test_edge_list_source_to_target():
    g = Graph.from_edges([(0, 1, 2.5)], n_agents=2)
    assert g.laplacian[1, 0] == 2.5 and g.laplacian[1, 1] == -2.5
    assert g.laplacian[0].tolist() == [0.0, 0.0]


def test_networkx_roundtrip_keeps_weights_and_direction():
    g = example1()
    h = Graph.from_networkx(g.to_networkx())
    assert np.array_equal(h.dense_laplacian(), EXAMPLE1_L)


def test_undirected_networkx_graph_is_symmetric():
    g = Graph.from_networkx(nx.path_graph(4))
    assert g.is_symmetric and g.n_edges == 6


def test_laplacian_is_immutable():
    g = example1()
    with pytest.raises(ValueError):
        g.laplacian[0, 0] = 1.0


def test_large_graphs_are_sparse():
    n = SPARSE_THRESHOLD + 1
    g = Graph.from_edges([(i, (i + 1) % n, 1.0) for i in range(n)], n_agents=n)
    assert g.is_sparse and sp.issparse(g.laplacian)
    assert g.n_edges == n


@pytest.mark.parametrize("matrix, fragment", [
    ([[0, 1], [1]], "cells must be numbers"),
    ([[0, 1, 2], [1, 0, 3]], "square"),
    (np.zeros((0, 0)), "0 agents"),
    ([[0, np.nan], [1, 0]], "not finite"),
    ([[0, np.inf], [1, 0]], "not finite"),
    ([[0, -1], [1, 0]], "negative"),
    ([[1, 1], [1, 0]], "self-loop"),
    ([["a", 1], [1, 0]], "numbers"),
])
def test_bad_adjacency_is_named(matrix, fragment):
    with pytest.raises(GraphError, match=fragment):
        Graph.from_adjacency(matrix)


def test_laplacian_rows_must_sum_to_zero():
    with pytest.raises(GraphError, match="row 1 sums to"):
        Graph.from_laplacian([[-1, 1], [1, -2]])


@pytest.mark.parametrize("edges, fragment", [
    ([(0, 0, 1.0)], "self-loop"),
    ([(0, 1, 1.0), (0, 1, 2.0)], "duplicate"),
    ([(0, 1, -1.0)], "negative"),
    ([(0, 5, 1.0)], "unknown node"),
    ([(0, 1, "x")], "not a number"),
])
def test_bad_edges_are_named(edges, fragment):
    with pytest.raises(GraphError, match=fragment):
        Graph.from_edges(edges, n_agents=3)


def test_unknown_label_in_edge_list():
    with pytest.raises(GraphError, match="unknown node id 'z'"):
        Graph.from_edges([("a", "z", 1.0)], labels=["a", "b"])


def test_agent_cap():
    """The only agent cap of the package is its index range (issue 20: the 200,000 of
    before belonged to the dashboard; Graph takes 300,000, tests/app/test_caps.py)."""
    with pytest.raises(LimitExceededError, match="beyond the index range"):
        Graph.from_edges([(0, 1, 1.0)], n_agents=MAX_AGENTS + 1)
