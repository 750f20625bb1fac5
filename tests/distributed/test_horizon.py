"""The decision horizon of a per-agent run (issue 24, consensus.distributed.horizon).

The sensitive case is constructed: seyboth on Example 1 run to a tight tolerance
(1e-10), where the model amplifies a change of x(0) by about 1e9 before T1. Its
horizon is checked against the independent brute-force simulator of
tests/distributed/tie_oracle.py (written from the papers, not from the engine):
the oracle's own twins, moved by 2^16 ulps with the same signs, must first move an
instant by more than 1e-9 per ulp at the engine's horizon. An engine that makes
errors of its own must not report them as the model's horizon.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from consensus import EXAMPLE1_X0, example1, example2, EXAMPLE2_X0, simulate_distributed
from consensus.distributed import engine
from consensus.distributed.horizon import HORIZON_TOL, balanced_signs, matched_distances

from tie_oracle import simulate_continuous

TIGHT = dict(t_end=200.0, tol=1e-10)


class _Log:
    """A tie_oracle log with the attributes :func:`matched_distances` reads."""

    def __init__(self, log, m):
        self.broadcast_agents = np.array([e[0] for e in log], dtype=np.int64)
        self.broadcast_times = np.array([e[1] for e in log])
        self.n_agents = m
        self.event_times, self.broadcast_instants = np.unique(self.broadcast_times,
                                                              return_inverse=True)


def _sensitive(**kw):
    return simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, **{**TIGHT, **kw})


def test_sensitive_case_reports_the_models_horizon_as_an_independent_simulator_sees_it():
    """Four agents: the horizon is the worst case over the ulp box (consensus.decided),
    the sum of the per-agent twins' responses. The independent simulator's own per-agent
    twins (each agent moved alone by 2^16 ulps) must first sum to more than 1e-9 per ulp
    at the engine's horizon."""
    res = _sensitive()
    h = res.horizon
    n = len(res.event_times)
    assert h["kind"] == "x0" and h["tolerance"] == HORIZON_TOL
    assert 10 < h["instant"] < n and h["time"] == res.event_times[h["instant"] - 1]
    assert h["time"] < res.T1 and h["T1_decided"] is False
    assert 12 <= h["linearity"] <= 20             # 16 for a linear response
    # the independent simulator, from x(0) and from x(0) with one agent moved by 2^16 ulps
    g, x0 = example1(), np.asarray(EXAMPLE1_X0)
    N = 2 ** 16
    main = _Log(simulate_continuous(g, "seyboth", res.params, x0, res.T1, "simultaneous"), 4)
    assert len(main.event_times) == n
    S = np.zeros(n)
    for i in range(g.n_agents):
        x = x0.copy()
        x[i] += N * np.spacing(abs(x0[i]))
        twin = _Log(simulate_continuous(g, "seyboth", res.params, x, res.T1, "simultaneous"), 4)
        r = np.zeros(n)
        np.maximum.at(r, main.broadcast_instants, matched_distances(main, twin))
        S += np.where(np.isinf(r), 0.0, r)
    first = int(np.flatnonzero(S / N > HORIZON_TOL)[0]) + 1
    assert abs(first - h["instant"]) <= 2, (first, h["instant"])
    # one random direction (the signs of seed 0, the measurement before the per-agent
    # twins) flags it later: the worst case is earlier than one point of the box
    signs = balanced_signs(np.random.default_rng(0), g.n_agents)
    twin = _Log(simulate_continuous(g, "seyboth", res.params, x0 + signs * N * np.spacing(np.abs(x0)),
                                    res.T1, "simultaneous"), 4)
    r = np.zeros(n)
    np.maximum.at(r, main.broadcast_instants, matched_distances(main, twin))
    assert int(np.flatnonzero(r / N > HORIZON_TOL)[0]) + 1 > h["instant"]
    # what is shown
    assert f"decided to instant {h['instant']} of {n}" in repr(res)
    assert res.horizon_summary() == (f"decided to instant {h['instant']} of {n}; beyond, the "
                                     f"events depend on the last digits of x(0)")
    assert "T1 rounded" in res.horizon_advice()
    assert res.to_dict(summary=True)["horizon"] == {"instant": h["instant"], "time": h["time"],
                                                    "tolerance": HORIZON_TOL}


