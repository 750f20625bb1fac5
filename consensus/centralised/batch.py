"""Vectorised Monte Carlo: many runs of one rule on one graph, advanced together.

:func:`simulate_batch` runs the one event loop of the package,
:func:`consensus.centralised.event_loop.run_events`, for ``R`` initial states at once. The
states are one array of shape ``(R, m)``; each run keeps its own event
times, its own consensus value ``nu_r = xi^T x0_r``, its own ``T1`` and
status, and leaves the batch when it stops. The rules' batched
:meth:`~consensus.centralised.rules.base.Rule.intervals` are the very formulas
:func:`consensus.simulate` uses (a single run is a batch of one), so the
Python overhead of an event is paid once for all runs and there is no second
copy of any rule or of the stopping logic.

``rule`` may also be a sequence of rules with one id, one per run (for
example one ``gamma`` per run): a whole gamma sweep is then one batch.

Continuous control has no events: :func:`simulate_batch` propagates all its
runs together on one grid (``_continuous_batch``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..network.graph import Graph
from .rules import Rule, make_rule
from .event_loop import run_events

__all__ = ["simulate_batch", "BatchResult"]

if TYPE_CHECKING:  # to_pandas() only: a batch's work needs no pandas
    import pandas as pd

_METRIC_COLUMNS = ("n_events", "min_interval", "mean_interval", "max_interval", "T1",
                   "status", "consensus_value")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-run metrics of a batch (the columns of :class:`consensus.centralised.result.Metrics`).

    ``n_events`` counts the instants ``t_k <= T1`` with ``t = 0`` included
    (all instants when ``T1`` was not reached); the intervals are the gaps
    between those instants (NaN with fewer than two). ``n_events_total``
    counts every instant of the run, ``t_final``/``x_final`` are where it
    stopped and ``status`` why (see :data:`consensus.centralised.result.STATUSES`).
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
        import pandas as pd

        df = pd.DataFrame({c: getattr(self, c) for c in _METRIC_COLUMNS})
        df.insert(0, "run", np.arange(len(df)))
        return df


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
    >>> from consensus.network.presets import example1, EXAMPLE1_X0
    >>> b = simulate_batch(example1(), "thm9", [EXAMPLE1_X0, EXAMPLE1_X0], gamma=0.9)
    >>> b.status.tolist(), round(float(b.consensus_value[0]), 4)
    (['converged', 'converged'], 1.6304)
    """
    from .simulate import _single_thread_blas, check_run_params, check_x0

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
    d = graph.diagnostics
    if zeno_floor is None:
        zeno_floor = 1e-12 / max(d.max_in_degree, 1e-300)
    with _single_thread_blas(m):
        runs = run_events(graph, uniq, states, run_of_rule, X0, t_end=t_end, tol=tol, margin=margin,
                          max_events=max_events, zeno_floor=zeno_floor, zeno_patience=zeno_patience,
                          max_wall_time=max_wall_time, keep_final=keep_final)
    nu_all = X0 @ d.xi if d.has_spanning_tree else np.full(R, np.nan)
    nev = runs.n_events
    has_gap = nev >= 2
    mn = np.where(has_gap, runs.min_interval, np.nan)
    mx = np.where(has_gap, runs.max_interval, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        me = np.where(has_gap, runs.sum_interval / (nev - 1), np.nan)
    return BatchResult(tuple(rules), X0, nu_all, nev, runs.n_events_total, mn, me, mx, runs.T1,
                       runs.status, runs.t_final, runs.x_final,
                       time.perf_counter() - start, runs.iterations)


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
