"""Every graph quantity the paper uses, computed lazily and cached per graph.

The central object is :class:`Diagnostics` (``graph.diagnostics``). It finds
the strongly connected components (SCCs) in the paper's Perron--Frobenius
order (eq. PF: ``L`` block upper-triangular, the root SCC last), the left
null vector ``xi`` (Lemma 2), the per-SCC matrices of Section 3.2 (one
:class:`SCCBlock` each), the spectra of ``-R``, ``Q`` and ``U``
(Section 2), the default coupling parameter ``a`` and its range
(Theorems 1 and 4), the periodic bound ``T0`` (Theorem 9) and the Zeno
lower bound ``tau0`` (Theorem 2, eq. tau0).

References
----------
X. Yi, W. Lu, T. Chen, "Event-triggered consensus for multi-agent systems with
asymmetric and reducible topologies".
"""

from __future__ import annotations

import heapq
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .linalg import smallest_eigs, solve_left_null, spectral_norm, sym_eigvals

__all__ = ["Diagnostics", "SCCBlock", "tau0_bound", "scc_labels", "SCC_DENSE_LIMIT"]


#: Up to this many agents, the SCCs come from the reachability matrix (numpy's matrix
#: products: 0.1 ms at 64 agents, which OpenBLAS runs on one thread; at 100 it starts
#: its threads, 20-90 ms of CPU on a loaded machine); above, from scipy's csgraph (linear
#: time), whose import pulls scipy.sparse.linalg and scipy.linalg (60-80 ms, issue 20).
SCC_DENSE_LIMIT = 64


def scc_labels(adjacency) -> np.ndarray:
    """SCC label of each agent (labels ``0..K-1``; which SCC gets which label is not
    part of the contract: :class:`Diagnostics` orders them by their members).

    Graphs of up to :data:`SCC_DENSE_LIMIT` agents take :func:`_scc_labels_dense`,
    larger ones scipy's ``connected_components(..., connection="strong")``.
    """
    if adjacency.shape[0] <= SCC_DENSE_LIMIT:
        return _scc_labels_dense(adjacency)
    return _scc_labels_csgraph(adjacency)


def _scc_labels_csgraph(adjacency) -> np.ndarray:
    """scipy's csgraph: Pearce's algorithm, linear time, no Python loop."""
    from scipy.sparse.csgraph import connected_components

    _, labels = connected_components(sp.csr_matrix(adjacency), directed=True,
                                     connection="strong")
    return labels


def _scc_labels_dense(adjacency) -> np.ndarray:
    """Agents ``i`` and ``j`` share an SCC when each reaches the other: the reachability
    matrix ``R = (I + A)^(n-1) > 0`` by repeated squaring (``ceil(log2 n)`` products at
    most), and each agent is labelled by the lowest agent of its SCC, ``argmax`` of its
    row of ``R & R^T``, renumbered ``0..K-1``."""
    adj = adjacency.toarray() if sp.issparse(adjacency) else np.asarray(adjacency)
    n = adj.shape[0]
    reach = ((adj != 0) | np.eye(n, dtype=bool)).astype(float)
    for _ in range(max(n - 1, 1).bit_length()):
        step = (reach @ reach > 0).astype(float)
        if np.array_equal(step, reach):
            break
        reach = step
    reach = reach > 0
    return np.unique(np.argmax(reach & reach.T, axis=1), return_inverse=True)[1].reshape(n)


def _sub(mat, rows, cols):
    if sp.issparse(mat):
        return mat[rows][:, cols].tocsr()
    return np.asarray(mat)[np.ix_(rows, cols)]


