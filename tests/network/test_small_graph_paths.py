"""Issue 20: small graphs take numpy's own paths (no scipy.linalg at start-up); the
library paths they stand in for are the oracles, on random graphs, reducible ones included.

- SCCs: up to ``SCC_DENSE_LIMIT`` agents, the reachability matrix
  (:func:`~consensus.network.diagnostics._scc_labels_dense`) instead of scipy's csgraph.
- Dense eigenvalues: ``numpy.linalg.eigvalsh`` instead of ``scipy.linalg.eigvalsh``
  (both ``sytrd`` + ``sterf`` for eigenvalues alone, but two OpenBLAS builds: equal to
  round-off, not bit for bit; the top eigenvalue of a Gram matrix was scipy's subset
  solver, now the last of the full spectrum).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from consensus import Graph
from consensus.network import diagnostics as diag_mod
from consensus.network.diagnostics import (SCC_DENSE_LIMIT, _scc_labels_csgraph,
                                           _scc_labels_dense, scc_labels)
from consensus.network.linalg import smallest_eigs, spectral_norm, sym_eigvals
from consensus.network.presets import random_spanning_tree_digraph, random_strongly_connected


def _partition(labels):
    labels = np.asarray(labels)
    return sorted(tuple(np.flatnonzero(labels == c).tolist()) for c in np.unique(labels))


def _random_adjacency(rng, n):
    """A weighted digraph of density from very sparse (many SCCs, reducible, isolated
    agents) to dense (one SCC)."""
    p = rng.choice([0.0, 0.02, 0.05, 0.1, 0.2, 0.5, 0.9])
    adj = (rng.random((n, n)) < p) * rng.uniform(0.5, 2.0, (n, n))
    np.fill_diagonal(adj, 0.0)
    return adj


def test_reachability_sccs_are_csgraphs_on_random_digraphs():
    rng = np.random.default_rng(20)
    reducible = 0
    for _ in range(1500):
        n = int(rng.integers(1, SCC_DENSE_LIMIT + 1))
        adj = _random_adjacency(rng, n)
        got, want = _scc_labels_dense(adj), _scc_labels_csgraph(adj)
        assert _partition(got) == _partition(want)
        assert sorted(set(got.tolist())) == list(range(len(set(want.tolist()))))  # 0..K-1
        assert _partition(_scc_labels_dense(sp.csr_matrix(adj))) == _partition(want)
        reducible += len(set(want.tolist())) > 1
    assert reducible > 500


def test_the_dispatch_takes_csgraph_above_the_limit():
    ring = np.roll(np.eye(SCC_DENSE_LIMIT + 1), 1, axis=1)
    assert _partition(scc_labels(ring)) == [tuple(range(SCC_DENSE_LIMIT + 1))]
    two = np.zeros((SCC_DENSE_LIMIT + 1,) * 2)
    two[0, 1] = 1.0
    assert len(_partition(scc_labels(two))) == SCC_DENSE_LIMIT + 1


@pytest.mark.parametrize("seed", range(40))
def test_pf_order_and_roots_do_not_depend_on_the_scc_method(seed, monkeypatch):
    """The labels' numbering differs between the two methods; the SCCs' PF order, the
    roots and xi (what the rules see) do not."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    if seed % 3 == 0:
        graph = random_spanning_tree_digraph(n, seed=seed)
    elif seed % 3 == 1:
        graph = random_strongly_connected(n, seed=seed)
    else:
        graph = Graph.from_adjacency(_random_adjacency(rng, n))
    out = []
    for limit in (10 ** 6, 0):
        monkeypatch.setattr(diag_mod, "SCC_DENSE_LIMIT", limit)
        d = Graph.from_laplacian(graph.laplacian).diagnostics
        out.append(([s.tolist() for s in d.sccs], d.root_sccs,
                    d.xi.tolist() if d.has_spanning_tree else None))
    assert out[0] == out[1]


def test_numpys_dense_eigenvalues_are_scipys_to_round_off():
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(2, 80))
        graph = (random_strongly_connected(n, seed=int(rng.integers(1 << 30))) if rng.random() < 0.5
                 else Graph.from_adjacency(_random_adjacency(rng, n)))
        lap = graph.dense_laplacian()
        sym = -0.5 * (lap + lap.T)
        scale = max(np.abs(sla.eigvalsh(sym)).max(), 1.0)
        assert np.allclose(sym_eigvals(sym), sla.eigvalsh(sym), rtol=0, atol=1e-12 * scale)
        assert np.allclose(smallest_eigs(sym, 2, null=np.ones(n)), sla.eigvalsh(sym)[1:3],
                           rtol=0, atol=1e-12 * scale)
        gram = lap @ lap.T
        top = sla.eigvalsh(gram, subset_by_index=[n - 1, n - 1])[0]
        assert spectral_norm(lap) == pytest.approx(np.sqrt(top), rel=1e-12)
        assert spectral_norm(sp.csr_matrix(lap)) == spectral_norm(lap)


def test_a_small_command_loads_no_scipy_linalg():
    """The reason for the paths above: the paper's examples need no scipy.linalg."""
    import subprocess
    import sys

    from pathlib import Path

    code = ("import sys\nfrom consensus import example1, example2\n"
            "for g in (example1(), example2()):\n"
            "    g.diagnostics.summary()\n"
            "print(sorted(m for m in ('scipy.linalg', 'scipy.sparse.linalg', "
            "'scipy.sparse.csgraph') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[2])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stderr
