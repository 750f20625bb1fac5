"""The Sweep tab with a per-agent rule: a sweep of one of its parameters (issue 13).

* the background job's rows equal :func:`parameter_sweep`'s for the same seed,
  however the (value, run) pairs are cut into chunks;
* the fields follow the rule: γ for a centralised rule, the rule's parameter
  (and its admissible range on the graph) for a per-agent one;
* an inadmissible span or parameter is named with its range, beside the controls;
* the table drawn is the job's rows, under the swept parameter's columns.
"""

from __future__ import annotations

import numpy as np
import pytest
from dash import no_update

from app import ids
from app.callbacks import sweep as sweep_cb
from app.compute import sweep as sweep_job
from app.compute.simulation import MAX_EVENTS
from app.state import graph_to_store
from consensus import ConsensusError, example1, example2
from consensus.analysis.parameter_sweep import parameter_sweep
from consensus.network.presets import random_symmetric

from callback_harness import call, dash_app  # noqa: F401 -- fixtures

_LAM2 = 4.152786777650459      # lambda_2 of Example 2's Laplacian (checked below)


def _job(rule="seyboth", parameter="alpha", lo=0.5, hi=3.5, steps=4, runs=6, seed=3, graph=None,
         job_id=0):
    return sweep_job.new_job(graph_to_store(graph or example2()), rule, lo, hi, steps, runs, seed,
                            job_id, parameter)


def _frame_equal(got, ref):
    assert list(got.columns) == list(ref.columns)
    np.testing.assert_array_equal(got.to_numpy(float), ref.to_numpy(float))


@pytest.mark.parametrize("rule,parameter,lo,hi,graph", [
    ("seyboth", "alpha", 0.5, 3.5, example2()),
    ("seyboth-dyn", "beta", 0.2, 2.0, example2()),
    ("dfj-dist", "sigma", 0.2, 0.8, random_symmetric(8, seed=3)),
])
def test_the_job_equals_parameter_sweep_in_any_chunks(rule, parameter, lo, hi, graph):
    ref = parameter_sweep(graph, rule, parameter, np.linspace(lo, hi, 4).round(6), runs=6,
                          seed=3, max_events=MAX_EVENTS)
    seen = []
    out = sweep_job.run_job(_job(rule, parameter, lo, hi, graph=graph), seen.append, chunk=0.0)
    assert out["state"] == "done" and out["stopped"] == 0
    _frame_equal(sweep_cb.job_frame(out), ref)
    # chunk=0: every chunk has the first size (8 runs); progress after each one
    assert [p["done_runs"] for p in seen] == [8, 16, 24]
    assert all("graph" not in p and p["parameter"] == parameter for p in seen)
    # one chunk per call, then the rest: the same rows
    job = sweep_job.step_job(_job(rule, parameter, lo, hi, graph=graph), budget=0.0)
    assert job["state"] == "running" and len(job["partial"]) + 6 * len(job["rows"]) == 8
    job = sweep_job.step_job(job, budget=1e9)
    _frame_equal(sweep_cb.job_frame(job), ref)


