"""The page fits a projector, and no legend covers a title or an axis (issue 12, items 5-6).

Measured in headless Chromium on a 1366×768 *viewport* (a projector's resolution with the
browser full screen): the boxes of what a lecturer needs on screen at once -- the γ
control, the graph drawing, the trajectories with their triggers, V(t) and the statistics
-- must lie inside the viewport without scrolling, in the normal layout and in
presentation mode. Legends are compared box by box with the rendered title, axis titles
and tick labels of every Simulate plot, on the paper's two examples and the star.
"""

from __future__ import annotations

import time

import pytest

from app import create_app, ids

pytestmark = pytest.mark.browser

VIEWPORT = (1366, 768)

#: what must show without scrolling, by CSS selector
MUST_SHOW = {
    "γ slider": f"#{ids.GAMMA_SLIDER}",
    "γ field": f"#{ids.GAMMA_INPUT}",
    "graph drawing": f"#{ids.CYTO}",
    "trajectories": f"#{ids.FIG_TRAJ} .main-svg",
    "V(t)": f"#{ids.FIG_LYAP} .main-svg",
    "statistics": f"#{ids.STATS} table",
}

_BOX = """
const r = arguments[0].getBoundingClientRect();
return [r.left, r.top, r.right, r.bottom];
"""


def _viewport(dash_duo, size=VIEWPORT):
    dash_duo.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False})


def _box(dash_duo, selector):
    return dash_duo.driver.execute_script(_BOX, dash_duo.find_element(selector))


def _start(dash_duo):
    _viewport(dash_duo)
    dash_duo.start_server(create_app())
    dash_duo.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=20)
    dash_duo.wait_for_element(f"#{ids.STATS} table", timeout=20)
    time.sleep(1.0)   # responsive plots settle to their cells


def _assert_all_visible(dash_duo, label):
    w, h = dash_duo.driver.execute_script("return [innerWidth, innerHeight]")
    assert (w, h) == VIEWPORT
    assert dash_duo.driver.execute_script("return scrollY") == 0
    for name, sel in MUST_SHOW.items():
        left, top, right, bottom = _box(dash_duo, sel)
        assert right - left > 40 and bottom - top > 10, (label, name, "collapsed")
        assert left >= 0 and top >= 0 and right <= w + 0.5 and bottom <= h + 0.5, \
            (label, name, (left, top, right, bottom))


def test_everything_a_lecture_needs_shows_at_1366x768(dash_duo):
    _start(dash_duo)
    _assert_all_visible(dash_duo, "normal")
    # the plots are big enough to read: at least 260 px wide and 240 px high
    for sel in (MUST_SHOW["trajectories"], MUST_SHOW["V(t)"]):
        left, top, right, bottom = _box(dash_duo, sel)
        assert right - left >= 260 and bottom - top >= 240, (sel, right - left, bottom - top)
    # legend and tick text of at least 13 px (the issue measured 11)
    sizes = dash_duo.driver.execute_script("""
        return Array.from(document.querySelectorAll('#fig-traj .legendtext, #fig-traj .xtick text'))
                    .map(e => parseFloat(getComputedStyle(e).fontSize));""")
    assert sizes and min(sizes) >= 13, sizes


