"""The rule registry: every registered rule is checked the moment it is registered."""

import numpy as np
import pytest

from consensus import (RULES, ParameterError, RuleNotApplicableError, UnknownRuleError,
                       make_rule, simulate)
from consensus.network.presets import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, random_symmetric
from consensus.centralised.rules import ALIASES, FAMILIES
from consensus.centralised.rules.base import GraphClass

EXAMPLES = {"example1": (example1(), EXAMPLE1_X0), "example2": (example2(), EXAMPLE2_X0)}
SYM = random_symmetric(6, seed=2)

# Which rule ids the paper's theorems cover on each example (Section 5 and Remarks).
APPLIES = {
    "example1": {"thm1", "thm4", "thm5", "thm7", "cor1", "cor2", "cor3", "cor6", "thm6", "thm8",
                 "thm9", "continuous"},
    "example2": {"thm4", "thm7", "cor2", "cor6", "thm8", "thm9", "continuous"},
}


def test_every_id_of_the_contract_is_registered():
    contract = {"thm1", "thm4", "thm5", "thm7", "cor1", "cor2", "cor3", "cor6", "thm6", "thm8",
                "cor4", "thm9", "cor5", "continuous", "dimarogonas", "dimarogonas_self"}
    assert set(RULES) == contract
    assert set(ALIASES.values()) <= contract
    assert sorted(i for ids in FAMILIES.values() for i in ids) == sorted(contract)


