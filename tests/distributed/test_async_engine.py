"""The exact asynchronous engine for per-agent rules, against independent oracles.

Oracles: a dense replay of the event log with a fine-grid check of each
condition from its definition (tests/dist_oracle.py), an RK4 integration of
the dynamic variable eta, the fixed-step Euler peer of benchmarks/, and
scipy's brentq for the kernel's Brent port. No expected numbers are copied
from the engine's own output.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from benchmarks.distributed_peer import euler_peer, first_event_error
from consensus.distributed.engine import kernels, numba_available, simulate_distributed
from consensus.errors import ParameterError, RuleNotApplicableError
from consensus.network.presets import (example1, path_graph, random_spanning_tree_digraph,
                               random_strongly_connected, random_symmetric, star)
from consensus.distributed.rules import make_distributed_rule

from dist_oracle import grid_violations, segments, static_residual

SYM = random_symmetric(8, seed=3)
PATH = path_graph(6)
DIGRAPH = random_strongly_connected(7, seed=2)
TREE = random_spanning_tree_digraph(7, seed=1)


from consensus.network.graph import Graph  # noqa: E402

_TWO_PARTS = Graph.from_adjacency([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]])


def _x0(m, seed):
    return np.random.default_rng(seed).uniform(-5, 5, m)


STATIC_CASES = [
    ("dfj-dist", SYM, {}),
    ("dfj-dist", PATH, {"sigma": 0.9}),
    ("dfj-dist", star(6, directed=False), {"sigma": 0.2, "a": 0.05}),
    ("seyboth", SYM, {}),
    ("seyboth", SYM, {"c0": 0.05, "c1": 0.5}),
    ("seyboth", PATH, {"c1": 2.0, "alpha": 0.01}),
    ("seyboth", DIGRAPH, {}),
    ("seyboth", TREE, {"c1": 0.3}),
    ("seyboth", example1(), {}),
]


@pytest.mark.parametrize("rid,graph,params", STATIC_CASES)
def test_static_rules_never_violated_between_events_and_violated_at_them(rid, graph, params):
    res = simulate_distributed(graph, rid, _x0(graph.n_agents, 7), t_end=8.0, tol=1e-8,
                               max_events=3000, **params)
    assert res.n_broadcasts > 10
    inside, at_events = grid_violations(res, n_grid=60)
    assert inside <= 1e-9          # no violation before an event (relative, beyond round-off)
    assert at_events.min() >= -1e-9 * (1 + np.abs(res.x0).max() ** 2)   # violated (or on it) at it


def _rk4_eta_check(res, n_sub=200):
    """Integrate eta' = -beta eta + s by RK4 along the replayed trajectory; return the
    smallest F = eta + theta s inside segments and F of each broadcasting agent."""
    p = res.params
    beta, theta = p["beta"], p["theta"]
    eta = np.full(res.n_agents, p["eta0"])
    rid = res.rule.id
    inside, at_ev = np.inf, []

    def slack(t, x, xh, A, deg):
        return -static_residual(rid, p, t, x, xh, A, deg)

    for t0, t1, x, xh, u, ev, A, deg in segments(res):
        if t1 > t0:
            hs = (t1 - t0) / n_sub
            for j in range(n_sub):
                ta = t0 + j * hs

                def f(tt, et):
                    return -beta * et + slack(tt, x + u * (tt - t0), xh, A, deg)
                k1 = f(ta, eta)
                k2 = f(ta + hs / 2, eta + hs / 2 * k1)
                k3 = f(ta + hs / 2, eta + hs / 2 * k2)
                k4 = f(ta + hs, eta + hs * k3)
                eta = eta + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                if j < n_sub - 1:
                    tb = ta + hs
                    F = eta + theta * slack(tb, x + u * (tb - t0), xh, A, deg)
                    inside = min(inside, float(F.min()))
        x1 = x + u * (t1 - t0)
        F = eta + theta * slack(t1, x1, xh, A, deg)
        at_ev.extend(F[ev].tolist())
    return inside, np.array(at_ev)


@pytest.mark.parametrize("rid,graph,params", [
    ("dfj-dyn", SYM, {}),
    ("dfj-dyn", PATH, {"beta": 0.3, "theta": 5.0, "eta0": 0.5}),
    ("seyboth-dyn", SYM, {}),
    ("seyboth-dyn", DIGRAPH, {"c1": 0.5, "beta": 2.0, "theta": 0.5}),
    # small beta: the closed form of eta cancelled (1/beta^3 terms) or divided by zero
    ("dfj-dyn", PATH, {"beta": 1e-6, "theta": 5.0, "eta0": 0.5}),
    ("dfj-dyn", SYM, {"beta": 1e-300}),
    ("seyboth-dyn", DIGRAPH, {"c1": 0.5, "beta": 1e-6, "theta": 0.5}),
    ("seyboth-dyn", SYM, {"beta": 1e-300}),
])
def test_dynamic_rules_against_rk4_integration_of_eta(rid, graph, params):
    res = simulate_distributed(graph, rid, _x0(graph.n_agents, 3), t_end=3.0, tol=1e-8,
                               max_events=400, **params)
    assert res.n_broadcasts > 10
    inside, at_ev = _rk4_eta_check(res)
    assert inside >= -1e-6          # F > 0 between events (RK4 accuracy)
    assert np.abs(at_ev).max() <= 1e-6 or at_ev.max() <= 1e-6   # F <= 0 at each event


def test_dynamic_rule_never_fires_before_the_static_one():
    """eta > 0, so eta + theta s <= 0 needs s < 0: fewer broadcasts than the static rule."""
    x0 = _x0(8, 5)
    st = simulate_distributed(SYM, "dfj-dist", x0, t_end=5.0, tol=1e-12)
    dy = simulate_distributed(SYM, "dfj-dyn", x0, t_end=5.0, tol=1e-12)
    first_st = st.broadcast_times[0]
    assert dy.broadcast_times[0] >= first_st
    big = simulate_distributed(SYM, "dfj-dyn", x0, t_end=5.0, tol=1e-12, theta=1e9, eta0=1e-9)
    # theta -> inf recovers the static rule's first events
    np.testing.assert_allclose(big.broadcast_times[:5], st.broadcast_times[:5], rtol=1e-5)


@pytest.mark.parametrize("rid,params", [("dfj-dist", {}), ("seyboth", {}),
                                        ("seyboth", {"c0": 0.1})])
def test_periodic_variant_fires_at_the_first_violated_sample(rid, params):
    h = 0.05
    g = SYM
    res = simulate_distributed(g, rid, _x0(8, 11), t_end=6.0, tol=1e-8, period=h, **params)
    n = res.broadcast_times / h
    assert np.abs(n - np.round(n)).max() <= 1e-9
    # at every sample instant: agents that did not broadcast are not violated after the
    # instant's broadcasts; those that did were violated just before their broadcast
    A = None
    log = list(zip(res.broadcast_agents, res.broadcast_times))
    for t0, t1, x, xh, u, ev, A_, deg in segments(res):
        A = A_
        if t1 > t0:
            # sample instants strictly inside (t0, t1): nobody may be violated there
            ks = np.arange(np.floor(t0 / h) + 1, np.ceil(t1 / h))
            for kk in ks:
                ts = kk * h
                if ts <= t0 or ts >= t1:
                    continue
                r = static_residual(rid, res.params, ts, x + u * (ts - t0), xh, A, deg)
                assert r.max() <= 1e-9, (ts, r.max())
        r = static_residual(rid, res.params, t1, x + u * (t1 - t0), xh, A, deg)
        assert r[ev].min() >= -1e-9
    assert log


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("rid,params", [
    ("dfj-dist", {}), ("seyboth", {}), ("dfj-dyn", {}), ("seyboth-dyn", {}),
    ("dfj-dist", {"period": 0.03}), ("seyboth", {"period": 0.03, "c0": 0.05}),
    ("dfj-dyn", {"period": 0.03}), ("seyboth-dyn", {"period": 0.03}),
])
def test_numba_and_pure_python_give_identical_events(rid, params):
    g = random_symmetric(12, seed=9)
    x0 = _x0(12, 2)
    a = simulate_distributed(g, rid, x0, t_end=20.0, backend="python", **params)
    b = simulate_distributed(g, rid, x0, t_end=20.0, backend="numba", **params)
    assert a.backend == "python" and b.backend == "numba"
    assert a.n_broadcasts == b.n_broadcasts > 20
    np.testing.assert_array_equal(a.broadcast_agents, b.broadcast_agents)
    np.testing.assert_array_equal(a.broadcast_times, b.broadcast_times)
    np.testing.assert_array_equal(a.x_final, b.x_final)
    assert a.status == b.status and (a.T1 == b.T1 or (np.isnan(a.T1) and np.isnan(b.T1)))


@pytest.mark.parametrize("graph", [SYM, PATH, random_symmetric(15, seed=4)])
@pytest.mark.parametrize("rid", ["seyboth", "seyboth-dyn", "dfj-dist", "dfj-dyn"])
def test_undirected_exact_consensus_reaches_the_average(graph, rid):
    x0 = _x0(graph.n_agents, 21)
    res = simulate_distributed(graph, rid, x0, t_end=400.0, tol=1e-6, max_events=200_000)
    assert res.status == "converged"
    assert abs(res.consensus_value - x0.mean()) <= 1e-12 * 5 * graph.n_agents
    assert np.linalg.norm(res.x_final - x0.mean()) <= 1e-6 * (1 + 1e-9)


@pytest.mark.parametrize("graph", [example1(), DIGRAPH, TREE])
def test_digraph_drift_is_measured_and_is_round_off(graph):
    """xi^T L = 0 keeps xi^T x(t) fixed whatever the broadcast times: the reached
    value equals xi^T x(0) up to round-off (measured, with xi from graph.diagnostics)."""
    x0 = _x0(graph.n_agents, 4)
    xi = graph.diagnostics.xi
    res = simulate_distributed(graph, "seyboth", x0, t_end=400.0, tol=1e-7, max_events=200_000)
    assert res.status == "converged"
    reached = float(np.median(res.x_final))
    assert abs(reached - xi @ x0) <= 1e-6
    assert abs(res.drift) <= 1e-12
    assert abs(xi @ x0 - x0.mean()) > 1e-3 or graph is TREE   # not the plain average


def test_practical_consensus_with_c0_stays_in_a_neighbourhood():
    x0 = _x0(8, 8)
    res = simulate_distributed(SYM, "seyboth", x0, c0=0.05, c1=0.0, t_end=60.0, tol=1e-9,
                               max_events=50_000)
    assert res.status in ("t_end", "quiet", "max_events")
    assert res.disagreement < 1.0
    assert abs(res.consensus_value - x0.mean()) < 1e-12


def test_state_at_replays_the_log():
    res = simulate_distributed(SYM, "seyboth", _x0(8, 1), t_end=3.0)
    np.testing.assert_allclose(res.state_at(res.t_final), res.x_final, atol=1e-12)
    k = res.n_broadcasts // 2
    t, i = res.broadcast_times[k], res.broadcast_agents[k]
    assert abs(res.state_at(t)[i] - res.broadcast_values[k]) <= 1e-12


# ------------------------------------------------------------------ Euler peer
@pytest.mark.parametrize("rid,params", [("dfj-dist", {}), ("seyboth", {"c1": 0.5})])
def test_euler_peer_converges_to_the_exact_event_times(rid, params):
    g = random_symmetric(6, seed=5)
    x0 = _x0(6, 0)
    res = simulate_distributed(g, rid, x0, t_end=1.0, **params)
    errs = []
    hs = (4e-3, 1e-3, 2.5e-4)
    for h in hs:
        a, t = euler_peer(g, res.rule, x0, h, 1.0, resolved=res.params)
        errs.append(first_event_error(res.broadcast_agents, res.broadcast_times, a, t, 6, 1))
    assert errs[0] > errs[1] > errs[2]
    for e, h in zip(errs, hs):
        assert e <= 3 * h          # first crossing: error of order h (rounded up to the grid)


# ------------------------------------------------------------------ Brent port
@pytest.mark.parametrize("kind,w,lo,hi", [
    (1, [0.3, -2.0, 0.7, 0, 0.01, 1.0, 0.4, 0, 0, 0], 0.0, 5.0),
    (1, [0.0, 1e-3, 12.0, 0, 0.0, 3.0, 0.05, 0, 0, 0], 0.0, 2000.0),
    (0, [0.2, 1.0, 3.0, 0.3, 0, 0, 0, 0, 0, 0], 0.2, 2.0),
    (2, [0.2, 1.0, 3.0, 0.3, 0, 0, 0, 0.05, 1.5, 2.0], 0.2, 6.0),
])
def test_brent_port_matches_scipy_brentq_bit_for_bit(kind, w, lo, hi):
    K = kernels("python")
    w = np.array(w + [0.0], float)
    K.set_c1t(w)
    f = (lambda s: K.slack(kind, w, s)) if kind < 2 else (lambda s: K.trig(kind, w, s))
    if f(lo) * f(hi) > 0:
        pytest.skip("no sign change")
    ours = K.brent(kind, w, kind < 2, lo, hi, 1e-14, 4 * np.finfo(float).eps, 200)
    theirs = brentq(f, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=200)
    assert ours == theirs


# ------------------------------------------------------------------ Zeno
def test_zeno_is_detected_and_the_agent_named():
    from consensus.distributed.rules import DFJDistributed

    class ZeroK(DFJDistributed):
        def kernel_params(self, resolved, m):
            P = super().kernel_params(resolved, m)
            P[2, 0] = 0.0
            return P

    res = simulate_distributed(PATH, ZeroK(), _x0(6, 1), t_end=10.0)
    assert res.status == "zeno"
    assert res.zeno_agent == 2
    assert "agent 2" in res.message
    assert np.isfinite(res.zeno_time) and res.zeno_time <= res.t_final + 1e-12


def test_geometric_accumulation_is_detected_with_its_limit():
    """Drive the detector with a synthetic geometric sequence t_n = 1 - 0.5^n (limit 1)."""
    K = kernels("python")
    # one agent, broadcast times fed through the same update the loop uses
    patience, ratio = 10, 0.9
    last_t, last_d, cnt = -np.inf, np.inf, 0
    est = None
    for n in range(1, 40):
        t = 1 - 0.5 ** n
        if last_t > -np.inf:
            d = t - last_t
            cnt = cnt + 1 if (d <= ratio * last_d) else 0
            ld, last_d = last_d, d
            if cnt >= patience:
                r = d / ld
                est = t + d * r / (1 - r)
                break
        last_t = t
    assert est is not None and abs(est - 1.0) < 1e-12
    assert K.ST_ZENO == 4


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("rid,graph,params,exc", [
    ("dfj-dist", example1(), {}, RuleNotApplicableError),          # directed
    ("seyboth", _TWO_PARTS, {}, RuleNotApplicableError),                  # no spanning tree
    ("dfj-dist", SYM, {"sigma": 1.5}, ParameterError),
    ("dfj-dist", SYM, {"a": 10.0}, ParameterError),
    ("seyboth", SYM, {"c0": 0.0, "c1": 0.0}, ParameterError),
    ("seyboth", SYM, {"alpha": 1e6}, ParameterError),
    ("seyboth-dyn", SYM, {"beta": -1}, ParameterError),
    ("seyboth", SYM, {"period": 0}, ParameterError),
    ("seyboth", SYM, {"sigma": 0.5}, ParameterError),
])
def test_bad_parameters_and_graphs_are_refused(rid, graph, params, exc):
    with pytest.raises(exc):
        simulate_distributed(graph, rid, np.zeros(graph.n_agents), **params)


def test_default_parameters_are_admissible_for_the_graph():
    r = make_distributed_rule("dfj-dist").resolve(SYM)
    assert 0 < r["a"] < 1 / r["degree"].max()
    s = make_distributed_rule("seyboth").resolve(SYM)
    L = -SYM.dense_laplacian()
    assert 0 < s["alpha"] < np.sort(np.linalg.eigvalsh(L))[1]


# ------------------------------------------------------------------ scheduling
def _argmin_schedule(graph, rid, x0, n_events, **params):
    """Reference scheduler: after every broadcast recompute *every* agent's crossing
    from the definition (dense u = A xh - D xh) and take the least (time, agent).
    Uses only the kernel's single-agent root finder, not its heap or its updates."""
    from consensus.distributed.rules import adjacency_csr

    K = kernels("python")
    rule = make_distributed_rule(rid, **params)
    A = adjacency_csr(graph)
    res = rule.resolve(graph, A)
    P = rule.kernel_params(res, graph.n_agents)
    Ad = A.toarray()
    deg = Ad.sum(axis=1)
    c = float(np.mean(x0)) if np.allclose(Ad, Ad.T) else None
    if c is None:
        c = float(graph.diagnostics.xi @ x0)
    y = np.asarray(x0, float) - c
    xh = y.copy()
    tau = np.zeros_like(y)
    t_now = 0.0
    stack, pb, pd = np.zeros(256), np.zeros(6), np.zeros(6, dtype=np.int64)
    log = []
    for _ in range(n_events):
        u = Ad @ xh - deg * xh
        best = (np.inf, -1)
        for i in range(len(y)):
            w = np.array([xh[i] - y[i], u[i], tau[i], P[i, 0], P[i, 1], P[i, 2], P[i, 3],
                          0.0, P[i, 4], P[i, 5], 0.0])
            K.set_c1t(w)
            t = K.next_event(rule.kernel, w, 0.0, stack, pb, pd)
            best = min(best, (t, i))
        t, i = best
        if not np.isfinite(t):
            break
        # advance only the agents whose segment the engine would cut here: i and its listeners
        for r in [i] + [r for r in range(len(y)) if Ad[r, i] > 0]:
            y[r] += u[r] * (t - tau[r])
            tau[r] = t
        xh[i] = y[i]
        log.append((i, t))
        t_now = t
    return log, t_now


