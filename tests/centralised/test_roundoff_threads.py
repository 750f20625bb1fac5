"""The centralised noise twin beside the run, on a second core (issue 24's cost).

:func:`simulate` (``roundoff_threads=2``, or ``None`` on a large graph that takes the
compiled event loop, with two CPUs) starts the noise twin in a worker thread with the
run: it depends on ``x(0)`` and the rule only. The result must be the sequential one to
the bit. Small runs (at most 12 agents) take the loop's plain-Python form, which holds
the GIL: the automatic choice keeps them sequential (asked for, two threads still give
the same result, only no faster).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from benchmarks.roundoff import COR6_EDGES, COR6_X0
from consensus import EXAMPLE1_X0, EXAMPLE2_X0, Graph, example1, example2, simulate
from consensus.centralised import compiled
from consensus.centralised import simulate as csim
from consensus.errors import ParameterError
from consensus.network.presets import random_strongly_connected, random_symmetric


def _same(a, b):
    for name in ("event_times", "times", "states", "x_final"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.status, a.t_final, a.message) == (b.status, b.t_final, b.message)
    assert a.T1 == b.T1 or (a.T1 != a.T1 and b.T1 != b.T1)
    assert a.horizon == b.horizon
    pa = {k: v for k, v in a.extras.get("precision", {}).items() if k not in ("check_time",
                                                                            "threads")}
    pb = {k: v for k, v in b.extras.get("precision", {}).items() if k not in ("check_time",
                                                                            "threads")}
    assert pa == pb


def _twins_seen(monkeypatch):
    """The threads noise twins run on: a twin of its own (:func:`csim._noise_twin`, the
    worker thread's) or the one in the run's loop call (``compiled._twin``, sequential)."""
    seen = []

    def spy_on(mod, name):
        real = getattr(mod, name)

        def spy(*a, **kw):
            seen.append(threading.current_thread().name)
            return real(*a, **kw)

        monkeypatch.setattr(mod, name, spy)

    spy_on(csim, "_noise_twin")
    spy_on(compiled, "_twin")
    return seen


CASES = [
    ("example1 thm5", lambda: (example1(), "thm5", EXAMPLE1_X0, {})),
    ("example2 thm8", lambda: (example2(), "thm8", EXAMPLE2_X0, {})),
    ("random symmetric 40 thm6", lambda: (random_symmetric(40, p=0.2, seed=3), "thm6",
                                          np.random.default_rng(1).uniform(-5, 5, 40), {})),
    ("random digraph 30 thm9", lambda: (random_strongly_connected(30, seed=5), "thm9",
                                        np.random.default_rng(2).uniform(-5, 5, 30), {})),
    ("random digraph 60 thm7, tight tol", lambda: (random_strongly_connected(60, seed=6), "thm7",
                                                  np.random.default_rng(3).uniform(-5, 5, 60),
                                                  dict(tol=1e-12, t_end=200.0))),
]


@pytest.mark.parametrize("name, case", CASES, ids=[c[0] for c in CASES])
def test_the_noise_twin_beside_the_run_gives_the_sequential_result(monkeypatch, name, case):
    graph, rule, x0, kw = case()
    seq = simulate(graph, rule, x0, gamma=0.9, roundoff_threads=1, **kw)
    seen = _twins_seen(monkeypatch)
    conc = simulate(graph, rule, x0, gamma=0.9, roundoff_threads=2, **kw)
    _same(seq, conc)
    assert seen == ["etc-consensus noise twin"]
    assert seq.extras["precision"]["threads"] == 1 and conc.extras["precision"]["threads"] == 2


def test_a_horizon_before_T1_handed_to_the_oracle_is_the_same_beside_the_run():
    """Issue 24's Corollary 6 case: the noise twin flags it, the oracle decides it."""
    g = Graph.from_edges(COR6_EDGES, n_agents=7)
    kw = dict(gamma=0.6, t_end=400.0)
    seq = simulate(g, "cor6", COR6_X0, roundoff_threads=1, **kw)
    conc = simulate(g, "cor6", COR6_X0, roundoff_threads=2, **kw)
    assert seq.horizon["instant"] is not None and seq.extras["precision"]["escalated"]
    _same(seq, conc)


def test_a_run_stopped_by_its_budget_is_not_checked_either_way():
    g = random_symmetric(40, p=0.2, seed=3)
    x0 = np.random.default_rng(1).uniform(-5, 5, 40)
    seq = simulate(g, "thm6", x0, gamma=0.9, max_wall_time=1e-9, roundoff_threads=1)
    conc = simulate(g, "thm6", x0, gamma=0.9, max_wall_time=1e-9, roundoff_threads=2)
    assert seq.status == "budget" and seq.horizon is None
    _same(seq, conc)


def test_the_automatic_choice(monkeypatch):
    import os

    g = example1()
    rule = csim.make_rule("thm5", gamma=0.9)
    st = rule.prepare(g, np.asarray(EXAMPLE1_X0))
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    assert csim.noise_threads_for(None, g, rule, st, EXAMPLE1_X0) == 1   # 4 agents
    assert csim.noise_threads_for(2, g, rule, st, EXAMPLE1_X0) == 2      # asked for
    assert csim.noise_threads_for(1, g, rule, st, EXAMPLE1_X0) == 1
    for bad in (0, 1.5, "x"):
        with pytest.raises(ParameterError, match="roundoff_threads"):
            csim.noise_threads_for(bad, g, rule, st, EXAMPLE1_X0)
    monkeypatch.setattr(csim, "TWIN_THREAD_AGENTS", 4)
    # 4 agents take the plain-Python form (it holds the GIL) unless the compiled loop is
    # loaded already; a thread only where the compiled loop runs
    want = 2 if compiled.numba_available() and compiled.is_ready() else 1
    assert csim.noise_threads_for(None, g, rule, st, EXAMPLE1_X0) == want
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    assert csim.noise_threads_for(None, g, rule, st, EXAMPLE1_X0) == 1   # one CPU


@pytest.mark.skipif(not compiled.numba_available(), reason="numba not installed")
@pytest.mark.parametrize("cpus, expected", [({0, 1}, 2), ({0}, 1)])
def test_simulate_takes_the_automatic_choice_on_a_compiled_run(monkeypatch, cpus, expected):
    import os

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: cpus)
    monkeypatch.setattr(csim, "TWIN_THREAD_AGENTS", 30)
    g = random_strongly_connected(30, seed=5)
    x0 = np.random.default_rng(2).uniform(-5, 5, 30)
    res = simulate(g, "thm9", x0, gamma=0.9)
    assert res.extras["event_loop"] == "numba"
    assert res.extras["precision"]["threads"] == expected
    # what --json says (the key the per-agent runs have too)
    assert res.to_dict()["roundoff_check"] == {"threads": expected,
                                               "beside_run": expected == 2}
    assert simulate(g, "thm9", x0, gamma=0.9, check_roundoff=False).to_dict()[
        "roundoff_check"] is None


def test_a_small_run_stays_sequential(monkeypatch):
    import os

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2, 3})
    seen = _twins_seen(monkeypatch)
    res = simulate(example1(), "thm5", EXAMPLE1_X0, gamma=0.9)
    assert res.extras["precision"]["threads"] == 1
    assert seen == [threading.current_thread().name]


@pytest.mark.skipif(not compiled.numba_available(), reason="numba not installed")
def test_the_dashboards_centralised_run_stays_sequential(monkeypatch):
    """Where the automatic choice would take two threads, the dashboard's run takes one."""
    import os

    from app.compute import simulation

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(csim, "TWIN_THREAD_AGENTS", 1)
    seen = _twins_seen(monkeypatch)
    g = random_strongly_connected(30, seed=5)
    res = simulation.run_simulation(g, "thm9", 0.9, None,
                                    np.random.default_rng(2).uniform(-5, 5, 30), 50.0, 1e-4)
    assert res.extras["precision"]["threads"] == 1
    assert seen == [threading.current_thread().name]
