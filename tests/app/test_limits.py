"""The dashboard's limits: node/edge caps and per-request budgets (issue 6)."""

from __future__ import annotations

import base64
import time

import numpy as np
import pytest
from dash import no_update

from app.compute import simulation as compute
from app import ids
from app.callbacks import sweep
from app.compute import sweep as sweep_job
from app.callbacks.compare import compare_runs
from app.callbacks.io import decode_upload
from app.compute.simulation import MAX_EDGES, MAX_NODES, budget_note, run_simulation
from app.state import graph_to_store
from consensus import Graph, LimitExceededError, example1, random_x0
from consensus.network import presets

from callback_harness import call, dash_app  # noqa: F401 -- fixtures


def _data_url(text: str) -> str:
    return "data:text/csv;base64," + base64.b64encode(text.encode()).decode()


def _matrix_csv(adj) -> str:
    return "\n".join(",".join(f"{v:g}" for v in row) for row in adj) + "\n"


def test_upload_beyond_node_cap_names_the_cap():
    m = MAX_NODES + 1
    adj = np.roll(np.eye(m), 1, axis=1)            # a directed ring
    with pytest.raises(LimitExceededError, match=f"{m} agents .* cap of {MAX_NODES}"):
        decode_upload(_data_url(_matrix_csv(adj)), "ring.csv")
    ok = decode_upload(_data_url(_matrix_csv(adj[:MAX_NODES, :MAX_NODES])), "ring.csv")
    assert ok.n_agents == MAX_NODES


def test_upload_beyond_edge_cap_names_the_cap():
    m = 50                                          # 50 * 49 = 2450 links
    adj = np.ones((m, m)) - np.eye(m)
    assert m * (m - 1) > MAX_EDGES
    with pytest.raises(LimitExceededError, match=f"links .* cap of {MAX_EDGES}"):
        decode_upload(_data_url(_matrix_csv(adj)), "dense.csv")


def test_upload_callback_keeps_last_graph_on_cap(call):
    adj = np.ones((50, 50)) - np.eye(50)
    store, msg = call("upload-msg.children", "upload.contents",
                       _data_url(_matrix_csv(adj)), "dense.csv")
    assert store is no_update
    assert "msg-error" in msg.className and "cap of 2000" in msg.children


def test_editor_add_node_at_cap_reports_beside_control(call):
    g = presets.directed_ring(MAX_NODES)
    store = graph_to_store(g)
    out = call("matrix-msg.children", "add-node.n_clicks",     # the editing callback
                None, None, 1, None, None, None, None, None, None, "keep",   # its 10 inputs
                store, [], "example1", 6, 0, None, None, 1.0, [], [], [], None, [])
    assert out[0] is no_update                                          # last good graph kept
    assert "msg-error" in out[1].className and f"cap of {MAX_NODES}" in out[1].children


def _long_run():
    # 200 agents, a tight tolerance: 6,776 triggering instants (0.03 s in the compiled
    # event loop of issue 23, 0.6 s in the numpy loop before it): the budgets below are
    # well under the run's time in either
    g = presets.random_strongly_connected(MAX_NODES, seed=0)
    return dict(graph=g, rule_id="thm5", gamma=0.9, a="auto",
                x0=[float(v) for v in random_x0(MAX_NODES, 0)], t_end=1e4, tol=1e-9)


def test_simulation_stops_at_the_budget_with_a_clear_status():
    start = time.perf_counter()
    res = run_simulation(**_long_run(), max_wall_time=1e-4)
    assert time.perf_counter() - start < 1e-4 + 1.0
    assert res.status in ("budget", "max_events")
    assert len(res.event_times) < 6776                  # stopped before it converged
    note = budget_note(res)
    assert "stopped early" in note and res.status in note


def test_single_run_cap_cannot_be_raised_by_the_caller():
    start = time.perf_counter()
    run_simulation(**_long_run(), max_wall_time=1e9)
    # the run's budget, then its round-off check's (issue 24)
    assert time.perf_counter() - start < compute.WALL_TIME + compute.CHECK_WALL_TIME + 1.5


def test_compare_shares_one_budget():
    kw = _long_run()
    rules = ["thm5", "cor3", "thm6", "continuous"]
    start = time.perf_counter()
    # tol 1e-300: no early stop, 20,000 instants (0.25 s) against each rule's 0.05 s share
    results, skipped = compare_runs(kw["graph"], rules, 0.9, kw["x0"], 1e6, 1e-300, budget=0.2)
    assert time.perf_counter() - start < 0.2 + 1.5
    assert len(results) + len(skipped) == len(rules)
    assert any(r.status == "budget" for r in results)
    results, skipped = compare_runs(kw["graph"], rules, 0.9, kw["x0"], 20, 1e-4, budget=0.0)
    assert results == [] and all("budget" in why for _, why in skipped)


def test_compare_callback_shows_budget_status(call, monkeypatch):
    kw = _long_run()
    monkeypatch.setattr(compute, "WALL_TIME", 1e-4)
    # in this process: a 200-agent graph would run in a fork-server child (issue 11),
    # which does not see the monkeypatched budget
    from app.callbacks import compare as compare_cb

    monkeypatch.setattr(compare_cb, "is_heavy", lambda graph: False)
    store = graph_to_store(kw["graph"])
    fig, table, msg = call("fig-compare.figure", "compare-run.n_clicks",
                            1, "overlay", "compare", store, kw["x0"], 0.9, ["thm5"],
                            kw["t_end"], kw["tol"], [])
    assert "budget" in msg.children and "thm5" in msg.children


def test_sweep_tick_is_bounded_and_reports_stopped_runs(monkeypatch):
    monkeypatch.setattr(sweep_job, "RUN_SECONDS", 1e-9)     # under any run's time
    g = example1()
    job = sweep_job.new_job(graph_to_store(g), "thm5", 0.5, 0.9, 3, 10, 0)
    job = {**job, "graph": graph_to_store(g)}
    start = time.perf_counter()
    job = sweep_job.step_job(job, budget=0.05)
    assert time.perf_counter() - start < 2.0
    assert job["stopped"] > 0            # counted, and shown in the sweep message


def test_sweep_rejects_graph_beyond_cap():
    big = Graph.from_edges([(str(i), str(i + 1), 1.0) for i in range(MAX_NODES)],
                           labels=[str(i) for i in range(MAX_NODES + 1)])
    with pytest.raises(LimitExceededError):
        sweep_job.new_job(graph_to_store(big), "thm5", 0.5, 0.9, 3, 10, 0)


@pytest.mark.parametrize("data", [None, {}, {"json": 5}, {"json": "x" * 1_000_001}])
def test_a_forged_graph_store_is_refused_before_any_work(data):
    from consensus import ConsensusError

    from app.state import graph_from_store

    with pytest.raises(ConsensusError):
        graph_from_store(data)


def test_an_oversized_graph_in_the_store_hits_the_dashboard_cap():
    from consensus import LimitExceededError
    from consensus.network.presets import directed_ring

    from app.state import graph_from_store, graph_to_store

    with pytest.raises(LimitExceededError, match="dashboard's cap"):
        graph_from_store(graph_to_store(directed_ring(250)))
