"""Issue 17 ("A lesson without traps") in headless Chromium without a GPU: the traps
where the browser is the thing -- what is drawn, how big, and where.
"""

from __future__ import annotations

import pytest

from app import ids
from app.limits.response_budget import RASTER_TICKS
from browser_page import wait_until
from tests.browser.test_playback_broadcasts_browser import _seyboth_on_example2

pytestmark = pytest.mark.browser

_GL = """return {canvases: Array.from(document.querySelectorAll('canvas'))
        .filter(function (c) { return c.closest('.js-plotly-plot'); }).length,
    gl: document.querySelectorAll('canvas.gl-canvas, .gl-container canvas').length,
    glTraces: Array.from(document.querySelectorAll('.js-plotly-plot'))
        .map(function (p) { return (p.data || []).filter(function (t) {
            return /gl$/.test(t.type || ''); }).length; })
        .reduce(function (a, b) { return a + b; }, 0),
    noWebgl: document.body.innerText.indexOf('WebGL is not supported') >= 0,
    ticks: document.querySelectorAll('#fig-int .scatterlayer .trace .points path').length};"""


def test_the_raster_is_drawn_without_webgl(dash_duo):
    """Trap 5: the per-agent raster was a scattergl trace, blank without a GPU ("WebGL is
    not supported by your browser"). Its ticks are SVG paths, one per broadcast drawn."""
    br = dash_duo
    res = _seyboth_on_example2(br)
    want = min(res.n_broadcasts, RASTER_TICKS)
    got = wait_until(lambda: (lambda s: s if s["ticks"] == want else None)(
        br.driver.execute_script(_GL)), timeout=30, what=f"{want} SVG raster ticks")
    assert got == {"canvases": 0, "gl": 0, "glTraces": 0, "noWebgl": False, "ticks": want}


def test_gamma_and_a_are_disabled_under_a_per_agent_rule(dash_duo):
    """Trap 6: under seyboth γ and a stayed enabled and typing γ = 0.3 changed nothing."""
    br = dash_duo
    _seyboth_on_example2(br)
    state = """function box(id) { return document.getElementById(id); }
        return {gamma: box('gamma-input').disabled, a: box('a-input').disabled,
                slider: !!document.querySelector('#gamma-slider [data-disabled], #gamma-slider .rc-slider-disabled, #gamma-slider [aria-disabled="true"]'),
                why: box('gamma-why').innerText, aWhy: box('a-why').innerText,
                title: box('gamma-box').title};"""
    got = wait_until(lambda: (lambda s: s if s["gamma"] else None)(br.driver.execute_script(state)),
                     timeout=15, what="γ disabled")
    assert got["a"] and got["slider"] and got["why"] == got["aWhy"] == "not used"
    assert got["title"].startswith("γ is not used by the per-agent rule seyboth")


def test_a_bad_gamma_or_t_end_keeps_the_typed_text_with_its_message(dash_duo):
    """Trap 8: 'abc' in γ or t_end emptied the field (what was typed was gone)."""
    from browser_page import set_input, start_dashboard

    br = dash_duo
    start_dashboard(br)
    set_input(br, f"#{ids.GAMMA_INPUT}", "0.3abc")
    wait_until(lambda: "γ: must be a number" in br.find_element(f"#{ids.GAMMA_MSG}").text,
               timeout=10, what="the γ message")
    assert br.find_element(f"#{ids.GAMMA_INPUT}").get_attribute("value") == "0.3abc"
    assert "'0.3abc'" in br.find_element(f"#{ids.GAMMA_MSG}").text
    set_input(br, f"#{ids.T_END}", "abc")
    wait_until(lambda: "t_end:" in br.find_element(f"#{ids.RUN_MSG}").text, timeout=15,
               what="the t_end message")
    assert br.find_element(f"#{ids.T_END}").get_attribute("value") == "abc"
    assert "'abc'" in br.find_element(f"#{ids.RUN_MSG}").text
    # corrected: the message goes with the next good run
    set_input(br, f"#{ids.T_END}", "20")
    wait_until(lambda: br.find_element(f"#{ids.RUN_MSG}").text == "", timeout=15,
               what="the t_end message cleared")


_SIZES = """function px(el) { return el ? parseFloat(getComputedStyle(el).fontSize) : null; }
    function all(sel) { return Array.from(document.querySelectorAll(sel)); }
    function min(v) { v = v.filter(function (x) { return x !== null && !isNaN(x); });
                      return v.length ? Math.min.apply(null, v) : null; }
    var plots = '#fig-traj, #fig-lyap';
    var c = document.getElementById('cyto');
    var reg = c && (c._cyreg || (c.firstElementChild && c.firstElementChild._cyreg));
    var cy = reg && reg.cy, z = cy ? cy.zoom() : 0;
    var bb = cy ? cy.elements().renderedBoundingBox() : null;
    return {
      title: min(all('#fig-traj .gtitle, #fig-lyap .gtitle').map(px)),
      ticks: min(all('#fig-traj .xtick text, #fig-traj .ytick text, #fig-lyap .xtick text, #fig-lyap .ytick text').map(px)),
      legend: min(all('#fig-lyap .legendtext').map(px)),
      stats: min(all('#stats td').map(px)),
      node: cy ? min(cy.nodes().map(function (n) { return parseFloat(n.style('font-size')) * z; })) : null,
      edge: cy ? min(cy.edges().map(function (e) { return parseFloat(e.style('font-size')) * z; })) : null,
      fill: bb ? Math.max(bb.w / c.clientWidth, bb.h / c.clientHeight) : null,
      inside: bb ? (bb.x1 >= -1 && bb.y1 >= -1 && bb.x2 <= c.clientWidth + 1 && bb.y2 <= c.clientHeight + 1) : null};"""


