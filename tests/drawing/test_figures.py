"""Figure builders in consensus.drawing.figures: pure functions with the expected traces."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
import pytest

from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate
from consensus.drawing import figures as F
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
    rug = [t for t in fig.data if t.name == "triggering instants"]
    assert len(rug) == 1 and len(rug[0].x) == len(res1.event_times)
    assert "agent" in lines[0].hovertemplate and "t =" in lines[0].hovertemplate


def test_lyapunov_has_bound_and_one_curve_per_scc(res1, res2):
    rate = lyapunov_rate(res1.rule, res1.graph.diagnostics)
    fig = F.lyapunov_figure(res1, rate)
    names = [t.name for t in fig.data]
    assert names[0] == "V(t)" and any(n.startswith("bound") for n in names)
    assert fig.layout.yaxis.type == "log"
    fig2 = F.lyapunov_figure(res2, lyapunov_rate(res2.rule, res2.graph.diagnostics))
    sccs = [t for t in fig2.data if t.name.startswith("V<sub>")]
    assert len(sccs) == 2 and "root" in sccs[1].name


def test_intervals_with_tau0_line_and_histogram(res1):
    tau0 = res1.graph.diagnostics.tau0(0.9)
    fig = F.intervals_figure(res1, tau0)
    kinds = [type(t).__name__ for t in fig.data]
    assert kinds == ["Scatter", "Histogram"]
    assert len(fig.data[0].y) == len(res1.event_times) - 1
    assert any(abs(s.y0 - tau0) < 1e-12 for s in fig.layout.shapes)
    assert min(fig.data[0].y) >= tau0   # Theorem 2: no Zeno, intervals >= tau0


def test_continuous_has_no_intervals():
    res = simulate(example1(), "continuous", EXAMPLE1_X0)
    fig = F.intervals_figure(res)
    assert len(fig.data) == 0 and fig.layout.annotations
    assert F.statistics_table(res).set_index("quantity").loc["events (t ≤ T1)", "value"] == "/"


def test_statistics_table(res1):
    df = F.statistics_table(res1).set_index("quantity")["value"]
    assert df["consensus value ν"] == "1.6304"
    assert int(df["events (t ≤ T1)"]) == res1.metrics.n_events


def test_compare_figure_and_table():
    runs = [simulate(example1(), r, EXAMPLE1_X0, gamma=0.9) for r in ("thm5", "thm6", "continuous")]
    grid = F.compare_figure(runs, mode="grid")
    assert len(grid.layout.annotations) >= 3          # one subplot title per rule
    over = F.compare_figure(runs, mode="overlay")
    assert {t.legendgroup for t in over.data} == {"thm5", "thm6", "continuous"}
    table = F.compare_table(runs)
    assert list(table["rule"]) == ["thm5", "thm6", "continuous"]
    assert table.iloc[2]["events"] == "/"


def test_sweep_figure_panels():
    df = pd.DataFrame({"gamma": [0.1, 0.5, 0.9], "tau0": [0.004, 0.009, 0.011],
                       "min_interval": [0.01, 0.02, 0.03], "n_events": [100, 50, 40], "T1": [2, 2, 2]})
    fig = F.sweep_figure(df)
    names = [t.name for t in fig.data]
    assert names == ["events", "min interval", "<i>τ</i><sub>0</sub> (Thm 2)", "T1"]


def test_builders_do_not_import_dash():
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(F))
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.startswith("dash") for m in mods)