class SCCBlock:
    """One strongly connected component, with the matrices of Section 3.2.

    The spectral quantities are computed on first use (sparse eigen-solvers
    on large SCCs), so rules that need none of them never pay for them.

    Attributes
    ----------
    index : int
        Position ``k`` (0-based) in PF order; the root SCC has the largest.
    agents : ndarray of int
        Its agents (0-based indices into the graph).
    is_root : bool
        True when no link enters it from outside (``D^k = 0``).
    L_kk : matrix
        The diagonal block ``L^{k,k}``.
    """

    def __init__(self, index, agents, is_root, L_kk):
        self.index = index
        self.agents = agents
        self.is_root = is_root
        self.L_kk = L_kk

    @cached_property
    def _xi_solution(self):
        """``xi^k`` with its method and residual (:func:`~consensus.network.linalg.solve_left_null`)."""
        lkk = self.L_kk
        rowsum = np.asarray(lkk.sum(axis=1)).ravel()  # = D^k (<= 0)
        ltil = (lkk - sp.diags(rowsum)).tocsr() if sp.issparse(lkk) else lkk - np.diag(rowsum)
        return solve_left_null(ltil)

    @cached_property
    def xi(self) -> np.ndarray:
        """``xi^k``: normalised left null vector of ``L~^{k,k}`` (``L^{k,k}`` with zero row sums)."""
        return self._xi_solution.xi

    @property
    def xi_method(self) -> str:
        """How ``xi^k`` was found: ``"dense"``, ``"power"``, ``"lu"``, ``"gmres"``, ...

        The sparse method follows the block: see :func:`~consensus.network.linalg.solve_left_null`.
        """
        return self._xi_solution.method

    @property
    def xi_residual(self) -> float:
        """The achieved ``||(L~^{k,k})^T xi^k||_2`` (0 up to round-off)."""
        return self._xi_solution.residual

    @cached_property
    def _G(self):
        """``Xi^k L^{k,k}``."""
        lkk = self.L_kk
        return (sp.diags(self.xi) @ lkk).tocsr() if sp.issparse(lkk) else self.xi[:, None] * lkk

    @cached_property
    def rho2(self) -> float:
        """``rho_2(-Q^k)``: smallest positive eigenvalue of ``-Q^k``, where
        ``Q^k = (Xi^k L^{k,k} + (Xi^k L^{k,k})^T) / 2``. For the root SCC this is ``lambda_2``."""
        g = self._G
        qmat = 0.5 * (g + g.T)
        if self.size == 1:
            return float(-(qmat.toarray() if sp.issparse(qmat) else qmat)[0, 0])
        null = np.ones(self.size) if self.is_root else None  # R^K 1 = 0 (zero row sums)
        # a block whose xi power iteration gave up on mixes slowly: LOBPCG would crawl too
        slow = self.xi_method not in ("dense", "power")
        return float(smallest_eigs(-qmat, 1, null=null, slow_mixing=slow)[0])

    @cached_property
    def rho_hat(self) -> float:
        """``rho(Q^^k) = ||Xi^k L^{k,k}||^2``. For the root SCC this is ``beta_m``."""
        return spectral_norm(self._G) ** 2

    @property
    def size(self) -> int:
        return len(self.agents)

    @property
    def a_default(self) -> float:
        """Default ``a^k = rho_2(-Q^k) / rho(Q^^k)`` (Section 5: a = lambda_2/beta_m)."""
        return self.rho2 / self.rho_hat if self.rho_hat > 0 else float("nan")

    @property
    def a_max(self) -> float:
        """Upper end of the admissible range ``0 < a^k < 2 rho_2(-Q^k)/rho(Q^^k)``."""
        return 2.0 * self.a_default

    @property
    def trivial(self) -> bool:
        """A single agent with no input: it never disagrees with itself."""
        if self.size != 1:
            return False
        lkk = self.L_kk
        return float(lkk[0, 0]) == 0.0

    def __repr__(self) -> str:
        return f"<SCCBlock {self.index}: {self.size} agents{' (root)' if self.is_root else ''}>"


