"""Round-off against the multiprecision oracle on random reducible graphs (issue 24).

The float64 engine's event times must agree with the oracle (mpmath at 60
digits, :func:`consensus.simulate` with ``digits``) to 1e-9 (relative) at
*every* instant up to ``T1``. Where float64 alone cannot decide them -- an
SCC whose step is set by another SCC amplifies a relative error made at a
middle instant by up to 1e15 (the Theorem 8 case below) -- the engine's noise
twin (:func:`consensus.centralised.simulate.roundoff_amplification`) must
notice and hand the run to the oracle; a run it keeps in float64 must be right.

The comparison runs to ``T1`` and not only to the model's own horizon: a run
handed to the oracle is computed for the exact binary ``x(0)``, which the
reference (60 digits) computes too, so the two agree beyond any horizon.
The graphs: 2-3 SCCs of 2-3 agents (each a directed cycle plus random chords),
every non-root SCC listening to an earlier one (a spanning tree), dyadic weights
in ``{0.25, ..., 2}``, Corollary 6 / Theorem 7 / Theorem 8, gamma 0.6,
``t_end`` 400, ``x(0)`` with three decimals in [-5, 5] (the issue's protocol).
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.roundoff import (COR6_EDGES, COR6_X0, THM8_EDGES, THM8_X0, first_apart,
                                 random_case)
from consensus import Graph, simulate

#: Agreement demanded at every instant (relative), issue 24's "Done when".
TOL = 1e-9


def check_against_oracle(edges, x0, rule, digits=60):
    """Assert the engine's run agrees with the oracle to ``TOL`` at every instant to T1.

    The reference is the oracle at ``digits``, checked against itself at
    ``digits + 30``: the comparison runs to the first instant where the two
    part by more than 1e-12 (where the reference stops being insensitive to
    its own precision), which is T1 on every case so far. Returns the
    engine's run (for its ``extras["precision"]``).
    """
    g = Graph.from_edges(edges)
    kw = dict(gamma=0.6, t_end=400.0)
    run = simulate(g, rule, x0, **kw)
    ref = simulate(g, rule, x0, digits=digits, **kw)
    more = simulate(g, rule, x0, digits=digits + 30, **kw)
    a, b = np.asarray(run.event_times), np.asarray(ref.event_times)
    limit = first_apart(b, np.asarray(more.event_times), 1e-12)
    if limit is None:
        assert run.status == ref.status, (run.status, ref.status)
        assert len(a) == len(b), (len(a), len(b), run.message)
        n = len(b)
    else:
        n = min(limit - 1, len(a))
    rel = np.abs(a[:n] - b[:n]) / np.where(b[:n] > 0, b[:n], 1.0)
    bad = np.flatnonzero(rel > TOL)
    assert not len(bad), (f"instant {bad[0] + 1}: {a[bad[0]]!r} against the oracle's "
                          f"{b[bad[0]]!r} (relative {rel[bad[0]]:.1e}); {run.message}")
    if limit is None and np.isfinite(ref.T1):
        assert abs(run.T1 - ref.T1) <= TOL * ref.T1, (run.T1, ref.T1)
    return run


def test_theorem8_case_agrees_with_the_oracle_to_T1():
    """Issue 24's engine error: float64 alone leaves the oracle at instant 88."""
    run = check_against_oracle(THM8_EDGES, THM8_X0, "thm8")
    p = run.extras["precision"]
    assert p["escalated"] and p["digits"] >= 50
    assert run.extras["arithmetic"] == "mpmath"
    # the float64 run alone is the one the issue reports, and the twin saw it well before 88
    assert p["first_instant"] < 88
    assert abs(p["float64_T1"] - 70.8325) > 1e-2
    assert "multiprecision oracle" in run.message


def test_float64_alone_misses_the_theorem8_case():
    """The check can fail: with the twin off the float64 run is wrong from instant 88."""
    g = Graph.from_edges(THM8_EDGES)
    plain = simulate(g, "thm8", THM8_X0, gamma=0.6, t_end=400.0, check_roundoff=False)
    ref = simulate(g, "thm8", THM8_X0, gamma=0.6, t_end=400.0, digits=50)
    n = min(len(plain.event_times), len(ref.event_times))
    rel = np.abs(plain.event_times[:n] - ref.event_times[:n]) / np.maximum(ref.event_times[:n], 1)
    first = int(np.flatnonzero(rel > TOL)[0])
    assert 80 <= first <= 90 and rel[first] > 1e-3
    assert "precision" not in plain.extras


def test_well_conditioned_runs_stay_in_float64():
    """Examples 1 and 2 are decided in float64: no oracle re-run, events unchanged."""
    from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2

    for g, x0, rules in ((example1(), EXAMPLE1_X0, ("thm1", "thm5", "cor3", "thm6", "thm9")),
                         (example2(), EXAMPLE2_X0, ("thm4", "thm7", "cor6", "thm8", "thm9"))):
        for rid in rules:
            run = simulate(g, rid, x0)
            plain = simulate(g, rid, x0, check_roundoff=False)
            p = run.extras["precision"]
            assert not p["escalated"] and p["first_instant"] is None, (rid, p)
            assert p["error_estimate"] < 1e-13, (rid, p)
            assert np.array_equal(run.event_times, plain.event_times)
            assert run.message == plain.message


