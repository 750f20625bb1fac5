"""Issue 17, "projector type": presentation mode gives the plots the room the screen has,
labels a crowded drawing at 18 px, and its small controls say what they apply to.

Measured in headless Chromium (no GPU) on share links of the lesson's three graphs, at a
projector's 1366×768 and at 1920×1080, unscrolled:

* the Simulate tab's two plots: each figure at least half the viewport's height and wholly
  inside it, with the statistics beside them (they were 326 px high at 1366×768, plot areas
  about 120-150 px, the statistics running below the fold);
* the Sweep tab's plots and their γ axis inside the viewport (half of them were below it);
* a 40- and a 200-agent ring's labels: 18 px on screen, none over another label or a node,
  inside the canvas (the 40-ring's were 8 px);
* the preset's size box: the loaded graph's size, disabled with a note where the preset
  has no size (it said 6 on every graph);
* the per-agent parameter boxes: their placeholder and a typed value not cut (they cut
  "(0, 4.15279) · 2.076").
"""

from __future__ import annotations

import time

import pytest

from app import ids
from browser_page import set_input, wait_until
from test_lesson_rest_browser import _circle_overlaps, _open, _overlap, small_sweep_done

pytestmark = pytest.mark.browser

LINKS = {
    "example1": "rule=thm5&gamma=0.9&graph=example1",
    "example2-seyboth": "rule=seyboth&graph=example2&ties=simultaneous",
    "ring40": "rule=thm5&gamma=0.9&graph=ring%3A40",
}
SIZES = [(1366, 768), (1920, 1080)]


def _present(br):
    br.find_element(f"#{ids.PRESENT_BTN}").click()
    br.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
    br.driver.execute_script("window.scrollTo(0, 0)")


def _settled(br, script, ready, timeout=20):
    """``script``'s value once ``ready(value)`` and two readings 0.4 s apart agree."""
    last, end = None, time.time() + timeout
    while time.time() < end:
        got = br.driver.execute_script(script)
        if ready(got) and got == last:
            return got
        last = got
        time.sleep(0.4)
    raise AssertionError(f"not settled: {last}")


def _tab(br, label):
    from selenium.webdriver.common.by import By

    br.driver.find_element(
        By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                  f" and normalize-space(.)='{label}']").click()


# ------------------------------------------------------------------ the Simulate plots
_SIMULATE = """function box(e) { if (!e) { return null; } var r = e.getBoundingClientRect();
      return [r.left, r.top, r.right, r.bottom]; }
    var out = {vh: innerHeight, vw: innerWidth, scroll: scrollY,
               stats: box(document.getElementById('stats-cell'))};
    ['fig-traj', 'fig-lyap'].forEach(function (id) {
      var p = document.querySelector('#' + id + ' .js-plotly-plot');
      out[id] = p && {fig: box(p.querySelector('.main-svg')), plot: box(p.querySelector('.nsewdrag')),
                      font: p.layout.font && p.layout.font.size};
    });
    return out;"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
@pytest.mark.parametrize("graph", list(LINKS))
def test_presenting_the_simulate_plots_take_the_screens_height(dash_duo, graph, size):
    """Presenting, the Simulate tab's plots were the normal layout's height (326 px at
    1366×768, 42 % of it) less the legends' rows: plot areas of 120-150 px. Now each
    figure is at least half the viewport's height, wholly inside it (unscrolled), its plot
    area at least a quarter of it, and the statistics beside the plots end inside it too."""
    br = dash_duo
    _open(br, LINKS[graph], size=size)
    _present(br)
    got = _settled(br, _SIMULATE, lambda g: all(g[f] and g[f]["font"] == 18
                                                for f in ("fig-traj", "fig-lyap")))
    vh, vw = got["vh"], got["vw"]
    assert (vw, vh) == size and got["scroll"] == 0, got
    for fig in ("fig-traj", "fig-lyap"):
        f, p = got[fig]["fig"], got[fig]["plot"]
        assert f[1] >= 0 and f[3] <= vh + 0.5 and f[0] >= 0 and f[2] <= vw + 0.5, (fig, f, vh)
        assert f[3] - f[1] >= 0.5 * vh, (fig, f[3] - f[1], vh)
        assert p[3] - p[1] >= 0.25 * vh, (fig, p[3] - p[1], vh)
    s = got["stats"]
    assert s[1] >= 0 and s[3] <= vh + 0.5, ("statistics", s, vh)
    assert s[0] >= got["fig-lyap"]["fig"][2] - 0.5, ("statistics beside the plots", s)


# ------------------------------------------------------------------ the Sweep plots
_SWEEP = """function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    function all(s) { return Array.from(document.querySelectorAll('#fig-sweep ' + s)).filter(function (e) {
      return e.getBoundingClientRect().width > 0; }).map(box); }
    var p = document.querySelector('#fig-sweep .js-plotly-plot');
    return {font: p && p.layout.font && p.layout.font.size, plots: all('.nsewdrag'),
            xtitle: all('.xtitle, .x2title, .x3title'), ticks: all('.xtick text, .x2tick text, .x3tick text'),
            svg: p && box(p.querySelector('.main-svg')), vh: innerHeight, scroll: scrollY};"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
