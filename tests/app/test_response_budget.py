"""Issue 12, "a response budget": every Simulate output bounded in bytes, curves decimated
by time bucket with their extremes, the first events marked, a band per SCC that holds
every agent's curve, and a chooser instead of a 40-entry legend."""

from __future__ import annotations

import numpy as np
import pytest

from app.limits import response_budget as budget
from app.compute.agent_view import (ALL_AGENTS_UP_TO, MAX_PICKED, band_traces, lower_envelope,
                            picked_columns, upper_envelope)
from app.limits.response_budget import OUTPUT_BYTES, cap_figure, decimate_indices, json_bytes
from app.compute.simulation import bounded, playback_payload, run_simulation, simulate_view, simulation_outputs
from consensus import example1, random_x0
from consensus.network import presets


def _x0(n, seed=0):
    return [round(float(v), 4) for v in random_x0(n, seed)]


@pytest.fixture(scope="module")
def long_ring():
    """The issue's case: directed ring, n = 40, t_end = 1e9 (20,000 events, 33 MB before)."""
    return run_simulation(presets.directed_ring(40), "thm5", 0.9, "auto", _x0(40), 1e9, 1e-4)


# ------------------------------------------------------------------ decimation
def test_decimation_is_exact_when_the_vertices_fit():
    x = np.linspace(0, 1, 500)
    assert (decimate_indices(x, np.sin(x), 500) == np.arange(500)).all()


@pytest.mark.parametrize("seed", range(4))
def test_decimation_keeps_each_time_buckets_extremes(seed):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.exponential(size=20_000) ** 3)        # very uneven event spacing
    y = np.cumsum(rng.normal(size=x.size))
    budget_ = 1_000
    idx = decimate_indices(x, y, budget_)
    assert len(idx) <= budget_ and idx[0] == 0 and idx[-1] == x.size - 1
    assert (np.diff(idx) > 0).all()                         # exact vertices, in order
    # independent oracle: per time bucket, the drawn min and max are the true ones
    buckets = budget_ // 4
    pos = np.minimum(((x - x[0]) / (x[-1] - x[0]) * buckets).astype(int), buckets - 1)
    kept = np.zeros(x.size, dtype=bool)
    kept[idx] = True
    for b in np.unique(pos):
        inb = pos == b
        assert y[inb & kept].max() == y[inb].max() and y[inb & kept].min() == y[inb].min()


# ------------------------------------------------------------------ exact band
def _exact_min(t, Y, s):
    """min over the piecewise linear columns at times ``s`` (np.interp per column)."""
    return np.min([np.interp(s, t, Y[:, j]) for j in range(Y.shape[1])], axis=0)


@pytest.mark.parametrize("seed", range(8))
def test_lower_envelope_is_the_exact_minimum(seed):
    rng = np.random.default_rng(seed)
    n, m = 60, 1 + seed * 3 if seed < 6 else 40
    t = np.cumsum(rng.uniform(0.1, 1.0, n))
    Y = rng.normal(size=(n, m))
    if seed == 7:     # agents near agreement: many lines may be lowest in an interval
        Y = Y * np.geomspace(1.0, 1e-6, n)[:, None] + 0.3
    tt, lo = lower_envelope(t, Y)
    s = np.sort(np.concatenate([rng.uniform(t[0], t[-1], 4000), tt]))
    assert np.allclose(np.interp(s, tt, lo), _exact_min(t, Y, s), atol=1e-9)
    th, hi = upper_envelope(t, Y)
    assert np.allclose(np.interp(s, th, hi), -_exact_min(t, -Y, s), atol=1e-9)
    if m > 1:   # the chord through the event values alone lies below the true minimum
        chord = np.interp(s, t, Y.min(axis=1))
        assert (_exact_min(t, Y, s) - chord).max() > 1e-3


def test_band_spans_the_agents_extremes_within_its_point_budget(long_ring):
    res = long_ring
    band = band_traces(res)[0]
    assert band.fill == "toself"
    x, y = np.asarray(band.x), np.asarray(band.y)
    assert y.min() == pytest.approx(res.states.min()) and y.max() == pytest.approx(res.states.max())
    assert len(x) <= 2 * 2_000 + 8


# ------------------------------------------------------------------ outputs, byte caps
@pytest.mark.parametrize("case", ["ring40-1e9", "ring200-thm9", "ring200-picked", "example1",
                                  "ring60-continuous"])
def test_every_simulate_output_is_within_its_byte_cap(case):
    if case == "ring40-1e9":
        args = (presets.directed_ring(40), "thm5", 0.9, "auto", _x0(40), 1e9, 1e-4)
        agents = None
    elif case.startswith("ring200"):
        args = (presets.directed_ring(200), "thm9", 0.9, "auto", _x0(200), 1e12, 1e-300)
        agents = [str(i) for i in range(1, 11)] if case.endswith("picked") else None
    elif case == "example1":
        args = (example1(), "thm5", 0.9, "auto", [3.147, 4.058, -3.73, 4.134], 20, 1e-4)
        agents = None
    else:
        args = (presets.directed_ring(60), "continuous", 0.9, "auto", _x0(60), 1e3, 1e-300)
        agents = None
    out = simulate_view(*args, agents=agents)
    for key, cap in OUTPUT_BYTES.items():
        size = json_bytes(out[key])
        assert size <= cap, (key, size, cap)
        if key != "stats":           # never an "over the cap" placeholder in these cases
            assert "beyond this output's cap" not in str(out[key])


