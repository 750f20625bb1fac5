"""Simulate one run of a triggering rule, exactly: the public entry point.

The event loop itself is :func:`consensus.centralised.event_loop.run_events`, shared with
:func:`consensus.simulate_batch`: between triggering instants the control is
held, so ``x(t_k + s) = x(t_k) + s L x(t_k)`` exactly (eq. xs); the rule
gives the exact interval to the next instant (a closed-form root) and the
loop jumps there. It runs in deviation coordinates ``e = x - nu 1`` with a
power-of-two scale per SCC, so no digit of the disagreement is lost however
small it gets; ``digits=D`` runs the same loop, rules and diagnostics in
mpmath at D digits (the multiprecision oracle).

It stops at ``t_end``, at consensus within ``tol`` (``T1``, found exactly as
the first root of ``||x(t) - nu 1||^2 = tol^2`` on the current segment, plus
an optional ``margin`` of time after it), or at ``max_events``; the result's
``status`` says which. A run whose intervals stay below ``zeno_floor`` for
``zeno_patience`` events in a row stops with status ``"zeno"``; a state that
is no longer finite stops with ``"overflow"``.
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from .arith import MAX_DIGITS, check_digits
from ..decided import HORIZON_TOL, WORST_CASE_AGENTS
from ..errors import ParameterError
from ..network.graph import Graph
from .result import SimulationResult, continuous_states
from .rules import Rule, make_rule
from .event_loop import run_events

__all__ = ["simulate", "check_x0", "random_x0", "roundoff_amplification", "ROUNDOFF_TOL",
           "ESCALATE_AGENTS", "HORIZON_TOL"]

#: Relative change of an instant that float64 round-off may cause before :func:`simulate`
#: hands the run to the multiprecision oracle (a tenth of the 1e-9 the oracle tests demand).
ROUNDOFF_TOL = 1e-10

#: Largest graph :func:`simulate` re-runs in the multiprecision oracle when float64 round-off
#: is amplified (the oracle's documented range, ``--digits``); larger graphs keep float64.
ESCALATE_AGENTS = 50

#: The noise twin's relative jitter per step (``2^-30``: far above the unit round-off
#: ``2^-53``, far below any physical scale) and the round-off it stands for: the engine's
#: local relative error per step is at most a few units ``u`` (``_KAPPA u``).
_JITTER = 2.0 ** -30


#: One-ulp twins of x(0) the oracle runs for the horizon of a run it took over.
HORIZON_TWINS = 2

#: Two oracle runs at different digits count as the same where every instant agrees to this.
ORACLE_SELF_TOL = 1e-12
_KAPPA = 4.0
_U = 2.0 ** -53


#: Largest ``|x_i(0)|`` accepted: ``nu`` and ``x - nu 1`` then stay finite in float64. Any
#: smaller scale, however large or small, keeps every digit (deviation coordinates).
X0_LIMIT = 1e300


def random_x0(n_agents: int, seed=None, low: float = -5.0, high: float = 5.0) -> np.ndarray:
    """``x(0) ~ U[low, high]^m`` (the paper's protocol: U[-5, 5])."""
    return np.random.default_rng(seed).uniform(low, high, size=n_agents)


def check_x0(x0, n_agents: int) -> np.ndarray:
    """Validate an initial state: a finite vector with one value per agent, ``|x_i| <= 1e300``."""
    try:
        x = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        for k, v in enumerate(np.ravel(np.asarray(x0, dtype=object))):
            try:
                float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"x0: value {k + 1} ({v!r}) is not a number") from None
        raise ParameterError(f"x0: values must be numbers, got {x0!r}") from None
    if x.ndim != 1:
        raise ParameterError(f"x0: must be a vector, got shape {x.shape}")
    if len(x) != n_agents:
        raise ParameterError(f"x0: has {len(x)} values but the graph has {n_agents} agents")
    bad = np.flatnonzero(~np.isfinite(x))
    if len(bad):
        raise ParameterError(f"x0: value {int(bad[0]) + 1} is not finite ({x[bad[0]]})")
    big = np.flatnonzero(np.abs(x) > X0_LIMIT)
    if len(big):
        raise ParameterError(f"x0: value {int(big[0]) + 1} ({x[big[0]]:g}) is outside the supported "
                             f"range |x_i| <= {X0_LIMIT:g} (x - nu 1 must stay finite)")
    return x.copy()


def _positive(name, v, allow_inf=False):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a positive number, got {v!r}") from None
    if not (f > 0) or (not allow_inf and not np.isfinite(f)):
        raise ParameterError(f"{name}: must be a positive finite number, got {v!r}")
    return f


def check_run_params(t_end, tol, margin, max_events, zeno_patience, max_wall_time):
    """Validate the stop parameters shared by :func:`simulate` and ``simulate_batch``.

    Returns ``(t_end, tol, margin, max_events, zeno_patience, max_wall_time)`` as numbers.
    """
    t_end = _positive("t_end", t_end)
    tol = _positive("tol", tol)
    try:
        margin = float(margin)
    except (TypeError, ValueError):
        raise ParameterError(f"margin: must be a number >= 0, got {margin!r}") from None
    if margin < 0 or not np.isfinite(margin):
        raise ParameterError(f"margin: must be >= 0, got {margin!r}")
    max_events = _count("max_events", max_events)
    zeno_patience = _count("zeno_patience", zeno_patience)
    if max_wall_time is not None:
        max_wall_time = _positive("max_wall_time", max_wall_time)
    return t_end, tol, margin, max_events, zeno_patience, max_wall_time


def _count(name, v, minimum=1):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer, float)) or v != int(v):
        raise ParameterError(f"{name}: must be an integer >= {minimum}, got {v!r}")
    if int(v) < minimum:
        raise ParameterError(f"{name}: must be >= {minimum}, got {v!r}")
    return int(v)


