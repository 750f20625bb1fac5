"""What the browser tests do to the page, written once: start it, type into a field, wait.

Imported by the test modules beside it (pytest puts this folder on ``sys.path``).
"""

from __future__ import annotations

import time

from selenium.webdriver.common.keys import Keys

from app import create_app, ids

__all__ = ["start_dashboard", "set_input", "wait_until"]


def wait_until(fn, timeout: float = 15, step: float = 0.1, what: str = "condition"):
    """``fn()``'s first truthy value, polled every ``step`` s; fails after ``timeout`` s."""
    end = time.time() + timeout
    while time.time() < end:
        value = fn()
        if value:
            return value
        time.sleep(step)
    raise AssertionError(f"timed out waiting for {what}")


def start_dashboard(dash_duo, path: str = "/", *, first_run: bool = True, cyto: bool = False) -> None:
    """A new app in ``dash_duo``'s server, the page at ``path``, and its first run drawn.

    ``first_run``: wait for the trajectories and Example 1's diagnostics (K = 1), the page's
    default; ``cyto``: also scroll the drawing into view and wait for its cytoscape instance.
    """
    dash_duo.start_server(create_app())
    if path != "/":
        dash_duo.driver.get(dash_duo.server_url + path)
    dash_duo.wait_for_element(f"#{ids.FIG_TRAJ} .main-svg", timeout=15)
    if first_run:
        dash_duo.wait_for_text_to_equal("#diag-k", "K = 1", timeout=15)
    if cyto:
        dash_duo.driver.execute_script(
            "document.getElementById('cyto').scrollIntoView({block: 'center'});")
        wait_until(lambda: dash_duo.driver.execute_script(
            "var e = document.getElementById('cyto'); return !!(e && e._cyreg && e._cyreg.cy);"),
            timeout=10, what="the drawing's cytoscape instance")


def set_input(dash_duo, selector: str, value, enter: bool = True) -> None:
    """Select all in the field ``selector``, delete it, type ``value`` (and Enter).

    Waits (5 s at most) for the field to be enabled: the preset's size box is enabled by
    the browser once a generated preset is chosen."""
    el = dash_duo.find_element(selector)
    wait_until(el.is_enabled, timeout=5, what=f"{selector} enabled")
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(Keys.DELETE)
    el.send_keys(str(value), *([Keys.ENTER] if enter else []))
