"""Issue 17 ("A lesson without traps"), the rest of the gallery's "still wrong" list,
measured in headless Chromium: the 40- and 200-agent drawings, the share link of a paper
example, ...
"""

from __future__ import annotations

import pytest

from app import ids
from browser_page import start_dashboard, wait_until

pytestmark = pytest.mark.browser


def _viewport(br, w=1366, h=768):
    br.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": w, "height": h, "deviceScaleFactor": 1, "mobile": False})


def _open(br, query, *, cyto=False, size=(1366, 768)):
    """The page at ``/?query`` (a share link) with its first run drawn."""
    _viewport(br, *size)
    start_dashboard(br, "/?" + query, first_run=False, cyto=cyto)
    wait_until(lambda: "restored from the link" in br.find_element(f"#{ids.SHARE_MSG}").text
               or br.driver.execute_script(
                   "return document.querySelectorAll('#stats td').length > 4"),
               timeout=30, what="the link's run")


def _stats(br):
    """The statistics table as {row label: value text}."""
    cells = br.driver.execute_script(
        "return Array.from(document.querySelectorAll('#stats tr')).map(function (r) {"
        " return Array.from(r.querySelectorAll('td')).map(function (d) { return d.innerText.trim(); }); });")
    return {c[0]: c[1] for c in cells if len(c) == 2}


# ------------------------------------------------------------------ 1. crowded drawings
_NODES = """var c = document.getElementById('cyto');
    var cy = (c._cyreg || c.firstElementChild._cyreg).cy, z = cy.zoom();
    return {boxes: cy.nodes().map(function (n) {
              var b = n.renderedBoundingBox({includeLabels: false, includeOverlays: false});
              return [b.x1, b.y1, b.x2, b.y2]; }),
            circles: cy.nodes().map(function (n) {
              var p = n.renderedPosition();
              return [p.x, p.y, n.renderedOuterWidth() / 2]; }),
            label: cy.nodes().map(function (n) { return parseFloat(n.style('font-size')) * z; }),
            minLabel: parseFloat(cy.nodes()[0].style('min-zoomed-font-size')),
            edgeLabel: cy.edges().map(function (e) { return e.style('label'); }),
            w: c.clientWidth, h: c.clientHeight};"""


def _circle_overlaps(circles):
    """Pairs of round nodes that overlap: ``circles`` are (x, y, r) on screen, r half the
    node's rendered outer width (border included). Not their bounding boxes: cytoscape
    pads those by 1 px each side, and square boxes of round nodes on a circle's
    diagonal overlap where the nodes do not."""
    import math

    c = circles
    return [(i, j) for i in range(len(c)) for j in range(i + 1, len(c))
            if math.dist(c[i][:2], c[j][:2]) < c[i][2] + c[j][2] - 0.01]


@pytest.mark.parametrize("n", [40, 200])
def test_a_crowded_ring_has_nodes_that_do_not_overlap(dash_duo, n):
    """The 40-agent ring's 38 px nodes overlapped (their centres are 20 px apart on the
    circle) and their labels could not be read, in both modes. The nodes now shrink with
    the room between agents: no two overlap, in normal and in presentation mode; the
    40-ring keeps its labels (about 8 px), the 200-ring is drawn as dots without labels,
    and neither writes the links' weights over its nodes."""
    br = dash_duo
    _open(br, f"rule=thm5&gamma=0.9&graph=ring%3A{n}", cyto=True)
    for mode in ("normal", "presenting"):
        if mode == "presenting":
            br.find_element(f"#{ids.PRESENT_BTN}").click()
            br.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
            wait_until(lambda: br.driver.execute_script(
                "var c = document.getElementById('cyto'); var cy = (c._cyreg || c.firstElementChild._cyreg).cy;"
                "return cy.__etcBig === true;"), timeout=10, what="the drawing sized")
        got = br.driver.execute_script(_NODES)
        boxes = got["boxes"]
        assert len(boxes) == n
        hits = _circle_overlaps(got["circles"])
        assert not hits, (mode, n, hits[:5], got["circles"][:3])
        inside = all(b[0] >= -1 and b[1] >= -1 and b[2] <= got["w"] + 1 and b[3] <= got["h"] + 1
                     for b in boxes)
        assert inside, (mode, got["w"], got["h"])
        shown = [px >= got["minLabel"] for px in got["label"]]
        assert all(shown) if n == 40 else not any(shown), (mode, got["label"][:3], got["minLabel"])
        assert set(got["edgeLabel"]) == {""}, (mode, got["edgeLabel"][:3])
