"""The per-agent engine against the independent brute force on random cases (issue 24).

``tie_oracle.py`` is written from the papers (a dense grid refined by ``brentq`` for
every crossing, ``eta`` by Gauss-Legendre), sharing no code with the engine. On thirty
random cases -- random connected undirected graphs of 3-6 agents and the paper's
Examples 1 and 2, x(0) uniform in [-5, 5] -- both Seyboth rules must give the same
broadcasts: the same agents in the same order and the same times to 1e-9 (relative).

What this caught: Newton's search for the Seyboth slack's root on the piece after
the kink of ``|e|`` took ``e``'s sign from ``e`` at the kink itself, where it is zero up
to round-off. With the wrong sign (the slope of the branch before the kink) the first
step went past the root and the point beyond it was returned as the crossing: a
broadcast late or lost (seed 0, Example 1 under seyboth-dyn: 29 broadcasts to t = 3
against the oracle's 25; Example 1 under seyboth from the paper's random x(0) seed 0,
moved by 4096 ulps, broadcast agent 2 at 0.838 instead of 0.727).
"""

import numpy as np
import pytest

from consensus.distributed.engine import numba_available, simulate_distributed
from consensus.network.presets import example1, example2, random_symmetric

from tie_oracle import simulate_continuous

T_END = 3.0
SEEDS = range(30)


def _case(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 7))
    graph = (example1(), example2())[seed % 2] if seed % 3 == 0 else random_symmetric(m, seed=seed)
    return graph, rng.uniform(-5, 5, graph.n_agents)


@pytest.mark.slow
@pytest.mark.parametrize("rid", ["seyboth", "seyboth-dyn"])
@pytest.mark.parametrize("seed", SEEDS)
def test_seyboth_rules_match_the_brute_force_on_random_cases(seed, rid):
    graph, x0 = _case(seed)
    backends = ["python"] + (["numba"] if numba_available() else [])
    runs = [simulate_distributed(graph, rid, x0, t_end=T_END, tol=1e-300, check_t1=False,
                                 max_events=20000, backend=b, check_roundoff=False)
            for b in backends]
    res = runs[0]
    for other in runs[1:]:   # the two backends: the same source, the same bits
        np.testing.assert_array_equal(other.broadcast_times, res.broadcast_times)
    log = simulate_continuous(graph, rid, res.params, res.x0, T_END, "simultaneous")
    assert res.n_broadcasts == len(log) > 5
    np.testing.assert_array_equal(res.broadcast_agents, [r[0] for r in log])
    np.testing.assert_allclose(res.broadcast_times, [r[1] for r in log], rtol=1e-9, atol=1e-12)
