"""Issue 17, "projector type": the paper's two networks drawn to be read, in both modes.

Example 2's preset layout was 5.1 × 2 units, a wide strip in the tall canvas: fitted, it
filled about a third of the canvas's height, its node labels were 5 px in normal mode
(weights 4 px), and presenting, where labels and weights are 18.5 px, ten weights sat on
nodes and four on each other (``docs/GALLERY.md``). Its layout is now the root SCC
{5, 6, 7} above the square {1, 2, 3, 4} (:func:`consensus.network.presets.example2`), and
the two links of a pair (2 ⇄ 3, 3 ⇄ 4, 6 ⇄ 7) bow apart by more than a label's height.

Measured from cytoscape's rendered boxes in headless Chromium (no GPU), at 1366×768 and
1920×1080, on the share links of Examples 1 and 2: every node label and weight at least
18 px presenting; no weight's box (its white background included) on a node or on another
weight, in either mode; the drawing filling at least 80 % of its canvas's height or width
(and in normal mode 40 % of its area: Example 2's strip filled 28 %); Example 2's labels in
normal mode at least 0.8 of Example 1's.
"""

from __future__ import annotations

import pytest

from test_lesson_rest_browser import _open, _overlap
from test_presentation_room_browser import LINKS, SIZES, _hits_circle, _present, _settled

pytestmark = pytest.mark.browser

_DRAWING = """var c = document.getElementById('cyto');
    var cy = (c._cyreg || c.firstElementChild._cyreg).cy, z = cy.zoom();
    function label(e) { var b = e.renderedBoundingBox({includeNodes: false, includeEdges: false,
                          includeLabels: true, includeOverlays: false});
                        return [b.x1, b.y1, b.x2, b.y2]; }
    var all = cy.elements().renderedBoundingBox({includeLabels: true, includeOverlays: false});
    return {w: c.clientWidth, h: c.clientHeight, all: [all.x1, all.y1, all.x2, all.y2],
            node_px: cy.nodes().map(function (n) { return parseFloat(n.style('font-size')) * z; }),
            weight_px: cy.edges().map(function (e) { return parseFloat(e.style('font-size')) * z; }),
            weights: cy.edges().map(label), names: cy.edges().map(function (e) { return e.id(); }),
            circles: cy.nodes().map(function (n) {
              var p = n.renderedPosition(); return [p.x, p.y, n.renderedOuterWidth() / 2]; })};"""

GRAPHS = ["example1", "example2-seyboth"]


def _drawing(br, presenting):
    ready = (lambda g: g["node_px"] and min(g["node_px"]) >= 18) if presenting else bool
    return _settled(br, _DRAWING, ready)


def _collisions(got):
    """Weights on a node, and pairs of weights on each other (their background boxes)."""
    w, names = got["weights"], got["names"]
    on_nodes = [names[i] for i, b in enumerate(w) if any(_hits_circle(b, c) for c in got["circles"])]
    on_weights = [(names[i], names[j]) for i in range(len(w)) for j in range(i + 1, len(w))
                  if _overlap(w[i], w[j], slack=0)]
    return on_nodes, on_weights


def _fill(got):
    x1, y1, x2, y2 = got["all"]
    return (x2 - x1) / got["w"], (y2 - y1) / got["h"]


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
@pytest.mark.parametrize("graph", GRAPHS)
def test_presenting_the_networks_labels_and_weights_are_18_px_and_clear(dash_duo, graph, size):
    br = dash_duo
    _open(br, LINKS[graph], cyto=True, size=size)
    _present(br)
    got = _drawing(br, presenting=True)
    assert min(got["node_px"]) >= 18 and min(got["weight_px"]) >= 18, got["weight_px"]
    assert _collisions(got) == ([], [])
    fw, fh = _fill(got)
    assert max(fw, fh) >= 0.8, (fw, fh)     # fitted: its limiting side fills the canvas


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
def test_normal_mode_draws_example2_as_legibly_as_example1(dash_duo, size):
    br = dash_duo
    seen = {}
    for graph in GRAPHS:
        _open(br, LINKS[graph], cyto=True, size=size)
        seen[graph] = got = _drawing(br, presenting=False)
        assert _collisions(got) == ([], []), graph
        fw, fh = _fill(got)
        assert max(fw, fh) >= 0.8 and fw * fh >= 0.4, (graph, fw, fh)
    one, two = seen["example1"], seen["example2-seyboth"]
    assert min(two["node_px"]) >= 0.8 * min(one["node_px"]), (two["node_px"][0], one["node_px"][0])
    assert min(two["weight_px"]) >= 0.8 * min(one["weight_px"])
