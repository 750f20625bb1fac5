"""Hostile and heavy requests (issue 11): bounded answers, slots before processes."""

from __future__ import annotations

import json
import threading
import time
import uuid

import plotly
import pytest

from app.limits import response_budget as budget
from app.compute.simulation import playback_payload, run_simulation, simulation_outputs
from app.state import graph_to_store
from consensus import example1, random_x0
from consensus.network import presets

from callback_harness import call, dash_app  # noqa: F401 -- fixtures


def _json_bytes(obj) -> int:
    return len(json.dumps(obj, cls=plotly.utils.PlotlyJSONEncoder))


@pytest.fixture(scope="module")
def heavy_run():
    """The issue's attack: a 200-agent ring (within the cap) under thm9, t_end 1e12, tol 1e-300."""
    g = presets.directed_ring(200)
    x0 = [round(float(v), 4) for v in random_x0(200, 0)]
    return run_simulation(g, "thm9", 0.9, "auto", x0, 1e12, 1e-300)


def test_heavy_simulate_answer_is_bounded(heavy_run):
    """It answered 172 MB; now each output is within its byte cap, with a note on the plot."""
    res = heavy_run
    assert res.status in ("max_events", "budget")        # 20,000 events, or 3 s on a busy machine
    assert len(res.times) * 200 > 10 * budget.FIGURE_POINTS
    out = simulation_outputs(res)
    for kind in ("traj", "lyap", "int", "stats"):
        assert _json_bytes(out[kind]) <= budget.OUTPUT_BYTES[kind], kind
    notes = " ".join(a.text or "" for a in out["traj"].layout.annotations)
    assert f"{len(res.event_times):,} events: first {budget.MARKER_POINTS:,} marked" in notes
    sim = _json_bytes(playback_payload(res))
    assert sim <= budget.OUTPUT_BYTES["playback"], sim   # the store: was 33 MB


def test_trajectory_thinning_keeps_exact_samples_and_envelope(heavy_run):
    res = heavy_run
    fig = simulation_outputs(res, agents=["1"])["traj"]
    trace = next(t for t in fig.data if t.name == "agent 1")
    t_all = list(res.times)
    # every point drawn is one of the run's own (exact) samples, the ends included
    index = {float(t): i for i, t in enumerate(t_all)}
    drawn = [index[float(t)] for t in trace.x]
    assert drawn[0] == 0 and drawn[-1] == len(t_all) - 1
    y = res.states[:, 0]
    assert max(trace.y) == pytest.approx(y.max()) and min(trace.y) == pytest.approx(y.min())


def test_playback_frames_are_exact_states_at_the_steps(heavy_run):
    from app.limits.response_budget import state_at_fraction

    sim = playback_payload(heavy_run)
    assert len(sim["frames"]) == budget.PLAYBACK_FRAMES and set(sim) >= {"t_final", "labels", "nu"}
    for k in (0, 37, 120):
        x, t = state_at_fraction(sim, k / 120)
        exact = heavy_run.state_at(t)
        exact = exact[0] if getattr(exact, "ndim", 1) > 1 else exact
        assert x == pytest.approx(exact, rel=1e-8, abs=1e-9)


@pytest.mark.parametrize("forged", [None, [], "x", {"t_final": 1}, {"t_final": 1, "frames": [[1]] * 10**4,
                                    "labels": ["1"], "lo": 0, "hi": 1, "nu": None},
                                    {"t_final": float("nan"), "frames": [[1], [2]], "labels": ["1"],
                                     "lo": 0, "hi": 1, "nu": None}])
def test_forged_playback_store_is_refused(forged):
    from app.limits.validation import InputError

    with pytest.raises(InputError):
        budget.check_playback(forged)


@pytest.mark.slow
def test_heavy_compare_stays_near_its_budget_and_bounded():
    """Compare with five rules answered 795 MB in 29 s; the continuous rule ignored the budget."""
    from app.callbacks.compare import compare_runs
    from consensus.drawing import compare_figures

    g = presets.directed_ring(200)
    x0 = [round(float(v), 4) for v in random_x0(200, 0)]
    start = time.perf_counter()
    results, skipped = compare_runs(g, ["thm5", "cor3", "thm6", "thm9", "continuous"], 0.9, x0,
                                    1e12, 1e-300)
    fig = budget.cap_figure(compare_figures.compare_figure(results, mode="grid", max_agents=budget.COMPARE_AGENTS))
    elapsed = time.perf_counter() - start
    assert elapsed < 6.0 + 6.0, elapsed               # 6 s of runs, figure included, generous margin
    assert len(fig.data) <= 2 * budget.COMPARE_AGENTS * len(results)
    assert _json_bytes(fig) < 4 * 2**20


