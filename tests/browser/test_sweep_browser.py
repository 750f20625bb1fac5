"""The γ sweep in headless Chromium at 1366×768: its numbers, its legend, its paper markers, its fields.

* the table the page shows equals the package's ``gamma_sweep`` for the same
  seed (rounded as shown);
* the rendered legend's box overlaps no title and no axis: the γ titles
  (``.xtitle``), any y title (``.ytitle``), the plot title (``.gtitle``), the
  panel titles (annotations), the tick labels and the plot areas;
* beside the paper's markers, the page says why they differ and links to the
  finding in docs/REPRODUCTION.md, which the server serves;
* an out-of-range field is named with its range, and nothing runs.
"""

from __future__ import annotations

import numpy as np
import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from app import create_app, ids
from app.compute.sweep import MAX_STEPS
from app.compute.simulation import MAX_EVENTS
from consensus.analysis.experiments import gamma_sweep
from consensus.network.presets import example1

pytestmark = pytest.mark.browser

_BOXES = """
const svg = document.querySelector('#fig-sweep .main-svg');
const box = el => { const r = el.getBoundingClientRect();
  return {x0: r.left, y0: r.top, x1: r.right, y1: r.bottom, w: r.width, h: r.height}; };
const all = sel => Array.from(document.querySelectorAll('#fig-sweep ' + sel))
  .filter(e => e.getBoundingClientRect().width > 0).map(box);
return {svg: box(svg), legend: all('.legend .bg'), entries: all('.legend .traces'),
        xtitle: all('text[class^="x"][class$="title"]'), ytitle: all('text[class^="y"][class$="title"]'),
        gtitle: all('.gtitle'),
        annotation: all('.annotation'), ticks: all('.xtick text, .ytick text'),
        plots: all('.nsewdrag')};
"""


def _overlap(a, b) -> bool:
    return a["x0"] < b["x1"] and b["x0"] < a["x1"] and a["y0"] < b["y1"] and b["y0"] < a["y1"]


def _open_sweep(dash_duo):
    dash_duo.start_server(create_app())
    dash_duo.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": 1366, "height": 768, "deviceScaleFactor": 1, "mobile": False})
    dash_duo.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=20)
    tab = dash_duo.driver.find_element(
        By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                  " and normalize-space(.)='Sweep']")
    tab.click()
    dash_duo.wait_for_element(f"#{ids.SWEEP_START}", timeout=10)


def _type(dash_duo, cid, value):
    el = dash_duo.find_element(f"#{cid}")
    el.send_keys(Keys.CONTROL, "a", Keys.DELETE)
    el.send_keys(str(value))


def _table(dash_duo):
    rows = dash_duo.driver.find_elements(By.CSS_SELECTOR, f"#{ids.SWEEP_TABLE} tbody tr")
    cells = [[c.text for c in r.find_elements(By.CSS_SELECTOR, "td")] for r in rows]
    return [c for c in cells if c]


def test_sweep_numbers_legend_and_paper_note(dash_duo):
    _open_sweep(dash_duo)
    gammas = (0.1, 0.3, 0.5, 0.7, 0.9)
    for cid, v in ((ids.SWEEP_GMIN, 0.1), (ids.SWEEP_GMAX, 0.9), (ids.SWEEP_STEPS, 5),
                   (ids.SWEEP_RUNS, 50), (ids.SWEEP_SEED, 3)):
        _type(dash_duo, cid, v)
    dash_duo.find_element(f"#{ids.SWEEP_START}").click()
    dash_duo.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)

    # the numbers shown are the package's, for the same seed
    ref = gamma_sweep(example1(), "thm5", gammas, runs=50, seed=3, max_events=MAX_EVENTS)
    shown = _table(dash_duo)
    assert len(shown) == len(gammas)
    got = np.array([[float(v) for v in row] for row in shown])      # gamma tau0 min n T1
    np.testing.assert_allclose(got[:, 0], gammas)
    for j, key in ((1, "tau0"), (2, "min_interval"), (3, "n_events"), (4, "T1")):
        np.testing.assert_allclose(got[:, j], ref[key].round(4), atol=1e-12, err_msg=key)

    # the legend covers no title and no axis, and lies inside the figure
    b = dash_duo.driver.execute_script(_BOXES)
    (legend,) = b["legend"]
    assert len(b["entries"]) == 5          # events, min interval, tau0, T1, paper
    assert len(b["xtitle"]) == 3 and len(b["gtitle"]) == 1 and len(b["annotation"]) == 3
    for kind in ("xtitle", "ytitle", "gtitle", "annotation", "ticks", "plots"):
        for other in b[kind]:
            assert not _overlap(legend, other), (kind, legend, other)
    svg = b["svg"]
    assert svg["x0"] <= legend["x0"] and legend["x1"] <= svg["x1"]
    assert svg["y0"] <= legend["y0"] and legend["y1"] <= svg["y1"]
    assert legend["y0"] > max(t["y1"] for t in b["xtitle"])          # below the γ titles

    # beside the markers: which table, why it differs, and a link that serves the finding
    legend_text = dash_duo.find_element(f"#{ids.FIG_SWEEP} .legend").text
    assert "paper (Table 1)" in legend_text
    note = dash_duo.find_element(f"#{ids.SWEEP_PAPER_NOTE}")
    assert "Table 1" in note.text and "1e-3" in note.text and "1e-4" in note.text
    link = note.find_element(By.TAG_NAME, "a")
    href = link.get_attribute("href")
    assert "/docs/REPRODUCTION.md#:~:text=" in href
    text = dash_duo.driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "fetch(arguments[0]).then(r => r.text()).then(done, e => done('failed: ' + e));",
        href.split("#", 1)[0])
    assert "## Table 1 (Theorem 5, Example 1, `gamma` sweep) — disagrees; explained" in text
    assert "A tolerance of 1e-3 explains all of it" in text


