"""Issue 17 ("A lesson without traps"), the rest of the gallery's "still wrong" list,
measured in headless Chromium: the 40- and 200-agent drawings, the share link of a paper
example, ...
"""

from __future__ import annotations

import time

import pytest

from app import ids
from browser_page import start_dashboard, wait_until

pytestmark = pytest.mark.browser


def _viewport(br, w=1366, h=768):
    br.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": w, "height": h, "deviceScaleFactor": 1, "mobile": False})


def small_sweep_done(br):
    """On the open page: the Sweep tab, a 3 γ (0.3-0.9) × 5 runs sweep started, and its
    message saying "done" (the presentation tests measure the Sweep tab after it)."""
    from selenium.webdriver.common.by import By

    from test_sweep_browser import _type

    br.driver.find_element(
        By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                  " and normalize-space(.)='Sweep']").click()
    br.wait_for_element(f"#{ids.SWEEP_START}", timeout=10)
    for cid, v in ((ids.SWEEP_GMIN, 0.3), (ids.SWEEP_GMAX, 0.9), (ids.SWEEP_STEPS, 3),
                   (ids.SWEEP_RUNS, 5)):
        _type(br, cid, v)
    br.find_element(f"#{ids.SWEEP_START}").click()
    br.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)


def _open(br, query, *, cyto=False, size=(1366, 768)):
    """The page at ``/?query`` (a share link) with its first run drawn."""
    _viewport(br, *size)
    start_dashboard(br, "/?" + query, first_run=False, cyto=cyto)
    wait_until(lambda: "restored from the link" in br.find_element(f"#{ids.SHARE_MSG}").text,
               timeout=30, what="the link restored")
    # and its run drawn: the statistics there and nothing loading in two readings in a row
    idle = """return document.querySelectorAll('#stats td').length > 4 &&
              !document.querySelector('[data-dash-is-loading="true"]');"""
    wait_until(lambda: br.driver.execute_script(idle) and (time.sleep(0.3) or True)
               and br.driver.execute_script(idle), timeout=60, what="the link's run")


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
    the room between agents: no two overlap, in normal and in presentation mode; in normal
    mode the 40-ring keeps its labels (about 8 px), the 200-ring is drawn as dots without labels,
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
        if mode == "normal":   # presenting: 18 px labels outside the nodes where they fit
            # (tests/browser/test_presentation_room_browser.py)
            assert all(shown) if n == 40 else not any(shown), (mode, got["label"][:3], got["minLabel"])
        assert set(got["edgeLabel"]) == {""}, (mode, got["edgeLabel"][:3])


# ------------------------------------------------------------------ 4. a link without x0
def _paper_run(graph, rule, **kw):
    """The CLI's run of ``graph`` under ``rule`` from the paper's x(0), given as ``--x0``
    (without ``--x0`` the CLI draws seed 0's, README)."""
    import contextlib
    import io
    import json

    from consensus.cli.commands import main
    from consensus.network.presets import EXAMPLE1_X0, EXAMPLE2_X0

    x0 = {"example1": EXAMPLE1_X0, "example2": EXAMPLE2_X0}[graph]
    argv = ["simulate", "--graph", graph, "--rule", rule, "--json",
            "--x0=" + ",".join(repr(v) for v in x0)]
    for k, v in kw.items():
        argv += [f"--{k.replace('_', '-')}", str(v)]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    return json.loads(out.getvalue())


