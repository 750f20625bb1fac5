"""The graph editor in headless Chromium, driven by real clicks and keys (issue 12, item 8).

Positions are read back from the cytoscape instance itself (``#cyto``'s
``_cyreg.cy``, as assets/editor.js does), so what is checked is what is drawn.
"""

from __future__ import annotations

import itertools
import math
import time

import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.keys import Keys

from app import ids
from browser_page import start_dashboard, wait_until

pytestmark = pytest.mark.browser

_CY = "var cy = document.getElementById('cyto')._cyreg.cy;"


def _nodes(dash_duo) -> dict:
    """Agent id -> model position (cytoscape px) of what is drawn."""
    pairs = dash_duo.driver.execute_script(
        _CY + "return cy.nodes().map(function (n) { var p = n.position(); return [n.id(), p.x, p.y]; });")
    return {i: (x, y) for i, x, y in pairs}


def _edges(dash_duo) -> set:
    return {tuple(e) for e in dash_duo.driver.execute_script(
        _CY + "return cy.edges().map(function (e) { return [e.source().id(), e.target().id()]; });")}


def _view(dash_duo):
    return dash_duo.driver.execute_script(_CY + "return [cy.zoom(), cy.pan().x, cy.pan().y];")


def _click_model(dash_duo, x, y):
    """A real mouse click at model position (x, y) of the drawing."""
    d = dash_duo.driver
    cx, cy = d.execute_script(
        _CY + "var r = cy.container().getBoundingClientRect(); var z = cy.zoom(), p = cy.pan();"
        "return [r.left + arguments[0] * z + p.x, r.top + arguments[1] * z + p.y];", x, y)
    actions = ActionBuilder(d)                     # viewport coordinates, no element centre
    actions.pointer_action.move_to_location(int(round(cx)), int(round(cy))).click()
    actions.perform()


def _keys(dash_duo, *keys):
    chain = ActionChains(dash_duo.driver)
    mods = [k for k in keys if k in (Keys.CONTROL, Keys.SHIFT)]
    for m in mods:
        chain = chain.key_down(m)
    for k in keys:
        if k not in mods:
            chain = chain.send_keys(k)
    for m in reversed(mods):
        chain = chain.key_up(m)
    chain.perform()


def _msg(dash_duo, mid):
    return dash_duo.find_element(f"#{mid}").text


def _seg_dist(p, a, b):
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(ax + t * dx - p[0], ay + t * dy - p[1])


