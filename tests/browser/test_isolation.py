"""Two browser sessions on one server hold different graphs; neither sees the other's.

All per-user state lives in the browser (``dcc.Store``); the server keeps
none (tests/app/test_callbacks.py checks there is no module-level mutable
state). Here two real Chromium sessions edit the same running app in
interleaved steps and each must keep seeing only its own graph.
"""

from __future__ import annotations

import time

import pytest
from selenium import webdriver
from selenium.webdriver.common.by import By

from app import create_app, ids

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
ARGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
        "--no-first-run", "--window-size=1680,1050")


def _wait_text(driver, css, expected, timeout=15, contains=False):
    end = time.time() + timeout
    text = None
    while time.time() < end:
        try:
            text = driver.find_element(By.CSS_SELECTOR, css).text
        except Exception:  # noqa: BLE001 -- not rendered yet
            text = None
        if text is not None and (expected in text if contains else text == expected):
            return text
        time.sleep(0.1)
    raise AssertionError(f"{css}: expected {expected!r}, last saw {text!r}")


def _agents_links(driver):
    return driver.find_element(By.CSS_SELECTOR, "#diag-0").text


@pytest.fixture
def second_browser():
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ARGS:
        options.add_argument(arg)
    driver = webdriver.Chrome(options=options)
    try:
        yield driver
    finally:
        driver.quit()


def test_two_sessions_do_not_see_each_others_graph(dash_duo, second_browser):
    dash_duo.start_server(create_app())
    a, b = dash_duo.driver, second_browser
    b.get(dash_duo.server_url)
    for d in (a, b):
        _wait_text(d, "#diag-k", "K = 1")
        _wait_text(d, "#diag-0", "4 / 6")                     # both start on Example 1

    # A loads Example 2 (7 agents, K = 2) ...
    dash_duo.select_dcc_dropdown(f"#{ids.PRESET}", index=1)
    a.find_element(By.ID, ids.PRESET_LOAD).click()
    _wait_text(a, "#diag-0", "7 / 14")
    _wait_text(a, f"#{ids.STATS}", "2.0409", contains=True)   # Example 2's nu
    # ... while B adds an agent to its Example 1 (5 agents, no spanning tree)
    b.find_element(By.ID, ids.ADD_NODE).click()
    _wait_text(b, "#diag-0", "5 / 6")
    _wait_text(b, "#diag-badges", "no spanning tree", contains=True)
    assert _agents_links(a) == "7 / 14"                       # A unaffected by B's edit

    # interleave more work on both: A changes gamma, B adds a second agent
    gamma = a.find_element(By.ID, ids.GAMMA_INPUT)
    gamma.clear()
    gamma.send_keys("0.5\n")
    b.find_element(By.ID, ids.ADD_NODE).click()
    _wait_text(b, "#diag-0", "6 / 6")
    time.sleep(1.0)                                           # let every callback settle
    assert _agents_links(a) == "7 / 14"
    assert "2.0409" in a.find_element(By.ID, ids.STATS).text
    assert "K = 2" in a.find_element(By.ID, "diag-k").text
    assert _agents_links(b) == "6 / 6"
    b_stats = b.find_element(By.ID, ids.STATS).text
    assert "2.0409" not in b_stats and b_stats != a.find_element(By.ID, ids.STATS).text

    # a fresh page load of B gets the default graph, not A's nor its own old one:
    # the server kept nothing of either session
    b.get(dash_duo.server_url)
    _wait_text(b, "#diag-0", "4 / 6")
    assert _agents_links(a) == "7 / 14"
    assert dash_duo.get_logs() == [] or all(e["level"] != "SEVERE" for e in dash_duo.get_logs())
