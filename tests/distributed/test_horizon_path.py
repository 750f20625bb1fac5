"""The per-agent horizon's twins share the run's set-up (issue 24, the check's cost).

:func:`consensus.distributed.horizon.measure_horizon` runs one twin of ``x(0)`` (and a
second, partial one where the first flags an instant). On the paper's examples a run's
kernel takes well under its set-up (the rule's admissible parameters, ``lambda_2``,
``xi``, the CSR arrays of ``A`` and ``A^T``: scipy.sparse calls); the twins differ from
the run only in ``x(0)``, so they take the run's set-up and its kernel. Not a timing
test: it counts the calls.
"""

from __future__ import annotations

import numpy as np
import pytest

from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate_distributed
from consensus.distributed import engine, rules


@pytest.mark.parametrize("graph, x0, rule, tol, n_runs", [
    (example1(), EXAMPLE1_X0, "seyboth", 1e-4, 2),        # decided to T1: one twin
    # a horizon: one twin per agent (the worst case over the ulp box) and the second twin
    (example1(), EXAMPLE1_X0, "seyboth", 1e-10, 3 + 4),
    (example2(), EXAMPLE2_X0, "seyboth-dyn", 1e-10, 3 + 7)])
def test_the_twins_share_the_runs_set_up_and_kernel(monkeypatch, graph, x0, rule, tol, n_runs):
    calls = {"adjacency": 0, "resolve": 0, "xi": 0, "csr": 0}
    kernels_used = []

    def count(name, fn):
        def wrapped(*a, **kw):
            calls[name] += 1
            return fn(*a, **kw)
        return wrapped

    monkeypatch.setattr(engine, "adjacency_csr", count("adjacency", engine.adjacency_csr))
    monkeypatch.setattr(engine, "_xi", count("xi", engine._xi))
    monkeypatch.setattr(rules.DistributedRule, "resolve",
                        count("resolve", rules.DistributedRule.resolve))
    real_prepare = engine.prepare_arrays

    def prepare(*a, csr=None, **kw):
        calls["csr"] += csr is None
        st = real_prepare(*a, csr=csr, **kw)
        kernels_used.append(st["csr"])
        return st

    monkeypatch.setattr(engine, "prepare_arrays", prepare)
    res = simulate_distributed(graph, rule, x0, tol=tol)
    assert (res.horizon["instant"] is None) == (n_runs == 2)
    # the run and its twins: one set-up, n_runs runs on the same CSR arrays
    assert calls == {"adjacency": 1, "resolve": 1, "xi": 1, "csr": 1}, calls
    assert len(kernels_used) == n_runs and all(c is kernels_used[0] for c in kernels_used)


@pytest.mark.parametrize("graph, x0, rule, t_end", [
    (example1(), EXAMPLE1_X0, "seyboth", 200.0),
    (example2(), EXAMPLE2_X0, "seyboth-dyn", 50.0)])
def test_a_twin_is_the_run_simulate_distributed_makes_from_its_x0(graph, x0, rule, t_end):
    """Sharing the set-up changes nothing: a twin's log is that of a fresh call. A twin
    is an :class:`engine.TwinRun` (its log, ``T1``, final time and status, no
    :class:`DistributedResult` built), and each of its fields is the fresh call's."""
    from consensus.distributed.horizon import TWIN_ULPS

    g, x0 = graph, np.asarray(x0)
    twins = []
    real = engine._run

    def spy(setup, x, **kw):
        out = real(setup, x, **kw)
        twins.append((x, kw, out))
        return out

    import unittest.mock as mock

    with mock.patch.object(engine, "_run", spy):
        res = simulate_distributed(g, rule, x0, t_end=t_end, tol=1e-10)
    m = g.n_agents
    # the run, the first twin, one twin per agent (to the flagged instant), the second twin
    assert res.horizon["kind"] == "x0" and len(twins) == 3 + m
    assert isinstance(twins[0][2], engine.DistributedResult)
    for x, kw, out in twins[1:]:
        assert isinstance(out, engine.TwinRun)
        fresh = simulate_distributed(g, rule, x, check_roundoff=False, check=False,
                                     **{k: v for k, v in kw.items()
                                        if k not in ("max_wall_time", "twin")})
        assert np.array_equal(out.broadcast_times, fresh.broadcast_times)
        assert np.array_equal(out.broadcast_agents, fresh.broadcast_agents)
        assert out.status == fresh.status and out.t_final == fresh.t_final
        assert out.T1 == fresh.T1 or (out.T1 != out.T1 and fresh.T1 != fresh.T1)
    # the per-agent and second twins stop after the flagged instant's broadcasts and one
    # more round
    n_first = len(twins[1][2].broadcast_times)
    assert all(t[1]["max_events"] < n_first for t in twins[2:])
    moved = np.abs(twins[1][0] - x0) / np.spacing(np.abs(x0))
    assert np.allclose(moved, TWIN_ULPS[0])
    for i, (x, kw, out) in enumerate(twins[2:2 + m]):        # agent i alone, by N1 ulps
        want = np.zeros(m)
        want[i] = TWIN_ULPS[0]
        assert np.allclose(np.abs(x - x0) / np.spacing(np.abs(x0)), want)
    assert np.allclose(np.abs(twins[-1][0] - x0) / np.spacing(np.abs(x0)), TWIN_ULPS[1])


