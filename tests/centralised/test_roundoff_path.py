"""The noise twin runs the main run's own event loop (issue 24, the check's cost).

The round-off check (:func:`consensus.centralised.simulate.roundoff_amplification`) is
one more run of the rule with a jitter after every step; its cost is about the run's
own only while the twin takes the same loop: the same backend and kernel as the main
run (since stop 32 in the run's own loop call, on the arguments the run prepared), its
jitter handed over per chunk of events (seed 0's factors, cached for small graphs), not
drawn per step. In the kernel's plain-Python form both run on Python floats
(lists, not numpy arrays): the same operations in the same order, so the same bits, in
about half the kernel's time (docs/PERFORMANCE.md section 12). Not a timing
test: it counts the calls and looks at the kernel's arguments.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from benchmarks.roundoff import COR6_EDGES, COR6_X0, THM8_EDGES, THM8_X0, random_case
from consensus import EXAMPLE1_X0, EXAMPLE2_X0, Graph, example1, example2, simulate
from consensus.centralised import compiled, event_loop
from consensus.centralised import simulate as csim

_CALL = inspect.signature(compiled._call)


@pytest.mark.parametrize("graph, x0, rule", [(example1(), EXAMPLE1_X0, "thm1"),
                                             (example1(), EXAMPLE1_X0, "thm9"),
                                             (example2(), EXAMPLE2_X0, "thm4"),
                                             (example2(), EXAMPLE2_X0, "cor6")])
def test_the_twin_runs_in_the_runs_own_loop_call_with_its_seeds_factors(
        monkeypatch, graph, x0, rule):
    """Since the twin shares the run's loop call (docs/PERFORMANCE.md section 12): one
    backend choice for both, the same kernel, the twin's kernel entered once per chunk,
    and the factors it is handed, row after row, are exactly ``1 + h w`` of seed 0's
    generator (``jitter.JitterStream``), whatever the chunks."""
    loops = []          # (backend, kind) of every run_events call
    kernel_calls = {False: 0, True: 0}
    kernel_types = {False: set(), True: set()}   # the containers the kernel was handed
    factors = []        # the twin's factor rows, as handed to each kernel call
    real_backend = event_loop.choose_backend

    def spy_backend(backend, rule_, state, X0):
        out = real_backend(backend, rule_, state, X0)
        loops.append(out)
        return out

    real_call = compiled._call

    def spy_call(*args, **kwargs):
        bound = _CALL.bind(*args, **kwargs)
        K = bound.arguments["K"]
        real_runs = K.run_runs

        def run_runs(*a):
            twin = a[-2] > 0
            kernel_calls[twin] += 1
            # the graph's CSR pointers, the state Y, the float state F, the jitter J
            kernel_types[twin].add(tuple(type(v).__name__ for v in (a[4], a[27], a[29], a[-1])))
            n_before = int(a[30][0][K.I_NTOT])
            r = real_runs(*a)
            if twin:     # the rows this call used: one per step it made
                used = int(a[30][0][K.I_NTOT]) - n_before
                factors.extend([list(row) for row in a[-1][:used]])
            return r

        monkeypatch.setattr(K, "run_runs", run_runs)
        try:
            return real_call(*bound.args, **bound.kwargs)
        finally:
            monkeypatch.setattr(K, "run_runs", real_runs)

    monkeypatch.setattr(event_loop, "choose_backend", spy_backend)
    monkeypatch.setattr(compiled, "_call", spy_call)
    res = simulate(graph, rule, x0, gamma=0.9)
    assert res.extras["precision"]["checked"] and res.horizon["instant"] is None
    # one loop call for the run and its twin: the compiled loop or its plain-Python form,
    # never the numpy loop (57-112 us a step)
    assert len(loops) == 1, loops
    assert loops[0][0] in ("numba", "python") and loops[0][0] == res.extras["event_loop"]
    # the twin's kernel is entered once per chunk of events (64, then 4x more each)
    n = len(res.event_times)
    assert 1 <= kernel_calls[True] <= 3 and kernel_calls[True] <= kernel_calls[False] + 1
    # its factors: seed 0's stream, one row per step, in order
    want = 1.0 + csim._JITTER * np.random.default_rng(0).uniform(
        -1.0, 1.0, size=(len(factors), graph.n_agents))
    assert abs(len(factors) - (n - 1)) <= 1 and np.array_equal(np.array(factors), want)
    # in the plain form the kernel gets Python lists (its per-entry arithmetic on Python
    # floats), the twin's as the run's; the compiled form gets arrays for both
    if res.extras["event_loop"] == "python":
        assert kernel_types[True] == {("list",) * 4}, kernel_types
        # (the run has no jitter factors: its J is a placeholder array)
        assert kernel_types[False] == {("list",) * 3 + ("ndarray",)}, kernel_types
    else:
        assert all(set(t) == {"ndarray"} for t in kernel_types[True] | kernel_types[False])


def _twin_cases():
    """Examples 1 and 2 under the ten rules of Tables 4-5 (gamma 0.9), issue 24's
    Corollary 6 and Theorem 8 cases and 50 random reducible cases of its protocol
    (gamma 0.6, t_end 400): ``(graph, x0, rule id, gamma, t_end)``."""
    cases = [(example1(), EXAMPLE1_X0, r, 0.9, 50.0)
             for r in ("thm1", "thm5", "cor3", "thm6", "thm9")]
    cases += [(example2(), EXAMPLE2_X0, r, 0.9, 50.0)
              for r in ("thm4", "thm7", "cor6", "thm8", "thm9")]
    cases += [(Graph.from_edges(COR6_EDGES), COR6_X0, "cor6", 0.6, 400.0),
              (Graph.from_edges(THM8_EDGES), THM8_X0, "thm8", 0.6, 400.0)]
    for seed in range(50):
        edges, x0, rule = random_case(seed)
        cases.append((Graph.from_edges(edges), x0, rule, 0.6, 400.0))
    return cases


def test_the_kernel_on_python_floats_is_the_kernel_on_arrays_bit_for_bit(monkeypatch):
    """The plain-Python kernel on Python floats (every run's path since stop 31) against
    the same kernel on numpy arrays (the path before, commit b29543e), for the run and
    for its noise twin: the same instants, T1, status and final state bit for bit, so
    the same distances, horizons and verdicts, on the 62 cases of :func:`_twin_cases`."""
    from consensus import make_rule

    real = csim.run_events
    monkeypatch.setenv("ETC_EVENT_LOOP", "python")
    for graph, x0, rid, gamma, t_end in _twin_cases():
        rule = make_rule(rid, gamma=gamma)
        x0 = np.asarray(x0, dtype=float)
        state = rule.prepare(graph, x0)
        kw = dict(t_end=t_end, tol=1e-4, margin=0.0, max_events=100_000,
                  zeno_floor=1e-12 / graph.diagnostics.max_in_degree, zeno_patience=25,
                  max_wall_time=None, backend="python")
        twins, runs = {}, {}
        for floats in (True, False):
            def run_events(*a, floats_=floats, **k):
                assert "floats" not in k            # the default path: Python floats
                return real(*a, floats=floats_, **k)

            monkeypatch.setattr(csim, "run_events", run_events)
            twins[floats] = csim._noise_twin(graph, rule, x0, state, kw)
            runs[floats] = simulate(graph, rid, x0, gamma=gamma, t_end=t_end, tol=1e-4,
                                    check_roundoff=False)
        (ta, T1a, sa), (tb, T1b, sb) = twins[True], twins[False]
        assert len(ta) > 2 and np.array_equal(ta, tb) and sa == sb, (rid, graph.n_agents)
        assert T1a == T1b or (np.isnan(T1a) and np.isnan(T1b))
        a, b = runs[True], runs[False]
        assert a.extras["event_loop"] == "python"
        assert np.array_equal(a.event_times, b.event_times) and a.status == b.status
        assert np.array_equal(a.x_final, b.x_final) and np.array_equal(a.states, b.states)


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


@pytest.mark.parametrize("backend", ["python", "numpy"] + (
    ["numba"] if compiled.numba_available() else []))
def test_the_twin_in_the_runs_call_is_the_twin_of_its_own_bit_for_bit(backend):
    """``run_events(..., twin=(h, 0))`` (the check's path since stop 32) against the twin
    in a call of its own (:func:`csim._noise_twin`, the path before and the one beside the
    run): the same instants, T1 and status, and the run itself unchanged, on the 62 cases
    of :func:`_twin_cases` (the plain form) or a third of them (the other loops)."""
    from consensus import make_rule

    cases = _twin_cases()
    for graph, x0, rid, gamma, t_end in (cases if backend == "python" else cases[::3]):
        rule = make_rule(rid, gamma=gamma)
        x0 = np.asarray(x0, dtype=float)
        state = rule.prepare(graph, x0)
        kw = dict(t_end=t_end, tol=1e-4, margin=0.0, max_events=100_000,
                  zeno_floor=1e-12 / graph.diagnostics.max_in_degree, zeno_patience=25,
                  max_wall_time=None, backend=backend)
        alone = csim._noise_twin(graph, rule, x0, state, kw)
        args = (graph, [rule], [state], np.zeros(1, dtype=int), x0[None, :])
        rec = (np.arange(graph.n_agents), 1)
        plain = event_loop.run_events(*args, record=rec, **kw)
        both = event_loop.run_events(*args, record=rec, twin=(csim._JITTER, 0), **kw)
        assert plain.twin is None and both.backend == backend
        ev, T1, status, seconds = both.twin
        assert np.array_equal(ev, alone[0]) and status == alone[2] and seconds > 0, rid
        assert T1 == alone[1] or (np.isnan(T1) and np.isnan(alone[1]))
        # jittered indeed (Theorem 9's instants are k h whatever the state: its T1 moves)
        assert len(ev) > 2 and (not np.array_equal(ev, plain.events) or T1 != plain.T1[0])
        assert np.array_equal(both.events, plain.events) and np.array_equal(both.rec_e,
                                                                            plain.rec_e)
        assert np.array_equal(both.x_final, plain.x_final) and both.status == plain.status


def test_a_run_stopped_by_its_budget_runs_no_twin_in_its_call():
    from consensus import make_rule

    g = example2()
    rule = make_rule("thm4", gamma=0.9)
    x0 = np.asarray(EXAMPLE2_X0, dtype=float)
    state = rule.prepare(g, x0)
    out = event_loop.run_events(g, [rule], [state], np.zeros(1, dtype=int), x0[None, :],
                                t_end=50.0, tol=1e-4, margin=0.0, max_events=100_000,
                                zeno_floor=1e-12, zeno_patience=25, max_wall_time=-1.0,
                                record=(np.arange(7), 1), twin=(csim._JITTER, 0))
    assert str(out.status[0]) == "budget" and out.twin is None
