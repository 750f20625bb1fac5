"""Per-agent (distributed) triggering rules, simulated by :mod:`consensus.distributed.engine`.

Every agent ``i`` decides from its own state and its neighbours' *broadcast*
values ``xh`` when to broadcast. The control is ``u = L xh`` (``L = A - D``),
so ``u_i = sum_j a_ij (xh_j - xh_i)`` is constant between two broadcasts that
concern ``i`` (its own, or one of an agent it listens to), ``x_i`` is
piecewise linear and ``e_i = xh_i - x_i`` is linear in time. Each rule below
is a condition on ``e_i`` (and ``z_i = -u_i``), so its crossings are roots of a
polynomial or exponential-polynomial in the time since ``i``'s last change.

Each class validates its parameters, checks the graph class its source
proves the rule for, and computes admissible defaults from the graph
(:meth:`DistributedRule.resolve`). ``period=h`` turns any of them into its
periodic (sampled) variant: the condition is checked only at ``t = n h``.

>>> from consensus.network.presets import random_symmetric as sym
>>> g = sym(6, seed=1)
>>> r = DFJDistributed().resolve(g)
>>> r["sigma"], bool(0 < r["a"] < 1 / r["degree"].max())
(0.5, True)
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError, RuleNotApplicableError, UnknownRuleError
from .ids import DIST_IDS, is_distributed

__all__ = ["SparseNetwork", "DistributedRule", "DFJDistributed", "Seyboth", "DFJDynamic", "SeybothDynamic",
           "DIST_RULES", "make_distributed_rule", "is_distributed", "adjacency_csr"]

#: Above this many agents, spectra (lambda_2) are not computed for defaults/checks.
SPECTRUM_LIMIT = 5000

# kernel codes (consensus.distributed._kernels)
_DFJ, _SEY, _DFJ_DYN, _SEY_DYN = 0, 1, 2, 3


class SparseNetwork:
    """A bare network for the asynchronous engine, beyond :class:`~consensus.network.graph.Graph`'s cap.

    Holds only the CSR adjacency ``A`` (``a_ij >= 0``: ``i`` listens to ``j``).
    ``symmetric`` declares an undirected network (then ``xi`` is the mean and no
    check is made; pass ``None`` to test it).

    >>> import scipy.sparse as sp
    >>> net = SparseNetwork(sp.csr_matrix([[0, 1.0], [1.0, 0]]))
    >>> net.n_agents, net.symmetric
    (2, True)
    """

    def __init__(self, adjacency, name: str = "", symmetric: bool | None = None):
        A = sp.csr_matrix(adjacency, dtype=float)
        if A.shape[0] != A.shape[1]:
            raise ParameterError(f"adjacency: must be square, got shape {A.shape}")
        if A.nnz and A.data.min() < 0:
            raise ParameterError("adjacency: weights must be >= 0")
        A.setdiag(0.0)
        A.eliminate_zeros()
        A.sort_indices()
        self.adjacency = A
        self.name = name
        self.symmetric = _is_symmetric(A) if symmetric is None else bool(symmetric)

    @property
    def n_agents(self) -> int:
        return self.adjacency.shape[0]

    @property
    def laplacian(self):
        deg = np.asarray(self.adjacency.sum(axis=1)).ravel()
        return (self.adjacency - sp.diags(deg)).tocsr()

    @property
    def diagnostics(self):
        from ..network.graph import Graph

        return Graph(self.laplacian).diagnostics


def adjacency_csr(graph) -> sp.csr_matrix:
    """``A`` (``a_ij > 0``: ``i`` listens to ``j``) as CSR, diagonal dropped."""
    if isinstance(graph, SparseNetwork):
        return graph.adjacency
    lap = graph.laplacian
    A = sp.csr_matrix(lap, dtype=float, copy=True)
    A.setdiag(0.0)
    A.eliminate_zeros()
    A.sort_indices()
    return A


def _is_symmetric(A) -> bool:
    d = A - A.T
    return d.nnz == 0 or float(abs(d).max()) <= 1e-12 * max(float(abs(A).max()), 1.0)


def _connected(A) -> tuple[bool, bool]:
    """(weakly/undirected connected, has a spanning tree) from the sparse pattern."""
    from scipy.sparse.csgraph import connected_components

    m = A.shape[0]
    if m == 1:
        return True, True
    n_w, _ = connected_components(A, directed=True, connection="weak")
    if n_w != 1:
        return False, False
    # spanning tree of the "who listens" graph: information flows j -> i when a_ij > 0;
    # exactly one SCC with no incoming information (a root SCC)
    n_s, lab = connected_components(A, directed=True, connection="strong")
    if n_s == 1:
        return True, True
    coo = A.tocoo()
    # edge j -> i carries information into i's SCC from j's SCC
    src, dst = lab[coo.col], lab[coo.row]
    inbound = np.zeros(n_s, dtype=bool)
    inbound[dst[src != dst]] = True
    return True, int((~inbound).sum()) == 1


def _positive(name, v, *, upper=None, open_upper=True, allow_zero=False):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a number, got {v!r}") from None
    if not np.isfinite(f) or f < 0 or (f == 0 and not allow_zero):
        raise ParameterError(f"{name}: must be {'>= 0' if allow_zero else '> 0'}, got {v!r}")
    if upper is not None and (f >= upper if open_upper else f > upper):
        raise ParameterError(f"{name}: must be < {upper:g} for this graph, got {f:g}")
    return f


@dataclass(frozen=True)
class DistributedRule:
    """One per-agent triggering rule (base class; subclasses set the class attributes).

    Parameters
    ----------
    period : float, optional
        Sampling period ``h`` of the periodic variant; ``None`` checks continuously.
    """

    period: float | None = None

    id: ClassVar[str]
    name: ClassVar[str]
    source: ClassVar[str]
    condition: ClassVar[str]
    #: the condition typeset (MathJax), for the dashboard's formula card
    condition_tex: ClassVar[str] = ""
    kernel: ClassVar[int]
    dynamic: ClassVar[bool] = False
    undirected_only: ClassVar[bool] = False
    mode: ClassVar[str] = "distributed"
    family: ClassVar[str] = "distributed"

    def __post_init__(self):
        if self.period is not None:
            object.__setattr__(self, "period", _positive("--period", self.period))

    @property
    def theorem(self) -> str:
        return self.source

    @property
    def gamma(self) -> float:  # the centralised result code reads rule.gamma
        return float("nan")

    def parameters(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    # ------------------------------------------------------------ graph checks
    def check_graph(self, A) -> None:
        conn, tree = _connected(A)
        if self.undirected_only:
            if not _is_symmetric(A):
                raise RuleNotApplicableError(
                    f"rule {self.id} ({self.source}) needs an undirected (symmetric) graph, "
                    "but the graph is directed; use seyboth or seyboth-dyn instead")
            if not conn:
                raise RuleNotApplicableError(f"rule {self.id} needs a connected graph, "
                                             "but the graph is not connected")
        elif not tree:
            raise RuleNotApplicableError(
                f"rule {self.id} ({self.source}) needs a graph with a spanning tree, "
                "but the graph has none")

    def resolve(self, graph, A=None, check: bool = True) -> dict:
        """Admissible parameters for ``graph`` (defaults filled in), as plain Python."""
        A = adjacency_csr(graph) if A is None else A
        if check:
            self.check_graph(A)
        out = self._resolve(graph, A)
        out["period"] = self.period
        return out

    def _resolve(self, graph, A) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def kernel_params(self, resolved: dict, m: int) -> np.ndarray:
        """Per-agent parameter table ``P[i] = [k, c0, c1, alpha, beta, theta]``."""
        P = np.zeros((m, 6))
        if "k" in resolved:
            P[:, 0] = resolved["k"]
        for col, key in ((1, "c0"), (2, "c1"), (3, "alpha"), (4, "beta"), (5, "theta")):
            if key in resolved and resolved[key] is not None:
                P[:, col] = resolved[key]
        return P

    def eta_initial(self, resolved: dict, m: int) -> np.ndarray:
        return np.full(m, float(resolved.get("eta0", 0.0)))


def _lambda2(graph, A):
    """Smallest non-zero real part of the eigenvalues of ``-L`` (the algebraic
    connectivity on undirected graphs); ``None`` above :data:`SPECTRUM_LIMIT` agents.

    Not the paper's ``lambda_2`` of ``-R = -(Xi L + L^T Xi)/2`` (that one carries
    the ``xi`` weights, ``1/m`` on undirected graphs): Seyboth et al. state their
    bound ``alpha < lambda_2`` for the Laplacian itself.
    """
    m = A.shape[0]
    if m > SPECTRUM_LIMIT or m < 2:
        return None
    Ad = A.toarray()
    L = np.diag(Ad.sum(axis=1)) - Ad   # the usual sign: eigenvalues with Re >= 0
    if _is_symmetric(A):
        ev = np.linalg.eigvalsh(L)
    else:
        ev = np.linalg.eigvals(L).real
    ev = np.sort(ev)
    return float(ev[1])


@dataclass(frozen=True)
class DFJDistributed(DistributedRule):
    r"""Dimarogonas, Frazzoli & Johansson (2012), IEEE TAC 57(5), Theorem 3.

    Agent ``i`` broadcasts when

    .. math:: e_i^2 \ge \sigma_i \frac{a (1 - a |N_i|)}{|N_i|} z_i^2,
              \qquad z_i = \sum_{j \in N_i} (\hat x_i - \hat x_j),

    with ``0 < a < 1/|N_i|`` for all ``i`` and ``sigma_i in (0, 1)``; undirected
    graphs. The paper is unweighted, where ``|N_i|`` is the degree. For a
    weighted graph we use the *weighted* degree ``d_i = sum_j a_ij`` and the
    weighted ``z_i = sum_j a_ij (xh_i - xh_j) = -u_i``: the Young-inequality step
    of their proof (``-z^T L e <= a sum d_i z_i^2 + (1/a) sum d_i e_i^2`` for
    symmetric ``L``) then goes through verbatim, and both coincide with the
    paper for 0/1 weights. ``a`` is one number for all agents (default
    ``1 / (2 max_i d_i)``). With ``z_i = -u_i`` and ``e_i`` decreasing at rate
    ``u_i``, the condition is ``|t - t_v| >= k_i``, ``k_i^2 = sigma a (1 - a d_i)/d_i``:
    undisturbed by its neighbours, agent ``i`` waits exactly ``k_i`` after its
    own broadcast. The theorem guarantees a positive next interval for *some*
    agent only, so Zeno behaviour of individual agents is not excluded.
    """

    sigma: float = 0.5
    a: float | None = None

    id: ClassVar[str] = "dfj-dist"
    name: ClassVar[str] = "Dimarogonas-Frazzoli-Johansson distributed rule"
    source: ClassVar[str] = "Dimarogonas, Frazzoli & Johansson 2012 (IEEE TAC 57(5)), Theorem 3"
    condition: ClassVar[str] = "e_i^2 >= sigma a (1 - a d_i) / d_i z_i^2"
    condition_tex: ClassVar[str] = (r"e_i^2(t) \ge \sigma\,\frac{a\,(1 - a|N_i|)}{|N_i|}\,z_i^2(t),"
                                    r"\quad z_i = \sum_{j\in N_i} (\hat x_i - \hat x_j)")
    kernel: ClassVar[int] = _DFJ
    undirected_only: ClassVar[bool] = True

    def __post_init__(self):
        super().__post_init__()
        s = _positive("--sigma", self.sigma)
        if not s < 1:
            raise ParameterError(f"--sigma: must lie in (0, 1), got {s:g}")
        object.__setattr__(self, "sigma", s)
        if self.a is not None:
            object.__setattr__(self, "a", _positive("--a", self.a))

    def _resolve(self, graph, A):
        deg = np.asarray(A.sum(axis=1)).ravel()
        dmax = float(deg.max()) if len(deg) else 0.0
        if dmax <= 0:
            raise RuleNotApplicableError(f"rule {self.id} needs at least one edge")
        a = 0.5 / dmax if self.a is None else self.a
        if not a < 1.0 / dmax:
            raise ParameterError(f"--a: must lie in (0, 1/max_i d_i) = (0, {1.0 / dmax:g}) "
                                 f"for this graph, got {a:g}")
        with np.errstate(divide="ignore", invalid="ignore"):
            k2 = np.where(deg > 0, self.sigma * a * (1 - a * deg) / np.where(deg > 0, deg, 1), 0.0)
        out = {"sigma": self.sigma, "a": a, "a_max": 1.0 / dmax, "k": np.sqrt(k2),
               "degree": deg}
        out.update(self._resolve_dyn(graph, A))
        return out

    def _resolve_dyn(self, graph, A):
        return {}


@dataclass(frozen=True)
class Seyboth(DistributedRule):
    r"""Seyboth, Dimarogonas & Johansson (2013), Automatica 49(1), event-based broadcasting.

    Agent ``i`` broadcasts when

    .. math:: |e_i(t)| \ge c_0 + c_1 e^{-\alpha t},

    ``c0, c1 >= 0``, ``c0 + c1 > 0``, ``0 < alpha < lambda_2``. ``c0 > 0``: practical
    consensus (a neighbourhood of the agreement value); ``c0 = 0``: exact,
    exponential consensus. Undirected graphs and digraphs with a spanning tree.
    Defaults: ``c0 = 0``, ``c1 = 1``, ``alpha = lambda_2 / 2`` (``lambda_2`` of the
    Laplacian, :func:`_lambda2`; above 5000 agents give ``alpha`` yourself, it is not checked).
    """

    c0: float = 0.0
    c1: float = 1.0
    alpha: float | None = None

    id: ClassVar[str] = "seyboth"
    name: ClassVar[str] = "Seyboth-Dimarogonas-Johansson event-based broadcasting"
    source: ClassVar[str] = "Seyboth, Dimarogonas & Johansson 2013 (Automatica 49(1))"
    condition: ClassVar[str] = "|e_i(t)| >= c0 + c1 exp(-alpha t)"
    condition_tex: ClassVar[str] = r"|e_i(t)| \ge c_0 + c_1\,e^{-\alpha t}"
    kernel: ClassVar[int] = _SEY

    def __post_init__(self):
        super().__post_init__()
        c0 = _positive("--c0", self.c0, allow_zero=True)
        c1 = _positive("--c1", self.c1, allow_zero=True)
        if c0 + c1 <= 0:
            raise ParameterError("--c0/--c1: need c0 + c1 > 0")
        object.__setattr__(self, "c0", c0)
        object.__setattr__(self, "c1", c1)
        if self.alpha is not None:
            object.__setattr__(self, "alpha", _positive("--alpha", self.alpha))

    def _resolve(self, graph, A):
        lam2 = _lambda2(graph, A)
        if self.alpha is None:
            if lam2 is None:
                raise ParameterError(f"--alpha: required above {SPECTRUM_LIMIT} agents "
                                     "(lambda_2 is not computed there)")
            alpha = 0.5 * lam2
        else:
            alpha = self.alpha
            if lam2 is not None and not alpha < lam2:
                raise ParameterError(f"--alpha: must lie in (0, lambda_2) = (0, {lam2:g}) "
                                     f"for this graph, got {alpha:g}")
        out = {"c0": self.c0, "c1": self.c1, "alpha": alpha, "lambda2": lam2}
        out.update(self._resolve_dyn(graph, A))
        return out

    def _resolve_dyn(self, graph, A):
        return {}


class _DynamicMixin:
    r"""Girard-type dynamic triggering: with the static slack ``s_i(t) >= 0``,
    ``eta_i' = -beta eta_i + s_i``, ``eta_i(0) = eta0 > 0``; broadcast when
    ``eta_i + theta s_i <= 0`` (``theta -> inf`` recovers the static rule).
    ``eta_i`` has a closed form between changes; the crossing is the root of
    an exponential-polynomial, bracketed analytically and refined by Brent's
    method (the kernel's bit-exact port of ``scipy.optimize.brentq``)."""

    def _check_dyn(self):
        object.__setattr__(self, "beta", _positive("--beta", self.beta))
        object.__setattr__(self, "theta", _positive("--theta", self.theta))
        object.__setattr__(self, "eta0", _positive("eta0", self.eta0))

    def _resolve_dyn(self, graph, A):
        return {"beta": self.beta, "theta": self.theta, "eta0": self.eta0}


@dataclass(frozen=True)
class DFJDynamic(_DynamicMixin, DFJDistributed):
    r"""Dynamic version of :class:`DFJDistributed` (Girard 2015 construction).

    Slack ``s_i = sigma a (1 - a d_i)/d_i z_i^2 - e_i^2``; broadcast when
    ``eta_i + theta s_i <= 0`` with ``eta_i' = -beta eta_i + s_i``, ``eta_i(0) = eta0``.
    """

    beta: float = 1.0
    theta: float = 1.0
    eta0: float = 1.0

    id: ClassVar[str] = "dfj-dyn"
    name: ClassVar[str] = "dynamic DFJ distributed rule"
    source: ClassVar[str] = ("Dimarogonas, Frazzoli & Johansson 2012, Theorem 3, "
                             "dynamic (Girard 2015) version")
    condition: ClassVar[str] = "eta_i + theta s_i <= 0, s_i = sigma a(1-a d_i)/d_i z_i^2 - e_i^2"
    condition_tex: ClassVar[str] = (r"\eta_i + \theta\, s_i \le 0,\ \dot\eta_i = -\beta\eta_i + s_i,"
                                    r"\ s_i = \sigma\frac{a(1 - a|N_i|)}{|N_i|} z_i^2 - e_i^2")
    kernel: ClassVar[int] = _DFJ_DYN
    dynamic: ClassVar[bool] = True

    def __post_init__(self):
        super().__post_init__()
        self._check_dyn()


@dataclass(frozen=True)
class SeybothDynamic(_DynamicMixin, Seyboth):
    r"""Dynamic version of :class:`Seyboth`.

    Slack ``s_i = c0 + c1 exp(-alpha t) - |e_i|``; broadcast when
    ``eta_i + theta s_i <= 0`` with ``eta_i' = -beta eta_i + s_i``, ``eta_i(0) = eta0``.
    """

    beta: float = 1.0
    theta: float = 1.0
    eta0: float = 1.0

    id: ClassVar[str] = "seyboth-dyn"
    name: ClassVar[str] = "dynamic Seyboth event-based broadcasting"
    source: ClassVar[str] = ("Seyboth, Dimarogonas & Johansson 2013, dynamic "
                             "(Girard 2015) version")
    condition: ClassVar[str] = "eta_i + theta s_i <= 0, s_i = c0 + c1 exp(-alpha t) - |e_i|"
    condition_tex: ClassVar[str] = (r"\eta_i + \theta\, s_i \le 0,\ \dot\eta_i = -\beta\eta_i + s_i,"
                                    r"\ s_i = c_0 + c_1 e^{-\alpha t} - |e_i|")
    kernel: ClassVar[int] = _SEY_DYN
    dynamic: ClassVar[bool] = True

    def __post_init__(self):
        super().__post_init__()
        self._check_dyn()


#: id -> per-agent rule class (the CLI contract).
DIST_RULES: dict[str, type[DistributedRule]] = {
    cls.id: cls for cls in (DFJDistributed, Seyboth, DFJDynamic, SeybothDynamic)}


if tuple(DIST_RULES) != DIST_IDS:  # pragma: no cover - a rule added here, not in ids.py
    raise ImportError(f"consensus.distributed.ids.DIST_IDS {DIST_IDS} does not list the "
                      f"rules of DIST_RULES {tuple(DIST_RULES)}")


def make_distributed_rule(rule_id: str, **params) -> DistributedRule:
    """Build a per-agent rule by id; ``None`` parameters mean the default.

    >>> make_distributed_rule("seyboth", c0=0.1, alpha=0.2)
    Seyboth(period=None, c0=0.1, c1=1.0, alpha=0.2)
    """
    key = str(rule_id).strip().lower()
    if key not in DIST_RULES:
        raise UnknownRuleError(f"rule: unknown rule {rule_id!r}; choose one of {', '.join(DIST_RULES)}")
    cls = DIST_RULES[key]
    params = {k: v for k, v in params.items() if v is not None}
    allowed = {f.name for f in fields(cls)}
    bad = sorted(set(params) - allowed)
    if bad:
        raise ParameterError(f"--{bad[0]}: not a parameter of rule {cls.id}")
    return cls(**params)
