"""A small γ sweep is answered in its Start request; any other goes to the background job
(issue 17: "the fixed cost of starting a sweep below 0.3 s").

* the answer at once has the job's rows and ``gamma_sweep``'s, bit for bit, and comes
  with the plot, the table and the message in that one answer (no hand-off);
* a large sweep, or one the engine's budget cut, or one arriving while the web process's
  inline slot is taken, is handed to the background job, which stays cancellable;
* the answer at once keeps its budget: the engine's wall-clock limit is
  :data:`~app.compute.sweep.INLINE_SECONDS`, and a batch it cut is dropped, not shown.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from dash import no_update

from app import ids
from app.callbacks import sweep as sweep_cb
from app.compute import sweep as sweep_job
from app.compute.simulation import MAX_EVENTS
from app.jobs.inline import inline_slot
from app.state import graph_to_store
from consensus import example1, example2
from consensus.analysis.experiments import gamma_sweep
from consensus.network import presets

from callback_harness import dash_app  # noqa: F401 -- fixture

_COLS = ["gamma", "min_interval", "n_events", "T1"]


@pytest.fixture(autouse=True, scope="module")
def warm_engine():
    """The compiled event loop loaded, as in every web worker (app/preload.py loads it in
    gunicorn's master): a cold first batch spends seconds compiling, beyond any budget."""
    from consensus.centralised import compiled

    compiled.warm()


def _started(dash_app):
    (key,) = [k for k in dash_app.callback_map if k.startswith(f"..{ids.SWEEP_PENDING}.data")]
    return dash_app.callback_map[key]["callback"].__wrapped__


def _background(dash_app):
    (key,) = [k for k in dash_app.callback_map if k.startswith(f"{ids.SWEEP_RESULT}.data")]
    return key, dash_app.callback_map[key]


@pytest.mark.parametrize("graph, rule", [(example1, "thm5"), (example2, "thm8"),
                                         (example1, "thm9")])
def test_a_small_sweep_is_answered_at_once_with_the_jobs_rows(dash_app, graph, rule, monkeypatch):
    """9 γ × 50 runs: one answer with the view; its rows are the background job's (the
    same pairs in chunks) and gamma_sweep's, bit for bit. (The engine's budget is lifted
    here, so that a loaded machine does not hand the sweep to the job: the budget has its
    own tests below.)"""
    monkeypatch.setattr(sweep_job, "INLINE_SECONDS", 60.0)
    monkeypatch.setattr(sweep_job, "INLINE_PROBE_SECONDS", 10.0)
    store = graph_to_store(graph())
    started = _started(dash_app)
    started(1, store, rule, 0.1, 0.9, 9, 50, 7)          # warm (the engine, the figure)
    pending, msg, handoff, fig, table, value, top, label, shown = started(
        2, store, rule, 0.1, 0.9, 9, 50, 7)
    assert pending is no_update and handoff is no_update   # no job, no placeholder
    assert shown["state"] == "done" and shown["id"] == 2 and "done" in msg.children
    assert (value, top, label) == ("450", "450", "9 / 9 γ") and len(table) == 9
    assert len(fig.data) >= 3

    job = sweep_job.run_job(sweep_job.new_job(store, rule, 0.1, 0.9, 9, 50, 7, 2), chunk=0.0)
    got, bg = sweep_cb.job_frame(shown), sweep_cb.job_frame(job)
    np.testing.assert_array_equal(got[_COLS].to_numpy(float), bg[_COLS].to_numpy(float))
    np.testing.assert_array_equal(got["tau0"].to_numpy(float), bg["tau0"].to_numpy(float))
    assert shown["stopped"] == job["stopped"]
    ref = gamma_sweep(graph(), rule, shown["gammas"], runs=50, seed=7, max_events=MAX_EVENTS)
    np.testing.assert_array_equal(got[_COLS].to_numpy(float), ref[_COLS].to_numpy(float))
    # what the browser is shown is what draw shows for the job's own result
    draw = [v["callback"].__wrapped__ for k, v in dash_app.callback_map.items()
            if v["inputs"][0]["id"] == ids.SWEEP_PENDING][0]
    drawn = draw(None, None, sweep_job.published(job), 2)
    assert drawn[1] == table and drawn[2:5] == (value, top, label)
    assert drawn[5].children == msg.children


def test_a_large_sweep_goes_to_the_background_job_and_stays_cancellable(dash_app, monkeypatch):
    """30 γ × 500 runs: no batch in the request (not even the probe), a placeholder and a
    hand-off; the background callback takes the hand-off, with Cancel and progress."""
    calls = []
    monkeypatch.setattr(sweep_job, "sweep_pairs", lambda *a, **k: calls.append(a) or [])
    store = graph_to_store(example1())
    pending, msg, handoff, *view = _started(dash_app)(3, store, "thm5", 0.1, 0.9, 30, 500, 0)
    assert calls == [] and handoff == {"id": 3} and msg is no_update
    assert pending["state"] == "running" and pending["rows"] == [] and pending["id"] == 3
    assert all(v is no_update for v in view)              # draw shows the placeholder
    key, bg = _background(dash_app)
    assert bg["inputs"] == [{"id": ids.SWEEP_HANDOFF, "property": "data"}]
    assert bg["background"]["cancel"] == [{"id": ids.SWEEP_CANCEL, "property": "n_clicks"}]
    assert [str(o) for o in bg["background"]["progress"]] == [f"{ids.SWEEP_LIVE}.data"]


def test_the_background_job_runs_a_handed_off_sweep(dash_app, tmp_path, monkeypatch):
    """The job the hand-off starts is the sweep Start checked, under its click's id."""
    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    _, bg = _background(dash_app)
    seen = []
    store = graph_to_store(example1())
    out = bg["callback"].__wrapped__(seen.append, {"id": 4}, store, "thm6", 0.3, 0.9, 3, 2, 0)
    assert out["state"] == "done" and out["id"] == 4 and len(out["rows"]) == 3 and seen
    assert sweep_job.published(sweep_job.run_inline(
        sweep_job.new_job(store, "thm6", 0.3, 0.9, 3, 2, 0, 4)))["rows"] == out["rows"]
    # a field that changed between Start and the hand-off: a failed sweep, drawn with its
    # message (never a placeholder left "running")
    failed = bg["callback"].__wrapped__(seen.append, {"id": 5}, store, "thm6", 0.3, 0.9, 3, 2, -1)
    draw = [v["callback"].__wrapped__ for k, v in dash_app.callback_map.items()
            if v["inputs"][0]["id"] == ids.SWEEP_PENDING][0]
    *_, label, msg, shown = draw(None, None, failed, 5)
    assert shown["state"] == "failed" and "seed: must be" in msg.children and "failed" in label


def test_what_does_not_fit_is_not_tried(monkeypatch):
    """Sweeps estimated too large by the probe run (a ring of 10: 546 events a run) or by
    their size alone, and per-agent sweeps, are the job's."""
    monkeypatch.setattr(sweep_job, "INLINE_PROBE_SECONDS", 10.0)     # not the clock's
    small = sweep_job.new_job(graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 50, 0)
    assert sweep_job.inline_fits(small)
    ring = sweep_job.new_job(graph_to_store(presets.directed_ring(10)), "thm5", 0.1, 0.9, 9, 50, 0)
    assert 9 * 50 * 10 <= sweep_job.INLINE_PAIR_AGENTS and not sweep_job.inline_fits(ring)
    big = sweep_job.new_job(graph_to_store(example1()), "thm5", 0.1, 0.9, 99, 500, 0)
    assert not sweep_job.inline_fits(big)
    alpha = sweep_job.new_job(graph_to_store(example2()), "seyboth", 0.5, 3.0, 3, 2, 0,
                              parameter="alpha")
    assert not sweep_job.inline_fits(alpha)


def test_the_answer_at_once_keeps_its_budget(monkeypatch):
    """The engine gets INLINE_SECONDS as the batch's wall-clock limit; a batch it cut is
    dropped (None: the job's), in about that time, never shown with partial runs."""
    store = graph_to_store(presets.directed_ring(10))
    job = sweep_job.new_job(store, "thm5", 0.1, 0.9, 9, 50, 0)
    t0 = time.perf_counter()
    full = sweep_job.run_inline(job, seconds=None)       # no budget: the whole batch
    whole = time.perf_counter() - t0
    assert full is not None and full["state"] == "done"
    t0 = time.perf_counter()
    assert sweep_job.run_inline(job, seconds=whole / 20) is None
    assert time.perf_counter() - t0 < whole / 2
    budgets = []
    real = sweep_job.sweep_pairs

    def spy(*args, **kwargs):
        budgets.append(kwargs["max_wall_time"])
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_job, "sweep_pairs", spy)
    small = sweep_job.new_job(graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 50, 0)
    assert sweep_job.run_inline(small) is not None
    assert budgets == [sweep_job.INLINE_SECONDS] and 0 < sweep_job.INLINE_SECONDS <= 0.3


