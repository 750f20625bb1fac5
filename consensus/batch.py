"""Vectorised Monte Carlo: many runs of one rule on one graph, advanced together.

:func:`simulate_batch` is the event loop of :func:`consensus.simulate` run for
``R`` initial states at once. The states are one array of shape ``(R, m)``;
each run keeps its own event times, its own consensus value
``nu_r = xi^T x0_r``, its own round-off floor, its own ``T1`` and status, and
leaves the batch when it stops. One iteration costs a handful of numpy calls
on ``(R, m)`` arrays (one product with ``L`` and with the block-diagonal part
``L_block``, per-SCC sums as one product with the SCC indicator matrix, and
the closed-form first crossing :func:`consensus.roots.first_crossing`, which
broadcasts), so the Python overhead of an event is paid once for all runs.
There is no time grid: every interval is the same closed-form root as in the
scalar rules.

The per-SCC quadratic forms are those of the rule modules
(:func:`consensus.rules.base.block_forms`, ``error_norm``, ``lyapunov``,
``simple``, ``periodic``, ``band``, ``dimarogonas``), written here across
runs with the same operations in the same order, so that a batch gives the
scalar engine's metrics run by run (tests/test_batch.py checks every
event-based rule on both examples). The rule objects are only asked for
their constants (:meth:`Rule.prepare`), never edited.

``rule`` may also be a sequence of rules with one id, one per run (for
example one ``gamma`` per run): a whole gamma sweep is then one batch.

Continuous control has no events: :func:`simulate_batch` propagates all its
runs together on one grid (``_continuous_batch``). A rule of a family with no
batched form (a rule registered later, say) runs through the scalar
:func:`consensus.simulate`, run by run (``_scalar_batch``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.sparse as sp

from .errors import ParameterError
from .graph import Graph
from .roots import first_crossing
from .rules import Rule, make_rule
from .rules.base import DISAGREEMENT_FLOOR
from .rules import dimarogonas, error_norm, lyapunov
from .rules.monitor import quadratic_through

__all__ = ["simulate_batch", "BatchResult", "BATCHED_FAMILIES", "is_batched"]

#: Rule families whose event loop runs vectorised across runs (continuous control,
#: which has no events, is propagated for all runs at once by ``_continuous_batch``).
BATCHED_FAMILIES = ("error_norm", "lyapunov", "simple", "periodic", "band", "dimarogonas",
                    "continuous")

_METRIC_COLUMNS = ("n_events", "min_interval", "mean_interval", "max_interval", "T1",
                   "status", "consensus_value")


def is_batched(rule) -> bool:
    """Whether :func:`simulate_batch` advances ``rule`` vectorised across runs."""
    return rule.family in BATCHED_FAMILIES


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-run metrics of a batch (the columns of :class:`consensus.result.Metrics`).

    ``n_events`` counts the instants ``t_k <= T1`` with ``t = 0`` included
    (all instants when ``T1`` was not reached); the intervals are the gaps
    between those instants (NaN with fewer than two). ``n_events_total``
    counts every instant of the run, ``t_final``/``x_final`` are where it
    stopped and ``status`` why (see :data:`consensus.result.STATUSES`).
    """

    rules: tuple
    x0: np.ndarray
    consensus_value: np.ndarray
    n_events: np.ndarray
    n_events_total: np.ndarray
    min_interval: np.ndarray
    mean_interval: np.ndarray
    max_interval: np.ndarray
    T1: np.ndarray
    status: np.ndarray
    t_final: np.ndarray
    x_final: np.ndarray | None
    wall_time: float
    iterations: int = 0

    @property
    def runs(self) -> int:
        return len(self.x0)

    @property
    def rule(self):
        """The rule of the first run (all runs share its id)."""
        return self.rules[0]

    def metrics_rows(self) -> list[dict]:
        """One dict per run with the columns of ``monte_carlo``'s table."""
        cols = {
            "n_events": self.n_events.tolist(),
            "min_interval": self.min_interval.tolist(),
            "mean_interval": self.mean_interval.tolist(),
            "max_interval": self.max_interval.tolist(),
            "T1": self.T1.tolist(),
            "status": self.status.tolist(),
            "consensus_value": self.consensus_value.tolist(),
        }
        return [dict(zip(_METRIC_COLUMNS, vals)) for vals in zip(*(cols[c] for c in _METRIC_COLUMNS))]

    def to_pandas(self) -> pd.DataFrame:
        df = pd.DataFrame({c: getattr(self, c) for c in _METRIC_COLUMNS})
        df.insert(0, "run", np.arange(len(df)))
        return df


