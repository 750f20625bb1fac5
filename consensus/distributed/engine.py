"""Asynchronous exact engine for per-agent (distributed) triggering.

A discrete-event simulation with no time grid. Each agent's next broadcast
is the first root of its triggering function on its current segment
(:func:`consensus.distributed._kernels.next_event`); a 4-ary min-heap of
``(time, agent)`` holds one entry per agent. Its keys are lower bounds: a
crossing that moves earlier is sifted up at once, one that moves later is only
written to the agent's row, and the root is repaired before it is used, so the
pop order is that of an exact heap (a heap with duplicate entries and lazy
invalidation was measured first and lost to its stale pops, see
docs/DISTRIBUTED.md). After agent ``j`` broadcasts, only ``j`` and the agents
that listen to ``j`` (rows ``i`` with ``a_ij > 0``) get new controls and crossings:
``O(deg(j))`` work plus the heap's sifts per broadcast.

States are kept in deviation coordinates ``y = x - c`` with the fixed
reference ``c = xi^T x(0)`` (the mean on undirected graphs). Since
``xi^T L = 0``, ``xi^T x(t)`` is invariant under ``u = L xh`` whatever the
broadcast times, so ``c`` is also the value consensus must reach; the
result reports the drift actually measured.

The log (agent, time, broadcast value) defines the whole trajectory
exactly: :meth:`DistributedResult.state_at` replays it.

>>> from consensus.network.presets import random_symmetric as sym
>>> res = simulate_distributed(sym(6, seed=2), "seyboth", seed=0, c1=0.5, t_end=200)
>>> res.status, abs(res.drift) < 1e-12
('converged', True)
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import ParameterError
from .rules import DistributedRule, adjacency_csr, make_distributed_rule

__all__ = ["simulate_distributed", "DistributedResult", "DISTRIBUTED_FIGURE_KINDS", "kernels",
           "numba_available", "kernels_cached", "TIES", "check_ties",
           "prepare_arrays", "divergence_bound", "DIVERGENCE_FACTOR", "DIVERGENCE_CEILING",
           "roundoff_threads_for", "TWIN_THREAD_AGENTS"]

_KERNELS: dict = {}

STATUS = {1: "t_end", 2: "max_events", 3: "converged", 4: "zeno", 6: "quiet", 7: "diverged"}

#: The tie semantics of :func:`simulate_distributed` (``ties=``), the default first.
TIES = ("simultaneous", "sequential")

#: ``K`` of :func:`divergence_bound`: how far past its stable scale the disagreement may go.
DIVERGENCE_FACTOR = 1e10
#: Absolute cap on ``||x - c 1||`` (its square, the engine's running sum, stays 1e8 below overflow).
DIVERGENCE_CEILING = 1e150


def divergence_bound(rule, resolved: dict, d0: float, m: int) -> float:
    r"""The disagreement ``||x(t) - c 1||`` past which a run is declared ``diverged``.

    ``min(K (d0 + sqrt(m) E), DIVERGENCE_CEILING)`` with ``K =``
    :data:`DIVERGENCE_FACTOR` ``= 1e10``, ``d0 = ||x(0) - c 1||`` and ``E`` the part
    of the rule's error allowance ``|e_i|`` that does not scale with the state:

    * ``dfj-dist``: ``E = 0``. Dimarogonas, Frazzoli & Johansson 2012, Theorem 3:
      ``V = x^T L x / 2`` does not increase, so ``||x - c 1|| <= sqrt(lambda_max /
      lambda_2) d0``;
    * ``seyboth``: ``E = c0 + c1`` (``|e_i| <= c0 + c1 e^{-alpha t}``). Seyboth,
      Dimarogonas & Johansson 2013 (variation of constants on ``x' = -L x - L e``):
      on undirected graphs ``||x - c 1|| <= d0 + sqrt(m) ||L|| (c0 / lambda_2 +
      c1 / (lambda_2 - alpha)) <= (1 + ||L|| / (lambda_2 - alpha)) (d0 + sqrt(m) E)``;
      on digraphs the same with the condition number of ``L``'s eigenvector basis;
    * ``seyboth-dyn``: ``E = (c0 + c1)(1 + 1/(beta theta)) + eta0/theta``: a broadcast
      is due once ``|e_i| >= c0 + c1 e^{-alpha t} + eta_i/theta`` and ``eta_i <= eta0 +
      (c0 + c1)/beta`` (Girard 2015's ``eta_i' = -beta eta_i + s_i``, ``s_i <= c0 + c1``);
    * ``dfj-dyn``: ``E = sqrt(eta0 / theta)`` (``e_i^2 <= k_i^2 z_i^2 + eta_i / theta``; the
      part of ``eta_i`` that grows with the state is covered by the constant).

    So a stable run (continuous checking, admissible parameters) stays below
    ``C (d0 + sqrt(m) E)`` with the graph constant ``C`` above, and ``K = 1e10``
    exceeds ``C`` unless ``lambda_max / lambda_2 > 1e20`` or ``lambda_2 - alpha <
    1e-10 ||L||``: such a run never meets the criterion. The papers prove nothing
    for the *sampled* variants; there ``x <- (I - h L) x`` (every agent
    broadcasting at every sample) grows like ``rho(I - h L)^n`` when ``h``
    exceeds :func:`consensus.distributed.admissible.sampled_period_bound`, and passes
    ``K`` times its scale within ``log(K) / log(rho)`` samples. The ceiling
    ``1e150`` keeps ``sum_i y_i^2`` (the engine's running sum) finite: the
    centralised engine's ``overflow`` stop is for a state that is no longer finite;
    this one stops before.
    """
    p = resolved
    kind = getattr(rule, "id", "")
    c = float(p.get("c0", 0.0) or 0.0) + float(p.get("c1", 0.0) or 0.0)
    eta0 = float(p.get("eta0", 0.0) or 0.0)
    theta = float(p.get("theta", 1.0) or 1.0)
    beta = float(p.get("beta", 1.0) or 1.0)
    if kind == "seyboth":
        E = c
    elif kind == "seyboth-dyn":
        E = c * (1.0 + 1.0 / (beta * theta)) + eta0 / theta
    elif kind == "dfj-dyn":
        E = float(np.sqrt(eta0 / theta))
    else:
        E = 0.0
    scale = float(d0) + float(np.sqrt(m)) * E
    return float(min(DIVERGENCE_FACTOR * scale, DIVERGENCE_CEILING))


def numba_available() -> bool:
    if os.environ.get("ETC_NO_NUMBA"):
        return False
    return importlib.util.find_spec("numba") is not None


def kernels_cached() -> bool:
    """Whether numba's cache holds the compiled kernels (``cache=True``): ``False`` means the
    next run compiles them first (tens of seconds, once per installation and Python);
    ``True`` also where numba is absent (nothing to compile)."""
    if not numba_available():
        return True
    fn = getattr(kernels("numba"), "run_chunk", None)
    cache = getattr(fn, "_cache", None)
    try:
        return os.path.exists(cache._cache_file._index_path)
    except (AttributeError, TypeError):   # another numba's internals: say nothing
        return True


def kernels(backend: str = "auto"):
    """The kernel module: ``"numba"`` (compiled), ``"python"`` (same source, plain)."""
    if backend == "auto":
        backend = "numba" if numba_available() else "python"
    if backend not in ("numba", "python"):
        raise ParameterError(f"backend: 'auto', 'numba' or 'python', got {backend!r}")
    if backend == "numba" and not numba_available():
        raise ParameterError("backend: numba is not installed (pip install numba)")
    if backend not in _KERNELS:
        path = Path(__file__).with_name("_kernels.py")
        name = f"consensus.distributed._kernels_{backend}"
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        mod.USE_NUMBA = backend == "numba"
        sys.modules[name] = mod  # numba's cache pickles the module name
        spec.loader.exec_module(mod)
        _KERNELS[backend] = mod
    return _KERNELS[backend]


#: The kinds :meth:`DistributedResult.figure` draws.
DISTRIBUTED_FIGURE_KINDS = ("trajectories", "disagreement", "raster", "both")


@dataclass(frozen=True, eq=False)
class DistributedResult:
    """One exact asynchronous run of a per-agent rule.

    Attributes
    ----------
    broadcast_agents, broadcast_times, broadcast_values : ndarray
        The exact event log in time order: agent (0-based), time, and the
        broadcast value ``x_i(t)`` (absolute coordinates).
    broadcast_steps : ndarray of int
        Per broadcast, its step at its instant: broadcasts with equal times share an
        instant (:attr:`broadcast_instants`); with ``ties="simultaneous"`` those of one
        step decided together from the values held before the step, step ``s + 1``
        from the values after step ``s`` (a cascade); with ``"sequential"`` every
        broadcast is a step of its own (0, 1, 2, ... at one instant). Log order is
        (time, step, agent).
    ties : str
        ``"simultaneous"`` or ``"sequential"`` (:func:`simulate_distributed`).
    reference : float
        ``c = xi^T x(0)`` (the mean on undirected graphs), the fixed reference
        of the deviation coordinates.
    consensus_value : float
        The value actually reached: ``xi^T x(t_final)``; :attr:`drift` is its
        distance from ``xi^T x(0)``.
    T1 : float
        First ``t`` with ``||x(t) - c 1|| <= tol`` (exact root; NaN if not reached).
    status : str
        ``converged``, ``t_end``, ``max_events``, ``budget`` (wall time), ``zeno``,
        ``quiet`` (no agent will broadcast again) or ``diverged``: the disagreement
        ``||x - c 1||`` passed :func:`divergence_bound` (``DIVERGENCE_FACTOR = 1e10``
        times its stable scale, at most ``1e150``), which a stable run never reaches;
        ``T1`` is NaN and :attr:`message` says from what to what it grew by which
        ``t`` (on sampled runs: that the period is the likely cause). A sampled run
        is never ``zeno``: its inter-broadcast times are positive multiples of ``h``.
    """

    graph: object
    rule: DistributedRule
    params: dict
    x0: np.ndarray
    reference: float
    xi: np.ndarray
    broadcast_agents: np.ndarray
    broadcast_times: np.ndarray
    broadcast_values: np.ndarray
    x_final: np.ndarray
    t_final: float
    status: str
    message: str
    T1: float
    tol: float
    wall_time: float
    backend: str
    zeno_agent: int | None = None
    zeno_time: float = float("nan")
    extras: dict = field(default_factory=dict)
    broadcast_steps: np.ndarray | None = None
    ties: str = "simultaneous"
    #: The decision horizon (issue 24, :mod:`consensus.distributed.horizon`):
    #: ``{"instant", "time", "tolerance", "source", "kind", ...}`` with ``instant`` counted
    #: as :attr:`event_times` counts (the first instant is 1), None and None when decided to
    #: its end; None when not measured (``check_roundoff=False``).
    horizon: dict | None = None

    @property
    def steps(self) -> np.ndarray:
        """Per broadcast, its step at its instant (0, 1, ...; int): see :attr:`broadcast_steps`."""
        if self.broadcast_steps is None:
            return _steps_of(self.broadcast_times)
        return self.broadcast_steps

    @property
    def broadcast_instants(self) -> np.ndarray:
        """Per broadcast, the index of its instant in :attr:`event_times`: broadcasts
        share an instant exactly when their times are equal floats."""
        return np.unique(self.broadcast_times, return_inverse=True)[1].astype(np.int64)

    @property
    def n_shared(self) -> int:
        """Broadcasts that share their instant with another broadcast."""
        t = self.broadcast_times
        if len(t) < 2:
            return 0
        same = t[1:] == t[:-1]
        shared = np.zeros(len(t), dtype=bool)
        shared[1:] |= same
        shared[:-1] |= same
        return int(shared.sum())

    @property
    def n_agents(self) -> int:
        return len(self.x0)

    @property
    def n_broadcasts(self) -> int:
        return len(self.broadcast_times)

    @property
    def per_agent_events(self) -> np.ndarray:
        return np.bincount(self.broadcast_agents, minlength=self.n_agents)

    @property
    def event_times(self) -> np.ndarray:
        """The distinct broadcast instants, in order."""
        return np.unique(self.broadcast_times)

    @property
    def min_inter_event(self) -> np.ndarray:
        """Per agent, the smallest time between two of its broadcasts (inf: < 2)."""
        out = np.full(self.n_agents, np.inf)
        if self.n_broadcasts < 2:
            return out
        order = np.lexsort((self.broadcast_times, self.broadcast_agents))
        a = self.broadcast_agents[order]
        t = self.broadcast_times[order]
        same = a[1:] == a[:-1]
        gaps = np.diff(t)[same]
        np.minimum.at(out, a[1:][same], gaps)
        return out

    @property
    def consensus_value(self) -> float:
        return xi_dot(self.xi, self.x_final)

    @property
    def drift(self) -> float:
        """Reached value minus ``xi^T x(0)`` (exact up to round-off)."""
        return xi_dot(self.xi, self.x_final - self.reference)

    @property
    def disagreement(self) -> float:
        """``max_i |x_i(t_final) - xi^T x(t_final)|``."""
        return float(np.max(np.abs(self.x_final - self.consensus_value)))

    def broadcasts_until(self, t: float) -> int:
        return int(np.searchsorted(self.broadcast_times, t, side="right"))

    def state_at(self, t: float) -> np.ndarray:
        """Exact ``x(t)`` for ``0 <= t <= t_final``, replayed from the log."""
        if not (0.0 <= t <= self.t_final):
            raise ParameterError(f"t: must lie in [0, {self.t_final:g}], got {t!r}")
        A = adjacency_csr(self.graph)
        x = self.x0 - self.reference
        xh = x.copy()
        t_prev = 0.0
        n = self.broadcasts_until(t)
        u = A @ xh - np.asarray(A.sum(axis=1)).ravel() * xh
        deg = np.asarray(A.sum(axis=1)).ravel()
        AT = A.T.tocsr()
        for k in range(n):
            tk = self.broadcast_times[k]
            x = x + u * (tk - t_prev)
            t_prev = tk
            i = self.broadcast_agents[k]
            x[i] = self.broadcast_values[k] - self.reference
            xh[i] = x[i]
            rows = np.append(AT.indices[AT.indptr[i]:AT.indptr[i + 1]], i)
            u[rows] = A[rows] @ xh - deg[rows] * xh[rows]
        return x + u * (t - t_prev) + self.reference

    # ------------------------------------------------------------ notebooks
    def figure(self, kind: str = "trajectories", *, agents=None, title: str | None = None):
        """The dashboard's figure of this run, as a plotly ``Figure``.

        ``kind``: ``"trajectories"`` (exact piecewise-linear states, from the event log),
        ``"disagreement"`` (``||x(t) - c 1||`` on a log axis, with ``tol`` and ``T1``),
        ``"raster"`` (a row per agent, a tick per broadcast) or ``"both"`` (trajectories
        above the raster). ``agents``: 0-based agents to draw (trajectories and raster;
        default all). Drawn by :mod:`consensus.drawing.raster`, imported here on first
        use (the engine does not need plotly).

        >>> import numpy as np
        >>> from consensus.network.presets import path_graph
        >>> res = simulate_distributed(path_graph(4), "seyboth", np.array([1.0, -2, 0.5, 3]))
        >>> [len(res.figure(k).data) > 0 for k in DISTRIBUTED_FIGURE_KINDS]
        [True, True, True, True]
        """
        from ..drawing.raster import disagreement_figure, raster_figure
        from .replay import trajectory_vertices

        if kind not in DISTRIBUTED_FIGURE_KINDS:
            raise ParameterError(f"kind: {kind!r} is not one of {', '.join(DISTRIBUTED_FIGURE_KINDS)}")
        if kind == "disagreement":
            return disagreement_figure(self, trajectory_vertices(self))
        if kind == "raster":
            return raster_figure(self, agents=agents, title=title, trajectories=False)
        chosen = list(range(self.n_agents)) if agents is None else [int(a) for a in agents]
        if any(not 0 <= a < self.n_agents for a in chosen):
            raise ParameterError(f"agents: each must be from 0 to {self.n_agents - 1}, got {agents!r}")
        vertices = trajectory_vertices(self, chosen) if agents is not None else trajectory_vertices(self)
        return raster_figure(self, vertices, agents=chosen, title=title, raster=(kind == "both"))

    def _repr_html_(self) -> str:
        """A notebook's view: the run in a line (rule, graph, status) and its statistics."""
        from ..display import html_table

        mie = self.min_inter_event
        finite = mie[np.isfinite(mie)]
        per = self.per_agent_events
        name = getattr(self.graph, "name", "") or "graph"
        head = (f"DistributedResult: {self.rule.id} ({self.rule.source}), {name} "
                f"({self.n_agents} agents): {self.status}")
        rows = [("status", self.status), ("broadcasts", self.n_broadcasts),
                ("distinct broadcast instants", int(len(self.event_times))),
                ("broadcasts per agent (min / max)", f"{int(per.min())} / {int(per.max())}" if len(per) else "/"),
                ("min inter-event time (all agents)", float(finite.min()) if len(finite) else None),
                ("T1", self.T1), ("value reached ξᵀx(t_final)", self.consensus_value),
                ("ξᵀx(0)", self.reference), ("drift from ξᵀx(0)", self.drift),
                ("tol", self.tol), ("t_final", float(self.t_final)),
                ("parameters", ", ".join(f"{k}={v}" for k, v in _plain(self.params).items()
                                         if v is not None) or "defaults"),
                ("backend", self.backend), ("wall time (s)", float(self.wall_time))]
        note = self.message if self.status != "converged" and self.message else None
        return html_table(head, rows, note)

    def to_dict(self, summary: bool = False) -> dict:
        """The ``simulate --json`` contract (``summary`` leaves out the lists)."""
        def f(v):
            v = float(v)
            return v if np.isfinite(v) else None

        mie = self.min_inter_event
        out = {
            "rule": self.rule.id, "source": self.rule.source, "mode": "distributed",
            "parameters": _plain(self.params),
            "graph": getattr(self.graph, "name", "") or None, "n_agents": self.n_agents,
            "status": self.status, "message": self.message, "tol": self.tol, "T1": f(self.T1),
            "consensus_value": self.consensus_value, "reference": self.reference,
            "drift": self.drift, "n_broadcasts": self.n_broadcasts,
            "n_events": int(len(self.event_times)), "t_final": self.t_final,
            "min_inter_event": f(mie.min()) if len(mie) else None,
            "zeno_agent": self.zeno_agent, "zeno_time": f(self.zeno_time),
            "backend": self.backend, "wall_time": self.wall_time, "ties": self.ties,
            "n_shared_instant": self.n_shared,
            "horizon": None if self.horizon is None else {
                k: self.horizon[k] for k in ("instant", "time", "tolerance")},
            # where the round-off check's first twin ran: beside the run (2 threads) or after it
            "roundoff_check": None if self.horizon is None else {
                "threads": int(self.extras.get("check_threads", 1)),
                "beside_run": int(self.extras.get("check_threads", 1)) >= 2},
        }
        if not summary:
            out["x0"] = [float(v) for v in self.x0]
            out["x_final"] = [float(v) for v in self.x_final]
            out["per_agent_events"] = self.per_agent_events.tolist()
            out["per_agent_min_inter_event"] = [f(v) for v in mie]
            out["event_times"] = self.event_times.tolist()
            out["broadcasts"] = [[int(a), float(t)] for a, t in
                                 zip(self.broadcast_agents, self.broadcast_times)]
            out["broadcast_steps"] = [int(s) for s in self.steps]
        return out

    def __repr__(self) -> str:
        head = (f"<DistributedResult {self.rule.id}: {self.status}, "
                f"{self.n_broadcasts} broadcasts, T1={self.T1:.4g}")
        return head + (f"\n  {self.horizon_text()}>" if self.horizon is not None else ">")

    def _to_T1(self) -> int:
        """Instants up to ``T1`` (all of them when it is not reached)."""
        t = self.event_times
        return int(np.count_nonzero(t <= self.T1)) if np.isfinite(self.T1) else len(t)

    def broadcast_decided(self) -> list[str]:
        """Per broadcast, whether its instant is before the decision horizon ("yes"), from it
        on ("no") or where the check's budget stopped it ("unchecked"); the CSV logs'
        ``decided`` column. Needs a measured :attr:`horizon`."""
        k = self.horizon["instant"]
        number = self.broadcast_instants + 1         # instants after t = 0, the first is 1
        later = "unchecked" if self.horizon.get("kind") == "unchecked" else "no"
        return ["yes" if k is None or j < k else later for j in number]

    def horizon_summary(self) -> str:
        """The decision horizon in a few words ("decided to T1", "decided to instant k of
        N; beyond, ..."), as for a centralised run; "" when not measured."""
        from ..centralised.result import horizon_summary

        return horizon_summary(self.horizon, len(self.event_times), self.T1, self.t_final)

    def horizon_advice(self) -> str:
        """What may still be decided when the horizon falls before ``T1`` ("" otherwise)."""
        from ..centralised.result import horizon_advice

        return horizon_advice(self.horizon, self.T1, self._to_T1())

    def horizon_text(self) -> str:
        """One line on the decision horizon, as the CLI prints it ("" when not measured)."""
        from ..centralised.result import horizon_text

        return horizon_text(self.horizon, len(self.event_times), self.T1, self.t_final,
                            self._to_T1())


def _steps_of(times) -> np.ndarray:
    """0, 1, 2, ... along each run of equal times (a sequential log's steps)."""
    t = np.asarray(times)
    n = len(t)
    if n == 0:
        return np.zeros(0, dtype=np.int32)
    start = np.ones(n, dtype=bool)
    start[1:] = t[1:] != t[:-1]
    first = np.maximum.accumulate(np.where(start, np.arange(n), 0))
    return (np.arange(n) - first).astype(np.int32)


def check_ties(ties) -> str:
    """``ties`` as one of :data:`TIES` (case-insensitive), else ``ParameterError``."""
    key = str(ties).strip().lower() if ties is not None else ""
    if key not in TIES:
        raise ParameterError(f"--ties: 'simultaneous' or 'sequential', got {ties!r}")
    return key


def _plain(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            if v.size and np.all(v == v.flat[0]):
                v = float(v.flat[0])
            elif v.size <= 64:
                v = [float(x) for x in v]
            else:
                v = {"min": float(v.min()), "max": float(v.max())}
        elif isinstance(v, (np.floating, np.integer)):
            v = v.item()
        out[k] = v
    return out


def _heap_array(m):
    """An empty ``(m, 2)`` heap whose rows 1-4, 5-8, ... (the 4 children of one node)
    each fill one 64-byte cache line."""
    raw = np.empty(2 * m + 8)
    k = ((48 - raw.ctypes.data % 64) % 64) // 8
    return raw[k:k + 2 * m].reshape(m, 2)


def csr_arrays(A):
    """The kernel's CSR arrays of ``A`` and of its transpose, ``(indptr, indices, data,
    rptr, rind, rdata)`` (the transpose's are ``A``'s own arrays when ``A`` is symmetric);
    :func:`prepare_arrays`'s ``["csr"]``."""
    indptr, indices, data = (A.indptr.astype(np.int64), A.indices.astype(np.int64),
                             A.data.astype(float))
    AT = A.T.tocsr()
    AT.sort_indices()
    if (AT.nnz == A.nnz and np.array_equal(AT.indptr, A.indptr)
            and np.array_equal(AT.indices, A.indices) and np.array_equal(AT.data, A.data)):
        rptr, rind, rdata = indptr, indices, data
    else:
        rptr, rind, rdata = (AT.indptr.astype(np.int64), AT.indices.astype(np.int64),
                             AT.data.astype(float))
    return (indptr, indices, data, rptr, rind, rdata)


def prepare_arrays(A, x0, reference, P, eta0, csr=None):
    """The engine's arrays: CSR of ``A`` and of its transpose (the same arrays when
    ``A`` is symmetric), the packed agent state ``S`` (one 64-byte row per agent:
    state, control, times, heap slot, broadcast value), the parameter table (one
    shared row when all agents have the same), heap and Zeno tracker. ``csr``: the
    CSR arrays of an earlier call on the same ``A`` (its ``["csr"]``; the kernel only
    reads them), so that another ``x(0)`` does not build them again."""
    m = A.shape[0]
    if csr is None:
        csr = csr_arrays(A)
    indptr, indices, data, rptr, rind, rdata = csr
    P = np.ascontiguousarray(P, dtype=float)
    S = np.zeros((m, 8))
    S[:, 6] = P[:, 0]  # k_i lives in the agent's row; the kernel reads P[:, 1:] only
    if m > 1 and np.all(P[1:, 1:] == P[0, 1:]):
        P = P[:1].copy()
    S[:, 0] = np.asarray(x0, float) - reference
    S[:, 3] = np.asarray(eta0, float)
    S[:, 4] = np.inf
    S[:, 7] = S[:, 0]
    Z = np.zeros((m, 3))
    Z[:, 0] = -np.inf
    Z[:, 1] = np.inf
    return {"indptr": indptr, "indices": indices, "data": data, "rptr": rptr, "rind": rind,
            "rdata": rdata, "S": S, "P": P, "H": _heap_array(m), "Z": Z, "agg": np.zeros(3),
            "csr": csr}


def simulate_distributed(graph, rule, x0=None, *, seed=None, t_end: float = 50.0,
                         tol: float = 1e-4, max_events: int = 100_000,
                         max_wall_time: float | None = None, zeno_patience: int = 40,
                         zeno_ratio: float = 0.9, backend: str = "auto", check: bool = True,
                         check_t1: bool = True, ties: str = "simultaneous",
                         check_roundoff: bool = True, roundoff_threads: int | None = None,
                         **params) -> DistributedResult:
    """Simulate a per-agent rule exactly and asynchronously.

    Parameters
    ----------
    graph : Graph
    rule : DistributedRule or str
        A rule, or an id of :data:`~consensus.distributed.rules.DIST_RULES`
        (then ``params`` build it: ``sigma``, ``a``, ``c0``, ``c1``, ``alpha``,
        ``beta``, ``theta``, ``eta0``, ``period``).
    x0 : array_like, optional
        Initial state; ``U[-5, 5]^m`` drawn with ``seed`` when omitted.
    t_end, tol, max_events, max_wall_time
        Stops: end time, consensus tolerance of ``T1`` (``||x - c 1|| <= tol``; the
        run stops there with status ``converged``), broadcasts, wall seconds.
    zeno_patience, zeno_ratio
        Zeno is declared when one agent's inter-broadcast times shrink by a
        factor ``<= zeno_ratio`` ``zeno_patience`` times in a row; the
        accumulation point is estimated from the last ratio (geometric tail).
        Not on sampled runs (``period``): their intervals are multiples of ``h``.
    backend : {"auto", "numba", "python"}
        The compiled kernel or its plain-Python twin (same source, same events).
    check : bool
        Check the graph class (connectivity, symmetry) and parameter ranges.
    check_t1 : bool
        Track ``||x(t) - c 1||`` exactly (three running sums, O(1) per change).
    ties : {"simultaneous", "sequential"}
        What happens when several agents are due at the same instant; two instants are
        the same when their times are *equal floats* (no tolerance; docs/DISTRIBUTED.md
        says why). The papers define each agent's condition, not this:

        * ``"simultaneous"`` (default): as a network of agents deciding at the same time.
          Every agent whose condition holds at ``t`` broadcasts, each deciding from the
          broadcast values held just before ``t``; then ``t`` is examined again with the
          new values and the agents violated now broadcast too (a cascade of steps at
          one instant, each agent at most once per step). Sampled rules (``period``):
          each agent checks once per sample instant, from the state at that sample, and
          all agents due there broadcast together, as periodic event-triggered control
          checks them (Heemels, Donkers & Teel 2013, IEEE TAC 58(4); Meng & Chen 2013,
          Automatica).
        * ``"sequential"``: one at a time, lowest index first; each broadcast changes its
          listeners' controls before the next agent decides (a sampled agent is checked
          again at the same sample). The engine's behaviour before issue 21.

        :attr:`DistributedResult.broadcast_steps` says which step each broadcast was in.
    check_roundoff : bool
        Measure the decision horizon (default True; :mod:`consensus.distributed.horizon`):
        one twin from ``x(0)`` moved by 4096 ulps per agent (the run's kernel once more: the
        twins share the run's set-up), and a second one (65536 ulps, as far as the first
        flags) that tells the model's
        sensitivity from float64 round-off. ``result.horizon`` is None without it; turn
        it off for sweeps.
    roundoff_threads : int or None
        Where the first twin runs (with ``check_roundoff``): ``1``, after the run, on the
        calling thread; ``2``, in a second thread beside the run (the twin does not depend
        on the run: only on ``x(0)``, the signs and the set-up; the compiled kernel
        releases the GIL, so on two free cores the check then costs about the run's wall
        time instead of twice it, for the same CPU time and the same result to the bit;
        the second twin, where the first flags an instant, still runs after the run).
        ``None`` (default, the CLI's): 2 when the kernel is the compiled one, the process
        may use two CPUs (``os.sched_getaffinity``) and the graph has at least
        :data:`TWIN_THREAD_AGENTS` agents, else 1 (:func:`roundoff_threads_for`). The
        dashboard passes 1: a web worker must not take a second core.
        ``result.extras["check_threads"]`` says which ran (``--json``: ``roundoff_check``).
        ``max_wall_time`` bounds both from the same start.
    """
    from ..centralised.simulate import check_x0, random_x0

    ties = check_ties(ties)
    if isinstance(rule, str):
        rule = make_distributed_rule(rule, **params)
    elif params:
        raise ParameterError(f"{sorted(params)[0]}: give parameters either in the rule or here")
    m = graph.n_agents
    x0 = random_x0(m, seed) if x0 is None else check_x0(x0, m)
    for name, v in (("t_end", t_end), ("tol", tol)):
        if not (float(v) > 0):
            raise ParameterError(f"{name}: must be positive, got {v!r}")
    if int(max_events) < 1:
        raise ParameterError(f"max_events: must be >= 1, got {max_events!r}")
    A = adjacency_csr(graph)
    resolved = rule.resolve(graph, A, check=check)
    setup = _Setup(graph, rule, A, resolved, kernels(backend))
    run = dict(t_end=t_end, tol=tol, max_events=max_events, max_wall_time=max_wall_time,
               zeno_patience=zeno_patience, zeno_ratio=zeno_ratio, check_t1=check_t1,
               ties=ties)
    threads = roundoff_threads_for(roundoff_threads, setup.be, m) if check_roundoff else 1
    first = None
    if threads >= 2:
        res, first = _run_beside_first_twin(setup, x0, run)
    else:
        res = _run(setup, x0, **run)
    if not check_roundoff:
        return res
    from dataclasses import replace

    from .horizon import measure_horizon

    t0 = time.perf_counter() - res.wall_time

    def again(x, **more):
        # max_wall_time bounds the whole call: the twins get what the run left of it.
        # The twins share the run's set-up (the graph's arrays, the rule's parameters):
        # only x(0) differs, so their logs are those simulate_distributed(x, check=False)
        # makes; x is finite (x(0) moved by some ulps). A twin returns a TwinRun: what the
        # comparison reads, without the DistributedResult (values, final state, message)
        left = None if max_wall_time is None else max(1e-3, max_wall_time - (time.perf_counter() - t0))
        return _run(setup, x, **{**run, "max_wall_time": left, **more}, twin=n_log)

    n_log = len(res.broadcast_times) + 2 * m + 1
    start = time.perf_counter()
    horizon = measure_horizon(res, again, first=first)
    more = {"check_time": time.perf_counter() - start, "check_threads": threads}
    if first is not None:
        more["first_twin_wall_time"] = first.wall_time
    return replace(res, horizon=horizon, extras={**res.extras, **more})


#: Fewest agents for which :func:`roundoff_threads_for` runs the first twin beside the run
#: (docs/PERFORMANCE.md section 12, measured on ring-plus-chords graphs, seyboth, 10^5
#: broadcasts at most: the run and its twin in 0.74-0.77 of their sequential wall time
#: from 300 agents on, 0.91-1.26 at 8-100 agents, where a run is milliseconds and the
#: thread's start and the GIL hand-overs between the kernel's chunks are not repaid; at
#: a heavier load, 0.98-1.03 at 100-1,000 agents: no gain without a free core, no loss).
TWIN_THREAD_AGENTS = 300


def roundoff_threads_for(requested, backend: str, n_agents: int) -> int:
    """The threads of :func:`simulate_distributed`'s round-off check, ``1`` or ``2``
    (``roundoff_threads``): ``requested`` if given (at least 1; more than 2 count as 2),
    else 2 where the kernel is the compiled one (``backend`` ``"numba"``: it releases
    the GIL; the plain-Python kernel holds it, and a thread would gain nothing), the
    process may run on two CPUs or more (``os.sched_getaffinity(0)``) and ``n_agents``
    is at least :data:`TWIN_THREAD_AGENTS`; else 1."""
    from ..twin_threads import requested_threads, two_cpus

    if requested is not None:
        return requested_threads(requested)
    if backend != "numba" or n_agents < TWIN_THREAD_AGENTS:
        return 1
    return 2 if two_cpus() else 1


def _run_beside_first_twin(setup, x0, run):
    """The run and the decision horizon's first twin at the same time, the twin in a
    worker thread: ``(result, twin)``, each what :func:`_run` returns sequentially.

    The set-up is complete before either starts (the CSR arrays, which the first run
    builds otherwise) and both only read it. The twin's ``x(0)`` depends on ``x0`` only
    (:func:`~consensus.distributed.horizon.first_twin_x0`); its log is reserved as the
    run's is (2^24 broadcasts at most, pages committed as they are written, grown in
    chunks), since the run's length is not known yet. ``max_wall_time`` is a deadline
    from the same start for both. Where the run raises (an interrupt), the twin is told
    to stop at its next chunk and joined."""
    import threading

    from .horizon import first_twin_x0

    if setup.csr is None:
        setup.csr = csr_arrays(setup.A)
    x1 = first_twin_x0(x0)
    wall = run["max_wall_time"]
    deadline = None if wall is None else time.perf_counter() + float(wall)
    stop = threading.Event()
    box = {}

    def work():
        try:
            t = time.perf_counter()
            out = _run(setup, x1, **{**run, "max_wall_time": None}, twin=1 << 24,
                       deadline=deadline, stop=stop)
            box["twin"] = out._replace(wall_time=time.perf_counter() - t)
        except BaseException as exc:      # handed to the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=work, name="etc-consensus first twin", daemon=True)
    worker.start()
    try:
        res = _run(setup, x0, **run)
    except BaseException:
        stop.set()                         # the twin ends after its current chunk
        raise
    finally:
        worker.join()
    if "error" in box:
        raise box["error"]
    return res, box["twin"]


def xi_dot(xi, x) -> float:
    """``xi^T x`` correctly rounded (``math.fsum`` of the products), the same on every
    machine: a BLAS ``ddot`` splits long vectors over its threads, so its last bits
    depended on how many CPUs the process may use (the reference of a 10^6-agent run
    was 0.0015925646368440778 on one CPU and 0.001592564636844109 on two)."""
    import math

    return math.fsum(np.multiply(xi, x).tolist())


class _Setup:
    """What a run needs besides ``x(0)``: the graph's arrays, the rule's resolved
    parameters and ``xi``, the kernel (shared by the decision horizon's twins)."""

    def __init__(self, graph, rule, A, resolved, K):
        m = graph.n_agents
        self.graph, self.rule, self.A, self.resolved, self.K = graph, rule, A, resolved, K
        self.be = "numba" if getattr(K, "USE_NUMBA", False) else "python"
        self.P = rule.kernel_params(resolved, m)
        self.xi = _xi(graph, A, m)
        self.eta0 = rule.eta_initial(resolved, m) if rule.dynamic else np.zeros(m)
        self.csr = None   # the CSR arrays of A and its transpose, from the first run
        # (before it when a twin runs beside it: csr_arrays)


class TwinRun(NamedTuple):
    """What :func:`consensus.distributed.horizon.measure_horizon` reads of a twin: its
    log (agents and times, the run's own arrays), ``T1``, its final time and status --
    the fields of the :class:`DistributedResult` :func:`simulate_distributed` would make
    from the twin's ``x(0)``, without building the rest (values, final state, message)."""

    broadcast_agents: np.ndarray
    broadcast_times: np.ndarray
    T1: float
    t_final: float
    status: str
    #: Seconds the twin took in its thread, beside the run (NaN otherwise).
    wall_time: float = float("nan")


def _run(setup, x0, *, t_end, tol, max_events, max_wall_time, zeno_patience, zeno_ratio,
         check_t1, ties, twin=None, deadline=None, stop=None):
    """One run of :func:`simulate_distributed` from ``x0`` (checked), without the check.

    ``twin``: a decision-horizon twin, the length its log is expected to reach (the
    run's): its log is reserved to that length (grown as any log is) rather than to
    ``2^24`` broadcasts, and only its :class:`TwinRun` is returned. ``deadline``: a
    ``time.perf_counter()`` past which it stops (status ``budget``), as
    ``max_wall_time`` after its start does; ``stop``: a ``threading.Event`` that ends it
    after the current chunk (status ``budget``). Both are checked between the kernel's
    chunks only, so neither changes a run they do not stop."""
    graph, rule, A, resolved, K, be = (setup.graph, setup.rule, setup.A, setup.resolved,
                                       setup.K, setup.be)
    simultaneous = ties == "simultaneous"
    m = graph.n_agents
    P, xi = setup.P, setup.xi
    reference = xi_dot(xi, x0)
    st = prepare_arrays(A, x0, reference, P, setup.eta0, csr=setup.csr)
    if setup.csr is None:
        setup.csr = st["csr"]
    h = float(rule.period or 0.0)
    kind = int(rule.kernel)
    d0 = float(np.sqrt(np.sum(st["S"][:, 0] ** 2)))
    d_max = divergence_bound(rule, resolved, d0, m)
    div2 = d_max * d_max
    if h > 0.0:
        zeno_patience = 1 << 62  # intervals are multiples of h: never Zeno
    t0 = time.perf_counter()
    c0 = time.thread_time()   # this thread's: a twin may run beside it
    K.init_schedule(kind, st["P"], h, st["S"], st["H"], st["indptr"], st["indices"],
                    st["data"], st["agg"])
    max_events = int(max_events)
    # the log is reserved up to 2^24 broadcasts at once (pages are only
    # committed as they are written), then doubled
    # (simultaneous: with room for one more step, at most m broadcasts, past a chunk's end)
    chunk = max(1000, min(1_000_000, 20 * m)) if be == "numba" else 2000
    room = m if simultaneous else 0
    cap = min(max_events, max(1 << 24 if twin is None else int(twin), chunk + room))
    log_a = np.empty(cap, dtype=np.int64)
    log_t = np.empty(cap)
    log_v = np.empty(cap)
    log_s = np.empty(cap, dtype=np.int32)
    scal = np.array([0.0, np.nan, np.nan, 0.0, -1.0, -np.inf])
    out_i = np.zeros(2, dtype=np.int64)
    if simultaneous:
        nodes, due = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
        mark = np.full(m, -1, dtype=np.int64)
    else:
        nodes = due = mark = np.zeros(1, dtype=np.int64)
    nlog = 0
    status = None
    while True:
        need = min(max_events, nlog + chunk + room)
        if cap < need:
            cap = min(max_events, max(need, cap * 2))
            log_a, log_t, log_v, log_s = (np.resize(log_a, cap), np.resize(log_t, cap),
                                          np.resize(log_v, cap), np.resize(log_s, cap))
        n_stop = min(cap, max_events, nlog + chunk)
        code = K.run_chunk(kind, st["P"], h, st["S"], st["H"], st["indptr"], st["indices"],
                           st["data"], st["rptr"], st["rind"], st["rdata"], log_a, log_t, log_v,
                           log_s, nlog, n_stop, min(cap, max_events), float(t_end),
                           float(tol) ** 2, bool(check_t1), st["Z"], int(zeno_patience),
                           float(zeno_ratio), st["agg"], scal, out_i, float(div2),
                           simultaneous, nodes, due, mark)
        nlog = int(out_i[0])
        if code == 5:  # chunk done
            if nlog >= max_events:
                status = "max_events"
                break
            if max_wall_time is not None and time.perf_counter() - t0 > max_wall_time:
                status = "budget"
                break
            if (deadline is not None and time.perf_counter() > deadline) or (
                    stop is not None and stop.is_set()):
                status = "budget"
                break
            continue
        status = STATUS[int(code)]
        break
    wall = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    tnow = float(scal[0])
    T1 = float(scal[1])
    if status == "converged":
        t_fin = T1
    elif status == "diverged":
        T1 = float("nan")
        t_fin = tnow
    elif status in ("t_end", "quiet"):
        t_fin = float(t_end)
    else:
        t_fin = tnow
    if twin is not None:
        return TwinRun(log_a[:nlog], log_t[:nlog], T1, t_fin, status)
    S = st["S"]
    y_fin = S[:, 0] + S[:, 1] * (t_fin - S[:, 2])
    zeno_agent = int(out_i[1]) if status == "zeno" else None
    msg = _message(status, T1, tol, t_fin, nlog, zeno_agent, float(scal[2]))
    if status == "diverged":
        msg = _diverged_message(graph, A, h, d0, float(np.sqrt(np.sum(y_fin ** 2))), d_max,
                                t_fin, nlog)
    res = DistributedResult(
        graph=graph, rule=rule, params=resolved, x0=x0, reference=reference, xi=xi,
        broadcast_agents=log_a[:nlog].copy(), broadcast_times=log_t[:nlog].copy(),
        broadcast_values=log_v[:nlog] + reference, x_final=y_fin + reference, t_final=t_fin,
        status=status, message=msg, T1=T1, tol=float(tol), wall_time=wall, backend=be,
        zeno_agent=zeno_agent, zeno_time=float(scal[2]) if status == "zeno" else float("nan"),
        extras={"cpu_time": cpu}, broadcast_steps=log_s[:nlog].copy(),
        ties=ties)
    return res


def _xi(graph, A, m):
    """Left null vector of ``L`` (sum 1): the mean for symmetric graphs."""
    if getattr(graph, "symmetric", None) is True:
        return np.full(m, 1.0 / m)
    d = A - A.T
    if d.nnz == 0 or float(abs(d).max()) == 0.0:
        return np.full(m, 1.0 / m)
    return np.asarray(graph.diagnostics.xi, dtype=float)


def _diverged_message(graph, A, h, d0, d_fin, d_max, t_fin, n):
    """Names the growth of ``||x - c 1||`` and, on sampled runs, the period's stability bound."""
    msg = (f"the disagreement ||x - c 1|| grew from {d0:.4g} at t = 0 to {d_fin:.4g} by t = "
           f"{t_fin:.6g} (past the divergence bound {d_max:.4g}) after {n} broadcasts: "
           "the run is not consensus")
    if h > 0.0:
        from .admissible import sampled_period_bound

        hb = sampled_period_bound(graph, A)
        if hb.get("stable") is not None:
            why = (f"h = {h:g} exceeds {hb['stable']:.4g} = {hb['stable_text']}, beyond which "
                   "x <- (I - h L) x diverges" if h >= hb["stable"] else
                   f"h = {h:g} is below {hb['stable']:.4g} = {hb['stable_text']}")
        else:
            why = (f"h = {h:g}; 1/max_i d_i = {hb['nonnegative']:.4g} keeps I - h L "
                   "non-negative (sampled update stable)")
        msg += f"; the sampling period is the likely cause ({why})"
    return msg


def _message(status, T1, tol, t_fin, n, agent, tz):
    if status == "converged":
        return f"||x - c 1|| <= {tol:g} at T1 = {T1:.6g} after {n} broadcasts"
    if status == "zeno":
        return (f"Zeno: broadcast times of agent {agent} accumulate (estimated "
                f"accumulation point t* = {tz:.12g}) after {n} broadcasts")
    if status == "t_end":
        return f"reached t_end = {t_fin:g} after {n} broadcasts"
    if status == "quiet":
        return f"no agent broadcasts again after {n} broadcasts (state frozen or settled)"
    if status == "budget":
        return f"wall-time budget exhausted at t = {t_fin:g} after {n} broadcasts"
    return f"stopped after max_events = {n} broadcasts at t = {t_fin:g}"
