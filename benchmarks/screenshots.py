"""The README's screenshots of the dashboard, at a projector's 1366×768 viewport.

``python -m benchmarks.screenshots [--out docs/figures]`` starts ``etc-consensus serve``
on a free loopback port, opens it in Debian's headless Chromium with a 1366×768 viewport
(the browser full screen on a projector), and saves

* ``dashboard-1366x768.png``: the page as it opens (Example 1, Theorem 5, γ = 0.9);
* ``dashboard-presentation.png``: the same after the header's Presentation button;
* ``dashboard-compare.png``: Example 2 and its Compare tab, run, Seyboth's per-agent rule ticked too.

Needs /usr/bin/chromium and chromedriver (the browser tests' setup).
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

os.environ.setdefault("SE_OFFLINE", "true")
os.environ.setdefault("SE_AVOID_STATS", "true")

ROOT = Path(__file__).resolve().parent.parent
VIEWPORT = (1366, 768)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(url: str, timeout=60.0) -> None:
    end = time.time() + timeout
    while time.time() < end:
        try:
            urllib.request.urlopen(url + "health", timeout=2).read()
            return
        except OSError:
            time.sleep(0.3)
    raise RuntimeError(f"the dashboard did not answer at {url}")


def _browser():
    from selenium import webdriver
    from selenium.webdriver import ChromeOptions

    o = ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--hide-scrollbars"):
        o.add_argument(a)
    d = webdriver.Chrome(options=o)
    d.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": VIEWPORT[0], "height": VIEWPORT[1], "deviceScaleFactor": 1, "mobile": False})
    return d


def _until(d, script, timeout=30.0):
    end = time.time() + timeout
    while time.time() < end:
        if d.execute_script(script):
            return
        time.sleep(0.2)
    raise RuntimeError(f"timed out waiting for: {script}")


@contextmanager
def dashboard_in_browser():
    """``etc-consensus serve`` on a free loopback port and headless Chromium at
    :data:`VIEWPORT`: yields ``(driver, url)``; both end with the block."""
    port = _free_port()
    url = f"http://127.0.0.1:{port}/"
    server = subprocess.Popen([sys.executable, "-c", "from app.entry import main; main()", "serve",
                               "--port", str(port)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait(url)
        d = _browser()
        try:
            yield d, url
        finally:
            d.quit()
    finally:
        server.terminate()
        server.wait(10)


def take(out: Path) -> list[Path]:
    from selenium.webdriver.common.by import By

    out.mkdir(parents=True, exist_ok=True)
    saved = []
    with dashboard_in_browser() as (d, url):
        d.get(url)
        _until(d, "return !!document.querySelector('#fig-traj .main-svg')"
                  " && !!document.querySelector('#rule-formula mjx-container')")
        time.sleep(1.5)
        saved.append(out / "dashboard-1366x768.png")
        d.save_screenshot(str(saved[-1]))
        d.find_element(By.ID, "present-btn").click()
        _until(d, "return document.getElementById('page').classList.contains('presenting')")
        time.sleep(1.5)
        saved.append(out / "dashboard-presentation.png")
        d.save_screenshot(str(saved[-1]))
        d.find_element(By.ID, "present-btn").click()
        d.find_element(By.CSS_SELECTOR, "#preset").click()
        time.sleep(0.4)
        d.find_elements(By.CSS_SELECTOR, "#preset [role=option], [role=listbox] [role=option]")[1].click()
        d.find_element(By.ID, "preset-load").click()
        _until(d, "const e = document.getElementById('diag-k'); return e && e.textContent == 'K = 2'")
        d.find_element(By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                                 " and normalize-space(.)='Compare rules']").click()
        # a per-agent rule beside the paper's (drawn in its own panel)
        d.find_element(By.CSS_SELECTOR, "#compare-rules input[value='seyboth']").click()
        time.sleep(0.3)
        d.find_element(By.ID, "compare-run").click()
        _until(d, "return !!document.querySelector('#fig-compare .main-svg .legend')", 60)
        time.sleep(1.5)
        d.execute_script("document.getElementById('fig-compare').scrollIntoView()")
        time.sleep(0.5)
        saved.append(out / "dashboard-compare.png")
        d.save_screenshot(str(saved[-1]))
    return saved


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = p.parse_args(argv)
    for path in take(args.out):
        print(path)


if __name__ == "__main__":
    main()
