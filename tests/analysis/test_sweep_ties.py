"""Per-agent sweeps and tables take the tie semantics (issue 21), and a sweep can report
the share of its runs decided to T1 (issue 24)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from consensus import EXAMPLE1_X0, example1, simulate, simulate_distributed
from consensus.analysis.experiments import gamma_sweep, initial_states
from consensus.analysis.parameter_sweep import parameter_sweep
from consensus.analysis.roundoff import DECIDED_COLUMN, decided_share, decided_to_T1
from consensus.network.presets import path_graph

PATH = path_graph(5)


@pytest.mark.parametrize("ties", ["simultaneous", "sequential"])
def test_parameter_sweep_runs_every_run_with_its_ties(ties):
    df = parameter_sweep(PATH, "dfj-dist", "sigma", [0.5], runs=3, seed=0, t_end=4.0,
                         tol=1e-300, ties=ties)
    x0s = initial_states(PATH.n_agents, 3, 0)
    direct = [simulate_distributed(PATH, "dfj-dist", x0, t_end=4.0, tol=1e-300, sigma=0.5,
                                   ties=ties, check_roundoff=False) for x0 in x0s]
    assert DECIDED_COLUMN not in df.columns           # the check is off in sweeps by default
    # no run reaches tol 1e-300: the sweep's broadcasts are over no run; compare the log sizes
    assert df["reached"].iloc[0] == 0.0
    assert df["min_inter_event"].iloc[0] == pytest.approx(min(float(r.min_inter_event.min())
                                                              for r in direct), rel=0, abs=0)


def test_the_two_tie_semantics_give_different_sweep_runs():
    from consensus.analysis.parameter_sweep import sweep_runs
    from consensus.analysis.distributed_compare import distributed_broadcasts

    x0s = initial_states(PATH.n_agents, 4, 0)
    got = {}
    for ties in ("simultaneous", "sequential"):
        metrics = sweep_runs(PATH, "dfj-dist", "sigma", [0.5], x0s, 0, 4, t_end=4.0, tol=1e-300,
                             ties=ties)
        direct = [simulate_distributed(PATH, "dfj-dist", x0, t_end=4.0, tol=1e-300, sigma=0.5,
                                       ties=ties, check_roundoff=False) for x0 in x0s]
        assert [m["broadcasts"] for m in metrics] == [distributed_broadcasts(r)[1] for r in direct]
        got[ties] = [m["broadcasts"] for m in metrics]
    assert got["simultaneous"] != got["sequential"]


def test_a_sweep_reports_the_share_decided_to_T1():
    g = example1()
    # Seyboth on Example 1: decided to T1 at tol 1e-4, not at 1e-10 (tests/distributed/test_horizon.py)
    loose = parameter_sweep(g, "seyboth", "alpha", [2.0], runs=3, seed=0, check_roundoff=True)
    tight = parameter_sweep(g, "seyboth", "alpha", [2.0], runs=3, seed=0, tol=1e-10, t_end=200.0,
                            check_roundoff=True)
    x0s = initial_states(g.n_agents, 3, 0)
    want = [decided_to_T1(simulate_distributed(g, "seyboth", x0, tol=1e-10, t_end=200.0,
                                               alpha=2.0)) for x0 in x0s]
    assert loose[DECIDED_COLUMN].iloc[0] == 1.0
    assert tight[DECIDED_COLUMN].iloc[0] == pytest.approx(np.mean([w for w in want if w is not None]))
    assert tight[DECIDED_COLUMN].iloc[0] < 1.0


def test_gamma_sweep_reports_the_share_decided_to_T1():
    g = example1()
    df = gamma_sweep(g, "thm5", gammas=[0.5, 0.9], runs=3, seed=0, check_roundoff=True)
    assert list(df[DECIDED_COLUMN]) == [1.0, 1.0]
    x0s = initial_states(g.n_agents, 3, 0)
    assert decided_share(g, "thm5", x0s, gamma=0.9) == 1.0
    off = gamma_sweep(g, "thm5", gammas=[0.5, 0.9], runs=3, seed=0)
    assert DECIDED_COLUMN not in off.columns
    assert np.array_equal(off["n_events"], df["n_events"])


def test_decided_to_T1_reads_the_horizon():
    res = simulate(example1(), "thm5", EXAMPLE1_X0)
    assert decided_to_T1(res) is True
    assert decided_to_T1(simulate(example1(), "thm5", EXAMPLE1_X0, check_roundoff=False)) is None
    tight = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, tol=1e-10, t_end=200.0)
    assert tight.horizon["time"] < tight.T1 and decided_to_T1(tight) is False
    assert math.isnan(decided_share(example1(), "continuous", [EXAMPLE1_X0]))