@pytest.mark.parametrize("seed", range(8))
def test_random_reducible_cases_agree_with_the_oracle(seed):
    check_against_oracle(*random_case(seed))


def test_cor6_sensitive_case_is_handed_to_the_oracle():
    run = check_against_oracle(COR6_EDGES, COR6_X0, "cor6")
    assert run.extras["precision"]["escalated"]


@pytest.mark.slow
def test_random_reducible_cases_agree_with_the_oracle_many():
    """Thirty more cases here; the few hundred of issue 24 (seeds 8-307, about 40 minutes)
    are a benchmark, ``python -m benchmarks.roundoff``, not a CI test."""
    failures = []
    for seed in range(8, 38):
        try:
            check_against_oracle(*random_case(seed))
        except AssertionError as exc:
            failures.append((seed, str(exc)[:200]))
    assert not failures, failures[:5]


# --------------------------------------------------------------------------- decision horizon
def _cor6():
    g = Graph.from_edges(COR6_EDGES)
    return g, simulate(g, "cor6", COR6_X0, gamma=0.6, t_end=400.0)


def test_cor6_case_reports_a_horizon_between_100_and_200():
    g, run = _cor6()
    h = run.horizon
    assert h["tolerance"] == 1e-9
    assert 100 <= h["instant"] <= 200, h
    assert h["time"] == run.event_times[h["instant"] - 1]
    assert h["instant"] < run.metrics.n_events
    assert f"decided to instant {h['instant']} of 408" in run.horizon_text()
    assert "last digits of x(0)" in run.message and "decided to instant" in repr(run)
    assert run.to_dict()["horizon"] == {"instant": h["instant"], "time": h["time"],
                                        "tolerance": 1e-9}


def test_theorem8_case_is_decided_to_its_end():
    """The engine error was not the model's sensitivity: the model decides every instant."""
    run = simulate(Graph.from_edges(THM8_EDGES), "thm8", THM8_X0, gamma=0.6, t_end=400.0)
    assert run.horizon["instant"] is None and run.horizon["T1_decided"]


def test_examples_are_decided_to_T1_and_the_check_can_be_switched_off():
    from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2

    for g, x0, rid in ((example1(), EXAMPLE1_X0, "thm5"), (example2(), EXAMPLE2_X0, "cor6")):
        run = simulate(g, rid, x0)
        assert run.horizon == {"instant": None, "time": None, "tolerance": 1e-9,
                               "source": "noise twin", "kind": None, "digits": None}
        assert "decided to T1" in repr(run) and run.horizon_summary() == "decided to T1"
        off = simulate(g, rid, x0, check_roundoff=False)
        assert off.horizon is None and off.to_dict()["horizon"] is None
        assert repr(off).count("\n") == 0


def test_cli_json_and_text_show_the_horizon(capsys):
    import json

    from consensus.cli.commands import main

    assert main(["simulate", "--graph", "example1", "--rule", "thm5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["horizon"] == {"instant": None, "time": None, "tolerance": 1e-9}
    assert main(["simulate", "--graph", "example1", "--rule", "thm5"]) == 0
    assert "horizon     decided to T1" in capsys.readouterr().out
    assert main(["simulate", "--graph", "example1", "--rule", "thm5", "--json",
                 "--no-roundoff-check"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert off["horizon"] is None and off["event_times"] == out["event_times"]


@pytest.mark.slow
def test_cor6_horizon_is_confirmed_by_single_agent_ulp_twins_at_60_digits():
    """Before the horizon every one-agent, one-ulp twin (60 digits) agrees to 1e-9, and the
    horizon is where their changes, summed over the agents (the worst signs, to first
    order: consensus.decided), first pass 1e-9: for the ulps up and, separately, down."""
    g, run = _cor6()
    k = run.horizon["instant"]
    assert "worst case over the ulp box" in run.horizon["source"]
    ref = simulate(g, "cor6", COR6_X0, gamma=0.6, t_end=400.0, digits=60)
    ev = np.asarray(ref.event_times)
    for d in (-np.inf, np.inf):
        S = np.zeros(len(ev))
        for i in range(g.n_agents):
            x = np.array(COR6_X0)
            x[i] = np.nextafter(x[i], d)
            twin = simulate(g, "cor6", x, gamma=0.6, t_end=400.0, digits=60)
            apart = first_apart(twin.event_times, ref.event_times, 1e-9)
            assert apart is None or apart >= k, (i, d, apart, k)
            tw = np.asarray(twin.event_times)
            n = min(len(tw), len(ev))
            rel = np.full(len(ev), np.inf)
            rel[:n] = np.abs(tw[:n] - ev[:n]) / np.where(ev[:n] > 0, ev[:n], 1.0)
            S += rel
        first = int(np.flatnonzero(S > 1e-9)[0]) + 1
        assert abs(first - k) <= 1, (d, first, k)


@pytest.mark.slow
def test_cor6_horizon_is_stable_across_the_twins_random_signs():
    from consensus.centralised.simulate import _oracle_horizon

    g, run = _cor6()
    D = run.extras["precision"]["digits"]
    okw = dict(t_end=400.0, check_roundoff=False)
    rule = run.rule
    ks = [_oracle_horizon(g, rule, np.array(COR6_X0), run, D, okw, seed=s)[0] for s in range(3)]
    # seven agents: one twin per agent, no random choice (the random signs gave 158, 161, 158)
    assert len(set(ks)) == 1 and 100 <= ks[0] <= 200, ks
