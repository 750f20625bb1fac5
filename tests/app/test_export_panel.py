"""Export & share callbacks, called directly: every file format, tables, and scenario round trips."""

from __future__ import annotations

import base64
import io
import os
import re
import struct

import numpy as np
import pandas as pd
import pytest
from dash import no_update

from app import ids
from app.callbacks.export import booktabs, image_options, restore_values, safe_stem
from app.compute.scenarios import scenario_from_query
from app.compute.simulation import make_x0, run_simulation, simulation_outputs
from app.state import graph_from_store, graph_to_store
from consensus import example1, example2
from consensus.drawing import figures as F
from consensus.drawing import compare_figures
from consensus.readwrite.export import find_browser
from consensus.readwrite.scenario import Scenario

from callback_harness import call, dash_app  # noqa: F401 -- fixtures

X0 = [3.147, 4.058, -3.73, 4.134]
RULES5 = ["thm5", "cor3", "thm6", "thm9", "continuous"]

needs_browser = pytest.mark.skipif(find_browser() is None and not os.environ.get("CI"),
                                   reason="static export needs Chromium (fails instead in CI)")


# ---- raw callbacks (helpers kept in the module: one conftest.py only, see test_callbacks.py)


@pytest.fixture(scope="module")
def shown():
    """The Simulate figures as the browser holds them (JSON), for Example 1 / thm5."""
    res = run_simulation(example1(), "thm5", 0.9, "auto", X0, 20, 1e-4)
    out = simulation_outputs(res)
    return {k: out[k].to_plotly_json() for k in ("traj", "lyap", "int")}, res


def _figure(call, shown, kind, fmt, width=500, height=300, scale=2, compare=None, sweep=None,
            sweep_job=None):
    figs, res = shown
    # the browser posts the small tables, not the figures (a plot shows something when its
    # table has rows)
    stats = [{"quantity": "T1"}] if figs else None
    compared = [{"rule": "thm5"}] if compare and compare.get("data") else None
    return call("export-fig-download.data", "export-fig-btn.n_clicks", 1, kind, fmt, width, height,
                scale, "my fig", stats, compared,
                graph_to_store(example1()), X0, 0.9, "auto", RULES5, "grid", 20, 1e-4, "thm5", sweep_job)


def _array(v) -> np.ndarray:
    """A trace array from figure JSON (plotly 6 writes base64 typed arrays)."""
    if isinstance(v, dict):
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"])
    return np.asarray(v, dtype=float)


def _bytes(data) -> bytes:
    return base64.b64decode(data["content"]) if data.get("base64") else data["content"].encode()


# ---------------------------------------------------------------- figures
@needs_browser
def test_png_has_magic_and_the_asked_size(call, shown):
    data, msg = _figure(call, shown, "traj", "png", 500, 300, 2)
    raw = _bytes(data)
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and raw[12:16] == b"IHDR"
    assert struct.unpack(">II", raw[16:24]) == (1000, 600)        # width x height x scale
    assert data["filename"] == "my-fig-traj.png" and "my-fig-traj.png" in msg.children


@needs_browser
def test_svg_parses_as_xml(call, shown):
    from defusedxml import ElementTree

    data, _ = _figure(call, shown, "lyap", "svg", 640, 400)
    root = ElementTree.fromstring(_bytes(data))
    assert root.tag.endswith("svg") and root.get("width") == "640" and root.get("height") == "400"
    assert data["filename"].endswith("-lyap.svg")


@needs_browser
def test_pdf_starts_with_magic_and_has_a_page(call, shown):
    data, _ = _figure(call, shown, "int", "pdf")
    raw = _bytes(data)
    assert raw.startswith(b"%PDF-")
    assert len(re.findall(rb"/Type\s*/Page\b(?!s)", raw)) == 1
    assert raw.rstrip().endswith(b"%%EOF")


def test_html_is_standalone_and_holds_the_data(call, shown):
    figs, _ = shown
    data, _ = _figure(call, shown, "traj", "html")
    html = _bytes(data).decode()
    assert "<html>" in html and "Plotly.newPlot" in html
    assert 'src="http' not in html                            # plotly.js inlined: works offline
    # the data itself: the traces embedded in the page are the plot's, number for number
    import json

    at = html.index("[", html.index("Plotly.newPlot("))
    traces, _ = json.JSONDecoder().raw_decode(html, at)
    assert [t.get("name") for t in traces] == [t.get("name") for t in figs["traj"]["data"]]
    assert np.array_equal(_array(traces[0]["y"]), _array(figs["traj"]["data"][0]["y"]))
    assert np.allclose(_array(traces[0]["y"])[0], X0[0])
    assert data["filename"] == "my-fig-traj.html"


