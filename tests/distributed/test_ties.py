"""Tie semantics (issue 21): the engine against the independent brute force of
``tie_oracle.py``, both modes, continuous and sampled, all four rules, on graphs with
built-in ties (equal degrees, a mirror-symmetric x(0)) and without.

The oracle is written from the papers' definitions (see its docstring) and shares no
code with the engine; it groups crossings into one instant by its own tolerance
(``SAME``), the engine by exact float equality (docs/DISTRIBUTED.md, "Ties").
"""

import numpy as np
import pytest

from consensus.distributed.engine import numba_available, simulate_distributed
from consensus.errors import ParameterError
from consensus.network.graph import Graph
from consensus.network.presets import example2, path_graph, random_symmetric

from tie_oracle import simulate_continuous, simulate_sampled

TIES = ("simultaneous", "sequential")
RULES = ("dfj-dist", "seyboth", "dfj-dyn", "seyboth-dyn")


def ring6_chord(weights=False):
    """A 6-ring with the chord 0-3; ``weights``: unequal weights (no equal degrees)."""
    A = np.zeros((6, 6))
    edges = [(k, (k + 1) % 6) for k in range(6)] + [(0, 3)]
    w = [1.0, 1.3, 0.7, 1.9, 0.6, 1.1, 1.6] if weights else [1.0] * 7
    for (i, j), v in zip(edges, w):
        A[i, j] = A[j, i] = v
    return Graph.from_adjacency(A)


PATH = path_graph(5)
#: mirror-symmetric and with a mean that is 0 in floating point (so the engine's
#: deviation coordinates keep the symmetry exactly): ties between mirror agents
SYM_X0 = np.array([-1.0, -1.0, 0.0, 1.0, 1.0])
RING = ring6_chord()
RING_W = ring6_chord(weights=True)
EX2 = example2()

#: (name, graph, x0 or a seed); the rules run on those they apply to
CASES = [("path5-sym", PATH, SYM_X0), ("path5-seed0", PATH, 0), ("ring6-chord", RING, 1),
         ("ring6-chord-weighted", RING_W, 2), ("example2", EX2, 0)]


def _x0(graph, spec):
    if isinstance(spec, np.ndarray):
        return spec
    return np.random.default_rng(spec).uniform(-5, 5, graph.n_agents)


def _engine(graph, rid, x0, ties, t_end, h=None, backend="python"):
    return simulate_distributed(graph, rid, x0, t_end=t_end, tol=1e-300, check_t1=False,
                                ties=ties, period=h, max_events=20000, backend=backend,
                                check_roundoff=False)      # the logs, not the horizon


def _compare(res, log, t_end):
    agents = np.array([r[0] for r in log], dtype=np.int64)
    times = np.array([r[1] for r in log])
    values = np.array([r[2] for r in log])
    steps = np.array([r[3] for r in log])
    assert res.n_broadcasts == len(log)
    np.testing.assert_array_equal(res.broadcast_agents, agents)
    np.testing.assert_array_equal(res.broadcast_steps, steps)
    np.testing.assert_allclose(res.broadcast_times, times, rtol=0, atol=1e-12 * (1 + t_end))
    np.testing.assert_allclose(res.broadcast_values, values, rtol=1e-9, atol=1e-11)


def _applies(rid, graph):
    return not (rid.startswith("dfj") and graph is EX2)


PARAMS = [(c, rid, ties) for c in CASES for rid in RULES for ties in TIES if _applies(rid, c[1])]


@pytest.mark.parametrize("case,rid,ties", PARAMS,
                         ids=[f"{c[0]}-{r}-{t}" for c, r, t in PARAMS])
def test_continuous_rules_match_the_brute_force_in_both_modes(case, rid, ties):
    """Cascades are among them: simultaneous dfj-dist has steps up to 2 at one instant
    on both 6-rings and 1 on the seeded 5-path, dfj-dyn a step 1 on the 6-rings."""
    name, graph, spec = case
    t_end = 3.0
    res = _engine(graph, rid, _x0(graph, spec), ties, t_end)
    assert res.n_broadcasts > 5
    if name == "path5-sym":
        assert res.reference == 0.0
    _compare(res, simulate_continuous(graph, rid, res.params, res.x0, t_end, ties), t_end)


SAMPLED = [(c, rid, ties) for c in CASES for rid in RULES for ties in TIES
           if _applies(rid, c[1]) and c[0] != "path5-seed0"]


