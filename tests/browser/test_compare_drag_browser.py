"""Issue 17, "latency a lesson does not notice", on the Compare tab: a γ drag there.

The Simulate panels follow the γ slider while it is dragged (up to 60 agents,
``app.callbacks.simulation.follows_the_drag``); the Compare tab re-runs every selected
rule, so it waits for the release (it listens to the slider's ``value``, not its
``drag_value``). docs/GALLERY.md said so from the code only ("not checked in a
browser"). Here, in headless Chromium: with the button held after a drag, the comparison
still shows the γ it was run at and no request for it has gone out; after the release
it shows the released γ in every panel's title, from one request.
"""

from __future__ import annotations

import time

import pytest

from app import ids
from browser_page import wait_until
from test_lesson_rest_browser import _open, drag_gamma_and_hold
from test_presentation_room_browser import _tab

pytestmark = pytest.mark.browser

_TITLES = """return Array.from(document.querySelectorAll('#fig-compare .main-svg .annotation-text'))
      .map(function (t) { return t.textContent; }).filter(function (t) { return t.indexOf('γ =') >= 0; });"""
_NOW = """var s = document.querySelector('#gamma-slider [role="slider"]');
    return s && parseFloat(s.getAttribute('aria-valuenow'));"""
#: Dash's callback requests, their bodies kept (the outputs they ask for are named there)
_SPY = """window.__etcBodies = [];
    if (!window.__etcFetch) {
      window.__etcFetch = window.fetch;
      window.fetch = function (url, opts) {
        if (String(url).indexOf('_dash-update-component') >= 0 && opts && opts.body) {
          window.__etcBodies.push(String(opts.body)); }
        return window.__etcFetch.apply(this, arguments); }; }"""
_ASKED = """return window.__etcBodies.map(function (b) {
      return b.indexOf('"fig-compare') >= 0 ? 'compare' : 'other'; });"""


def test_the_comparison_waits_for_the_gamma_sliders_release(dash_duo):
    from selenium.webdriver import ActionChains

    br = dash_duo
    _open(br, "rule=thm5&gamma=0.9&graph=example1")
    _tab(br, "Compare rules")
    br.find_element(f"#{ids.COMPARE_RUN}").click()
    wait_until(lambda: (t := br.driver.execute_script(_TITLES)) and all("γ = 0.9" in x for x in t),
               timeout=30, what="the comparison at γ = 0.9")
    before = br.driver.execute_script(_TITLES)
    time.sleep(0.5)
    br.driver.execute_script(_SPY)
    drag_gamma_and_hold(br)
    time.sleep(1.5)
    held = br.driver.execute_script(_NOW)
    assert held < 0.9
    assert br.driver.execute_script(_TITLES) == before          # still the γ it was run at
    asked = br.driver.execute_script(_ASKED)
    assert "compare" not in asked, asked                        # nothing asked for it while held
    assert "other" in asked          # while the Simulate panels followed the drag (Example 1)
    ActionChains(br.driver).release().perform()
    want = f"γ = {held:g}"
    wait_until(lambda: (t := br.driver.execute_script(_TITLES)) and all(want in x for x in t),
               timeout=30, what=f"the comparison at the released {want}")
    assert len(br.driver.execute_script(_TITLES)) == len(before)
    assert br.driver.execute_script(_ASKED).count("compare") == 1, br.driver.execute_script(_ASKED)
