"""The dashboard's callbacks, called directly (no browser)."""

from __future__ import annotations

import base64
import importlib
import pkgutil
import types

import numpy as np
import pytest
from dash import DiskcacheManager, no_update

import app
from app import ids
from app.callbacks.graph_editor import apply_edit, drawn_positions
from app.callbacks.io import decode_upload
from app.callbacks.simulation import formula_markdown
from app.callbacks import sweep as sweep_cb
from app.compute import sweep as sweep_job
from app.compute.sweep import new_job, step_job
from app.compute.simulation import make_x0, parse_a, run_simulation, simulation_outputs
from app.state import graph_from_store, graph_to_store
from consensus import ConsensusError, example1, example2

from callback_harness import call, dash_app  # noqa: F401 -- fixtures


def _modules():
    for info in pkgutil.walk_packages(app.__path__, "app."):
        if info.name == "app.wsgi":
            continue
        yield importlib.import_module(info.name)


def test_no_module_level_mutable_state():
    import sys

    import consensus  # noqa: F401  (registries imported from the package are not the app's)

    foreign = {id(v) for m, mod in list(sys.modules.items()) if m.startswith("consensus")
               for v in vars(mod).values()}
    bad = []
    for mod in _modules():
        for name, val in vars(mod).items():
            if name.startswith("__") or id(val) in foreign:
                continue
            if isinstance(val, (list, dict, set, bytearray)):
                bad.append(f"{mod.__name__}.{name}")
    assert bad == []


def test_store_round_trip_keeps_positions_and_name():
    g = example2()
    g2 = graph_from_store(graph_to_store(g))
    assert g2.labels == g.labels and g2.name == "example2"
    assert (g2.laplacian == g.laplacian).all()
    assert g2.positions == g.positions


def test_gamma_change_updates_statistics(call):
    store = graph_to_store(example1())
    x0, _ = make_x0(example1(), "paper", 0, "")
    out9 = call("fig-traj.figure", "gamma-slider.value", store, x0, "thm5", 0.9, "auto", 20, 1e-4)
    out3 = call("fig-traj.figure", "gamma-slider.value", store, x0, "thm5", 0.3, "auto", 20, 1e-4)
    assert out9[3] != out3[3]
    assert {r["quantity"]: r["value"] for r in out9[3]}["consensus value ν"] == "1.6304"


def test_bad_value_keeps_last_state_and_reports_beside_control(call):
    store = graph_to_store(example1())
    x0 = [1.0, 2.0, 3.0, 4.0]
    out = call("fig-traj.figure", "a-input.value", store, x0, "thm5", 0.9, "-3", 20, 1e-4)
    assert out[:5] == (no_update,) * 5
    assert "msg-error" in out[6].className       # beside the a field
    out = call("fig-traj.figure", "t-end.value", store, x0, "thm5", 0.9, "auto", -1, 1e-4)
    assert "t_end" in out[7].children


def test_rule_switches_on_reducible_graph(call):
    out = call("rule.options", "graph-store.data", graph_to_store(example2()), "thm5", 0.9,
               ["thm5", "cor3", "thm6", "thm9", "continuous"], "cor3")
    opts, value, msg, _, compared, _, swept = out
    assert value == "thm7" and "switched" in msg.children
    assert compared == ["thm7", "cor6", "thm8", "thm9", "continuous"]   # Table 5's rules
    assert swept == "cor6"
    disabled = {o["value"] for o in opts if o.get("disabled")}
    assert {"thm1", "thm5", "cor1"} <= disabled


def test_editing_add_node_edge_delete():
    g = example1()
    g2, _, _ = apply_edit(ids.ADD_NODE, g)
    assert g2.n_agents == 5 and not g2.diagnostics.has_spanning_tree
    g3, _, _ = apply_edit(ids.ADD_EDGE, g2, src="1", tgt="5", weight=2.0)
    assert g3.diagnostics.n_scc == 2 and g3.diagnostics.has_spanning_tree
    g4, _, _ = apply_edit(ids.DELETE, g3, selected_nodes=[{"id": "5"}])
    assert (g4.laplacian == g.laplacian).all()
    with pytest.raises(ConsensusError):
        apply_edit(ids.ADD_EDGE, g, src="1", tgt="1", weight=1.0)


