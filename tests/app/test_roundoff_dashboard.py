"""The dashboard shows the CLI's answer where round-off could change it (issue 24).

The Simulate tab runs the round-off check the CLI runs (the noise twin; the
multiprecision oracle where float64 round-off is amplified) and shows the
decision horizon in its statistics, in the CLI's words. Issue 24's 7-agent
Corollary 6 case, uploaded as an edge list, is the sensitive one: float64 alone
gives T1 = 226.742, the oracle (and the CLI) 226.719, decided to an instant
between 100 and 200 of 408.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest

from app.compute import simulation as compute
from app.compute.simulation import make_x0
from app.state import graph_from_store, graph_to_store
from app.compute.stats_view import exported   # the page's table as the CLI's rows
from consensus import example1, example2, simulate
from consensus.drawing.figures import HORIZON_ROW, run_label

from callback_harness import call, dash_app  # noqa: F401 -- fixtures

#: Issue 24's sensitive case, as the issue gives it.
COR6_CSV = """source,target,weight
2,0,1.0
0,1,0.5
1,2,0.25
0,3,0.25
4,3,1.75
3,4,0.5
6,5,0.25
3,6,0.5
5,6,0.5
"""
COR6_X0 = "0.382,-1.567,-1.309,-1.255,4.874,1.328,1.743"


def _upload(call, text, name="cor6.csv"):
    url = "data:text/csv;base64," + base64.b64encode(text.encode()).decode()
    store, _ = call("upload-msg.children", "upload.contents", url, name)
    return store


def _stats(call, store, x0, rule, gamma, t_end, tol=1e-4):
    out = call("fig-traj.figure", "gamma-slider.value", store, x0, rule, gamma, "auto", t_end, tol)
    return {r["quantity"]: r["value"] for r in exported(out[3])}


def _cli(capsys, *args):
    from consensus.cli.commands import main

    assert main(["simulate", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_cor6_case_shows_the_clis_T1_and_its_horizon(call, capsys, tmp_path, monkeypatch):
    # the check's budget is a property of the server, not of what is shown: without this a
    # busy test machine would stop the oracle re-run (the next test shows what is shown then)
    monkeypatch.setattr(compute, "CHECK_WALL_TIME", 1e4)
    store = _upload(call, COR6_CSV)
    graph = graph_from_store(store)
    x0, _ = make_x0(graph, "edit", 0, COR6_X0)
    stats = _stats(call, store, x0, "cor6", 0.6, 400)

    path = tmp_path / "cor6.csv"
    path.write_text(COR6_CSV)
    cli = _cli(capsys, "--graph", str(path), "--rule", "cor6", "--gamma", "0.6", "--t-end", "400",
               f"--x0={COR6_X0}")
    k, n = cli["horizon"]["instant"], cli["n_events_total"]
    assert 100 <= k <= 200 and n == 408
    # the shown T1 is the CLI's, to the digits shown, and not float64 alone's
    assert stats["T1"] == f"{cli['T1']:.4f}"
    plain = simulate(graph, "cor6", x0, gamma=0.6, t_end=400, check_roundoff=False)
    assert stats["T1"] != f"{plain.T1:.4f}"
    # ... and the independent 60-digit oracle's, which the check does not run
    ref = simulate(graph, "cor6", x0, gamma=0.6, t_end=400, digits=60)
    assert stats["T1"] == f"{ref.T1:.4f}"
    assert stats["instants (t = 0 included)"] == str(cli["n_events"])
    assert stats[HORIZON_ROW] == (f"decided to instant {k} of {n}; beyond, the events depend "
                                  f"on the last digits of x(0)")
    assert stats["arithmetic"].startswith("mpmath")
    # the horizon falls before T1: the statistics say what may still decide it
    assert "oracle at 50 digits" in stats["what may decide it"]
    assert "T1 rounded" in stats["what may decide it"]


def test_a_check_stopped_by_its_budget_says_so(call, monkeypatch):
    """Where the budget stops the oracle re-run, the float64 run is shown as such: its
    statistics do not claim a horizon the check did not measure."""
    monkeypatch.setattr(compute, "CHECK_WALL_TIME", 1e-3)
    store = _upload(call, COR6_CSV)
    x0, _ = make_x0(graph_from_store(store), "edit", 0, COR6_X0)
    stats = _stats(call, store, x0, "cor6", 0.6, 400)
    shown = stats[HORIZON_ROW]
    assert shown.startswith(("checked to instant", "decided to instant")), shown
    assert "last digits of x(0)" not in shown     # the model's horizon was not measured
    assert stats["arithmetic"].startswith("float64")
    assert stats[HORIZON_ROW] != "decided to T1"


@pytest.mark.parametrize("build, rule", [(example1, "thm5"), (example1, "cor3"),
                                         (example2, "thm7"), (example2, "cor6")])
def test_examples_are_decided_to_T1_on_the_dashboard(call, build, rule):
    g = build()
    store = graph_to_store(g)
    x0, _ = make_x0(g, "paper", 0, "")
    stats = _stats(call, store, x0, rule, 0.9, 20)
    assert stats[HORIZON_ROW] == "decided to T1"
    assert "what may decide it" not in stats
    # the check kept the float64 run: its instants, unchanged
    plain = simulate(g, rule, x0, gamma=0.9, t_end=20, max_events=compute.MAX_EVENTS,
                     check_roundoff=False)
    assert stats["instants (t = 0 included)"] == str(plain.metrics.n_events)
    assert stats["arithmetic"].startswith("float64")
    assert np.isfinite(plain.T1) and stats["T1"] == f"{plain.T1:.4f}"


def test_cor6_exports_carry_the_horizon(call, monkeypatch):
    """The events CSV says which rows are decided, the Compare table which rule is decided
    how far, the statistics' CSV the horizon rows: each the run's own horizon."""
    import io

    import pandas as pd

    monkeypatch.setattr(compute, "CHECK_WALL_TIME", 1e4)    # see the first test
    store = _upload(call, COR6_CSV)
    graph = graph_from_store(store)
    x0, _ = make_x0(graph, "edit", 0, COR6_X0)
    res = compute.run_simulation(graph, "cor6", 0.6, "auto", x0, 400, 1e-4)
    k = res.horizon["instant"]
    assert res.horizon["kind"] == "x0" and 100 <= k <= 200

    data, _ = call("export-data-download.data", "export-events-btn.n_clicks", 1, 1, 1, "run",
                   "stats", "csv", "graphml", None, None, store, x0, "cor6", 0.6, "auto", 400, 1e-4)
    df = pd.read_csv(io.StringIO(data["content"]))
    events = df[df["kind"] == "event"].reset_index(drop=True)
    assert np.array_equal(events["t"].to_numpy(), res.event_times)
    # instant j (t = 0 is instant 1) is decided exactly when j < k
    assert list(events["decided"]) == ["yes"] * (k - 1) + ["no"] * (len(events) - k + 1)
    assert df["decided"].iloc[-1] == "no"                         # the final state

    stats = [{"quantity": q, "value": v} for q, v in
             (("T1", f"{res.T1:.4f}"), (HORIZON_ROW, res.horizon_summary()))]
    data, _ = call("export-data-download.data", "export-table-btn.n_clicks", 1, 1, 1, "run",
                   "stats", "csv", "graphml", stats, None, store, x0, "cor6", 0.6, "auto", 400, 1e-4)
    table = pd.read_csv(io.StringIO(data["content"]))
    assert f"decided to instant {k} of 408" in dict(zip(table["quantity"], table["value"]))[HORIZON_ROW]

    from app.callbacks.compare import compare_records, compare_runs

    # the Compare tab's runs and table (its callback's budget is fixed at import: a busy
    # test machine would stop the second rule)
    results, skipped = compare_runs(graph, ["cor6", "thm8"], 0.6, x0, 400, 1e-4, budget=240.0)
    assert skipped == []
    rows = compare_records(results)
    cells = {r["rule"]: r["decided"] for r in rows}
    assert cells["cor6 (oracle, 50 digits)"] == f"to instant {k} of 408"
    thm8 = simulate(graph, "thm8", x0, gamma=0.6, t_end=400)
    assert cells[run_label(thm8)] == ("to T1" if thm8.horizon["instant"] is None else
                             f"to instant {thm8.horizon['instant']} of {thm8.n_events_total}")