def simulate(
    graph: Graph,
    rule: Rule | str,
    x0=None,
    *,
    seed=None,
    t_end: float = 50.0,
    tol: float = 1e-4,
    margin: float = 0.0,
    max_events: int = 100_000,
    record_agents=None,
    record_every: int = 1,
    zeno_floor: float | None = None,
    zeno_patience: int = 25,
    max_wall_time: float | None = None,
    continuous_samples: int = 400,
    digits: int | None = None,
    check_roundoff: bool = True,
    check_wall_time: float | None = None,
    roundoff_threads: int | None = None,
    **rule_params,
) -> SimulationResult:
    """Simulate system (mg2) under a triggering rule, exactly.

    Parameters
    ----------
    graph : Graph
    rule : Rule or str
        A rule object, or a rule id (then ``rule_params`` such as ``gamma``
        and ``a`` build it).
    x0 : array_like, optional
        Initial state; drawn from ``U[-5, 5]^m`` with ``seed`` when omitted.
    t_end : float
        Hard end of the run.
    tol : float
        Consensus tolerance of ``T1`` (paper: 1e-4).
    margin : float
        Keep running this long after ``T1`` (for plots).
    max_events : int
        Cap on the number of triggering instants.
    record_agents : sequence of int, optional
        Record only these agents' states (default: all).
    record_every : int
        Record every n-th event state (default 1, which keeps the trajectory exact).
    zeno_floor, zeno_patience
        Zeno detection: intervals below ``zeno_floor`` (default
        ``1e-12 / max_i(-L_ii)``) for ``zeno_patience`` events in a row.
    max_wall_time : float, optional
        Wall-clock budget in seconds (status ``"budget"`` when exceeded), of the
        whole call: the round-off check gets what the run leaves of it (and says
        from which instant it did not check, where the budget stopped it).
    digits : int, optional
        Run the multiprecision oracle: the same rule, loop and diagnostics in
        mpmath at ``digits`` decimal digits (graphs of up to about 50 agents;
        slow). Compare two runs with :func:`consensus.centralised.compare.compare_runs`.
    check_roundoff : bool
        float64 only (default True): run a *noise twin* beside the run
        (:func:`roundoff_amplification`, about the run's own cost) and, where
        it shows that float64 round-off could move an instant by more than
        :data:`ROUNDOFF_TOL` (relative), run the multiprecision oracle
        instead, at the digits the amplification asks for (graphs of up to
        :data:`ESCALATE_AGENTS` agents; larger ones keep the float64 run and
        say where it stops being decided). ``extras["precision"]`` records
        the check, and ``result.horizon`` the decision horizon: the first
        instant one-ulp changes of ``x(0)`` move by more than
        :data:`HORIZON_TOL` (relative), measured by one-ulp twins in the
        oracle for a run it took over (one per agent on at most 16 agents: the
        worst case over the ulp box, :mod:`consensus.decided`), and the run's end
        for a run the twin kept in float64 (docs/REPRODUCTION.md, issue 24). Turn
        it off for sweeps (``result.horizon`` is then None).
    check_wall_time : float, optional
        Wall-clock budget of the round-off check (default: what ``max_wall_time``
        leaves of itself after the run; unbounded without it). Where it stops the
        check, the result says from which instant the run was not checked.
    roundoff_threads : int or None
        Where the noise twin runs: ``1``, after the run on the calling thread; ``2``, in
        a second thread beside the run (it depends on ``x(0)`` and the rule only, not on
        the run; the compiled event loop releases the GIL, so on two free cores the check
        costs about the run's wall time instead of twice it, for the same result to the
        bit). ``None`` (default, the CLI's): 2 when the run takes the compiled loop
        (numba, loaded: graphs of more than 12 agents), the process may use two CPUs and
        the graph has at least :data:`TWIN_THREAD_AGENTS` agents, else 1 (the plain-Python
        and numpy loops hold the GIL: a thread gains nothing there). The dashboard passes
        1. ``extras["precision"]["threads"]`` says which ran.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from consensus.network.presets import example1, EXAMPLE1_X0
    >>> res = simulate(example1(), "thm9", EXAMPLE1_X0, gamma=0.9)
    >>> res.status, round(res.consensus_value, 4)    # Section 5: 1.6304
    ('converged', 1.6304)
    >>> bool(np.allclose(np.diff(res.event_times), 0.1))  # T0 = 0.1
    True
    """
    if not isinstance(graph, Graph):
        raise ParameterError(f"graph: expected a consensus Graph, got {type(graph).__name__}")
    if isinstance(rule, str):
        rule = make_rule(rule, **rule_params)
    elif rule_params:
        raise ParameterError(f"{next(iter(rule_params))}: give parameters to the rule object, not to simulate()")
    m = graph.n_agents
    x0 = random_x0(m, seed) if x0 is None else check_x0(x0, m)
    t_end, tol, margin, max_events, zeno_patience, max_wall_time = check_run_params(
        t_end, tol, margin, max_events, zeno_patience, max_wall_time)
    record_every = _count("record_every", record_every)
    continuous_samples = _count("continuous_samples", continuous_samples, minimum=2)
    if record_agents is None:
        agents = np.arange(m)
    else:
        raw = np.asarray(record_agents)
        if raw.ndim != 1 or raw.dtype.kind not in "iu" or np.any((raw < 0) | (raw >= m)):
            raise ParameterError(f"record_agents: a list of integer indices in 0..{m - 1}")
        agents = raw.astype(int)
    if digits is not None:
        digits = check_digits(digits)
        if rule.mode == "continuous":
            raise ParameterError("digits: continuous control has no triggering instants to check; "
                                 "use digits with an event-based rule")
    state = rule.prepare(graph, x0, digits=digits)
    extras = {"a": _a_values(rule, state), "arithmetic": state.arith.name,
              "digits": digits}
    if max_wall_time is not None and digits is None and rule.mode != "continuous":
        _compiled_ready(graph.n_agents)   # the loop's one-time compile is not this run's work
    start = time.perf_counter()
    if rule.mode == "continuous":
        return _simulate_continuous(graph, rule, x0, state, t_end, tol, margin, agents,
                                    continuous_samples, start, extras, max_wall_time)
    d = graph.diagnostics
    if zeno_floor is None:
        zeno_floor = 1e-12 / max(d.max_in_degree, 1e-300)
    kw = dict(t_end=t_end, tol=tol, margin=margin, max_events=max_events, zeno_floor=zeno_floor,
              zeno_patience=zeno_patience, max_wall_time=max_wall_time)
    checking = check_roundoff and digits is None
    if checking and check_wall_time is not None:
        check_wall_time = _positive("check_wall_time", check_wall_time)
    threads = noise_threads_for(roundoff_threads, graph, rule, state, x0) if checking else 1
    twin_seconds = 0.0
    if threads >= 2:
        res, twin = _run_beside_noise_twin(graph, rule, x0, state, agents, record_every, extras,
                                           start, kw, check_wall_time)
    else:
        # the twin after the run in the same loop call, on the arguments the run prepared
        # (its own budget, check_wall_time, needs a call of its own: _checked makes it)
        with_twin = checking and check_wall_time is None
        res, twin = _simulate_events(graph, rule, x0, state, agents, record_every, extras,
                                     start, kw, twin=(_JITTER, 0) if with_twin else None)
        if twin is not None:
            twin, twin_seconds = twin[:3], twin[3]
    if not checking:
        return res
    return _checked(res, graph, rule, x0, state, kw, record_agents, record_every, check_wall_time,
                    twin=twin, threads=threads, twin_seconds=twin_seconds)