def test_presentation_mode_enlarges_type_and_collapses_editor_and_diagnostics(dash_duo):
    _start(dash_duo)
    assert dash_duo.find_element(".editor-tools").is_displayed()
    assert dash_duo.find_element(".diag-card").is_displayed()
    body_before = dash_duo.driver.execute_script(
        "return parseFloat(getComputedStyle(document.getElementById('page')).fontSize)")
    dash_duo.find_element(f"#{ids.PRESENT_BTN}").click()
    dash_duo.wait_for_class_to_equal(f"#{ids.PAGE}", "page presenting", timeout=5)
    dash_duo.wait_for_text_to_equal(f"#{ids.PRESENT_BTN}", "✕ Leave presentation", timeout=5)
    end = time.time() + 10
    while time.time() < end:   # the plots are re-laid out with larger type
        size = dash_duo.driver.execute_script(
            "const e = document.querySelector('#fig-traj .js-plotly-plot');"
            "return e && e.layout.font && e.layout.font.size;")
        if size == 18:      # the back row's 18 px (issue 17, trap 7; it was 16)
            break
        time.sleep(0.2)
    assert size == 18
    body = dash_duo.driver.execute_script(
        "return parseFloat(getComputedStyle(document.getElementById('page')).fontSize)")
    assert body >= body_before + 2
    assert not dash_duo.driver.find_elements("css selector", ".diag-card")[0].is_displayed()
    hidden = dash_duo.driver.execute_script(
        "return Array.from(document.querySelectorAll('.editor-tools'))"
        ".every(e => e.offsetParent === null)")
    assert hidden
    time.sleep(1.0)
    _assert_all_visible(dash_duo, "presenting")
    # the narrower drawing still shows every agent (cytoscape's own viewport)
    inside = dash_duo.driver.execute_script("""
        const el = document.getElementById('cyto');
        const reg = el._cyreg || (el.firstElementChild && el.firstElementChild._cyreg);
        const cy = (reg && reg.cy) || window.cy;
        const bb = cy.nodes().boundingBox(), ex = cy.extent();
        return [bb.x1 >= ex.x1 - 0.5, bb.x2 <= ex.x2 + 0.5, bb.y1 >= ex.y1 - 0.5, bb.y2 <= ex.y2 + 0.5];""")
    assert all(inside), inside
    legend = dash_duo.driver.execute_script("""
        return Array.from(document.querySelectorAll('#fig-traj .legendtext'))
                    .map(e => parseFloat(getComputedStyle(e).fontSize));""")
    assert min(legend) >= 18, legend
    # a new run keeps the larger type (figures from the server are re-enlarged)
    dash_duo.find_element(f"#{ids.GAMMA_INPUT}").send_keys("\b\b\b0.5\n")
    time.sleep(3.0)
    size = dash_duo.driver.execute_script(
        "return document.querySelector('#fig-traj .js-plotly-plot').layout.font.size")
    assert size == 18
    # and leaving restores the normal type
    dash_duo.find_element(f"#{ids.PRESENT_BTN}").click()
    dash_duo.wait_for_class_to_equal(f"#{ids.PAGE}", "page", timeout=5)
    time.sleep(0.5)
    size = dash_duo.driver.execute_script(
        "const e = document.querySelector('#fig-traj .js-plotly-plot');"
        " return e.layout.font ? e.layout.font.size : null;")   # no font left: plotly's own
    assert size is None
    tick = dash_duo.driver.execute_script(
        "return parseFloat(getComputedStyle(document.querySelector('#fig-traj .xtick text')).fontSize);")
    assert tick < 18, tick                                      # what is drawn is normal again
    assert dash_duo.find_element(".diag-card").is_displayed()


_PARTS = """
const root = document.querySelector(arguments[0] + ' .js-plotly-plot');
const box = e => { const r = e.getBoundingClientRect();
                   return [r.left, r.top, r.right, r.bottom]; };
const all = s => Array.from(root.querySelectorAll(s)).filter(e => {
    const r = e.getBoundingClientRect(); return r.width > 0 && r.height > 0; }).map(box);
return {legend: all('.legend .bg'), title: all('.gtitle'), xtitle: all('.xtitle, .x2title'),
        ytitle: all('.ytitle'), ticks: all('.xtick text, .ytick text, .x2tick text'),
        plot: all('.nsewdrag')};
"""


def _overlap(a, b, slack=0.5):
    return (min(a[2], b[2]) - max(a[0], b[0]) > slack) and (min(a[3], b[3]) - max(a[1], b[1]) > slack)


def _check_legends(dash_duo, case):
    for fig in (ids.FIG_TRAJ, ids.FIG_LYAP, ids.FIG_INT):
        parts = dash_duo.driver.execute_script(_PARTS, f"#{fig}")
        assert parts["title"], (case, fig, "no title drawn")
        for legend in parts["legend"]:
            for kind in ("title", "xtitle", "ytitle", "ticks"):
                for other in parts[kind]:
                    assert not _overlap(legend, other), (case, fig, kind, legend, other)
        # axis titles never run into tick labels either (the issue: "V(t)" over the ticks)
        for kind in ("xtitle", "ytitle"):
            for t in parts[kind]:
                for tick in parts["ticks"]:
                    assert not _overlap(t, tick), (case, fig, kind, t, tick)


@pytest.mark.parametrize("preset_index, rule_index", [(0, None), (1, None), (3, None)])
def test_legends_never_cover_titles_or_axes(dash_duo, preset_index, rule_index):
    _start(dash_duo)
    if preset_index:
        dash_duo.select_dcc_dropdown(f"#{ids.PRESET}", index=preset_index)
        dash_duo.find_element(f"#{ids.PRESET_LOAD}").click()
        time.sleep(4.0)
    _check_legends(dash_duo, f"preset {preset_index}")
    # and with the larger type of presentation mode
    dash_duo.find_element(f"#{ids.PRESENT_BTN}").click()
    time.sleep(2.0)
    _check_legends(dash_duo, f"preset {preset_index}, presenting")
