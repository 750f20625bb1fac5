"""Experiments of Section 5: Monte Carlo runs, gamma sweeps and the paper's tables.

The paper's protocol: ``x(0) ~ U[-5, 5]^m``, 50 runs, averages of the
per-run metrics. Runs are seeded (``numpy.random.default_rng(seed)`` draws
all initial states at once), so every number here is reproducible.

Runs of one rule advance together as one vectorised batch
(:func:`consensus.centralised.batch.simulate_batch`); a gamma sweep is one batch over
every (gamma, run) pair; continuous control propagates all its runs at once.

Work can be spread over any :class:`concurrent.futures.Executor`
(``executor.map`` over chunks of runs, each chunk one batch); without one it
runs in-process. A ``dask.distributed`` cluster works the same way::

    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        mc = monte_carlo(graph, "thm6", runs=100_000, executor=client.get_executor(),
                         chunks=8)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..centralised.batch import simulate_batch
from ..errors import ParameterError
from ..network.graph import Graph
from .paper import GAMMAS, table_spec
from ..network.presets import preset
from ..centralised.rules import make_rule
from ..centralised.simulate import simulate

if TYPE_CHECKING:  # the tables handed out are DataFrames; the work and the CLI need no pandas
    import pandas as pd

__all__ = ["monte_carlo", "MonteCarloResult", "gamma_sweep", "sweep_pairs", "sweep_means",
           "reproduce_table", "reproduce_rows", "initial_states"]


def initial_states(n_agents: int, runs: int, seed=0, low=-5.0, high=5.0) -> np.ndarray:
    """``runs`` initial states ``x(0) ~ U[low, high]^m``, shape ``(runs, m)``."""
    return np.random.default_rng(seed).uniform(low, high, size=(int(runs), n_agents))


@dataclass(frozen=True)
class MonteCarloResult:
    """Per-run metrics of a Monte Carlo experiment, and their means."""

    rule: str
    gamma: float
    runs: pd.DataFrame  # one row per run

    @property
    def mean(self) -> dict:
        """Means over the runs; NaN cells (e.g. ``T1`` of a run that never converged) are
        left out, and ``n_converged`` says how many runs reached the tolerance."""
        return _run_means(self.runs)

    def to_pandas(self) -> pd.DataFrame:
        return self.runs.copy()


def _nanmean(values) -> float:
    """The mean of ``values`` with the NaN (and None) cells left out; NaN when none is left.

    pandas' ``Series.mean()`` to the last bit: the NaN cells set to 0, one pairwise
    ``numpy.sum``, divided by the count (``pandas.core.nanops.nanmean``; tested against it),
    so the tables need no pandas to compute.
    """
    v = np.asarray(values, dtype=float)
    keep = ~np.isnan(v)
    n = int(keep.sum())
    return float(np.where(keep, v, 0.0).sum() / n) if n else float("nan")


def _nanmin(values) -> float:
    """The least of ``values``, NaN cells left out (``Series.min()``); NaN when none is left."""
    v = np.asarray(values, dtype=float)
    v = v[~np.isnan(v)]
    return float(v.min()) if len(v) else float("nan")


def _n_converged(runs) -> int:
    return int((np.asarray(runs["status"], dtype=object) == "converged").sum())


def _by_column(rows: list[dict], columns) -> dict[str, list]:
    """``rows`` (one dict per run) as ``{column: [value per run]}``."""
    return {c: [r[c] for r in rows] for c in columns}


def _run_means(runs) -> dict:
    """:attr:`MonteCarloResult.mean` of ``runs``, a table by column (a DataFrame, or a
    dict of column -> values)."""
    cols = ["min_interval", "n_events", "T1", "mean_interval", "max_interval"]
    out = {c: _nanmean(runs[c]) for c in cols}
    out["n_converged"] = _n_converged(runs)
    return out


def _run_chunk(args):
    """One task: a chunk of runs as one vectorised batch.

    ``param_sets`` are the distinct rule parameters (e.g. one per gamma) and
    ``which[r]`` picks run ``r``'s set, so each distinct rule is prepared once.
    """
    graph, rule_id, param_sets, which, x0s, sim_kwargs = args
    distinct = [make_rule(rule_id, **p) for p in param_sets]
    rules = [distinct[k] for k in which]
    kw = dict(sim_kwargs)
    if kw.get("max_wall_time") is not None:  # a per-run budget, summed over the chunk
        kw["max_wall_time"] = float(kw["max_wall_time"]) * len(x0s)
    return simulate_batch(graph, rules, x0s, keep_final=False, **kw).metrics_rows()


def _n_workers(executor) -> int:
    """Workers behind an executor: ``_max_workers`` (concurrent.futures) or the
    threads of a dask.distributed client (``Client.get_executor()``), else 2."""
    n = getattr(executor, "_max_workers", None)
    if n:
        return int(n)
    client = getattr(executor, "_client", None)
    if client is not None:
        try:
            return max(1, int(sum(client.nthreads().values())))
        except Exception:  # pragma: no cover - a client that cannot answer
            pass
    return 2


def _fan_out(graph, rule, param_sets, which, x0s, sim_kwargs, executor, chunks):
    """Split the runs into chunks (default: 1 in-process, 2 per worker) and map them."""
    n_chunks = chunks or (1 if executor is None else 2 * _n_workers(executor))
    idx = [p for p in np.array_split(np.arange(len(x0s)), max(1, min(n_chunks, len(x0s)))) if len(p)]
    tasks = [(graph, rule, param_sets, which[p], x0s[p], sim_kwargs) for p in idx]
    mapper = map if executor is None else executor.map
    return [row for chunk in mapper(_run_chunk, tasks) for row in chunk]


def _split_params(params):
    sim_keys = {"t_end", "tol", "max_events", "max_wall_time"}
    sim_kwargs = {k: params.pop(k) for k in list(params) if k in sim_keys}
    return params, sim_kwargs


def monte_carlo(graph: Graph, rule: str, runs: int = 50, seed=0, gamma: float = 0.9,
                executor=None, chunks: int | None = None, x0s=None, **params) -> MonteCarloResult:
    """Run ``rule`` from ``runs`` random initial states (the paper's protocol).

    ``executor`` may be any :class:`concurrent.futures.Executor`, including
    ``dask.distributed.Client(...).get_executor()``; the runs are split into
    ``chunks`` (default: 2 per worker, or 1 in-process), each advanced as one
    vectorised batch. ``max_wall_time`` is a per-run budget; a batch of
    ``n`` runs gets ``n`` times it.
    """
    import pandas as pd

    rows = _monte_carlo_rows(graph, rule, runs, seed, gamma, executor, chunks, x0s, params)
    df = pd.DataFrame(rows, columns=_COLUMNS)
    df.insert(0, "run", np.arange(len(df)))
    return MonteCarloResult(rule, float(gamma), df)


def _monte_carlo_rows(graph, rule, runs, seed, gamma, executor, chunks, x0s, params) -> list[dict]:
    """:func:`monte_carlo`'s runs, one dict per run (the columns of ``_COLUMNS``)."""
    params, sim_kwargs = _split_params(dict(params))
    make_rule(rule, gamma=gamma, **params)  # validate before fanning out
    if x0s is None:
        x0s = initial_states(graph.n_agents, runs, seed)
    x0s = np.asarray(x0s, dtype=float)
    which = np.zeros(len(x0s), dtype=int)
    return _fan_out(graph, rule, [dict(gamma=gamma, **params)], which, x0s, sim_kwargs,
                    executor, chunks)


_COLUMNS = ["n_events", "min_interval", "mean_interval", "max_interval", "T1", "status",
            "consensus_value"]


def gamma_sweep(graph: Graph, rule: str, gammas=GAMMAS, runs: int = 50, seed=0,
                executor=None, chunks: int | None = None, **params) -> pd.DataFrame:
    """Mean metrics of ``rule`` for each ``gamma`` (as in Tables 1-3), with ``tau0``.

    Every gamma uses the same initial states (common random numbers). All
    (gamma, run) pairs advance as one batch (or ``chunks`` batches over an
    ``executor``). ``check_roundoff=True`` adds the column ``decided_to_T1``: the share of
    the runs decided by their input to ``T1`` (:mod:`consensus.analysis.roundoff`; each
    run once more by :func:`consensus.simulate` with its round-off check, so it costs
    about three batches more).
    """
    import pandas as pd

    params = dict(params)
    check_roundoff = bool(params.pop("check_roundoff", False))
    params, sim_kwargs = _split_params(params)
    gammas = [float(g) for g in gammas]
    for g in gammas:
        make_rule(rule, gamma=g, **params)  # validate before fanning out
    x0s = initial_states(graph.n_agents, runs, seed)
    out = pd.DataFrame(_sweep_rows(graph, rule, gammas, x0s, executor, chunks, params, sim_kwargs))
    if check_roundoff:
        from .roundoff import DECIDED_COLUMN, decided_share

        kw = {k: v for k, v in sim_kwargs.items() if k != "keep_final"}
        out[DECIDED_COLUMN] = [decided_share(graph, rule, x0s, gamma=g, **params, **kw)
                               for g in gammas]
    return out


def _sweep_rows(graph, rule, gammas, x0s, executor, chunks, params, sim_kwargs) -> list[dict]:
    """:func:`gamma_sweep`'s rows (one dict per gamma, :func:`sweep_means`), without pandas;
    the rule's parameters are validated by the caller."""
    n = len(x0s)
    which = np.repeat(np.arange(len(gammas)), n)
    all_x0 = np.tile(x0s, (len(gammas), 1))
    rows = _fan_out(graph, rule, [dict(gamma=g, **params) for g in gammas], which, all_x0,
                    sim_kwargs, executor, chunks)
    d = graph.diagnostics
    a = params.get("a")
    a_root = None if a is None else float(np.atleast_1d(a)[-1])  # tau0 is the root SCC's bound
    return [sweep_means(d, g, _by_column(rows[k * n:(k + 1) * n], _COLUMNS), a_root)
            for k, g in enumerate(gammas)]


def sweep_means(diagnostics, gamma: float, runs, a_root=None) -> dict:
    """One row of a gamma sweep (Tables 1-3): the means of ``runs``' metrics at ``gamma``.

    ``runs`` has the columns ``min_interval, n_events, T1, status`` (one row
    per run): a DataFrame, or a dict of column -> values. NaN cells (no interval,
    ``T1`` not reached) are left out of the means, as pandas does, to the last bit.
    ``tau0`` is eq. (tau0) of Theorem 2 for the root SCC (``a_root`` its ``a``,
    default the paper's).
    """
    row = {"gamma": float(gamma), "tau0": diagnostics.tau0(gamma, a_root)}
    row.update({c: _nanmean(runs[c]) for c in ("min_interval", "n_events", "T1")})
    row["min_interval_min"] = _nanmin(runs["min_interval"])
    row["n_converged"] = _n_converged(runs)
    return row


def sweep_pairs(graph: Graph, rule: str, gammas, x0s, start: int, stop: int,
                max_wall_time: float | None = None, **params) -> list[dict]:
    """Per-run metrics of the (gamma, run) pairs ``start .. stop - 1`` of a gamma sweep, as one batch.

    The pairs are numbered as :func:`gamma_sweep` orders them, gamma by gamma:
    pair ``p`` is ``gammas[p // R]`` with ``x0s[p % R]`` (``R = len(x0s)``, the
    same initial states for every gamma). Running ``0 .. len(gammas) * R`` in
    any number of consecutive chunks gives the runs of one :func:`gamma_sweep`
    with the same ``x0s``, run for run, to round-off (each run of a batch is
    independent of the others, but its last bits are not: the batch's matrix
    products and norms round differently for other batch shapes, about an ulp
    of an instant; the same chunks give the same bits,
    :mod:`consensus.analysis.sweep_table`); the dashboard's background sweep calls this chunk by chunk to
    publish its progress. ``max_wall_time`` is the budget of this chunk as a
    whole (runs still going get status ``"budget"``); ``params`` are the
    rule's and :func:`~consensus.centralised.batch.simulate_batch`'s (``t_end``, ``tol``,
    ``max_events``).

    Returns
    -------
    list of dict
        One dict per pair, in order, with the columns of :func:`monte_carlo`'s table.
    """
    params, sim_kwargs = _split_params(dict(params))
    sim_kwargs.pop("max_wall_time", None)
    gammas = [float(g) for g in gammas]
    x0s = np.asarray(x0s, dtype=float)
    n_runs, total = len(x0s), len(gammas) * len(x0s)
    if not (0 <= start <= stop <= total):
        raise ParameterError(f"start, stop: need 0 <= start <= stop <= {total}, got {start}, {stop}")
    if start == stop:
        return []
    pairs = np.arange(start, stop)
    first, last = int(pairs[0] // n_runs), int(pairs[-1] // n_runs)
    distinct = {k: make_rule(rule, gamma=gammas[k], **params) for k in range(first, last + 1)}
    rules = [distinct[int(k)] for k in pairs // n_runs]
    batch = simulate_batch(graph, rules, x0s[pairs % n_runs], keep_final=False,
                           max_wall_time=max_wall_time, **sim_kwargs)
    return batch.metrics_rows()


def reproduce_table(n: int, runs: int = 50, seed=0, executor=None, tol: float = 1e-4,
                    chunks: int | None = None) -> pd.DataFrame:
    """Table ``n`` (1..5) of Section 5: our means beside the paper's values and the differences.

    ``tol`` is the T1 tolerance (the paper states 1e-4; see docs/REPRODUCTION.md
    for why Table 1 agrees with 1e-3 instead). ``executor`` and ``chunks`` as in
    :func:`monte_carlo`; ``chunks=1`` over an executor gives the in-process table to
    the last bit (another split of a batch rounds its runs' last bits differently).
    """
    import pandas as pd

    return pd.DataFrame(reproduce_rows(n, runs=runs, seed=seed, executor=executor, tol=tol,
                                       chunks=chunks))


def reproduce_rows(n: int, runs: int = 50, seed=0, executor=None, tol: float = 1e-4,
                   chunks: int | None = None) -> list[dict]:
    """:func:`reproduce_table`'s rows, one dict each (the same columns and values),
    computed without pandas: what ``etc-consensus reproduce`` prints.

    Every number is a float or None (the paper's "/"), so ``pandas.DataFrame(rows)`` is
    :func:`reproduce_table`'s table.
    """
    spec = table_spec(n)
    graph = preset(spec["graph"])
    rows = []
    if spec["kind"] == "gamma":
        gammas = [float(r["gamma"]) for r in spec["rows"]]
        x0s = initial_states(graph.n_agents, runs, seed)
        ours = _sweep_rows(graph, spec["rule"], gammas, x0s, executor, chunks, {},
                           {"tol": tol})
        for paper_row, our in zip(spec["rows"], ours):
            row = {"gamma": paper_row["gamma"]}
            for key in ("tau0", "min_interval", "n_events", "T1"):
                row[key] = float(our[key])
                row[f"paper_{key}"] = paper_row[key]
                row[f"diff_{key}"] = float(our[key]) - paper_row[key]
            rows.append(row)
    else:
        x0s = initial_states(graph.n_agents, runs, seed)
        for paper_row in spec["rows"]:
            mean = _run_means(_by_column(
                _monte_carlo_rows(graph, paper_row["rule"], runs, seed, spec["gamma"], executor,
                                  chunks, x0s, {"tol": tol}), _COLUMNS))
            row = {"rule": paper_row["rule"]}
            for key in ("min_interval", "n_events", "T1"):
                val = mean[key]
                if paper_row["rule"] == "continuous" and key != "T1":
                    val = None
                pv = paper_row[key]
                row[key] = val
                row[f"paper_{key}"] = pv
                row[f"diff_{key}"] = (val - pv) if (val is not None and pv is not None) else None
            rows.append(row)
    return rows
