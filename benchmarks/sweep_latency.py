"""End-to-end latency of a small γ sweep in the dashboard, in headless Chromium (issue 17).

Starts the app on loopback (gunicorn, the deployment's command via tests/load/dashload.py,
or ``etc-consensus serve``), opens the Sweep tab on Example 1, types 9 γ values × 50 runs
and clicks *Start*; times, from the click, until the sweep's table shows all its rows and
*Cancel* is off again (``result``), and until its first rows appear (``first``). The
first sweep of the page is a warm-up (the job's fork server, the batch engine) and is not
counted; each later sweep uses another seed, so no answer comes from a cache.

Two clocks. ``page``: in the page itself, from the click event's time stamp to the first
animation frame that shows the table so (a ``requestAnimationFrame`` loop started by the
click reads the table and the button each frame, before that frame is painted), so that
WebDriver's own round trips are not counted. ``driver``: the older method, from before
WebDriver's click command until a WebDriver poll (every 10 ms) sees it, which adds
WebDriver's click and polls (30-300 ms on this loaded machine); kept to compare with the
numbers measured that way. ``first`` is the first frame whose table has rows other than
the previous sweep's (the cleared table of a placeholder does not count).

``python -m benchmarks.sweep_latency [--n 8] [--steps 9] [--runs 50] [--server gunicorn|serve]``.
Needs /usr/bin/chromium and chromedriver (the browser tests' setup).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from benchmarks.browser_latency import _start, _wait, chrome

__all__ = ["measure"]

_PROBE = """
window.__sw = null;
const steps = arguments[0];
const btn = document.getElementById('sweep-start');
btn.addEventListener('click', e => {
  const table = document.getElementById('sweep-table');
  const before = table.innerText;
  const p = {t0: e.timeStamp, first: null, result: null};
  window.__sw = p;
  const rows = () => Array.from(table.querySelectorAll('tbody tr')).filter(r => r.querySelector('td')).length;
  const tick = now => {
    const n = rows(), text = table.innerText;
    if (p.first === null && n > 0 && text !== before) p.first = now - p.t0;
    if (p.first !== null && n >= steps && document.getElementById('sweep-cancel').disabled) {
      p.result = now - p.t0; return; }
    if (now - p.t0 < 60000) requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}, true);
"""

_TABLE_ROWS = "return document.querySelectorAll('#sweep-table tbody tr td').length ? " \
              "Array.from(document.querySelectorAll('#sweep-table tbody tr'))" \
              ".filter(r => r.querySelector('td')).length : 0;"


def measure(n: int = 8, steps: int = 9, runs: int = 50, server: str = "gunicorn", workers: int = 2) -> dict:
    """Median and max seconds from Start to the first rows and to the whole result, by
    both clocks (module docstring: ``page_*`` and the older ``first``, ``result``)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    base, stop = _start(server, workers)
    driver = None
    rows = []
    try:
        driver = chrome()
        driver.get(base)
        _wait(driver, lambda: driver.find_element(By.ID, "diag-k").text == "K = 1")
        driver.find_element(By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                                      " and normalize-space(.)='Sweep']").click()
        _wait(driver, lambda: driver.find_element(By.ID, "sweep-start").is_displayed())

        def type_in(cid, value):
            el = driver.find_element(By.ID, cid)
            el.send_keys(Keys.CONTROL, "a", Keys.DELETE)
            el.send_keys(str(value))

        type_in("sweep-steps", steps)
        type_in("sweep-runs", runs)
        driver.execute_script(_PROBE, steps)
        start = driver.find_element(By.ID, "sweep-start")
        for k in range(n + 1):
            type_in("sweep-seed", 100 + k)
            time.sleep(0.3)
            before = driver.find_element(By.ID, "sweep-table").text
            t0 = time.perf_counter()
            start.click()
            first = None
            end = time.perf_counter() + 60
            while time.perf_counter() < end:
                text = driver.find_element(By.ID, "sweep-table").text
                if text != before and first is None:        # another seed: other means
                    first = time.perf_counter() - t0
                if first is not None and driver.execute_script(_TABLE_ROWS) >= steps \
                        and not driver.find_element(By.ID, "sweep-cancel").is_enabled():
                    break
                time.sleep(0.01)
            else:
                raise TimeoutError("the sweep did not finish within 60 s: "
                                   + driver.find_element(By.ID, "sweep-msg").text)
            seen = time.perf_counter() - t0
            _wait(driver, lambda: driver.execute_script("return window.__sw && window.__sw.result") is not None)
            page = driver.execute_script("return window.__sw")
            rows.append({"first": first, "result": seen, "page_first": page["first"] / 1e3,
                         "page_result": page["result"] / 1e3})
            time.sleep(0.5)
    finally:
        if driver is not None:
            driver.quit()
        stop()
    rows = rows[1:]                                   # the page's first sweep warms up
    return {k: {"median": round(statistics.median(r[k] for r in rows), 3),
                "max": round(max(r[k] for r in rows), 3)}
            for k in ("page_first", "page_result", "first", "result")} | {
        "n": len(rows), "steps": steps, "runs": runs}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=8)
    p.add_argument("--steps", type=int, default=9)
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--server", default="gunicorn", choices=("gunicorn", "serve"))
    a = p.parse_args(argv)
    print(json.dumps(measure(a.n, a.steps, a.runs, a.server), indent=2))


if __name__ == "__main__":
    main()
