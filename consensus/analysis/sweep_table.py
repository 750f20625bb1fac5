"""A sweep's table: per swept value, how many runs reached ``T1``, how fast, at what cost.

One table for both kinds of rule. A centralised rule sweeps ``gamma``; a
per-agent rule (:mod:`consensus.distributed.rules`) one of its own parameters
(:mod:`consensus.analysis.parameter_sweep`). Either way every value runs from
the *same* ``runs`` initial states, ``x(0) ~ U[-5, 5]^m`` drawn with ``seed``
(:func:`~consensus.analysis.experiments.initial_states`: run 1 is the ``x(0)``
of ``simulate --seed SEED``; the dashboard's Sweep tab and ``gamma_sweep``
draw the same ones), and the work is numbered in (value, run) pairs, value by
value, as :func:`~consensus.analysis.experiments.sweep_pairs` and
:func:`~consensus.analysis.parameter_sweep.sweep_runs` number it. Any
consecutive chunks of pairs, run anywhere (:func:`run_pairs`), give the same
table, to the last bit: the pairs run in fixed *blocks* (:func:`block_size`, a function
of the graph's size only), each block one batch of the centralised engine wherever it
runs. (A run's last bits do depend on its batch: the engine's matrix products and
norms round differently for other batch shapes, about one ulp of an instant; so a
table with another blocking, ``gamma_sweep``'s single batch for one, agrees to
round-off, not bit for bit.) A per-agent run is always its own call of the engine.

The counts are named by what they count (the package's convention):

* ``instants_to_T1`` -- a centralised run's triggering instants up to ``T1``,
  ``t = 0`` included (``Metrics.n_events``; the events *after* ``t = 0`` are one fewer);
* ``broadcasts_to_T1`` -- a per-agent run's broadcasts up to ``T1``, the ``m``
  initial broadcasts at ``t = 0`` included (the Compare table's count).

Their means and standard errors, and those of ``T1``, are over the runs that
reached ``T1`` (``converged``); the others would be counted to ``t_end``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

__all__ = ["SweepSpec", "sweep_spec", "block_size", "run_pairs", "table_rows", "columns",
           "sweep_table", "BLOCK_AGENT_RUNS", "MAX_BLOCK"]

#: Agent-runs in one block of the centralised engine (:func:`block_size`): enough that the
#: Python of each instant is paid for many runs at once on a small graph.
BLOCK_AGENT_RUNS = 4096
#: Largest block (pairs).
MAX_BLOCK = 1024

#: The status counted as ``diverged``: a centralised state that stopped being finite,
#: a per-agent disagreement that grew without bound.
_DIVERGED = ("overflow", "diverged")


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs (checked by :func:`sweep_spec`; plain data, so it travels to workers).

    ``parameter`` is ``"gamma"`` for a centralised rule; ``fixed`` the rule's other
    parameters (``a`` for a centralised rule, ``sigma``, ``c0``, ... for a per-agent one).
    """

    rule: str
    parameter: str
    values: tuple
    runs: int
    seed: int
    per_agent: bool
    t_end: float = 50.0
    tol: float = 1e-4
    max_events: int = 100_000
    fixed: dict = field(default_factory=dict)

    @property
    def total(self) -> int:
        """(value, run) pairs in the sweep."""
        return len(self.values) * self.runs

    @property
    def count(self) -> str:
        """The name of the count column's stem (``instants_to_T1`` or ``broadcasts_to_T1``)."""
        return "broadcasts_to_T1" if self.per_agent else "instants_to_T1"

    def x0s(self, n_agents: int) -> np.ndarray:
        """The ``runs`` initial states, shape ``(runs, m)``."""
        from .experiments import initial_states

        return initial_states(n_agents, self.runs, self.seed)

    def x0s_for(self, n_agents: int, start: int, stop: int) -> np.ndarray:
        """:meth:`x0s` with only the rows pairs ``start .. stop - 1`` use drawn (the others
        zero, and on most systems never touched in memory): what a task on a cluster
        needs, without the whole ``(runs, m)`` array shipped to it.

        Row ``r`` is drawn after skipping ``r m`` draws of the seed's generator
        (``PCG64.advance``: one 64-bit step per double of ``uniform``), so it is
        :meth:`x0s`'s row to the last bit.

        >>> from consensus.network.presets import example1
        >>> s = sweep_spec(example1(), "thm5", [0.5, 0.9], runs=5, seed=3)
        >>> part = s.x0s_for(4, 7, 9)             # pairs 7, 8: gamma 0.9, runs 2 and 3
        >>> bool(np.array_equal(part[2:4], s.x0s(4)[2:4])), bool(part[[0, 1, 4]].any())
        (True, False)
        """
        R, m = self.runs, int(n_agents)
        out = np.zeros((R, m))
        if stop - start >= R:
            return self.x0s(m)
        lo, hi = start % R, (stop - 1) % R
        spans = [(lo, hi + 1)] if lo <= hi else [(0, hi + 1), (lo, R)]
        for a, b in spans:
            rng = np.random.default_rng(self.seed)
            rng.bit_generator.advance(a * m)
            out[a:b] = rng.uniform(-5.0, 5.0, size=(b - a, m))
        return out