def test_presenting_the_sweep_plots_are_in_view(dash_duo, size):
    """At 1366×768 the Sweep figure (380 px high, starting 460 px down) ended below the
    fold: the plots' lower half and their γ axis were not on screen. Presenting, the
    figure now takes the height left under its form: all three plot areas, their γ tick
    labels and axis titles lie inside the viewport, unscrolled, each plot area at least
    a quarter of the viewport high."""
    br = dash_duo
    _open(br, LINKS["example1"], size=size)
    small_sweep_done(br)   # before presenting: presentation mode hides the "done" of a good run
    _present(br)
    got = _settled(br, _SWEEP, lambda g: g["font"] == 18 and len(g["plots"]) == 3)
    vh = got["vh"]
    assert got["scroll"] == 0, got
    for kind in ("plots", "xtitle", "ticks"):
        assert got[kind], (kind, got)
        for b in got[kind]:
            assert b[1] >= 0 and b[3] <= vh + 0.5, (kind, b, vh)
    for b in got["plots"]:
        assert b[3] - b[1] >= 0.25 * vh, (b, vh)


# ------------------------------------------------------------------ a crowded drawing's labels
_LABELS = """var c = document.getElementById('cyto');
    var cy = (c._cyreg || c.firstElementChild._cyreg).cy, z = cy.zoom();
    var drawn = cy.nodes().filter(function (n) {
      return n.style('label') !== '' && parseFloat(n.style('text-opacity')) > 0
             && parseFloat(n.style('font-size')) * z >= parseFloat(n.style('min-zoomed-font-size')); });
    return {n: cy.nodes().length, w: c.clientWidth, h: c.clientHeight,
            px: drawn.map(function (n) { return parseFloat(n.style('font-size')) * z; }),
            boxes: drawn.map(function (n) {
              var b = n.renderedBoundingBox({includeNodes: false, includeEdges: false,
                                             includeLabels: true, includeOverlays: false});
              return [b.x1, b.y1, b.x2, b.y2]; }),
            circles: cy.nodes().map(function (n) {
              var p = n.renderedPosition(); return [p.x, p.y, n.renderedOuterWidth() / 2]; })};"""


def _hits_circle(box, circle):
    """Does the label ``box`` meet the round node ``circle`` (x, y, r)?"""
    x, y, r = circle
    nx, ny = min(max(x, box[0]), box[2]), min(max(y, box[1]), box[3])
    return (nx - x) ** 2 + (ny - y) ** 2 < r * r - 0.01


