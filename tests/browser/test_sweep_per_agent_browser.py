"""The Sweep tab with a per-agent rule in headless Chromium (issue 13).

On Example 2, choosing ``seyboth`` turns the γ fields into ``α from/to`` with
α's admissible range on this graph (``(0, lambda_2)``); a small sweep's table
equals :func:`parameter_sweep` for the same seed (rounded as shown), and an
inadmissible ``to`` is named with its range beside the controls, nothing run.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from app import create_app, ids
from browser_page import set_input
from app.compute.simulation import MAX_EVENTS
from consensus.analysis.parameter_sweep import parameter_sweep
from consensus.network.presets import example2
from consensus.centralised.rules import FAMILIES
from consensus.distributed.rules import DIST_RULES

pytestmark = pytest.mark.browser


def _dist_index(rule_id):
    """Position in the dropdown: a header and the rules per family, then the per-agent family."""
    return sum(1 + len(m) for m in FAMILIES.values()) + 1 + list(DIST_RULES).index(rule_id)


def _type(br, cid, value):
    el = br.find_element(f"#{cid}")
    el.send_keys(Keys.CONTROL, "a", Keys.DELETE)
    el.send_keys(str(value))


def _table(br):
    head = [h.text for h in br.driver.find_elements(By.CSS_SELECTOR, f"#{ids.SWEEP_TABLE} th")]
    rows = br.driver.find_elements(By.CSS_SELECTOR, f"#{ids.SWEEP_TABLE} tbody tr")
    cells = [[c.text for c in r.find_elements(By.CSS_SELECTOR, "td")] for r in rows]
    return [h for h in head if h], [c for c in cells if c]


def test_seyboth_alpha_sweep_on_example2(dash_duo):
    br = dash_duo
    br.start_server(create_app())
    br.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=20)
    br.select_dcc_dropdown(f"#{ids.PRESET}", index=1)          # Example 2
    br.find_element(f"#{ids.PRESET_LOAD}").click()
    br.driver.find_element(
        By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                  " and normalize-space(.)='Sweep']").click()
    br.wait_for_element(f"#{ids.SWEEP_START}", timeout=10)
    assert not br.find_element(f"#{ids.SWEEP_PARAM_FIELD}").is_displayed()
    br.select_dcc_dropdown(f"#{ids.SWEEP_RULE}", index=_dist_index("seyboth"))
    # alpha (the default for seyboth) and its range on Example 2: (0, lambda_2)
    br.wait_for_contains_text(f"#{ids.SWEEP_PARAM_RANGE}", "(0, 4.15279)", timeout=20)
    assert br.find_element(f"#{ids.SWEEP_FROM_LABEL}").text == "α from"
    assert br.find_element(f"#{ids.SWEEP_PARAM_FIELD}").is_displayed()
    assert "α (alpha)" in br.find_element(f"#{ids.SWEEP_PARAM}").text

    # an inadmissible "to" is named with its range, and nothing runs
    for cid, v in ((ids.SWEEP_GMIN, 0.5), (ids.SWEEP_GMAX, 5), (ids.SWEEP_STEPS, 3),
                   (ids.SWEEP_RUNS, 5), (ids.SWEEP_SEED, 2)):
        _type(br, cid, v)
    br.find_element(f"#{ids.SWEEP_START}").click()
    br.wait_for_contains_text(f"#{ids.SWEEP_MSG}",
                              "α to: alpha must lie in (0, 4.15279) = (0, lambda_2) on this graph, "
                              "got 5", timeout=15)
    assert _table(br)[1] == []

    _type(br, ids.SWEEP_GMAX, 3.5)
    br.find_element(f"#{ids.SWEEP_START}").click()
    br.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)
    ref = parameter_sweep(example2(), "seyboth", "alpha", [0.5, 2.0, 3.5], runs=5, seed=2,
                          max_events=MAX_EVENTS).round(4)
    end = time.time() + 10
    while time.time() < end and _table(br)[0] != list(ref.columns):   # the header follows
        time.sleep(0.2)
    head, rows = _table(br)
    assert head == list(ref.columns)
    got = np.array([[float(v) for v in r] for r in rows])
    np.testing.assert_allclose(got, ref.to_numpy(float), rtol=0, atol=1e-12)
    # the plot shows the same means
    y = br.driver.execute_script(
        f"const p = document.querySelector('#{ids.FIG_SWEEP} .js-plotly-plot');"
        "return p._fullData.map(d => [d.name, Array.from(d.y)]);")
    shown = dict((name, vals) for name, vals in y)
    full = parameter_sweep(example2(), "seyboth", "alpha", [0.5, 2.0, 3.5], runs=5, seed=2,
                           max_events=MAX_EVENTS)
    np.testing.assert_allclose(shown["broadcasts"], full["broadcasts"], rtol=1e-12)
    np.testing.assert_allclose(shown["T1"], full["T1"], rtol=1e-12)


def test_dfj_sigma_sweep_on_an_undirected_preset(dash_duo):
    """The preset 'Random symmetric' (6 agents, seed 0): dfj-dist becomes available in the
    sweep, sweeps σ in (0, 1), and its table is the package's."""
    from consensus.network.presets import random_symmetric

    br = dash_duo
    br.start_server(create_app())
    br.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=20)
    br.select_dcc_dropdown(f"#{ids.PRESET}", index=6)          # Random symmetric (undirected)
    # six agents (the size box shows the loaded graph's size, Example 1's 4, not a default 6)
    set_input(br, f"#{ids.PRESET_N}", 6, enter=False)
    br.find_element(f"#{ids.PRESET_LOAD}").click()
    br.wait_for_contains_text(f"#{ids.X0_MSG}", "random", timeout=20)
    br.driver.find_element(
        By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                  " and normalize-space(.)='Sweep']").click()
    br.wait_for_element(f"#{ids.SWEEP_START}", timeout=10)
    br.select_dcc_dropdown(f"#{ids.SWEEP_RULE}", index=_dist_index("dfj-dist"))
    br.wait_for_contains_text(f"#{ids.SWEEP_PARAM_RANGE}", "σ ∈ (0, 1)", timeout=20)
    assert br.find_element(f"#{ids.SWEEP_FROM_LABEL}").text == "σ from"
    for cid, v in ((ids.SWEEP_GMIN, 0.2), (ids.SWEEP_GMAX, 0.8), (ids.SWEEP_STEPS, 2),
                   (ids.SWEEP_RUNS, 4), (ids.SWEEP_SEED, 1)):
        _type(br, cid, v)
    br.find_element(f"#{ids.SWEEP_START}").click()
    br.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)
    ref = parameter_sweep(random_symmetric(6, seed=0), "dfj-dist", "sigma", [0.2, 0.8], runs=4,
                          seed=1, max_events=MAX_EVENTS).round(4)
    end = time.time() + 10
    while time.time() < end and _table(br)[0] != list(ref.columns):
        time.sleep(0.2)
    head, rows = _table(br)
    assert head == list(ref.columns)
    np.testing.assert_allclose(np.array([[float(v) for v in r] for r in rows]),
                               ref.to_numpy(float), rtol=0, atol=1e-12)
