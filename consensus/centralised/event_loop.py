"""The one exact event loop, shared by :func:`consensus.simulate` and :func:`consensus.simulate_batch`.

Between two triggering instants the control is held, so the trajectory is
exactly ``x(t_k + s) = x(t_k) + s L x(t_k)`` (eq. xs). The loop asks the rule
for the exact interval to the next instant (a closed-form root), jumps there
and repeats, for ``R`` runs at once (``R = 1`` for :func:`consensus.simulate`).
There is no time grid.

Deviation coordinates
---------------------
The state is stored as ``e = x - nu 1`` with ``nu = xi^T x(0)`` (Theorems 1
and 4: the agreement value), never as ``x``. Since ``L 1 = 0`` the dynamics
are unchanged (``u = L x = L e``), and every trigger condition of the paper
depends on ``e`` and ``L e`` only, so no large common value is ever
subtracted: the disagreement keeps its relative precision however small it
gets. In exact arithmetic the root SCC's ``xi^K``-weighted mean of ``e``
stays 0; after every step it is reset to 0, which removes the round-off
of that invariant. Without a spanning tree there is no ``nu``; the loop then
uses ``e = x - mean(x(0)) 1`` (any constant would do, since ``L 1 = 0``).

Block scaling
-------------
Deep into a run an SCC's disagreement can fall far below float64's range
(the root SCC keeps triggering while the others catch up; the model never
stops it). Each SCC ``k`` is therefore stored as ``e^k = y^k 2^{p_k}``
with an integer exponent ``p_k`` of its own, renormalised whenever
``max |y^k|`` leaves ``[2^-64, 2^64]`` (the discriminant of a first
crossing is quartic in ``e``). Every condition is homogeneous in
the SCC's pair ``(e^k, u^k)``, so the rules receive each pair scaled by a
power of two of its own, which is exact. While every exponent is 0 (the
usual case) the loop is the plain one: one product with ``L`` per instant.

In the multiprecision oracle (:class:`consensus.centralised.arith.Multiprecision`) the
same loop runs on mpf values, whose exponent is unbounded, with no scaling.

The round-off floor of the first version is gone: an SCC stops imposing
triggers only when its disagreement is exactly zero.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .rules.base import RunParams, times

__all__ = ["run_events", "EventRuns", "STOPS"]

#: Renormalise an SCC's mantissa when its largest entry leaves ``[2^-LIM, 2^LIM]``. The
#: first crossing squares the quadratic forms again (its discriminant is quartic in e), so
#: e^4 times the graph's weights must stay well inside float64's range.
_LIM = 64
_LO, _HI = 2.0 ** -_LIM, 2.0 ** _LIM

#: Consecutive geometrically shrinking intervals that make a Zeno accumulation.
_GEOMETRIC = 12

#: Why a run stopped (the statuses of :data:`consensus.centralised.result.STATUSES`).
STOPS = ("converged", "t_end", "settled", "zeno", "max_events", "budget", "overflow")


@dataclass
class EventRuns:
    """Per-run outcome of :func:`run_events` (arrays of length ``R``)."""

    T1: np.ndarray
    status: np.ndarray
    t_final: np.ndarray
    x_final: np.ndarray | None
    e_final: np.ndarray | None   # x_final - nu 1 (float64), every digit kept
    n_events: np.ndarray        # instants <= T1, t = 0 included (all when T1 not reached)
    n_events_total: np.ndarray
    min_interval: np.ndarray
    max_interval: np.ndarray
    sum_interval: np.ndarray
    iterations: int
    zeno_at: np.ndarray | None = None  # accumulation point of a Zeno run
    events: np.ndarray | None = None   # with ``record``: every instant of the run, 0 first
    rec_e: np.ndarray | None = None    # with ``record``: the recorded agents' deviations
    backend: str = "numpy"             # which loop ran: "numpy", "numba" or "python"
    twin: tuple | None = None          # with ``twin``: (instants, T1, status, seconds)


class _Scaler:
    """Per-SCC power-of-two scaling of a batch of deviations (see the module docstring)."""

    def __init__(self, state, lap):
        self.K = state.n_blocks
        self.block_of = state.block_of
        self.by_block = state.by_block
        self.starts = state.block_starts
        self.sizes = np.diff(np.append(self.starts, len(self.block_of)))
        self.LB = state.L_block
        lap = lap.tocsr() if sp.issparse(lap) else sp.csr_matrix(np.asarray(lap, dtype=float))
        coo = lap.tocoo()
        off = self.block_of[coo.row] != self.block_of[coo.col]
        self.off_rows, self.off_cols, self.off_data = coo.row[off], coo.col[off], coo.data[off]
        self.off_rb = self.block_of[self.off_rows]
        self.off_cb = self.block_of[self.off_cols]
        self.pairs = np.unique(np.column_stack([self.off_rb, self.off_cb]), axis=0) \
            if len(self.off_rb) else np.zeros((0, 2), dtype=int)
        self.m = lap.shape[0]

    def max_abs(self, Y):
        """``max |y^k|`` per run and SCC, shape ``(r, K)`` (never overflows)."""
        if not Y.shape[1]:
            return np.zeros((len(Y), self.K))
        return np.maximum.reduceat(np.abs(Y[:, self.by_block]), self.starts, axis=1)

    def magnitudes(self, Y):
        """A size of each SCC's mantissa per run, shape ``(r, K)``: ``||y||_2`` for ``K = 1``
        (one dot product), ``max |y^k|`` otherwise. Either is a lower bound of ``||y^k||_2``."""
        if self.K == 1:
            if len(Y) == 1:
                return np.array([[np.sqrt(Y[0] @ Y[0])]])
            return np.sqrt(np.einsum("ij,ij->i", Y, Y))[:, None]
        return np.maximum.reduceat(np.abs(Y[:, self.by_block]), self.starts, axis=1)

    def common(self, P):
        """``sigma_k = max(p_k, p_j for every SCC j that SCC k listens to)``, shape ``(r, K)``."""
        sig = P.copy()
        if len(self.pairs):
            k, j = self.pairs[:, 0], self.pairs[:, 1]
            for r in range(len(P)):
                np.maximum.at(sig[r], k, P[r, j])
        return sig

    def control(self, Y, P, sig, lap):
        """``(E, U)`` with ``E^k = e^k 2^{-sigma_k}``, ``U^k = u^k 2^{-sigma_k}``, ``u = L e``."""
        E = np.ldexp(Y, (P - sig)[:, self.block_of])
        U = times(self.LB, E)
        if len(self.off_data):
            # cross-SCC input L^{k,j} e^j into SCC k, in SCC k's scale, run by run
            for r in range(len(Y)):
                w = np.ldexp(self.off_data * Y[r, self.off_cols],
                             P[r, self.off_cb] - sig[r, self.off_rb])
                U[r] += np.bincount(self.off_rows, weights=w, minlength=self.m)
        return E, U


def run_events(graph, rules, states, run_of_rule, X0, *, t_end, tol, margin, max_events,
               zeno_floor, zeno_patience, max_wall_time, keep_final=True, on_event=None,
               jitter=None, record=None, backend=None, floats=True, twin=None):
    """Advance ``R`` runs of one rule to their stops, exactly.

    Parameters
    ----------
    graph : Graph
    rules : list of Rule
        The distinct rule objects (one id; e.g. one gamma each).
    states : list of RuleState
        ``rules[i].prepare(...)``, all in one arithmetic (``states[0].arith``).
    run_of_rule : ndarray of int
        ``states[run_of_rule[j]]`` belongs to run ``j``.
    X0 : ndarray, shape (R, m)
        Initial states (float64).
    on_event : callable, optional
        ``on_event(t, e, p)`` after every instant of a single run (``R = 1``):
        the time, the mantissas ``y`` and the per-SCC exponents ``p``
        (``e^k = y^k 2^{p_k}``; ``p`` is None in the multiprecision arithmetic).
    t_end, tol, margin, max_events, zeno_floor, zeno_patience, max_wall_time
        As in :func:`consensus.simulate`.
    jitter : (float, numpy.random.Generator or int), optional
        ``(h, rng)``: after every step multiply each entry of the state by
        ``1 + h w`` with ``w ~ U[-1, 1]`` (float64 only; an int is a seed,
        :class:`~consensus.centralised.jitter.JitterStream`). A run with a jitter
        ``h`` much larger than the unit round-off, but small, is a *noise
        twin*: its distance to the plain run measures how much a relative
        error made at any instant can move the later instants
        (:func:`consensus.centralised.simulate.roundoff_amplification`).
    record : (ndarray of int, int), optional
        ``(agents, every)`` for a single float64 run: keep every instant
        (``EventRuns.events``, ``t = 0`` first) and, at every ``every``-th instant
        ``n`` (``n`` counted as ``n_events_total`` counts), the deviations
        ``e = x - nu 1`` of ``agents`` (``EventRuns.rec_e``, one row each).
    backend : {"auto", "numba", "python", "numpy"}, optional
        Which loop runs a float64 run: the compiled kernel
        (:mod:`consensus.centralised.compiled`; ``"python"`` is its plain-Python
        twin), or the numpy loop below. ``None``: ``$ETC_EVENT_LOOP`` or
        ``"auto"`` (the compiled kernel when numba is installed and the rule has a
        compiled form, see :func:`choose_backend`). The multiprecision oracle
        always runs the numpy loop.
    floats : bool
        The plain-Python form of the compiled kernel on Python floats (default) or on
        numpy scalars (``False``; the same operations, the same bits, about half as
        fast; ignored by the other loops; :func:`consensus.centralised.compiled._call`).
    twin : (float, int), optional
        ``(h, seed)`` for a single float64 run: also run its noise twin (``jitter=(h,
        seed)``, its instants logged, no states kept) after it, in this call, on the
        arguments the run's loop prepared (``EventRuns.twin``: its instants, ``T1``,
        status and seconds; None when the run was stopped by ``max_wall_time``, whose
        deadline the twin shares). The same bits as a separate call.

    Returns
    -------
    EventRuns
    """
    start = time.perf_counter()
    be, kind = choose_backend(backend, rules[0], states[0], X0)
    if be != "numpy":
        from .compiled import run_compiled

        return run_compiled(be, kind, graph, rules, states, run_of_rule, X0, t_end=t_end,
                            tol=tol, margin=margin, max_events=max_events,
                            zeno_floor=zeno_floor, zeno_patience=zeno_patience,
                            max_wall_time=max_wall_time, keep_final=keep_final,
                            record=record, jitter=jitter, on_event=on_event, floats=floats,
                            twin=twin)
    if jitter is not None and not isinstance(jitter[1], np.random.Generator):
        jitter = (jitter[0], np.random.default_rng(jitter[1]))   # the numpy loop draws
    if record is not None and on_event is None and states[0].arith.dtype is not object:
        on_event, rec_log = _recorder(states[0], record)
    else:
        rec_log = None
    out = _run_numpy(graph, rules, states, run_of_rule, X0, t_end=t_end, tol=tol,
                     margin=margin, max_events=max_events, zeno_floor=zeno_floor,
                     zeno_patience=zeno_patience, max_wall_time=max_wall_time,
                     keep_final=keep_final, on_event=on_event, jitter=jitter)
    if rec_log is not None:
        ev, rows, agents = rec_log
        out.events = np.asarray(ev)
        out.rec_e = np.asarray(rows, dtype=float).reshape(len(rows), len(agents))
    if twin is not None and str(out.status[0]) != "budget":
        t0 = time.perf_counter()
        left = None if max_wall_time is None else max(
            float(max_wall_time) - (t0 - start), 1e-3)
        tw = run_events(graph, rules, states, run_of_rule, X0, t_end=t_end, tol=tol,
                        margin=margin, max_events=max_events, zeno_floor=zeno_floor,
                        zeno_patience=zeno_patience, max_wall_time=left, keep_final=False,
                        record=(np.zeros(0, dtype=np.int64), 1), jitter=twin, backend="numpy")
        out.twin = (np.asarray(tw.events), float(tw.T1[0]), str(tw.status[0]),
                    time.perf_counter() - t0)
    return out


def choose_backend(backend, rule, state, X0):
    """``(backend, kind)``: the loop that runs this request and the rule's kernel code.

    ``"auto"`` takes the compiled kernel when numba is installed, the rule has a
    compiled form (:func:`consensus.centralised.compiled.rule_kind`: every rule of the
    registry) and the kernel is loaded or may be loaded now. A single run of a small
    graph (:func:`~consensus.centralised.compiled.plain_python_suffices`: the paper's
    examples) takes the kernel's plain-Python form unless the compiled one is loaded
    already: the same source and the same answer, bit for bit, without numba's 0.4 s of
    loading (or without numba). A larger graph while the kernel is being compiled in a
    background thread (the dashboard's warm-up), or without numba, takes the numpy loop.
    An explicit ``"numba"`` or ``"python"`` for a rule without a compiled form raises.
    """
    from . import compiled

    if backend is None:
        backend = compiled.default_backend()
    if backend not in compiled.BACKENDS:
        raise ValueError(f"backend: one of {', '.join(compiled.BACKENDS)}, got {backend!r}")
    if state.arith.dtype is object or backend == "numpy":
        return "numpy", None
    kind = compiled.rule_kind(rule)
    if backend == "auto":
        if kind is None:
            return "numpy", None
        X0 = np.asarray(X0)
        small = compiled.plain_python_suffices(X0.shape[-1], X0.shape[0] if X0.ndim == 2 else 1)
        if compiled.numba_available() and (compiled.is_ready()
                                           or not (small or compiled.warming())):
            return "numba", kind
        if small:        # the same source as the compiled loop, so the same answer
            return "python", kind
        return "numpy", None
    if kind is None:
        raise ValueError(f"backend: rule {rule.id} has no compiled form; use backend='numpy'")
    return backend, kind


def _recorder(state, record):
    """An ``on_event`` for :func:`run_events`' ``record`` on the numpy loop."""
    agents, every = np.asarray(record[0], dtype=int), int(record[1])
    bo = state.block_of[agents]
    ev, rows = [0.0], []

    def on_event(t, y, p):
        ev.append(float(t))
        if len(ev) % every == 0:
            ya = y[agents]
            rows.append(np.ldexp(ya, p[bo]) if p.any() else ya.copy())

    return on_event, (ev, rows, agents)


def _run_numpy(graph, rules, states, run_of_rule, X0, *, t_end, tol, margin, max_events,
               zeno_floor, zeno_patience, max_wall_time, keep_final=True, on_event=None,
               jitter=None):
    """The numpy loop: all runs of a batch advanced together, one array operation each."""
    start = time.perf_counter()
    rule = rules[0]
    state = states[0]
    arith = state.arith
    exact = arith.dtype is object
    d = graph.diagnostics
    R, m = X0.shape
    K = state.n_blocks
    block_of = state.block_of
    lap = state.laplacian
    has_nu = d.has_spanning_tree
    run = RunParams.of(rules, states, run_of_rule)

    # deviation coordinates
    if exact:
        if R != 1:
            raise ValueError("the multiprecision arithmetic runs one run at a time")
        nu = np.array([state.nu if has_nu else arith.array(X0[0]).mean()], dtype=object)
        Y = arith.array(X0) - nu[:, None]
        root = None
    else:
        nu = X0 @ d.xi if has_nu else X0.mean(axis=1)
        Y = X0 - nu[:, None]
    root = state.diagnostics.root_block if has_nu else None
    root_agents = None if root is None or root.size < 2 else root.agents
    root_all = root_agents is not None and root.size == m  # strongly connected: in place
    root_xi = None if root_agents is None else np.asarray(root.xi, dtype=arith.dtype)
    if root_all:
        xi_all = np.zeros(m, dtype=arith.dtype) if not exact else arith.zeros(m)
        xi_all[root_agents] = root_xi
    scaler = None if exact else _Scaler(state, lap)
    P = np.zeros((R, K), dtype=np.int64)
    scaled = np.zeros(R, dtype=bool)  # runs with a nonzero exponent somewhere
    tol2 = arith.scalar(tol) ** 2 if exact else None  # float64: tol is squared in scale

    # outputs
    out = EventRuns(np.full(R, np.nan), np.empty(R, dtype=object), np.empty(R),
                    np.empty((R, m)) if keep_final else None,
                    np.empty((R, m)) if keep_final else None, np.empty(R, dtype=np.int64),
                    np.empty(R, dtype=np.int64), np.empty(R), np.empty(R), np.empty(R), 0,
                    np.full(R, np.nan))

    acc = np.zeros(R)  # the Zeno accumulation point, where estimated
    ids = np.arange(R)
    t = np.zeros(R, dtype=arith.dtype) if exact else np.zeros(R)
    T1 = np.full(R, np.nan, dtype=object) if exact else np.full(R, np.nan)
    stop_at = np.full(R, t_end, dtype=float)
    stop_at = stop_at.astype(object) if exact else stop_at
    n_tot = np.ones(R, dtype=np.int64)
    n_up = np.ones(R, dtype=np.int64)
    g_min = np.full(R, np.inf)
    g_max = np.full(R, -np.inf)
    g_sum = np.zeros(R)
    tiny = np.zeros(R, dtype=np.int64)
    shrink = np.zeros(R, dtype=np.int64)   # consecutive intervals shrinking by 10 % or more
    prev_gap = np.full(R, np.inf)
    t1_known = np.zeros(R, dtype=bool)
    if has_nu:
        at0 = _le(_norms(Y), tol) if not exact else _le(_rowdot(Y, Y), tol2)
        T1[at0] = 0.0
        t1_known |= at0
        stop_at[at0] = np.minimum(stop_at[at0].astype(float), margin)

    def x_of(rows, Ydev, Pexp):
        """``(e, x = nu 1 + e)`` (float64) for the given rows."""
        if exact:
            return arith.to_float(Ydev), arith.to_float(nu[rows, None] + Ydev)
        e = np.ldexp(Ydev, Pexp[:, block_of]) if Pexp.any() else Ydev
        return e, nu[rows, None] + e

    def finish(mask, t_fin, ex_fin, status):
        e_fin, x_fin = ex_fin
        sel = ids[mask]
        out.T1[sel] = _f(T1[mask])
        out.status[sel] = status
        out.t_final[sel] = _f(t_fin)
        if keep_final:
            out.x_final[sel] = x_fin
            out.e_final[sel] = e_fin
        out.n_events[sel] = n_up[mask]
        out.n_events_total[sel] = n_tot[mask]
        out.min_interval[sel] = g_min[mask]
        out.max_interval[sel] = g_max[mask]
        out.sum_interval[sel] = g_sum[mask]
        if status == "zeno":
            out.zeno_at[sel] = acc[mask]

    iterations = 0
    run_ids, run_r = None, None
    Mrun = None
    if not exact:  # start inside [2^-64, 2^64] per SCC, whatever the scale of x(0)
        Y, P, shifted, _ = _renormalize(scaler.max_abs(Y), Y, P, block_of)
        if shifted:
            scaled = P.any(axis=1)
        Mrun = scaler.magnitudes(Y).max(axis=1) if m else np.zeros(R)
    while len(ids):
        iterations += 1
        r = len(ids)
        # the held control u = L e, per SCC in a scale of its own
        if exact or K == 1 or not scaled.any():
            # one SCC (or no exponent anywhere): e and u share one scale per run, so the
            # plain product serves; only the exponents P record the true size
            sig = P
            E = Y
            U = times(lap, Y)
        else:
            sig = scaler.common(P)
            E = Y.copy()
            U = np.empty_like(Y)
            sl = np.flatnonzero(scaled)
            E[sl], U[sl] = scaler.control(Y[sl], P[sl], sig[sl], lap)
            pl = np.flatnonzero(~scaled)
            if len(pl):
                U[pl] = times(lap, Y[pl])
        if run_ids is not ids:
            run_r, run_ids = run.take(ids), ids
        tau = rule.intervals(E, U, state, run_r)
        gone = np.zeros(r, dtype=bool)
        if not exact:
            bad = np.isnan(tau)  # a quadratic form overflowed: not a time at all
            if bad.any():
                e_bad, x_bad = x_of(np.flatnonzero(bad), Y[bad], P[bad])
                finish(bad, t[bad], (e_bad, x_bad), "overflow")
                gone |= bad
                tau = np.where(bad, np.inf, tau)
            tau = np.where(tau >= 0, tau, 0.0)
        # T1: first entry into the ball ||e(t)|| <= tol on this segment
        if has_nu and not t1_known.all():
            look = ~t1_known
            if not exact and (K == 1 or not scaled.any()):
                # cheap test first: ||e + s u|| >= ||e|| - s ||u|| > tol on the whole segment?
                # (in the mantissas' scale: tol 2^-p for one SCC with exponent p)
                horizon = np.minimum(tau, stop_at - t)
                unorm = np.sqrt(U[0] @ U[0])[None] if r == 1 else np.sqrt(_rowdot(U, U))
                with np.errstate(invalid="ignore", over="ignore", under="ignore"):
                    tol_p = np.ldexp(tol, -P[:, 0]) if K == 1 else tol
                    look &= ~(Mrun - horizon * unorm > tol_p)
            if look.any():
                w = np.flatnonzero(look)
                horizon = np.minimum(tau[w], stop_at[w] - t[w]) if not exact else \
                    np.array([min(tau[i], stop_at[i] - t[i]) for i in w], dtype=object)
                s1 = _ball_entries(arith, E[w], U[w], None if exact else sig[w], block_of,
                                   tol2 if exact else tol, horizon)
                hit = _le(s1, horizon)
                if hit.any():
                    wh = w[hit]
                    T1[wh] = t[wh] + s1[hit]
                    t1_known[wh] = True
                    stop_at[wh] = np.minimum(stop_at[wh], T1[wh] + margin) if not exact else \
                        np.array([min(a, b + margin) for a, b in zip(stop_at[wh], T1[wh])],
                                 dtype=object)
        end = (stop_at <= t + tau) & ~gone
        if end.any():
            idx = np.flatnonzero(end)
            dt = (stop_at[idx] - t[idx])
            ye = E[idx] + dt[:, None] * U[idx]
            xe = x_of(idx, ye, sig[idx])
            conv = t1_known[idx]
            quiet = np.array([not (tau[i] < np.inf) for i in idx], dtype=bool) & ~conv & has_nu
            for st, sub in (("converged", conv), ("settled", quiet), ("t_end", ~conv & ~quiet)):
                if sub.any():
                    msk = np.zeros(r, dtype=bool)
                    msk[idx[sub]] = True
                    finish(msk, stop_at[msk], (xe[0][sub], xe[1][sub]), st)
            gone |= end
        if gone.any():  # compact first: the advance below then works on whole arrays
            keep = ~gone
            (ids, Y, P, scaled, t, nu, T1, t1_known, stop_at, n_tot, n_up, tiny, shrink, prev_gap,
             acc, g_min, g_max, g_sum, E, U, sig, tau) = (
                v[keep] for v in (ids, Y, P, scaled, t, nu, T1, t1_known, stop_at, n_tot, n_up,
                                  tiny, shrink, prev_gap, acc, g_min, g_max, g_sum, E, U, sig, tau))
            if Mrun is not None:
                Mrun = Mrun[keep]
            if not len(ids):
                break
        # advance every remaining run to its next instant
        if E is Y and len(ids) == 1 and not exact:
            Y[0] += tau[0] * U[0]
        else:
            Y = E + tau[:, None] * U
        if not exact:
            P = sig.copy() if sig is not P else P
            if jitter is not None:
                Y = Y * (1.0 + jitter[0] * jitter[1].uniform(-1.0, 1.0, size=Y.shape))
        if root_all:  # the root SCC's xi-weighted mean stays 0
            Y -= (Y @ xi_all)[:, None]
        elif root_agents is not None:
            sub = Y[:, root_agents]
            Y[:, root_agents] = sub - (sub @ root_xi)[:, None]
        t = t + tau
        gap = _f(tau) if exact else tau
        n_tot += 1
        if t1_known.any():
            upto = ~t1_known | _le(t, np.where(t1_known, T1, t))
        else:
            upto = None
        if upto is None or upto.all():
            n_up += 1
            np.minimum(g_min, gap, out=g_min)
            np.maximum(g_max, gap, out=g_max)
            g_sum += gap
        else:
            n_up[upto] += 1
            g_min[upto] = np.minimum(g_min[upto], gap[upto])
            g_max[upto] = np.maximum(g_max[upto], gap[upto])
            g_sum[upto] += gap[upto]
        tiny = np.where(gap <= zeno_floor, tiny + 1, 0)
        shrink = np.where(gap <= 0.9 * prev_gap, shrink + 1, 0)
        if shrink.max() >= _GEOMETRIC:
            # Zeno: intervals shrinking geometrically for _GEOMETRIC instants in a row down to
            # below 1e-9 of the time; the accumulation point t + gap r / (1 - r) lies ahead
            tf = _f(t)
            ratio = gap / prev_gap
            geo = (shrink >= _GEOMETRIC) & (gap <= 1e-9 * np.maximum(tf, 1.0))
            acc = np.where(geo, tf + gap * ratio / np.maximum(1 - ratio, 1e-300), tf)
            tiny = np.where(geo, zeno_patience, tiny)
        prev_gap = gap
        r = len(ids)
        gone = np.zeros(r, dtype=bool)
        if not exact:
            M = scaler.magnitudes(Y)
            Mrun = M.max(axis=1)
            finite = np.isfinite(Mrun)
            if not finite.all():
                nan = np.full((int((~finite).sum()), m), np.nan)
                finish(~finite, t[~finite], (nan, nan), "overflow")
                gone |= ~finite
                M = np.where(np.isfinite(M), M, 1.0)
            Y, P, shifted, M = _renormalize(M, Y, P, block_of)
            if shifted:
                scaled = P.any(axis=1)
                Mrun = M.max(axis=1)
        if on_event is not None and not gone[0]:
            on_event(t[0], Y[0], None if exact else P[0])
        zeno = ~gone & (tiny >= zeno_patience)
        if zeno.any():
            rows = np.flatnonzero(zeno)
            finish(zeno, t[zeno], x_of(rows, Y[zeno], P[zeno]), "zeno")
            gone |= zeno
        capped = ~gone & (n_tot >= max_events)
        if capped.any():
            rows = np.flatnonzero(capped)
            finish(capped, t[capped], x_of(rows, Y[capped], P[capped]), "max_events")
            gone |= capped
        if max_wall_time is not None and time.perf_counter() - start > max_wall_time:
            rest = ~gone
            if rest.any():
                rows = np.flatnonzero(rest)
                finish(rest, t[rest], x_of(rows, Y[rest], P[rest]), "budget")
                gone |= rest
        if gone.any():
            keep = ~gone
            (ids, Y, P, scaled, t, nu, T1, t1_known, stop_at, n_tot, n_up, tiny, shrink, prev_gap,
             acc, g_min, g_max, g_sum) = (
                v[keep] for v in (ids, Y, P, scaled, t, nu, T1, t1_known, stop_at, n_tot, n_up,
                                  tiny, shrink, prev_gap, acc, g_min, g_max, g_sum))
            if Mrun is not None:
                Mrun = Mrun[keep]
    out.iterations = iterations
    out.status = out.status.astype(str)
    return out


def _renormalize(M, Y, P, block_of):
    """Shift each SCC whose size ``M`` (shape ``(r, K)``) left ``[2^-64, 2^64]`` back to about 1.

    Returns ``(Y, P, shifted, M)``: the mantissas, the exponents (``e^k = y^k 2^{p_k}``,
    unchanged by the exact power-of-two shift), whether anything moved, and the new sizes.
    """
    out_of_range = (M > 0) & ((M < _LO) | (M > _HI))
    if not out_of_range.any():
        return Y, P, False, M
    shift = np.where(out_of_range, np.frexp(M)[1], 0)
    return np.ldexp(Y, -shift[:, block_of]), P + shift, True, np.ldexp(M, -shift)


def _le(a, b):
    """Element-wise ``a <= b`` for float or mpf (object) arrays, as a bool array."""
    if a.dtype == object or np.asarray(b).dtype == object:
        return np.array([x <= y for x, y in zip(a, np.broadcast_to(b, a.shape))], dtype=bool)
    return a <= b


def _f(v):
    """Float64 view of times that may be mpf (object arrays)."""
    a = np.asarray(v)
    if a.dtype == object:
        return np.array([float(x) for x in a.reshape(-1)], dtype=float).reshape(a.shape)
    return a.astype(float)


def _rowdot(a, b):
    if a.dtype == object:
        return (a * b).sum(axis=1)
    return np.einsum("ij,ij->i", a, b)


def _norms(Y):
    """Row-wise Euclidean norms without underflow (scaled by the largest entry)."""
    M = np.maximum(Y.max(axis=1), -Y.min(axis=1)) if Y.shape[1] else np.zeros(len(Y))
    safe = np.where(M > 0, M, 1.0)
    Z = Y / safe[:, None]
    return M * np.sqrt(np.einsum("ij,ij->i", Z, Z))


def _ball_entries(arith, E, U, sig, block_of, tol, horizon):
    """Per run, the first ``s >= 0`` with ``||e + s u||^2 <= tol^2`` (``inf`` if none).

    ``tol`` is the tolerance itself in float64 (squared only once in scale, so
    that ``tol = 1e-300`` works) and ``tol^2`` in mpf.
    ``E``, ``U`` are scaled per SCC by ``2^{-sigma_k}``; they are brought to
    one scale per run (the largest ``sigma``) first. A cheap test comes first:
    ``||e + s u|| >= max|e| - s max|u|``, so where that bound stays above
    ``tol`` on the segment no dot product is needed. The entry itself is
    solved around the closest point ``s* = -e.u/||u||^2``, so that no digits
    are lost to ``||e||^2 - tol^2`` when ``||e|| >> tol``.
    """
    r = len(E)
    if arith.dtype is object:  # tol is tol^2 here, in mpf
        out = np.empty(r, dtype=object)
        for i in range(r):
            out[i] = _ball_scalar(E[i], U[i], tol, arith.sqrt, arith._mp.inf)
        return out
    G = sig.max(axis=1)
    if sig.any():
        E = np.ldexp(E, (sig - G[:, None])[:, block_of])
        U = np.ldexp(U, (sig - G[:, None])[:, block_of])
    with np.errstate(over="ignore", under="ignore"):
        tolG = np.ldexp(tol, -G)
    emax = np.maximum(E.max(axis=1), -E.min(axis=1))
    umax = np.maximum(U.max(axis=1), -U.min(axis=1))
    with np.errstate(invalid="ignore", over="ignore"):
        far = emax - horizon * umax > tolG
    out = np.full(r, np.inf)
    near = np.flatnonzero(~far)
    for i in near:
        with np.errstate(over="ignore", under="ignore"):
            out[i] = _ball_scalar(E[i], U[i], tolG[i] ** 2, np.sqrt, np.inf) \
                if np.isfinite(tolG[i]) else 0.0
    return out


def _ball_scalar(e, u, tol2, sqrt, inf):
    ee = e @ e
    if ee <= tol2:
        return 0.0
    uu = u @ u
    if uu == 0:
        return inf
    s_star = -(e @ u) / uu
    if not s_star > 0:
        return inf  # moving away: the closest point on s >= 0 is s = 0, outside the ball
    w = e + s_star * u
    r2 = w @ w
    if r2 > tol2:
        return inf
    return max(0.0, s_star - sqrt((tol2 - r2) / uu))
