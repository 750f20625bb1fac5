"""Monte Carlo sweep of one parameter of a per-agent (distributed) rule.

The per-agent rules of :mod:`consensus.distributed.rules` have no ``gamma``;
what a researcher varies is one of their own parameters: ``sigma`` of the
Dimarogonas-Frazzoli-Johansson rule (2012, IEEE TAC 57(5), Theorem 3),
``c0``, ``c1``, ``alpha`` of Seyboth, Dimarogonas & Johansson (2013,
Automatica 49(1)), ``beta``, ``theta`` of their dynamic (Girard 2015)
versions, or the sampling period ``period`` of any of them. Every value runs
from the *same* initial states, those of the centralised
:func:`~consensus.analysis.experiments.gamma_sweep`
(:func:`~consensus.analysis.experiments.initial_states`), so two values
differ by the parameter only (common random numbers).

One run is :func:`consensus.distributed.engine.simulate_distributed` (exact and
asynchronous). Its broadcasts to ``T1`` are counted as in
:mod:`consensus.analysis.distributed_compare`: the broadcasts up to ``T1`` plus the
``m`` initial broadcasts at ``t = 0``; means of broadcasts and ``T1`` are taken
over the runs that reached ``T1`` only (the others would be counted to
``t_end``).

The work is cut into consecutive (value, run) pairs, numbered value by value
(:func:`sweep_runs`), so a caller may run it in chunks (the dashboard's
background sweep does) and get the rows of :func:`parameter_sweep` exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..distributed.admissible import admissible_ranges, check_parameters
from ..distributed.engine import check_ties
from ..distributed.rules import DIST_RULES, make_distributed_rule
from .experiments import initial_states

__all__ = ["SWEEPABLE", "DEFAULT_PARAMETER", "RUN_KEYS", "sweepable_parameters",
           "check_sweep", "default_values", "run_metrics", "sweep_runs", "sweep_row",
           "parameter_sweep"]

#: The parameters a sweep may vary, in the order the rules list them.
SWEEPABLE = ("sigma", "c0", "c1", "alpha", "beta", "theta", "period")
#: The parameter swept when none is named.
DEFAULT_PARAMETER = {"dfj-dist": "sigma", "dfj-dyn": "sigma", "seyboth": "alpha",
                     "seyboth-dyn": "alpha"}
#: One run's metrics (:func:`run_metrics`).
RUN_KEYS = ("broadcasts", "T1", "status", "min_inter_event", "drift")
#: Default spans where the admissible range is unbounded above (``sigma`` and
#: ``alpha`` take 10 % .. 90 % of theirs): practical consensus (``c0 > 0``) keeps a
#: disagreement of the order of ``c0`` (beyond ``tol = 1e-4`` from about ``c0 = 1e-3``).
#: ``alpha`` is here for graphs where ``lambda_2`` is not computed (above
#: :data:`~consensus.distributed.rules.SPECTRUM_LIMIT` agents).
_OPEN_SPANS = {"c0": (0.0, 1e-4), "c1": (0.1, 2.0), "beta": (0.1, 2.0), "theta": (0.1, 2.0),
               "period": (0.01, 0.1), "alpha": (0.01, 0.1)}


def _rule_key(rule_id) -> str:
    key = str(rule_id).strip().lower()
    make_distributed_rule(key)            # UnknownRuleError naming the choices
    return key


def sweepable_parameters(rule_id) -> tuple[str, ...]:
    """The parameters of :data:`SWEEPABLE` that ``rule_id`` has.

    >>> sweepable_parameters("seyboth")
    ('c0', 'c1', 'alpha', 'period')
    """
    from dataclasses import fields

    names = {f.name for f in fields(DIST_RULES[_rule_key(rule_id)])}
    return tuple(p for p in SWEEPABLE if p in names)


def check_sweep(graph, rule_id, parameter, values, **fixed) -> tuple[str, str, list[float], dict]:
    """Check a sweep before anything runs: ``(rule id, parameter, values, fixed)``.

    Raises :class:`~consensus.errors.ParameterError` naming the parameter and
    its admissible range on ``graph``
    (:func:`~consensus.distributed.admissible.admissible_ranges`) for a value outside
    it, an unknown parameter, or a fixed value that is also swept, and
    :class:`~consensus.errors.RuleNotApplicableError` when the rule does not
    apply to the graph (``dfj-*`` need an undirected graph).
    """
    key = _rule_key(rule_id)
    parameter = DEFAULT_PARAMETER[key] if parameter is None else str(parameter).strip().lower()
    allowed = sweepable_parameters(key)
    if parameter not in allowed:
        raise ParameterError(f"--sweep-param: rule {key} sweeps one of {', '.join(allowed)}, "
                             f"got {parameter!r}")
    if fixed.get(parameter) is not None:
        raise ParameterError(f"--{parameter}: it is the swept parameter; give its values "
                             "with --values")
    vals = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
    if not vals:
        raise ParameterError("--values: give at least one value")
    fixed = check_parameters(key, graph, **fixed)
    for v in vals:
        check_parameters(key, graph, **fixed, **{parameter: v})
    make_distributed_rule(key, **fixed, **{parameter: vals[0]}).resolve(graph)  # the graph class
    return key, parameter, vals, fixed


def default_values(graph, rule_id, parameter=None, steps: int = 9) -> list[float]:
    """``steps`` evenly spaced admissible values of ``parameter`` on ``graph``.

    A range bounded above (``sigma in (0, 1)``, ``alpha in (0, lambda_2)``) is
    spanned from 10 % to 90 % of its bound; an unbounded one over a span that
    shows the parameter's effect on the paper's examples (``c0`` up to ``1e-4``,
    ``period`` from ``0.01`` to ``0.1``, ``c1``, ``beta``, ``theta`` from ``0.1`` to ``2``).

    >>> from consensus.network.presets import path_graph
    >>> default_values(path_graph(4), "dfj-dist", "sigma", steps=3)
    [0.1, 0.5, 0.9]
    """
    key = _rule_key(rule_id)
    parameter = parameter or DEFAULT_PARAMETER[key]
    rng = admissible_ranges(key, graph).get(parameter)
    if rng is None or parameter not in sweepable_parameters(key):
        raise ParameterError(f"--sweep-param: rule {key} sweeps one of "
                             f"{', '.join(sweepable_parameters(key))}, got {parameter!r}")
    lo, hi = (0.1 * rng.high, 0.9 * rng.high) if math.isfinite(rng.high) else _OPEN_SPANS[parameter]
    return [float(f"{v:.4g}") for v in np.linspace(lo, hi, int(steps))]


def run_metrics(res) -> dict:
    """One run's metrics: broadcasts to ``T1`` (the ``m`` initial ones included,
    :func:`consensus.analysis.distributed_compare.distributed_broadcasts`), ``T1``,
    ``status``, the smallest per-agent inter-event time (``inf``: no agent broadcast
    twice) and the drift of the reached value from ``xi^T x(0)``."""
    from .distributed_compare import distributed_broadcasts

    mie = res.min_inter_event
    out = {"broadcasts": int(distributed_broadcasts(res)[1]), "T1": float(res.T1),
           "status": res.status, "min_inter_event": float(mie.min()) if len(mie) else math.inf,
           "drift": float(res.drift)}
    if res.horizon is not None:       # measured (check_roundoff): decided to T1 or not
        from .roundoff import decided_to_T1

        out["decided"] = decided_to_T1(res)
    return out


def sweep_runs(graph, rule_id, parameter, values, x0s, start: int, stop: int, *,
               t_end: float = 50.0, tol: float = 1e-4, max_events: int = 100_000,
               max_wall_time: float | None = None, deadline: float | None = None,
               check_roundoff: bool = False, ties: str = "simultaneous",
               **fixed) -> list[dict]:
    """Metrics (:func:`run_metrics`) of the (value, run) pairs ``start .. stop - 1``.

    Pair ``p`` is ``values[p // R]`` with ``x0s[p % R]`` (``R = len(x0s)``), so
    consecutive chunks of ``0 .. len(values) * R`` give the runs of one
    :func:`parameter_sweep`, run for run. ``max_wall_time`` is each run's
    budget (a run still going stops with status ``"budget"``); ``deadline``, a
    ``time.perf_counter()`` value, caps every run's budget at the time left.
    The values are not checked here (:func:`check_sweep` does). ``check_roundoff``:
    measure each run's decision horizon (off for sweeps by default; each metrics dict
    then has ``decided``, :func:`consensus.analysis.roundoff.decided_to_T1`). ``ties``:
    the tie semantics of every run (:func:`~consensus.distributed.engine.simulate_distributed`).
    """
    import time

    from ..distributed.engine import simulate_distributed

    x0s = np.asarray(x0s, dtype=float)
    n_runs, total = len(x0s), len(values) * len(x0s)
    if not (0 <= start <= stop <= total):
        raise ParameterError(f"start, stop: need 0 <= start <= stop <= {total}, "
                             f"got {start}, {stop}")
    out = []
    for p in range(start, stop):
        wall = max_wall_time
        if deadline is not None:
            left = max(1e-3, deadline - time.perf_counter())
            wall = left if wall is None else min(wall, left)
        res = simulate_distributed(graph, rule_id, x0s[p % n_runs], t_end=t_end, tol=tol,
                                   max_events=max_events, max_wall_time=wall,
                                   check_roundoff=check_roundoff, ties=ties,
                                   **fixed, **{parameter: values[p // n_runs]})
        out.append(run_metrics(res))
    return out


def sweep_row(parameter: str, value: float, runs) -> dict:
    """One row of a sweep: the means of ``runs`` (dicts of :data:`RUN_KEYS`) at ``value``.

    ``broadcasts`` and ``T1`` are means over the runs that reached ``T1`` (NaN
    if none did); ``reached`` is their fraction, ``zeno`` the number of runs
    stopped as Zeno, ``diverged`` the number stopped because the disagreement grew
    without bound (a sampled rule with too long a period), ``min_inter_event`` the smallest per-agent inter-event
    time over all runs (NaN: no agent broadcast twice), ``mean_abs_drift`` the
    mean of ``|xi^T x(t_final) - xi^T x(0)|`` over all runs.
    """
    runs = list(runs)
    conv = np.array([r["status"] == "converged" for r in runs], dtype=bool)
    bc = np.array([r["broadcasts"] for r in runs], dtype=float)
    T1 = np.array([r["T1"] for r in runs], dtype=float)
    mie = np.array([r["min_inter_event"] for r in runs], dtype=float)
    drift = np.abs(np.array([r["drift"] for r in runs], dtype=float))
    finite = mie[np.isfinite(mie)]
    extra = {}
    if any("decided" in r for r in runs):
        from .roundoff import DECIDED_COLUMN, share_of

        extra[DECIDED_COLUMN] = share_of(r.get("decided") for r in runs)
    return {parameter: float(value),
            "broadcasts": float(bc[conv].mean()) if conv.any() else math.nan,
            "T1": float(T1[conv].mean()) if conv.any() else math.nan,
            "reached": float(conv.mean()) if len(runs) else math.nan,
            "zeno": int(sum(r["status"] == "zeno" for r in runs)),
            "diverged": int(sum(r["status"] == "diverged" for r in runs)),
            "min_inter_event": float(finite.min()) if len(finite) else math.nan,
            "mean_abs_drift": float(drift.mean()) if len(runs) else math.nan, **extra}


def parameter_sweep(graph, rule_id: str, parameter: str | None = None, values=None,
                    runs: int = 50, seed=0, t_end: float = 50.0, tol: float = 1e-4,
                    max_events: int = 100_000, max_wall_time: float | None = None,
                    check_roundoff: bool = False, ties: str = "simultaneous",
                    **fixed_params) -> pd.DataFrame:
    """Monte Carlo sweep of one parameter of a per-agent rule.

    Parameters
    ----------
    graph : Graph or SparseNetwork
    rule_id : str
        ``dfj-dist``, ``dfj-dyn`` (Dimarogonas, Frazzoli & Johansson 2012,
        Theorem 3, and its dynamic version; undirected graphs), ``seyboth`` or
        ``seyboth-dyn`` (Seyboth, Dimarogonas & Johansson 2013; graphs with a
        spanning tree).
    parameter : str, optional
        One of :func:`sweepable_parameters` (default ``sigma`` for ``dfj-*``,
        ``alpha`` for ``seyboth-*``).
    values : sequence of float, optional
        The values, each admissible on ``graph``
        (:func:`~consensus.distributed.admissible.admissible_ranges`); default
        :func:`default_values`.
    runs, seed : int
        ``runs`` initial states ``x(0) ~ U[-5, 5]^m`` drawn with ``seed``, the
        same for every value (and the same as ``gamma_sweep``'s for that seed).
    t_end, tol, max_events, max_wall_time
        Each run's stops (:func:`~consensus.distributed.engine.simulate_distributed`).
    check_roundoff : bool
        Measure each run's decision horizon and add the column ``decided_to_T1``, the
        share of the runs that reached ``T1`` decided by their input to it (issue 24;
        about twice the sweep's time).
    ties : {"simultaneous", "sequential"}
        What every run does when several agents are due at one instant (issue 21,
        :func:`~consensus.distributed.engine.simulate_distributed`).
    **fixed_params
        The rule's other parameters (defaults otherwise).

    Returns
    -------
    DataFrame
        One row per value (:func:`sweep_row`): the column named by
        ``parameter``, ``broadcasts`` (mean broadcasts to ``T1``, the ``m`` initial
        ones included), ``T1`` (both over the runs that reached ``T1``),
        ``reached`` (their fraction), ``zeno`` and ``diverged`` (runs), ``min_inter_event``,
        ``mean_abs_drift``.

    Examples
    --------
    >>> from consensus.network.presets import example2
    >>> df = parameter_sweep(example2(), "seyboth", "alpha", [0.5, 2.0], runs=3)
    >>> df.columns.tolist()
    ['alpha', 'broadcasts', 'T1', 'reached', 'zeno', 'diverged', 'min_inter_event', 'mean_abs_drift']
    >>> df[["alpha", "reached"]].values.tolist()
    [[0.5, 1.0], [2.0, 1.0]]
    >>> parameter_sweep(example2(), "seyboth", "alpha", [5.0], runs=3)
    Traceback (most recent call last):
    ...
    consensus.errors.ParameterError: --alpha: must lie in (0, lambda_2) = (0, 4.15279) for this graph, got 5
    """
    if values is None:
        values = default_values(graph, rule_id, parameter)
    key, parameter, values, fixed = check_sweep(graph, rule_id, parameter, values, **fixed_params)
    if isinstance(runs, bool) or int(runs) != runs or int(runs) < 1:
        raise ParameterError(f"--runs: must be a whole number >= 1, got {runs!r}")
    x0s = initial_states(graph.n_agents, int(runs), seed)
    metrics = sweep_runs(graph, key, parameter, values, x0s, 0, len(values) * len(x0s),
                         t_end=t_end, tol=tol, max_events=max_events,
                         max_wall_time=max_wall_time, check_roundoff=check_roundoff,
                         ties=check_ties(ties), **fixed)
    R = len(x0s)
    return pd.DataFrame([sweep_row(parameter, v, metrics[k * R:(k + 1) * R])
                         for k, v in enumerate(values)])