def sweep_spec(graph, rule: str, values=None, runs: int = 50, seed: int = 0,
               parameter: str | None = None, t_end: float = 50.0, tol: float = 1e-4,
               max_events: int = 100_000, **fixed) -> SweepSpec:
    """Check a sweep before anything runs.

    ``values`` are the gammas of a centralised rule (default the paper's
    ``0.1 .. 0.9``), or the values of ``parameter`` of a per-agent rule (default
    :func:`~consensus.analysis.parameter_sweep.default_values`); each is checked
    on ``graph`` (gamma in ``(0, 1)``, the rule applicable to the graph, a per-agent
    parameter in its admissible range). Errors name the flag.

    >>> from consensus.network.presets import example1
    >>> s = sweep_spec(example1(), "thm5", [0.5, 0.9], runs=3)
    >>> s.parameter, s.values, s.total
    ('gamma', (0.5, 0.9), 6)
    """
    from ..distributed.ids import is_distributed

    for name, v in (("--runs", runs), ("--seed", seed), ("--max-events", max_events)):
        if isinstance(v, bool) or int(v) != v:
            raise ParameterError(f"{name}: must be a whole number, got {v!r}")
    if int(runs) < 1:
        raise ParameterError(f"--runs: must be >= 1, got {runs}")
    if not 0 <= int(seed) < 2**63:
        raise ParameterError(f"--seed: must be a whole number from 0 to 2^63 - 1, got {seed}")
    if int(max_events) < 1:
        raise ParameterError(f"--max-events: must be >= 1, got {max_events}")
    for name, v in (("--t-end", t_end), ("--tol", tol)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name}: must be a positive number, got {v!r}")
    key = str(rule).strip().lower()
    common = dict(runs=int(runs), seed=int(seed), t_end=float(t_end), tol=float(tol),
                  max_events=int(max_events))
    if is_distributed(key):
        from .parameter_sweep import check_sweep, default_values

        if values is None:
            values = default_values(graph, key, parameter)
        key, parameter, vals, fixed = check_sweep(graph, key, parameter, values, **fixed)
        return SweepSpec(key, parameter, tuple(vals), per_agent=True, fixed=dict(fixed), **common)
    from ..centralised.rules import make_rule
    from ..centralised.rules.base import check_gamma
    from .paper import GAMMAS

    if parameter not in (None, "gamma"):
        raise ParameterError(f"--sweep-param: a centralised rule sweeps gamma (--gammas), "
                             f"not {parameter!r}")
    vals = [float(g) for g in np.atleast_1d(np.asarray(GAMMAS if values is None else values,
                                                         dtype=float))]
    if not vals:
        raise ParameterError("--gammas: give at least one value")
    for g in vals:
        check_gamma(g, "--gammas")
        r = make_rule(key, gamma=g, **fixed)
    if r.mode == "continuous":
        raise ParameterError(f"--rule: {key} has no triggering instants and no gamma to sweep")
    r.check_applicable(graph.diagnostics)
    return SweepSpec(r.id, "gamma", tuple(vals), per_agent=False, fixed=dict(fixed), **common)


