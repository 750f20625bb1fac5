"""The dashboard warms the compiled event loop off the interactive path (issue 23).

Each web process starts a background thread at its first request; until it is done, the
engine's "auto" loop is the numpy one (the kernel's plain-Python form for the paper's
small examples: the same answer as the compiled loop's), so no request waits for
numba's compiler.
"""

import time

import numpy as np
import pytest

from consensus import EXAMPLE1_X0, example1, make_rule
from consensus.centralised import compiled
from consensus.centralised.event_loop import choose_backend

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")


def test_the_first_request_starts_the_warm_up_and_requests_do_not_wait(monkeypatch):
    from app.server import create_app

    started = []
    monkeypatch.setattr(compiled, "warm_in_background", lambda: started.append(1))
    client = create_app().server.test_client()
    assert client.get("/").status_code == 200
    assert client.get("/").status_code == 200
    assert started == [1]  # once per process


def test_while_warming_the_auto_loop_is_numpy(monkeypatch):
    from consensus.network.presets import directed_ring

    rule = make_rule("thm5")
    g = directed_ring(compiled.SMALL_AGENTS + 1)
    x0 = np.linspace(-1.0, 1.0, g.n_agents)
    state = rule.prepare(g, x0)
    monkeypatch.setitem(compiled._STATE, "ready", False)
    monkeypatch.setitem(compiled._STATE, "warming", True)
    assert choose_backend("auto", rule, state, x0[None])[0] == "numpy"
    monkeypatch.setitem(compiled._STATE, "warming", False)
    assert choose_backend("auto", rule, state, x0[None])[0] == "numba"


def test_the_papers_examples_take_the_same_source_while_warming(monkeypatch):
    """Example 1 while the compiled loop warms: its plain-Python form, whose answer is the
    compiled loop's bit for bit (the numpy loop's differs in the last digits)."""
    from consensus import simulate

    rule = make_rule("thm5", gamma=0.9)
    X0 = np.asarray(EXAMPLE1_X0, dtype=float)[None]
    state = rule.prepare(example1(), EXAMPLE1_X0)
    compiled.warm()
    after = simulate(example1(), rule, EXAMPLE1_X0, t_end=20.0)
    assert after.extras["event_loop"] == "numba"
    monkeypatch.setitem(compiled._STATE, "ready", False)
    monkeypatch.setitem(compiled._STATE, "warming", True)
    assert choose_backend("auto", rule, state, X0)[0] == "python"
    during = simulate(example1(), rule, EXAMPLE1_X0, t_end=20.0)
    assert during.extras["event_loop"] == "python"
    np.testing.assert_array_equal(during.event_times, after.event_times)
    np.testing.assert_array_equal(during.x_final, after.x_final)
    assert during.T1 == after.T1


def test_warm_in_background_finishes():
    th = compiled.warm_in_background()
    if th is not None:
        th.join(timeout=300)
    deadline = time.time() + 300
    while not compiled.is_ready() and time.time() < deadline:
        time.sleep(0.05)
    assert compiled.is_ready()
