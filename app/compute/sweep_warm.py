"""Imported last by the background jobs' fork server (:data:`app.jobs.background.PRELOAD`):
one tiny sweep through the job's own code, so that every job, a fork of that server,
starts with what a job's first chunk would otherwise import lazily (the graph's
diagnostics, scipy.sparse.linalg: 35 ms of every job before its first batch, measured in
a fork of the warm server). :mod:`app.jobs.warm_loop`, before it in the list, has loaded
the compiled event loop. Importing this module does the work (it exists for the fork
server's preload list only; it lives beside the sweep it runs, since the jobs' layer
does not import the computations').
"""

from __future__ import annotations

import time

__all__ = ["SWEEP_SECONDS"]


def _tiny_sweep() -> float:
    """Seconds of one γ × 2 runs of Example 1 through the job's own code."""
    from consensus import example1

    from ..state import graph_to_store
    from .sweep import new_job, run_job

    t0 = time.perf_counter()
    run_job(new_job(graph_to_store(example1()), "thm5", 0.5, 0.5, 1, 2, 0), chunk=0.0)
    return time.perf_counter() - t0


#: Seconds of that sweep in the fork server.
SWEEP_SECONDS = _tiny_sweep()
