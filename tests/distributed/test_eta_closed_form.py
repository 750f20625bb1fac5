"""The dynamic rules' eta (eta' = -beta eta + S) in closed form, against 50-digit mpmath,
over every beta the admissible ranges allow (issue 18: dfj-dyn with beta = 1e-300 divided
by zero; beta = 1e-6 lost every digit of the quadratic term)."""

import math

import mpmath
import numpy as np
import pytest

from consensus import simulate_distributed
from consensus.distributed import _kernels as K
from consensus.network import presets


def _exact_conv(A, B, C, beta, s):
    """int_0^s e^{-beta (s - r)} (A + B r + C r^2) dr, and the same with |A|, |B|, |C| (the
    scale of the answer), by the textbook closed form at enough digits to survive its
    cancellation (independent of the kernel's series)."""
    beta, s = mpmath.mpf(beta), mpmath.mpf(s)
    x = beta * s
    lost = max(0, int(-mpmath.log10(x))) if x < 1 else 0
    with mpmath.workdps(60 + 3 * lost):
        def conv(a, b, c):
            a, b, c = mpmath.mpf(a), mpmath.mpf(b), mpmath.mpf(c)
            q0 = a / beta - b / beta**2 + 2 * c / beta**3
            qs = (a + b * s + c * s * s) / beta - (b + 2 * c * s) / beta**2 + 2 * c / beta**3
            return qs - q0 * mpmath.exp(-beta * s)
        return conv(A, B, C), conv(abs(A), abs(B), abs(C))


BETAS = [1e-300, 1e-150, 1e-20, 1e-6, 1e-3, 0.5, 1.0, 3.0, 1e3, 1e20, 1e300]
SPANS = [1e-12, 1e-4, 0.3, 1.0, 7.0, 1e3]


@pytest.mark.parametrize("beta", BETAS)
def test_poly_conv_matches_50_digits(beta):
    rng = np.random.default_rng(int(-math.log10(beta) * 7) % 1000)
    for s in SPANS:
        for _ in range(4):
            A, B, C = rng.normal(size=3) * 10.0 ** rng.integers(-3, 4, size=3)
            got = K._poly_conv(A, B, C, beta, s)
            want, scale = _exact_conv(A, B, C, beta, s)
            assert math.isfinite(got)
            assert abs(got - float(want)) <= 4e-15 * float(scale), (A, B, C, beta, s, got, want)


@pytest.mark.parametrize("alpha,beta", [(0.5, 0.5), (0.5, 0.5 + 1e-13), (0.5, 0.6), (1e-300, 1e300),
                                        (1e300, 1e-300), (2.0, 1e-300), (1e-8, 3.0)])
def test_exp_diff_matches_50_digits(alpha, beta):
    for s in SPANS:
        got = K._exp_diff(alpha, beta, s)
        a, b, ss = mpmath.mpf(alpha), mpmath.mpf(beta), mpmath.mpf(s)
        with mpmath.workdps(700):
            want = ss * mpmath.exp(-a * ss) if a == b else \
                (mpmath.exp(-a * ss) - mpmath.exp(-b * ss)) / (b - a)
        assert math.isfinite(got)
        assert abs(got - float(want)) <= 4e-15 * abs(float(want)) + 1e-300, (alpha, beta, s, got, want)


@pytest.mark.parametrize("rule,params", [("dfj-dyn", dict(beta=1e-300, theta=1e300)),
                                         ("dfj-dyn", dict(beta=1e-6)),
                                         ("seyboth-dyn", dict(beta=1e-300, theta=1e300))])
def test_extreme_beta_ends_with_a_status(rule, params):
    """The run the dashboard answered with 'ZeroDivisionError' ends with a status (its
    events checked against an RK4 integration of eta in tests/distributed/test_async_engine.py
    at beta = 1e-6 and 1e-300)."""
    g = presets.random_symmetric(30, p=0.2, seed=1)
    x0 = np.random.default_rng(0).uniform(-5, 5, 30)
    res = simulate_distributed(g, rule, x0, t_end=20.0, tol=1e-4, max_events=5000, **params)
    assert res.status in {"converged", "t_end", "max_events", "zeno"}
    assert np.all(np.isfinite(res.broadcast_times))
    assert np.all(np.diff(res.broadcast_times) >= 0)
