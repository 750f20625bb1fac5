"""The worst case over the ulp box (consensus/decided.py), the sum both engines' small-graph
horizons take: what it adds, what it leaves out and where it stops."""

from __future__ import annotations

import numpy as np

from consensus.decided import worst_case


def test_the_sum_of_the_per_agent_responses_is_the_worst_signs_change():
    # a linear model: instant k moves by sum_i g_ki dx_i; over |dx_i| <= 1 the largest
    # change is sum_i |g_ki|, which the worst of the 2^m sign vectors reaches
    rng = np.random.default_rng(0)
    g = rng.normal(size=(3, 12))          # 3 agents, 12 instants
    per_agent = [np.abs(g[i]) for i in range(3)]
    signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
    brute = np.abs(signs @ g).max(axis=0)
    assert np.allclose(worst_case(per_agent), brute)


def test_nan_is_not_compared_and_inf_is_not_measured():
    a = np.array([1e-10, 2e-10, np.nan, 4e-10])
    b = np.array([1e-10, np.inf, 3e-10, 1e-10])
    c = np.array([0.0, 0.0, 0.0, 0.0, 5.0])    # a longer log: cut to the shortest
    out = worst_case([a, b, c])
    assert len(out) == 4 and out[0] == 2e-10 and out[1] == 2e-10
    assert np.isnan(out[2]) and out[3] == 5e-10
    assert worst_case([]).shape == (0,)

