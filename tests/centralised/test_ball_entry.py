"""Continuous control's ``T1`` without scipy.optimize (issue 20, start-up by what a command uses).

The entry of ``||expm(L s) z|| - tol`` into the ball was refined by ``scipy.optimize.brentq``
(importing scipy.optimize: 0.13 s of ``reproduce --table 4``'s start-up, and one
``scipy.linalg.expm`` per evaluation: 540 calls for Table 4's 50 runs, 12 ms each under
load with threaded BLAS). It is now the root of the exact exponential-polynomial
``||V e^{w s} V^-1 z||`` (:mod:`consensus.centralised.ball_entry`), every run of a window
at once. The oracle is mpmath at 40 digits from the same float64 left state; the bound is
the root finder's own ``xtol + rtol t`` plus the float64 evaluation's error (a rounding
bound ``4 m eps kappa ||z||`` on the propagated deviation) over the oracle's slope.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from consensus.centralised import ball_entry
from consensus.centralised.ball_entry import bracketed_roots, deviation_propagator
from consensus.readwrite.spec import parse_graph_spec as preset

EPS = np.finfo(float).eps
TOL = 1e-4


def _dense(g):
    L = g.laplacian
    return np.asarray(L.toarray() if hasattr(L, "toarray") else L, dtype=float)


def _sample_bound(s, m, xnorm, slope):
    """The error of a ``T1`` bracketed by the 4,000-sample propagation of the first window:
    ``j`` products by ``expm(L h)`` to reach ``s`` (``h = 50 / 4000``), each ``4 m eps``
    relative of ``||x|| <= xnorm``, over the slope; plus the root finder's tolerance."""
    steps = math.ceil(s / (50.0 / 4000))
    return 1e-14 + 4 * EPS * s + steps * 4 * m * EPS * xnorm / slope


def _oracle_root(L, z, t_guess, tol):
    """The root of ``||expm(L s) z|| - tol`` at 40 digits (``z`` taken exactly), and the
    slope of ``||expm(L s) z||`` there."""
    with mp.workdps(40):
        Lm, zm = mp.matrix(L.tolist()), mp.matrix([mp.mpf(float(v)) for v in z])
        f = lambda s: mp.norm(mp.expm(Lm * s) * zm) - mp.mpf(tol)
        s = mp.findroot(f, mp.mpf(t_guess))
        h = mp.mpf("1e-15")
        slope = (f(s + h) - f(s - h)) / (2 * h)
        return float(s), abs(float(slope))


@pytest.mark.parametrize("name", ["example1", "example2", "ring:6", "sym:7:3"])
@pytest.mark.parametrize("eig", [True, False], ids=["eigen", "expm"])
def test_the_entry_is_the_exact_root_from_the_same_state(monkeypatch, name, eig):
    """Both evaluations (the eigen decomposition; ``expm`` when it is refused) find the
    root of the exact exponential from the same float64 deviations, to the bound."""
    if not eig:
        monkeypatch.setattr(ball_entry, "EIG_CONDITION", 0.0)
    g = preset(name)
    L = _dense(g)
    m = g.n_agents
    rng = np.random.default_rng(7)
    Z = rng.normal(size=(m, 5))
    Z -= np.outer(np.ones(m), g.diagnostics.xi @ Z)  # deviations: xi^T z = 0, so z decays
    Z *= 3 * TOL / np.linalg.norm(Z, axis=0)  # outside the ball, entering it soon
    apply = deviation_propagator(L)
    gap = lambda S, idx: np.linalg.norm(apply(S, Z[:, idx]), axis=0) - TOL
    idx = np.arange(Z.shape[1])
    hi = np.full(Z.shape[1], 1.0)
    while np.any(gap(hi, idx) > 0):          # a bracket [0, hi] for every column
        hi = np.where(gap(hi, idx) > 0, 2 * hi, hi)
    T = bracketed_roots(gap, np.zeros_like(hi), hi, gap(np.zeros_like(hi), idx), gap(hi, idx))
    w, V = np.linalg.eig(L)
    kappa = np.linalg.norm(V) * np.linalg.norm(np.linalg.inv(V)) if eig else 1.0
    for r in idx:
        s, slope = _oracle_root(L, Z[:, r], T[r], TOL)
        bound = 1e-14 + 4 * EPS * s + 4 * m * EPS * kappa * np.linalg.norm(Z[:, r]) / slope
        assert abs(T[r] - s) <= bound, (name, r, T[r], s, bound)


def test_a_defective_laplacian_takes_the_exponential():
    """A directed path's ``L`` (agent i listens to i - 1) is a Jordan block: its
    eigenvectors are parallel, so the eigen decomposition is refused, ``expm`` evaluates
    the deviation, and continuous control still converges at the exact entry."""
    from scipy.linalg import expm

    from consensus import Graph, simulate

    A = np.diag(np.ones(4), -1)
    L = _dense(Graph.from_adjacency(A))
    z = np.linspace(-1.0, 1.0, 5)[:, None]
    got = deviation_propagator(L)(np.array([0.7]), z)
    np.testing.assert_array_equal(got[:, 0], expm(L * 0.7) @ z[:, 0])
    res = simulate(Graph.from_adjacency(A), "continuous", np.linspace(-1.0, 1.0, 5), tol=TOL)
    assert res.status == "converged"
    s, slope = _oracle_root(L, np.linspace(-1.0, 1.0, 5) - res.consensus_value, res.T1, TOL)
    assert abs(res.T1 - s) <= _sample_bound(s, 5, 1.0 * math.sqrt(5), slope)


