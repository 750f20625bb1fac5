"""Every tab of the dashboard at a projector's 1366×768, in normal and presentation mode,
on the lesson's three graphs (issue 17: "a screenshot of each tab ... taken and looked at").

``python -m benchmarks.gallery [--out docs/figures/gallery]`` starts ``etc-consensus serve``
on a free loopback port and opens, in Debian's headless Chromium (no GPU), the share links

* Example 1 under Theorem 5 (γ = 0.9),
* Example 2 under Seyboth's per-agent rule (simultaneous ties),
* a 40-agent directed ring under Theorem 5 (γ = 0.9),

and for each, in normal and then presentation mode, saves the Simulate tab as it opens,
the Compare tab after Run (Theorem 5, Corollary 3 and Theorem 9, the page's default
choice), and the Sweep tab after a 9 γ × 20 runs sweep: ``<graph>-<mode>-<tab>.png``,
18 files, listed in docs/GALLERY.md. Needs /usr/bin/chromium and chromedriver.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from benchmarks.screenshots import ROOT, _until, dashboard_in_browser

SCENARIOS = (
    ("example1", "rule=thm5&gamma=0.9&graph=example1"),
    ("example2-seyboth", "rule=seyboth&graph=example2&ties=simultaneous"),
    ("ring40", "rule=thm5&gamma=0.9&graph=ring%3A40"),
)
TABS = (("simulate", "Simulate"), ("compare", "Compare rules"), ("sweep", "Sweep"))


def _tab(d, label):
    from selenium.webdriver.common.by import By

    d.find_element(By.XPATH, "//*[contains(concat(' ', normalize-space(@class), ' '), ' tab ')"
                             f" and normalize-space(.)='{label}']").click()
    time.sleep(0.5)


def _set_mode(d, presenting: bool):
    """Presentation mode on or off (the page keeps the last choice across loads, so the
    state is read first), one click, then wait until the page says so."""
    from selenium.webdriver.common.by import By

    state = "return document.getElementById('page').classList.contains('presenting')"
    for _ in range(3):
        if bool(d.execute_script(state)) == presenting:
            return
        d.find_element(By.ID, "present-btn").click()
        try:
            _until(d, state if presenting else state.replace("return ", "return !"), 10)
            return
        except RuntimeError:
            continue
    raise RuntimeError(f"presentation mode did not turn {'on' if presenting else 'off'}")


def _fill_sweep(d):
    from selenium.webdriver.common.by import By

    for field, value in (("sweep-steps", "9"), ("sweep-runs", "20")):
        box = d.find_element(By.ID, field)
        box.clear()
        box.send_keys(value)
    d.find_element(By.ID, "sweep-start").click()
    _until(d, "const f = document.querySelector('#fig-sweep .main-svg');"
              " return !!f && document.querySelectorAll('#fig-sweep .scatterlayer .trace').length > 0",
           120)


def shrink(path: Path) -> None:
    """The screenshot at ``path`` as a 256-colour PNG (they are kept in git: about a third
    of Chromium's truecolour PNG's size, the text as sharp; the plots' few colours survive)."""
    from PIL import Image

    with Image.open(path) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(path, optimize=True)


def take(out: Path) -> list[Path]:
    from selenium.webdriver.common.by import By

    out.mkdir(parents=True, exist_ok=True)
    saved = []
    with dashboard_in_browser() as (d, url):
        for name, query in SCENARIOS:
            for mode in ("normal", "presentation"):
                d.get(f"{url}?{query}")
                _until(d, "return !!document.querySelector('#fig-traj .main-svg')", 60)
                time.sleep(2.0)
                _set_mode(d, mode == "presentation")
                time.sleep(1.5)
                for tab, label in TABS:
                    _tab(d, label)
                    if tab == "compare":
                        d.find_element(By.ID, "compare-run").click()
                        # its traces drawn (beyond 12 agents drawn it has no legend)
                        _until(d, "return !!document.querySelector("
                                  "'#fig-compare .main-svg .scatterlayer .trace')", 60)
                    elif tab == "sweep":
                        _fill_sweep(d)
                    time.sleep(1.5)
                    saved.append(out / f"{name}-{mode}-{tab}.png")
                    d.save_screenshot(str(saved[-1]))
                    shrink(saved[-1])
    return saved


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "gallery")
    args = p.parse_args(argv)
    for path in take(args.out):
        print(path)


if __name__ == "__main__":
    main()