def test_an_engine_error_does_not_pass_for_the_horizon(monkeypatch):
    """Relative errors of 1e-10 in every crossing time (an engine losing digits) make the
    twins part without scaling with their perturbation: reported as round-off, not x(0)."""
    K = engine.kernels("python")
    clean = _sensitive(backend="python")
    assert clean.horizon["kind"] == "x0"
    rng = np.random.default_rng(1)
    exact = K.next_event

    def noisy(*args):
        t = exact(*args)
        return t * (1.0 + 1e-10 * rng.uniform(-1, 1)) if np.isfinite(t) and t > 0 else t

    monkeypatch.setattr(K, "next_event", noisy)
    res = _sensitive(backend="python")
    assert res.horizon["instant"] is not None
    assert res.horizon["kind"] == "float64", res.horizon
    assert res.horizon["linearity"] < 4
    assert "float64 round-off" in res.horizon_summary() and "x(0)" not in res.horizon_summary()


@pytest.mark.parametrize("graph, x0, rule", [(example1(), EXAMPLE1_X0, "seyboth"),
                                             (example2(), EXAMPLE2_X0, "seyboth"),
                                             (example1(), EXAMPLE1_X0, "seyboth-dyn")])
def test_the_examples_are_decided_to_T1(graph, x0, rule):
    res = simulate_distributed(graph, rule, x0, t_end=50.0, tol=1e-4)
    assert res.horizon["instant"] is None and res.horizon["T1_decided"]
    assert res.horizon_summary() == "decided to T1"
    assert set(res.broadcast_decided()) <= {"yes"}
    off = simulate_distributed(graph, rule, x0, t_end=50.0, tol=1e-4, check_roundoff=False)
    assert off.horizon is None and off.to_dict(summary=True)["horizon"] is None
    assert np.array_equal(off.broadcast_times, res.broadcast_times)
    assert "\n" not in repr(off)