_TOOLBAR = """var out = [];
    document.querySelectorAll('#fig-traj, #fig-lyap').forEach(function (p) {
      var t = p.querySelector('.gtitle'), bar = p.querySelector('.modebar-container');
      var tr = t.getBoundingClientRect(), br = bar ? bar.getBoundingClientRect() : null;
      var groups = bar ? Array.from(bar.querySelectorAll('.modebar-btn')).map(function (b) {
        return b.getBoundingClientRect(); }) : [];
      var hit = groups.some(function (r) { return r.width > 0 && !(r.right <= tr.left ||
        r.left >= tr.right || r.bottom <= tr.top || r.top >= tr.bottom); });
      out.push({id: p.id, shown: bar ? getComputedStyle(bar).visibility : 'none',
                hit: hit, buttons: groups.length,
                clipped: tr.right > p.getBoundingClientRect().right + 0.5 || tr.left < p.getBoundingClientRect().left - 0.5
                         || tr.top < p.getBoundingClientRect().top - 0.5});
    });
    return out;"""


def _toolbars(br):
    """Each plot's toolbar: hidden until pointed at, and then clear of its title."""
    from selenium.webdriver import ActionChains

    idle = br.driver.execute_script(_TOOLBAR)
    assert all(p["shown"] == "hidden" and not p["clipped"] for p in idle), idle
    for pid in ("fig-traj", "fig-lyap"):
        el = br.find_element(f"#{pid} .nsewdrag")
        ActionChains(br.driver).move_to_element(el).perform()
        (p,) = [p for p in br.driver.execute_script(_TOOLBAR) if p["id"] == pid]
        assert p["shown"] == "visible" and p["buttons"] >= 2 and not p["hit"], p
    ActionChains(br.driver).move_to_element(br.find_element(f"#{ids.PRESENT_BTN}")).perform()


def test_presentation_mode_sizes_measured_from_the_dom(dash_duo):
    """Traps 7 and 4: presentation mode gave titles 18 px, ticks 16, legends 15, statistics 14, node
    labels about 10 px; Example 2 drawn small in a corner. Measured on the page at 1366×768;
    normal mode is what it was. In both, the toolbar shows only on the plot pointed at,
    and then clear of its title (it covered "Lyapunov V(t)")."""
    from browser_page import start_dashboard

    br = dash_duo
    br.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": 1366, "height": 768, "deviceScaleFactor": 1, "mobile": False})
    start_dashboard(br, cyto=True)
    br.select_dcc_dropdown(f"#{ids.PRESET}", index=1)                 # Example 2
    br.find_element(f"#{ids.PRESET_LOAD}").click()
    br.wait_for_text_to_equal("#diag-k", "K = 2", timeout=20)
    normal = wait_until(lambda: (lambda s: s if s["ticks"] and s["stats"] else None)(
        br.driver.execute_script(_SIZES)), timeout=20, what="the plots")
    _toolbars(br)
    br.find_element(f"#{ids.PRESENT_BTN}").click()

    def big():
        s = br.driver.execute_script(_SIZES)
        return s if (s["title"] or 0) >= 22 and (s["node"] or 0) >= 18 else None

    s = wait_until(big, timeout=20, what="presentation sizes")
    assert s["title"] >= 22 and s["ticks"] >= 18 and s["legend"] >= 18 and s["stats"] >= 18, s
    assert s["node"] >= 18 and s["edge"] >= 18, s
    assert s["inside"] and s["fill"] >= 0.6, s                        # fitted to its canvas
    _toolbars(br)
    br.find_element(f"#{ids.PRESENT_BTN}").click()                    # back: as it was
    # the graph's labels follow the plots' (cytoscape restyles a frame later: under load
    # the first reading after the title's still had 18.5 px labels)
    back = wait_until(lambda: (lambda v: v if v["title"] == normal["title"]
                               and (v["node"] or 99) < 18 else None)(
        br.driver.execute_script(_SIZES)), timeout=20, what="normal sizes")
    for k in ("title", "ticks", "legend", "stats"):
        assert back[k] == normal[k], (k, back, normal)
    assert back["node"] < 18


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080)], ids=["1366x768", "1920x1080"])
@pytest.mark.parametrize("graph", ["example1", "ring%3A40", "ring%3A200"])
def test_toolbars_and_titles_at_both_sizes_and_three_graph_sizes(dash_duo, size, graph):
    """The issue's "done when": no toolbar over a title and no clipped title (bounding boxes)
    at 1366x768 and 1920x1080, on 4-, 40- and 200-agent runs, in normal and presentation
    mode. One page load per case (a share link)."""
    from browser_page import start_dashboard

    br = dash_duo
    br.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False})
    start_dashboard(br, f"/?rule=thm5&gamma=0.9&graph={graph}", first_run=False)
    wait_until(lambda: br.driver.execute_script(
        "return document.querySelectorAll('#stats td').length > 4 && "
        "document.querySelectorAll('#fig-traj .gtitle, #fig-lyap .gtitle').length === 2"),
        timeout=60, what="the link's run")
    _toolbars(br)
    br.find_element(f"#{ids.PRESENT_BTN}").click()
    wait_until(lambda: br.driver.execute_script(
        "return ['fig-traj', 'fig-lyap'].every(function (id) {"
        " var e = document.querySelector('#' + id + ' .js-plotly-plot');"
        " return e && e.layout.font && e.layout.font.size === 18; })"), timeout=15,
        what="presentation fonts")
    import time

    time.sleep(0.8)                         # the plots re-laid out to their narrower cells
    _toolbars(br)