def tau0_bound(gamma, a, *, lambda2, lambda_m, beta_m, norm_L):
    """Zeno lower bound ``tau0`` of Theorem 2, eq. (tau0).

    ``tau0`` is the time the comparison ODE
    ``phi' = (||L|| phi + sqrt(rho(L^T L)/lambda_2)) (||B|| phi + 1)``, started
    at 0, needs to reach ``phi* = sqrt(2 gamma a (1 - a beta_m / (2 lambda_2)))``.
    With ``c = ||L|| / sqrt(lambda_2)``, ``k1 = ||B|| c`` and ``k2 = ||L||``
    the integral is ``ln((k1 phi* + c)/(k2 phi* + c)) / (k1 - k2)``, and
    ``phi* / (c (1 + ||B|| phi*))`` when ``k1 = k2``. The printed eq. (tau0)
    omits the square root in the first factor of the integrand; we use the
    square-root form of the ODE above it (paper-notes item 5).
    ``||B|| = sqrt(lambda_m)`` since ``B^2 = -R`` (eq. RB).

    With every constant 1, ``k1 = k2`` and ``phi* = 1/sqrt(2)``, so
    ``tau0 = phi*/(1 + phi*)``:

    >>> round(tau0_bound(0.5, 1.0, lambda2=1.0, lambda_m=1.0, beta_m=1.0, norm_L=1.0), 6)
    0.414214
    """
    gamma = np.asarray(gamma, dtype=float)
    phi = np.sqrt(2.0 * gamma * a * (1.0 - a * beta_m / (2.0 * lambda2)))
    b = np.sqrt(lambda_m)
    c = norm_L / np.sqrt(lambda2)
    k1, k2 = b * c, norm_L
    denom = k2 * phi + c
    z = (k1 - k2) * phi / denom
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(z) < 1e-12, 1.0 - z / 2.0, np.log1p(z) / z)
    out = phi / denom * ratio
    return float(out) if out.ndim == 0 else out