def test_the_lazy_registry_names_each_class_and_family_as_the_class_does():
    """``RULES`` imports a rule's module on first use (issue 20); its table of modules and
    families must say what the classes say, and a module is loaded only when asked for."""
    import subprocess
    import sys

    from consensus.centralised.rules.base import Rule
    from consensus.centralised.rules.registry import _WHERE

    for rule_id, (module, name, family) in _WHERE.items():
        cls = RULES[rule_id]
        assert (cls.__module__, cls.__name__, cls.id, cls.family) == (
            f"consensus.centralised.rules.{module}", name, rule_id, family)
        assert issubclass(cls, Rule)
    assert FAMILIES == {f: [r for r in RULES if RULES[r].family == f]
                        for f in dict.fromkeys(RULES[r].family for r in RULES)}
    assert dict(RULES) == {r: RULES[r] for r in RULES} and len(RULES) == len(_WHERE)
    assert "nosuch" not in RULES and RULES.get("nosuch") is None
    code = ("import sys\nfrom consensus import make_rule, RULES\nmake_rule('thm5')\n"
            "assert 'thm9' in RULES and list(RULES)[0] == 'thm1'\n"
            "print(sorted(m.rsplit('.', 1)[1] for m in sys.modules "
            "if m.startswith('consensus.centralised.rules.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["['base',", "'error_norm',", "'registry']"], out.stdout


@pytest.mark.parametrize("rule_id", list(RULES))
def test_rule_metadata(rule_id):
    cls = RULES[rule_id]
    assert cls.id == rule_id
    for attr in ("name", "family", "theorem", "equation", "mode", "condition_tex"):
        assert getattr(cls, attr), attr
    assert cls.requires in (GraphClass.STRONGLY_CONNECTED, GraphClass.SPANNING_TREE,
                            GraphClass.SYMMETRIC, GraphClass.ANY)


@pytest.mark.parametrize("rule_id", list(RULES))
@pytest.mark.parametrize("gamma", [0.0, 1.0, -0.1, 1.5, float("nan"), "x"])
def test_gamma_outside_open_unit_interval_is_refused(rule_id, gamma):
    with pytest.raises(ParameterError, match="gamma"):
        make_rule(rule_id, gamma=gamma)


@pytest.mark.parametrize("rule_id", list(RULES))
@pytest.mark.parametrize("example", list(EXAMPLES))
def test_rule_on_paper_examples(rule_id, example):
    """Runs where its theorem applies; elsewhere a named class error with a suggestion."""
    graph, x0 = EXAMPLES[example]
    rule = make_rule(rule_id, gamma=0.9)
    if rule_id in APPLIES[example]:
        assert rule.applicability(graph.diagnostics) is None
        res = simulate(graph, rule, x0)
        assert res.status == "converged"
        assert np.allclose(res.x_final, res.consensus_value, atol=1e-3)
    else:
        reason = rule.applicability(graph.diagnostics)
        assert reason
        with pytest.raises(RuleNotApplicableError, match=r"needs .* use \w+"):
            simulate(graph, rule, x0)


@pytest.mark.parametrize("rule_id, expected", [
    ("thm1", "use thm4"), ("thm5", "use thm7"), ("cor1", "use cor2"), ("cor3", "use cor6"),
    ("thm6", "use thm8"),
])
def test_irreducible_rule_on_reducible_graph_suggests_reducible_variant(rule_id, expected):
    with pytest.raises(RuleNotApplicableError, match=f"reducible with 2 SCCs; {expected}"):
        simulate(example2(), rule_id, EXAMPLE2_X0)


def test_cor5_on_asymmetric_graph_names_the_class():
    with pytest.raises(RuleNotApplicableError, match="symmetric.*not symmetric"):
        simulate(example1(), "cor5", EXAMPLE1_X0)


@pytest.mark.parametrize("rule_id", ["cor4", "cor5", "dimarogonas", "dimarogonas_self", "thm5"])
def test_symmetric_rules_run_on_symmetric_graphs(rule_id):
    res = simulate(SYM, rule_id, seed=1, gamma=0.95)
    assert res.status == "converged"


def test_unknown_rule():
    with pytest.raises(UnknownRuleError, match="unknown rule 'thm99'.*thm1"):
        make_rule("thm99")


def test_aliases_build_the_same_rule():
    assert make_rule("error_norm_self") == make_rule("thm5")


def test_a_out_of_range_states_the_range():
    with pytest.raises(ParameterError, match=r"need 0 < a < 2λ₂/β_m = 0\.1332"):
        simulate(example1(), "thm5", EXAMPLE1_X0, a=0.5)


def test_a_per_scc_on_reducible_graph():
    res = simulate(example2(), "thm7", EXAMPLE2_X0, a=(0.05, 0.08))
    assert res.status == "converged" and res.to_dict()["a"] == [0.05, 0.08]
    with pytest.raises(ParameterError, match="SCC 2"):
        simulate(example2(), "thm7", EXAMPLE2_X0, a=(0.05, 0.5))
    with pytest.raises(ParameterError, match="3 values for a graph with 2 SCCs"):
        simulate(example2(), "thm7", EXAMPLE2_X0, a=(0.05, 0.05, 0.05))


@pytest.mark.parametrize("rule_id", ["thm6", "cor3", "thm9", "continuous"])
def test_a_is_refused_by_rules_without_it(rule_id):
    with pytest.raises(ParameterError, match="has no parameter a"):
        make_rule(rule_id, a=0.05)


def test_cor5_gamma_below_band_minimum():
    from consensus.network.presets import path_graph

    g = path_graph(6)  # alpha_m / alpha_2 is large: the band is empty for small gamma
    al = g.diagnostics.alphas
    gmin = (al[-1] - al[1]) / (al[-1] + al[1])
    with pytest.raises(ParameterError, match="gamma >= "):
        simulate(g, "cor5", seed=0, gamma=gmin * 0.9)
    res = simulate(g, "cor5", seed=0, gamma=min(0.99, gmin * 1.01 + 0.01))
    assert res.status == "converged"


def test_periodic_period_above_bound_is_refused():
    with pytest.raises(ParameterError, match="exceeds the bound of Theorem 9"):
        simulate(example1(), make_rule("thm9", gamma=0.9, period=0.2), EXAMPLE1_X0)
    res = simulate(example1(), make_rule("thm9", gamma=0.9, period=0.05), EXAMPLE1_X0)
    assert np.allclose(np.diff(res.event_times), 0.05)


def test_rules_are_frozen():
    rule = make_rule("thm5")
    with pytest.raises(Exception):
        rule.gamma = 0.5