def block_size(spec: SweepSpec, n_agents: int) -> int:
    """Pairs per block: ``BLOCK_AGENT_RUNS // m`` within ``1 .. MAX_BLOCK`` (1 for a
    per-agent rule, whose runs are one call of the engine each).

    >>> from consensus.network.presets import example1
    >>> block_size(sweep_spec(example1(), "thm5", [0.5], runs=2), 4)
    1024
    """
    if spec.per_agent:
        return 1
    return int(max(1, min(MAX_BLOCK, BLOCK_AGENT_RUNS // max(1, int(n_agents)))))


def run_pairs(graph, spec: SweepSpec, start: int, stop: int, x0s=None,
              deadline: float | None = None) -> list:
    """The runs of pairs ``start .. stop - 1``: one ``(count, T1, status, shortest)`` each.

    ``count`` is ``instants_to_T1`` or ``broadcasts_to_T1`` (see the module), ``shortest``
    the run's shortest interval (per-agent: inter-event time; NaN where there is none).
    A centralised chunk runs block by block (:func:`block_size`; the blocks at multiples
    of it, wherever the chunk starts), each block one batch of the engine
    (:func:`~consensus.analysis.experiments.sweep_pairs`); a per-agent one runs its
    runs in turn (:func:`~consensus.analysis.parameter_sweep.sweep_runs`). ``deadline`` is a
    ``time.time()`` value (the same on every machine of a cluster, unlike
    ``perf_counter``): runs still going then stop with status ``"budget"``, and a chunk
    that starts after it returns ``None`` for each pair (not run). ``x0s`` are
    :meth:`SweepSpec.x0s` when already drawn (else the rows needed are drawn here,
    :meth:`SweepSpec.x0s_for`).
    """
    from .experiments import sweep_pairs          # the engine's modules load first (a
    from .parameter_sweep import sweep_runs        # second or two, not the runs' time)

    if deadline is not None and time.time() >= deadline:
        return [None] * (stop - start)
    left = None if deadline is None else max(1e-3, deadline - time.time())
    x0s = spec.x0s_for(graph.n_agents, start, stop) if x0s is None else x0s
    if spec.per_agent:
        dl = None if left is None else time.perf_counter() + left
        rows = sweep_runs(graph, spec.rule, spec.parameter, list(spec.values), x0s, start, stop,
                          t_end=spec.t_end, tol=spec.tol, max_events=spec.max_events,
                          deadline=dl, **spec.fixed)
        return [(int(r["broadcasts"]), float(r["T1"]), str(r["status"]),
                 float(r["min_inter_event"]) if math.isfinite(r["min_inter_event"]) else math.nan)
                for r in rows]
    B = block_size(spec, graph.n_agents)
    out = []
    a = start
    while a < stop:
        b = min(stop, (a // B + 1) * B)
        if deadline is not None and time.time() >= deadline:
            out += [None] * (stop - a)
            break
        left = None if deadline is None else max(1e-3, deadline - time.time())
        rows = sweep_pairs(graph, spec.rule, list(spec.values), x0s, a, b, max_wall_time=left,
                           t_end=spec.t_end, tol=spec.tol, max_events=spec.max_events,
                           **spec.fixed)
        out += [(int(r["n_events"]), float(r["T1"]), str(r["status"]), float(r["min_interval"]))
                for r in rows]
        a = b
    return out


def columns(spec: SweepSpec) -> list[str]:
    """The table's columns, in order."""
    shortest = "shortest_inter_event" if spec.per_agent else "shortest_interval"
    return [spec.parameter, "runs", "converged", f"{spec.count}_mean", f"{spec.count}_se",
            "T1_mean", "T1_se", shortest, "zeno", "diverged", "budget"]


def _mean_se(v: np.ndarray) -> tuple[float, float]:
    if not len(v):
        return math.nan, math.nan
    mean = float(v.mean())
    se = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
    return mean, se


def table_rows(spec: SweepSpec, runs: list) -> list[dict]:
    """One row per value from the runs of :func:`run_pairs` (all pairs in order; ``None``
    for a pair not run, which no column counts).

    ``runs`` counts the runs done at the value, ``converged`` those that reached ``T1``;
    the count's and ``T1``'s mean and standard error (``std(ddof=1) / sqrt(n)``; NaN
    below two runs) are over the converged runs; the shortest interval is over all runs
    done; ``zeno``, ``diverged`` and ``budget`` count the runs stopped so.
    """
    if len(runs) != spec.total:
        raise ParameterError(f"runs: expected {spec.total} pairs, got {len(runs)}")
    cols = columns(spec)
    out = []
    for k, value in enumerate(spec.values):
        done = [r for r in runs[k * spec.runs:(k + 1) * spec.runs] if r is not None]
        status = [r[2] for r in done]
        conv = np.array([s == "converged" for s in status], dtype=bool)
        count = np.array([r[0] for r in done], dtype=float)
        T1 = np.array([r[1] for r in done], dtype=float)
        short = np.array([r[3] for r in done], dtype=float)
        short = short[np.isfinite(short)]
        c_mean, c_se = _mean_se(count[conv]) if done else (math.nan, math.nan)
        t_mean, t_se = _mean_se(T1[conv]) if done else (math.nan, math.nan)
        vals = [float(value), len(done), int(conv.sum()), c_mean, c_se, t_mean, t_se,
                float(short.min()) if len(short) else math.nan,
                sum(s == "zeno" for s in status), sum(s in _DIVERGED for s in status),
                sum(s == "budget" for s in status)]
        out.append(dict(zip(cols, vals)))
    return out


def sweep_table(graph, rule: str, values=None, runs: int = 50, seed: int = 0,
                parameter: str | None = None, **kwargs):
    """The sweep's table in-process, as a DataFrame (the rows of ``etc-consensus sweep``).

    ``kwargs`` are :func:`sweep_spec`'s (``t_end``, ``tol``, ``max_events``, the rule's
    fixed parameters).

    >>> from consensus.network.presets import example1
    >>> df = sweep_table(example1(), "thm5", [0.5, 0.9], runs=4)
    >>> df[["gamma", "runs", "converged"]].values.tolist()
    [[0.5, 4.0, 4.0], [0.9, 4.0, 4.0]]
    """
    import pandas as pd

    spec = sweep_spec(graph, rule, values, runs, seed, parameter, **kwargs)
    rows = table_rows(spec, run_pairs(graph, spec, 0, spec.total))
    return pd.DataFrame(rows, columns=columns(spec))
