"""New agents get positions that keep links apart (issue 12, item 8): never one straight row."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from app import ids
from app.callbacks.graph_editor import apply_edit
from app.editor.editing import new_graph
from app.editor.placement import LINK_CLEARANCE, SPACING, free_spot
from app.state import ensure_positions
from consensus.network.presets import directed_ring, example1, random_symmetric


def _seg_dist(p, a, b):
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0, 1)
    return float(np.linalg.norm(a + t * ab - p))


def _add(graph, k):
    for _ in range(k):
        graph, _, _ = apply_edit(ids.ADD_NODE, graph)
    return graph


@pytest.mark.parametrize("start", [new_graph(), ensure_positions(example1()),
                                   ensure_positions(directed_ring(8)),
                                   ensure_positions(random_symmetric(12, seed=3))],
                         ids=["new", "example1", "ring8", "sym12"])
def test_agents_added_in_a_row_are_never_collinear(start):
    g = _add(start, 8)
    added = g.labels[start.n_agents - 1:]          # the last old agent and the 8 new ones
    pos = [g.positions[v] for v in added]
    for a, b, c in zip(pos, pos[1:], pos[2:]):
        # each is at least LINK_CLEARANCE from the segment through the other two
        for p, q, r in ((a, b, c), (b, a, c), (c, a, b)):
            assert _seg_dist(p, q, r) >= LINK_CLEARANCE - 1e-9, (p, q, r)
    # the old "+ Node" put them in one row: all at the same height
    assert len({round(p[1], 6) for p in pos}) == len(pos)


@pytest.mark.parametrize("start", [new_graph(), ensure_positions(example1())], ids=["new", "example1"])
def test_links_between_agents_added_in_a_row_do_not_overlap(start):
    g = _add(start, 6)
    new = g.labels[start.n_agents:]
    chain = [(new[i], new[i + 1]) for i in range(len(new) - 1)]
    for s, t in chain:
        g, _, _ = apply_edit(ids.ADD_EDGE, g, src=s, tgt=t, weight=1.0)
    for (s, t), v in itertools.product(chain, g.labels):
        if v not in (s, t):            # no link of the chain passes over another agent
            assert _seg_dist(g.positions[v], g.positions[s], g.positions[t]) >= LINK_CLEARANCE - 1e-9
    # and no new agent sits on one of the graph's old links
    for (s, t, _w), v in itertools.product(start.edges(), new):
        a, b = start.labels[s], start.labels[t]
        assert _seg_dist(g.positions[v], g.positions[a], g.positions[b]) >= LINK_CLEARANCE - 1e-9


def test_new_agents_keep_their_distance_and_stay_near_the_drawing():
    start = ensure_positions(example1())
    g = _add(start, 10)
    pts = np.array([g.positions[v] for v in g.labels])
    for i, j in itertools.combinations(range(len(pts)), 2):
        assert np.linalg.norm(pts[i] - pts[j]) >= SPACING * 0.8
    old = np.array([start.positions[v] for v in start.labels])
    centre = (old.min(axis=0) + old.max(axis=0)) / 2
    radius = np.linalg.norm(old - centre, axis=1).max()
    # the drawing grows compactly: 14 agents within a few spacings of the old drawing
    assert np.linalg.norm(pts - centre, axis=1).max() <= radius + 4 * SPACING


def test_free_spot_edge_cases():
    assert free_spot([]) == (0.0, 0.0)
    x, y = free_spot([(0.0, 0.0)])
    assert math.isclose(math.hypot(x, y), SPACING, rel_tol=0.2)
    with pytest.raises(ValueError):
        free_spot([(math.nan, 0.0)])
    # three agents, no link yet: the spot keeps SPACING from each, is off every line it
    # might be linked along (the three agents are its likely neighbours), and the
    # drawing grows compactly (within about one ring step beyond SPACING of its hull)
    pts = [(0.0, 0.0), (1.0, 0.0), (0.3, 0.8)]
    spot = free_spot(pts)
    for p in pts:
        assert math.dist(spot, p) >= SPACING - 1e-9
    for q, r in itertools.permutations(pts, 2):
        assert _seg_dist(spot, q, r) >= LINK_CLEARANCE - 1e-9      # not on the link q-r
        assert _seg_dist(r, spot, q) >= LINK_CLEARANCE - 1e-9      # link spot-q misses r
    centre = np.array([0.5, 0.4])
    assert np.linalg.norm(np.array(spot) - centre) <= math.dist(centre, pts[0]) + 2 * SPACING
    # moving the drawing moves the spot with it (nothing depends on absolute coordinates)
    shift = np.array([10.0, -5.0])
    moved = free_spot([tuple(np.array(p) + shift) for p in pts])
    np.testing.assert_allclose(moved, np.array(spot) + shift, atol=1e-9)


# ---------------------------------------------------------------- node sizes (issue 17)
@pytest.mark.parametrize("n", [4, 12, 40, 200])
def test_nodes_shrink_with_the_room_between_agents(n):
    """On a ring's circle neighbouring nodes (their root rings included) never overlap:
    38 px nodes overlapped on the 40-ring. Roomy drawings keep the 38 px nodes."""
    from app.editor.elements import NODE_PX, elements
    from consensus.network.presets import directed_ring, example1, example2

    g = directed_ring(n)
    nodes = [e for e in elements(g) if "source" not in e["data"]]
    p = np.array([[e["position"]["x"], e["position"]["y"]] for e in nodes])
    gap = min(np.linalg.norm(p[i] - p[j]) for i in range(n) for j in range(i + 1, n))
    d = nodes[0]["data"]
    assert d["size"] + d["rbw"] * 2 < gap                  # the border drawn half outside and more
    assert d["fs"] <= 0.55 * d["size"] + 0.01
    dense = [e.get("classes") == "dense" for e in elements(g) if "source" in e["data"]]
    assert all(dense) == (n >= 40) and (any(dense) == all(dense))
    for roomy in (example1(), example2()):
        assert {e["data"]["size"] for e in elements(roomy) if "source" not in e["data"]} == {NODE_PX}


def test_the_gamma_slider_follows_the_drag_up_to_heavy_graphs():
    """The Simulate panels follow the γ slider's drag on the lesson's graphs and wait for
    the release above 60 agents; only they (and the γ field's sync) listen to the drag:
    the diagnostics and Compare (every selected rule again) wait for the release."""
    from app import ids
    from app.callbacks.simulation import follows_the_drag
    from app.server import create_app
    from consensus.network.presets import example2

    assert follows_the_drag(example1()) and follows_the_drag(example2())
    assert follows_the_drag(directed_ring(40)) and follows_the_drag(directed_ring(60))
    assert not follows_the_drag(directed_ring(61)) and not follows_the_drag(directed_ring(200))
    app = create_app()
    drag = f"{ids.GAMMA_SLIDER}.drag_value"
    listeners = [cb["output"] for cb in app._callback_list
                 if any(f"{i['id']}.{i['property']}" == drag for i in cb["inputs"])]
    assert len(listeners) == 2, listeners
    assert any("fig-traj.figure" in o for o in listeners)
    assert any("gamma-input.value" in o for o in listeners)