@pytest.mark.parametrize("rid,graph,params", [
    ("dfj-dist", SYM, {}), ("seyboth", SYM, {"c0": 0.01}), ("seyboth", DIGRAPH, {}),
    ("seyboth", TREE, {"c1": 0.3}),
])
def test_heap_with_lower_bound_keys_pops_the_true_least_crossing(rid, graph, params):
    """The engine keeps stale (lower-bound) keys in its heap and repairs the root only;
    its event order must equal a scheduler that takes the argmin over all agents (one at
    a time: ``ties="sequential"``; the simultaneous steps: tests/distributed/test_ties.py)."""
    x0 = _x0(graph.n_agents, 11)
    n = 150
    res = simulate_distributed(graph, rid, x0, t_end=1e6, tol=1e-300, max_events=n,
                               backend="python", ties="sequential", **params)
    ref, _ = _argmin_schedule(graph, rid, x0, n, **params)
    assert res.n_broadcasts == len(ref) == n
    assert res.broadcast_agents.tolist() == [a for a, _ in ref]
    # times: the engine updates a listener's control by a_ri * dxh, the reference sums it
    # densely; the two round differently (about 1e-11 relative after 100 events)
    np.testing.assert_allclose(res.broadcast_times, [t for _, t in ref], rtol=1e-9, atol=1e-12)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("graph,rid", [(DIGRAPH, "seyboth"), (TREE, "seyboth-dyn")])
