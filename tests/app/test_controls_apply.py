"""Controls that apply or are disabled (issue 17, trap 6).

Under a per-agent rule γ and a stayed enabled and did nothing (γ = 0.3 under seyboth
changed nothing; the CLI refuses: "rule seyboth has no gamma"); a drawn graph that
briefly lost its spanning tree switched Theorem 5 to Theorem 9, and the message went
with the next edit while Theorem 9 stayed; the preset box said "Example 1" on an
edited or uploaded graph.
"""

from __future__ import annotations

import pytest
from dash import no_update

from app import ids
from app.callbacks.graph_editor import apply_edit, shown_preset
from app.compute.simulation import preset_graph
from app.editor import editing
from app.state import graph_to_store
from consensus import ConsensusError, example1, example2

from callback_harness import call, dash_app  # noqa: F401  (fixtures)

FIELDS = f"{ids.GAMMA_SLIDER}.disabled"


def _fields(call, rule_id, compared=None, tab="simulate"):
    g_slider, g_input, g_title, g_why, a_input, a_title, a_why = call(
        FIELDS, "rule.value", rule_id, compared or [], tab)
    assert g_slider == g_input
    return {"gamma": (g_input, g_title, g_why), "a": (a_input, a_title, a_why)}


def _why_text(why):
    return "" if why == "" else f"{why.children} | {why.title}"


def test_gamma_and_a_are_disabled_under_a_per_agent_rule_with_the_reason(call):
    for rid in ("seyboth", "dfj-dist", "dfj-dyn", "seyboth-dyn"):
        f = _fields(call, rid)
        for name, symbol in (("gamma", "γ"), ("a", "a")):
            disabled, title, why = f[name]
            assert disabled is True
            assert title.startswith(f"{symbol} is not used by the per-agent rule {rid}")
            assert _why_text(why) == f"not used | {title}"         # beside, and on hover


def test_a_is_disabled_where_no_error_norm_rule_runs_and_gamma_stays(call):
    f = _fields(call, "thm5")
    assert f["gamma"][0] is False and f["a"][0] is False and f["a"][2] == ""
    f = _fields(call, "cor1")
    assert f["gamma"][0] is False and f["gamma"][2] == ""
    assert f["a"][0] is True and "Corollary 1" in f["a"][1] and "error-norm" in f["a"][1]


def test_on_compare_the_ticked_rules_decide(call):
    # seyboth chosen on Simulate, but Compare runs Theorem 5 too: γ and a apply there
    f = _fields(call, "seyboth", ["thm5", "seyboth"], "compare")
    assert f["gamma"][0] is False and f["a"][0] is False
    f = _fields(call, "thm5", ["seyboth", "dfj-dist"], "compare")
    assert f["gamma"][0] is True and "seyboth, dfj-dist" in f["gamma"][1]


def _rules(call, graph, current, shown=None):
    out = call("rule.options", "graph-store.data", graph_to_store(graph), current, 0.9,
               [current], current, shown)
    _, value, msg, *_ = out
    return value, msg


def test_a_graph_that_briefly_loses_its_spanning_tree_switches_back_and_says_so(call):
    g = example1()
    lost, _ = editing.add_node(g)                          # an agent nobody reaches
    assert not lost.diagnostics.has_spanning_tree
    value, msg = _rules(call, lost, "thm5")
    assert value != "thm5"
    assert msg.children.startswith("Theorem 5 does not apply here") and "switched to" in msg.children
    shown = msg.to_plotly_json()
    # another edit that still has no spanning tree: the message stays, the rule too
    lost2, _ = editing.add_node(lost)
    value2, msg2 = _rules(call, lost2, value, shown)
    assert value2 == value and msg2.children.startswith("Theorem 5 does not apply here")
    # the spanning tree is back: Theorem 5 again, said beside the rule
    back, msg3 = _rules(call, g, value2, msg2.to_plotly_json())
    assert back == "thm5"
    assert msg3.children == f"Theorem 5 applies again: switched back from {_theorem(value)}"
    # once the user picked another rule (the browser cleared the message: app/callbacks/stale.py),
    # that rule is the user's: it stays when the spanning tree comes back
    assert _rules(call, g, "thm8", "") == ("thm8", "")