# --------------------------------------------------------------------------- helpers
def _times(M, X):
    """``(M @ X.T).T`` for a dense or sparse ``M`` and a batch ``X`` of shape ``(r, m)``."""
    if sp.issparse(M):
        return np.ascontiguousarray((M @ X.T).T)
    return X @ M.T


def _rowdot(a, b):
    return np.einsum("ij,ij->i", a, b)


class _Blocks:
    """Per-SCC sums and max-abs across a batch, shape ``(r, m) -> (r, K)``."""

    def __init__(self, state):
        self.K = state.n_blocks
        block_of = state.block_of
        m = len(block_of)
        self.active = np.asarray(state.active_blocks, dtype=bool)
        if self.K == 1:
            self.S = None
        elif m * self.K <= 4_000_000:
            S = np.zeros((m, self.K))
            S[np.arange(m), block_of] = 1.0
            self.S = S
        else:
            self.S = sp.csr_matrix((np.ones(m), (np.arange(m), block_of)), shape=(m, self.K))
        order = np.argsort(block_of, kind="stable")
        self.order = order
        self.starts = np.searchsorted(block_of[order], np.arange(self.K))

    def sum(self, V):
        if self.S is None:
            return V.sum(axis=1, keepdims=True)
        if sp.issparse(self.S):
            return np.asarray(self.S.T @ V.T).T
        return V @ self.S

    def max_abs(self, V):
        if self.K == 1:
            return np.abs(V).max(axis=1, keepdims=True)
        return np.maximum.reduceat(np.abs(V[:, self.order]), self.starts, axis=1)

    def settled(self, E, floor):
        """SCCs whose disagreement is below the run's round-off floor, shape ``(r, K)``."""
        if E.shape[1] == 0:
            return np.ones((len(E), self.K), dtype=bool)
        return (self.max_abs(E) <= floor[:, None]) | ~self.active[None, :]


def _min_crossing(A, B, C, skip):
    """Row-wise ``min_k`` of the first crossings, ignoring ``skip`` (last axis = SCCs)."""
    s = first_crossing(A, B, C)
    s = np.where(skip, np.inf, s)
    s = s.reshape(len(s), -1)
    return s.min(axis=1) if s.shape[1] else np.full(len(s), np.inf)


