"""The raster and the playback show broadcasts that share an instant as one instant
(issue 21): equal float times, the engine's own criterion (DistributedResult.n_shared)."""

from __future__ import annotations

import numpy as np

from consensus import EXAMPLE1_X0, example1, simulate_distributed
from consensus.distributed.replay import trajectory_vertices
from consensus.drawing.raster import raster_figure
from consensus.network.presets import path_graph

#: mirror-symmetric x(0) on the 5-path (tests/distributed/test_ties.py): built-in ties
SYM_X0 = np.array([-1.0, -1.0, 0.0, 1.0, 1.0])


def _tied(ties="simultaneous"):
    return simulate_distributed(path_graph(5), "dfj-dist", SYM_X0, t_end=4.0, tol=1e-300,
                                check_t1=False, ties=ties, check_roundoff=False)


def _rings(fig):
    return [t for t in fig.data if t.name == "shared instant"]


def test_the_raster_rings_every_broadcast_that_shares_its_instant():
    res = _tied()
    assert res.n_shared > 0
    fig = raster_figure(res, trajectory_vertices(res))
    (rings,) = _rings(fig)
    times, counts = np.unique(res.broadcast_times, return_counts=True)
    shared = dict(zip(times, counts))
    assert len(rings.x) == res.n_shared
    assert all(shared[t] >= 2 for t in rings.x)
    # every ring sits on its broadcast's tick: same time, same row
    ticks = next(t for t in fig.data if t.name == "broadcasts")
    on_ticks = set(zip(ticks.x, ticks.y))
    assert all((x, y) in on_ticks for x, y in zip(rings.x, rings.y))
    assert "one of %{customdata[0]} broadcasts at this instant" in rings.hovertemplate
    steps = dict(zip(zip(res.broadcast_times, res.broadcast_agents), res.steps))
    for x, (size, step) in zip(rings.x, rings.customdata):
        assert size == shared[x] and 1 <= step <= size


def test_a_run_without_shared_instants_has_no_rings():
    res = simulate_distributed(example1(), "seyboth", EXAMPLE1_X0, check_roundoff=False)
    assert res.n_shared == 0
    assert _rings(raster_figure(res, trajectory_vertices(res))) == []


def test_the_playback_step_names_the_shared_instant_and_who_decided_together():
    from app.components.playback import broadcast_explanation
    from app.compute.playback import step_record

    res = _tied()
    times, counts = np.unique(res.broadcast_times, return_counts=True)
    t = times[np.flatnonzero(counts > 1)[0]]
    k = int(np.flatnonzero(res.broadcast_times == t)[0])
    _, info = step_record(res, k)
    together = [res.graph.labels[a] for a in np.asarray(res.broadcast_agents)[
        (res.broadcast_times == t) & (np.asarray(res.steps) == res.steps[k])]]
    text = str(broadcast_explanation(info))
    assert f"one instant shared by {int(counts[times == t][0])} broadcasts" in text
    if len(together) > 1:
        assert "decided together" in text and ", ".join(together) in text
    seq = _tied("sequential")
    k = int(np.flatnonzero(seq.broadcast_times == t)[0]) if t in seq.broadcast_times else None
    if k is not None:
        _, info = step_record(seq, k)
        assert "decided together" not in str(broadcast_explanation(info))


def test_the_dashboards_raster_keeps_its_tick_budget_and_rings_only_drawn_ticks():
    from app.compute.distributed import distributed_outputs

    res = _tied()
    full = distributed_outputs(res)["int"]
    (rings,) = _rings(full)
    assert len(rings.x) == res.n_shared
    capped = distributed_outputs(res, ticks=20)["int"]
    (ticks,) = [t for t in capped.data if t.name == "broadcasts"]
    assert len(ticks.x) == 20                         # the rings take nothing from the budget
    drawn = set(zip(ticks.x, ticks.y))
    assert all((x, y) in drawn for x, y in zip(*(_rings(capped)[0].x, _rings(capped)[0].y)))