def test_cli_shows_the_per_agent_horizon(capsys, tmp_path):
    from consensus.cli.commands import main

    args = ["simulate", "--graph", "example1", "--rule", "seyboth", "--t-end", "200",
            "--tol", "1e-10", "--x0=" + ",".join(repr(float(v)) for v in EXAMPLE1_X0)]
    path = tmp_path / "log.csv"
    assert main(args + ["--json", "--summary", "--csv", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    k = out["horizon"]["instant"]
    assert k == _sensitive().horizon["instant"]
    import pandas as pd

    log = pd.read_csv(path)
    inst = np.unique(log["time"], return_inverse=True)[1] + 1
    assert list(log["decided"]) == ["yes" if j < k else "no" for j in inst]
    assert main(args) == 0
    assert f"horizon   decided to instant {k} of" in capsys.readouterr().out
    assert main(args + ["--json", "--summary", "--no-roundoff-check"]) == 0
    assert json.loads(capsys.readouterr().out)["horizon"] is None


# ------------------------------------------------ stability across the sign draws
def _measure(graph, x0, rule, tol, seed):
    from consensus.distributed.horizon import measure_horizon

    res = simulate_distributed(graph(), rule, x0, t_end=50.0, tol=tol, check_roundoff=False)

    def again(x, **kw):
        return simulate_distributed(graph(), rule, x, t_end=50.0, tol=tol, check_roundoff=False,
                                    **kw)

    return measure_horizon(res, again, seed=seed)


def test_the_horizon_does_not_depend_on_the_methods_sign_draw_on_example1():
    """Issue 24: "the horizon is stable (within a few instants) across the method's own
    random choices". Before the closer re-measurement, sign draws 1-3 of these ten flagged
    instant 45 of Example 1 under seyboth (a broadcast the 4096-ulp twin moves by a
    jump, which 64 ulps do not), the other seven none (tol 1e-4) or 86-97 (tol 1e-10).
    Since the per-agent twins (the worst case over the ulp box on small graphs), the
    draw does not enter: every draw finds instant 86 (tol 1e-10)."""
    loose = [_measure(example1, EXAMPLE1_X0, "seyboth", 1e-4, s) for s in range(10)]
    assert [h["instant"] for h in loose] == [None] * 10
    tight = [_measure(example1, EXAMPLE1_X0, "seyboth", 1e-10, s)["instant"] for s in range(10)]
    assert len(set(tight)) == 1 and tight[0] is not None, tight


def test_balanced_signs_keep_the_twin_off_the_direction_no_rule_sees():
    """The twins' signs are half -1, half +1: a shift of all of x(0) along 1 moves no
    event (L 1 = 0), so independent signs that are all equal (2 of 128 draws for seven
    agents) measured almost nothing."""
    for m in (1, 2, 7, 8, 1001):
        for seed in range(5):
            s = balanced_signs(np.random.default_rng(seed), m)
            assert set(s.tolist()) <= {-1.0, 1.0} and abs(s.sum()) == m % 2


@pytest.mark.parametrize("rule", ["seyboth-dyn", "seyboth"])
def test_the_horizon_is_the_same_for_every_sign_draw_on_example2(rule):
    """Example 2 at tol 1e-10 is near the tolerance: one-ulp changes of single agents move
    instant 265 (seyboth-dyn) by 5e-12 to 1e-9 each, so one random direction decided where
    the horizon fell: thirty draws found it at instants 265-304 (seyboth-dyn) and 309-330
    (seyboth), and one (two) found none. The per-agent twins measure the worst case over
    the ulp box (seven agents, at most 16): every draw now gives the same instant."""
    found = [_measure(example2, EXAMPLE2_X0, rule, 1e-10, s) for s in range(30)]
    assert len({h["instant"] for h in found}) == 1 and found[0]["instant"] is not None, found
    assert {h["kind"] for h in found} == {"x0"}


def _two_agent_run(T1):
    """A fake 2-agent run of ten instants (both agents broadcast at t = 1, ..., 10):
    ``(times, agents, x0, run)``."""
    from types import SimpleNamespace

    times = np.repeat(np.arange(1.0, 11.0), 2)
    agents = np.tile([0, 1], 10)
    x0 = np.array([1.0, -1.0])
    run = SimpleNamespace(broadcast_agents=agents, broadcast_times=times, n_agents=2, x0=x0,
                          T1=T1, t_final=T1, status="converged")
    return times, agents, x0, run


def _fake_model(lost_beyond):
    """A 2-agent run of ten instants, and twins that lose agent 1's broadcast at t = 5
    when x(0) moves by more than ``lost_beyond`` ulps (a broadcast near a tangency of
    the condition, which a large enough change removes), and are otherwise the run."""
    from types import SimpleNamespace

    times, agents, x0, run = _two_agent_run(10.0)
    seen = []

    def twin(x, max_events=None):
        ulps = float(np.max(np.abs(x - x0) / np.spacing(np.abs(x0))))
        seen.append(ulps)
        keep = np.ones(len(times), dtype=bool)
        keep[9] = ulps <= lost_beyond
        return SimpleNamespace(broadcast_agents=agents[keep], broadcast_times=times[keep],
                               T1=10.0, t_final=10.0, status="converged")

    return run, twin, seen


def test_a_discrete_change_is_re_measured_closer_in_and_says_so(monkeypatch):
    """A broadcast that the 4096-ulp twin loses and the 64- and 1024-ulp twins keep is
    not one an ulp reaches: the closer twins decide (run decided to its end), and the
    source says why. (The Example 1 case that once took this path, seyboth at tol
    1e-4 flagged at instant 45 by three of ten sign draws, was an engine error: Newton's
    first step past the root at the kink of |e|, fixed; the run is now decided to T1
    for every draw, and tests/distributed/test_random_cases_against_oracle.py checks the
    engine against the brute force.)"""
    from consensus.distributed import horizon
    from consensus.distributed.horizon import CLOSE_ULPS, measure_horizon

    monkeypatch.setattr(horizon, "WORST_CASE_AGENTS", 0)   # the random-sign twins only
    run, twin, seen = _fake_model(lost_beyond=2048)
    h = measure_horizon(run, twin, seed=0)
    assert h["instant"] is None and h["ulps"] == CLOSE_ULPS
    assert "discrete change at instant 5" in h["source"]
    assert seen == [4096, 65536, 64]     # the 1024-ulp twin runs where the 64-ulp one flags


def test_a_discrete_change_every_twin_makes_stays_the_horizon(monkeypatch):
    """A broadcast any perturbation removes (a fake model, discontinuous at x(0) itself)
    is undecided for the closer twins too: the first measurement's horizon stands."""
    from consensus.distributed import horizon
    from consensus.distributed.horizon import TWIN_ULPS, measure_horizon

    monkeypatch.setattr(horizon, "WORST_CASE_AGENTS", 0)   # the random-sign twins only
    run, twin, seen = _fake_model(lost_beyond=0)
    h = measure_horizon(run, twin, seed=0)
    assert h["instant"] == 5 and h["ulps"] == TWIN_ULPS
    assert len(seen) == 4                  # two twins, then the two closer ones


def _linear_model(c, w):
    """A 2-agent run of ten instants whose twins move instants 5-10 linearly with x(0):
    by ``c * (w . u)`` (relative), ``u_i`` the ulps agent ``i`` moved."""
    from types import SimpleNamespace

    times, agents, x0, run = _two_agent_run(10.5)
    seen = []

    def twin(x, max_events=None):
        u = (x - x0) / np.spacing(np.abs(x0))
        seen.append(u.round().tolist())
        shift = np.where(times >= 5.0, c * float(np.dot(w, u)), 0.0)
        return SimpleNamespace(broadcast_agents=agents, broadcast_times=times * (1.0 + shift),
                               T1=10.5, t_final=10.5, status="converged")

    return run, twin, seen


def test_the_per_agent_twins_find_what_one_direction_misses():
    """Along the balanced signs (-1, +1) the model's response nearly cancels (0.2 c per
    ulp, 4e-10: below the tolerance, within SCREEN of it); each agent alone moves it by c
    and 0.8 c, so the worst signs move it by 1.8 c = 3.6e-9: instant 5 is not decided."""
    from consensus.distributed.horizon import TWIN_ULPS, _signs, measure_horizon

    seed = next(s for s in range(20) if _signs(s, 2).tolist() == [-1.0, 1.0])
    run, twin, seen = _linear_model(2e-9, np.array([1.0, 0.8]))
    h = measure_horizon(run, twin, seed=seed)
    assert h["instant"] == 5 and h["kind"] == "x0" and 15 < h["linearity"] < 17
    assert "worst case over the ulp box: 2 twins of one agent each" in h["source"]
    n1, n2 = TWIN_ULPS
    assert seen == [[-n1, n1], [n1, 0], [0, n1], [-n2, n2]]
    assert h["T1_decided"] is True            # T1 itself does not move


def test_a_response_far_below_the_tolerance_runs_no_per_agent_twin():
    from consensus.distributed.horizon import _signs, measure_horizon

    seed = next(s for s in range(20) if _signs(s, 2).tolist() == [-1.0, 1.0])
    run, twin, seen = _linear_model(2e-9, np.array([1.0, 0.999]))   # 2e-12 along the signs
    h = measure_horizon(run, twin, seed=seed)
    assert h["instant"] is None and len(seen) == 1
    # (the documented limit: the worst case, 4e-9, is not looked for below SCREEN)


def test_a_graph_above_the_worst_case_size_keeps_the_random_signs(monkeypatch):
    from consensus.distributed import horizon

    monkeypatch.setattr(horizon, "WORST_CASE_AGENTS", 1)
    seed = next(s for s in range(20) if horizon._signs(s, 2).tolist() == [-1.0, 1.0])
    run, twin, seen = _linear_model(2e-9, np.array([1.0, 0.8]))
    h = horizon.measure_horizon(run, twin, seed=seed)
    assert h["instant"] is None and len(seen) == 1


def _random_case(seed):
    """The graphs of the SCREEN study (consensus/decided.py): 4-16 agents, tol 1e-4."""
    from benchmarks.horizon_screen import random_case

    return random_case(seed)


@pytest.mark.parametrize("seed, rule", [(16, "seyboth-dyn"), (28, "seyboth"),
                                        (23, "seyboth-dyn"), (37, "seyboth-dyn")])
def test_the_worst_case_is_every_draws_horizon_and_never_later_than_one_directions(
        monkeypatch, seed, rule):
    """Random graphs at the default tolerance with a horizon (7, 6, 14 and 15 agents): every
    sign draw that finds it finds the same instant, the engine's own draw (seed 0) finds
    it, and no draw of the random-sign twins alone (the measurement on graphs above
    WORST_CASE_AGENTS) finds an earlier one. No draw misses it: at a screen of 10 two of
    these four draws on the 6-agent case (seed 28) and one on seed 37 had stayed below it
    and found nothing (on 26 such cases, 11 of 260 draws; none at SCREEN = 100:
    benchmarks/horizon_screen.py)."""
    from consensus.distributed import horizon

    g, x0 = _random_case(seed)
    res = simulate_distributed(g, rule, x0, check_roundoff=False)
    engine_h = simulate_distributed(g, rule, x0).horizon["instant"]

    def again(x, **kw):
        return simulate_distributed(g, rule, x, check_roundoff=False, **kw)

    worst = [horizon.measure_horizon(res, again, seed=s)["instant"] for s in range(4)]
    assert worst[0] == engine_h and engine_h is not None
    assert {k for k in worst if k is not None} == {engine_h}, worst
    assert None not in worst, worst
    monkeypatch.setattr(horizon, "WORST_CASE_AGENTS", 0)
    alone = [horizon.measure_horizon(res, again, seed=s)["instant"] for s in range(4)]
    assert all(k is None or k >= engine_h for k in alone), (worst, alone)


def test_per_agent_twins_stopped_by_the_budget_say_from_where_the_run_is_unchecked():
    """A per-agent twin the budget stops (here the second, after instant 3) leaves the
    worst case unknown beyond it: not "decided to T1" on the random twin's word alone."""
    from types import SimpleNamespace

    from consensus.distributed.horizon import _signs, measure_horizon

    seed = next(s for s in range(20) if _signs(s, 2).tolist() == [-1.0, 1.0])
    run, linear, seen = _linear_model(1e-9, np.array([1.0, 0.8]))   # draw 2e-10: screened
    calls = []

    def twin(x, max_events=None):
        out = linear(x, max_events)
        calls.append(len(calls))
        if len(calls) == 3:       # the second per-agent twin: stopped after t = 3.5
            keep = out.broadcast_times <= 3.5
            return SimpleNamespace(broadcast_agents=out.broadcast_agents[keep],
                                   broadcast_times=out.broadcast_times[keep], T1=np.nan,
                                   t_final=3.5, status="budget")
        return out

    h = measure_horizon(run, twin, seed=seed)
    assert h["kind"] == "unchecked" and h["instant"] == 4 and h["time"] == 4.0, h
    assert "per-agent" in h["source"]
