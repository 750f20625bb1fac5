"""The one interface every triggering rule implements (template method).

A rule is a small frozen object validated on construction (``gamma`` and its
own parameters). :meth:`Rule.prepare` checks that the graph is in the class
the rule's theorem is proven for and precomputes the per-graph constants into
a :class:`RuleState`; :meth:`Rule.next_interval` returns the exact time to the
next triggering instant from the state at the current one.

Every state-dependent rule works per SCC in the paper's PF order (Section
3.2); a strongly connected graph is the case ``K = 1`` (``L~ = L``,
``Q^1 = R``, ``nu = xi^T x(0)``), so each family is implemented once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError, RuleNotApplicableError

__all__ = ["Rule", "RuleState", "GraphClass", "check_gamma"]

#: Relative floor below which an SCC's disagreement is round-off (simulator doc).
DISAGREEMENT_FLOOR = 1e4 * np.finfo(float).eps


class GraphClass:
    """The graph classes the theorems are proven for, weakest last."""

    STRONGLY_CONNECTED = "strongly connected"
    SPANNING_TREE = "with a spanning tree"
    SYMMETRIC = "symmetric and connected"
    ANY = "any"


_NEEDS = {
    GraphClass.STRONGLY_CONNECTED: "a strongly connected graph",
    GraphClass.SPANNING_TREE: "a graph with a spanning tree",
    GraphClass.SYMMETRIC: "a symmetric (undirected), connected graph",
}


def check_gamma(gamma, name: str = "gamma") -> float:
    try:
        g = float(gamma)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a number in (0, 1), got {gamma!r}") from None
    if not (0.0 < g < 1.0):
        raise ParameterError(f"{name}: must lie in the open interval (0, 1), got {g:g}")
    return g


@dataclass(frozen=True)
class RuleState:
    """Per-graph, per-run constants a rule needs at every event.

    Attributes
    ----------
    graph, diagnostics
        The graph and its :class:`~consensus.diagnostics.Diagnostics`.
    nu : float
        The predicted agreement value ``xi^T x(0)`` (NaN without a spanning tree).
    block_of : ndarray of int
        PF index of each agent's SCC.
    xi_local : ndarray
        ``xi^k_i`` at each agent of SCC ``k``.
    L_block : matrix
        Block-diagonal part of ``L``: ``L_ij`` when i and j share an SCC.
    floor : float
        Disagreement below this (absolute) is round-off; such an SCC imposes no trigger.
    n_blocks : int
        Number ``K`` of SCCs.
    active_blocks : ndarray of bool
        SCCs that can disagree at all (not a lone agent with no input).
    params : ndarray
        Per-SCC rule constants (``psi^k`` for the error-norm rule, ...).
    constant : float
        One rule constant: the period (Theorem 9), the band interval
        (Corollary 5) or ``||L||`` (Dimarogonas et al.).
    by_block, block_starts : ndarray of int
        Agents grouped SCC by SCC (PF order) and where each group starts, for
        one-call per-SCC reductions.
    """

    graph: object
    diagnostics: object
    nu: float
    block_of: np.ndarray
    xi_local: np.ndarray
    L_block: object
    floor: float
    n_blocks: int
    active_blocks: np.ndarray
    params: np.ndarray | None = None
    constant: float = float("nan")
    by_block: np.ndarray | None = None
    block_starts: np.ndarray | None = None

    # Per-SCC sums of agent-wise terms (numpy across SCCs, no Python loop).
    def block_sum(self, values: np.ndarray) -> np.ndarray:
        return np.bincount(self.block_of, weights=values, minlength=self.n_blocks)

    def block_max_abs(self, values: np.ndarray) -> np.ndarray:
        """``max_{i in SCC k} |values_i|`` per SCC (agents grouped by SCC, one reduceat)."""
        return np.maximum.reduceat(np.abs(values[self.by_block]), self.block_starts)

    def settled(self, e: np.ndarray) -> np.ndarray:
        """SCCs whose disagreement ``x^k - nu 1`` is below the round-off floor."""
        return (self.block_max_abs(e) <= self.floor) | ~self.active_blocks


@dataclass(frozen=True)
class Rule(ABC):
    """A triggering rule of the paper. Subclasses set the class attributes.

    Parameters
    ----------
    gamma : float
        ``gamma`` in (0, 1) (``sigma`` for the Dimarogonas rule and Corollary 4).
    """

    gamma: float = 0.9

    id: ClassVar[str]
    name: ClassVar[str]
    family: ClassVar[str]
    theorem: ClassVar[str]
    equation: ClassVar[str]
    mode: ClassVar[str]  # "event-triggered", "self-triggered", "periodic", "continuous"
    requires: ClassVar[str] = GraphClass.SPANNING_TREE
    uses_a: ClassVar[bool] = False
    condition_tex: ClassVar[str] = ""
    #: rule id to suggest when the graph is outside ``requires``: {failed class: id}
    suggest: ClassVar[dict] = {}

    def __post_init__(self):
        object.__setattr__(self, "gamma", check_gamma(self.gamma))

    # ---------------------------------------------------------- applicability
    def applicability(self, diagnostics) -> str | None:
        """None when the rule's theorem covers the graph, else the reason it does not."""
        d = diagnostics
        req = self.requires
        if req == GraphClass.ANY:
            return None
        if req == GraphClass.SYMMETRIC:
            if d.graph.n_agents < 2:
                return "the graph has a single agent (no spectrum to build the rule on)"
            if not d.is_symmetric:
                return "the graph is not symmetric"
            if not d.strongly_connected:
                return "the graph is not connected"
            return None
        if not d.has_spanning_tree:
            return d.no_consensus_reason
        if req == GraphClass.STRONGLY_CONNECTED and not d.strongly_connected:
            return f"the graph is reducible with {d.n_scc} SCCs"
        return None

    def check_applicable(self, diagnostics) -> None:
        why = self.applicability(diagnostics)
        if why is None:
            return
        d = diagnostics
        if not d.has_spanning_tree:
            hint = "thm9 or continuous (they run, but consensus is not guaranteed)"
        elif not d.strongly_connected:
            hint = self.suggest.get("reducible", "thm4, thm7, cor2, cor6, thm8 or thm9")
        else:
            hint = self.suggest.get("asymmetric", "thm6 or thm9")
        raise RuleNotApplicableError(
            f"rule {self.id} ({self.theorem}) needs {_NEEDS[self.requires]}, but {why}; "
            f"use {hint} instead"
        )

    # ---------------------------------------------------------- template method
    def prepare(self, graph, x0: np.ndarray) -> RuleState:
        """Check the graph class and precompute the per-run constants."""
        d = graph.diagnostics
        self.check_applicable(d)
        return self._prepare(graph, d, np.asarray(x0, dtype=float))

    def _prepare(self, graph, d, x0) -> RuleState:
        return base_state(graph, d, x0)

    @abstractmethod
    def next_interval(self, x: np.ndarray, u: np.ndarray, state: RuleState) -> float:
        """Exact time from the current triggering instant to the next one.

        ``x`` is the state at the instant and ``u = L x`` the control held
        until the next one; ``inf`` means the rule imposes no further trigger.
        """

    def parameters(self) -> dict:
        """The rule's parameters as plain Python (for results and JSON)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def describe(self) -> dict:
        return {
            "id": self.id, "name": self.name, "family": self.family,
            "theorem": self.theorem, "equation": self.equation, "mode": self.mode,
            "requires": self.requires, "condition_tex": self.condition_tex,
        }


def base_state(graph, d, x0, params=None, constant=float("nan")) -> RuleState:
    """The PF-block bookkeeping every per-SCC rule shares."""
    m = graph.n_agents
    block_of = np.empty(m, dtype=int)
    xi_local = np.empty(m)
    for blk in d.blocks:
        block_of[blk.agents] = blk.index
        xi_local[blk.agents] = blk.xi if blk.size > 1 else 1.0
    lap = graph.laplacian
    if sp.issparse(lap):
        coo = lap.tocoo()
        keep = block_of[coo.row] == block_of[coo.col]
        L_block = sp.csr_matrix((coo.data[keep], (coo.row[keep], coo.col[keep])), shape=lap.shape)
    else:
        L_block = np.where(block_of[:, None] == block_of[None, :], lap, 0.0)
    nu = d.consensus_value(x0)
    scale = max(float(np.max(np.abs(x0))) if len(x0) else 0.0, abs(nu) if np.isfinite(nu) else 0.0)
    floor = DISAGREEMENT_FLOOR * max(scale, np.finfo(float).tiny)
    active = np.array([not b.trivial for b in d.blocks], dtype=bool)
    by_block = np.concatenate([b.agents for b in d.blocks])  # PF order: blocks contiguous
    starts = np.cumsum([0] + [b.size for b in d.blocks[:-1]])
    return RuleState(graph, d, nu, block_of, xi_local, L_block, floor, len(d.blocks),
                     active, params, constant, by_block, starts)


def block_forms(state: RuleState, x: np.ndarray, u: np.ndarray):
    """Per-SCC quadratic forms along ``x(t_k + s) = x + s u``.

    With ``e = x - nu 1`` and ``G^k = Xi^k L^{k,k}`` (so ``v^T Q^k v = v^T G^k v``):
    returns ``uu = ||u^k||^2``, ``uQu``, ``uQe``, ``eQe``, ``eGu = e^T G^k u`` and
    the mask of SCCs settled below the round-off floor (six arrays, one entry per SCC).
    """
    e = x - state.nu
    Le = state.L_block @ e
    Lu = state.L_block @ u
    xi = state.xi_local
    bs = state.block_sum
    uQu = bs(u * xi * Lu)
    eQe = bs(e * xi * Le)
    eGu = bs(e * xi * Lu)
    uGe = bs(u * xi * Le)
    uu = bs(u * u)
    return uu, uQu, 0.5 * (eGu + uGe), eQe, eGu, state.settled(e)
