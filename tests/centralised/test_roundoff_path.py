"""The noise twin runs the main run's own event loop (issue 24, the check's cost).

The round-off check (:func:`consensus.centralised.simulate.roundoff_amplification`) is
one more run of the rule with a jitter after every step; its cost is about the run's
own only while the twin takes the same loop: the same backend and kernel as the main
run, its jitter drawn per chunk of events (one numpy call for up to 64 and more
steps), not per step. Not a timing test: it counts the calls.
"""

from __future__ import annotations

import numpy as np
import pytest

from consensus import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2, simulate
from consensus.centralised import compiled, event_loop


@pytest.mark.parametrize("graph, x0, rule", [(example1(), EXAMPLE1_X0, "thm1"),
                                             (example1(), EXAMPLE1_X0, "thm9"),
                                             (example2(), EXAMPLE2_X0, "thm4"),
                                             (example2(), EXAMPLE2_X0, "cor6")])
def test_the_twin_takes_the_main_runs_loop_and_draws_its_jitter_per_chunk(
        monkeypatch, graph, x0, rule):
    loops = []          # (backend, kind, jittered) of every run_events call
    kernel_calls = {False: 0, True: 0}
    draws = []
    real_backend = event_loop.choose_backend

    def spy_backend(backend, rule_, state, X0):
        out = real_backend(backend, rule_, state, X0)
        loops.append(out)
        return out

    real_call = compiled._call

    def spy_call(K, kind, ga, Y, *args):
        jitter = args[-3]
        if jitter is not None:
            real_uniform = jitter[1].uniform

            class Rng:   # counts the draws of the twin's generator
                def uniform(self, *a, **kw):
                    draws.append(kw.get("size"))
                    return real_uniform(*a, **kw)

            args = args[:-3] + ((jitter[0], Rng()),) + args[-2:]
        real_runs = K.run_runs

        def run_runs(*a):
            kernel_calls[a[-2] > 0] += 1
            return real_runs(*a)

        monkeypatch.setattr(K, "run_runs", run_runs)
        try:
            return real_call(K, kind, ga, Y, *args)
        finally:
            monkeypatch.setattr(K, "run_runs", real_runs)

    monkeypatch.setattr(event_loop, "choose_backend", spy_backend)
    monkeypatch.setattr(compiled, "_call", spy_call)
    res = simulate(graph, rule, x0, gamma=0.9)
    assert res.extras["precision"]["checked"] and res.horizon["instant"] is None
    # two loops ran, the run and its twin, on the same backend and kernel code: the
    # compiled loop or its plain-Python form, never the numpy loop (57-112 us a step)
    assert len(loops) == 2 and loops[0] == loops[1], loops
    assert loops[0][0] in ("numba", "python") and loops[0][0] == res.extras["event_loop"]
    # the twin's kernel is entered once per chunk of events (64, then 4x more each), as
    # the run's; its jitter is one draw per chunk, an array of the chunk's steps
    n = len(res.event_times)
    assert 1 <= kernel_calls[True] <= 3 and kernel_calls[True] <= kernel_calls[False] + 1
    assert len(draws) == kernel_calls[True], (draws, kernel_calls)
    assert all(d[1] == graph.n_agents for d in draws) and sum(d[0] for d in draws) >= n - 1


@pytest.mark.parametrize("graph, x0, rule, amplification, estimate", [
    (example1(), EXAMPLE1_X0, "thm1", 0.49161524423698943, 2.1832102536345019e-16),
    (example1(), EXAMPLE1_X0, "thm9", 0.09387565534702029, 4.1689165607215046e-17),
    (example2(), EXAMPLE2_X0, "thm4", 0.4241050023530335, 1.883404553884176e-16),
    (example2(), EXAMPLE2_X0, "cor6", 1.1620608419332352, 5.160586810918289e-16)])
def test_the_twins_noise_is_the_same_as_before(graph, x0, rule, amplification, estimate):
    """The kernel multiplies by the factors ``1 + h w`` drawn per chunk (in the step's own
    pass) where it computed them per step before: the same draw of ``w``, the same two
    roundings, so the twin's instants and the check's numbers are the same bits as those
    measured before the change (2026-12-24, commit 927963b)."""
    p = simulate(graph, rule, x0, gamma=0.9).extras["precision"]
    assert p["first_instant"] is None and not p["escalated"]
    assert p["amplification"] == amplification and p["error_estimate"] == estimate