def test_fields_follow_the_rule():
    g = example2()
    assert np.isclose(np.sort(np.abs(np.linalg.eigvals(np.asarray(g.laplacian)).real))[1], _LAM2)
    # thm5 -> seyboth: the alpha field, 10 % .. 90 % of lambda_2, the range shown
    opts, p, style, label, title, rng, lo, hi, axis = sweep_cb.axis_fields(
        g, "seyboth", None, "gamma", 0.1, 0.9)
    assert [o["value"] for o in opts] == ["c0", "c1", "alpha", "period"]
    assert (p, style, label, axis) == ("alpha", {}, "α from", "alpha")
    # 10 % and 90 % of lambda_2, offered to 4 significant digits (default_values)
    assert (lo, hi) == (0.4153, 3.738)
    assert (lo, hi) == (float(f"{0.1 * _LAM2:.4g}"), float(f"{0.9 * _LAM2:.4g}"))
    assert "(0, 4.15279)" in rng and "lambda_2" in title
    # typed values are kept while the swept quantity and their admissibility stay
    *_, lo2, hi2, _ = sweep_cb.axis_fields(g, "seyboth-dyn", "alpha", "alpha", 1.0, 2.0)
    assert (lo2, hi2) == (no_update, no_update)
    # ... but not beyond the range (a new graph) nor for another parameter
    assert sweep_cb.axis_fields(g, "seyboth", "alpha", "alpha", 1.0, 5.0)[6:8] != (no_update,) * 2
    *_, lo3, hi3, axis3 = sweep_cb.axis_fields(g, "seyboth", "period", "alpha", 1.0, 2.0)
    assert (lo3, hi3, axis3) == (0.01, 0.1, "period")
    # back to a centralised rule: γ, the parameter hidden
    out = sweep_cb.axis_fields(g, "thm5", "alpha", "alpha", 1.0, 2.0)
    assert out[:4] == ([], None, {"display": "none"}, "γ from") and out[6:] == (0.1, 0.9, "gamma")
    assert sweep_cb.axis_fields(g, "thm7", None, "gamma", 0.2, 0.3)[6:8] == (no_update,) * 2


@pytest.mark.parametrize("kwargs,needle", [
    ({"hi": 4.2}, "α to: alpha must lie in (0, 4.15279) = (0, lambda_2) on this graph, got 4.2"),
    ({"lo": 0.0}, "α from: alpha must lie in (0, 4.15279) = (0, lambda_2) on this graph, got 0"),
    ({"lo": None}, "α from: alpha must lie in (0, 4.15279)"),
    ({"parameter": "c1", "lo": 0.0, "hi": 1.0}, "c0, c1: need c0 + c1 > 0"),
    ({"parameter": "period", "lo": -1.0}, "h from: period must lie in (0, inf)"),
    ({"runs": 501}, "runs: must be a whole number from 1 to 500, got 501"),
    ({"rule": "dfj-dist", "parameter": "sigma", "lo": 0.2, "hi": 0.8}, "undirected"),
])
def test_bad_fields_are_named_with_their_range(kwargs, needle):
    with pytest.raises(ConsensusError) as exc:
        _job(**kwargs)
    assert needle in str(exc.value)


def test_a_parameter_the_rule_lacks_falls_back_to_its_default():
    """The dropdown may hold sigma while the rule is seyboth for one round trip: alpha."""
    assert _job(parameter="sigma")["parameter"] == "alpha"


def test_the_start_callback_puts_the_message_beside_the_controls(call):
    store = graph_to_store(example2())
    pending, msg, *_ = call("sweep-pending.data", "sweep-start.n_clicks", 1, store, "seyboth",
                            0.5, 9.0, 3, 2, 0, "alpha")
    assert pending is no_update and "α to: alpha must lie in (0, 4.15279)" in msg.children
    pending, msg, handoff, *_ = call("sweep-pending.data", "sweep-start.n_clicks", 1, store,
                                     "seyboth", 0.5, 3.0, 3, 2, 0, "alpha")
    assert pending["parameter"] == "alpha" and pending["values"] == [0.5, 1.75, 3.0]
    assert handoff == {"id": 1}            # a per-agent rule's sweep is always the job's


