"""The dashboard's per-agent rules (issue 13, section 4): what the callbacks return is
compared with an independent run of the package (``simulate_distributed``)."""

from __future__ import annotations

import numpy as np
import pytest
from dash import no_update

from app import ids
from app.limits.response_budget import RASTER_TICKS
from app.compute.simulation import MAX_EVENTS, make_x0
from app.compute.distributed import PARAMETERS
from app.components.rule_options import applicability, best_rule, checklist_options, rule_options
from app.state import graph_to_store
from app.compute.stats_view import exported   # the page's table as the CLI's rows
from consensus import example1, simulate
from consensus.network import presets
from consensus.distributed.engine import simulate_distributed
from consensus.distributed.replay import trajectory_vertices
from consensus.distributed.rules import DIST_RULES

from callback_harness import call, dash_app, sent_figure  # noqa: F401 -- fixtures

T_END, TOL = 20, 1e-4


def _sym():
    return presets.random_symmetric(6, seed=0)


def _x0(g):
    return make_x0(g, "random", 0, None)[0]


def _panels(call, g, rule_id, **values):
    dist = [values.get(p, "") for p in PARAMETERS]
    return call("fig-traj.figure", "rule.value", graph_to_store(g), _x0(g), rule_id, 0.9, "auto",
                T_END, TOL, [], *dist)


def _stats(out) -> dict:
    return {r["quantity"]: r["value"] for r in exported(out[3])}


def _adjacency(g):
    L = np.asarray(g.dense_laplacian(), float)
    return np.abs(L - np.diag(np.diag(L)))


def _lambda2(g):
    A = _adjacency(g)
    return float(np.sort(np.linalg.eigvalsh(np.diag(A.sum(axis=1)) - A))[1])


def test_dropdown_lists_per_agent_rules_with_the_reason_where_they_do_not_apply():
    directed = example1()
    why = applicability(directed.diagnostics)
    opts = {o["value"]: o for o in rule_options(why)}
    assert "__family_distributed" in opts and opts["__family_distributed"]["disabled"]
    for rid in ("dfj-dist", "dfj-dyn"):                 # example 1 is a digraph
        assert opts[rid]["disabled"] and "undirected" in opts[rid]["title"]
    for rid in ("seyboth", "seyboth-dyn"):              # it has a spanning tree
        assert not opts[rid]["disabled"]
    # two disconnected agents: no spanning tree, every per-agent rule is n/a
    from consensus import Graph

    split = Graph(np.zeros((2, 2)))
    why = applicability(split.diagnostics)
    opts = {o["value"]: o for o in rule_options(why)}
    assert opts["seyboth"]["disabled"] and "spanning tree" in opts["seyboth"]["title"]
    assert best_rule("seyboth", why) == "thm9"
    sym = applicability(_sym().diagnostics)
    assert all(sym[r] is None for r in DIST_RULES)
    assert {o["value"] for o in checklist_options(sym)} >= set(DIST_RULES)
    # rule_options(distributed=False) leaves them out
    assert not set(DIST_RULES) & {o["value"] for o in rule_options(sym, distributed=False)}


def test_rule_change_to_a_digraph_moves_dfj_to_seyboth(call):
    out = call("rule.options", "graph-store.data", graph_to_store(example1()), "dfj-dist", 0.9,
               ["thm5", "dfj-dist"], "thm5")
    _, value, msg, _, compared, sweep_opts, _ = out
    assert value == "seyboth" and "switched" in msg.children
    assert compared == ["thm5", "seyboth"]
    # the sweep offers them too (a sweep of one of their parameters), dfj n/a on a digraph
    sweep = {o["value"]: o for o in sweep_opts}
    assert set(DIST_RULES) <= set(sweep) and sweep["dfj-dist"]["disabled"]
    assert not sweep["seyboth"]["disabled"]


