"""A row of Tables 4 and 5 runs in the kernel's plain-Python form (issue 20, start-up).

``reproduce --table 4`` loaded numba and its cached event loop (0.3-0.45 CPU s) for four
batches of 50 runs on 4 agents (0.04 s of compiled work). A batch of at most
``compiled.SMALL_RUNS`` runs of at most ``compiled.SMALL_AGENTS`` agents now takes the
plain form when the compiled one is not loaded: the same source, so every run's metrics
are the compiled loop's to the last bit (the numpy loop's differ in the last digits,
which the table's JSON would show). While the dashboard warms the compiled loop, such a
batch keeps taking the numpy loop (vectorised over the runs).
"""

import numpy as np
import pytest

from consensus import example1, example2, make_rule
from consensus.analysis.experiments import initial_states
from consensus.centralised import compiled
from consensus.centralised.batch import simulate_batch
from consensus.centralised.event_loop import choose_backend

needs_numba = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")


def _choice(g, runs, monkeypatch, ready=False, warming=False):
    rule = make_rule("thm5")
    X0 = initial_states(g.n_agents, runs, 0)
    state = rule.prepare(g, X0[0])
    monkeypatch.setitem(compiled._STATE, "ready", ready)
    monkeypatch.setitem(compiled._STATE, "warming", warming)
    return choose_backend("auto", rule, state, X0)[0]


@needs_numba
def test_which_loop_a_batch_takes(monkeypatch):
    g = example1()
    assert _choice(g, 50, monkeypatch) == "python"              # a row of Table 4
    assert _choice(g, compiled.SMALL_RUNS, monkeypatch) == "python"
    assert _choice(g, compiled.SMALL_RUNS + 1, monkeypatch) == "numba"
    assert _choice(g, 9 * 50, monkeypatch) == "numba"            # a gamma table
    assert _choice(g, 50, monkeypatch, ready=True) == "numba"    # loaded already: used
    assert _choice(g, 50, monkeypatch, warming=True) == "numpy"  # the dashboard warming
    assert _choice(g, 1, monkeypatch, warming=True) == "python"


@needs_numba
@pytest.mark.parametrize("g, rules", [(example1, ("thm5", "cor3", "thm6", "thm9")),
                                      (example2, ("thm7", "cor6", "thm8", "thm9"))])
def test_a_table_row_is_the_compiled_loops_to_the_last_bit(monkeypatch, g, rules):
    g = g()
    X0 = initial_states(g.n_agents, 50, 0)
    compiled.warm()
    for rid in rules:
        rule = make_rule(rid, gamma=0.9)
        monkeypatch.setenv("ETC_EVENT_LOOP", "numba")
        fast = simulate_batch(g, [rule] * len(X0), X0, keep_final=False)
        monkeypatch.setenv("ETC_EVENT_LOOP", "auto")
        monkeypatch.setitem(compiled._STATE, "ready", False)
        plain = simulate_batch(g, [rule] * len(X0), X0, keep_final=False)
        monkeypatch.setitem(compiled._STATE, "ready", True)
        a, b = plain.metrics_rows(), fast.metrics_rows()
        for col in a[0]:                   # NaN == NaN here (a run with one instant)
            np.testing.assert_array_equal([r[col] for r in a], [r[col] for r in b], err_msg=rid)
        np.testing.assert_array_equal(plain.T1, fast.T1)
