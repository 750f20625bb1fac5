"""Issue 13: the broadcasts a per-agent run's playback marks on the drawing are the exact log
of an independent run of the package (``simulate_distributed``), the first ones in time,
capped by count and by the playback's byte budget, and the cap is stated."""

from __future__ import annotations

import numpy as np
import pytest

from app.limits.response_budget import OUTPUT_BYTES, PLAYBACK_FRAMES, RASTER_TICKS, json_bytes
from app.compute.simulation import MAX_EVENTS, make_x0, playback_payload, run_simulation
from app.compute.distributed import (_SLACK_BYTES, BROADCAST_WINDOW_FRAMES, PARAMETERS,
                                     PLAYBACK_BROADCASTS, playback_broadcasts, run_distributed)
from app.state import graph_to_store
from consensus.network import presets
from consensus.distributed.engine import simulate_distributed
from consensus.drawing.figures import PALETTE

from callback_harness import call, dash_app, sent_figure  # noqa: F401 -- fixtures


def _simulate(call, g, rule_id, x0, t_end, tol):
    """The Simulate tab's callback (the one the page calls), default per-agent parameters."""
    return call("fig-traj.figure", "rule.value", graph_to_store(g), x0, rule_id, 0.9, "auto",
                t_end, tol, [], *[""] * len(PARAMETERS))


@pytest.mark.parametrize("rule_id", ["seyboth", "seyboth-dyn"])
def test_example2_broadcasts_are_the_packages_log(call, rule_id):
    g = presets.example2()
    x0 = make_x0(g, "paper", 0, "")[0]
    out = _simulate(call, g, rule_id, x0, 20, 1e-4)
    bc = out[4]["broadcasts"]
    res = simulate_distributed(g, rule_id, np.asarray(x0), t_end=20, tol=1e-4, max_events=MAX_EVENTS)
    assert res.n_broadcasts < PLAYBACK_BROADCASTS         # small run: all of it is sent
    assert bc["agents"] == res.broadcast_agents.tolist()
    assert bc["times"] == res.broadcast_times.tolist()     # unrounded, bit for bit
    assert bc["total"] == res.n_broadcasts and bc["capped_by"] is None
    assert bc["window"] == pytest.approx(BROADCAST_WINDOW_FRAMES * res.t_final / (PLAYBACK_FRAMES - 1),
                                         rel=1e-15)
    # the colours are the raster's tick colours, agent by agent (a tick <-> its node)
    ticks = [t for t in sent_figure(out[2]).data if t.name == "broadcasts"][0]
    for a, col in zip(np.asarray(ticks.y).astype(int), ticks.marker.color):
        assert bc["colours"][a] == col
    assert bc["colours"] == [PALETTE[i % len(PALETTE)] for i in range(g.n_agents)]


def test_a_long_run_sends_the_first_broadcasts_and_says_it_is_capped():
    g = presets.path_graph(30)
    x0 = make_x0(g, "random", 0, None)[0]
    from app.compute.distributed import distributed_outputs

    res = run_distributed(g, "seyboth", {}, x0, 1e4, 1e-12)
    ref = simulate_distributed(g, "seyboth", np.asarray(x0), t_end=1e4, tol=1e-12,
                               max_events=MAX_EVENTS)
    assert ref.n_broadcasts > RASTER_TICKS
    pb = distributed_outputs(res)["playback"]
    bc = pb["broadcasts"]
    assert len(bc["times"]) == PLAYBACK_BROADCASTS == RASTER_TICKS    # as many as the raster draws
    assert bc["times"] == ref.broadcast_times[:RASTER_TICKS].tolist()
    assert bc["agents"] == ref.broadcast_agents[:RASTER_TICKS].tolist()
    assert bc["total"] == ref.n_broadcasts and bc["capped_by"] == "count"
    assert json_bytes(pb) <= OUTPUT_BYTES["playback"]


def test_a_200_agent_run_is_cut_at_the_byte_budget_and_no_earlier():
    g = presets.path_graph(200)
    x0 = make_x0(g, "random", 0, None)[0]
    from app.compute.distributed import distributed_outputs

    res = run_distributed(g, "seyboth", {}, x0, 1e5, 1e-4)
    pb = distributed_outputs(res)["playback"]
    bc = pb["broadcasts"]
    n = len(bc["times"])
    assert 0 < n < PLAYBACK_BROADCASTS and bc["capped_by"] == "bytes"
    assert bc["times"] == res.broadcast_times[:n].tolist()
    assert bc["agents"] == res.broadcast_agents[:n].tolist()
    size = json_bytes(pb)
    assert size <= OUTPUT_BYTES["playback"]               # sent, not replaced by "no playback"
    # one more broadcast would not have fitted under the cap (less the slack kept free)
    more = {**pb, "broadcasts": {**bc, "times": res.broadcast_times[:n + 1].tolist(),
                                 "agents": res.broadcast_agents[:n + 1].tolist()}}
    assert json_bytes(more) > OUTPUT_BYTES["playback"] - _SLACK_BYTES


def test_count_cap_parameter_takes_the_first_ones():
    g = presets.example2()
    x0 = make_x0(g, "paper", 0, "")[0]
    res = run_distributed(g, "seyboth", {}, x0, 20, 1e-4)
    bc = playback_broadcasts(res, 10**9, cap=17)
    assert bc["times"] == res.broadcast_times[:17].tolist() and bc["capped_by"] == "count"
    assert bc["cap"] == 17 and bc["total"] == res.n_broadcasts
    assert playback_broadcasts(res, 0)["times"] == [] and playback_broadcasts(res, 0)["capped_by"] == "bytes"


def test_a_centralised_run_has_no_broadcast_log():
    """assets/playback.js marks rings only when the store has ``broadcasts``: a
    centralised playback keeps today's behaviour."""
    g = presets.example1()
    x0 = make_x0(g, "paper", 0, "")[0]
    res = run_simulation(g, "thm5", 0.9, "auto", x0, 20, 1e-4)
    assert "broadcasts" not in playback_payload(res)