def test_simulate_dfj_dist_matches_the_package(call):
    g = _sym()
    out = _panels(call, g, "dfj-dist")
    res = simulate_distributed(g, "dfj-dist", _x0(g), t_end=T_END, tol=TOL, max_events=MAX_EVENTS)
    st = _stats(out)
    assert st["broadcasts after t = 0"] == str(res.n_broadcasts) and res.n_broadcasts > 10
    assert st["status"] == res.status
    mie = res.min_inter_event
    assert st["min inter-event time (all agents)"].startswith(f"{mie.min():.6g} (agent "
                                                              f"{g.labels[int(np.argmin(mie))]})")
    assert st["drift from ξᵀx(0)"] == f"{res.drift:.3g}"
    for i, lab in enumerate(g.labels):
        assert st[f"agent {lab}"].startswith(f"{res.per_agent_events[i]} broadcasts")
    # the raster (in the intervals slot): one row per agent, the package's ticks in time order
    raster = sent_figure(out[2])
    ticks = [t for t in raster.data if t.name == "broadcasts"]
    assert len(ticks) == 1
    k = min(res.n_broadcasts, RASTER_TICKS)
    np.testing.assert_array_equal(np.asarray(ticks[0].x), res.broadcast_times[:k])
    np.testing.assert_array_equal(np.asarray(ticks[0].y), res.broadcast_agents[:k].astype(float))
    assert len(raster.layout.yaxis.tickvals) == g.n_agents
    # the trajectories: the exact vertices (no grid)
    vert = trajectory_vertices(res)
    lines = [t for t in sent_figure(out[0]).data if t.name and t.name.startswith("agent ")]
    assert len(lines) == g.n_agents
    for (ts, xs), t in zip(vert, lines):
        np.testing.assert_allclose(np.asarray(t.x), ts, rtol=0, atol=0)
        np.testing.assert_allclose(np.asarray(t.y), xs, rtol=0, atol=0)
    # the disagreement ends at ||x(t_final) - c 1||
    dis = sent_figure(out[1]).data[0]
    assert dis.x[-1] == res.t_final
    assert dis.y[-1] == pytest.approx(np.linalg.norm(res.x_final - res.reference), rel=1e-9)
    # playback frames are the exact states
    assert out[4]["frames"][-1] == pytest.approx(list(res.x_final), abs=1e-9)
    assert out[8] == ""


def test_seyboth_parameters_are_passed_to_the_engine(call):
    g = _sym()
    out = _panels(call, g, "seyboth-dyn", c0="0.01", alpha="0.2", beta="2", period="0.05")
    res = simulate_distributed(g, "seyboth-dyn", _x0(g), t_end=T_END, tol=TOL,
                               max_events=MAX_EVENTS, c0=0.01, alpha=0.2, beta=2.0, period=0.05)
    assert _stats(out)["broadcasts after t = 0"] == str(res.n_broadcasts)
    # sampled: every broadcast lies on the grid t = n h
    t = np.asarray([tr for tr in sent_figure(out[2]).data if tr.name == "broadcasts"][0].x)
    assert np.allclose(t / 0.05, np.round(t / 0.05), atol=1e-9)


def test_bad_sigma_names_the_field_and_keeps_the_last_run(call):
    g = _sym()
    out = _panels(call, g, "dfj-dist", sigma="1.5")
    assert out[:5] == (no_update,) * 5
    assert "σ (sigma): must lie in (0, 1), got 1.5" in out[8].children
    assert "msg-error" in out[8].className
    out = _panels(call, g, "seyboth", alpha="5")
    lam2 = _lambda2(g)
    assert f"α (alpha): must lie in (0, lambda_2) = (0, {lam2:g}) for this graph" in out[8].children
    out = _panels(call, g, "seyboth", c0="0", c1="0")
    assert "c0 + c1 > 0" in out[8].children
    out = _panels(call, g, "dfj-dist", a="x")
    assert "a (a): must be a number" in out[8].children