@pytest.mark.parametrize("query, graph, rule", [
    ("rule=thm5&gamma=0.9&graph=example1", "example1", "thm5"),
    ("rule=thm7&gamma=0.9&graph=example2", "example2", "thm7"),
])
def test_a_link_without_x0_opens_a_paper_example_with_the_papers_x0(dash_duo, query, graph, rule):
    """A share link without x0 or seed opened in x(0) "edit" mode with seed 0's values, also
    on Examples 1 and 2; a teacher sharing "Example 1" means the paper's x(0). It now opens
    in "paper" mode, and the run is the CLI's from the paper's x(0), to the printed digit."""
    from consensus.network.presets import EXAMPLE1_X0, EXAMPLE2_X0

    br = dash_duo
    _open(br, query)
    radio = lambda: [i.get_attribute("value") for i in br.find_elements(f"#{ids.X0_MODE} input")
                     if i.is_selected()]  # noqa: E731
    wait_until(lambda: radio() == ["paper"], timeout=15, what="x(0) mode 'paper'")
    want = {"example1": EXAMPLE1_X0, "example2": EXAMPLE2_X0}[graph]
    text = br.find_element(f"#{ids.X0_TEXT}").get_attribute("value")
    assert [float(v) for v in text.split(",")] == list(want), text
    t_end = br.find_element(f"#{ids.T_END}").get_attribute("value")
    tol = br.find_element(f"#{ids.TOL}").get_attribute("value")
    cli = _paper_run(graph, rule, gamma=0.9, t_end=t_end, tol=tol)
    want = {"instants (t = 0 included)": str(cli["n_events"]), "T1": f"{cli['T1']:.4f}",
            "consensus value ν": f"{cli['consensus_value']:.4f}",
            "min interval": f"{cli['min_interval']:.4f}", "max interval": f"{cli['max_interval']:.4f}"}
    seen = []
    wait_until(lambda: seen.append(_stats(br)) or all(seen[-1].get(k) == v for k, v in want.items()),
               timeout=20, what="the paper-x(0) run's statistics")
    assert seen[-1]["status"] == cli["status"], (seen[-1], cli["status"])

def test_a_link_with_a_seed_or_on_another_graph_keeps_its_values(dash_duo):
    """What a link with a seed says stays exact (seed 0's draw, "random"); without x0
    on a graph other than the paper's, it is seed 0's draw typed in ("edit"), as before."""
    br = dash_duo
    _open(br, "rule=thm5&gamma=0.9&graph=example1&seed=0")
    radio = lambda: [i.get_attribute("value") for i in br.find_elements(f"#{ids.X0_MODE} input")
                     if i.is_selected()]  # noqa: E731
    wait_until(lambda: radio() == ["random"], timeout=15, what="x(0) mode 'random'")
    assert br.find_element(f"#{ids.X0_SEED}").get_attribute("value") == "0"


# ------------------------------------------------------------------ 5. the disagreement plot
_DISAGREE = """var p = Array.from(document.querySelectorAll('.js-plotly-plot')).filter(function (e) {
      var t = e.querySelector('.gtitle'); return t && t.textContent.indexOf('Disagreement') === 0; })[0];
    if (!p) { return null; }
    function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    var t1 = Array.from(p.querySelectorAll('.annotation-text')).filter(function (e) {
      return e.textContent === 'T1'; });
    return {title: box(p.querySelector('.gtitle')), t1: t1.map(box),
            plot: box(p.querySelector('.nsewdrag')), fig: box(p)};"""


def _overlap(a, b, slack=0.5):
    return (min(a[2], b[2]) - max(a[0], b[0]) > slack) and (min(a[3], b[3]) - max(a[1], b[1]) > slack)


@pytest.mark.parametrize("size, presenting", [((1366, 768), False), ((1920, 1080), False),
                                              ((1366, 768), True)])
def test_the_disagreement_subtitle_is_clear_of_the_t1_label(dash_duo, size, presenting):
    """The disagreement plot's subtitle ("c = ξᵀx(0); a per-agent rule has no V") ran under
    the T1 label at its right end (the run ends at T1: the label sat on the plot's top right
    corner, where the subtitle ends), and at the projector's 22 px the title was wider than
    its figure. Their boxes are apart, and both are inside the figure."""
    br = dash_duo
    _open(br, "rule=seyboth&graph=example2&ties=simultaneous", size=size)
    if presenting:
        br.find_element(f"#{ids.PRESENT_BTN}").click()
        br.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
        wait_until(lambda: br.driver.execute_script(
            "return Array.from(document.querySelectorAll('.js-plotly-plot')).every(function (e) {"
            " return e.layout && e.layout.font && e.layout.font.size === 18; })"), timeout=10,
            what="presentation fonts")
    time.sleep(1.0)                                       # plots settle to their cells
    got = wait_until(lambda: (lambda g: g if g and g["t1"] else None)(
        br.driver.execute_script(_DISAGREE)), timeout=20, what="the disagreement plot with T1")
    (t1,) = got["t1"]
    assert not _overlap(got["title"], t1), got
    fig = got["fig"]
    for b in (got["title"], t1):
        assert b[0] >= fig[0] - 0.5 and b[2] <= fig[2] + 0.5 and b[1] >= fig[1] - 0.5, got