def test_continuous_rule_is_held_to_the_wall_time_budget():
    """A 200-agent ring with t_end 1e6 took 4-10 s under the continuous rule: now it is
    stopped at the budget (a child process killed at the deadline) with a message."""
    from consensus import LimitExceededError

    g = presets.directed_ring(200)
    x0 = [float(v) for v in random_x0(200, 0)]
    start = time.perf_counter()
    try:
        run_simulation(g, "continuous", 0.9, "auto", x0, 1e6, 1e-300, max_wall_time=1.0)
    except LimitExceededError as exc:
        assert "wall-time budget of 1 s" in str(exc)
    assert time.perf_counter() - start < 1.0 + 1.5
    res = run_simulation(example1(), "continuous", 0.9, "auto", [1, 2, 3, 4], 20, 1e-4)
    assert res.status == "converged"


# ------------------------------------------------------------------ 4: slots before processes
def _forkserver_children():
    import psutil

    out = set()
    for p in psutil.Process().children(recursive=True):
        try:
            if "multiprocess.forkserver" in " ".join(p.parent().cmdline()):
                out.add(p.pid)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess, AttributeError):
            pass
    return out


def test_concurrent_starts_beyond_the_limit_spawn_nothing_and_answer_busy(tmp_path, monkeypatch):
    """40 concurrent Starts once spawned 39 processes for 2 jobs that could run."""
    import psutil

    from app import create_app

    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("ETC_CONSENSUS_MAX_JOBS", "2")
    mgr = create_app()._background_manager
    (job_fn,) = mgr.func_registry.values()
    context = {"args_grouping": None, "using_args_grouping": False, "outputs_grouping": None,
               "using_outputs_grouping": False, "inputs_list": [], "states_list": [],
               "outputs_list": [], "input_values": {}, "state_values": {},
               "triggered_inputs": [], "ignore_register_page": True}
    # the longest sweep the UI allows: 99 gammas x 500 runs (it runs to its 120 s budget)
    args = [{"id": 1}, graph_to_store(example1()), "thm6", 0.1, 0.9, 99, 500, 0]
    before = _forkserver_children()
    keys = [uuid.uuid4().hex for _ in range(12)]
    answers, lock = {}, threading.Lock()

    def start(key):
        t0 = time.perf_counter()
        pid = mgr.call_job_fn(key, job_fn, args, context)
        with lock:
            answers[key] = (pid, time.perf_counter() - t0)

    threads = [threading.Thread(target=start, args=(k,)) for k in keys]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        spawned = [pid for pid, _ in answers.values() if pid]
        busy = [k for k, (pid, _) in answers.items() if not pid]
        assert len(answers) == 12 and len(spawned) == 2 and len(busy) == 10, answers
        new = _forkserver_children() - before
        assert new <= set(spawned), (new, spawned)     # nothing else was forked
        for k in busy:
            assert answers[k][1] < 5.0                 # answered at once (was 10-20 s)
            stored = mgr.get_result(k, 0)
            assert stored["state"] == "failed" and "already running 2 sweeps" in stored["error"]
        # a slot frees when its job is killed (Cancel), and the next Start gets it
        mgr.terminate_job(spawned[0])
        key = uuid.uuid4().hex
        pid = mgr.call_job_fn(key, job_fn, args, context)
        assert pid and psutil.pid_exists(pid)
        spawned.append(pid)
    finally:
        extra = [locals().get("pid")] if locals().get("pid") else []
        for pid in [p for p, _ in answers.values() if p] + extra:
            try:
                psutil.Process(pid).kill()
            except psutil.NoSuchProcess:
                pass


def test_sweep_with_infinite_steps_answers_a_message_and_the_job_never_crashes(dash_app, call):
    """sweep-steps=Infinity crashed the job, and its poll answered 500."""
    from app import ids
    from app.callbacks import sweep
    from app.compute import sweep as sweep_job

    store = graph_to_store(example1())
    # the message names the field and its range (app/limits/field_ranges.py)
    with pytest.raises(Exception, match=r"steps: must be a whole number from 1 to 99, got inf"):
        sweep_job.new_job(store, "thm6", 0.3, 0.9, float("inf"), 2, 0)
    pending, msg, *_ = call("sweep-pending.data", "sweep-start.n_clicks", 1, store, "thm6", 0.3,
                            0.9, float("inf"), 2, 0)
    assert "sweep-steps: value must be a finite number" in msg.children   # app/limits/validation.py
    key = [k for k in dash_app.callback_map if k.startswith(f"{ids.SWEEP_RESULT}.data")][0]
    job = dash_app.callback_map[key]["callback"].__wrapped__
    from dash.exceptions import PreventUpdate

    try:
        out = job(lambda *a: None, {"id": 1}, store, "thm6", 0.3, 0.9, float("inf"), 2, 0)
    except PreventUpdate:
        out = None
    assert out is None or not isinstance(out, dict) or out.get("state") != "running"