@pytest.mark.parametrize("case,rid,ties", SAMPLED,
                         ids=[f"{c[0]}-{r}-{t}" for c, r, t in SAMPLED])
def test_sampled_rules_match_the_brute_force_in_both_modes(case, rid, ties):
    name, graph, spec = case
    t_end, h = 3.0, 0.05
    res = _engine(graph, rid, _x0(graph, spec), ties, t_end, h=h)
    assert res.n_broadcasts > 5
    log = simulate_sampled(graph, rid, res.params, res.x0, h, t_end, ties)
    _compare(res, log, t_end)
    if ties == "simultaneous":
        assert np.all(res.broadcast_steps == 0)   # one step per sample, nobody twice
        inst = res.broadcast_instants
        pairs = set(zip(inst.tolist(), res.broadcast_agents.tolist()))
        assert len(pairs) == res.n_broadcasts


def test_the_oracle_and_the_engine_tell_the_modes_apart():
    """Where ties occur the two semantics give different logs, and each mode's engine
    log is the oracle's log of that mode, not of the other."""
    t_end = 3.0
    for graph, rid, h in [(PATH, "dfj-dist", None), (RING, "dfj-dist", None),
                          (PATH, "dfj-dyn", 0.05), (RING_W, "dfj-dist", 0.05)]:
        x0 = _x0(graph, 0)
        runs = {t: _engine(graph, rid, x0, t, t_end, h=h) for t in TIES}
        logs = {t: (simulate_sampled(graph, rid, runs[t].params, x0, h, t_end, t) if h else
                    simulate_continuous(graph, rid, runs[t].params, x0, t_end, t)) for t in TIES}
        a = {t: [r[0] for r in logs[t]] for t in TIES}
        assert a["simultaneous"] != a["sequential"], (graph, rid, h)
        for t in TIES:
            assert runs[t].broadcast_agents.tolist() == a[t]
        other = [r[0] for r in logs["sequential"]]
        assert runs["simultaneous"].broadcast_agents.tolist() != other


def test_equal_degrees_fire_at_exactly_equal_float_times_and_share_a_step():
    """On a 6-ring (every degree 2) all agents, undisturbed since t = 0, first fire at
    exactly t = k (equal floats), in one step; sequential mode splits that instant."""
    ring = Graph.from_adjacency(np.roll(np.eye(6), 1, axis=1) + np.roll(np.eye(6), -1, axis=1))
    x0 = _x0(ring, 1)
    res = _engine(ring, "dfj-dist", x0, "simultaneous", 0.5)
    k = res.params["k"]
    first = res.broadcast_times == res.broadcast_times[0]
    assert res.broadcast_times[0] == k[0] and np.all(k == k[0])
    assert res.broadcast_agents[first].tolist() == list(range(6))
    assert np.all(res.broadcast_steps[first] == 0)
    seq = _engine(ring, "dfj-dist", x0, "sequential", 0.5)
    at = seq.broadcast_times == k[0]
    assert seq.broadcast_steps[at].tolist() == list(range(at.sum())) and at.sum() < 6


def test_sequential_mode_keeps_the_old_numbers():
    """``ties="sequential"`` is the engine before issue 21: the 5-path, dfj-dist, seed 0,
    t_end = 4 gave 87 broadcasts with agent 2 first at 0.25695 (simultaneous: 92, agent 2
    at 0.17678 with agents 1 and 3, the issue's example)."""
    seq = simulate_distributed(PATH, "dfj-dist", seed=0, t_end=4, ties="sequential")
    sim = simulate_distributed(PATH, "dfj-dist", seed=0, t_end=4)
    assert seq.n_broadcasts == 87 and sim.n_broadcasts == 92
    first2 = lambda r: r.broadcast_times[r.broadcast_agents == 2][0]
    assert abs(first2(seq) - 0.25695443) < 1e-8 and abs(first2(sim) - 0.1767767) < 1e-7
    assert seq.ties == "sequential" and sim.ties == "simultaneous"
    # both numbers are the brute force's too (87 is also what the engine gave before)
    for res in (seq, sim):
        log = simulate_continuous(PATH, "dfj-dist", res.params, res.x0, 4.0, res.ties)
        assert [r[0] for r in log] == res.broadcast_agents.tolist()
        assert [r[3] for r in log] == res.broadcast_steps.tolist()