#: Fewest agents for which :func:`noise_threads_for` runs the noise twin beside the run
#: (docs/PERFORMANCE.md section 12, measured on random strongly connected graphs, thm9,
#: 2,000 events: 0.62 of the sequential wall time at 1,000 and 3,000 agents, 1.03-1.07 at
#: 20-300 agents, where the whole call takes 5-20 ms).
TWIN_THREAD_AGENTS = 1000


def noise_threads_for(requested, graph, rule, state, x0) -> int:
    """The threads of :func:`simulate`'s round-off check, 1 or 2 (``roundoff_threads``):
    ``requested`` if given (at least 1; more count as 2), else 2 where the run takes the
    compiled event loop (it releases the GIL; the plain-Python form small runs take and
    the numpy loop hold it), the process may run on two CPUs and the graph has at least
    :data:`TWIN_THREAD_AGENTS` agents."""
    from ..twin_threads import requested_threads, two_cpus
    from .event_loop import choose_backend

    if requested is not None:
        return requested_threads(requested)
    if graph.n_agents < TWIN_THREAD_AGENTS or rule.mode == "continuous":
        return 1
    if choose_backend(None, rule, state, np.asarray(x0)[None, :])[0] != "numba":
        return 1
    return 2 if two_cpus() else 1


def _run_beside_noise_twin(graph, rule, x0, state, agents, record_every, extras, start, kw,
                           check_wall_time):
    """The run and its noise twin at the same time, the twin in a worker thread:
    ``(result, twin)`` with ``twin`` what :func:`_noise_twin` returns. What both read is
    built first (the graph's kernel arrays, its diagnostics, the compiled loop loaded);
    BLAS is limited once around both (threadpoolctl's limits are the process's). The
    twin's budget is ``check_wall_time``, else ``max_wall_time``, from the same start as
    the run. Where the run raises, the twin is joined (its deadline or its end)."""
    import threading

    from . import compiled
    from .event_loop import choose_backend

    d = graph.diagnostics
    d.has_spanning_tree, d.xi, d.max_in_degree    # noqa: B018 - computed once, read by both
    if choose_backend(None, rule, state, np.asarray(x0)[None, :])[0] in ("numba", "python"):
        compiled.graph_arrays(state)              # cached per graph: built once, not twice
        if compiled.numba_available() and not compiled.is_ready():
            compiled.warm()
    wall = check_wall_time if check_wall_time is not None else kw["max_wall_time"]
    box = {}

    def work():
        try:
            box["twin"] = _noise_twin(graph, rule, x0, state, {**kw, "max_wall_time": wall},
                                      blas=False)
        except BaseException as exc:      # handed to the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=work, name="etc-consensus noise twin", daemon=True)
    with _single_thread_blas(graph.n_agents):
        worker.start()
        try:
            res = _simulate_events(graph, rule, x0, state, agents, record_every, extras, start,
                                   kw, blas=False)[0]
        finally:
            worker.join()
    if "error" in box:
        raise box["error"]
    return res, box["twin"]


def _compiled_ready(n_agents: int) -> None:
    """The compiled event loop compiled (or loaded from numba's cache) before a budgeted
    run's clock starts: a cold cache takes 17-35 s here, which a budget of seconds would
    spend on the compiler. Not while the dashboard warms it in the background (its runs
    take the numpy loop meanwhile, :func:`consensus.centralised.compiled.warm_in_background`)."""
    from . import compiled

    if compiled.plain_python_suffices(n_agents):
        return                    # the run takes the kernel's plain form (no compile)
    if compiled.numba_available() and not compiled.is_ready() and not compiled.warming():
        compiled.warm()