# --------------------------------------------------------------------------- the rules, batched
class _Kernel:
    """The batched ``next_interval`` of one rule family, with per-run constants.

    ``cols`` selects the runs still in the batch (indices into the per-run
    constant arrays).
    """

    def __init__(self, rule, rules, graph, states, run_of_rule):
        state = states[0]
        self.rule = rule
        self.graph = graph
        self.state = state
        self.lap = graph.laplacian
        self.LB = state.L_block
        self.xi = np.asarray(state.xi_local, dtype=float)
        self.blocks = _Blocks(state)
        d = state.diagnostics
        self.h = 1.0 / max(d.max_in_degree, 1e-300)
        self.gamma = np.array([r.gamma for r in rules])[run_of_rule]
        self.family = rule.family
        self.id = rule.id
        self.monitoring = bool(getattr(rule, "monitoring", False))
        K = state.n_blocks
        if self.family == "error_norm":
            # psi^k of each rule, from its own prepare (ErrorNormRule._prepare)
            psi = np.array([np.broadcast_to(st.params, (K,)) for st in states], dtype=float)
            self.psi = psi[run_of_rule]
        elif self.family in ("periodic", "band"):
            # the fixed interval each rule's prepare validated and computed
            self.constant = np.array([st.constant for st in states], dtype=float)[run_of_rule]
        elif self.family == "dimarogonas":
            self.norm_L = float(state.constant)

    # -- shared forms, as consensus.rules.base.block_forms
    def _forms(self, X, U, nu, floor):
        e = X - nu[:, None]
        Le = _times(self.LB, e)
        Lu = _times(self.LB, U)
        xi = self.xi
        bs = self.blocks.sum
        uQu = bs(U * xi * Lu)
        eQe = bs(e * xi * Le)
        eGu = bs(e * xi * Lu)
        uGe = bs(U * xi * Le)
        uu = bs(U * U)
        return uu, uQu, 0.5 * (eGu + uGe), eQe, eGu, self.blocks.settled(e, floor)

    def _monitored(self, violation, X, U, cols, nu):
        h = self.h
        p = [violation(X + s * U, X, cols, nu) for s in (0.0, h, 2.0 * h)]
        return quadratic_through(*p, h)

    def _viol_error_norm(self, xt, xk, cols, nu):
        e = xt - nu[:, None]
        d = xk - xt
        q3 = self.blocks.sum(e * self.xi * _times(self.LB, e))
        return self.blocks.sum(d * d) + self.psi[cols] * q3

    def _viol_lyapunov(self, xt, xk, cols, nu):
        g = self.gamma[cols][:, None]
        e = xt - nu[:, None]
        lhs = self.blocks.sum(e * self.xi * _times(self.LB, xk - xt))
        q3 = self.blocks.sum(e * self.xi * _times(self.LB, e))
        return np.stack([lhs + g * q3, -lhs + g * q3], axis=1)

    def next_interval(self, X, U, cols, nu, floor):
        fam = self.family
        r = len(X)
        if fam == "error_norm":
            if self.monitoring:
                A, B, C = self._monitored(self._viol_error_norm, X, U, cols, nu)
                settled = self.blocks.settled(X - nu[:, None], floor)
            else:
                uu, uQu, uQe, eQe, _, settled = self._forms(X, U, nu, floor)
                A, B, C = error_norm.quadratic(uu, uQu, uQe, eQe, self.psi[cols])
            return _min_crossing(A, B, C, settled)
        if fam == "lyapunov":
            g = self.gamma[cols][:, None]
            if self.monitoring:
                A, B, C = self._monitored(self._viol_lyapunov, X, U, cols, nu)
                settled = self.blocks.settled(X - nu[:, None], floor)
            else:
                _, uQu, uQe, eQe, eGu, settled = self._forms(X, U, nu, floor)
                A, B, C = lyapunov.quadratics(uQu, uQe, eQe, eGu, g, axis=1)
            return _min_crossing(A, B, C, np.broadcast_to(settled[:, None, :], A.shape))
        if fam == "simple":
            e = X - nu[:, None]
            settled = self.blocks.settled(e, floor)
            g = self.gamma[cols]
            if self.id == "cor4":
                # as Corollary4.next_interval: on e = x - nu 1, with L e (L symmetric)
                Le = _times(self.lap, e)
                den = _rowdot(Le, Le)
                num = -_rowdot(e, Le)
                with np.errstate(divide="ignore", invalid="ignore"):
                    tau = g * num / den
                return np.where((den <= 0) | settled.all(axis=1), np.inf, tau)
            Le = _times(self.LB, e)
            num = -self.blocks.sum(e * self.xi * Le)
            den = self.blocks.sum(self.xi * Le * Le)
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = np.where(den > 0, num / den, np.inf)
            tau = np.where(settled, np.inf, tau)
            return g * np.min(tau, axis=1)
        if fam in ("periodic", "band"):
            return self.constant[cols].copy()
        if fam == "dimarogonas":
            settled_all = self.blocks.settled(X - nu[:, None], floor).all(axis=1)
            sig = self.gamma[cols]
            nl = self.norm_L
            if self.id == "dimarogonas":
                h = self.h
                p = []
                for s in (0.0, h, 2 * h):
                    xt = X + s * U
                    err = X - xt
                    Lxt = _times(self.lap, xt)
                    p.append(_rowdot(err, err) - sig * sig * _rowdot(Lxt, Lxt) / (nl * nl))
                tau = first_crossing(*quadratic_through(*p, h))
            else:
                Lu = _times(self.lap, U)
                tau = dimarogonas.self_triggered_time(_rowdot(U, U), _rowdot(U, Lu), _rowdot(Lu, Lu),
                                                      sig ** 2, nl ** 2)
            return np.where(settled_all, np.inf, np.asarray(tau, dtype=float).reshape(r))
        raise ParameterError(f"rule: {self.id} ({fam}) has no batched form")