def test_draw_shows_the_job_rows_under_the_parameter_columns(dash_app):
    job = sweep_job.published(sweep_job.run_job(_job(steps=3, runs=4, job_id=5), chunk=0.0))
    fig, table, value, top, label, msg, shown = _draw(dash_app)(None, None, job, 5)
    ref = parameter_sweep(example2(), "seyboth", "alpha", [0.5, 2.0, 3.5], runs=4, seed=3,
                          max_events=MAX_EVENTS).round(4)
    assert [list(r) for r in table] == [list(ref.columns)] * 3
    np.testing.assert_array_equal(np.array([list(r.values()) for r in table], float),
                                  ref.to_numpy(float))
    assert (value, top, label) == ("12", "12", "3 / 3 α") and "done" in msg.children
    assert [t.name for t in fig.data] == ["broadcasts", "T1"]
    np.testing.assert_array_equal(fig.data[0].y, sweep_cb.job_frame(job)["broadcasts"])
    cols = [k for k, v in dash_app.callback_map.items() if k.startswith(f"{ids.SWEEP_TABLE}.columns")]
    header = dash_app.callback_map[cols[0]]["callback"].__wrapped__
    assert [c["id"] for c in header(shown)] == list(ref.columns)
    # a centralised job keeps the γ columns
    central = sweep_job.published(sweep_job.new_job(graph_to_store(example1()), "thm6", 0.3, 0.9,
                                                  3, 2, 0))
    assert [c["id"] for c in header(central)] == ["gamma", "tau0", "min_interval", "n_events", "T1"]


def _draw(dash_app):
    (key,) = [k for k, v in dash_app.callback_map.items()
              if "sweep" in k and v["inputs"][0]["id"] == ids.SWEEP_PENDING]
    return dash_app.callback_map[key]["callback"].__wrapped__


def test_forged_per_agent_stores_are_ignored(dash_app):
    """Stores the server did not write are not drawn (and are not a 500)."""
    job = sweep_job.published(_job(steps=2, runs=2, job_id=1))
    draw = _draw(dash_app)
    assert draw(job, None, None, 1)[4] == "0 / 2 α · running"
    for forged in ({**job, "values": "x"}, {**job, "parameter": 3},
                   {**job, "rows": [{"alpha": [], "T1": "x"}]}):
        assert draw(forged, None, None, 1) == (no_update,) * 7


@pytest.mark.slow
def test_the_first_job_of_a_fresh_process_stops_no_run_early():
    """A job is a fresh process: the engine's kernels load (numba's cache) before any run is
    timed, so the first run does not spend its per-run budget on loading them."""
    import os
    import subprocess
    import sys

    code = ("from app.callbacks import sweep as cb; from app.compute import sweep as sweep_job; from app.state import graph_to_store; "
            "from consensus.network.presets import random_symmetric as s; "
            "job = sweep_job.new_job(graph_to_store(s(6, seed=0)), 'dfj-dist', 0.2, 0.8, 2, 4, 1, 0, "
            "'sigma'); print(sweep_job.run_job(job, chunk=0.0)['stopped'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "0"


@pytest.mark.parametrize("ties", ["sequential", "simultaneous"])
def test_the_job_runs_with_the_per_agent_rows_ties(ties):
    """The per-agent row's ties field reaches every run of the sweep (issue 21): the job
    equals parameter_sweep with the same ties, and the two semantics differ on the 5-path."""
    from consensus.network.presets import path_graph

    g = path_graph(5)
    values = np.linspace(0.2, 0.8, 2).round(6)
    ref = parameter_sweep(g, "dfj-dist", "sigma", values, runs=4, seed=1,
                          max_events=MAX_EVENTS, ties=ties)
    job = sweep_job.new_job(graph_to_store(g), "dfj-dist", 0.2, 0.8, 2, 4, 1, 0, "sigma",
                            "" if ties == "simultaneous" else ties)
    assert job["ties"] == ties
    out = sweep_job.run_job(job, lambda p: None, chunk=0.0)
    _frame_equal(sweep_cb.job_frame(out), ref)
    other = parameter_sweep(g, "dfj-dist", "sigma", values, runs=4, seed=1, max_events=MAX_EVENTS,
                            ties="simultaneous" if ties == "sequential" else "sequential")
    assert not np.array_equal(other["broadcasts"].to_numpy(), ref["broadcasts"].to_numpy())
    with pytest.raises(ConsensusError):
        sweep_job.new_job(graph_to_store(g), "dfj-dist", 0.2, 0.8, 2, 4, 1, 0, "sigma", "both")