_BAD_FIELDS = (
    (ids.SWEEP_STEPS, "1.5", f"steps: must be a whole number from 1 to {MAX_STEPS}, got 1.5"),
    (ids.SWEEP_RUNS, "501", "runs: must be a whole number from 1 to 500, got 501"),
    (ids.SWEEP_SEED, "-1", "seed: must be a whole number from 0 to 2^63 - 1, got -1"),
    (ids.SWEEP_GMAX, "1.2", "γ to: must be a number strictly between 0 and 1, got 1.2"),
)


def test_out_of_range_sweep_fields_are_named_and_nothing_runs(dash_duo):
    _open_sweep(dash_duo)
    good = {cid: dash_duo.find_element(f"#{cid}").get_attribute("value") for cid, _, _ in _BAD_FIELDS}
    for cid, value, needle in _BAD_FIELDS:
        _type(dash_duo, cid, value)
        dash_duo.find_element(f"#{ids.SWEEP_START}").click()
        dash_duo.wait_for_contains_text(f"#{ids.SWEEP_MSG}", needle, timeout=15)
        assert _table(dash_duo) == []
        assert dash_duo.find_element(f"#{cid}").get_attribute("value") == value    # kept as typed
        _type(dash_duo, cid, good[cid])


_REQUESTS = """
window.__upd = [];
new PerformanceObserver(list => { for (const e of list.getEntries())
  if (e.name.includes('_dash-update-component')) window.__upd.push(e.name); })
  .observe({entryTypes: ['resource']});
"""

_PLOT = """
const gd = document.querySelector('#fig-sweep .js-plotly-plot');
return {title: gd.layout.title.text, traces: gd.data.map(t => ({name: t.name,
        x: Array.from(t.x), y: Array.from(t.y, v => (v === null ? NaN : v))}))};
"""


def test_a_small_sweep_is_one_answer_and_the_next_patches_the_plot(dash_duo):
    """9 γ × 50 runs (issue 17): no background job, no poll; the second sweep's plot (a
    Patch of the first one's values) shows gamma_sweep's means for its own seed, beside
    the paper's markers still there."""
    _open_sweep(dash_duo)
    for cid, v in ((ids.SWEEP_STEPS, 9), (ids.SWEEP_RUNS, 50), (ids.SWEEP_SEED, 11)):
        _type(dash_duo, cid, v)
    dash_duo.driver.execute_script(_REQUESTS)
    dash_duo.find_element(f"#{ids.SWEEP_START}").click()
    dash_duo.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)
    _type(dash_duo, ids.SWEEP_SEED, 12)
    dash_duo.find_element(f"#{ids.SWEEP_START}").click()
    dash_duo.wait_for_text_to_equal(f"#{ids.SWEEP_LABEL}", "9 / 9 γ", timeout=60)
    dash_duo.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)
    gammas = np.linspace(0.1, 0.9, 9).round(6)
    ref = gamma_sweep(example1(), "thm5", gammas, runs=50, seed=12, max_events=MAX_EVENTS)
    import time

    end = time.time() + 10
    while True:                                # the plot follows the table within a frame
        plot = dash_duo.driver.execute_script(_PLOT)
        if "(50 runs per γ)" in plot["title"] and plot["traces"] and \
                np.allclose(plot["traces"][0]["y"], ref["n_events"]) or time.time() > end:
            break
        time.sleep(0.1)
    names = [t["name"] for t in plot["traces"]]
    assert names[:4] == ["events", "min interval", "<i>τ</i><sub>0</sub> (Thm 2)", "T1"]
    assert names[4:] == ["paper (Table 1)"] * 3
    for trace, key in zip(plot["traces"], ("n_events", "min_interval", "tau0", "T1")):
        np.testing.assert_array_equal(trace["x"], gammas)
        np.testing.assert_array_equal(trace["y"], ref[key].to_numpy(float), err_msg=key)
    polls = [u for u in dash_duo.driver.execute_script("return window.__upd") if "cacheKey" in u]
    assert polls == []                         # no background job was polled
    np.testing.assert_allclose(np.array([[float(v) for v in row] for row in _table(dash_duo)]),
                               ref[["gamma", "tau0", "min_interval", "n_events", "T1"]].round(4),
                               atol=1e-12)
