"""The background sweep under the deployment's server: gunicorn, several workers.

A background callback's polls may reach any worker, so its progress and result
must pass through the cache the workers share (app/background.py). Here a
real Chromium session runs a sweep against ``gunicorn --workers 2 --preload``
(the Dockerfile's command, on loopback) and must see it progress and finish,
and then cancel a long one.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from app import ids

pytestmark = pytest.mark.browser

_spec = importlib.util.spec_from_file_location(
    "dashload", Path(__file__).resolve().parents[1] / "load" / "dashload.py")
dashload = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(dashload)


@pytest.fixture
def gunicorn(tmp_path, monkeypatch):
    monkeypatch.setenv("ETC_CONSENSUS_CACHE_DIR", str(tmp_path / "cache"))
    proc, base = dashload.start_server(workers=2)
    logs = {}
    try:
        yield base, logs
    finally:
        logs["log"] = dashload.stop_server(proc)
        assert "Traceback" not in logs["log"], logs["log"][-3000:]


def _set(br, css, value):
    el = br.find_element(css)
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(Keys.DELETE)
    el.send_keys(str(value), Keys.ENTER)


def _rows(br):
    return len(br.driver.find_elements(By.CSS_SELECTOR, f"#{ids.SWEEP_TABLE} tbody tr")) - 1


def test_sweep_under_gunicorn_with_two_workers(dash_br, gunicorn):
    base, _ = gunicorn
    dash_br.server_url = base
    dash_br.wait_for_text_to_equal("#diag-k", "K = 1", timeout=30)
    dash_br.find_element(f"#{ids.TABS} .tab:nth-child(3)").click()
    _set(dash_br, f"#{ids.SWEEP_STEPS}", 5)
    _set(dash_br, f"#{ids.SWEEP_RUNS}", 4)
    dash_br.find_element(f"#{ids.SWEEP_START}").click()
    dash_br.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "done", timeout=60)
    dash_br.wait_for_text_to_equal(f"#{ids.SWEEP_LABEL}", "5 / 5 γ", timeout=10)
    assert _rows(dash_br) == 5

    _set(dash_br, f"#{ids.SWEEP_STEPS}", 99)
    _set(dash_br, f"#{ids.SWEEP_RUNS}", 500)
    dash_br.find_element(f"#{ids.SWEEP_START}").click()
    dash_br.wait_for_contains_text(f"#{ids.SWEEP_LABEL}", "/ 99 γ · running", timeout=10)
    end = time.time() + 60
    while time.time() < end and _rows(dash_br) < 1:
        time.sleep(0.2)
    assert _rows(dash_br) >= 1, "no γ value finished within 60 s"
    dash_br.find_element(f"#{ids.SWEEP_CANCEL}").click()
    dash_br.wait_for_contains_text(f"#{ids.SWEEP_MSG}", "cancelled after", timeout=15)
    dash_br.wait_for_element(f"#{ids.SWEEP_START}:not([disabled])", timeout=15)