def _theorem(rule_id):
    from consensus import RULES

    return RULES[rule_id].theorem


def test_the_preset_box_says_custom_on_an_edited_or_uploaded_graph():
    g = example1()
    assert shown_preset(g, "example1", 6, 0) is no_update
    edited, _ = editing.add_node(g)
    assert shown_preset(edited, "example1", 6, 0) == "custom"
    assert shown_preset(example2(), "example1", 6, 0) == "example2"     # an upload of Example 2
    ring = preset_graph("ring", 6, 0)
    assert shown_preset(ring, "ring", 6, 0) is no_update
    # the size box follows the loaded graph: what it held before does not make a ring custom
    assert shown_preset(ring, "ring", 7, 0) is no_update
    assert shown_preset(editing.add_node(ring)[0], "ring", 7, 0) == "custom"
    from app.components.graph_editor import PRESET_OPTIONS

    custom = [o for o in PRESET_OPTIONS if o["value"] == "custom"]
    assert custom and custom[0]["disabled"] and "Custom" in custom[0]["label"]


def test_load_with_custom_in_the_box_asks_for_a_preset():
    with pytest.raises(ConsensusError, match="choose a graph to load"):
        apply_edit(ids.PRESET_LOAD, example1(), preset="custom", n=6, seed=0)


@pytest.mark.parametrize("graph, shown", [("ring:40", "ring"), ("star:9", "star"),
                                          ("ring:200", "custom")])
def test_a_generated_graph_from_a_link_is_named_with_its_size(graph, shown):
    """A ``?graph=ring:40`` link said "Custom graph" with 6 in the size box; the box now
    names the ring (a ring or star of any size the presets draw, up to 60) and the size box
    shows its 40 agents (the callback returns the graph's size beside the name)."""
    from consensus.readwrite.spec import parse_graph_spec

    g = parse_graph_spec(graph)        # what a share link's graph= builds
    for before in ("example1", "custom", "tree"):
        assert shown_preset(g, before, 6, 0) == shown, (graph, before)


@pytest.mark.parametrize("preset, n_off, seed_off", [
    ("example1", True, True), ("example2", True, True), ("custom", True, True),
    ("ring", False, True), ("star", False, True), ("tree", False, False), ("scc", False, False),
    ("sym", False, False)])
def test_size_and_seed_are_disabled_with_a_reason_where_the_preset_has_none(preset, n_off, seed_off):
    """The size box said 6 and stayed enabled on Example 1, Example 2 and a custom graph,
    which have their own size; the seed, on a ring or star, which draw nothing at random.
    Each disabled field is named in the note beside them, the reason on hover."""
    from app.components.graph_editor import preset_fields

    n_dis, seed_dis, note, why = preset_fields(preset)
    assert (n_dis, seed_dis) == (n_off, seed_off)
    if n_off or seed_off:
        assert "not used" in note and ("n," in note) == n_off and "seed" in note
        assert why and "appl" in why
    else:
        assert note == "" and why == ""


def test_a_ring_loads_whatever_its_disabled_seed_box_holds():
    """The seed box is disabled on a ring (it has no randomness); a bad seed left in it from
    a random preset ("1.5") refused the ring's Load ("seed: must be ..."). It is not read."""
    g, text = apply_edit(ids.PRESET_LOAD, example1(), preset="ring", n=5, seed=1.5)[:2]
    assert g.n_agents == 5 and "5 agents" in text
    with pytest.raises(ConsensusError, match="seed"):
        apply_edit(ids.PRESET_LOAD, example1(), preset="tree", n=5, seed=1.5)