@pytest.mark.parametrize("n", [40, 200])
def test_presenting_a_crowded_ring_labels_at_18_px_where_they_fit(dash_duo, n):
    """The 40-agent ring's labels were about 8 px in presentation mode (inside 15 px nodes,
    20 px apart on the circle; 40 labels at 18 px do not fit on that circle: at 18 px a
    two-digit label is 21 px wide and about 19 high, more than the room between two
    agents). Presenting, every label drawn is at least 18 px on screen, outside the nodes,
    clear of every other label and every node, inside the canvas; at least one agent in
    five is labelled on the 40-ring (2, 4, ..., 40), ten on the 200-ring (20, 40, ..., 200)."""
    br = dash_duo
    _open(br, f"rule=thm5&gamma=0.9&graph=ring%3A{n}", cyto=True)
    _present(br)
    got = _settled(br, _LABELS, lambda g: g["px"] and min(g["px"]) >= 18)
    assert got["n"] == n
    assert len(got["px"]) >= min(n // 5, 10) and min(got["px"]) >= 18, (len(got["px"]), got["px"][:3])
    boxes = got["boxes"]
    for i, b in enumerate(boxes):
        assert b[0] >= 0 and b[1] >= 0 and b[2] <= got["w"] and b[3] <= got["h"], (b, got["w"])
        assert not any(_overlap(b, o, slack=0) for o in boxes[i + 1:]), (i, b)
        assert not any(_hits_circle(b, c) for c in got["circles"]), (i, b)
    assert not _circle_overlaps(got["circles"])


# ------------------------------------------------------------------ the size box
_PRESET = """var n = document.getElementById('preset-n'), s = document.getElementById('preset-seed'),
        w = document.getElementById('preset-why');
    return {n: n.value, n_off: n.disabled, seed_off: s.disabled, note: w.textContent, why: w.title,
            preset: document.getElementById('preset').textContent};"""


@pytest.mark.parametrize("graph, want", [
    ("ring40", {"n": "40", "n_off": False, "seed_off": True, "preset": "Directed ring"}),
    ("example2-seyboth", {"n": "7", "n_off": True, "seed_off": True, "preset": "Example 2"}),
])
def test_the_size_box_shows_the_loaded_graphs_size(dash_duo, graph, want):
    """The preset's size box said 6 on a ring:40 link ("Custom graph") and on Example 2
    (7 agents), and stayed enabled where it did nothing. It now shows the loaded graph's
    size; on a paper example it is disabled (and the seed with it; on a ring, the seed),
    with "not used" beside them and the reason on hover."""
    br = dash_duo
    _open(br, LINKS[graph])
    got = _settled(br, _PRESET, lambda g: g["n"] == want["n"])
    assert got["preset"].startswith(want["preset"]), got
    assert (got["n_off"], got["seed_off"]) == (want["n_off"], want["seed_off"]), got
    assert "not used" in got["note"] and got["why"], got
    if not want["n_off"]:                    # Load with that size: the same ring again
        br.find_element(f"#{ids.PRESET_LOAD}").click()
        br.wait_for_contains_text(f"#{ids.PRESET_MSG}", f"{want['n']} agents", timeout=20)


# ------------------------------------------------------------------ the per-agent boxes
_BOXES = """var c = document.createElement('canvas').getContext('2d');
    return Array.from(document.querySelectorAll('#dist-row input')).filter(function (i) {
      return i.getClientRects().length > 0; }).map(function (i) {
      var s = getComputedStyle(i);
      c.font = s.fontStyle + ' ' + s.fontWeight + ' ' + s.fontSize + ' ' + s.fontFamily;
      return {id: i.id, placeholder: i.placeholder, text: c.measureText(i.placeholder).width,
              room: i.clientWidth - parseFloat(s.paddingLeft) - parseFloat(s.paddingRight),
              scroll: i.scrollWidth, client: i.clientWidth, font: parseFloat(s.fontSize)}; });"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
def test_the_per_agent_boxes_show_their_whole_placeholder(dash_duo, size):
    """Example 2 under seyboth: the parameter boxes (8.5em) cut their placeholders, the
    admissible range and the default ("(0, 4.15279) · 2.076" showed "(0, 4.152"). In both
    modes each box's placeholder, measured at the box's own font, fits inside its content
    box, and a long typed value is not scrolled (scrollWidth <= clientWidth)."""
    br = dash_duo
    _open(br, LINKS["example2-seyboth"], size=size)
    for mode in ("normal", "presenting"):
        if mode == "presenting":
            _present(br)
        got = _settled(br, _BOXES, lambda g: len(g) >= 4 and all(b["placeholder"] for b in g)
                       and (mode == "normal" or min(b["font"] for b in g) >= 16))
        for b in got:
            assert b["text"] <= b["room"] + 0.5, (mode, b)
    set_input(br, "#dist-c0", "0.000123456789012345", enter=False)
    got = wait_until(lambda: [b for b in br.driver.execute_script(_BOXES) if b["id"] == "dist-c0"
                              and b["scroll"] <= b["client"]], timeout=5, what="the box widened")
    assert got[0]["scroll"] <= got[0]["client"], got


# ------------------------------------------------------------------ the stepped instant
_STEP = """function box(e) { if (!e) { return null; } var r = e.getBoundingClientRect();
      return [r.left, r.top, r.right, r.bottom]; }
    var head = document.querySelector('#event-panel .event-head');
    return {vh: innerHeight, scroll: scrollY, head: box(head), text: head && head.innerText,
            font: head && parseFloat(getComputedStyle(head).fontSize),
            figs: ['fig-traj', 'fig-lyap'].map(function (id) {
              return box(document.querySelector('#' + id + ' .main-svg')); })};"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
@pytest.mark.parametrize("graph", ["example1", "example2-seyboth"])
def test_presenting_the_stepped_instant_is_in_view_in_projector_type(dash_duo, graph, size):
    """Issue 17, trap 7: "the event-step panel sits below the fold in small type" (its
    headline was 12 px, 646 px down a 625 px viewport). Presenting, a step's headline (which
    instant of how many, its time, the equation) is a bar at the foot of the screen, at 18 px,
    and the plots end above it, unscrolled."""
    from selenium.webdriver.common.by import By

    br = dash_duo
    _open(br, LINKS[graph], size=size)
    _present(br)
    _settled(br, _SIMULATE, lambda g: all(g[f] and g[f]["font"] == 18 for f in ("fig-traj", "fig-lyap")))
    br.driver.find_element(By.ID, ids.EVENT_NEXT).click()
    word = "broadcast " if "seyboth" in graph else "instant "
    got = _settled(br, _STEP, lambda g: bool(g["head"]) and (g["text"] or "").startswith(word)
                   and all(g["figs"]))
    vh, head = got["vh"], got["head"]
    assert got["scroll"] == 0, got
    assert head[1] >= 0 and head[3] <= vh + 0.5, ("the step's headline in view", head, vh)
    assert got["font"] >= 18, got
    for fig in got["figs"]:
        assert fig[3] <= head[1] + 0.5, ("a plot under the step's bar", fig, head)


# ------------------------------------------------------------------ the Compare figure
_COMPARE = """function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    function all(s) { return Array.from(document.querySelectorAll('#fig-compare ' + s)).filter(function (e) {
      return e.getBoundingClientRect().width > 0; }); }
    function px(e) { return parseFloat(getComputedStyle(e).fontSize); }
    var p = document.querySelector('#fig-compare .js-plotly-plot'), t = p && p.querySelector('.gtitle');
    var sub = p && p.querySelector('.gtitle-subtitle');
    return {font: p && p.layout.font && p.layout.font.size, vh: innerHeight, scroll: scrollY,
            sub: sub && box(sub), subText: sub && sub.textContent,
            svg: p && box(p.querySelector('.main-svg')), plots: all('.nsewdrag').map(box),
            title: t && box(t), titlePx: t && px(t),
            panels: all('.annotation-text').map(function (e) { return {box: box(e), px: px(e)}; }),
            ticks: all('.xtick text, .ytick text').map(function (e) { return {box: box(e), px: px(e)}; }),
            legend: all('.legend .bg').map(box)};"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
def test_presenting_the_whole_comparison_is_on_the_screen(dash_duo, size):
    """Example 1's Compare tab with the page's five rules (two rows of panels): presenting
    at 1366×768 the figure kept its own 752 px from 257 px down, its second row below the
    fold (bottom at 1009 px of 768); at 1920×1080 it ended 70 px short of the screen's foot.
    Now, unscrolled, the whole figure (every panel, its title, the panel titles, the tick
    labels, the legend) is inside the viewport and reaches within 40 px of its bottom edge;
    the title is at least 22 px, the ticks 18 px, no panel title is cut or on a plot area."""
    from test_compare_layout_browser import _wait_rows

    br = dash_duo
    _open(br, LINKS["example1"], size=size)
    _tab(br, "Compare rules")
    br.find_element(f"#{ids.COMPARE_RUN}").click()
    _wait_rows(br, ("thm5", "cor3", "thm6", "thm9", "continuous"))
    _present(br)
    got = _settled(br, _COMPARE, lambda g: g["font"] == 18 and len(g["plots"]) == 5)
    vh, svg = got["vh"], got["svg"]
    assert got["scroll"] == 0, got
    assert svg[1] >= 0 and svg[3] <= vh + 0.5, ("the figure's bottom below the fold", svg, vh)
    assert svg[3] >= vh - 40, ("the figure short of the screen's foot", svg, vh)
    inside = lambda b: b[0] >= svg[0] - 0.5 and b[2] <= svg[2] + 0.5 and b[1] >= svg[1] - 0.5 \
        and b[3] <= svg[3] + 0.5  # noqa: E731
    assert got["title"] and inside(got["title"]) and got["titlePx"] >= 22, got["title"]
    assert len(got["panels"]) >= 5
    for a in got["panels"]:
        assert inside(a["box"]) and a["px"] >= 18, a
        assert not any(_overlap(a["box"], p) for p in got["plots"]), (a, got["plots"])
    for t in got["ticks"]:
        assert inside(t["box"]) and t["px"] >= 18, t
    assert got["legend"] and all(inside(b) for b in got["legend"]), got["legend"]
    for b in got["plots"]:
        assert b[3] - b[1] >= 100, ("a panel too flat to read", b)


def test_presenting_the_40_ring_comparison_names_what_it_draws_without_a_legend(dash_duo):
    """The 40-ring's Compare tab, presenting at 1366×768: a legend of its 24 drawn agents
    took six rows and left the panels about 95 px high, and the title, with "(24 of 40
    agents drawn, evenly chosen)" in it, ran past the figure's right edge. Now there is no
    legend beyond 12 agents, what is drawn is a subtitle line of its own, and the title,
    the subtitle and every panel are inside the figure."""
    from test_compare_layout_browser import _wait_rows

    br = dash_duo
    _open(br, LINKS["ring40"], size=SIZES[0])
    _tab(br, "Compare rules")
    br.find_element(f"#{ids.COMPARE_RUN}").click()
    _wait_rows(br, ("thm5", "cor3", "thm6", "thm9", "continuous"))
    _present(br)
    got = _settled(br, _COMPARE, lambda g: g["font"] == 18 and len(g["plots"]) == 5)
    svg = got["svg"]
    inside = lambda b: b[0] >= svg[0] - 0.5 and b[2] <= svg[2] + 0.5 and b[1] >= svg[1] - 0.5 \
        and b[3] <= svg[3] + 0.5  # noqa: E731
    assert got["legend"] == [], got["legend"]
    assert got["title"] and inside(got["title"]) and got["titlePx"] >= 22, got["title"]
    assert got["sub"] and inside(got["sub"]), got["sub"]
    assert "24 of 40 agents drawn" in got["subText"] and "hover" in got["subText"], got["subText"]
    assert not _overlap(got["sub"], got["title"]), (got["sub"], got["title"])
    for a in got["panels"]:
        assert inside(a["box"]) and not _overlap(a["box"], got["sub"]), a
    for b in got["plots"]:
        assert inside(b) and b[3] - b[1] >= 150, ("a panel too flat to read", b)


# ------------------------------------------------------------------ V(t)'s width, the statistics' lines
_WIDTHS = """function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    function lines(cell) {             /* the distinct line tops of a cell's text */
      var tops = [], w = 0, walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
      while (walk.nextNode()) {
        if (!walk.currentNode.textContent.trim()) { continue; }
        var r = document.createRange(); r.selectNodeContents(walk.currentNode);
        Array.from(r.getClientRects()).forEach(function (b) {
          if (b.width > 0 && !tops.some(function (t) { return Math.abs(t - b.top) < 4; })) { tops.push(b.top); }
          w += b.width; });
      }
      return {tops: tops, width: w};
    }
    var p = document.querySelector('#fig-lyap .js-plotly-plot'), table = document.querySelector('#stats table');
    var cell = document.getElementById('stats-cell');
    return {font: p && p.layout.font && p.layout.font.size, ytitle: !!(p && p.querySelector('.ytitle')),
            fig: p && box(p.querySelector('.main-svg')), plot: p && box(p.querySelector('.nsewdrag')),
            bg: p && p.querySelector('.bglayer rect') && box(p.querySelector('.bglayer rect')),
            column: table && table.getBoundingClientRect().width,
            rows: Array.from(document.querySelectorAll('#stats tr')).filter(function (r) {
              return r.querySelector('td'); }).map(function (r) {
              var tds = r.querySelectorAll('td'), a = lines(tds[0]), b = lines(tds[1]);
              return {text: r.innerText.replace(/\\s+/g, ' '), label: a.tops.length, value: b.tops.length,
                      one: a.tops.length === 1 && b.tops.length === 1 && Math.abs(a.tops[0] - b.tops[0]) < 4,
                      need: a.width + b.width, px: parseFloat(getComputedStyle(tds[0]).fontSize)}; })};"""


@pytest.mark.parametrize("size", SIZES, ids=["1366x768", "1920x1080"])
@pytest.mark.parametrize("graph", list(LINKS))
def test_presenting_v_has_room_and_each_statistic_is_one_line(dash_duo, graph, size):
    """Presenting, V(t)'s plot area was 53-59 % of its figure's width at 1366×768 (a 288 px
    figure: 18 px tick labels, the rotated axis title, a 330 px monospace statistics table
    beside it whose labels and values wrapped: "instants (t = 0 included)" on two lines).
    Now V(t)'s plot area (its .nsewdrag and .bglayer rects) is at least 70 % of the figure's
    width, the statistics are at least 18 px, and each statistic (label and value) is on one
    line; a row takes two only where its label and value side by side are wider than the
    column (a per-agent run's longest rows at 1366 px), and then each of them is whole on
    its line. Leaving, V(t)'s axis title comes back."""
    br = dash_duo
    _open(br, LINKS[graph], size=size)
    _present(br)
    got = _settled(br, _WIDTHS, lambda g: g["font"] == 18 and len(g["rows"]) >= 8)
    fig, plot, bg = got["fig"], got["plot"], got["bg"]
    width = fig[2] - fig[0]
    for area in (plot, bg) if bg else (plot,):   # plotly draws .bglayer's rect for a coloured plot_bgcolor
        assert area[2] - area[0] >= 0.70 * width, (graph, area, fig, (area[2] - area[0]) / width)
    for r in got["rows"]:
        assert r["px"] >= 18, r
        assert r["label"] == 1 and r["value"] == 1, ("a label or value broken over lines", r)
        if not r["one"]:
            assert r["need"] + 12 > got["column"], ("a row on two lines that fits on one", r, got["column"])
    if graph != "example2-seyboth":
        assert all(r["one"] for r in got["rows"]), [r for r in got["rows"] if not r["one"]]
    br.find_element(f"#{ids.PRESENT_BTN}").click()
    br.wait_for_class_to_equal(f"#{ids.PAGE}", "page", timeout=5)
    _settled(br, _WIDTHS, lambda g: g["font"] != 18 and g["ytitle"])
