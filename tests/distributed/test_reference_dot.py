"""The per-agent run's reference ``xi^T x(0)`` is the same on every machine.

It was a BLAS ``ddot``, which splits long vectors over its threads: at 10^6 agents
its last bits depended on the CPUs the process could use (0.0015925646368440778 on
one, 0.001592564636844109 on two), and with them ``t_final``, the drift and the
consensus value. It is now the correctly rounded sum of the products, checked here
against exact rational arithmetic.
"""

from fractions import Fraction

import numpy as np

from consensus import simulate_distributed
from consensus.distributed.engine import xi_dot
from consensus.network.presets import random_symmetric


def _exact(xi, x):
    """``sum(fl(xi_i x_i))`` in rationals, rounded once."""
    return float(sum(Fraction(float(p)) for p in np.multiply(xi, x)))


def test_xi_dot_is_the_correctly_rounded_sum_of_the_products():
    rng = np.random.default_rng(3)
    for n in (1, 7, 1000, 100_000):
        xi = rng.dirichlet(np.ones(n))
        x = rng.uniform(-5, 5, n) * 10.0 ** rng.integers(-8, 8, n)   # cancellation
        assert xi_dot(xi, x) == _exact(xi, x)


def test_a_runs_reference_consensus_value_and_drift_use_it():
    g = random_symmetric(30, seed=2)
    x0 = np.random.default_rng(5).uniform(-5, 5, 30) * 10.0 ** np.arange(-15, 15)
    res = simulate_distributed(g, "seyboth", x0, check_roundoff=False, max_events=200)
    assert res.reference == _exact(res.xi, x0)
    assert res.consensus_value == _exact(res.xi, res.x_final)
    assert res.drift == _exact(res.xi, res.x_final - res.reference)