def test_composite_comparison_figure_as_html(call, shown):
    data, msg = _figure(call, shown, "composite", "html")
    html = _bytes(data).decode()
    for theorem in ("Theorem 5", "Corollary 3", "Theorem 6", "Theorem 9"):
        assert theorem in html
    assert data["filename"] == "my-fig-composite.html"


def test_empty_plot_and_bad_size_message_beside_the_control(call, shown):
    data, msg = _figure(call, shown, "compare", "html")
    assert data is no_update and "run the comparison" in msg.children and "msg-error" in msg.className
    data, msg = _figure(call, shown, "traj", "png", width=-3)
    assert data is no_update and msg.children.startswith("width")


def test_no_browser_gives_install_instructions(call, shown, monkeypatch):
    import consensus.readwrite.export

    monkeypatch.setattr(consensus.readwrite.export, "find_browser", lambda: None)
    data, msg = _figure(call, shown, "traj", "pdf")
    assert data is no_update and "apt-get install chromium" in msg.children
    assert "\n" not in msg.children


def test_camera_button_follows_the_settings(call):
    out = call("fig-traj.config", "export-name.value", "svg", 800, 500, 3, "paper fig/2")
    configs, patches = out[:5], out[5:]
    opts = configs[0]["toImageButtonOptions"]
    assert opts == {"format": "svg", "filename": "paper-fig-2-traj", "width": 800, "height": 500, "scale": 1}
    assert configs[3]["toImageButtonOptions"]["filename"] == "paper-fig-2-compare"
    assert len(patches) == 5
    assert image_options("png", 800, 500, 3, "x", "lyap")["scale"] == 3.0
    assert image_options("pdf", "bad", None, 3, "", "int") == {
        "format": "svg", "filename": "consensus-int", "width": 760, "height": 480, "scale": 1}
    assert safe_stem("../../etc/passwd") == "etc-passwd"


# ---------------------------------------------------------------- data and tables
def _data(call, trigger, which="stats", fmt="csv", gfmt="graphml", stats=None, compared=None,
          store=None, x0=X0, rule="thm5"):
    return call("export-data-download.data", trigger, 1, 1, 1, "run", which, fmt, gfmt,
                stats, compared, store or graph_to_store(example1()), x0, rule, 0.9, "auto", 20, 1e-4)


def test_events_csv_has_the_event_times_and_states(call, shown):
    _, res = shown
    data, msg = _data(call, "export-events-btn.n_clicks")
    assert data["filename"] == "run-events.csv"
    df = pd.read_csv(io.StringIO(data["content"]))
    assert list(df.columns) == ["t", "kind", "decided", "x_1", "x_2", "x_3", "x_4"]
    # the decision horizon (issue 24): Example 1 is decided to its end, every row
    assert res.horizon["instant"] is None and set(df["decided"]) == {"yes"}
    assert np.array_equal(df.loc[df["kind"] == "event", "t"].to_numpy(), np.asarray(res.event_times))
    assert np.allclose(df[["x_1", "x_2", "x_3", "x_4"]].iloc[0], X0)


def test_statistics_and_compare_tables_csv_and_latex(call, shown):
    _, res = shown
    stats = F.statistics_table(res).to_dict("records")
    data, _ = _data(call, "export-table-btn.n_clicks", stats=stats)
    csv = pd.read_csv(io.StringIO(data["content"]))
    # status, the two counts by name (issue 17, trap 2), four metrics, nu, the arithmetic,
    # the decision horizon (issue 24)
    assert csv.shape == (10, 2)
    counts = dict(zip(csv["quantity"], csv["value"].astype(str)))
    assert counts["decision horizon"] == "decided to T1" == res.horizon_summary()
    assert counts["instants (t = 0 included)"] == str(res.metrics.n_events)
    assert counts["events after t = 0"] == str(res.metrics.n_events - 1)
    data, _ = _data(call, "export-table-btn.n_clicks", fmt="latex", stats=stats)
    tex = data["content"]
    assert data["filename"] == "run-statistics.tex"
    for part in (r"\toprule", r"\midrule", r"\bottomrule", r"consensus value $\nu$ & 1.6304 \\",
                 r"\caption{thm5 on example1, $\gamma$ = 0.9}"):
        assert part in tex
    compared = compare_figures.compare_table([res, run_simulation(example1(), "continuous", 0.9, "auto", X0, 20,
                                                    1e-4)]).to_dict("records")
    data, _ = _data(call, "export-table-btn.n_clicks", which="compare", fmt="latex", compared=compared)
    # the decided column (issue 24): thm5 decided to T1, continuous control not measured
    assert r"\begin{tabular}{llrrrll}" in data["content"]
    assert r"& -- & -- & 2.8752 & -- & converged \\" in data["content"]
    assert r"& to $T_1$ & converged \\" in data["content"]
    data, msg = _data(call, "export-table-btn.n_clicks", which="compare", compared=[])
    assert data is no_update and "run the comparison first" in msg.children


