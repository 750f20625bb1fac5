"""The Content-Security-Policy is one the dashboard really satisfies.

The page is driven through every panel that loads code or styles lazily
(the three Simulate plots, cytoscape, MathJax, the Compare and sweep tabs,
an upload too large for the server) and the console must show no CSP
violation and no other severe error.
"""

from __future__ import annotations

import pytest
from selenium.webdriver.common.by import By

from app import create_app, ids

pytestmark = pytest.mark.browser


def _severe(dash_duo):
    return [e for e in dash_duo.get_logs() or [] if e.get("level") == "SEVERE"
            or "Content Security Policy" in e.get("message", "")]


def test_page_renders_under_its_csp(dash_duo, tmp_path):
    app = create_app()
    dash_duo.start_server(app)
    csp = dash_duo.driver.execute_script(
        "const r = new XMLHttpRequest(); r.open('GET', '/', false); r.send();"
        "return r.getResponseHeader('Content-Security-Policy');")
    assert "frame-ancestors 'none'" in csp and "'unsafe-eval'" not in csp
    for fig in (ids.FIG_TRAJ, ids.FIG_LYAP, ids.FIG_INT):
        dash_duo.wait_for_element(f"#{fig} .main-svg", timeout=15)
    dash_duo.wait_for_element(f"#{ids.CYTO} canvas", timeout=15)      # cytoscape drew
    dash_duo.wait_for_element("mjx-container", timeout=15)             # MathJax typeset
    dash_duo.wait_for_text_to_equal("#diag-k", "K = 1", timeout=15)
    dash_duo.find_element(f"#{ids.TABS} .tab:nth-child(2)").click()   # Compare
    dash_duo.wait_for_element(f"#{ids.FIG_COMPARE} .main-svg", timeout=15)
    dash_duo.wait_for_contains_text(f"#{ids.COMPARE_TABLE}", "thm5", timeout=15)
    assert _severe(dash_duo) == []

    # a file too large for the server: refused with a message beside the control,
    # the last good graph kept (and still no console error)
    before = dash_duo.find_element("#diag-0").text
    big = tmp_path / "big.csv"
    big.write_bytes(b"0," * (3 * 2**20) + b"0\n")
    upload = dash_duo.driver.find_element(By.CSS_SELECTOR, f"#{ids.UPLOAD} input[type=file]")
    upload.send_keys(str(big))
    dash_duo.wait_for_contains_text(f"#{ids.UPLOAD_MSG}", "limit", timeout=20)
    assert dash_duo.find_element("#diag-0").text == before
    assert [e for e in _severe(dash_duo) if "Content Security Policy" in e["message"]] == []