# ------------------------------------------------------------------ 2. legends in presentation
_LEGENDS = """function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    return arguments[0].map(function (id) {
      var p = document.querySelector('#' + id + ' .js-plotly-plot');
      var bg = p && p.querySelector('.legend .bg');
      return {id: id, fig: p && box(p.querySelector('.main-svg')), plot: p && box(p.querySelector('.nsewdrag')),
              legend: bg ? box(bg) : null, title: p && p.querySelector('.gtitle') ? box(p.querySelector('.gtitle')) : null,
              xtitle: p && p.querySelector('.xtitle') ? box(p.querySelector('.xtitle')) : null,
              font: p && p.layout.font && p.layout.font.size};
    });"""


def _plots_settled(br, figs, font):
    """The plots ``figs`` measured when their layout font is ``font`` (None: normal) and two
    readings 0.3 s apart agree (plotly redraws after the resize)."""
    last = None
    end = time.time() + 20
    while time.time() < end:
        got = br.driver.execute_script(_LEGENDS, list(figs))
        if all(g["fig"] and g["font"] == font for g in got) and got == last:
            return got
        last = got
        time.sleep(0.3)
    raise AssertionError(f"plots not settled: {last}")


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080)])
def test_presentation_legends_leave_the_plot_area_alone(dash_duo, size):
    """Presentation mode on the 40-agent ring: the band plot's legend (one entry per SCC band)
    took half the States plot's width at the projector's type, and V(t)'s legend sat on the
    curve's start. The legends now lie below the plots, horizontal: the States plot area is at
    least 60 % of its figure's width (V(t)'s, 52 % at 1366x768, is narrowed by its 18 px
    tick labels, not by its legend), and no legend box meets a plot area, title or axis
    title."""
    br = dash_duo
    _open(br, "rule=thm5&gamma=0.9&graph=ring%3A40", size=size)
    figs = (ids.FIG_TRAJ, ids.FIG_LYAP)
    normal = _plots_settled(br, figs, None)
    br.find_element(f"#{ids.PRESENT_BTN}").click()
    br.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
    for p in _plots_settled(br, figs, 18):
        width = (p["plot"][2] - p["plot"][0]) / (p["fig"][2] - p["fig"][0])
        assert width >= (0.6 if p["id"] == ids.FIG_TRAJ else 0.5), (p, width)
        assert p["legend"], p
        for other in ("plot", "title", "xtitle"):
            assert not p[other] or not _overlap(p["legend"], p[other]), (other, p)
        assert p["fig"][0] - 0.5 <= p["legend"][0] and p["legend"][2] <= p["fig"][2] + 0.5, p
        assert p["legend"][3] <= p["fig"][3] + 0.5, p
    br.find_element(f"#{ids.PRESENT_BTN}").click()                    # back: as it was
    br.wait_for_class_to_equal(f"#{ids.PAGE}", "page", timeout=5)
    back = _plots_settled(br, figs, None)
    assert [b["legend"] for b in back] == [n["legend"] for n in normal], (back, normal)


