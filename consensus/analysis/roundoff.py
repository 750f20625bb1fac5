"""Sweeps' share of runs decided to T1 (issue 24): where round-off could change the answer.

A batch sweep runs without the round-off check (``simulate_batch`` has no noise
twin; the per-agent sweeps pass ``check_roundoff=False``). With the check on,
each run's decision horizon (:attr:`SimulationResult.horizon`,
:attr:`DistributedResult.horizon`) says whether its instants are decided by its
input up to ``T1``; a sweep reports the share that are, as a column
``decided_to_T1``. :func:`gamma_sweep` and :func:`parameter_sweep` take
``check_roundoff=True`` for it; a sweep elsewhere (a CLI command, a dashboard job)
calls :func:`decided_to_T1` per run, or :func:`decided_share` for a set of runs.

>>> from consensus import example1, EXAMPLE1_X0
>>> decided_share(example1(), "thm5", [EXAMPLE1_X0], gamma=0.9)
1.0
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["decided_to_T1", "decided_share", "share_of", "DECIDED_COLUMN"]

#: The sweeps' column: the share of runs decided to T1 (NaN where none was checked).
DECIDED_COLUMN = "decided_to_T1"


def decided_to_T1(res) -> bool | None:
    """Whether a run's instants are decided by its input up to ``T1`` (to the horizon's
    tolerance): its horizon is past its last instant to ``T1``, or ``T1`` itself is
    decided. None where the horizon was not measured (the check off, continuous control)
    or the run did not reach ``T1``."""
    h = getattr(res, "horizon", None)
    if h is None or not np.isfinite(res.T1):
        return None
    if h["instant"] is None:
        return True
    if h.get("kind") == "unchecked":
        return None
    t = h.get("time")
    return bool(t is not None and t > res.T1)


def share_of(flags) -> float:
    """The share of True among the flags that are not None (NaN when there are none)."""
    known = [bool(f) for f in flags if f is not None]
    return float(np.mean(known)) if known else math.nan


def decided_share(graph, rule, x0s, **kw) -> float:
    """The share of the runs of ``rule`` from each of ``x0s`` that are decided to ``T1``,
    each run by :func:`consensus.simulate` (or :func:`consensus.simulate_distributed` for
    a per-agent rule) with the round-off check on; ``kw`` go to it (``gamma``, ``t_end``,
    ...). Runs that did not reach ``T1`` are left out (NaN when none did)."""
    from ..distributed.rules import DIST_RULES

    rid = rule if isinstance(rule, str) else getattr(rule, "id", None)
    if rid in DIST_RULES:
        from ..distributed.engine import simulate_distributed as run
    else:
        from ..centralised.simulate import simulate as run
    return share_of(decided_to_T1(run(graph, rule, np.asarray(x0), **kw)) for x0 in x0s)