@pytest.mark.parametrize("seed", range(3))
def test_cap_figure_keeps_a_byte_cap_the_points_alone_pass(seed):
    """Points sent as lists of 17-digit decimals (as the figures send event times, about 37
    bytes a point): 12,000 of them fit the point budget and pass 300 kB; with the cap, the
    figure is thinned below it, keeps the curve's first and last vertex and its extremes,
    and says so."""
    import plotly.graph_objects as go

    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.exponential(size=12_000)) * np.pi
    y = rng.normal(size=x.size) * np.e
    fig = go.Figure(go.Scatter(x=x.tolist(), y=y.tolist(), mode="lines"))
    assert json_bytes(cap_figure(fig)) > 300_000                 # within the points budget
    capped = cap_figure(fig, max_bytes=300_000)
    assert json_bytes(capped) <= 300_000
    xs, ys = np.asarray(capped.data[0].x), np.asarray(capped.data[0].y)
    assert xs[0] == x[0] and xs[-1] == x[-1] and ys.max() == y.max() and ys.min() == y.min()
    assert np.isin(xs, x).all()                                  # exact vertices only
    assert "min/max-decimated" in capped.layout.annotations[-1].text
    assert len(fig.data[0].x) == x.size                           # the input is left as it was


def test_json_bound_is_an_upper_bound_of_what_is_sent():
    """cap_figure skips measuring a figure whose bound is within its cap (measuring cost
    0.5-1.1 ms a figure of Example 1, a quarter of its Simulate outputs' time): the bound
    must never be below the bytes Dash sends, for every panel of a centralised and a
    per-agent run, thinned or not, and for strings JSON escapes."""
    from app.compute.distributed import distributed_outputs
    from app.limits.response_budget import json_bound
    from consensus import example2, make_rule, simulate, simulate_distributed

    runs = [simulation_outputs(simulate(example1(), make_rule("thm5", gamma=0.9),
                                        [3.147, 4.058, -3.73, 4.134], t_end=20, tol=1e-4)),
            simulation_outputs(simulate(presets.directed_ring(200), make_rule("thm9", gamma=0.9),
                                        _x0(200), t_end=1e12, tol=1e-300, max_events=3_000)),
            distributed_outputs(simulate_distributed(example2(), "seyboth", _x0(7), t_end=20))]
    figs = [out[k] for out in runs for k in ("traj", "lyap", "int")]
    for fig in figs:
        assert json_bytes(fig) <= json_bound(fig) <= 30 * json_bytes(fig) + 65_536
    odd = {"text": ['quote " back \\ tab \t', "é ü \u2028", "\x00\x1f"], "n": [None, True, 1e-308]}
    assert json_bytes(odd) <= json_bound(odd)


@pytest.mark.parametrize("events", [13_500, 14_000, 15_000, 16_000, 16_400])
def test_a_run_stopped_early_is_drawn_within_its_byte_cap(events):
    """A run the wall-time budget stops at 13,500-16,400 instants (as on CI's busy machine)
    sits just under the point budget, so nothing was decimated, and its V(t) and
    interval figures were 410-465 kB against a cap of 400 kB: they were replaced by "not
    drawn". The byte cap now thins them further; the record is cut here, independently
    of the machine's speed, at the counts that were over."""
    from consensus import make_rule, simulate

    res = simulate(presets.directed_ring(200), make_rule("thm9", gamma=0.9), _x0(200),
                   t_end=1e12, tol=1e-300, max_events=events)
    assert len(res.event_times) == events
    out = bounded(simulation_outputs(res))
    for key in ("traj", "lyap", "int"):
        assert json_bytes(out[key]) <= OUTPUT_BYTES[key]
        assert "beyond this output's cap" not in str(out[key]), key
        assert out[key]["data"], key                       # drawn, not a placeholder
    notes = " ".join(a.get("text", "") for a in out["int"]["layout"].get("annotations", []))
    assert "statistics and CSV are exact" in notes          # it says it was thinned


def test_long_ring_says_how_it_was_thinned(long_ring):
    out = simulation_outputs(long_ring)
    n = len(long_ring.event_times)
    assert n > 2 * budget.MARKER_POINTS          # 20,000, or fewer on a busy machine (3 s)
    traj = " ".join(a.text or "" for a in out["traj"].layout.annotations)
    assert f"{n:,} events: first {budget.MARKER_POINTS:,} marked" in traj
    rug = next(t for t in out["traj"].data if t.mode == "markers")          # the events rug
    assert list(rug.x) == list(long_ring.event_times[:budget.MARKER_POINTS])   # the first, exact
    lyap = " ".join(a.text or "" for a in out["lyap"].layout.annotations)
    # V(t) is drawn at every event and 600 grid points (fewer events on a busy machine)
    assert ("min/max-decimated" in lyap) == (len(long_ring.times) + 600 > budget.FIGURE_POINTS)
    hist = next(t for t in out["int"].data if t.type == "bar")
    assert int(np.sum(hist.x)) == n - 1                      # every interval counted