def test_draw_edge_by_two_taps():
    g = example1()
    new, msg, pending = apply_edit(ids.CYTO, g, tapped={"id": "1"}, draw=True, pending=None)
    assert new is None and pending == "1"
    new, msg, pending = apply_edit(ids.CYTO, g, tapped={"id": "3"}, draw=True, pending="1", weight=1.5)
    assert pending is None and new.adjacency[2, 0] == 1.5


def test_matrix_edit_and_bad_matrix():
    from app.editor.editing import matrix_rows

    g = example1()
    rows = matrix_rows(g)
    rows[0]["3"] = 1.0
    new, _, _ = apply_edit(ids.MATRIX, g, rows=rows)
    assert new.adjacency[0, 2] == 1.0
    rows[0]["3"] = -1
    with pytest.raises(ConsensusError):
        apply_edit(ids.MATRIX, g, rows=rows)


def test_drag_positions_are_kept():
    els = [{"data": {"id": "1"}, "position": {"x": 130.0, "y": -260.0}},
           {"data": {"id": "1→2", "source": "1", "target": "2"}}]
    assert drawn_positions(els) == {"1": (1.0, 2.0)}


@pytest.mark.parametrize("fmt", ["csv", "edgelist", "graphml", "gml", "json"])
def test_upload_every_format(fmt):
    from consensus.readwrite.io import dumps_graph

    text = dumps_graph(example2(), fmt)
    ext = {"edgelist": "csv"}.get(fmt, fmt)
    url = "data:application/octet-stream;base64," + base64.b64encode(text.encode()).decode()
    g = decode_upload(url, f"g.{ext}")
    assert g.n_agents == 7 and g.diagnostics.n_scc == 2


def test_bad_upload_message(call):
    url = "data:text/csv;base64," + base64.b64encode(b"0,1\n1\n").decode()
    data, msg = call("upload-msg.children", "upload.contents", url, "bad.csv")
    assert data is no_update and "bad.csv" in msg.children


def test_x0_modes():
    g = example1()
    assert make_x0(g, "paper", 0, "")[0] == [3.147, 4.058, -3.73, 4.134]
    assert len(make_x0(g, "random", 3, "")[0]) == 4
    assert make_x0(g, "edit", 0, "1, 2, 3, 4")[0] == [1, 2, 3, 4]
    with pytest.raises(ConsensusError):
        make_x0(g, "edit", 0, "1, 2")
    assert parse_a("auto") is None and parse_a("0.05") == 0.05 and parse_a("0.05,0.08") == (0.05, 0.08)


def test_formula_has_equation_and_tex():
    md = formula_markdown("thm5")
    assert "Theorem 5" in md and "eq. (40)" in md and "$$" in md


def test_simulation_outputs_keys():
    g = example1()
    res = run_simulation(g, "thm1", 0.9, "auto", [3.147, 4.058, -3.73, 4.134], 20, 1e-4)
    out = simulation_outputs(res)
    assert set(out) == {"traj", "lyap", "int", "stats"}
    assert any(s.line.dash == "dash" for s in out["int"].layout.shapes)   # tau0 line


def test_sweep_job_in_chunks():
    job = new_job(graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 2, 0)
    assert job["state"] == "running"
    while job["state"] == "running":
        job = step_job(job, budget=0.0)
    assert [r["gamma"] for r in job["rows"]] == [0.3, 0.6, 0.9]
    with pytest.raises(ConsensusError):
        new_job(graph_to_store(example2()), "thm5", 0.1, 0.9, 3, 2, 0)