def test_booktabs_escapes_text():
    tex = booktabs(pd.DataFrame({"a_b": ["50% & $x$"], "n": [1.5]}), caption="T1 ≤ 2")
    assert r"a\_b & n \\" in tex and r"50\% \& \$x\$ & 1.5 \\" in tex
    assert r"\caption{$T_1$ $\le$ 2}" in tex


@pytest.mark.parametrize("fmt", ["csv", "edgelist", "graphml", "gml", "json"])
def test_graph_download_every_format(call, fmt):
    from consensus.readwrite.io import load_graph

    data, _ = _data(call, "export-graph-btn.n_clicks", gfmt=fmt, store=graph_to_store(example2()))
    ext = data["filename"].rsplit(".", 1)[1]
    g = load_graph(data["content"].encode(), filename=data["filename"])
    assert ext in ("csv", "graphml", "gml", "json") and g.n_agents == 7


# ---------------------------------------------------------------- scenarios
def _share(call, trigger, store, rule, gamma, a, x0, mode, seed, t_end=20, tol=1e-4):
    return call("share-url.value", trigger, 1, 1, "http://host:8050/?old=1#top", store, rule, gamma,
                a, x0, mode, seed, t_end, tol, "run")


def _restore(call, search=None, contents=None, filename=None):
    trigger = "scenario-upload.contents" if contents else "location.search"
    return call("t-end.value", trigger, search, contents, filename)


def _run_restored(out):
    # then the preset, the per-agent parameter fields and the message
    store, rule, gamma, _, a, mode, seed, text, t_end, tol = out[:10]
    graph = graph_from_store(store)
    x0, _ = make_x0(graph, mode, seed, None if text is no_update else text)
    return run_simulation(graph, rule, gamma, a, x0, t_end, tol), x0


def _edited_graph():
    from app.editor import editing

    g, lab = editing.add_node(example1())
    return editing.add_edge(g, "2", lab, 0.5)


@pytest.mark.parametrize("case", ["paper", "random", "edited"])
def test_scenario_url_round_trip_gives_identical_event_times(call, case):
    graph = {"paper": example2(), "random": example1(), "edited": _edited_graph()}[case]
    rule = {"paper": "thm7", "random": "cor3", "edited": "cor6"}[case]
    mode = "random" if case == "random" else "paper" if case == "paper" else "edit"
    x0, _ = make_x0(graph, mode, 7, "0.1, -2.5, 3.25, 1e-3, 4.0")
    a = "0.05" if case == "paper" else "auto"
    store = graph_to_store(graph)
    before = run_simulation(graph, rule, 0.63, a, x0, 15, 1e-5)
    url, file_data, msg = _share(call, "share-btn.n_clicks", store, rule, 0.63, a, x0, mode, 7, 15, 1e-5)
    assert url.startswith("http://host:8050/?") and "old=1" not in url and file_data is no_update
    out = _restore(call, search="?" + url.split("?", 1)[1])
    assert "restored" in out[-1].children
    assert out[5] == mode                             # shown as the paper's / random draw / typed
    # the preset dropdown names the restored paper example; an edited graph leaves it alone
    assert out[10] == {"paper": "example2", "random": "example1", "edited": no_update}[case]
    after, x0_after = _run_restored(out)
    assert x0_after == x0
    assert np.array_equal(after.event_times, before.event_times)
    assert np.array_equal(after.states, before.states)
    # the package reproduces it too (what `etc-consensus simulate --scenario` runs)
    pkg = Scenario.from_query(url.split("?", 1)[1]).run()
    assert np.array_equal(pkg.event_times, before.event_times)
    if case == "edited":
        got = graph_from_store(out[0]).positions
        assert set(got) == set(graph.positions)
        for lab, xy in graph.positions.items():
            assert got[lab] == pytest.approx(xy, abs=1e-4)