def _ball_entry(E, U, tol2):
    """Row-wise first ``s >= 0`` with ``||e + s u||^2 <= tol^2`` (``inf`` if none).

    As the scalar engine: solved around the closest point ``s* = -e.u/||u||^2``,
    so no digits are lost to ``||e||^2 - tol^2`` when ``||e|| >> tol``.
    """
    ee = _rowdot(E, E)
    uu = _rowdot(U, U)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_star = -_rowdot(E, U) / uu
        W = E + np.where(np.isfinite(s_star), s_star, 0.0)[:, None] * U
        r2 = _rowdot(W, W)
        s = np.maximum(0.0, s_star - np.sqrt((tol2 - r2) / uu))
    s = np.where((uu == 0.0) | ~(s_star > 0.0) | (r2 > tol2), np.inf, s)
    return np.where(ee <= tol2, 0.0, s)


# --------------------------------------------------------------------------- the loop
def _as_rules(rule, runs, rule_params):
    if isinstance(rule, str):
        return [make_rule(rule, **rule_params)] * runs
    if rule_params:
        raise ParameterError(f"{next(iter(rule_params))}: give parameters to the rule object, "
                             "not to simulate_batch()")
    if isinstance(rule, Rule):
        return [rule] * runs
    rules = list(rule)
    if len(rules) != runs:
        raise ParameterError(f"rule: got {len(rules)} rules for {runs} runs; give one, or one per run")
    if not all(isinstance(r, Rule) for r in rules):
        raise ParameterError("rule: a sequence of rules must hold Rule objects")
    if len({r.id for r in rules}) != 1:
        raise ParameterError("rule: all runs of a batch must use the same rule id")
    return rules