def test_a_sweep_the_budget_cut_goes_to_the_job(dash_app, monkeypatch):
    """Start on a small sweep whose batch the engine stopped: the placeholder and the
    hand-off, no partial rows."""
    monkeypatch.setattr(sweep_job, "INLINE_SECONDS", 1e-6)
    pending, msg, handoff, *view = _started(dash_app)(5, graph_to_store(example1()), "thm5",
                                                      0.1, 0.9, 9, 50, 0)
    assert handoff == {"id": 5} and pending["rows"] == [] and all(v is no_update for v in view)


def test_one_sweep_at_once_per_web_process(dash_app, monkeypatch):
    """While a request of this process holds the inline slot, a Start is handed to the job."""
    monkeypatch.setattr(sweep_job, "INLINE_SECONDS", 60.0)
    with dash_app.server.app_context():
        with inline_slot() as first:
            with inline_slot() as second:
                assert first and not second
                pending, msg, handoff, *view = _started(dash_app)(
                    6, graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 50, 0)
                assert handoff == {"id": 6} and all(v is no_update for v in view)
        with inline_slot() as again:
            assert again                                  # released


def _patched(figure: dict, patch) -> dict:
    """``figure`` (plotly JSON) with a Patch's operations applied, as Dash's renderer does
    (only the Assign operations figure_update sends)."""
    import copy

    out = copy.deepcopy(figure)
    for op in patch.to_plotly_json()["operations"]:
        assert op["operation"] == "Assign", op
        *path, last = op["location"]
        node = out
        for key in path:
            node = node[key]
        node[last] = op["params"]["value"]
    return out


