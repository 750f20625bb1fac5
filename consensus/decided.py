"""What "decided by its input" means, for both engines' decision horizons (issue 24).

A run's instant is *decided* by its input when no change of ``x(0)`` within one ulp per
agent (the input's own precision) moves it by more than :data:`HORIZON_TOL` (relative).
The horizon is the first instant that is not. To first order the instant's change is
``sum_i g_i dx_i`` (``g_i``: its derivative along agent ``i``), and its largest value
over the ulp box is ``sum_i |g_i| ulp_i``: the change the worst signs make.

* On graphs of at most :data:`WORST_CASE_AGENTS` agents the engines measure that worst
  case: one twin per agent, moved alone (:func:`worst_case`, the sum of their relative
  distances per instant). No random choice enters the horizon there.
* On larger graphs a twin moves every agent at once, along random signs: its response
  is one point of the box, a lower estimate of the worst case, and the direction can
  decide where the horizon falls when the model sits near the tolerance.

The per-agent engine (:mod:`consensus.distributed.horizon`) runs the per-agent twins
when its random-sign twin flags an instant, or comes within :data:`SCREEN` of the
tolerance; the centralised engine in its multiprecision oracle, where the noise twin
handed the run over (:func:`consensus.centralised.simulate._oracle_horizon`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["HORIZON_TOL", "WORST_CASE_AGENTS", "SCREEN", "worst_case"]

#: Relative change of an instant one ulp of x(0) may cause for it to count as decided.
HORIZON_TOL = 1e-9

#: Largest graph whose horizon is the worst case over the ulp box (one twin per agent).
WORST_CASE_AGENTS = 16

#: A random-sign twin within this factor of the tolerance has the per-agent twins run.
#: The worst case can be much larger than one direction's response, and a draw that stays
#: further below misses the horizon: the horizon then depends on the draw. Measured by
#: ``python -m benchmarks.horizon_screen`` (both Seyboth rules on random graphs of 4-16
#: agents, tol 1e-4, ten sign draws each): on seeds 0-39, 11 of the 80 runs have a worst
#: case past the tolerance, and a screen of 10 missed it in 7 of their 110 draws (5 on
#: one 6-agent graph), 30 in none; on seeds 40-99, not used to choose, 15 of 120 runs,
#: missed by 4 of 150 draws at 10, 1 at 30, none at 50 or 100. The largest worst case
#: over a draw's response there was 63 (41 on seeds 0-39); 100 leaves a factor of 1.6.
#: The price: the engine's draw (seed 0) runs the per-agent twins on 30 of the 80 and 38
#: of the 120 runs (15 and 21 at 10). Examples 1 and 2 at the default tolerance stay 700
#: times below it (largest response 1.4e-12): below the screen, as before.
SCREEN = 100.0


def worst_case(distances) -> np.ndarray:
    """Per instant, the sum of the per-agent twins' relative distances (each already per
    ulp): the first-order worst case over the ulp box. ``distances``: one array per agent,
    NaN where that twin was not compared (beyond its end), ``inf`` where it made a
    discrete change (a broadcast or an instant more or fewer). The sum is NaN where any
    is NaN; an ``inf`` counts as not measured (0): a change of thousands of ulps of one
    agent that adds or removes a broadcast says nothing of one ulp (the random-sign
    twins' own checks of a discrete change decide those). The centralised oracle's twins
    move one ulp, so there an instant a twin lacks does count as apart
    (:func:`consensus.centralised.simulate._oracle_worst_case`)."""
    rows = [np.asarray(d, dtype=float) for d in distances]
    n = min((len(r) for r in rows), default=0)
    out = np.zeros(n)
    for r in rows:
        r = r[:n]
        out += np.where(np.isinf(r), 0.0, r)
    return out
