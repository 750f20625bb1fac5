"""Figure builders in consensus.drawing.figures: pure functions with the expected traces."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
import pytest

from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate
from consensus.drawing import figures as F
from consensus.drawing import compare_figures, sweep_figures
from consensus.analysis.bounds import lyapunov_rate


@pytest.fixture(scope="module")
def res1():
    return simulate(example1(), "thm5", EXAMPLE1_X0, gamma=0.9)


@pytest.fixture(scope="module")
def res2():
    return simulate(example2(), "thm7", EXAMPLE2_X0, gamma=0.9)


def test_trajectories_go_through_event_states_without_resampling(res1):
    fig = F.trajectories_figure(res1)
    assert isinstance(fig, go.Figure)
    lines = [t for t in fig.data if t.name and t.name.startswith("agent")]
    assert len(lines) == 4
    for j, tr in enumerate(lines):
        np.testing.assert_array_equal(np.asarray(tr.x), res1.times)
        np.testing.assert_array_equal(np.asarray(tr.y), res1.states[:, j])
    rug = [t for t in fig.data if t.name and t.name.startswith("events")]
    assert len(rug) == 1 and len(rug[0].x) == len(res1.event_times)
    assert "agent" in lines[0].hovertemplate and "t =" in lines[0].hovertemplate


def test_lyapunov_has_bound_and_one_curve_per_scc(res1, res2):
    rate = lyapunov_rate(res1.rule, res1.graph.diagnostics)
    fig = F.lyapunov_figure(res1, rate)
    names = [t.name for t in fig.data]
    assert names[0] == "V(t)" and any(n.startswith("<i>V</i>(0) e") for n in names)
    assert fig.layout.yaxis.type == "log"
    fig2 = F.lyapunov_figure(res2, lyapunov_rate(res2.rule, res2.graph.diagnostics))
    sccs = [t for t in fig2.data if t.name.startswith("V<sub>")]
    assert len(sccs) == 2 and "root" in sccs[1].name


def test_intervals_with_tau0_line_and_histogram(res1):
    tau0 = res1.graph.diagnostics.tau0(0.9)
    fig = F.intervals_figure(res1, tau0)
    kinds = [type(t).__name__ for t in fig.data]
    assert kinds == ["Scatter", "Bar"]
    assert len(fig.data[0].y) == len(res1.event_times) - 1
    # the bars count every interval, once
    assert sum(fig.data[1].x) == len(res1.event_times) - 1
    assert any(abs(s.y0 - tau0) < 1e-12 for s in fig.layout.shapes)
    assert min(fig.data[0].y) >= tau0   # Theorem 2: no Zeno, intervals >= tau0


def test_continuous_has_no_intervals():
    res = simulate(example1(), "continuous", EXAMPLE1_X0)
    fig = F.intervals_figure(res)
    assert len(fig.data) == 0 and fig.layout.annotations
    assert F.statistics_table(res).set_index("quantity").loc["instants (t = 0 included)", "value"] == "/"


def test_statistics_table(res1):
    df = F.statistics_table(res1).set_index("quantity")["value"]
    assert df["consensus value ν"] == "1.6304"
    assert int(df["instants (t = 0 included)"]) == res1.metrics.n_events


def test_compare_figure_and_table():
    runs = [simulate(example1(), r, EXAMPLE1_X0, gamma=0.9) for r in ("thm5", "thm6", "continuous")]
    grid = compare_figures.compare_figure(runs, mode="grid")
    assert len(grid.layout.annotations) >= 3          # one subplot title per rule
    over = compare_figures.compare_figure(runs, mode="overlay")
    assert {t.legendgroup for t in over.data} == {"thm5", "thm6", "continuous"}
    table = compare_figures.compare_table(runs)
    assert list(table["rule"]) == ["thm5", "thm6", "continuous"]
    assert table.iloc[2]["events"] == "/"


def test_sweep_figure_panels():
    df = pd.DataFrame({"gamma": [0.1, 0.5, 0.9], "tau0": [0.004, 0.009, 0.011],
                       "min_interval": [0.01, 0.02, 0.03], "n_events": [100, 50, 40], "T1": [2, 2, 2]})
    fig = sweep_figures.sweep_figure(df)
    names = [t.name for t in fig.data]
    assert names == ["events", "min interval", "<i>τ</i><sub>0</sub> (Thm 2)", "T1"]


def test_builders_do_not_import_dash():
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(F))
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.startswith("dash") for m in mods)


def test_equal_intervals_get_a_visible_bar_and_headroom():
    # Theorem 9 samples periodically: every interval is T0, to round-off. The issue saw the
    # line on the top border of the axes and an empty histogram.
    res = simulate(example1(), "thm9", EXAMPLE1_X0, gamma=0.9)
    gaps = np.diff(res.event_times)
    assert np.ptp(gaps) <= 1e-9 * gaps.max()
    fig = F.intervals_figure(res)
    bar = fig.data[1]
    assert list(bar.x) == [len(gaps)] and bar.width[0] > 0
    assert bar.y[0] - bar.width[0] / 2 < gaps[0] < bar.y[0] + bar.width[0] / 2
    lo, hi = fig.layout.yaxis.range
    assert lo == 0 and hi >= 1.1 * gaps.max()


@pytest.mark.parametrize("xs, ys, want", [
    # a decay from the top left to the bottom right: the top right is empty
    (np.linspace(0, 1, 200), 1 - np.linspace(0, 1, 200), ("right", "top")),
    # a rise: the top left is empty
    (np.linspace(0, 1, 200), np.linspace(0, 1, 200), ("left", "top")),
    # a curve along the top edge: a bottom corner
    (np.linspace(0, 1, 200), 1 - 0.01 * np.linspace(0, 1, 200) ** 2, ("left", "bottom")),
])
def test_emptiest_corner_avoids_the_data(xs, ys, want):
    fig = go.Figure(go.Scatter(x=xs, y=ys, name="curve"))
    fig.add_trace(go.Scatter(x=[0.5, 0.5], y=[0, 1], mode="markers", name="ends",
                             marker=dict(opacity=0)))
    pos = F.emptiest_corner(fig)
    assert (pos["xanchor"], pos["yanchor"]) == want


@pytest.mark.parametrize("graph, x0, rule, share", [
    (example1(), EXAMPLE1_X0, "thm5", 0.0),    # one V and its bound: a corner is free
    (example2(), EXAMPLE2_X0, "thm7", 0.10),   # three entries on small axes: little is covered
])
def test_lyapunov_legend_box_covers_little_of_the_curves(graph, x0, rule, share):
    if True:
        res = simulate(graph, rule, x0, gamma=0.9)
        fig = F.lyapunov_figure(res, lyapunov_rate(res.rule, res.graph.diagnostics))
        leg = fig.layout.legend
        # the chosen corner's estimated box, in axes fractions, against every plotted point
        t0, t1 = fig.layout.xaxis.range
        ally = np.log10(np.concatenate([np.asarray(t.y, float) for t in fig.data]))
        lo, hi = ally.min(), ally.max()
        names = [F.plain_html(t.name) for t in fig.data]
        w = (40 + 7.5 * max(map(len, names))) / 230
        h = (8 + 20 * len(names)) / 230
        covered = total = 0
        for tr in fig.data:
            u = (np.asarray(tr.x, float) - t0) / (t1 - t0)
            v = (np.log10(np.asarray(tr.y, float)) - lo) / (hi - lo)
            inx = u >= 1 - w if leg.xanchor == "right" else u <= w
            iny = v >= 1 - h if leg.yanchor == "top" else v <= h
            covered += int(np.count_nonzero(inx & iny))
            total += len(u)
        assert covered <= share * total, (graph.name, covered, total)


def test_a_sweep_whose_runs_never_reach_tol_says_so_in_its_T1_panel():
    """On a 40-agent ring at t_end 50 no run reaches tol: the T1 panel was blank without a
    word (docs/GALLERY.md); a sweep with T1 values has no such note."""
    import numpy as np
    import pandas as pd

    from consensus.drawing.sweep_figures import sweep_figure

    base = dict(gamma=[0.1, 0.5, 0.9], n_events=[4000.0, 1800.0, 1300.0],
                min_interval=[0.01, 0.02, 0.03])
    never = sweep_figure(pd.DataFrame({**base, "T1": [np.nan] * 3}))
    notes = [a for a in never.layout.annotations if a.name == "no-T1"]
    assert len(notes) == 1 and "no run reached tol" in notes[0].text
    assert notes[0].xref == "x3 domain"
    reached = sweep_figure(pd.DataFrame({**base, "T1": [2.6, np.nan, 2.4]}))
    assert not [a for a in reached.layout.annotations if a.name == "no-T1"]
