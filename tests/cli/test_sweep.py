"""``etc-consensus sweep``: its rows against runs of the engine one by one, in-process
against a 2-worker dask cluster (identical rows), and its refusals.

The oracle of a row is :func:`consensus.simulate` (or ``simulate_distributed``) run on
each initial state alone, with the means and standard errors taken by :mod:`statistics`;
the sweep itself runs chunks of the batch engine.
"""

from __future__ import annotations

import json
import math
import socket
import statistics

import numpy as np
import pytest

from consensus.analysis.experiments import initial_states
from consensus.centralised.simulate import simulate
from consensus.cli.commands import main
from consensus.distributed.engine import simulate_distributed
from consensus.network.presets import complete_graph, example1, example2


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys, *argv):
    code, out, err = _run(capsys, "sweep", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def _same(a, b):
    return (a is None and b is None) or (a is not None and b is not None
                                         and math.isclose(a, b, rel_tol=1e-12, abs_tol=0))


def _mean_se(v):
    return statistics.fmean(v), statistics.stdev(v) / math.sqrt(len(v))


def test_rows_are_the_runs_one_by_one(capsys):
    gammas, runs, seed = [0.3, 0.9], 7, 11
    d = _json(capsys, "--graph", "example1", "--rule", "thm5", "--gammas", "0.3,0.9",
              "--runs", str(runs), "--seed", str(seed), "--chunk-seconds", "0.001")
    assert d["status"] == "done" and d["parameter"] == "gamma"
    assert d["columns"] == ["gamma", "runs", "converged", "instants_to_T1_mean",
                            "instants_to_T1_se", "T1_mean", "T1_se", "shortest_interval",
                            "zeno", "diverged", "budget"]
    g = example1()
    x0s = initial_states(g.n_agents, runs, seed)
    for gamma, row in zip(gammas, d["rows"]):
        res = [simulate(g, "thm5", x0, gamma=gamma, check_roundoff=False) for x0 in x0s]
        assert all(r.status == "converged" for r in res)
        n_mean, n_se = _mean_se([r.metrics.n_events for r in res])      # t = 0 included
        t_mean, t_se = _mean_se([r.T1 for r in res])
        shortest = min(float(np.diff(r.event_times[r.event_times <= r.T1]).min()) for r in res)
        assert row["gamma"] == gamma and row["runs"] == runs and row["converged"] == runs
        for key, want in (("instants_to_T1_mean", n_mean), ("instants_to_T1_se", n_se),
                          ("T1_mean", t_mean), ("T1_se", t_se), ("shortest_interval", shortest)):
            assert math.isclose(row[key], want, rel_tol=1e-9), (key, row[key], want)
        assert (row["zeno"], row["diverged"], row["budget"]) == (0, 0, 0)


def test_run_one_is_simulate_seed(capsys):
    """One seed, one x(0): the sweep's first run is ``simulate --seed``'s."""
    d = _json(capsys, "--graph", "example2", "--rule", "thm8", "--gammas", "0.7", "--runs", "1",
              "--seed", "5")
    code, out, err = _run(capsys, "simulate", "--graph", "example2", "--rule", "thm8",
                          "--gamma", "0.7", "--seed", "5", "--json", "--no-roundoff-check")
    assert code == 0, err
    one = json.loads(out)
    row = d["rows"][0]
    assert row["converged"] == 1 and row["instants_to_T1_se"] is None     # one run: no se
    assert row["instants_to_T1_mean"] == one["n_events"]
    assert math.isclose(row["T1_mean"], one["T1"], rel_tol=1e-12)


def test_per_agent_rows_are_the_runs_one_by_one(capsys):
    runs, seed = 4, 2
    d = _json(capsys, "--graph", "example2", "--rule", "seyboth", "--sweep-param", "alpha",
              "--values", "0.5,2", "--runs", str(runs), "--seed", str(seed), "--c1", "0.5")
    assert d["columns"][:5] == ["alpha", "runs", "converged", "broadcasts_to_T1_mean",
                                "broadcasts_to_T1_se"]
    assert d["columns"][7] == "shortest_inter_event"
    g = example2()
    x0s = initial_states(g.n_agents, runs, seed)
    for alpha, row in zip((0.5, 2.0), d["rows"]):
        res = [simulate_distributed(g, "seyboth", x0, alpha=alpha, c1=0.5) for x0 in x0s]
        assert all(r.status == "converged" for r in res)
        # broadcasts up to T1, the m initial ones at t = 0 included
        bc = [r.broadcasts_until(r.T1) + g.n_agents for r in res]
        assert row["converged"] == runs
        assert math.isclose(row["broadcasts_to_T1_mean"], _mean_se(bc)[0], rel_tol=1e-12)
        assert math.isclose(row["broadcasts_to_T1_se"], _mean_se(bc)[1], rel_tol=1e-9)
        assert math.isclose(row["T1_mean"], statistics.fmean(r.T1 for r in res), rel_tol=1e-12)
        assert row["shortest_inter_event"] == min(float(r.min_inter_event.min()) for r in res)


@pytest.mark.parametrize("ties", ["sequential", "simultaneous"])
def test_per_agent_rows_follow_ties_as_simulate_does(capsys, ties):
    """``--ties`` reaches every run (issue 21), as ``simulate --ties`` does: a graph with
    built-in ties (the complete graph, every degree equal) under both semantics."""
    runs, seed = 3, 1
    d = _json(capsys, "--graph", "complete:6", "--rule", "seyboth", "--sweep-param", "alpha",
              "--values", "0.5", "--runs", str(runs), "--seed", str(seed), "--ties", ties)
    assert d["fixed"] == {"ties": ties}
    g = complete_graph(6)
    res = [simulate_distributed(g, "seyboth", x0, alpha=0.5, ties=ties)
           for x0 in initial_states(g.n_agents, runs, seed)]
    bc = [r.broadcasts_until(r.T1) + g.n_agents for r in res]
    assert math.isclose(d["rows"][0]["broadcasts_to_T1_mean"], _mean_se(bc)[0], rel_tol=1e-12)
    assert d["rows"][0]["T1_mean"] == pytest.approx(statistics.fmean(r.T1 for r in res), rel=1e-12)


def test_text_table_and_csv(capsys, tmp_path):
    path = tmp_path / "rows.csv"
    code, out, err = _run(capsys, "sweep", "--graph", "example1", "--rule", "thm9",
                          "--gammas", "0.5,0.9", "--runs", "3", "--csv", str(path))
    assert code == 0, err
    lines = out.splitlines()
    assert "instants to T1, t = 0 included" in lines[0]
    assert lines[1].split() == ["gamma", "runs", "converged", "instants_to_T1_mean",
                                "instants_to_T1_se", "T1_mean", "T1_se", "shortest_interval",
                                "zeno", "diverged", "budget"]
    assert lines[-1].startswith("status done: 2 values x 3 runs")
    import csv

    rows = list(csv.DictReader(path.open()))
    assert [r["gamma"] for r in rows] == ["0.5", "0.9"] and rows[0]["runs"] == "3"
    # thm9 is periodic: T0 = ... the same interval at every instant, all runs
    assert rows[0]["shortest_interval"] != rows[1]["shortest_interval"]


@pytest.mark.parametrize("argv, needle", [
    (["--rule", "seyboth", "--gammas", "0.5"], "--gammas: rule seyboth has no gamma"),
    (["--rule", "thm5", "--values", "1"], "--values: only for the per-agent rules"),
    (["--rule", "thm5", "--gammas", "0.5,1.5"], "--gammas: must lie in the open interval (0, 1)"),
    (["--rule", "continuous"], "--rule: continuous has no triggering instants"),
    (["--rule", "thm5", "--sigma", "0.5"], "--sigma: only for the per-agent rules"),
    (["--rule", "seyboth", "--values", "9"], "--alpha: must lie in (0, lambda_2)"),
    (["--rule", "thm5", "--runs", "0"], "--runs: must be >= 1"),
    (["--rule", "thm5", "--ties", "sequential"], "--ties: only for the per-agent rules"),
    (["--rule", "thm5", "--scheduler", "localhost:8786"], "--scheduler: expected tcp://HOST:PORT"),
])
def test_bad_input_is_one_line(capsys, argv, needle):
    code, out, err = _run(capsys, "sweep", "--graph", "example2", *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err, err


def test_unreachable_scheduler_is_one_line(capsys, monkeypatch):
    import consensus.cli.scheduler as sched

    monkeypatch.setattr(sched, "CONNECT_SECONDS", 1.0)
    with socket.socket() as s:                      # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code, out, err = _run(capsys, "sweep", "--graph", "example1", "--rule", "thm5",
                          "--runs", "2", "--scheduler", f"tcp://127.0.0.1:{port}")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert f"--scheduler: cannot reach tcp://127.0.0.1:{port} within 1 s" in err


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  host="127.0.0.1", dashboard_address=None) as c:
        yield c