def test_sweep_job_runs_to_the_end_publishing_each_chunk():
    """What the background job does (app/callbacks/sweep.py::run_job): every chunk is
    published without the graph, and the rows equal the package's gamma sweep."""
    from consensus.analysis.experiments import gamma_sweep

    seen = []
    job = sweep_job.run_job(new_job(graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 4, 2, job_id=7),
                           seen.append, chunk=0.0)
    assert job["state"] == "done" and len(seen) >= 3
    assert all("graph" not in p and p["id"] == 7 for p in seen)
    assert [len(p["rows"]) for p in seen] == sorted(len(p["rows"]) for p in seen)   # never goes back
    assert seen[-1]["done_runs"] == 12 and seen[-1]["state"] == "done"
    ref = gamma_sweep(example1(), "thm6", gammas=(0.3, 0.6, 0.9), runs=4, seed=2)
    np.testing.assert_allclose(sweep_cb.job_frame(job)[["n_events", "T1", "min_interval"]].to_numpy(),
                               ref[["n_events", "T1", "min_interval"]].to_numpy())
    assert "done" in sweep_cb.final_message(sweep_job.published(job)).children


def test_sweep_job_stops_at_its_wall_clock_budget():
    seen = []
    job = sweep_job.run_job(new_job(graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 20, 0),
                           seen.append, chunk=0.0, budget=0.0)
    assert job["state"] == "budget" and len(job["rows"]) < 9 and seen[-1]["done_runs"] >= 1
    assert seen[-1]["state"] == "budget"
    assert "120 s at most" in sweep_cb.final_message(job).children


def _sweep_callback(dash_app, first_input):
    (key,) = [k for k, v in dash_app.callback_map.items()
              if "sweep" in k and v["inputs"][0]["id"] == first_input]
    return dash_app.callback_map[key]["callback"].__wrapped__


def _background_key(dash_app):
    (key,) = [k for k in dash_app.callback_map if k.startswith(f"{ids.SWEEP_RESULT}.data")]
    return key


def test_sweep_is_a_background_callback_with_progress_and_cancel(dash_app):
    bg = dash_app.callback_map[_background_key(dash_app)]["background"]
    assert [str(o) for o in bg["progress"]] == [f"{ids.SWEEP_LIVE}.data"]
    assert bg["cancel"] == [{"id": ids.SWEEP_CANCEL, "property": "n_clicks"}]
    assert isinstance(dash_app._background_manager, DiskcacheManager)   # our JobManager subclass


def test_sweep_draw_and_cancel_callbacks(dash_app):
    """The versions of one sweep may reach the browser in any order; the most advanced
    one of the latest Start click is drawn."""
    placeholder = sweep_job.published(new_job(graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 2, 0, 2))
    job = sweep_job.published(step_job(new_job(graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 2, 0, 2),
                                      budget=0.0))
    assert job["state"] == "running" and len(job["rows"]) == 1 and placeholder["rows"] == []
    draw = _sweep_callback(dash_app, ids.SWEEP_PENDING)
    cancel = _sweep_callback(dash_app, ids.SWEEP_CANCEL)

    fig, table, value, top, label, msg, shown = draw(placeholder, None, None, 2)
    assert table == [] and (value, top) == ("0", "6") and "running" in msg.children
    fig, table, value, top, label, msg, shown = draw(placeholder, job, None, 2)
    assert len(table) == 1 and (value, top) == ("2", "6") and label == "1 / 3 γ · running"
    assert shown == job                                   # what the export panel saves
    # a late placeholder (its response after the first progress) does not wipe the rows
    assert draw(placeholder, job, None, 2)[6] == job
    # versions of an earlier sweep (an older Start click) are not drawn
    assert draw(None, job, None, 3) == (no_update,) * 7
    # Cancel keeps the rows done so far, and says how many
    stopped = cancel(1, placeholder, job, None, 2)
    assert stopped["state"] == "cancelled" and stopped["rows"] == job["rows"]
    *_, msg, shown = draw(placeholder, job, stopped, 2)
    assert "cancelled after 1 of 3" in msg.children and shown == stopped
    # progress of a poll already in flight at the Cancel does not redraw "running"
    later = {**job, "done_runs": 4}
    assert draw(placeholder, later, stopped, 2)[6] == stopped
    # a failed job shows its error
    failed = {**job, "state": "failed", "error": "sweep: the server is already running 2 sweeps"}
    assert "already running" in draw(placeholder, job, failed, 2)[5].children
    # stores the server did not write are ignored, not a 500
    for forged in ({**job, "rows": [{"gamma": "x", "T1": []}]}, {**job, "state": "weird"},
                   {**job, "runs": "5"}, {"rule": "thm6"}, [1, 2], None):
        assert draw(None, forged, None, 2) == (no_update,) * 7
    # a click that arrives after the job ended changes nothing
    assert cancel(1, None, None, {**job, "state": "done"}, 2) is no_update


