"""How many threads the round-off check may use (issues 20, 24): the run and its twin.

Shared by both engines' automatic choice (:func:`consensus.centralised.simulate.noise_threads_for`,
:func:`consensus.distributed.engine.roundoff_threads_for`): a requested count is checked
here, and the CPUs the process may run on are counted here.
"""

from __future__ import annotations

import os

from .errors import ParameterError

__all__ = ["requested_threads", "two_cpus"]


def requested_threads(requested) -> int:
    """``roundoff_threads`` as given: 1 or 2 (more count as 2); anything but a positive
    integer is a :class:`~consensus.errors.ParameterError`."""
    try:
        n = int(requested)
    except (TypeError, ValueError):
        n = 0
    if n < 1 or n != requested:
        raise ParameterError(f"roundoff_threads: None, 1 or 2, got {requested!r}")
    return min(n, 2)


def two_cpus() -> bool:
    """Whether the process may run on two CPUs or more (``os.sched_getaffinity(0)``; off
    Linux, the machine's count)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return cpus >= 2
