"""The decision horizon's first twin beside the run, on a second core (issue 24's cost).

:func:`simulate_distributed` (``roundoff_threads=2``, or ``None`` on a large run of the
compiled kernel with two CPUs) starts the first twin of ``x(0)`` in a worker thread at
the same time as the run: the twin depends on ``x(0)``, the signs and the set-up only.
The result must be the sequential one to the bit: the run's log and every field of the
horizon, on several rules, graphs and ties, a horizon before ``T1`` and a run stopped by
``max_wall_time``. The automatic choice stays sequential for small runs, on one CPU and
in the dashboard (a web worker must not take a second core).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from benchmarks.distributed import sparse_graph
from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate_distributed
from consensus.distributed import engine
from consensus.distributed.horizon import TWIN_ULPS
from consensus.errors import ParameterError
from consensus.network.presets import (random_spanning_tree_digraph,
                                       random_strongly_connected, random_symmetric)

BACKENDS = ["python"] + (["numba"] if engine.numba_available() else [])


def _x0(m, seed):
    return np.random.default_rng(seed).uniform(-5, 5, m)


def _same(a, b):
    """Every field of the two results that does not measure time is the same, bit for bit."""
    for name in ("broadcast_agents", "broadcast_times", "broadcast_values", "broadcast_steps",
                 "x_final"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.status, a.t_final, a.message, a.ties) == (b.status, b.t_final, b.message, b.ties)
    assert a.T1 == b.T1 or (a.T1 != a.T1 and b.T1 != b.T1)
    assert a.horizon is not None and set(a.horizon) == set(b.horizon)
    for k, v in a.horizon.items():
        w = b.horizon[k]
        assert v == w or (isinstance(v, float) and v != v and w != w), (k, v, w)


def _threads_seen(monkeypatch):
    """Spy on the engine's runs: per run, whether it was a twin and on which thread."""
    seen = []
    real = engine._run

    def spy(setup, x, **kw):
        out = real(setup, x, **kw)
        seen.append((kw.get("twin") is not None, threading.current_thread().name, out))
        return out

    monkeypatch.setattr(engine, "_run", spy)
    return seen


CASES = [
    ("example1 seyboth tol 1e-10 (a horizon before T1)",
     lambda: (example1(), "seyboth", EXAMPLE1_X0, dict(t_end=200.0, tol=1e-10))),
    ("example1 seyboth tol 1e-4 (decided to T1)",
     lambda: (example1(), "seyboth", EXAMPLE1_X0, dict(tol=1e-4))),
    ("example2 seyboth-dyn tol 1e-10",
     lambda: (example2(), "seyboth-dyn", EXAMPLE2_X0, dict(tol=1e-10))),
    ("random symmetric dfj-dist",
     lambda: (random_symmetric(12, seed=4), "dfj-dist", _x0(12, 1), dict(t_end=30.0))),
    ("random symmetric dfj-dyn, sequential ties",
     lambda: (random_symmetric(10, seed=7), "dfj-dyn", _x0(10, 2),
              dict(t_end=30.0, ties="sequential"))),
    ("random digraph seyboth, tol 1e-9",
     lambda: (random_strongly_connected(9, seed=2), "seyboth", _x0(9, 3),
              dict(t_end=80.0, tol=1e-9))),
    ("spanning-tree digraph seyboth-dyn",
     lambda: (random_spanning_tree_digraph(8, seed=1), "seyboth-dyn", _x0(8, 4),
              dict(t_end=40.0))),
    ("sampled seyboth (period 0.05)",
     lambda: (random_symmetric(8, seed=3), "seyboth", _x0(8, 5),
              dict(t_end=40.0, period=0.05))),
]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name, case", CASES, ids=[c[0] for c in CASES])
def test_the_first_twin_beside_the_run_gives_the_sequential_result(monkeypatch, name, case,
                                                                     backend):
    graph, rule, x0, kw = case()
    seq = simulate_distributed(graph, rule, x0, backend=backend, roundoff_threads=1, **kw)
    seen = _threads_seen(monkeypatch)
    conc = simulate_distributed(graph, rule, x0, backend=backend, roundoff_threads=2, **kw)
    _same(seq, conc)
    assert seq.extras["check_threads"] == 1 and conc.extras["check_threads"] == 2
    # the run on the caller's thread, the first twin on the worker, the second (if any) after
    main = threading.current_thread().name
    assert [s[:2] for s in seen[:2]] == [(True, "etc-consensus first twin"), (False, main)] or \
        [s[:2] for s in seen[:2]] == [(False, main), (True, "etc-consensus first twin")]
    assert all(s[:2] == (True, main) for s in seen[2:])
    if seq.horizon["instant"] is None and seq.horizon["ulps"] == TWIN_ULPS:
        assert len(seen) == 2                   # decided: no second twin


def test_a_horizon_before_T1_is_found_the_same_way_beside_the_run():
    kw = dict(t_end=200.0, tol=1e-10)
    seq = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, roundoff_threads=1, **kw)
    conc = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, roundoff_threads=2, **kw)
    k = seq.horizon["instant"]
    assert k is not None and k < seq._to_T1() and seq.horizon["kind"] == "x0"
    _same(seq, conc)