def test_background_cache_dir_is_private(tmp_path, monkeypatch):
    from app.jobs import background

    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    d = background.cache_dir()
    assert d.is_dir() and (d.stat().st_mode & 0o077) == 0
    # diskcache unpickles what is there, and Dash keeps its signing secret there:
    # no access at all for group or others, and no link to somewhere else
    for mode in (0o777, 0o755, 0o750, 0o701):
        d.chmod(mode)
        with pytest.raises(PermissionError, match="no access for group or others"):
            background.cache_dir()
    d.chmod(0o700)
    assert background.cache_dir() == d
    link = tmp_path / "link"
    link.symlink_to(d)
    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(link))
    with pytest.raises(PermissionError, match="not a link"):
        background.cache_dir()


def _kill(pid):
    """Kill a job process if it is still there (it may end between any two calls)."""
    import psutil

    try:
        psutil.Process(pid).kill()
    except psutil.NoSuchProcess:
        pass


def _start_job(mgr, key, args):
    """Start the sweep's background job the way Dash's dispatch does; its process id."""
    (job_fn,) = mgr.func_registry.values()
    context = {"args_grouping": None, "using_args_grouping": False, "outputs_grouping": None,
               "using_outputs_grouping": False, "inputs_list": [], "states_list": [],
               "outputs_list": [], "input_values": {}, "state_values": {},
               "triggered_inputs": [], "ignore_register_page": True}
    return mgr.call_job_fn(key, job_fn, args, context)


@pytest.mark.parametrize("which", ["cached_property's lock", "a lock of the test's"])
def test_sweep_job_starts_even_while_another_thread_holds_a_lock(dash_app, monkeypatch, which):
    """Regression: forked from a threaded web process, a job inherited a lock held by
    another request's thread and hung forever (Python 3.11's class-wide
    ``cached_property`` lock, taken by ``Diagnostics.has_spanning_tree``). Jobs now
    start from a single-threaded fork server (app/jobs/background.py).

    Python 3.12 dropped that lock, and the hazard is any lock held at a fork: the second
    case installs one of its own on the same path (``has_spanning_tree``, in this process
    only: a job forked from it would inherit the lock held, one from the fork server
    never sees it), so the regression is checked on every Python the project supports."""
    import threading
    import time
    import uuid

    from app.jobs import background
    from consensus.network.diagnostics import Diagnostics

    from functools import cached_property

    if which == "cached_property's lock":
        locks = [v.lock for v in vars(Diagnostics).values()
                 if isinstance(v, cached_property) and hasattr(v, "lock")]
        if not locks:  # Python >= 3.12: the other case covers it
            pytest.skip("this Python's cached_property has no lock")
    else:
        lock = threading.Lock()
        orig = vars(Diagnostics)["has_spanning_tree"].fget

        def guarded(self):   # as 3.11's cached_property: the lock only while root_sccs is unknown
            if "root_sccs" not in self.__dict__:
                with lock:
                    return orig(self)
            return orig(self)

        monkeypatch.setattr(Diagnostics, "has_spanning_tree", property(guarded))
        locks = [lock]
    mgr = dash_app._background_manager
    assert type(mgr).__name__ == "JobManager" and background.START_METHOD == "forkserver"
    held, release = threading.Event(), threading.Event()

    def hold():
        for lock in locks:          # what a concurrent request computing diagnostics holds
            lock.acquire()
        held.set()
        release.wait(30)
        for lock in locks:
            lock.release()

    t = threading.Thread(target=hold)
    t.start()
    held.wait(5)
    key = uuid.uuid4().hex
    try:
        pid = _start_job(mgr, key, [{"id": 1}, graph_to_store(example1()), "thm6", 0.3, 0.9, 2, 2, 0])
        end = time.monotonic() + 30
        while not mgr.result_ready(key) and time.monotonic() < end:
            time.sleep(0.05)
        ready = mgr.result_ready(key)
        if not ready:
            _kill(pid)
        assert ready, "the sweep job hung"
        stored = mgr.get_result(key, pid)
        assert stored["state"] == "done" and len(stored["rows"]) == 2
    finally:
        release.set()
        t.join()