def test_parameter_row_shows_the_rules_fields_with_their_ranges(call):
    g = _sym()
    out = call("dist-row.style", "rule.value", "seyboth", graph_to_store(g))
    n = len(PARAMETERS)
    row, styles, placeholders, titles = out[0], out[1:1 + n], out[1 + n:1 + 2 * n], out[1 + 2 * n:]
    assert row == {}
    shown = {p for p, s in zip(PARAMETERS, styles) if s.get("display") != "none"}
    assert shown == {"c0", "c1", "alpha", "period", "ties"}
    assert dict(zip(PARAMETERS, placeholders))["ties"] == "simultaneous"
    ph = dict(zip(PARAMETERS, placeholders))
    lam2 = _lambda2(g)
    assert ph["alpha"] == f"(0, {lam2:g}) · {0.5 * lam2:.4g}"
    assert "lambda_2" in dict(zip(PARAMETERS, titles))["alpha"]
    out = call("dist-row.style", "rule.value", "dfj-dyn", graph_to_store(g))
    styles, placeholders = out[1:1 + n], dict(zip(PARAMETERS, out[1 + n:1 + 2 * n]))
    assert {p for p, s in zip(PARAMETERS, styles) if s.get("display") != "none"} == \
        {"sigma", "a", "beta", "theta", "period", "ties"}
    dmax = float(_adjacency(g).sum(axis=1).max())
    assert placeholders["a"].startswith(f"(0, {1 / dmax:g})")
    out = call("dist-row.style", "rule.value", "thm5", graph_to_store(g))
    assert out[0] == {"display": "none"}


def test_formula_card_shows_the_condition_and_its_source(call):
    for rid, cls in DIST_RULES.items():
        md = call("rule-formula.children", "rule.value", rid).children
        assert cls.condition_tex and cls.condition_tex in md and cls.source in md


def test_compare_counts_broadcasts_to_T1_for_both_kinds(call):
    g = _sym()
    x0 = _x0(g)
    out = call("fig-compare.figure", "compare-run.n_clicks", 1, "grid", "compare",
               graph_to_store(g), x0, 0.9, ["thm5", "seyboth", "dfj-dist"], 60, 1e-2, [])
    rows = {r["rule"]: r for r in out[1]}
    assert set(rows) == {"thm5", "seyboth", "dfj-dist"}
    central = simulate(g, "thm5", x0, gamma=0.9, t_end=60, tol=1e-2)
    assert rows["thm5"]["broadcasts"] == str(central.metrics.n_events * g.n_agents)
    for rid in ("seyboth", "dfj-dist"):
        res = simulate_distributed(g, rid, x0, t_end=60, tol=1e-2, max_events=MAX_EVENTS)
        assert np.isfinite(res.T1)
        want = res.broadcasts_until(res.T1) + g.n_agents     # the m initial broadcasts at t = 0
        assert rows[rid]["broadcasts"] == str(want)
        assert rows[rid]["status"] == res.status
    assert "broadcasts to T1" in out[2].children


def test_ties_choice_reaches_the_engine_and_a_bad_one_is_named(call):
    """Issue 21: the row's ties field (blank = simultaneous) is the engine's ``ties``."""
    g = presets.path_graph(5)
    counts = {}
    for text, ties in (("", "simultaneous"), ("sequential", "sequential")):
        out = _panels(call, g, "dfj-dist", ties=text, period="0.05")
        res = simulate_distributed(g, "dfj-dist", _x0(g), t_end=T_END, tol=TOL,
                                   max_events=MAX_EVENTS, period=0.05, ties=ties)
        counts[ties] = _stats(out)["broadcasts after t = 0"]
        assert counts[ties] == str(res.n_broadcasts)
    assert counts["simultaneous"] != counts["sequential"]
    out = _panels(call, g, "dfj-dist", ties="lowest")
    assert "ties (ties): 'simultaneous' (blank) or 'sequential', got 'lowest'" in \
        out[8].children