def test_legend_is_short_for_many_agents(long_ring):
    fig = simulation_outputs(long_ring)["traj"]
    legend = [t.name for t in fig.data if t.showlegend is not False]
    assert len(legend) <= 4, legend                          # was 40 agents + the rug
    assert not any(str(n).startswith("agent ") for n in legend)
    picked = simulation_outputs(long_ring, agents=["3", "17"])["traj"]
    names = [t.name for t in picked.data]
    assert "agent 3" in names and "agent 17" in names and "agent 4" not in names


def test_picked_columns():
    res = run_simulation(example1(), "thm5", 0.9, "auto", [1, 2, 3, 4], 20, 1e-4)
    assert picked_columns(res, None) == [0, 1, 2, 3]        # up to ten agents: all
    assert picked_columns(res, ["3", "nope", "3"]) == [2]
    ring = run_simulation(presets.directed_ring(30), "thm6", 0.9, "auto", _x0(30), 5, 1e-4)
    assert 30 > ALL_AGENTS_UP_TO and picked_columns(ring, []) == []
    assert len(picked_columns(ring, [str(i) for i in range(1, 31)])) == MAX_PICKED


def test_an_output_beyond_its_cap_is_replaced_not_sent(monkeypatch):
    res = run_simulation(example1(), "thm5", 0.9, "auto", [1, 2, 3, 4], 20, 1e-4)
    out = {**simulation_outputs(res), "playback": playback_payload(res)}
    monkeypatch.setattr("app.compute.simulation.OUTPUT_BYTES", {"traj": 100, "stats": 10, "playback": 10})
    capped = bounded(out)
    assert "beyond this output's cap" in str(capped["traj"]["layout"]["annotations"][0]["text"])
    assert "beyond this output's cap" in capped["stats"][0]["value"]
    assert capped["playback"] is None and capped["lyap"] == out["lyap"].to_plotly_json()


def test_cap_figure_small_figures_untouched():
    res = run_simulation(example1(), "thm5", 0.9, "auto", [1, 2, 3, 4], 20, 1e-4)
    out = simulation_outputs(res)
    for key in ("traj", "lyap", "int"):
        assert not any((a.name or "") == "thinned" for a in out[key].layout.annotations), key
    traj = out["traj"]
    agent1 = next(t for t in traj.data if t.name == "agent 1")
    assert list(agent1.x) == list(res.times)                 # every exact vertex
    fig = cap_figure(traj)
    assert len(fig.data) == len(traj.data)


#: RELIABILITY.md's bound on one Compare answer's figure (JSON, before compression).
COMPARE_FIGURE_BYTES = 1.5 * 2**20


@pytest.mark.slow
def test_the_compare_figure_stays_within_its_documented_size_with_twenty_panels():
    """Issue 18: all 20 rules on a 200-agent graph answered 4.0 MB (RELIABILITY.md: ≤ 1.5 MB).
    The grid has up to 20 × 24 agents × 2 curves, and the per-curve floor of a Simulate
    plot (TRACE_POINTS = 800 each) outweighed the figure's budget; Compare now has a
    budget of its own (COMPARE_POINTS) with a floor that fits twenty panels."""
    from app.callbacks.compare import compare_view
    from app.limits.response_budget import COMPARE_POINTS, COMPARE_TRACE_POINTS
    from consensus import simulate
    from consensus.drawing import compare_figures

    g = presets.directed_ring(200)
    res = simulate(g, "thm6", _x0(200), gamma=0.9, t_end=400, tol=1e-4)
    assert len(res.times) > 10 * COMPARE_TRACE_POINTS      # curves that must be thinned
    fig = cap_figure(compare_figures.compare_figure([res] * 20, mode="grid", max_agents=budget.COMPARE_AGENTS),
                     COMPARE_POINTS, floor=COMPARE_TRACE_POINTS)
    assert json_bytes(fig) <= COMPARE_FIGURE_BYTES, json_bytes(fig)
    lines = [t for t in fig.data if t.mode == "lines" and t.x is not None]
    assert len(lines) >= 20 * budget.COMPARE_AGENTS
    assert sum(len(t.x) for t in lines) <= max(COMPARE_POINTS, COMPARE_TRACE_POINTS * len(lines))
    # every thinned curve keeps its first and last exact vertex (decimation keeps the ends)
    t0, t1 = res.times[0], res.times[-1]
    assert all(t.x[0] == t0 and t.x[-1] == t1 for t in lines if len(t.x) < len(res.times))
    # the request's own path: the same budget, as the callback applies it
    fig2, _, _ = compare_view(presets.directed_ring(200), ["thm9", "thm6", "thm5"], 0.9, _x0(200), 20, 1e-4,
                              "grid")
    assert json_bytes(fig2) <= COMPARE_FIGURE_BYTES