def test_compare_callback(call):
    store = graph_to_store(example1())
    fig, table, msg = call("fig-compare.figure", "compare-run.n_clicks", 1, "grid", "compare", store,
                           [3.147, 4.058, -3.73, 4.134], 0.9,
                           ["thm5", "cor3", "thm6", "thm9", "continuous", "cor4"], 20, 1e-4, [])
    assert [r["rule"] for r in table] == ["thm5", "cor3", "thm6", "thm9", "continuous"]
    assert "cor4" in msg.children
    # the oracle option adds the first rule at 50 digits, with the same instants
    _, table, _ = call("fig-compare.figure", "compare-run.n_clicks", 1, "grid", "compare", store,
                       [3.147, 4.058, -3.73, 4.134], 0.9, ["thm5", "thm6"], 20, 1e-4, ["oracle"])
    assert [r["rule"] for r in table] == ["thm5", "thm6", "thm5 @50 digits"]
    assert table[0]["events"] == table[2]["events"] and table[0]["T1"] == table[2]["T1"]


def test_layout_builds_fresh_each_time():
    from app.layout import build_layout

    a, b = build_layout(), build_layout()
    assert a is not b
    assert isinstance(app.create_app, types.FunctionType)


def test_background_job_slots_are_bounded_and_freed(tmp_path, monkeypatch):
    """At most max_jobs() sweeps of one server run at once; a finished job frees its slot,
    and so does a killed one (Cancel kills the process before its `finally`)."""
    import subprocess
    import sys

    from app.jobs import background
    from consensus import LimitExceededError

    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "cache").mkdir(mode=0o700)          # as the manager makes it (cache_dir)
    # a slot held by another live process, the way a running job of this server holds it
    # (a job process knows its server instance: _run_job sets it)
    holder = subprocess.Popen([sys.executable, "-c", (
        "import time; from app.jobs import background as b\n"
        f"b._JOB.set(({str(tmp_path / 'cache')!r}, 'progress', 'key', {background.server_instance()!r}))\n"
        "with b.job_slot(limit=2):\n    print('held', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True, env={**__import__("os").environ})
    try:
        assert holder.stdout.readline().strip() == "held"
        with background.job_slot(limit=2):                       # the second slot
            with pytest.raises(LimitExceededError, match="already running 2 sweeps, its limit"):
                with background.job_slot(limit=2):
                    pass
        with background.job_slot(limit=2):                       # freed by the block's end
            pass
        with pytest.raises(LimitExceededError):
            with background.job_slot(limit=1):
                pass
        holder.kill()                                            # killed, never released
        holder.wait()
        with background.job_slot(limit=1):                       # its slot is free again
            pass
    finally:
        holder.kill()
    monkeypatch.setenv("ETC_CONSENSUS_MAX_JOBS", "0")
    with pytest.raises(LimitExceededError, match="at least 1"):
        background.max_jobs()
    monkeypatch.setenv("ETC_CONSENSUS_MAX_JOBS", "3")
    assert background.max_jobs() == 3


def test_sweep_beyond_the_job_limit_says_the_server_is_busy(dash_app, tmp_path, monkeypatch):
    from app.jobs import background

    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("ETC_CONSENSUS_MAX_JOBS", "1")
    sweep_fn = dash_app.callback_map[_background_key(dash_app)]["callback"].__wrapped__
    seen = []
    with background.job_slot():                     # the one slot, taken
        result = sweep_fn(seen.append, {"id": 4}, graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 2, 0)
    assert result["state"] == "failed" and result["id"] == 4 and result["rows"] == []
    assert "already running 1 sweep, its limit" in result["error"] and seen == []
    assert "already running" in sweep_cb.final_message(result).children
    result = sweep_fn(seen.append, {"id": 5}, graph_to_store(example1()), "thm6", 0.3, 0.9, 3, 2, 0)
    assert result["state"] == "done" and len(result["rows"]) == 3 and seen


def test_sweep_job_stops_when_nobody_reads_its_progress():
    """A closed or reloaded page stops polling: its job stops instead of running to its budget."""
    from app.jobs import background

    mk = lambda: new_job(graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 20, 0)  # noqa: E731
    job = sweep_job.run_job(mk(), chunk=0.0, unread=lambda: True, patience=0.0)
    assert job["state"] == "abandoned" and len(job["rows"]) < 9
    assert "nobody was watching" in sweep_cb.final_message(job).children
    assert sweep_job.run_job(mk(), chunk=0.0, unread=lambda: False, patience=0.0)["state"] == "done"
    assert background.progress_unread() is None           # outside a job process


def test_sweep_job_answers_every_failure(dash_app, tmp_path, monkeypatch):
    """A job ends with an answer whatever happens inside it: never a 500 at the poll."""
    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    sweep_fn = dash_app.callback_map[_background_key(dash_app)]["callback"].__wrapped__
    store = graph_to_store(example1())
    with pytest.raises(ConsensusError, match="seed"):          # refused up front
        new_job(store, "thm6", 0.3, 0.9, 3, 2, -1)
    # `started` refuses it and hands nothing over; a field changed between the hand-off
    # and the job is answered as a failed job (never a sweep stuck at "running")
    refused = sweep_fn(lambda p: None, {"id": 1}, store, "thm6", 0.3, 0.9, 3, 2, -1)
    assert refused["state"] == "failed" and refused["id"] == 1 and "seed" in refused["error"]
    assert "seed: must be" in sweep_cb.final_message(refused).children
    assert sweep_cb.current_job(1, refused) == refused                  # drawn as such
    # a hand-off the server did not write starts nothing (refused by its schema, or ignored)
    from dash.exceptions import PreventUpdate

    for forged in (None, 1, {"id": "1"}, {"id": True}, {}):
        try:
            out = sweep_fn(lambda p: None, forged, store, "thm6", 0.3, 0.9, 3, 2, 0)
        except PreventUpdate:
            out = no_update
        assert out is no_update

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(sweep_cb, "run_job", broken)
    result = sweep_fn(lambda p: None, {"id": 2}, store, "thm6", 0.3, 0.9, 3, 2, 0)
    assert result["state"] == "failed" and result["id"] == 2
    assert "internal error (RuntimeError)" in sweep_cb.final_message(result).children


@pytest.mark.slow
def test_real_sweep_job_nobody_polls_stops_by_itself(dash_app):
    """In a real job process (fork server), with no poll reading its progress, a long sweep
    stops after ABANDON_SECONDS instead of holding its slot and a core for 120 s."""
    import time
    import uuid


    mgr = dash_app._background_manager
    key = uuid.uuid4().hex
    t0 = time.monotonic()
    # a sweep that takes minutes (99 γ x 500 runs on Example 1 now take ~3 s)
    from consensus.network.presets import GENERATORS

    ring = GENERATORS["ring"](40)
    pid = _start_job(mgr, key, [{"id": 1}, graph_to_store(ring), "thm5", 0.1, 0.9, 99, 500, 0])
    try:
        while not mgr.result_ready(key) and time.monotonic() - t0 < sweep_job.ABANDON_SECONDS + 20:
            time.sleep(0.2)
        elapsed = time.monotonic() - t0
        assert mgr.result_ready(key), "the unwatched job kept running"
        result = mgr.get_result(key, pid)
        assert result["state"] == "abandoned" and elapsed >= sweep_job.ABANDON_SECONDS
        assert len(result["rows"]) < 99
    finally:
        _kill(pid)