class Diagnostics:
    """Lazy, cached graph diagnostics (use ``graph.diagnostics``).

    Examples
    --------
    >>> from consensus.network.presets import example1, example2
    >>> d = example1().diagnostics
    >>> d.strongly_connected, d.n_scc
    (True, 1)
    >>> round(d.a_default, 4)   # Section 5: a = lambda_2/beta_m = 0.0666
    0.0666
    >>> d2 = example2().diagnostics
    >>> [s.tolist() for s in d2.sccs]   # PF order, root SCC last
    [[0, 1, 2, 3], [4, 5, 6]]
    """

    def __init__(self, graph):
        self.graph = graph

    # ------------------------------------------------------------ structure
    @cached_property
    def _scc_labels(self) -> np.ndarray:
        """SCC label of each agent (:func:`scc_labels`)."""
        return scc_labels(self.graph.adjacency)

    @cached_property
    def _condensation(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Condensation DAG: the members of each SCC label (ascending agents) and its
        edges ``(c, d)``, one per ordered pair, when SCC ``d`` listens to SCC ``c``."""
        labels = self._scc_labels
        coo = sp.coo_matrix(self.graph.adjacency)
        mask = (coo.data != 0) & (labels[coo.row] != labels[coo.col])
        pairs = np.unique(np.column_stack([labels[coo.col[mask]], labels[coo.row[mask]]]), axis=0)
        order = np.argsort(labels, kind="stable")
        bounds = np.flatnonzero(np.diff(labels[order])) + 1
        members = np.split(order, bounds)    # members[c]: the agents of label c
        return members, pairs.reshape(-1, 2)

    @cached_property
    def sccs(self) -> tuple[np.ndarray, ...]:
        """SCCs in PF order (eq. PF): each listens only to later ones; roots last."""
        members, pairs = self._condensation
        # Followers before the SCCs they listen to: a topological order of the
        # reversed condensation (Kahn's), lowest first agent among the free ones.
        listened = [[] for _ in members]     # reversed edges d -> c
        waiting = np.zeros(len(members), dtype=int)  # in-degree in the reversed DAG
        for c, d in pairs.tolist():
            listened[d].append(c)
            waiting[c] += 1
        heap = [(int(members[c][0]), c) for c in range(len(members)) if waiting[c] == 0]
        heapq.heapify(heap)
        order = []
        while heap:
            _, d = heapq.heappop(heap)
            order.append(d)
            for c in listened[d]:
                waiting[c] -= 1
                if waiting[c] == 0:
                    heapq.heappush(heap, (int(members[c][0]), c))
        return tuple(np.asarray(members[c], dtype=int) for c in order)

    @cached_property
    def permutation(self) -> np.ndarray:
        """Agent order that puts ``L`` in PF form: ``L[p][:, p]`` is block upper-triangular."""
        return np.concatenate(self.sccs)

    @property
    def n_scc(self) -> int:
        """Number ``K`` of strongly connected components."""
        return len(self.sccs)

    @cached_property
    def root_sccs(self) -> tuple[int, ...]:
        """PF indices of the SCCs that no link enters (sources of the condensation)."""
        _, pairs = self._condensation
        entered = set(pairs[:, 1].tolist())
        index = {int(self.sccs[k][0]): k for k in range(self.n_scc)}
        labels = self._scc_labels
        roots = [k for first, k in index.items() if int(labels[first]) not in entered]
        return tuple(sorted(roots))

    @property
    def strongly_connected(self) -> bool:
        """Whether ``L`` is irreducible (Definition 1)."""
        return self.n_scc == 1

    @property
    def has_spanning_tree(self) -> bool:
        """Whether some agent reaches all others (Definition 2): exactly one root SCC."""
        return len(self.root_sccs) == 1

    @property
    def is_symmetric(self) -> bool:
        return self.graph.is_symmetric

    @property
    def graph_class(self) -> str:
        """One phrase: the strongest class the graph is in."""
        if self.is_symmetric and self.strongly_connected:
            return "symmetric and connected"
        if self.strongly_connected:
            return "strongly connected"
        if self.has_spanning_tree:
            return f"reducible with {self.n_scc} SCCs and a spanning tree"
        return f"without a spanning tree ({len(self.root_sccs)} root SCCs compete)"

    @cached_property
    def no_consensus_reason(self) -> str | None:
        """Why consensus is not guaranteed, or None when the graph has a spanning tree."""
        if self.has_spanning_tree:
            return None
        groups = "; ".join(
            "{" + ", ".join(self.graph.labels[i] for i in self.sccs[k]) + "}"
            for k in self.root_sccs
        )
        return (
            f"the graph has no spanning tree: {len(self.root_sccs)} root SCCs "
            f"({groups}) listen to no one outside themselves, so each keeps its "
            "own agreement value and consensus is not guaranteed"
        )

    # ------------------------------------------------------------ SCC blocks
    @cached_property
    def blocks(self) -> tuple[SCCBlock, ...]:
        """One :class:`SCCBlock` per SCC, in PF order (Section 3.2)."""
        lap = self.graph.laplacian
        roots = set(self.root_sccs)
        return tuple(SCCBlock(k, idx, k in roots, _sub(lap, idx, idx))
                     for k, idx in enumerate(self.sccs))

    @property
    def root_block(self) -> SCCBlock:
        """The block of the (last) root SCC."""
        return self.blocks[self.root_sccs[-1]]

    @cached_property
    def xi(self) -> np.ndarray:
        """``xi``: non-negative, ``xi^T L = 0``, ``sum = 1`` (Lemma 2); zero off the root SCC.

        Only defined when the graph has a spanning tree; otherwise the left
        null space has one dimension per root SCC and this raises.
        """
        if not self.has_spanning_tree:
            from ..errors import GraphError

            raise GraphError("xi is not unique: " + self.no_consensus_reason)
        xi = np.zeros(self.graph.n_agents)
        root = self.root_block
        xi[root.agents] = root.xi
        return xi

    @cached_property
    def xi_residual(self) -> float:
        """The achieved ``||L^T xi||_2`` of the whole graph (Lemma 2: 0 in exact arithmetic)."""
        return float(np.linalg.norm(self.graph.laplacian.T @ self.xi))

    @property
    def xi_method(self) -> str:
        """How the root SCC's ``xi`` was found (:attr:`SCCBlock.xi_method`)."""
        return self.root_block.xi_method

    def consensus_value(self, x0) -> float:
        """Predicted agreement ``nu = xi^T x(0)`` (Theorems 1, 4, 9).

        NaN when the graph has no spanning tree.
        """
        x0 = np.asarray(x0, dtype=float)
        if not self.has_spanning_tree:
            return float("nan")
        return float(self.xi @ x0)

    # ------------------------------------------------------------ spectra (Section 2)
    @cached_property
    def _root_R(self):
        blk = self.root_block
        g = (sp.diags(blk.xi) @ blk.L_kk) if sp.issparse(blk.L_kk) else blk.xi[:, None] * blk.L_kk
        return 0.5 * (g + g.T), g

    @cached_property
    def lambdas(self) -> np.ndarray:
        """Eigenvalues ``0 = lambda_1 < lambda_2 <= ... <= lambda_m`` of ``-R`` (root SCC)."""
        return sym_eigvals(-self._root_R[0])

    @property
    def lambda2(self) -> float:
        """``lambda_2`` of ``-R``: the root block's ``rho_2(-Q^K)``."""
        return self.root_block.rho2

    @cached_property
    def lambda_m(self) -> float:
        """Largest eigenvalue of ``-R``."""
        return float(sym_eigvals(-self._root_R[0], "LA", k=1)[-1])

    @cached_property
    def betas(self) -> np.ndarray:
        """Eigenvalues of ``Q = Xi L L^T Xi`` (root SCC)."""
        g = self._root_R[1]
        return sym_eigvals(g @ g.T)

    @property
    def beta_m(self) -> float:
        """``beta_m = rho(Q)``, the largest eigenvalue of ``Q``."""
        return self.root_block.rho_hat

    @cached_property
    def beta2(self) -> float:
        """Second smallest eigenvalue of ``Q = Xi L L^T Xi`` (its null vector is ``1``)."""
        g = self._root_R[1]
        n = g.shape[0]
        if n < 2:
            return float("nan")
        if not sp.issparse(g) or n <= 1500:
            return float(self.betas[1])
        import scipy.sparse.linalg as spla

        gt = g.T.tocsr()
        op = spla.LinearOperator((n, n), matvec=lambda v: g @ (gt @ v), dtype=float)
        diag = np.asarray(g.multiply(g).sum(axis=1)).ravel()
        return float(smallest_eigs(op, 1, null=np.ones(n), diag=diag)[0])

    @cached_property
    def mus(self) -> np.ndarray:
        """Eigenvalues of ``U = Xi - xi xi^T`` (root SCC)."""
        xi = self.root_block.xi
        n = len(xi)
        if n > 3000:
            # U = diag(xi) - xi xi^T applied matrix-free; only mu_m is needed by the paper,
            # so mu_2 is left out (NaN) at this size.
            import scipy.sparse.linalg as spla

            op = spla.LinearOperator((n, n), matvec=lambda v: xi * v - xi * (xi @ v), dtype=float)
            mu_m = float(spla.eigsh(op, k=1, which="LA", return_eigenvectors=False, tol=1e-10)[0])
            return np.array([0.0, np.nan, mu_m])
        return sym_eigvals(np.diag(xi) - np.outer(xi, xi))

    @property
    def mu_m(self) -> float:
        return float(self.mus[-1])

    @cached_property
    def norm_L(self) -> float:
        """``||L|| = sqrt(rho(L^T L))`` of the whole graph."""
        return spectral_norm(self.graph.laplacian)

    # ------------------------------------------------------------ parameters
    @property
    def a_default(self) -> float:
        """``a = lambda_2 / beta_m`` (Section 5), root SCC."""
        return self.root_block.a_default

    @property
    def a_range(self) -> tuple[float, float]:
        """Open interval ``(0, 2 lambda_2 / beta_m)`` of admissible ``a`` (Theorem 1)."""
        return (0.0, self.root_block.a_max)

    @property
    def a_defaults(self) -> tuple[float, ...]:
        """``a^k = rho_2(-Q^k)/rho(Q^^k)`` per SCC in PF order (Section 5: 0.0580, 0.0882)."""
        return tuple(b.a_default for b in self.blocks)

    @cached_property
    def max_in_degree(self) -> float:
        return float(np.max(-self.graph.laplacian.diagonal()))

    def T0(self, gamma: float = 0.9) -> float:
        """Period of Theorem 9: ``T0 = gamma / max_i(-L_ii)``."""
        d = self.max_in_degree
        return float(gamma) / d if d > 0 else float("inf")

    def tau0(self, gamma: float = 0.9, a: float | None = None) -> float:
        """Zeno lower bound of Theorem 2 (eq. tau0) for the error-norm rule.

        Defined for strongly connected graphs; NaN otherwise (the paper omits
        the reducible bound, "since the methods are very similar").
        """
        if not self.strongly_connected or self.graph.n_agents < 2:
            return float("nan")
        a = self.a_default if a is None else float(a)
        return tau0_bound(
            gamma, a, lambda2=self.lambda2, lambda_m=self.lambda_m,
            beta_m=self.beta_m, norm_L=self.norm_L,
        )

    @cached_property
    def alphas(self) -> np.ndarray:
        """Eigenvalues ``0 = alpha_1 < alpha_2 <= ... <= alpha_m`` of ``-L`` (symmetric graphs)."""
        if not self.is_symmetric:
            return np.full(self.graph.n_agents, np.nan)
        lap = self.graph.laplacian
        return sym_eigvals(-(0.5 * (lap + lap.T)))

    def summary(self, gamma: float = 0.9, a: float | None = None) -> dict:
        """Plain-Python summary (JSON-ready), as printed by ``etc-consensus info``.

        A value that is not defined on this graph is ``None`` (never NaN or -0), and
        ``undefined_reason`` says why: "no spanning tree", or "the root SCC is a single
        agent" for ``lambda2``, ``beta_m``, ``a`` and their kin, which are the root SCC's.
        """
        st = self.has_spanning_tree
        out = {
            "n_agents": self.graph.n_agents,
            "n_edges": self.graph.n_edges,
            "strongly_connected": self.strongly_connected,
            "has_spanning_tree": st,
            "symmetric": self.is_symmetric,
            "graph_class": self.graph_class,
            "n_scc": self.n_scc,
            "sccs": [s.tolist() for s in self.sccs],
            "root_sccs": list(self.root_sccs),
            "permutation": self.permutation.tolist(),
            "no_consensus_reason": self.no_consensus_reason,
            "gamma": float(gamma),
            "T0": self.T0(gamma),
            "max_in_degree": self.max_in_degree,
        }
        if st:
            out.update({
                "xi": self.xi.tolist(),
                "xi_k": [b.xi.tolist() for b in self.blocks],
                "xi_method": self.xi_method,
                "xi_residual": self.xi_residual,
                "lambda2": self.lambda2,
                "lambda_m": self.lambda_m,
                "beta2": self.beta2,
                "beta_m": self.beta_m,
                "mu2": float(self.mus[1]) if len(self.mus) > 1 and np.isfinite(self.mus[1]) else None,
                "mu_m": self.mu_m,
                "norm_L": self.norm_L,
                "a_default": self.a_default,
                "a_range": list(self.a_range),
                "a_k": list(self.a_defaults),
                "rho2_k": [b.rho2 for b in self.blocks],
                "rho_hat_k": [b.rho_hat for b in self.blocks],
                "a": self.a_default if a is None else float(a),
                "tau0": self.tau0(gamma, a),
            })
            if self.root_block.size < 2:
                # lambda_2, beta_m and a are the root SCC's; a one-agent root has no spectrum
                # to speak of (it printed "lambda_2 -0" and "admissible a (0, nan)")
                out.update({k: None for k in _ROOT_SPECTRUM})
                out["undefined_reason"] = "the root SCC is a single agent"
            for key in ("a_k", "rho2_k", "rho_hat_k"):
                out[key] = [None if b.trivial or b.size < 2 and b.is_root else _defined(v)
                            for b, v in zip(self.blocks, out[key])]
        else:
            out.update({k: None for k in ("xi", "tau0", *_ROOT_SPECTRUM)})
            out["undefined_reason"] = "no spanning tree"
        out = {k: _defined(v) for k, v in out.items()}
        if out.get("a_range") is not None and out["a_range"][1] is None:
            out["a_range"] = None
        return out

    def _repr_html_(self, gamma: float = 0.9) -> str:
        """A notebook's view of :meth:`summary` (at ``gamma`` = 0.9): what the graph is,
        whether it reaches consensus, and the spectral quantities the rules use.

        >>> from consensus.network.presets import example1
        >>> "strongly connected" in example1().diagnostics._repr_html_()
        True
        """
        from ..display import fmt, html_table

        s = self.summary(gamma)
        name = getattr(self.graph, "name", "") or "graph"
        labels = list(getattr(self.graph, "labels", []) or [])

        def agents(idx):
            return "{" + ", ".join(str(labels[i]) if i < len(labels) else str(i + 1) for i in idx) + "}"

        head = (f"Diagnostics of {name}: {s['n_agents']} agents, {s['n_edges']} links, "
                f"{s['graph_class']}")
        rows = [("graph class", s["graph_class"]), ("agents", s["n_agents"]), ("links", s["n_edges"]),
                ("strongly connected", s["strongly_connected"]),
                ("spanning tree (consensus possible)", s["has_spanning_tree"]),
                ("symmetric", s["symmetric"]),
                ("SCCs", f"{s['n_scc']}: " + " ".join(agents(c) for c in s["sccs"][:20])
                 + (" …" if len(s["sccs"]) > 20 else "")),
                ("max in-degree", s["max_in_degree"])]
        if s.get("no_consensus_reason"):
            rows.append(("why no consensus", s["no_consensus_reason"]))
        rows += [(key, s.get(key)) for key in ("lambda2", "lambda_m", "beta2", "beta_m", "mu_m",
                                                "norm_L", "a_default")]
        a_range = s.get("a_range")
        rows.append(("a_range", f"({fmt(a_range[0])}, {fmt(a_range[1])})" if a_range else "/"))
        rows += [(f"T0 (gamma = {gamma:g})", s.get("T0")), (f"tau0 (gamma = {gamma:g})", s.get("tau0"))]
        if s.get("xi") is not None and len(s["xi"]) <= 20:
            rows.append(("xi (left null vector, sum 1)", ", ".join(fmt(v, 4) for v in s["xi"])))
        return html_table(head, rows, s.get("undefined_reason"))


#: Summary keys that are properties of the root SCC's spectrum (undefined for a one-agent root).
_ROOT_SPECTRUM = ("lambda2", "lambda_m", "beta2", "beta_m", "mu2", "mu_m", "a_default", "a_range",
                  "a")


def _defined(v):
    """``v`` with NaN/inf as None and -0.0 as 0.0 (also inside a list)."""
    if isinstance(v, list):
        return [_defined(x) for x in v]
    if isinstance(v, float):
        return None if not np.isfinite(v) else (v + 0.0)
    return v
