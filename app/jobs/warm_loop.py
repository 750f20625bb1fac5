"""Imported last by the background jobs' fork server (:data:`app.jobs.background.PRELOAD`):
the compiled event loop, loaded once there, and one tiny sweep run through.

Every sweep job is a fresh fork of the fork server. Without this, each job loaded numba
and the event loop's cached kernels itself before its first batch: a 9 γ × 50 sweep on
Example 1 took 0.78 s in a cold process against 0.04-0.07 s in a warm one, measured
(issue 17's "fixed cost of starting a sweep"). Loading it here, in the fork server's
single thread before any fork, makes every job start warm. The tiny sweep (one γ, two
runs of Example 1) imports what a job's first chunk imports lazily (the graph's
diagnostics, scipy.sparse.linalg: 35 ms of every job before its first batch, measured in
a fork of the warm server). Importing this module does that work (it exists for the fork
server's preload list only).
"""

from __future__ import annotations

import time

from consensus.centralised import compiled

#: Seconds the fork server spent loading the loop (0 without numba or when already done).
WARM_SECONDS = compiled.warm()


def _tiny_sweep() -> float:
    """Seconds of one γ × 2 runs of Example 1 through the job's own code."""
    from consensus import example1

    from app.compute.sweep import new_job, run_job
    from app.state import graph_to_store

    t0 = time.perf_counter()
    run_job(new_job(graph_to_store(example1()), "thm5", 0.5, 0.5, 1, 2, 0), chunk=0.0)
    return time.perf_counter() - t0


#: Seconds of that sweep in the fork server.
SWEEP_SECONDS = _tiny_sweep()