# ------------------------------------------------------------------ 3. the Sweep tab presenting
_SWEEP = """function px(e) { return parseFloat(getComputedStyle(e).fontSize); }
    function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    function all(s) { return Array.from(document.querySelectorAll('#fig-sweep ' + s)).filter(function (e) {
      return e.getBoundingClientRect().width > 0; }); }
    var p = document.querySelector('#fig-sweep .js-plotly-plot');
    return {font: p && p.layout.font && p.layout.font.size,
            title: all('.gtitle').map(px), panels: all('.annotation-text').map(px),
            ticks: all('.xtick text, .ytick text').map(px), legend: all('.legendtext').map(px),
            legendBox: all('.legend .bg').map(box), gtitle: all('.gtitle').map(box),
            panelBox: all('.annotation').map(box), plots: all('.nsewdrag').map(box),
            xtitle: all('.xtitle, .x2title, .x3title').map(box), svg: box(p.querySelector('.main-svg')),
            vh: innerHeight, scroll: scrollY};"""


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080)])
def test_the_sweep_tab_in_presentation_mode(dash_duo, size):
    """The Sweep tab kept 12 px panel titles in presentation mode (the target: 22 px titles,
    18 px ticks and legends), and its legend, at the figure's bottom, was below the fold at
    1366x768. Measured after a 3 γ x 5 runs sweep: the sizes, and the legend inside the
    viewport (unscrolled), clear of the titles, panel titles and plots."""
    br = dash_duo
    _open(br, "rule=thm5&gamma=0.9&graph=example1", size=size)
    small_sweep_done(br)
    br.find_element(f"#{ids.PRESENT_BTN}").click()
    br.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
    br.driver.execute_script("window.scrollTo(0, 0)")
    last, end = None, time.time() + 20
    while time.time() < end:                     # settled: two equal readings at 18 px
        got = br.driver.execute_script(_SWEEP)
        if got["font"] == 18 and got == last:
            break
        last = got
        time.sleep(0.4)
    assert got["font"] == 18, got
    assert min(got["title"]) >= 22 and min(got["panels"]) >= 22, got
    assert min(got["ticks"]) >= 18 and min(got["legend"]) >= 18, got
    (legend,) = got["legendBox"]
    assert got["scroll"] == 0 and legend[3] <= got["vh"] + 0.5, (legend, got["vh"])
    svg = got["svg"]
    assert svg[0] - 0.5 <= legend[0] and legend[2] <= svg[2] + 0.5 and svg[1] - 0.5 <= legend[1], got
    for kind in ("gtitle", "panelBox", "plots", "xtitle"):
        for other in got[kind]:
            assert not _overlap(legend, other), (kind, legend, other)
    for panel in got["panelBox"]:                # panel titles inside the figure, clear of the title
        assert svg[0] - 0.5 <= panel[0] and panel[2] <= svg[2] + 0.5, (panel, svg)
        for t in got["gtitle"]:
            assert not _overlap(panel, t), (panel, t)


# ------------------------------------------------------------------ 7. the γ slider's drag
def drag_gamma_and_hold(br):
    """A quick drag of the γ slider to the left (eight moves of 12 px), the mouse button
    still held afterwards: ``ActionChains(br.driver).release().perform()`` lets it go."""
    from selenium.webdriver import ActionChains

    handle = br.find_element(f"#{ids.GAMMA_SLIDER} [role='slider']")
    chain = ActionChains(br.driver, duration=30).click_and_hold(handle)
    for _ in range(8):
        chain.move_by_offset(-12, 0)
    chain.perform()


_SLIDER = """var s = document.querySelector('#gamma-slider [role="slider"]');
    return {now: s && parseFloat(s.getAttribute('aria-valuenow')),
            field: document.getElementById('gamma-input').value};"""


_OVERLAP = """var e = performance.getEntriesByType('resource').filter(function (r) {
      return r.name.indexOf('_dash-update-component') >= 0; });
    var n = 0;
    for (var i = 1; i < e.length; i++) { if (e[i].startTime < e[i - 1].responseEnd) { n++; } }
    return [e.length, n];"""


@pytest.mark.parametrize("query", [None, "rule=thm5&gamma=0.9&graph=ring%3A40"],
                         ids=["example1", "ring40"])