def test_new_graph_then_click_the_canvas_adds_agents_where_clicked(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    time.sleep(1.0)
    assert _msg(dash_duo, ids.EDITOR_MSG) == ""          # nothing said before anything was done
    dash_duo.find_element(f"#{ids.NEW_GRAPH}").click()
    wait_until(lambda: len(_nodes(dash_duo)) == 1, what="a one-agent graph")
    assert _nodes(dash_duo) == {"1": (0.0, 0.0)}
    # the rule and diagnostics still answer: one agent is its own spanning tree
    dash_duo.wait_for_text_to_equal("#diag-k", "K = 1", timeout=10)
    assert dash_duo.find_elements(f"#{ids.RUN_MSG} .msg-error") == []
    view = _view(dash_duo)
    targets = [(-110.0, -60.0), (95.0, -70.0), (10.0, 110.0)]
    for k, (x, y) in enumerate(targets, start=2):
        _click_model(dash_duo, x, y)
        wait_until(lambda: len(_nodes(dash_duo)) == k, what=f"agent {k}")
        got = _nodes(dash_duo)[str(k)]
        assert math.hypot(got[0] - x, got[1] - y) < 3.0, (got, (x, y))   # under the pointer
        assert f"added agent {k}" in _msg(dash_duo, ids.EDITOR_MSG)
    # the view did not jump: everything was in view, so nothing was refitted
    assert _view(dash_duo) == pytest.approx(view)
    # a click that only clears a selection adds nothing
    p = _nodes(dash_duo)["2"]
    _click_model(dash_duo, *p)
    wait_until(lambda: dash_duo.driver.execute_script(_CY + "return cy.$(':selected').length") == 1)
    _click_model(dash_duo, 120.0, 120.0)
    time.sleep(1.0)
    assert len(_nodes(dash_duo)) == 4


def test_plus_node_never_puts_three_in_a_row(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    dash_duo.find_element(f"#{ids.NEW_GRAPH}").click()
    wait_until(lambda: len(_nodes(dash_duo)) == 1)
    for k in range(2, 8):
        dash_duo.find_element(f"#{ids.ADD_NODE}").click()
        wait_until(lambda: len(_nodes(dash_duo)) == k, what=f"agent {k}")
    pos = _nodes(dash_duo)
    order = [pos[str(k)] for k in range(1, 8)]
    # no three added in a row are collinear: each is >= 36 px (a node and its arrow)
    # away from the line segment through the other two
    for a, b, c in zip(order, order[1:], order[2:]):
        for p, q, r in ((a, b, c), (b, a, c), (c, a, b)):
            assert _seg_dist(p, q, r) > 36.0, (p, q, r)
    # links drawn between consecutive ones do not overlap (no link passes over an agent)
    for i in range(1, 6):
        dash_duo.select_dcc_dropdown(f"#{ids.EDGE_SRC}", index=i - 1)
        dash_duo.select_dcc_dropdown(f"#{ids.EDGE_TGT}", index=i)
        dash_duo.find_element(f"#{ids.ADD_EDGE}").click()
        wait_until(lambda: len(_edges(dash_duo)) == i, what=f"link {i}")
    pos = _nodes(dash_duo)
    for s, t in _edges(dash_duo):
        for v, p in pos.items():
            if v not in (s, t):
                assert _seg_dist(p, pos[s], pos[t]) > 30.0, (s, t, v)
    for a, b in itertools.combinations(pos.values(), 2):
        assert math.dist(a, b) > 60.0


def test_delete_key_and_undo_redo_keys(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    undo, redo = (dash_duo.find_element(f"#{i}") for i in (ids.UNDO, ids.REDO))
    assert not undo.is_enabled() and not redo.is_enabled()
    _click_model(dash_duo, *_nodes(dash_duo)["2"])
    wait_until(lambda: dash_duo.driver.execute_script(_CY + "return cy.$(':selected').length") == 1)
    time.sleep(0.3)                                     # selectedNodeData is debounced 100 ms
    _keys(dash_duo, Keys.DELETE)
    wait_until(lambda: "2" not in _nodes(dash_duo), what="agent 2 deleted by the Delete key")
    assert set(_nodes(dash_duo)) == {"1", "3", "4"}
    wait_until(lambda: undo.is_enabled(), what="Undo enabled")
    # Backspace deletes a selected link
    before = _edges(dash_duo)
    s, t = sorted(before)[0]
    a, b = _nodes(dash_duo)[s], _nodes(dash_duo)[t]
    _click_model(dash_duo, (a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    wait_until(lambda: dash_duo.driver.execute_script(_CY + "return cy.edges(':selected').length") == 1)
    time.sleep(0.3)
    _keys(dash_duo, Keys.BACKSPACE)
    wait_until(lambda: _edges(dash_duo) == before - {(s, t)}, what="the link deleted by Backspace")
    # Backspace in a text field edits the field, never the graph
    _click_model(dash_duo, *_nodes(dash_duo)["3"])
    time.sleep(0.3)
    weight = dash_duo.find_element(f"#{ids.EDGE_WEIGHT}")
    weight.click()
    weight.send_keys(Keys.BACKSPACE)
    time.sleep(0.8)
    assert set(_nodes(dash_duo)) == {"1", "3", "4"}
    dash_duo.find_element(".header").click()            # focus leaves the field
    # Ctrl+Z twice: the link, then agent 2 come back; Ctrl+Shift+Z and Ctrl+Y redo
    _keys(dash_duo, Keys.CONTROL, "z")
    wait_until(lambda: _edges(dash_duo) == before, what="undo of the link deletion")
    _keys(dash_duo, Keys.CONTROL, "z")
    wait_until(lambda: set(_nodes(dash_duo)) == {"1", "2", "3", "4"}, what="undo of the agent deletion")
    assert "undone" in _msg(dash_duo, ids.EDITOR_MSG)
    wait_until(lambda: not undo.is_enabled() and redo.is_enabled(), what="only Redo enabled")
    _keys(dash_duo, Keys.CONTROL, Keys.SHIFT, "z")
    wait_until(lambda: set(_nodes(dash_duo)) == {"1", "3", "4"}, what="redo by Ctrl+Shift+Z")
    _keys(dash_duo, Keys.CONTROL, "y")
    wait_until(lambda: _edges(dash_duo) == before - {(s, t)}, what="redo by Ctrl+Y")
    wait_until(lambda: not redo.is_enabled(), what="Redo disabled at the newest step")
    # the buttons do the same
    undo.click()
    wait_until(lambda: _edges(dash_duo) == before, what="undo by the button")
    assert set(_nodes(dash_duo)) == {"1", "3", "4"}


def test_fields_are_labelled(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    d = dash_duo.driver
    for cid, word in ((ids.PRESET_N, "size n"), (ids.PRESET_SEED, "seed"), (ids.EDGE_WEIGHT, "weight")):
        label = d.execute_script("var l = document.getElementById(arguments[0]).labels;"
                                 "return l && l.length ? l[0] : null;", cid)
        assert label is not None and label.text == word and label.is_displayed()
        # the label is the field's accessible name (what a screen reader says)
        node = d.execute_cdp_cmd("DOM.getDocument", {})
        q = d.execute_cdp_cmd("DOM.querySelector", {"nodeId": node["root"]["nodeId"], "selector": f"#{cid}"})
        ax = d.execute_cdp_cmd("Accessibility.getPartialAXTree", {"nodeId": q["nodeId"],
                                                                   "fetchRelatives": False})
        names = [n.get("name", {}).get("value") for n in ax["nodes"]]
        assert word in names


def _type(dash_duo, cid, value):
    el = dash_duo.find_element(f"#{cid}")
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(Keys.DELETE)
    if value != "":
        el.send_keys(str(value))


def test_out_of_range_fields_get_a_message_and_change_nothing(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    # a ring has no seed (its box is disabled): the seed's range is tried on a random preset
    for preset, n, seed, word, allowed in ((2, 1, 0, "size n", "from 2 to 60"),
                                           (2, 100, 0, "size n", "from 2 to 60"),
                                           (4, 6, -1, "seed", "from 0 to"),
                                           (4, 6, 1.5, "seed", "from 0 to")):
        dash_duo.select_dcc_dropdown(f"#{ids.PRESET}", index=preset)   # directed ring, random tree
        wait_until(lambda: dash_duo.find_element(f"#{ids.PRESET_N}").is_enabled(), what="size n enabled")
        _type(dash_duo, ids.PRESET_N, n)
        if preset == 4:
            _type(dash_duo, ids.PRESET_SEED, seed)
        dash_duo.find_element(f"#{ids.PRESET_LOAD}").click()
        dash_duo.wait_for_contains_text(f"#{ids.PRESET_MSG}", f"got {n if word == 'size n' else seed}",
                                        timeout=10)
        text = _msg(dash_duo, ids.PRESET_MSG)
        assert text.startswith(word) and allowed in text
        assert set(_nodes(dash_duo)) == {"1", "2", "3", "4"}        # Example 1 stays
    # a good size loads
    dash_duo.select_dcc_dropdown(f"#{ids.PRESET}", index=2)          # directed ring
    _type(dash_duo, ids.PRESET_N, 5)
    dash_duo.find_element(f"#{ids.PRESET_LOAD}").click()
    wait_until(lambda: len(_nodes(dash_duo)) == 5, what="the 5-ring")
    edges = _edges(dash_duo)
    # weights: -3, 0 and nothing are refused beside the weight box; no link is added
    dash_duo.select_dcc_dropdown(f"#{ids.EDGE_SRC}", index=0)
    dash_duo.select_dcc_dropdown(f"#{ids.EDGE_TGT}", index=2)
    for w, got in ((-3, "got -3"), (0, "got 0"), ("", "got nothing")):
        _type(dash_duo, ids.EDGE_WEIGHT, w)
        dash_duo.find_element(f"#{ids.ADD_EDGE}").click()
        dash_duo.wait_for_contains_text(f"#{ids.EDITOR_MSG}", got, timeout=10)
        assert _msg(dash_duo, ids.EDITOR_MSG).startswith("weight: must be")
        assert "> 0" in _msg(dash_duo, ids.EDITOR_MSG)
        assert _edges(dash_duo) == edges
    _type(dash_duo, ids.EDGE_WEIGHT, 2.5)
    dash_duo.find_element(f"#{ids.ADD_EDGE}").click()
    wait_until(lambda: len(_edges(dash_duo)) == len(edges) + 1, what="the good link")


def _cell(dash_duo, row, col):
    return dash_duo.find_element(
        f"#{ids.MATRIX} td[data-dash-row='{row}'][data-dash-column='{col}']")


def test_every_bad_matrix_cell_is_marked_and_named(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    d = dash_duo.driver
    colour = _cell(dash_duo, 0, "2").value_of_css_property("background-color")
    links = _edges(dash_duo)
    for row, col, text in ((0, "3", "-2"), (2, "3", "5"), (3, "1", "-0.5")):
        cell = _cell(dash_duo, row, col)
        cell.click()
        ActionChains(d).send_keys(text, Keys.ENTER).perform()
        time.sleep(0.5)
    dash_duo.wait_for_contains_text(f"#{ids.MATRIX_MSG}", "3 bad cells", timeout=10)
    msg = _msg(dash_duo, ids.MATRIX_MSG)
    for name in ("a[1, 3]", "a[3, 3]", "a[4, 1]"):
        assert name in msg
    assert "last good graph" in msg
    for row, col in ((0, "3"), (2, "3"), (3, "1")):
        assert _cell(dash_duo, row, col).value_of_css_property("background-color") != colour
    assert _cell(dash_duo, 0, "2").value_of_css_property("background-color") == colour
    assert _edges(dash_duo) == links                                # the last good graph
    # (text in a numeric cell never reaches the server: the table itself refuses it)


def test_editor_tools_container_holds_the_editing_and_nothing_else(dash_duo):
    start_dashboard(dash_duo, cyto=True)
    d = dash_duo.driver
    inside = d.execute_script(
        "var t = document.getElementById(arguments[0]); return arguments[1].map(function (i) {"
        " var e = document.getElementById(i); return !!e && t.contains(e); });",
        ids.EDITOR_TOOLS, [ids.ADD_NODE, ids.NEW_GRAPH, ids.UNDO, ids.EDGE_WEIGHT, ids.UPLOAD,
                           ids.DOWNLOAD_BTN, ids.MATRIX, ids.PRESET, ids.CYTO, ids.PLAY_BTN])
    assert inside == [True] * 7 + [False] * 3
    assert "editor-tools" in dash_duo.find_element(f"#{ids.EDITOR_TOOLS}").get_attribute("class")
    # hidden (as presentation mode will hide it), a canvas click and the Delete key edit nothing
    d.execute_script("document.getElementById(arguments[0]).style.display = 'none';", ids.EDITOR_TOOLS)
    _click_model(dash_duo, 100.0, 100.0)
    _click_model(dash_duo, *_nodes(dash_duo)["1"])
    time.sleep(0.3)
    _keys(dash_duo, Keys.DELETE)
    time.sleep(1.0)
    assert set(_nodes(dash_duo)) == {"1", "2", "3", "4"}