def test_bracketed_roots_on_known_roots():
    """``exp(-t) - c`` has the root ``-log c``; each bracket ends within its tolerance of
    it, on ``fb``'s side, whichever end is positive."""
    c = np.array([0.5, 0.1, 0.9, 1e-3])
    f = lambda T, idx: np.exp(-T) - c[idx]
    a, b = np.zeros(4), np.full(4, 10.0)
    T = bracketed_roots(f, a, b, f(a, np.arange(4)), f(b, np.arange(4)))
    exact = -np.log(c)
    assert np.all(np.abs(T - exact) <= 1e-14 + 4 * EPS * exact + 2 * EPS * exact)
    assert np.all(f(T, np.arange(4)) <= 0)
    g = lambda T, idx: c[idx] - np.exp(-T)            # the other sign convention
    T2 = bracketed_roots(g, a, b, g(a, np.arange(4)), g(b, np.arange(4)))
    assert np.all(np.abs(T2 - exact) <= 1e-14 + 6 * EPS * exact)
    assert math.isclose(float(bracketed_roots(f, [0.0], [math.log(2) * 2], [0.5], [-0.25])[0]),
                        math.log(2), rel_tol=1e-13)


def test_table4_continuous_row_against_the_oracle():
    """The continuous row of Table 4 (runs 0-5 of seed 0): each run's ``T1`` against
    mpmath's ``expm`` from ``x(0)`` at 40 digits, within the error of the samples that
    bracket it (:func:`_sample_bound`, ``||x|| <= 5 sqrt(m)``)."""
    from consensus.analysis.experiments import initial_states
    from consensus.centralised.simulate import continuous_T1

    g = preset("example1")
    L, m = _dense(g), g.n_agents
    X0 = initial_states(m, 6, 0)
    nu = X0 @ g.diagnostics.xi
    T = continuous_T1(g.laplacian, X0, nu, TOL, 50.0)
    with mp.workdps(40):
        Lm = mp.matrix(L.tolist())
        xi = [mp.mpf(float(v)) for v in g.diagnostics.xi]
        for r in range(len(X0)):
            x0 = mp.matrix([mp.mpf(float(v)) for v in X0[r]])
            n = mp.fsum(a * b for a, b in zip(xi, x0))
            ones = mp.matrix([n] * m)
            f = lambda t: mp.norm(mp.expm(Lm * t) * x0 - ones) - mp.mpf(TOL)
            s = mp.findroot(f, mp.mpf(float(T[r])))
            slope = abs(float((f(s + mp.mpf("1e-15")) - f(s - mp.mpf("1e-15"))) / mp.mpf("2e-15")))
            bound = _sample_bound(float(s), m, 5 * math.sqrt(m), slope)
            assert abs(T[r] - float(s)) <= bound, (r, T[r], float(s), bound)


@pytest.mark.parametrize("name", ["example1", "example2", "ring:6", "sym:7:3", "scc:8:2", "star:5"])
def test_the_modal_samples_find_the_stepped_search_s_t1(monkeypatch, name):
    """Up to ``_MODAL_AGENTS`` agents a window's samples come from the eigen decomposition
    (no scipy.linalg: issue 20's start-up), above from ``expm(L h)`` stepped; both search
    the same exponential, so their ``T1`` agree to the samples' error."""
    from consensus.analysis.experiments import initial_states
    from consensus.centralised import simulate as sim

    g = preset(name)
    X0 = initial_states(g.n_agents, 20, 3)
    nu = X0 @ g.diagnostics.xi
    modal = sim.continuous_T1(g.laplacian, X0, nu, TOL, 200.0)
    monkeypatch.setattr(sim, "_MODAL_AGENTS", 0)
    stepped = sim.continuous_T1(g.laplacian, X0, nu, TOL, 200.0)
    assert np.all(np.isfinite(modal))
    assert np.allclose(modal, stepped, rtol=1e-9, atol=0)


@pytest.mark.parametrize("name", ["example1", "example2", "ring:6"])
def test_the_modal_samples_of_a_run_do_not_depend_on_the_batch(name):
    """Summed mode by mode, not one BLAS product (which OpenBLAS splits over its threads
    when the batch is large: a dask worker's single thread then rounded Table 4's
    continuous row differently): each run's samples are the same alone or in a batch."""
    g = preset(name)
    samples = deviation_propagator(_dense(g)).samples
    Z = np.random.default_rng(5).uniform(-5, 5, (g.n_agents, 60))
    S = np.linspace(0.0, 50.0, 4001)
    batch = samples(S, Z)
    alone = np.concatenate([samples(S, Z[:, [r]]) for r in range(Z.shape[1])], axis=2)
    assert np.array_equal(batch, alone)