def test_the_plots_follow_the_gamma_slider_while_it_is_dragged(dash_duo, query):
    """The γ slider sent its value on mouse-up only: the plots stood still while a teacher
    dragged it. Now (updatemode "drag") they follow: with the mouse button still held after
    a quick series of moves, the statistics are the run of the last γ the slider shows
    (the newest request wins: on the 40-ring, whose runs take longer than a move, the
    requests overlap), and they changed before the button was released."""
    from selenium.webdriver import ActionChains

    from app.compute.simulation import run_simulation
    from consensus.centralised.simulate import random_x0
    from consensus.network.presets import EXAMPLE1_X0, directed_ring, example1

    br = dash_duo
    if query is None:
        _viewport(br)
        start_dashboard(br)                               # Example 1, the paper's x(0), γ = 0.9
        graph, x0 = example1(), list(EXAMPLE1_X0)
    else:
        _open(br, query)                                  # seed 0's x(0), typed in
        graph, x0 = directed_ring(40), random_x0(40, 0).tolist()
        wait_until(lambda: _stats(br).get("status"), timeout=30, what="the first run")
    br.driver.execute_script("performance.setResourceTimingBufferSize(10000); performance.clearResourceTimings();")
    first = _stats(br)
    drag_gamma_and_hold(br)
    time.sleep(0.3)
    held = br.driver.execute_script(_SLIDER)
    assert held["now"] < 0.9, held
    t_end = float(br.find_element(f"#{ids.T_END}").get_attribute("value"))
    tol = float(br.find_element(f"#{ids.TOL}").get_attribute("value"))

    def want(g):
        res = run_simulation(graph, "thm5", g, "auto", x0, t_end, tol)
        return str(len(res.event_times)), f"{res.metrics.min_interval:.4f}"

    n, t1 = want(held["now"])
    seen = []
    wait_until(lambda: seen.append(_stats(br)) or (seen[-1].get("instants (t = 0 included)"),
                                                   seen[-1].get("min interval")) == (n, t1),
               timeout=20, what=f"the run of γ = {held['now']} while the button is held")
    assert seen[-1] != first
    assert br.driver.execute_script(_SLIDER)["now"] == held["now"]     # still held there
    assert br.find_element(f"#{ids.GAMMA_INPUT}").get_attribute("value") == f"{held['now']:g}" \
        or float(br.find_element(f"#{ids.GAMMA_INPUT}").get_attribute("value")) == held["now"]
    ActionChains(br.driver).release().perform()
    time.sleep(1.0)                                       # and it stays the last value's run
    assert (_stats(br).get("instants (t = 0 included)"), _stats(br).get("min interval")) == (n, t1)
    assert "busy" not in br.find_element("#page").text
    requests, overlapping = br.driver.execute_script(_OVERLAP)
    print(f"drag on {query or 'example1'}: {requests} requests, {overlapping} overlapping")


def test_on_a_heavy_graph_the_gamma_slider_runs_on_release(dash_duo):
    """Above 60 agents a run is heavy (one slot per worker, one waiter, more are "busy"): a
    drag's runs queued and its later requests, the last one too, were answered "busy". On
    the 200-ring the slider sends its value on release (updatemode "mouseup"): nothing
    runs while the button is held, and after the release the statistics are that value's
    run, with no "busy" on the page."""
    from selenium.webdriver import ActionChains

    from app.compute.simulation import run_simulation
    from consensus.centralised.simulate import random_x0
    from consensus.network.presets import directed_ring

    br = dash_duo
    _open(br, "rule=thm5&gamma=0.9&graph=ring%3A200")
    t_end = float(br.find_element(f"#{ids.T_END}").get_attribute("value"))
    tol = float(br.find_element(f"#{ids.TOL}").get_attribute("value"))
    graph, x0 = directed_ring(200), random_x0(200, 0).tolist()

    def want(g):
        res = run_simulation(graph, "thm5", g, "auto", x0, t_end, tol)
        return str(len(res.event_times)), f"{res.metrics.min_interval:.4f}"

    def shown():
        s = _stats(br)
        return s.get("instants (t = 0 included)"), s.get("min interval")

    start = want(0.9)                 # the link's run (Example 1's, the page's first, before it)
    wait_until(lambda: shown() == start, timeout=60, what="the link's run of γ = 0.9")
    first = _stats(br)
    br.driver.execute_script("performance.setResourceTimingBufferSize(10000); performance.clearResourceTimings();")
    drag_gamma_and_hold(br)
    time.sleep(1.5)
    held = br.driver.execute_script(_SLIDER)
    assert held["now"] < 0.9, held
    assert _stats(br) == first                                  # nothing ran yet
    ActionChains(br.driver).release().perform()
    end = want(held["now"])
    wait_until(lambda: shown() == end, timeout=60, what=f"the run of γ = {held['now']}")
    assert "busy" not in br.find_element("#page").text