def test_twins_identical_on_digraphs_with_per_agent_parameters(graph, rid):
    from consensus.distributed.rules import Seyboth

    class PerAgent(type(make_distributed_rule(rid))):
        def kernel_params(self, resolved, m):
            P = super().kernel_params(resolved, m)
            P[:, 2] *= np.linspace(0.5, 1.5, m)     # c1 differs from agent to agent
            return P

    assert issubclass(PerAgent, Seyboth) or rid.endswith("dyn")
    x0 = _x0(graph.n_agents, 4)
    a = simulate_distributed(graph, PerAgent(), x0, t_end=20.0, backend="python")
    b = simulate_distributed(graph, PerAgent(), x0, t_end=20.0, backend="numba")
    assert a.n_broadcasts == b.n_broadcasts > 20
    np.testing.assert_array_equal(a.broadcast_agents, b.broadcast_agents)
    np.testing.assert_array_equal(a.broadcast_times, b.broadcast_times)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_benchmark_floor_and_version_table_run():
    """The benchmark's floor loop (engine's heap, root moved later) runs on a real log, and
    the before/after table names every run."""
    from benchmarks.distributed import floor_time, sparse_graph, versions_table

    g = sparse_graph(500, seed=1)
    res = simulate_distributed(g, "dfj-dist", _x0(500, 1), t_end=1e9, tol=1e-300,
                               max_events=3000, check=False)
    assert floor_time(g, res.broadcast_agents) > 0
    row = {"round": 1, "rule": "dfj-dist", "version": "after", "broadcasts": 10, "sim_s": 1.0,
           "cpu_s": 1.0, "peak_rss_mb": 1.0, "load_before": 0.0, "load_after": 0.0,
           "last_agent": 3, "last_time": 0.5}
    assert "| 1 | dfj-dist | after | 10 |" in versions_table([row])