def _plain(fig) -> dict:
    """A figure as plain JSON, the browser's view of it: arrays (plotly's base64 typed
    arrays, ``{"dtype", "bdata"}``, as plotly.js decodes them) as lists of floats, NaN as
    None (both a gap in plotly.js)."""
    import base64
    import json

    import plotly.io as pio

    def plain(v):
        if isinstance(v, dict) and set(v) >= {"dtype", "bdata"}:
            v = np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"]).tolist()
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, list):
            return [plain(x) for x in v]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return None if v != v else float(v)
        return v

    return plain(json.loads(pio.to_json(fig, engine="json")))


@pytest.mark.parametrize("graph, rule, seeds", [
    (example1, "thm5", (1, 2)),          # τ0 drawn, the paper's Table 1 beside it
    (example1, "thm9", (1, 2)),          # no τ0 (not an error-norm rule), Table 4
    (example2, "thm8", (3, 4)),
    (lambda: presets.directed_ring(4), "thm5", (5, 6)),     # no paper markers
])
def test_the_plot_patch_gives_the_whole_figure(graph, rule, seeds):
    """Patched onto the plot on screen, the update is the new sweep's whole figure: the
    same traces, values, legend, layout and title."""
    store = graph_to_store(graph())
    a, b = (sweep_job.published(sweep_job.run_inline(
        sweep_job.new_job(store, rule, 0.2, 0.8, 4, 6 + k, s, k), seconds=None))
        for k, s in enumerate(seeds))
    patch = sweep_cb.figure_update(b, a)
    assert type(patch).__name__ == "Patch"
    shown = _plain(sweep_cb.figure_update(a))
    assert _patched(shown, patch) == _plain(sweep_cb.job_figure(b, sweep_job.sweep_title(b)))
    # only the values change hands: no layout but the title, no paper markers
    places = {tuple(op["location"]) for op in patch.to_plotly_json()["operations"]}
    values = [i for i, t in enumerate(shown["data"]) if t.get("legendgroup") != "paper"]
    assert places == {("layout", "title", "text")} | {("data", i, xy) for i in values
                                                      for xy in ("x", "y")}


def test_the_whole_figure_where_a_patch_would_not_do():
    """A plot with other traces (no rows yet, another rule, a per-agent sweep, a forged
    store) gets the whole figure."""
    store = graph_to_store(example1())
    done = sweep_job.published(sweep_job.run_inline(
        sweep_job.new_job(store, "thm5", 0.2, 0.8, 3, 4, 0), seconds=None))
    placeholder = sweep_job.published(sweep_job.new_job(store, "thm5", 0.2, 0.8, 3, 4, 0))
    other = sweep_job.published(sweep_job.run_inline(
        sweep_job.new_job(store, "thm9", 0.2, 0.8, 3, 4, 0), seconds=None))
    alpha = sweep_job.published(sweep_job.run_job(sweep_job.new_job(
        graph_to_store(example2()), "seyboth", 0.5, 3.0, 2, 2, 0, parameter="alpha"), chunk=0.0))
    for before in (None, placeholder, other, alpha, {**done, "rows": [{"gamma": "x"}]}, [1]):
        assert type(sweep_cb.figure_update(done, before)).__name__ == "Figure", before
    assert type(sweep_cb.figure_update(placeholder, done)).__name__ == "Figure"
    assert type(sweep_cb.figure_update(alpha, alpha)).__name__ == "Figure"
