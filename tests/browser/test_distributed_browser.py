"""Per-agent rules in the browser (issue 13, section 4): undirected preset -> dfj-dist ->
the event raster has one row per agent and the statistics' broadcasts are the package's;
a bad σ gets its range beside the row."""

from __future__ import annotations

import time

import numpy as np
import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from app import create_app, ids
from browser_page import set_input
from app.compute.simulation import MAX_EVENTS, make_x0
from consensus.network import presets
from consensus.distributed.engine import simulate_distributed
from consensus.centralised.rules import FAMILIES
from consensus.distributed.rules import DIST_RULES

pytestmark = pytest.mark.browser


def _dist_index(rule_id):
    """Position in the dropdown: a header and the rules per family, then the per-agent family."""
    k = sum(1 + len(m) for m in FAMILIES.values()) + 1
    return k + list(DIST_RULES).index(rule_id)


def _stats(br) -> dict:
    out = {}
    for r in br.driver.find_elements(By.CSS_SELECTOR, f"#{ids.STATS} tbody tr"):
        cells = [c.text for c in r.find_elements(By.CSS_SELECTOR, "td")]
        if len(cells) == 2:
            out[cells[0]] = cells[1]
    return out


def test_dfj_dist_raster_and_sigma_message(dash_duo):
    br = dash_duo
    br.start_server(create_app())
    br.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=20)
    br.select_dcc_dropdown(f"#{ids.PRESET}", index=6)          # Random symmetric (undirected)
    # six agents (the size box shows the loaded graph's size, Example 1's 4, not a default 6)
    set_input(br, f"#{ids.PRESET_N}", 6, enter=False)
    br.find_element(f"#{ids.PRESET_LOAD}").click()
    br.wait_for_contains_text(f"#{ids.X0_MSG}", "random", timeout=20)
    br.select_dcc_dropdown(f"#{ids.RULE}", index=_dist_index("dfj-dist"))
    br.wait_for_contains_text(f"#{ids.FORMULA}", "Dimarogonas, Frazzoli & Johansson", timeout=15)

    g = presets.random_symmetric(6, seed=0)
    x0 = make_x0(g, "random", 0, None)[0]
    res = simulate_distributed(g, "dfj-dist", x0, t_end=20, tol=1e-4, max_events=MAX_EVENTS)
    key = "broadcasts after t = 0"
    end, got = time.time() + 30, {}
    while time.time() < end:
        got = _stats(br)
        if got.get(key) == str(res.n_broadcasts):
            break
        time.sleep(0.2)
    assert got.get(key) == str(res.n_broadcasts), got
    data = br.driver.execute_script(
        f"const p = document.querySelector('#{ids.FIG_INT} .js-plotly-plot');"
        "const t = p._fullData.find(d => d.name === 'broadcasts');"
        "return {y: Array.from(t.y), ticks: Array.from(p._fullLayout.yaxis.tickvals)};")
    assert sorted(set(int(v) for v in data["y"])) == list(range(g.n_agents))
    assert len(data["ticks"]) == g.n_agents
    assert len(data["y"]) == res.n_broadcasts
    # the fields of this rule are shown with their range
    sigma = br.find_element(f"#{ids.DIST_FIELDS['sigma']}")
    assert sigma.is_displayed() and "(0, 1)" in sigma.get_attribute("placeholder")
    assert not br.find_element(f"#{ids.DIST_FIELDS['alpha']}").is_displayed()
    sigma.send_keys("1.5", Keys.ENTER)
    br.wait_for_contains_text(f"#{ids.DIST_MSG}", "σ (sigma): must lie in (0, 1), got 1.5",
                              timeout=20)
    assert _stats(br).get(key) == str(res.n_broadcasts)       # the last good run stays