@pytest.mark.slow
def test_the_cluster_gives_the_same_rows(capsys, cluster):
    """Chunks of the sweep run as tasks on two worker processes: the rows are the same."""
    addr = cluster.scheduler_address
    for argv in (["--graph", "sym:200:1", "--rule", "thm6", "--gammas", "0.3,0.9",
                  "--runs", "40", "--seed", "3", "--t-end", "10", "--chunk-seconds", "0.01"],
                 ["--graph", "example2", "--rule", "seyboth", "--sweep-param", "alpha",
                  "--values", "0.5,2", "--runs", "4", "--seed", "1", "--chunk-seconds", "0.01"]):
        here = _json(capsys, *argv)
        there = _json(capsys, *argv, "--scheduler", addr)
        assert there["status"] == "done" and f"on {addr}" in there["message"]
        assert there["tasks"] > 2                         # two probes here, the rest there
        assert here["columns"] == there["columns"]
        for a, b in zip(here["rows"], there["rows"]):
            assert all(_same(a[c], b[c]) if isinstance(a[c], float) else a[c] == b[c]
                       for c in here["columns"]), (a, b)
    assert "run_pairs" in cluster.scheduler.task_prefixes      # the workers ran them
    # reproduce --table N --scheduler: the same table
    argv = ["reproduce", "--table", "4", "--runs", "6", "--format", "json"]
    code, local, err = _run(capsys, *argv)
    assert code == 0, err
    code, remote, err = _run(capsys, *argv, "--scheduler", addr)
    assert code == 0, err
    assert json.loads(local) == json.loads(remote)


def test_a_task_draws_the_rows_it_needs_bit_for_bit():
    """A task on a cluster draws its own x(0) rows (the generator advanced past the others):
    the very rows of ``initial_states``, also where a chunk wraps from one value to the next."""
    from consensus.analysis.sweep_table import sweep_spec

    spec = sweep_spec(example1(), "thm5", [0.2, 0.5, 0.9], runs=7, seed=123)
    full = initial_states(4, 7, 123)
    for a, b in [(0, 1), (3, 5), (5, 9), (6, 8), (13, 15), (2, 21), (20, 21)]:
        part = spec.x0s_for(4, a, b)
        used = sorted({p % 7 for p in range(a, b)})
        assert np.array_equal(part[used], full[used]), (a, b)