def test_the_per_instant_maxima_are_those_of_a_plain_maximum_at():
    """The run's log is read once for both twins (:class:`horizon._Log`) and an instant's
    largest distance is one ``reduceat`` over its broadcasts: the same numbers as
    ``np.maximum.at`` over :attr:`broadcast_instants`, shared instants included."""
    from consensus.distributed import horizon
    from consensus.network.presets import path_graph

    rng = np.random.default_rng(3)
    for res in (simulate_distributed(example2(), "seyboth", EXAMPLE2_X0, tol=1e-10,
                                     check_roundoff=False),
                simulate_distributed(path_graph(4), "seyboth", np.array([2.0, 1.0, -1.0, -2.0]),
                                     check_roundoff=False)):
        log = horizon._Log(res)
        assert np.array_equal(log.times, res.event_times)
        assert np.array_equal(log.inst, res.broadcast_instants) and log.starts is not None
        r = rng.exponential(size=len(res.broadcast_times))
        r[rng.random(len(r)) < 0.2] = np.inf
        r[rng.random(len(r)) < 0.2] = 0.0
        plain = np.zeros(len(res.event_times))
        np.maximum.at(plain, res.broadcast_instants, r)
        assert np.array_equal(horizon._per_instant(log, r), plain)
    assert res.n_shared > 0      # the symmetric x(0): broadcasts that share their instant


def test_a_twin_whose_log_outgrows_its_reservation_is_the_same_run():
    """A twin's log is reserved to about the run's length (``_run(..., twin=n)``) and
    grown like any log: a twin reserved for one broadcast that makes thousands (more
    than a chunk of the kernel) is the run the plain call makes, to the bit."""
    from consensus.network.presets import path_graph

    g = path_graph(20)
    rule = rules.make_distributed_rule("seyboth")
    A = engine.adjacency_csr(g)
    setup = engine._Setup(g, rule, A, rule.resolve(g, A, check=True), engine.kernels("auto"))
    x = np.random.default_rng(1).uniform(-5, 5, g.n_agents)
    kw = dict(t_end=400.0, tol=1e-8, max_events=100_000, max_wall_time=None, zeno_patience=40,
              zeno_ratio=0.9, check_t1=True, ties="simultaneous")
    full = engine._run(setup, x, **kw)
    twin = engine._run(setup, x, **kw, twin=1)
    assert isinstance(twin, engine.TwinRun) and len(twin.broadcast_times) > 2000
    assert np.array_equal(twin.broadcast_times, full.broadcast_times)
    assert np.array_equal(twin.broadcast_agents, full.broadcast_agents)
    assert (twin.T1, twin.t_final, twin.status) == (full.T1, full.t_final, full.status) or (
        twin.T1 != twin.T1 and full.T1 != full.T1 and twin.status == full.status)


def test_the_comparisons_helpers_are_numpys():
    """The linearity test's median (:func:`horizon._median`) is ``np.median`` to the bit
    (odd and even counts, ties, infinite ratios); the twins' signs (:func:`horizon._signs`,
    drawn once per seed and size) are ``balanced_signs(default_rng(seed))``'s and read-only; a log out of
    time order (no engine's) falls back to ``np.unique`` and ``np.maximum.at``."""
    from types import SimpleNamespace

    from consensus.distributed import horizon

    rng = np.random.default_rng(7)
    for k in range(1, 21):
        for _ in range(20):
            v = rng.choice([rng.exponential(), 16.0, 0.5, np.inf], size=k) * (rng.random(k) + 0.01) ** 3
            assert horizon._median(v) == float(np.median(v))
    for seed, m in ((0, 8), (0, 7), (3, 20)):
        s = horizon._signs(seed, m)
        assert np.array_equal(s, horizon.balanced_signs(np.random.default_rng(seed), m))
        assert not s.flags.writeable and horizon._signs(seed, m) is s
    t = np.array([0.5, 0.25, 0.5, 1.0, 0.25])
    log = horizon._Log(SimpleNamespace(broadcast_agents=np.array([0, 1, 1, 0, 0]),
                                       broadcast_times=t, n_agents=2))
    times, inv = np.unique(t, return_inverse=True)
    assert log.starts is None and np.array_equal(log.times, times)
    assert np.array_equal(log.inst, inv) and list(log.rank) == [0, 0, 1, 1, 2]
    r = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert list(horizon._per_instant(log, r)) == [5.0, 3.0, 4.0]


def test_only_an_integer_seed_reuses_its_signs(monkeypatch):
    """``seed=None`` means fresh signs at every call: it never takes the cache."""
    from consensus.distributed import horizon

    g, x0 = example1(), np.asarray(EXAMPLE1_X0)
    res = simulate_distributed(g, "seyboth", x0, check_roundoff=False)

    def sim(x, **kw):
        return simulate_distributed(g, "seyboth", x, check_roundoff=False, **kw)

    used = []
    real = horizon._signs
    monkeypatch.setattr(horizon, "_signs", lambda s, m: used.append(s) or real(s, m))
    assert "instant" in horizon.measure_horizon(res, sim, seed=None) and used == []
    assert "instant" in horizon.measure_horizon(res, sim, seed=np.int64(3)) and used == [3]