def _simulate_events(graph, rule, x0, state, agents, record_every, extras, start, kw,
                     blas=True, twin=None):
    """The event-based part of :func:`simulate`: one :func:`run_events` call, recorded
    (``blas``: BLAS limited to one thread here on large graphs; False where the caller
    limits it). Returns ``(result, twin)``: ``twin = (h, seed)`` runs the noise twin in
    the same call (:func:`run_events`' ``twin``; its seconds are not the run's
    ``wall_time``), else ``twin`` is None."""
    d = graph.diagnostics
    tol = kw["tol"]
    every = int(record_every)
    nu_f = float(state.nu)
    has_nu = d.has_spanning_tree
    ref = nu_f if has_nu else float(np.mean(x0))
    events = [0.0]
    rec_t, rec_x = [0.0], [x0[agents].copy()]
    rec_e = [x0[agents] - ref]
    block_of = state.block_of[agents]
    exact = state.arith.dtype is object

    gaps = []  # the oracle's intervals, differenced in mpf (float64 times cannot resolve them)
    last = [0]

    def on_event(t, y, p):
        if exact:
            gaps.append(float(t - last[0]))
            last[0] = t
        events.append(float(t))
        if len(events) % every == 0:
            rec_t.append(events[-1])
            if exact:
                rec_e.append(state.arith.to_float(y[agents]))
                rec_x.append(state.arith.to_float(y[agents] + (state.nu if has_nu else 0)) +
                             (0.0 if has_nu else ref))
            else:
                ya = y[agents]
                rec_e.append(np.ldexp(ya, p[block_of]) if p.any() else ya.copy())
                rec_x.append(ref + rec_e[-1])

    with state.arith.context(), _single_thread_blas(graph.n_agents if blas else 0):
        runs = run_events(graph, [rule], [state], np.zeros(1, dtype=int), x0[None, :],
                          on_event=on_event if exact else None,
                          record=None if exact else (agents, every), twin=twin, **kw)
    twin_run = runs.twin
    if not exact:  # the loop kept every instant and every every-th state of the agents
        events = runs.events.tolist()
        rec_t += events[every - 1::every][1 if every == 1 else 0:]
        rec_e += list(runs.rec_e)
        rec_x += list(ref + runs.rec_e)
    extras["event_loop"] = str(runs.backend)   # which loop ran: numba, python or numpy
    status = str(runs.status[0])
    t_fin = float(runs.t_final[0])
    x_fin = runs.x_final[0]
    T1 = float(runs.T1[0])
    if rec_t[-1] != t_fin or len(rec_t) == 1:
        rec_t.append(t_fin)
        rec_x.append(x_fin[agents].copy())
        rec_e.append(runs.e_final[0][agents])
    message = _message(status, d, T1, tol, t_fin, len(events))
    if status == "zeno":
        extras["zeno_at"] = float(runs.zeno_at[0])
        message += f"; the instants accumulate at t = {float(runs.zeno_at[0]):.12g}"
    if exact:
        extras["intervals"] = np.asarray(gaps)
    return SimulationResult(
        graph=graph, rule=rule, x0=x0, consensus_value=nu_f,
        event_times=np.asarray(events), times=np.asarray(rec_t), states=np.asarray(rec_x),
        recorded_agents=agents, t_final=t_fin, x_final=np.asarray(x_fin),
        status=status, message=message, T1=T1, tol=tol,
        exact_record=(every == 1),
        wall_time=time.perf_counter() - start - (twin_run[3] if twin_run is not None else 0.0),
        extras=extras, deviations=np.asarray(rec_e),
    ), twin_run


def roundoff_amplification(graph, rule, x0, state, events, kw, seed=0):
    """How far float64 round-off could move each instant of a run: the noise twin.

    The exact trajectory is a recurrence ``e_{k+1} = e_k + tau(e_k) L e_k``
    (eq. xs, with the rule's interval ``tau``). A float64 run makes a relative
    error of a few units ``u = 2^-53`` at every step; what matters is how much
    the later instants amplify an error made at *any* instant, not only at
    ``x(0)``. These differ: on a reducible graph an SCC whose step is set by
    another SCC (``gamma min_p tau^p``, Theorems 7/8, Corollary 6) can have a
    mode of ``L^{p,p}`` with ``|1 + tau lambda| > 1``: the model damps that
    mode early (short intervals) and amplifies it later, so an ulp of
    ``x(0)`` is harmless while an ulp of the state at a middle instant is
    not (issue 24: 1e-16 of ``e(t_30)`` moves instant 88 by 1e-2).

    The twin runs the same rule with every entry of the state multiplied by
    ``1 + h w``, ``w ~ U[-1, 1]``, after every step (``h = 2^-30``), so its
    distance ``d_k = |t'_k - t_k| / t_k`` to the run is ``h`` times that
    amplification (linear while ``d_k`` is small). The round-off of the run
    itself is then estimated as ``d_k * kappa u / h`` with ``kappa = 4``.
    What it cannot see: a perturbation direction the random jitter misses
    (one twin draws one random direction per step), and the exact
    input's own sensitivity beyond what the jitter excites.

    Returns ``(d, twin_T1, twin_status)``: the relative distances per instant
    of ``events`` (index ``k`` is instant ``k + 1``, counted as ``n_events``
    counts) up to the twin's last instant, the twin's ``T1`` and its status
    (``"budget"`` when ``max_wall_time`` stopped it: the instants past its last
    one are then not checked).
    """
    return _noise_distances(events, _noise_twin(graph, rule, x0, state, kw, seed))


def _noise_twin(graph, rule, x0, state, kw, seed=0, blas=True):
    """The noise twin of :func:`roundoff_amplification` itself, run: ``(its instants,
    its T1, its status)``. It does not depend on the run, so it may run beside it."""
    with state.arith.context(), _single_thread_blas(graph.n_agents if blas else 0):
        runs = run_events(graph, [rule], [state], np.zeros(1, dtype=int), x0[None, :],
                          record=(np.zeros(0, dtype=int), 1),
                          jitter=(_JITTER, seed), keep_final=False,
                          **kw)
    return np.asarray(runs.events), float(runs.T1[0]), str(runs.status[0])


def _noise_distances(events, twin):
    """:func:`roundoff_amplification`'s ``(d, twin_T1, twin_status)`` from the run's
    ``events`` and :func:`_noise_twin`'s result."""
    tw, T1, status = twin
    ev = np.asarray(events, dtype=float)
    n = min(len(ev), len(tw))
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.abs(tw[:n] - ev[:n]) / np.where(ev[:n] > 0, ev[:n], 1.0)
    return d, T1, status


