"""Imported by the background jobs' fork server (:data:`app.jobs.background.PRELOAD`):
the compiled event loop, loaded once there (:mod:`app.compute.sweep_warm`, next in the
list, then runs one tiny sweep through the job's code).

Every sweep job is a fresh fork of the fork server. Without this, each job loaded numba
and the event loop's cached kernels itself before its first batch: a 9 γ × 50 sweep on
Example 1 took 0.78 s in a cold process against 0.04-0.07 s in a warm one, measured
(issue 17's "fixed cost of starting a sweep"). Loading it here, in the fork server's
single thread before any fork, makes every job start warm. Importing this module does that
work (it exists for the fork server's preload list only).
"""

from __future__ import annotations

import time

from consensus.centralised import compiled

#: Seconds the fork server spent loading the loop (0 without numba or when already done).
WARM_SECONDS = compiled.warm()