def test_scenario_file_round_trip(call):
    graph = example2()
    x0, _ = make_x0(graph, "random", 11, None)
    x0 = [v + 1e-9 for v in x0]                       # not a dashboard draw: typed at full precision
    store = graph_to_store(graph)
    before = run_simulation(graph, "thm8", 0.4, "auto", x0, 20, 1e-4)
    url, data, msg = _share(call, "share-json-btn.n_clicks", store, "thm8", 0.4, "auto", x0, "edit", 0)
    assert data["filename"] == "run-scenario.json" and "saved" in msg.children
    assert Scenario.from_json(data["content"]).graph == "example2"
    contents = "data:application/json;base64," + base64.b64encode(data["content"].encode()).decode()
    out = _restore(call, contents=contents, filename="run-scenario.json")
    assert out[5] == "edit" and "loaded run-scenario.json" in out[-1].children
    after, x0_after = _run_restored(out)
    assert x0_after == x0
    assert np.array_equal(after.event_times, before.event_times)


def test_cli_scenario_with_seed_only_is_reproduced(call):
    s = Scenario(graph="ring:5", rule="thm5", gamma=0.8, seed=4, t_end=20)
    out = _restore(call, search="?" + s.to_query())
    after, _ = _run_restored(out)
    assert np.array_equal(after.event_times, s.run().event_times)


@pytest.mark.parametrize("search, words", [
    ("?graph=/etc/passwd&rule=thm5", "not a preset"),
    ("?graph=ring:5000", "at most"),
    ("?g=!!!notbase64", "corrupt"),
    ("?rule=thm5&gamma=1.5", "gamma"),
    ("?rule=nope", "unknown rule"),
    ("?graph=example1&x0=1,2", "x0"),
])
def test_bad_scenario_link_message_and_last_good_state_kept(call, search, words):
    out = _restore(call, search=search)
    assert out[:10] == (no_update,) * 10
    assert words in out[-1].children and "msg-error" in out[-1].className


def test_bad_scenario_file_and_unrelated_query(call):
    bad = "data:application/json;base64," + base64.b64encode(b'{"graph": "example1", "evil": 1}').decode()
    out = _restore(call, contents=bad, filename="s.json")
    assert out[:10] == (no_update,) * 10 and "s.json" in out[-1].children and "unknown key" in out[-1].children
    out = _restore(call, contents="data:application/json;base64,bm90IGpzb24=", filename="t.json")
    assert "invalid JSON" in out[-1].children
    # every output of the restore callback left alone (its count follows the per-agent row)
    n_outputs = len(_restore(call, contents=bad, filename="s.json"))
    assert _restore(call, search="?utm_source=mail") == (no_update,) * n_outputs
    assert _restore(call, search="") == (no_update,) * n_outputs


def test_scenario_from_query_is_the_package_decoder():
    s = Scenario(graph="example1", rule="thm5", gamma=0.9, x0=tuple(X0), t_end=20)
    assert scenario_from_query("?" + s.to_query()) == s
    assert restore_values(s)["x0_mode"] == "paper"


@pytest.mark.parametrize("query, mode", [
    ("?rule=thm5&gamma=0.9&graph=example1", "paper"),          # no x0, no seed: the paper's
    ("?rule=seyboth&graph=example2", "paper"),
    ("?rule=thm5&gamma=0.9&graph=example1&seed=0", "random"),  # a seed stays exact
    ("?rule=thm5&gamma=0.9&graph=ring%3A4", "edit"),           # not a paper example: seed 0's
])
def test_a_link_without_x0_on_a_paper_example_restores_the_papers_x0(query, mode):
    """Issue 17: ``?graph=example1`` opened with seed 0's x(0) typed in ("edit")."""
    from consensus.centralised.simulate import random_x0
    from consensus.network.presets import EXAMPLE1_X0, EXAMPLE2_X0

    v = restore_values(scenario_from_query(query))
    assert v["x0_mode"] == mode
    paper = EXAMPLE2_X0 if "example2" in query else EXAMPLE1_X0
    assert v["x0"] == (list(paper) if mode == "paper" else random_x0(4, 0).tolist())


def test_export_never_renders_the_browsers_figure(call, shown, dash_app):
    """A crafted figure (a local file as a layout image) is not what gets exported: the
    browser's figures are not even part of the export request any more (issue 11.1: they
    made it megabytes), and the plot is rebuilt on the server from the simulation inputs."""
    (key,) = [k for k in dash_app.callback_map if "export-fig-download.data" in k]
    states = [f"{s['id']}.{s['property']}" for s in dash_app.callback_map[key]["state"]]
    assert not [s for s in states if s.endswith(".figure")], states
    data, _ = call("export-fig-download.data", "export-fig-btn.n_clicks", 1, "traj", "html", 500, 300,
                   2, "x", [{"quantity": "T1"}], None, graph_to_store(example1()), X0,
                   0.9, "auto", RULES5, "grid", 20, 1e-4, "thm5", None)
    html = _bytes(data).decode()
    assert "/etc/passwd" not in html and "injected" not in html and "agent 1" in html