@pytest.mark.skipif(not engine.numba_available(), reason="numba not installed")
def test_a_run_stopped_by_max_wall_time_is_the_same_beside_the_twin():
    """A budget so small that every run stops after its first chunk of the kernel (20
    broadcasts per agent: 1.2 10^5 here, many milliseconds): sequentially the twins get the
    1 ms the call leaves them, beside the run they share its deadline; both stop after
    one chunk, so the logs compared are the same."""
    g = sparse_graph(6000)
    x0 = _x0(6000, 8)
    kw = dict(t_end=1e6, tol=1e-12, max_events=10**7, max_wall_time=1e-6, alpha=0.05)
    seq = simulate_distributed(g, "seyboth", x0, roundoff_threads=1, **kw)
    conc = simulate_distributed(g, "seyboth", x0, roundoff_threads=2, **kw)
    assert seq.status == "budget" and seq.n_broadcasts == 20 * 6000
    _same(seq, conc)


def test_the_twin_beside_the_run_shares_the_calls_deadline(monkeypatch):
    """The first twin runs in its thread to the call's deadline (``max_wall_time`` from
    the start of both), not to a budget of its own."""
    seen = []
    real = engine._run

    def spy(setup, x, **kw):
        seen.append(dict(kw))
        return real(setup, x, **kw)

    monkeypatch.setattr(engine, "_run", spy)
    simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, max_wall_time=30.0,
                         roundoff_threads=2)
    twin = [kw for kw in seen if kw.get("deadline") is not None]
    assert len(twin) == 1 and twin[0]["max_wall_time"] is None
    assert twin[0]["stop"] is not None


@pytest.mark.skipif(not engine.numba_available(), reason="numba not installed")
def test_an_error_in_the_run_stops_the_twin_and_joins_its_thread(monkeypatch):
    real = engine._run
    twins = []

    def spy(setup, x, **kw):
        if kw.get("twin") is None:
            raise KeyboardInterrupt
        out = real(setup, x, **kw)
        twins.append(out)
        return out

    monkeypatch.setattr(engine, "_run", spy)
    g = sparse_graph(6000)
    with pytest.raises(KeyboardInterrupt):
        simulate_distributed(g, "seyboth", _x0(6000, 9), t_end=1e6, tol=1e-12,
                             max_events=10**7, alpha=0.05, roundoff_threads=2)
    assert not any(t.name == "etc-consensus first twin" for t in threading.enumerate())
    assert len(twins) == 1 and twins[0].status == "budget"     # stopped after a chunk
    assert len(twins[0].broadcast_times) < 10**7


# ------------------------------------------------------------- the automatic choice
def test_the_automatic_choice(monkeypatch):
    big = engine.TWIN_THREAD_AGENTS
    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: {0, 1})
    assert engine.roundoff_threads_for(None, "numba", big) == 2
    assert engine.roundoff_threads_for(None, "numba", big - 1) == 1      # a small run
    assert engine.roundoff_threads_for(None, "python", 10 * big) == 1    # holds the GIL
    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: {3})
    assert engine.roundoff_threads_for(None, "numba", 10 * big) == 1     # one CPU
    assert engine.roundoff_threads_for(2, "python", 4) == 2              # asked for
    assert engine.roundoff_threads_for(1, "numba", 10 * big) == 1
    assert engine.roundoff_threads_for(5, "numba", 4) == 2
    for bad in (0, -1, 1.5, "two"):
        with pytest.raises(ParameterError, match="roundoff_threads"):
            engine.roundoff_threads_for(bad, "numba", 4)


@pytest.mark.skipif(not engine.numba_available(), reason="numba not installed")
@pytest.mark.parametrize("cpus, threshold, expected", [({0, 1}, 4, 2), ({0}, 4, 1),
                                                       ({0, 1}, 10**9, 1)])
def test_simulate_distributed_takes_the_automatic_choice(monkeypatch, cpus, threshold, expected):
    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: cpus)
    monkeypatch.setattr(engine, "TWIN_THREAD_AGENTS", threshold)
    res = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, backend="numba")
    assert res.extras["check_threads"] == expected
    assert res.to_dict(summary=True)["roundoff_check"] == {"threads": expected,
                                                           "beside_run": expected == 2}


def test_a_small_run_and_no_check_stay_sequential(monkeypatch):
    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3})
    res = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0)
    assert res.extras["check_threads"] == 1
    seen = _threads_seen(monkeypatch)
    off = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, check_roundoff=False,
                               roundoff_threads=2)
    assert off.horizon is None and len(seen) == 1 and off.to_dict()["roundoff_check"] is None


@pytest.mark.skipif(not engine.numba_available(), reason="numba not installed")
def test_the_dashboards_per_agent_run_stays_sequential(monkeypatch):
    """Where the automatic choice would take two threads (two CPUs, any size), the
    dashboard's run still takes one."""
    from app.compute.distributed import run_distributed

    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(engine, "TWIN_THREAD_AGENTS", 1)
    seen = _threads_seen(monkeypatch)
    res = run_distributed(example1(), "seyboth", {}, EXAMPLE1_X0, 50.0, 1e-4)
    assert res.horizon is not None and res.extras["check_threads"] == 1
    main = threading.current_thread().name
    assert all(name == main for _, name, _ in seen)


def test_the_cli_json_says_whether_the_check_ran_beside_the_run(capsys, monkeypatch):
    import json

    from consensus.cli.commands import main

    monkeypatch.setattr(engine.os, "sched_getaffinity", lambda pid: {0})
    assert main(["simulate", "--graph", "example1", "--rule", "seyboth", "--json",
                 "--summary"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["roundoff_check"] == {"threads": 1, "beside_run": False}
    assert main(["simulate", "--graph", "example1", "--rule", "seyboth", "--json",
                 "--summary", "--no-roundoff-check"]) == 0
    assert json.loads(capsys.readouterr().out)["roundoff_check"] is None