def simulate_batch(
    graph: Graph,
    rule,
    X0,
    t_end: float = 50.0,
    tol: float = 1e-4,
    max_events: int = 100_000,
    *,
    margin: float = 0.0,
    zeno_floor: float | None = None,
    zeno_patience: int = 25,
    max_wall_time: float | None = None,
    keep_final: bool = True,
    **rule_params,
) -> BatchResult:
    """Simulate ``R`` runs of one rule on one graph at once, exactly.

    Parameters
    ----------
    graph : Graph
    rule : Rule, str, or sequence of Rule
        A rule, a rule id (then ``rule_params`` build it), or one rule per
        run, all with one id (e.g. a gamma per run).
    X0 : array_like, shape (R, m)
        One initial state per run.
    t_end, tol, max_events, margin, zeno_floor, zeno_patience
        As in :func:`consensus.simulate`, per run.
    max_wall_time : float, optional
        Budget for the whole batch; runs still going get status ``"budget"``.
    keep_final : bool
        Keep ``x_final`` (shape ``(R, m)``); set False for huge batches.

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> from consensus.presets import example1, EXAMPLE1_X0
    >>> b = simulate_batch(example1(), "thm9", [EXAMPLE1_X0, EXAMPLE1_X0], gamma=0.9)
    >>> b.status.tolist(), round(float(b.consensus_value[0]), 4)
    (['converged', 'converged'], 1.6304)
    """
    from .simulate import check_run_params, check_x0, simulate

    if not isinstance(graph, Graph):
        raise ParameterError(f"graph: expected a consensus Graph, got {type(graph).__name__}")
    m = graph.n_agents
    X0 = np.asarray(X0, dtype=float)
    if X0.ndim == 1:
        X0 = X0[None, :]
    if X0.ndim != 2 or X0.shape[1] != m:
        raise ParameterError(f"X0: expected shape (runs, {m}), got {X0.shape}")
    for row in X0:
        check_x0(row, m)
    R = len(X0)
    rules = _as_rules(rule, R, rule_params)
    t_end, tol, margin, max_events, zeno_patience, max_wall_time = check_run_params(
        t_end, tol, margin, max_events, zeno_patience, max_wall_time)
    start = time.perf_counter()
    # distinct rule objects, each prepared once (validation and constants)
    uniq, run_of_rule, seen = [], np.empty(R, dtype=int), {}
    for i, r in enumerate(rules):
        key = id(r)
        if key not in seen:
            seen[key] = len(uniq)
            uniq.append(r)
        run_of_rule[i] = seen[key]
    if R == 0:
        return _empty(uniq, X0, start)
    states = [r.prepare(graph, X0[0]) for r in uniq]
    rule0 = uniq[0]
    if rule0.mode == "continuous":
        return _continuous_batch(graph, rules, X0, start, keep_final, t_end, tol, margin)
    if not is_batched(rule0):
        return _scalar_batch(graph, rules, X0, start, keep_final, simulate,
                             dict(t_end=t_end, tol=tol, max_events=max_events, margin=margin,
                                  zeno_floor=zeno_floor, zeno_patience=zeno_patience,
                                  max_wall_time=max_wall_time))
    state = states[0]
    d = graph.diagnostics
    kern = _Kernel(rule0, uniq, graph, states, run_of_rule)

    # per-run constants, as consensus.rules.base.base_state
    if d.has_spanning_tree:
        nu_all = X0 @ d.xi
        has_nu = True
    else:
        nu_all = np.full(R, np.nan)
        has_nu = False
    scale = np.max(np.abs(X0), axis=1) if m else np.zeros(R)
    if has_nu:
        scale = np.maximum(scale, np.abs(nu_all))
    floor_all = DISAGREEMENT_FLOOR * np.maximum(scale, np.finfo(float).tiny)
    if zeno_floor is None:
        zeno_floor = 1e-12 / max(d.max_in_degree, 1e-300)
    lap = graph.laplacian
    tol2 = tol * tol

    # outputs
    out_T1 = np.full(R, np.nan)
    out_status = np.empty(R, dtype=object)
    out_tfin = np.empty(R)
    out_xfin = np.empty((R, m)) if keep_final else None
    out_nev = np.empty(R, dtype=np.int64)
    out_ntot = np.empty(R, dtype=np.int64)
    out_min = np.empty(R)
    out_max = np.empty(R)
    out_sum = np.empty(R)

    # working set: the runs still going
    ids = np.arange(R)
    X = X0.copy()
    t = np.zeros(R)
    nu = nu_all.copy()
    floor = floor_all.copy()
    T1 = np.full(R, np.nan)
    stop_at = np.full(R, t_end)
    n_tot = np.ones(R, dtype=np.int64)      # instants so far, t = 0 included
    n_up = np.ones(R, dtype=np.int64)       # instants <= T1 (or all while T1 is unknown)
    g_min = np.full(R, np.inf)
    g_max = np.full(R, -np.inf)
    g_sum = np.zeros(R)
    tiny = np.zeros(R, dtype=np.int64)
    if has_nu:
        e0 = X0 - nu[:, None]
        at0 = _rowdot(e0, e0) <= tol2
        T1[at0] = 0.0
        stop_at[at0] = np.minimum(stop_at[at0], margin)

    def finish(mask, t_fin, x_fin, status):
        sel = ids[mask]
        out_T1[sel] = T1[mask]
        out_status[sel] = status
        out_tfin[sel] = t_fin
        if keep_final:
            out_xfin[sel] = x_fin
        out_nev[sel] = n_up[mask]
        out_ntot[sel] = n_tot[mask]
        out_min[sel] = g_min[mask]
        out_max[sel] = g_max[mask]
        out_sum[sel] = g_sum[mask]

    iterations = 0
    while len(ids):
        iterations += 1
        U = _times(lap, X)
        gone = np.zeros(len(ids), dtype=bool)
        # consensus already met at this instant
        now = stop_at <= t
        if now.any():
            conv = np.isfinite(T1)
            finish(now & conv, t[now & conv], X[now & conv], "converged")
            finish(now & ~conv, t[now & ~conv], X[now & ~conv], "t_end")
            gone |= now
        tau = kern.next_interval(X, U, ids, nu, floor)
        tau = np.where(tau >= 0, tau, 0.0)  # NaN -> 0
        if has_nu:
            look = ~np.isfinite(T1) & ~gone
            if look.any():
                e = X[look] - nu[look, None]
                Ul = U[look]
                s1 = _ball_entry(e, Ul, tol2)
                hit = s1 <= np.minimum(tau[look], stop_at[look] - t[look])
                if hit.any():
                    w = np.flatnonzero(look)[hit]
                    T1[w] = t[w] + s1[hit]
                    stop_at[w] = np.minimum(stop_at[w], T1[w] + margin)
        end = (t + tau >= stop_at) & ~gone
        if end.any():
            xe = X[end] + (stop_at[end] - t[end])[:, None] * U[end]
            conv = np.isfinite(T1[end])
            settled = ~conv & np.isinf(tau[end]) & has_nu
            status = np.where(conv, "converged", np.where(settled, "settled", "t_end"))
            for st in ("converged", "settled", "t_end"):
                sub = status == st
                if sub.any():
                    msk = np.zeros(len(ids), dtype=bool)
                    msk[np.flatnonzero(end)[sub]] = True
                    finish(msk, stop_at[msk], xe[sub], st)
            gone |= end
        go = ~gone
        # advance the rest by one event
        tg = t[go]
        t_new = tg + tau[go]
        X[go] = X[go] + tau[go, None] * U[go]
        gap = t_new - tg
        t[go] = t_new
        n_tot[go] += 1
        counts = go.copy()
        counts[go] = ~np.isfinite(T1[go]) | (t_new <= T1[go])
        n_up[counts] += 1
        g_min[counts] = np.minimum(g_min[counts], gap[counts[go]])
        g_max[counts] = np.maximum(g_max[counts], gap[counts[go]])
        g_sum[counts] += gap[counts[go]]
        tiny[go] = np.where(tau[go] <= zeno_floor, tiny[go] + 1, 0)
        zeno = go & (tiny >= zeno_patience)
        if zeno.any():
            finish(zeno, t[zeno], X[zeno], "zeno")
            gone |= zeno
        capped = go & ~zeno & (n_tot >= max_events)
        if capped.any():
            finish(capped, t[capped], X[capped], "max_events")
            gone |= capped
        if max_wall_time is not None and time.perf_counter() - start > max_wall_time:
            rest = ~gone
            finish(rest, t[rest], X[rest], "budget")
            gone |= rest
        if gone.any():
            keep = ~gone
            ids, X, t, nu, floor, T1, stop_at = (ids[keep], X[keep], t[keep], nu[keep], floor[keep],
                                                 T1[keep], stop_at[keep])
            n_tot, n_up, g_min, g_max, g_sum, tiny = (n_tot[keep], n_up[keep], g_min[keep],
                                                      g_max[keep], g_sum[keep], tiny[keep])

    has_gap = out_nev >= 2
    mn = np.where(has_gap, out_min, np.nan)
    mx = np.where(has_gap, out_max, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        me = np.where(has_gap, out_sum / (out_nev - 1), np.nan)
    return BatchResult(tuple(rules), X0, nu_all, out_nev, out_ntot, mn, me, mx, out_T1,
                       out_status.astype(str), out_tfin, out_xfin,
                       time.perf_counter() - start, iterations)


def _empty(rules, X0, start):
    z = np.zeros(0)
    return BatchResult(tuple(rules), X0, z, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                       z, z, z, z, np.zeros(0, dtype=str), z, X0.copy(), time.perf_counter() - start)


def _continuous_batch(graph, rules, X0, start, keep_final, t_end, tol, margin):
    """Continuous control (no events): every run propagated at once, ``T1`` per run."""
    from .simulate import continuous_T1

    d = graph.diagnostics
    nu = X0 @ d.xi if d.has_spanning_tree else np.full(len(X0), np.nan)
    T1 = continuous_T1(graph.laplacian, X0, nu, tol, t_end)
    reached = np.isfinite(T1)
    # as the scalar path: stop at T1 (+ margin), never at exactly 0
    t_final = np.where(reached, np.maximum(np.minimum(t_end, T1 + margin), 1e-12), t_end)
    x_final = None
    if keep_final:
        from .simulate import _expm_apply

        x_final = np.array([_expm_apply(graph.laplacian, tf, x0) for tf, x0 in zip(t_final, X0)])
    nan = np.full(len(X0), np.nan)
    zeros = np.zeros(len(X0), dtype=np.int64)
    return BatchResult(tuple(rules), X0, nu, zeros, zeros.copy(), nan, nan.copy(), nan.copy(), T1,
                       np.where(reached, "converged", "t_end"), t_final, x_final,
                       time.perf_counter() - start, 0)


def _scalar_batch(graph, rules, X0, start, keep_final, simulate, kwargs):
    """Rules of a family with no batched form: the scalar engine, run by run."""
    res = [simulate(graph, r, x0, **kwargs) for r, x0 in zip(rules, X0)]
    ms = [r.metrics for r in res]
    return BatchResult(
        tuple(rules), X0, np.array([m.consensus_value for m in ms]),
        np.array([m.n_events for m in ms], dtype=np.int64),
        np.array([r.n_events_total for r in res], dtype=np.int64),
        np.array([m.min_interval for m in ms]), np.array([m.mean_interval for m in ms]),
        np.array([m.max_interval for m in ms]), np.array([m.T1 for m in ms]),
        np.array([r.status for r in res]), np.array([r.t_final for r in res]),
        np.array([r.x_final for r in res]) if keep_final else None,
        time.perf_counter() - start, 0,
    )