def test_a_cascade_logs_its_steps_in_order():
    """Steps at one instant are logged in order (0, 1, ...), agents ascending in a step."""
    res = _engine(random_symmetric(12, seed=3), "dfj-dist",
                  np.random.default_rng(4).uniform(-5, 5, 12), "simultaneous", 4.0)
    t, s, a = res.broadcast_times, res.broadcast_steps, res.broadcast_agents
    key = np.lexsort((a, s, t))
    np.testing.assert_array_equal(key, np.arange(len(t)))
    new = np.r_[True, t[1:] != t[:-1]]
    assert np.all(s[new] == 0)
    assert s.max() >= 2       # cascades happen here (up to step 3 on this run)
    assert np.all(np.diff(s)[~new[1:]] >= 0) and np.all(np.diff(s)[~new[1:]] <= 1)


def test_ties_is_checked_by_name():
    with pytest.raises(ParameterError, match="--ties"):
        simulate_distributed(PATH, "dfj-dist", seed=0, ties="lowest")


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("ties", TIES)
@pytest.mark.parametrize("rid", RULES)
@pytest.mark.parametrize("h", [None, 0.05])
def test_numba_and_python_identical_in_both_modes(ties, rid, h):
    for graph, x0 in [(RING, _x0(RING, 1)), (PATH, SYM_X0), (random_symmetric(40, seed=1), 3)]:
        x0 = _x0(graph, x0)
        a = _engine(graph, rid, x0, ties, 4.0, h=h, backend="python")
        b = _engine(graph, rid, x0, ties, 4.0, h=h, backend="numba")
        np.testing.assert_array_equal(a.broadcast_agents, b.broadcast_agents)
        np.testing.assert_array_equal(a.broadcast_times, b.broadcast_times)
        np.testing.assert_array_equal(a.broadcast_values, b.broadcast_values)
        np.testing.assert_array_equal(a.broadcast_steps, b.broadcast_steps)
        np.testing.assert_array_equal(a.x_final, b.x_final)
        assert a.status == b.status and a.message == b.message


def test_broadcast_step_names_the_step_and_decides_from_the_values_before_it():
    """The 5-path, seed 0: agents 1, 2, 3 (degree 2) share t = k in one step; agent 2's
    condition holds from the values before the step (in sequential mode agent 1's
    broadcast cancels it: it fires later, at 0.25695)."""
    from consensus.distributed.broadcast_steps import broadcast_step

    res = simulate_distributed(PATH, "dfj-dist", seed=0, t_end=4)
    for k in range(3):
        s = broadcast_step(res, k)
        assert s.step == 0 and s.step_agents == (1, 2, 3) and s.instant_size == 3
        assert s.kind == "crossing" and s.condition.margin(s.t) <= 1e-12
    assert broadcast_step(res, 1).to_dict()["step_agents"] == [1, 2, 3]
    seq = simulate_distributed(PATH, "dfj-dist", seed=0, t_end=4, ties="sequential")
    s = broadcast_step(seq, 1)
    assert s.agent == 3 and s.step == 1 and s.step_agents == (3,)


def test_max_events_may_cut_a_step_a_chunk_end_never_does():
    """max_events stops inside a step (exactly that many broadcasts); the plain-Python
    backend's chunks of 2000 broadcasts end inside the steps of a 1500-ring's equal
    instants, and its log is the numba one's (chunks of 30000) and the same as one chunk."""
    ring = Graph.from_adjacency(np.roll(np.eye(6), 1, axis=1) + np.roll(np.eye(6), -1, axis=1))
    r = simulate_distributed(ring, "dfj-dist", seed=1, max_events=3, backend="python")
    assert r.n_broadcasts == 3 and r.status == "max_events"
    m = 1500
    big = Graph.from_adjacency(np.roll(np.eye(m), 1, axis=1) + np.roll(np.eye(m), -1, axis=1))
    a = simulate_distributed(big, "dfj-dist", seed=2, t_end=0.5, tol=1e-300, backend="python",
                             check=False)
    # every agent at t = k and at 2 k, one step each; the chunk ends at 2000, inside the second
    assert a.n_broadcasts == 2 * m and np.all(a.steps == 0)
    assert np.unique(a.broadcast_times, return_counts=True)[1].tolist() == [m, m]
    if numba_available():
        b = simulate_distributed(big, "dfj-dist", seed=2, t_end=0.5, tol=1e-300,
                                 backend="numba", check=False)
        np.testing.assert_array_equal(a.broadcast_agents, b.broadcast_agents)
        np.testing.assert_array_equal(a.broadcast_times, b.broadcast_times)
        np.testing.assert_array_equal(a.broadcast_steps, b.broadcast_steps)
