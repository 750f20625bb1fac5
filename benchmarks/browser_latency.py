"""End-to-end latency of a gamma change in the dashboard, in headless Chromium.

Starts the app on loopback, under gunicorn (the deployment's command, via
tests/load/dashload.py) or with ``etc-consensus serve`` (Flask's threaded
development server, what the README's first command runs), opens it in Debian's Chromium, types a new gamma in
the numeric field and presses Enter, and times, from the Enter keydown:

* ``request``: until the simulation callback's response has arrived
  (``PerformanceObserver`` on ``/_dash-update-component``);
* ``stats``: until the statistics table shows the new run;
* ``plots``: until all three Simulate plots have redrawn (``plotly_afterplot``).

``python -m benchmarks.browser_latency [--n 10] [--graph example1|example2]
[--server gunicorn|serve]``. The first change is a warm-up and not counted.
Needs /usr/bin/chromium and chromedriver (the browser tests' setup).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

__all__ = ["measure"]

os.environ.setdefault("SE_OFFLINE", "true")        # Selenium Manager: never fetch a driver
os.environ.setdefault("SE_AVOID_STATS", "true")

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
ARGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
        "--no-first-run", "--window-size=1680,1050")

_PROBE = """
const plots = ["fig-traj", "fig-lyap", "fig-int"];
window.__lat = {t0: null, drawn: {}, stats: null, resp: null};
const input = document.getElementById("gamma-input");
input.addEventListener("keydown", e => {
  if (e.key === "Enter") { window.__lat = {t0: performance.now(), drawn: {}, stats: null, resp: null}; }
}, true);
for (const id of plots) {
  const gd = document.querySelector("#" + id + " .js-plotly-plot");
  gd.on("plotly_afterplot", () => { if (window.__lat.t0 !== null) window.__lat.drawn[id] = performance.now(); });
}
const table = document.getElementById("stats");
new MutationObserver(() => { if (window.__lat.t0 !== null && window.__lat.stats === null)
  window.__lat.stats = performance.now(); }).observe(table, {subtree: true, childList: true, characterData: true});
new PerformanceObserver(list => { for (const e of list.getEntries()) {
  if (e.name.includes("_dash-update-component") && window.__lat.t0 !== null && e.startTime > window.__lat.t0)
    window.__lat.resp = Math.max(window.__lat.resp || 0, e.responseEnd); } }).observe({entryTypes: ["resource"]});
"""


def _dashload():
    spec = importlib.util.spec_from_file_location("dashload", ROOT / "tests" / "load" / "dashload.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _start(server: str, workers: int):
    dl = _dashload()
    if server == "gunicorn":
        proc, base = dl.start_server(workers=workers)
        return base, lambda: dl.stop_server(proc)
    port = dl.free_port()
    proc = subprocess.Popen([sys.executable, "-m", "app.entry", "serve", "--port", str(port)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    def stop():
        proc.terminate()
        proc.wait(10)

    end = time.time() + 60
    while time.time() < end:
        try:
            with urllib.request.urlopen(base + "/health", timeout=2):
                return base, stop
        except OSError:
            time.sleep(0.2)
    stop()
    raise RuntimeError("etc-consensus serve did not answer /health within 60 s")


def measure(n: int = 10, graph: str = "example1", server: str = "gunicorn", workers: int = 2) -> dict:
    """Median and max milliseconds from Enter to response / table / all plots."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    base, stop = _start(server, workers)
    driver = None
    rows = []
    try:
        driver = chrome()
        if graph == "example2":               # a scenario link (app/callbacks/export.py)
            from consensus.network.presets import EXAMPLE2_X0
            from consensus.readwrite.scenario import Scenario

            query = Scenario(graph="example2", rule="thm7", gamma=0.9, x0=tuple(EXAMPLE2_X0)).to_query()
            driver.get(f"{base}/?{query}")
            _wait(driver, lambda: driver.find_element(By.ID, "diag-k").text == "K = 2")
        else:
            driver.get(base)
            _wait(driver, lambda: driver.find_element(By.ID, "diag-k").text == "K = 1")
        time.sleep(1.0)
        driver.execute_script(_PROBE)
        field = driver.find_element(By.ID, "gamma-input")
        gammas = [round(0.3 + 0.05 * (i % 12), 2) for i in range(n + 1)]
        for g in gammas:
            before = driver.find_element(By.ID, "stats").text
            field.send_keys(Keys.CONTROL, "a", Keys.DELETE)
            field.send_keys(str(g), Keys.ENTER)
            _wait(driver, lambda: len(driver.execute_script("return window.__lat.drawn")) == 3
                  and driver.find_element(By.ID, "stats").text != before, timeout=15)
            time.sleep(0.3)
            lat = driver.execute_script("return window.__lat")
            t0 = lat["t0"]
            rows.append({"request": (lat["resp"] or float("nan")) - t0, "stats": lat["stats"] - t0,
                         "plots": max(lat["drawn"].values()) - t0})
    finally:
        if driver is not None:
            driver.quit()
        stop()
    rows = rows[1:]                                   # the first change warms caches
    return {k: {"median": statistics.median(r[k] for r in rows), "max": max(r[k] for r in rows)}
            for k in ("request", "stats", "plots")} | {"n": len(rows)}


def chrome():
    """Debian's headless Chromium under Selenium, with :data:`ARGS`."""
    from selenium import webdriver

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for a in ARGS:
        options.add_argument(a)
    return webdriver.Chrome(options=options)


def _wait(driver, cond, timeout=30):
    end = time.time() + timeout
    while time.time() < end:
        try:
            if cond():
                return
        except Exception:  # noqa: BLE001 -- element not rendered yet
            pass
        time.sleep(0.02)
    raise TimeoutError("the dashboard did not update in time")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10)
    p.add_argument("--graph", default="example1", choices=("example1", "example2"))
    p.add_argument("--server", default="gunicorn", choices=("gunicorn", "serve"))
    args = p.parse_args(argv)
    print(json.dumps(measure(args.n, args.graph, args.server), indent=1))


if __name__ == "__main__":
    main()