def _checked(res, graph, rule, x0, state, kw, record_agents, record_every, check_wall_time=None,
             twin=None, threads=1, twin_seconds=0.0):
    """:func:`simulate`'s round-off check: the noise twin, then the oracle where it is needed.

    ``check_wall_time`` bounds the check; without it ``max_wall_time`` bounds the
    whole call (the check gets what the run left of it). ``twin``: the noise twin,
    already run beside the run (:func:`_noise_twin`; ``threads`` 2) or after it in the
    run's own loop call (``twin_seconds``: its time, counted in ``check_time``), else run
    here.
    Where the budget stops the twin, the instants past the twin's last are reported
    as not checked; where it stops an oracle re-run, the float64 run is kept and says
    from which instant it is not decided.
    """
    if res.status == "budget":
        # the twin would need the run's whole budget again to check a run that is cut
        # short anyway: not measured (result.horizon None), and said so
        return replace(res, message=res.message + "; the round-off check was not run (the "
                       "run was stopped by its wall-time budget)")
    start = time.perf_counter() - twin_seconds
    budget = check_wall_time if check_wall_time is not None else (
        None if kw["max_wall_time"] is None else kw["max_wall_time"] - res.wall_time)

    def left():
        return None if budget is None else max(budget - (time.perf_counter() - start), 1e-3)

    if twin is None:
        twin = _noise_twin(graph, rule, x0, state, {**kw, "max_wall_time": left()})
    d, twin_T1, twin_status = _noise_distances(res.event_times, twin)
    n_main = len(res.event_times)
    cut = twin_status == "budget" and len(d) < n_main
    if np.isfinite(res.T1) and res.T1 > 0 and not cut:
        # T1 is a decided quantity too; a twin that misses it is as far as it can be
        dT1 = abs(twin_T1 - res.T1) / res.T1 if np.isfinite(twin_T1) else np.inf
    else:
        dT1 = 0.0
    if len(d) < n_main and not cut:  # the twin stopped early: the later instants are not matched
        d = np.append(d, np.full(n_main - len(d), max(dT1, d.max(initial=0.0))))
    est = d * (_KAPPA * _U / _JITTER)
    worst = float(max(est.max(initial=0.0), dT1 * _KAPPA * _U / _JITTER))
    amp = float(max(d.max(initial=0.0), dT1)) / _JITTER
    over = np.flatnonzero(est > ROUNDOFF_TOL)
    first = int(over[0]) + 1 if len(over) else (n_main if worst > ROUNDOFF_TOL else None)
    info = {"checked": True, "tolerance": ROUNDOFF_TOL, "jitter": _JITTER,
            "amplification": amp if np.isfinite(amp) else None,
            "error_estimate": worst if np.isfinite(worst) else None,
            "first_instant": first, "escalated": False, "digits": None,
            "check_time": time.perf_counter() - start, "threads": int(threads)}
    if first is None and cut:
        k = len(d) + 1
        info["checked_to"] = len(d)
        msg = (f"; the round-off check was stopped by its wall-time budget at instant {len(d)}: "
               f"the instants from {k} on are not checked")
        return replace(res, message=res.message + msg, extras={**res.extras, "precision": info},
                       horizon=_horizon(k, float(res.event_times[k - 1]),
                                        "noise twin (stopped by the wall-time budget)", "unchecked"))
    if first is None:
        # float64 round-off (a few ulps at every step) moves no instant by ROUNDOFF_TOL, so
        # one ulp of x(0), one such error at the first step, moves none by HORIZON_TOL
        return replace(res, extras={**res.extras, "precision": info},
                       horizon=_horizon(None, None, "noise twin"))
    at = res.event_times[first - 1]

    def float64_limit(why, source):
        msg = (f"; float64 round-off could move the instants from instant {first} "
               f"(t = {at:.6g}) on by more than {ROUNDOFF_TOL:g} (relative): beyond it the "
               f"float64 run is not decided ({why})")
        # the float64 run's own limit, not the model's: the oracle cannot separate them here
        return replace(res, message=res.message + msg, extras={**res.extras, "precision": info},
                       horizon=_horizon(first, float(at), source, "float64"))

    if graph.n_agents > ESCALATE_AGENTS:
        return float64_limit(f"more than {ESCALATE_AGENTS} agents: no oracle re-run",
                             "float64 round-off (no oracle re-run)")
    D = _oracle_digits(d, n_main)
    okw = dict(t_end=kw["t_end"], tol=kw["tol"], margin=kw["margin"], max_events=kw["max_events"],
               record_agents=record_agents, record_every=record_every,
               zeno_floor=kw["zeno_floor"], zeno_patience=kw["zeno_patience"],
               check_roundoff=False)

    def oracle(x, digits, **more):
        return simulate(graph, rule, x, digits=digits, **{**okw, "max_wall_time": left(), **more})

    def stopped(run):
        return run.status == "budget"

    slow = ("the multiprecision oracle at {} digits did not finish within the wall-time budget; "
            "'etc-consensus simulate' without a budget decides it")
    # the oracle checks itself: a second run at more digits must give the same instants
    exact = oracle(x0, D)
    if stopped(exact):
        info["oracle_stopped"] = True
        return float64_limit(slow.format(D), "float64 round-off (oracle re-run stopped by the "
                                             "wall-time budget)")
    tried = [D]
    undecided = None
    for _ in range(3):
        D2 = min(MAX_DIGITS, D + max(10, D // 2))
        check = oracle(x0, D2)
        if stopped(check):
            info["oracle_stopped"] = True
            return float64_limit(slow.format(D2), "float64 round-off (oracle re-run stopped by the "
                                                  "wall-time budget)")
        tried.append(D2)
        undecided = _first_apart(exact.event_times, check.event_times, ORACLE_SELF_TOL)
        if undecided is None or D2 == MAX_DIGITS:
            break
        D, exact = D2, check
    info.update(escalated=True, digits=D, digits_tried=tried, oracle_undecided_from=undecided,
                float64_T1=float(res.T1), float64_n_events=int(res.metrics.n_events),
                check_time=time.perf_counter() - start)
    msg = (f"; float64 round-off could move instant {first} (t = {at:.6g}) by more than "
           f"{ROUNDOFF_TOL:g} (relative, noise twin): run by the multiprecision oracle at "
           f"{D} digits (float64 alone: T1 = {res.T1:.6g})")
    if undecided is not None:
        msg += (f"; the oracle at {tried[-2]} and {tried[-1]} digits part from instant {undecided} on: "
                "beyond it not even the oracle decides the instants")
    k, T1_decided, twins_to = _oracle_horizon(graph, rule, x0, exact, D, okw, run=oracle)
    per_agent = ("one per agent, the worst case over the ulp box" if len(x0) <= WORST_CASE_AGENTS
                 else f"{HORIZON_TWINS} of random signs")
    source, kind = f"one-ulp twins of x(0) ({per_agent}) in the oracle at {D} digits", "x0"
    if undecided is not None and (k is None or undecided < k):
        k, source, kind = undecided, f"the oracle at {tried[-2]} and {tried[-1]} digits", "oracle"
    elif twins_to is not None and (k is None or twins_to < k):
        k, source, kind = twins_to, "one-ulp twins of x(0) (stopped by the wall-time budget)", "unchecked"
    n_ev = len(exact.event_times)
    horizon = _horizon(k, float(exact.event_times[k - 1]) if k is not None and k <= n_ev else
                       (None if k is None else float(exact.t_final)), source, kind)
    horizon["T1_decided"] = T1_decided
    horizon["digits"] = D
    if kind == "x0":
        msg += (f"; decided to instant {k} of {n_ev}: beyond, the instants depend on the last "
                f"digits of x(0) (one ulp moves them by more than {HORIZON_TOL:g}); the oracle "
                f"at {D} digits decides them for the exact binary x(0) given")
        if T1_decided is not None:
            msg += ("; T1 itself is decided to that tolerance" if T1_decided else
                    "; a coarser quantity (T1 to fewer digits) may still be decided")
    elif kind == "oracle":
        msg += f"; decided to instant {k} of {n_ev} at most (the oracle's own limit)"
    elif kind == "unchecked":
        msg += (f"; the one-ulp twins of x(0) were stopped by the wall-time budget: the instants "
                f"from {k} on are not checked")
    info["check_time"] = time.perf_counter() - start
    return replace(exact, message=exact.message + msg,
                   wall_time=res.wall_time + info["check_time"],
                   extras={**exact.extras, "precision": info}, horizon=horizon)


def _horizon(instant, t, source, kind=None):
    """The horizon dict; ``kind`` says what limits the run from ``instant`` on: ``"x0"``
    (one-ulp changes of x(0): the model's horizon), ``"oracle"`` (the oracle at two
    digits disagrees), ``"float64"`` (float64 round-off, no oracle re-run) or
    ``"unchecked"`` (the check was stopped by the wall-time budget there); None when the
    run is decided to its end."""
    return {"instant": instant, "time": t, "tolerance": HORIZON_TOL, "source": source,
            "kind": None if instant is None else kind, "digits": None}


def _oracle_horizon(graph, rule, x0, exact, D, okw, seed=0, run=None):
    """The model's decision horizon of a run the oracle took over: one-ulp twins of ``x(0)``.

    On at most :data:`~consensus.decided.WORST_CASE_AGENTS` agents, the worst case over
    the ulp box (:mod:`consensus.decided`): one twin per agent, ``x_i(0)`` moved up by
    one ulp alone, each run by the oracle at the same ``D`` digits (whose own round-off
    is far below one ulp); an instant's change is the sum of theirs (relative), and
    ``T1``'s too. No random choice enters (``seed`` is not read). On larger graphs each
    of :data:`HORIZON_TWINS` twins moves every ``x_i(0)`` by one ulp, up or down at
    random (a lower estimate of the worst case).

    Returns the first instant (counted as ``n_events`` counts) at which the change
    exceeds :data:`HORIZON_TOL` (relative), or None; and whether ``T1`` stays within that
    tolerance (None without a ``T1``); and, where the wall-time budget stopped a twin
    before it parted, the first instant it did not reach (else None). ``run(x, digits,
    **kw)`` runs the oracle (default :func:`simulate` with ``okw``). Once the horizon is
    bounded and ``T1`` known not to be decided, the later twins stop at that instant
    (they cannot lower the bound, or, per agent, raise the sum before it).
    """
    if run is None:
        def run(x, digits, **more):
            return simulate(graph, rule, x, digits=digits, **{**okw, **more})
    if len(x0) <= WORST_CASE_AGENTS:
        return _oracle_worst_case(x0, exact, D, run)
    rng = np.random.default_rng(seed)
    first = None
    cut = None
    T1_ok = True if np.isfinite(exact.T1) else None
    for _ in range(HORIZON_TWINS):
        signs = rng.choice([-1.0, 1.0], size=len(x0))
        more = {"max_events": first} if first is not None and T1_ok is not True else {}
        twin = run(np.nextafter(x0, signs * np.inf), D, **more)
        n = len(twin.event_times)
        k = _first_apart(twin.event_times, exact.event_times, HORIZON_TOL)
        if more:      # capped on purpose at the instant found: only a parting before it counts
            if k is not None and k <= n:
                first = min(first, k)
            elif twin.status == "budget" and (cut is None or n + 1 < cut):
                cut = n + 1
            continue
        if twin.status == "budget" and exact.status != "budget":
            if k is not None and k <= n:
                first = k if first is None else min(first, k)
            elif cut is None or n + 1 < cut:
                cut = n + 1
            T1_ok = None if T1_ok is True else T1_ok
            continue
        if k is not None and (first is None or k < first):
            first = k
        if T1_ok is not None:
            T1_ok &= bool(abs(twin.T1 - exact.T1) <= HORIZON_TOL * exact.T1)
    return first, T1_ok, cut


def _oracle_worst_case(x0, exact, D, run):
    """:func:`_oracle_horizon` on a small graph: one one-ulp twin per agent, the sum of
    their relative changes per instant and of ``T1``'s. The sum of
    :func:`consensus.decided.worst_case`, except that an instant a twin lacks counts as
    apart: these twins move one ulp, so such a change is one an ulp makes (the per-agent
    engine's twins move thousands)."""
    ev = np.asarray(exact.event_times, dtype=float)
    n = len(ev)
    scale = np.where(ev > 0, ev, 1.0)
    S = np.zeros(n)
    dT1 = 0.0 if np.isfinite(exact.T1) else None
    first = cut = None
    for i in range(len(x0)):
        x = np.array(x0, dtype=float)
        x[i] = np.nextafter(x[i], np.inf)
        capped = first is not None and (dT1 is None or dT1 > HORIZON_TOL * exact.T1)
        twin = run(x, D, **({"max_events": first} if capped else {}))
        tw = np.asarray(twin.event_times, dtype=float)
        k = min(len(tw), n)
        d = np.full(n, np.inf)                # an instant the twin lacks: apart
        d[:k] = np.abs(tw[:k] - ev[:k]) / scale[:k]
        stopped = twin.status == "budget" and exact.status != "budget"
        if capped or stopped:
            d[k:] = np.nan                    # not reached: not compared
        if stopped and (cut is None or k + 1 < cut):
            cut = k + 1
        S += d
        if dT1 is not None and not capped:
            dT1 += abs(twin.T1 - exact.T1) if np.isfinite(twin.T1) and not stopped else np.inf
        over = np.flatnonzero(S > HORIZON_TOL)
        first = int(over[0]) + 1 if len(over) else None
    T1_ok = None if dT1 is None or cut is not None else bool(dT1 <= HORIZON_TOL * exact.T1)
    return first, T1_ok, (cut if first is None else None)


def _oracle_digits(d, n):
    """Digits for the oracle re-run from the noise twin's distances ``d`` (``n`` instants).

    The twin's distance grows geometrically while it is linear (``d < 1e-3``);
    past that it saturates and says nothing. The growth rate over the linear
    stretch is extrapolated to the run's last instant, giving the amplification
    ``A`` of a relative error, and ``D`` is chosen so that ``kappa 10^-D A <=
    1e-12`` (five digits more, at least 50: the oracle's documented default).
    """
    lin = np.flatnonzero((d > 1e3 * _JITTER * _U) & (d < 1e-3))
    if len(lin) >= 2 and lin[-1] > lin[0]:
        k1, k2 = lin[0], lin[-1]
        rate = max(0.0, (np.log10(d[k2]) - np.log10(d[k1])) / (k2 - k1))
        log_amp = np.log10(d[k2] / _JITTER) + rate * max(0, n - 1 - k2)
    else:
        log_amp = np.log10(max(d.max(initial=0.0), _JITTER) / _JITTER) if np.isfinite(
            d.max(initial=0.0)) else 40.0
    return int(min(MAX_DIGITS, max(50, np.ceil(12 + np.log10(_KAPPA) + log_amp) + 5)))


def _first_apart(a, b, tol):
    """First instant (counted as ``n_events`` counts) where two runs' instants part by more
    than ``tol`` (relative), or where one of them ends; None when they agree throughout."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = min(len(a), len(b))
    rel = np.abs(a[:n] - b[:n]) / np.where(b[:n] > 0, b[:n], 1.0)
    bad = np.flatnonzero(rel > tol)
    if len(bad):
        return int(bad[0]) + 1
    return None if len(a) == len(b) else n + 1


def _single_thread_blas(n_agents):
    """Level-1 BLAS on one thread for large graphs (threadpoolctl), scoped to the run.

    Threaded ``ddot`` on 20k-vectors stalls when the other cores are busy
    (6 ms per call instead of 10 us); the engine's vectors are far too short
    to gain from threads.
    """
    if n_agents < 5000:
        return nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return nullcontext()
    return threadpool_limits(1, user_api="blas")


def _a_values(rule, state):
    if not rule.uses_a:
        return None
    from .rules.error_norm import resolve_a

    return [float(v) for v in resolve_a(rule.a, state.diagnostics)]


def _message(status, d, T1, tol, t_fin, n_events):
    if status == "converged":
        msg = f"consensus within tol={tol:g} at T1={T1:.6g} after {n_events} triggering instants"
    elif status == "t_end":
        msg = f"reached t_end={t_fin:g} before consensus within tol={tol:g}"
    elif status == "settled":
        msg = (f"the rule imposed no further trigger at t={t_fin:.6g} (the disagreement is "
               f"exactly zero) before tol={tol:g} was met")
    elif status == "overflow":
        msg = (f"the state stopped being finite near t={t_fin:.6g} (overflow): the run is "
               "not consensus; use smaller weights or initial values")
    elif status == "zeno":
        msg = f"inter-event times collapsed towards 0 near t={t_fin:.6g} (Zeno behaviour)"
    elif status == "max_events":
        msg = f"stopped after max_events={n_events} triggering instants at t={t_fin:.6g}"
    else:
        msg = f"stopped by the wall-time budget at t={t_fin:.6g}"
    if d.no_consensus_reason:
        msg += "; consensus is not guaranteed: " + d.no_consensus_reason
    return msg


def _simulate_continuous(graph, rule, x0, state, t_end, tol, margin, agents, n_samples,
                         start, extras, max_wall_time=None):
    """Continuous control (mg4): ``x(t) = expm(L t) x0`` (scipy's expm_multiply).

    ``T1`` is bracketed on uniform samples of doubling windows (:func:`continuous_T1`)
    and refined on the exact exponential (:func:`_entries`); ``max_wall_time`` bounds the
    search (status ``"budget"``, the trajectory shown up to where it got).
    """
    lap = graph.laplacian
    nu = state.nu
    deadline = None if max_wall_time is None else start + max_wall_time
    found, searched = _continuous_search(lap, x0[None, :], np.array([nu]), tol, t_end,
                                         deadline=deadline)
    T1 = float(found[0])
    over = not np.isfinite(T1) and searched < t_end and np.isfinite(nu)
    t_hi = searched if over else t_end
    if np.isfinite(T1):
        t_hi = max(min(t_end, T1 + margin) if margin > 0 else T1, 1e-12)
    times = np.linspace(0.0, max(t_hi, 1e-12), n_samples)
    xs = continuous_states(lap, x0, times)
    status = "converged" if np.isfinite(T1) else ("budget" if over else "t_end")
    d = graph.diagnostics
    return SimulationResult(
        graph=graph, rule=rule, x0=x0, consensus_value=nu,
        event_times=np.array([0.0]), times=times, states=xs[:, agents],
        recorded_agents=agents, t_final=float(t_hi), x_final=xs[-1],
        status=status, message=_message(status, d, T1, tol, t_hi, 0).replace(" after 0 triggering instants", ""),
        T1=float(T1), tol=tol, exact_record=True, wall_time=time.perf_counter() - start,
        extras=extras,
    )


#: The first window of the continuous-control T1 search (later windows double).
_FIRST_WINDOW = 50.0
#: Up to this many agents (the paper's examples: 4 and 7) a dense L's window is sampled
#: from the eigen decomposition, every sample at once, with no ``scipy.linalg`` (its
#: import is most of what continuous control adds to a small command's start-up, issue
#: 20); a larger one is stepped by ``expm(L h)`` (the modal sums cost m^2 per sample and
#: run: at 12 agents 0.12 s for Table 4's 50 runs against the stepping's 0.05 s).
_MODAL_AGENTS = 8


def continuous_T1(lap, X0, nu, tol, t_end, samples: int = 4001, deadline=None) -> np.ndarray:
    return _continuous_search(lap, X0, nu, tol, t_end, samples, deadline)[0]


def _continuous_search(lap, X0, nu, tol, t_end, samples=4001, deadline=None):
    """``T1`` of continuous control for each initial state in ``X0`` (shape ``(R, m)``).

    All runs are propagated together on ``samples`` uniform instants of a
    window -- each sample straight from the window's start by the eigen decomposition
    of a small dense ``L`` whose eigenvectors are well conditioned
    (:func:`~consensus.centralised.ball_entry.deviation_propagator`), else by one
    exact propagator ``expm(L dt)`` (``expm_multiply`` for a sparse ``L``): first ``[0, min(t_end, 50)]``,
    then windows of doubling length until ``t_end``, each continuing from the
    exact state where the last one ended. The first sample inside the
    tolerance ball brackets ``T1``, the root of the exact
    ``||expm(L s) (x(t_{j-1}) - nu 1)|| - tol``, propagated from the bracket's
    left end (:func:`_entries`: every run of the window at once, from the eigen
    decomposition of ``L`` when it is well conditioned; no scipy.optimize). NaN where
    ``nu`` is undefined or the ball is not reached by ``t_end``; a ``deadline``
    (``time.perf_counter()`` value) stops the search, leaving NaN too (the
    callers then report the wall-time budget).
    """
    from .ball_entry import deviation_propagator

    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    nu = np.broadcast_to(np.asarray(nu, dtype=float), (len(X0),))
    out = np.full(len(X0), np.nan)
    todo = np.flatnonzero(np.isfinite(nu))
    if not len(todo):
        return out, float(t_end)
    t0, X = 0.0, X0[todo].T.copy()         # (m, r): the runs still searching, at t0
    span = min(float(t_end), _FIRST_WINDOW)
    first_window = True
    step, h_prev = None, None  # dense L: expm(L h) of the current window's sample spacing h
    apply = None               # expm(L s) z for the runs' own s (built at the first entry)
    modal = None               # a small dense L with well-conditioned eigenvectors: every
    if not sp.issparse(lap) and lap.shape[0] <= _MODAL_AGENTS:   # sample from x(t0) at once
        apply = deviation_propagator(lap)
        modal = getattr(apply, "samples", None)
    while len(todo) and t0 < t_end:
        if deadline is not None and time.perf_counter() > deadline:
            break
        t1 = min(float(t_end), t0 + span)
        grid = np.linspace(t0, t1, samples)
        if sp.issparse(lap):
            xs = continuous_states(lap, X, grid - t0)  # (samples, m, r)
        elif modal is not None:
            xs = modal(grid - t0, X)
            xs[0] = X
        else:
            from scipy.linalg import expm   # a defective L (a directed path): not at start-up

            h = (t1 - t0) / (samples - 1)
            # the windows double, so the next spacing's propagator is this one squared
            step = step @ step if step is not None and h == 2 * h_prev else expm(lap * h)
            h_prev = h
            xs = np.empty((samples,) + X.shape)
            xs[0] = X
            for j in range(1, samples):
                xs[j] = step @ xs[j - 1]
        dist = np.linalg.norm(xs - nu[todo][None, None, :], axis=1)  # (samples, r)
        inside = dist <= tol
        if not first_window:
            inside[0] = False  # checked at the end of the previous window
        hit = inside.any(axis=0)
        first = inside.argmax(axis=0)
        hits = np.flatnonzero(hit)
        at_start = hits[first[hits] == 0]
        out[todo[at_start]] = t0
        hits = hits[first[hits] > 0]
        if len(hits):
            if apply is None:
                apply = deviation_propagator(lap)
            out[todo[hits]] = _entries(apply, xs, grid, first[hits], hits, nu[todo[hits]], tol)
        keep = ~hit
        todo, X = todo[keep], xs[-1][:, keep]
        t0, span, first_window = t1, 2 * span, False
    return out, (t0 if len(todo) else float(t_end))


def _entries(apply, xs, grid, first, cols, nu, tol):
    """The entries into the ball of the runs ``cols`` of a window, each bracketed by its
    samples ``first - 1`` (outside) and ``first`` (inside): the roots of
    ``||expm(L s) z(left)|| - tol`` (:func:`~consensus.centralised.ball_entry.bracketed_roots`,
    all runs at once), ``z = x - nu 1`` propagated from the bracket's left end (a short,
    well-conditioned exponential). Where the propagated distance does not change sign
    over the bracket (the sample sits on the tolerance to round-off) the sample is taken."""
    from .ball_entry import bracketed_roots

    left, right = grid[first - 1], grid[first]
    Z = xs[first - 1, :, cols].T - nu[None, :]            # (m, n): deviations at the left ends

    def gap(T, idx):
        return np.linalg.norm(apply(T - left[idx], Z[:, idx]), axis=0) - tol

    idx = np.arange(len(cols))
    fa, fb = gap(left, idx), gap(right, idx)
    out = right.copy()
    ok = (fa > 0) & (fb < 0)
    out[fa == 0] = left[fa == 0]
    if ok.any():
        k = np.flatnonzero(ok)
        out[k] = bracketed_roots(lambda T, i: gap(T, k[i]), left[k], right[k], fa[k], fb[k])
    return out


def _expm_apply(lap, t, x0):
    """``expm(L t) x0``: dense ``scipy.linalg.expm`` for a dense ``L``, else expm_multiply."""
    from scipy.linalg import expm
    from scipy.sparse.linalg import expm_multiply

    if sp.issparse(lap):
        return expm_multiply(lap * t, x0)
    return expm(lap * t) @ x0
