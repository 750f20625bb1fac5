"""Issue 17, "a lesson without traps": presenting, every statistic reads on one line and can
be seen.

Example 2 under the per-agent rule seyboth, presenting at 1366×768: eleven of its 18
statistics rows took two lines ("distinct broadcast instants after t = 0", "min inter-event
time (all agents)", "value reached ξᵀx(t_final)", "parameters" and the seven "agent i" rows:
label and value side by side needed up to 500 px, the column had 353), the value going to
the line below. Measured from the DOM (bounding boxes, unscrolled) in headless Chromium, on
the lesson's three graphs under a centralised rule (thm5, thm9) and the per-agent rules
seyboth and seyboth-dyn, at 1366×768 (and the longest tables at 1920×1080):

* every row's label and value each on one line, the value's line the label's (same top),
  the row one line high, at least 18 px;
* every row inside the viewport, or the column scrollable (its scrollbar drawn) and itself
  inside the viewport;
* a shortened label shows its full name, the CLI's, on hover (the table's tooltip); the files keep it.
"""

from __future__ import annotations

import pytest

from browser_page import wait_until
from test_lesson_rest_browser import _open
from test_presentation_room_browser import _present, _settled

pytestmark = pytest.mark.browser

GRAPHS = {"example1": "graph=example1", "example2": "graph=example2", "ring40": "graph=ring%3A40"}
RULES = {"thm5": "rule=thm5&gamma=0.9", "thm7": "rule=thm7&gamma=0.9", "thm9": "rule=thm9&gamma=0.9",
         "seyboth": "rule=seyboth", "seyboth-dyn": "rule=seyboth-dyn"}
#: the lesson's graphs under a centralised rule (thm5 needs a strongly connected graph:
#: Example 2 is reducible, its Theorem 5 is Theorem 7) and the per-agent rules
CASES = [(g, r) for g in GRAPHS for r in (("thm7" if g == "example2" else "thm5"), "thm9", "seyboth",
                                          "seyboth-dyn")]
SIZES = [(1366, 768), (1920, 1080)]
#: every case at 1366×768; at 1920×1080, with 1.6 times its room, the longest tables (a
#: per-agent run's) and one centralised (the suite's time: each case opens a page)
SIZED = [(c, SIZES[0]) for c in CASES] + [(c, SIZES[1]) for c in
                                          (("example1", "thm5"), ("example2", "seyboth-dyn"),
                                           ("ring40", "seyboth"))]
#: a stop's reason and advice are sentences: they may wrap, inside their cell, from the label's line
SENTENCES = ("why it stopped", "what may decide it")

_ROWS = """function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }
    function lines(cell) {             /* the distinct line tops of a cell's text, its first top */
      var tops = [], walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
      while (walk.nextNode()) {
        if (!walk.currentNode.textContent.trim()) { continue; }
        var r = document.createRange(); r.selectNodeContents(walk.currentNode);
        Array.from(r.getClientRects()).forEach(function (b) {
          if (b.width > 0 && !tops.some(function (t) { return Math.abs(t - b.top) < 4; })) { tops.push(b.top); }
        });
      }
      tops.sort(function (a, b) { return a - b; });
      return tops;
    }
    var cell = document.getElementById('stats-cell'), cs = getComputedStyle(cell);
    var p = document.querySelector('#fig-lyap .js-plotly-plot');
    return {font: p && p.layout.font && p.layout.font.size, vh: innerHeight, vw: innerWidth, scroll: scrollY,
            cell: box(cell), overflow: cs.overflowY, scrollH: cell.scrollHeight, clientH: cell.clientHeight,
            bar: cell.offsetWidth - cell.clientWidth - parseFloat(cs.borderLeftWidth) - parseFloat(cs.borderRightWidth),
            rows: Array.from(cell.querySelectorAll('tr')).filter(function (r) {
              return r.querySelector('td') && r.getClientRects().length; }).map(function (r) {
              var tds = Array.from(r.querySelectorAll('td')).filter(function (d) { return d.getClientRects().length; });
              var t = tds.map(lines), st = getComputedStyle(tds[0]);
              return {text: r.innerText.replace(/\\s+/g, ' ').trim(), box: box(r), tops: t,
                      line: parseFloat(st.lineHeight) || 1.25 * parseFloat(st.fontSize),
                      px: Math.min.apply(null, tds.map(function (d) { return parseFloat(getComputedStyle(d).fontSize); }))}; })};"""


