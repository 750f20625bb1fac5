"""The compiled event loop (issue 23): numba and its plain-Python twin give identical runs.

``consensus/centralised/_loop_kernels.py`` is one source, loaded twice: compiled by numba and
as plain Python (:func:`consensus.centralised.compiled.kernels`). Both must give the same
event times, statuses, ``T1``, counts and final states *bit for bit*, for every rule of
the registry, on strongly connected and reducible graphs, for single runs and batches,
run at once or in chunks. Where the numbers come from is checked against the
independent oracles: the 50-digit multiprecision run (the numpy loop's own arithmetic
path) and the numpy loop itself.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from consensus import (EXAMPLE1_X0, EXAMPLE2_X0, Graph, RULES, example1, example2, make_rule,
                       simulate, simulate_batch)
from consensus.centralised import compiled
from consensus.centralised.compare import compare_runs
from consensus.centralised.event_loop import run_events
from consensus.errors import ConsensusError
from consensus.network.presets import (random_spanning_tree_digraph, random_strongly_connected,
                                       random_symmetric)

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")

EVENT_RULES = sorted(r for r in RULES if make_rule(r).mode != "continuous")

_FIELDS = ("T1", "status", "t_final", "x_final", "e_final", "n_events", "n_events_total",
           "min_interval", "max_interval", "sum_interval", "zeno_at", "events", "rec_e")


def _run(graph, rule, X0, backend, *, record=None, jitter=None, **kw):
    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    rules = [rule] if not isinstance(rule, list) else rule
    uniq = list(dict.fromkeys(rules))
    states = [r.prepare(graph, X0[0]) for r in uniq]
    run_of = np.array([uniq.index(r) for r in rules] if len(rules) == len(X0) else [0] * len(X0))
    opts = dict(t_end=30.0, tol=1e-4, margin=0.0, max_events=600, max_wall_time=None,
                zeno_floor=1e-12 / max(graph.diagnostics.max_in_degree, 1e-300), zeno_patience=25)
    opts.update(kw)
    return run_events(graph, uniq, states, run_of, X0, backend=backend, record=record,
                      jitter=jitter, **opts)


def _same(a, b):
    """Every field of two EventRuns identical (NaN equal to NaN)."""
    for f in _FIELDS:
        va, vb = getattr(a, f), getattr(b, f)
        if va is None or vb is None:
            assert va is None and vb is None, f
            continue
        np.testing.assert_array_equal(np.asarray(va), np.asarray(vb), err_msg=f)
    assert a.iterations == b.iterations


def _both(graph, rule, X0, **kw):
    a = _run(graph, rule, X0, "numba", **kw)
    b = _run(graph, rule, X0, "python", **kw)
    assert a.backend == "numba" and b.backend == "python"
    _same(a, b)
    return a, b


def _graphs():
    ring = random_symmetric(7, p=0.5, seed=3)
    return [("ex1", example1(), EXAMPLE1_X0), ("ex2", example2(), EXAMPLE2_X0),
            ("sym7", ring, np.random.default_rng(1).uniform(-5, 5, 7)),
            ("sc9", random_strongly_connected(9, mean_in_degree=2.5, seed=4),
             np.random.default_rng(2).uniform(-5, 5, 9)),
            ("tree12", random_spanning_tree_digraph(12, extra_edges=8, seed=5),
             np.random.default_rng(3).uniform(-5, 5, 12))]


def _cases():
    out = []
    for name, g, x0 in _graphs():
        for rid in EVENT_RULES:
            rule = make_rule(rid, gamma=0.6)
            if rule.applicability(g.diagnostics) is None:
                out.append(pytest.param(g, rid, x0, id=f"{name}-{rid}"))
    return out


def test_the_kernel_status_codes_name_the_loop_stops():
    from consensus.centralised.event_loop import STOPS

    assert tuple(compiled._STOPS) == STOPS


def test_every_event_rule_of_the_registry_has_a_compiled_form():
    for rid in EVENT_RULES:
        assert compiled.rule_kind(make_rule(rid)) is not None, rid


@pytest.mark.parametrize("g, rid, x0", _cases())
def test_numba_and_python_give_identical_runs(g, rid, x0):
    try:
        rule = make_rule(rid, gamma=0.6)
        rule.prepare(g, x0)
    except ConsensusError:  # cor5's gamma band may be empty on this graph
        rule = make_rule(rid, gamma=0.95)
    a, _ = _both(g, rule, x0, record=(np.arange(g.n_agents), 1))
    assert a.status[0] in ("converged", "t_end", "max_events", "settled", "zeno")
    _both(g, rule, x0, record=(np.array([0, g.n_agents - 1]), 3), tol=1e-9)


@pytest.mark.parametrize("g, rid, x0", _cases())
def test_the_compiled_loop_agrees_with_the_numpy_loop(g, rid, x0):
    # two float64 loops, summing in different orders: the same instants to round-off
    # (up to where the model itself starts amplifying round-off: 40 instants here)
    gamma = 0.95 if rid == "cor5" else 0.6
    a = _run(g, make_rule(rid, gamma=gamma), x0, "numba", record=(np.arange(g.n_agents), 1),
             max_events=40)
    b = _run(g, make_rule(rid, gamma=gamma), x0, "numpy", record=(np.arange(g.n_agents), 1),
             max_events=40)
    assert a.status[0] == b.status[0] and len(a.events) == len(b.events)
    np.testing.assert_allclose(a.events, b.events, rtol=1e-9, atol=0)
    np.testing.assert_allclose(a.rec_e, b.rec_e, rtol=1e-7, atol=1e-12)


@st.composite
def weighted_digraphs(draw):
    n = draw(st.integers(1, 7))
    weights = draw(st.lists(st.floats(0.01, 50.0), min_size=n * n, max_size=n * n))
    mask = draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))
    adj = np.array([w if m else 0.0 for w, m in zip(weights, mask)]).reshape(n, n)
    np.fill_diagonal(adj, 0.0)
    if draw(st.booleans()):
        adj = np.maximum(adj, adj.T)
    scale = draw(st.sampled_from([1.0, 2.0 ** -600, 2.0 ** 500, 1e-3]))
    x0 = draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n))
    return Graph.from_adjacency(adj), np.array(x0) * scale


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=weighted_digraphs(), rule_id=st.sampled_from(EVENT_RULES),
       gamma=st.floats(0.05, 0.95))
def test_property_identical_runs_over_the_rule_registry(case, rule_id, gamma):
    graph, x0 = case
    rule = make_rule(rule_id, gamma=gamma)
    if rule.applicability(graph.diagnostics) is not None:
        return
    try:
        rule.prepare(graph, x0)
    except ConsensusError:
        return
    a, _ = _both(graph, rule, x0, record=(np.arange(graph.n_agents), 2), t_end=20.0,
                 max_events=300)
    assert np.all(np.diff(a.events) >= 0)


def _random_reducible(n_cases=12, seed=0):
    rng = np.random.default_rng(seed)
    out, s = [], 0
    while len(out) < n_cases:
        s += 1
        n = int(rng.integers(5, 16))
        g = random_spanning_tree_digraph(n, extra_edges=int(rng.integers(n // 2, 2 * n)), seed=s)
        if not 2 <= g.diagnostics.n_scc <= 5:
            continue
        rid = ("thm4", "thm7", "cor2", "cor6", "thm8", "thm9")[len(out) % 6]
        out.append(pytest.param(g, rng.uniform(-5, 5, (3, n)), rid, float(rng.uniform(0.1, 0.95)),
                                id=f"rand{len(out)}-n{n}-K{g.diagnostics.n_scc}-{rid}"))
    return out


@pytest.mark.parametrize("g, X0, rid, gamma", _random_reducible())
def test_random_reducible_graphs_batches_and_single_runs(g, X0, rid, gamma):
    rule = make_rule(rid, gamma=gamma)
    kw = dict(t_end=100.0, max_events=800)
    batch, _ = _both(g, rule, X0, **kw)          # a batch of three runs, both backends
    for r in range(len(X0)):                      # each run of the batch is its single run
        one = _run(g, rule, X0[r], "numba", **kw)
        for f in ("T1", "status", "t_final", "x_final", "n_events", "n_events_total",
                  "min_interval", "max_interval", "sum_interval"):
            np.testing.assert_array_equal(getattr(one, f)[0], getattr(batch, f)[r], err_msg=f)
    # per-run gammas in one batch (a sweep): still each run's own result
    rules = [make_rule(rid, gamma=gm) for gm in (0.3, gamma, 0.9)]
    _both(g, rules, X0, **kw)


def test_simulate_batch_is_its_single_runs_on_the_compiled_loop():
    g = example2()
    X0 = np.random.default_rng(7).uniform(-5, 5, (20, 7))
    b = simulate_batch(g, "thm7", X0, gamma=0.9)
    for r in (0, 7, 19):
        s = simulate(g, "thm7", X0[r], gamma=0.9, check_roundoff=False)
        assert s.T1 == b.T1[r] and s.metrics.n_events == b.n_events[r]
        np.testing.assert_array_equal(s.x_final, b.x_final[r])


PAPER = [("ex1", example1(), EXAMPLE1_X0, "thm5"), ("ex1", example1(), EXAMPLE1_X0, "cor3"),
         ("ex2", example2(), EXAMPLE2_X0, "thm7"), ("ex2", example2(), EXAMPLE2_X0, "cor6"),
         ("ex2", example2(), EXAMPLE2_X0, "thm8"), ("ex2", example2(), EXAMPLE2_X0, "cor2")]


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("name, g, x0, rid", PAPER, ids=[f"{p[0]}-{p[3]}" for p in PAPER])
def test_both_float64_loops_meet_the_50_digit_oracle(monkeypatch, backend, name, g, x0, rid):
    monkeypatch.setenv("ETC_EVENT_LOOP", backend)
    f = simulate(g, rid, x0, gamma=0.9, check_roundoff=False)
    assert f.extras.get("arithmetic") == "float64"
    o = simulate(g, rid, x0, gamma=0.9, digits=50)
    c = compare_runs(f, o, rtol=1e-9)
    assert c.same_events and f.status == o.status
    assert f.metrics.n_events == o.metrics.n_events
    assert c.max_rel_dt < 1e-11
    assert f.T1 == pytest.approx(o.T1, rel=1e-11)


def test_chunks_resume_exactly():
    # with a log the loop runs in chunks of 64, 256, ... events, resuming each run's state;
    # without one in a single call: the same run
    g, x0 = example2(), EXAMPLE2_X0
    for rid in ("thm7", "cor6", "thm8"):
        rule = make_rule(rid, gamma=0.8)
        kw = dict(tol=1e-300, t_end=1e9, max_events=3000)
        whole = _run(g, rule, x0, "numba", **kw)
        parts = _run(g, rule, x0, "numba", record=(np.arange(3), 1), **kw)
        assert whole.n_events_total[0] > 1000
        for f in _FIELDS[:-2]:
            np.testing.assert_array_equal(getattr(whole, f), getattr(parts, f), err_msg=f)
        assert len(parts.events) == parts.n_events_total[0]
        if parts.status[0] == "max_events":  # stopped at an instant: its state is the last row
            np.testing.assert_array_equal(parts.rec_e[-1], whole.e_final[0][:3])


def test_a_deadline_stops_the_runs_between_chunks():
    g = random_strongly_connected(3000, mean_in_degree=4.0, seed=2)
    X0 = np.random.default_rng(0).uniform(-5, 5, (4, 3000))
    # each run takes 0.3 s to converge (about 3,900 events) on this machine: 0.02 s stops
    # the first inside its run and the others at their start
    out = _run(g, make_rule("thm6"), X0, "numba", tol=1e-300, t_end=1e12, max_events=10 ** 9,
               max_wall_time=0.02)
    assert set(out.status) == {"budget"}
    assert np.all(np.isfinite(out.x_final)) and np.all(out.n_events_total >= 1)


def test_the_noise_twin_is_identical_on_both_backends():
    g = example2()
    for rid in ("thm7", "cor6"):
        rule = make_rule(rid, gamma=0.9)
        twins = [_run(g, rule, EXAMPLE2_X0, be, record=(np.zeros(0, dtype=int), 1),
                      jitter=(2.0 ** -30, np.random.default_rng(5))) for be in ("numba", "python")]
        _same(*twins)
        plain = _run(g, rule, EXAMPLE2_X0, "numba", record=(np.zeros(0, dtype=int), 1))
        n = min(len(plain.events), len(twins[0].events))
        assert not np.array_equal(plain.events[:n], twins[0].events[:n])  # the jitter acts
        np.testing.assert_allclose(plain.events[:20], twins[0].events[:20], rtol=1e-6)


def test_on_event_is_replayed_with_the_deviations():
    g = example1()
    rule = make_rule("thm5", gamma=0.9)
    seen = []
    out = _run(g, rule, EXAMPLE1_X0, "numba", record=None)
    st_ = rule.prepare(g, EXAMPLE1_X0)
    run_events(g, [rule], [st_], np.zeros(1, dtype=int), np.asarray(EXAMPLE1_X0, float)[None],
               t_end=30.0, tol=1e-4, margin=0.0, max_events=600, max_wall_time=None,
               zeno_floor=1e-12, zeno_patience=25, backend="numba",
               on_event=lambda t, y, p: seen.append((t, y.copy())))
    assert len(seen) == out.n_events_total[0] - 1
    # the last replayed state is the last instant's deviation (the run ends on the segment)
    ref = _run(g, rule, EXAMPLE1_X0, "numba", record=(np.arange(4), 1))
    np.testing.assert_array_equal(seen[-1][1], ref.rec_e[-1])


def test_scaled_states_give_the_same_instants():
    # every condition is homogeneous and the scaling is by powers of two: x(0) 2^k runs the
    # same instants however far from 1 the scale is (the per-SCC exponents at work)
    g = example2()
    for rid in ("thm7", "cor6", "thm8"):
        rule = make_rule(rid, gamma=0.9)
        base = _run(g, rule, EXAMPLE2_X0, "numba", record=(np.arange(7), 1), tol=1e-30,
                    max_events=300)
        for k in (-900, 700):
            x = np.ldexp(np.asarray(EXAMPLE2_X0, dtype=float), k)
            a, _ = _both(g, rule, x, record=(np.arange(7), 1), tol=np.ldexp(1e-30, k),
                         max_events=300)
            np.testing.assert_array_equal(a.events, base.events)
            np.testing.assert_array_equal(a.T1, base.T1)


def test_the_warm_up_compiles_once_and_reports_ready():
    compiled.warm()
    assert compiled.is_ready() and compiled.cache_is_warm() is True
    assert compiled.warm() == 0.0


def test_without_a_spanning_tree_the_loop_runs_around_the_mean():
    # no nu: e = x - mean(x(0)) 1 (any constant would do, L 1 = 0); thm9 runs on any graph
    g = Graph.from_adjacency([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]])
    a, _ = _both(g, make_rule("thm9"), [1.0, 2.0, 3.0, 5.0], record=(np.arange(4), 1), t_end=5.0)
    assert a.status[0] == "t_end" and np.isnan(a.T1[0])
    b = _run(g, make_rule("thm9"), [1.0, 2.0, 3.0, 5.0], "numpy", record=(np.arange(4), 1),
             t_end=5.0)
    np.testing.assert_allclose(a.x_final, b.x_final, rtol=1e-12)


WARM_COVERS = r'''
import numpy as np
from consensus import simulate, make_rule
from consensus.centralised import compiled
from consensus.readwrite.spec import parse_graph_spec

compiled.warm()
K = compiled.kernels("numba")
def counts():
    return {n: len(getattr(K, n).signatures) for n in dir(K)
            if hasattr(getattr(K, n), "signatures")}
after_warm = counts()
# ring:20000 is built from CSR arrays directly: its Laplacian data is read-only
for spec, rules in (("ring:20000", ("thm9",)), ("ring:300", ("thm5", "thm9", "thm6", "cor6", "cor1")),
                    ("example1", ("thm5", "cor3")), ("example2", ("thm7", "thm8", "cor5"))):
    g = parse_graph_spec(spec)
    x0 = np.random.default_rng(0).uniform(-5, 5, g.n_agents)
    for rid in rules:
        try:
            rule = make_rule(rid, gamma=0.9)
        except TypeError:
            rule = make_rule(rid)
        for wall in (5.0, 1e-9):          # a deadline far off, and one already passed
            try:
                simulate(g, rule, x0, t_end=1e12, max_events=40, max_wall_time=wall,
                         check_roundoff=False)
            except Exception as exc:      # a rule the graph does not admit
                if "needs" not in str(exc) and "not" not in str(exc):
                    raise
grown = {n: (after_warm[n], c) for n, c in counts().items() if c > after_warm[n]}
print(grown)
'''


def test_the_warm_up_compiles_every_signature_a_run_takes():
    """:func:`compiled.warm` (the CLI's before its budget's clock, the dashboard's at start)
    compiles what later runs call, so no compile falls inside a budget: before, a graph's
    read-only Laplacian data was a second numba signature of ``run_runs`` (the warm-up's
    arrays were writable) and the stop at a deadline was compiled when a budget ran out;
    ``etc-consensus simulate --max-wall 1`` on a 20,000-agent ring was hard-stopped while
    compiling. In a fresh process: signatures this process loaded, not the disk cache's."""
    import subprocess
    import sys

    if not compiled.numba_available():
        pytest.skip("numba is not installed")
    out = subprocess.run([sys.executable, "-c", WARM_COVERS], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "{}"