def _rows(br):
    return _settled(br, _ROWS, lambda g: g["font"] == 18 and len(g["rows"]) >= 8, timeout=30)


@pytest.mark.parametrize("case, size", SIZED,
                         ids=["-".join(c) + f"-{w}x{h}" for c, (w, h) in SIZED])
def test_presenting_every_statistic_is_one_line_and_in_view(dash_duo, case, size):
    """Each row's label and value on one line (the value's top the label's, the row one line
    high), at least 18 px; each row inside the viewport, or the column (itself inside it)
    scrollable with its scrollbar drawn. On the old code Example 2 under seyboth at 1366×768
    had eleven rows of two lines, the value under its label."""
    graph, rule = case
    br = dash_duo
    ties = "&ties=simultaneous" if rule.startswith("seyboth") and graph == "example2" else ""  # the gallery's link
    _open(br, f"{RULES[rule]}&{GRAPHS[graph]}{ties}", size=size)
    _present(br)
    got = _rows(br)
    vh, cell = got["vh"], got["cell"]
    assert got["scroll"] == 0 and (got["vw"], vh) == size, got
    assert cell[1] >= 0 and cell[3] <= vh + 0.5, ("the statistics column past the fold", cell, vh)
    scrollable = got["overflow"] in ("auto", "scroll") and got["scrollH"] > got["clientH"] + 1
    for r in got["rows"]:
        assert r["px"] >= 18, r
        assert all(abs(t[0] - r["tops"][0][0]) < 2 for t in r["tops"]), ("a value off its label's line", r)
        if not r["text"].startswith(SENTENCES):
            for tops in r["tops"]:
                assert len(tops) == 1, ("a label or value on two lines", r)
            assert r["box"][3] - r["box"][1] < 1.5 * r["line"] + 8, ("a row higher than one line", r)
        if r["box"][3] > vh + 0.5 or r["box"][3] > cell[3] + 0.5:
            assert scrollable and got["bar"] > 2, ("a row cut, the column not visibly scrollable", r, got)
    if graph == "example2" and size == SIZES[0] and rule.startswith("seyboth"):
        assert scrollable and got["bar"] > 2, got   # more rows than room: scrolls, with its bar


_TIP = """var t = document.querySelector('#stats .dash-tooltip');
    return t && t.getClientRects().length ? t.innerText.trim() : null;"""


def test_a_shortened_statistic_keeps_its_full_name(dash_duo):
    """Example 2 under seyboth: a label shortened for the room shows its full name, the
    CLI's, on hover; the counts keep the CLI's names; normal mode keeps its density (13 px
    cells)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    br = dash_duo
    _open(br, f"{RULES['seyboth']}&{GRAPHS['example2']}&ties=simultaneous", size=SIZES[0])
    normal = br.driver.execute_script(_ROWS)
    assert max(r["px"] for r in normal["rows"]) <= 14, normal["rows"][:2]
    _present(br)
    texts = " | ".join(r["text"] for r in _rows(br)["rows"])
    assert "broadcasts after t = 0 134" in texts and "broadcasts (t = 0 included) 141" in texts, texts
    assert "agent 3 21 · 0.05144" in texts and "per agent broadcasts · min gap" in texts, texts
    for short, full in (("instants after t = 0", "distinct broadcast instants after t = 0"),
                        ("min gap", "min inter-event time (all agents)"),
                        ("ξᵀx(t_final)", "value reached ξᵀx(t_final)")):
        cell = br.driver.find_element(
            By.XPATH, f"//*[@id='stats']//td[@data-dash-column='quantity'][normalize-space(.)='{short}']")
        br.driver.execute_script("arguments[0].scrollIntoView({block: 'nearest'})", cell)
        ActionChains(br.driver).move_to_element(cell).perform()
        wait_until(lambda: br.driver.execute_script(_TIP) == full, timeout=5,
                   what=f"{short!r}'s full name on hover")
