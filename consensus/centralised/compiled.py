"""The compiled event loop: :func:`run_compiled`, the driver of :mod:`._loop_kernels`.

:func:`consensus.centralised.event_loop.run_events` hands a float64 run (or batch) here
when the rule has a compiled form (every family of the registry does). The kernel
source is loaded twice (:func:`kernels`): compiled by numba (``"numba"``, cached on
disk with ``cache=True``) and as plain Python (``"python"``, the reference twin the
tests compare it with, event for event). Both do what the numpy loop does -- the
paper's exact event loop in deviation coordinates with per-SCC power-of-two scaling
-- one run at a time, so a batch gives each run exactly the result of its single run.

The kernel works on the graph's Laplacian in CSR form (a dense ``L`` is converted
once per graph and cached): on the paper's small graphs a CSR row is a handful of
entries, on large sparse graphs it is the only form that fits. The loop runs in
chunks of events (:func:`run_compiled` resumes the runs' state between them), so
that a wall-clock deadline is checked between chunks and a chunk's logs stay small.

The first compile takes some seconds; numba caches it on disk (``cache=True``).
:func:`warm` compiles (or loads) the kernel; the dashboard calls it from a background
thread at start (:func:`warm_in_background`), and the command line announces a cold
cache on stderr ("compiling (once)", :data:`ANNOUNCE`).
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
import threading
import time
import weakref
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError
from .jitter import JitterStream

__all__ = ["kernels", "numba_available", "rule_kind", "run_compiled", "warm", "warm_in_background",
           "is_ready", "warming", "cache_is_warm", "BACKENDS", "default_backend", "SMALL_AGENTS",
           "plain_python_suffices", "SMALL_RUNS"]

#: The event loop's backends: the compiled kernel, its plain-Python twin, the numpy loop.
BACKENDS = ("auto", "numba", "python", "numpy")
#: Up to this many agents a run takes the kernel's plain-Python form when the compiled
#: one is not loaded yet: the same source, so the same bits, at 24-60 us an event on the
#: paper's examples (the numpy loop: 57-112 us; loading the compiled loop from numba's
#: cache: 0.3-0.45 CPU s, numba's import included). At 30 agents the plain form takes
#: 118 us an event, the numpy loop 58 (this machine, thm5, 2,000 events).
SMALL_AGENTS = 12
#: ... and up to this many runs in one batch: a row of Tables 4 and 5 (50 runs, 700-3,800
#: events, 15-50 us each in the plain form: 0.02-0.15 CPU s against 0.001-0.03 s compiled
#: plus its 0.3-0.45 s of loading). At 64 runs of ~100 events the plain form costs about
#: what the loading does; a gamma table (450 runs in one batch, ~25,000 events) is worth it.
SMALL_RUNS = 64

#: The kernel's status codes 1..7 name (consensus.centralised.event_loop.STOPS, in order).
_STOPS = np.array(("converged", "t_end", "settled", "zeno", "max_events", "budget", "overflow"))

_KERNELS: dict = {}
_ARRAYS = weakref.WeakKeyDictionary()
_LOCK = threading.Lock()
_WARM_LOCK = threading.Lock()
_STATE = {"ready": False, "warming": False}

#: Called once, before the kernel is compiled for the first time in a cold cache
#: (the command line sets it to print "compiling (once)" on stderr). None: silent.
ANNOUNCE = None


_FOUND: dict = {}


def numba_available() -> bool:
    """numba is installed (and ``ETC_NO_NUMBA`` unset)."""
    if os.environ.get("ETC_NO_NUMBA"):
        return False
    if "numba" not in _FOUND:
        _FOUND["numba"] = importlib.util.find_spec("numba") is not None
    return _FOUND["numba"]


def plain_python_suffices(n_agents: int, n_runs: int = 1) -> bool:
    """Whether ``"auto"`` may run the kernel's plain-Python form rather than load the
    compiled one: a batch of at most :data:`SMALL_RUNS` runs (one run, a row of Tables 4
    and 5) of at most :data:`SMALL_AGENTS` agents. A larger batch, or a larger graph, is
    worth the compiled loop's loading. While the dashboard warms the compiled loop in the
    background (:func:`warm_in_background`, seconds at most), a batch of several runs
    takes the numpy loop as before (vectorised over the runs, it answers sooner than the
    plain form's run after run); a single run still takes the plain form."""
    if int(n_agents) > SMALL_AGENTS:
        return False
    return int(n_runs) <= 1 or (int(n_runs) <= SMALL_RUNS and not _STATE["warming"])


def default_backend() -> str:
    """``ETC_EVENT_LOOP`` (one of :data:`BACKENDS`), ``"auto"`` when unset."""
    b = os.environ.get("ETC_EVENT_LOOP", "auto").strip().lower() or "auto"
    return b if b in BACKENDS else "auto"


def kernels(backend: str = "numba"):
    """The kernel module: ``"numba"`` (compiled) or ``"python"`` (the same source, plain)."""
    if backend not in ("numba", "python"):
        raise ParameterError(f"backend: 'numba' or 'python', got {backend!r}")
    if backend == "numba" and not numba_available():
        raise ParameterError("backend: numba is not installed (pip install numba)")
    mod = _KERNELS.get(backend)
    if mod is None:
        with _LOCK:
            mod = _KERNELS.get(backend)
            if mod is None:
                path = Path(__file__).with_name("_loop_kernels.py")
                name = f"consensus.centralised._loop_kernels_{backend}"
                spec = importlib.util.spec_from_file_location(name, path)
                mod = importlib.util.module_from_spec(spec)
                mod.USE_NUMBA = backend == "numba"
                sys.modules[name] = mod  # numba's cache pickles the module name
                spec.loader.exec_module(mod)
                _KERNELS[backend] = mod
    return mod


def cache_is_warm() -> bool | None:
    """Whether numba's on-disk cache already holds the event loop (None: cannot tell)."""
    try:
        disp = kernels("numba").run_runs
        if disp.signatures:
            return True
        cache = disp._cache
        return bool(cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba internals: any failure means "cannot tell"
        return None


def is_ready() -> bool:
    """The compiled kernel is compiled (or loaded) in this process."""
    return _STATE["ready"]


def warming() -> bool:
    """A background warm-up (:func:`warm_in_background`) is compiling right now."""
    return _STATE["warming"]


def warm() -> float:
    """Compile (or load from numba's cache) the kernel: one tiny run of every rule kind.

    Returns the seconds it took. Safe to call from several threads.
    """
    t = time.perf_counter()
    if _STATE["ready"] or not numba_available():
        return 0.0
    with _WARM_LOCK:
        if not _STATE["ready"]:
            if ANNOUNCE is not None and cache_is_warm() is False:
                ANNOUNCE()
            _tiny_run(kernels("numba"))
            _STATE["ready"] = True
    return time.perf_counter() - t


def warm_in_background() -> threading.Thread | None:
    """Start :func:`warm` in a daemon thread (the dashboard, at start); None without numba.

    Until it is done, the loop's ``"auto"`` backend takes the numpy loop, so that no
    request waits for the compiler.
    """
    if not numba_available() or _STATE["ready"] or _STATE["warming"]:
        return None
    _STATE["warming"] = True

    def job():
        try:
            warm()
        finally:
            _STATE["warming"] = False

    th = threading.Thread(target=job, name="etc-event-loop-warm-up", daemon=True)
    th.start()
    return th


def _tiny_run(K):
    """One call of every kernel entry point on a 2-agent graph (compiles one signature)."""
    indptr = np.array([0, 2, 4], dtype=np.uint64)
    indices = np.array([0, 1, 0, 1], dtype=np.uint32)
    data = np.array([-1.0, 1.0, 1.0, -1.0])
    same = np.ones(4, dtype=np.bool_)
    block_of = np.zeros(2, dtype=np.int64)
    xi = np.array([0.5, 0.5])
    active = np.ones(1, dtype=np.bool_)
    ga = _Arrays(indptr, indices, data, same, block_of, xi, active, np.zeros(0, np.int64),
                 np.zeros(0, np.int64), np.array([0, 1], dtype=np.int64), xi.copy(), 1, 1.0, 4)
    Y = np.array([[1.0, -1.0]])
    K.deviations(Y.copy(), xi, True, Y, np.zeros(1))
    K.deviations(Y.copy(), xi, False, Y, np.zeros(1))
    for kind in range(9):
        _call(K, kind, ga, Y.copy(), True, 2.0, 1e-4, 0.0, 5, 1e-12, 25, np.array([0.5]),
              np.zeros((1, 1)), np.array([0.5]), np.zeros(1), None, None, None, None)
    # and the stop at a deadline (a budgeted run's last call: compiled here, not when a
    # budget has just run out)
    _call(K, 0, ga, Y.copy(), True, 2.0, 1e-4, 0.0, 5, 1e-12, 25, np.array([0.5]),
          np.zeros((1, 1)), np.array([0.5]), np.zeros(1), None, None, None, -1.0)


def _read_only(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (its own flags: ``a`` itself stays as it was)."""
    v = a.view()
    v.setflags(write=False)
    return v


class _Arrays:
    """The graph's arrays the kernel reads (built once per graph, :func:`graph_arrays`)."""

    __slots__ = ("indptr", "indices", "data", "same", "block_of", "xi", "active", "pk", "pj",
                 "root_idx", "root_xi", "K", "h", "nnz", "_lists", "__weakref__")

    def __init__(self, indptr, indices, data, same, block_of, xi, active, pk, pj, root_idx,
                 root_xi, K, h, nnz):
        # read-only views, whatever the caller's arrays were: numba types a read-only
        # array apart from a writable one, and a graph's Laplacian data is read-only while
        # the warm-up's were not, so the first large run compiled a second signature,
        # inside its budget (a CLI run with --max-wall 1 was hard-stopped while compiling)
        indptr, indices, data, same, block_of, xi, active, pk, pj, root_idx, root_xi = (
            _read_only(a) for a in (indptr, indices, data, same, block_of, xi, active, pk, pj,
                                    root_idx, root_xi))
        self.indptr, self.indices, self.data, self.same = indptr, indices, data, same
        self.block_of, self.xi, self.active, self.pk, self.pj = block_of, xi, active, pk, pj
        self.root_idx, self.root_xi, self.K, self.h, self.nnz = root_idx, root_xi, K, h, nnz
        self._lists = None

    def kernel_args(self, floats=False):
        """The eleven arrays :func:`run_runs` reads, in its order; ``floats``: as Python
        lists (built once per graph), for :func:`_call`'s plain form on Python floats."""
        arrays = (self.indptr, self.indices, self.data, self.same, self.block_of, self.xi,
                  self.active, self.pk, self.pj, self.root_idx, self.root_xi)
        if not floats:
            return arrays
        if self._lists is None:
            self._lists = tuple(a.tolist() for a in arrays)
        return self._lists


def graph_arrays(state) -> _Arrays:
    """CSR of ``L`` (uint64 row pointers, uint32 columns), the same-SCC mask of its entries, the SCC of each agent,
    ``xi^k_i``, the active SCCs, the pairs (k, j) of SCC k listening to SCC j, the root
    SCC's agents and ``xi`` (for the reset of its weighted mean) and the monitoring step
    ``h = 1 / max_i(-L_ii)`` -- cached per graph diagnostics."""
    d = state.diagnostics
    try:
        hit = _ARRAYS.get(d)
    except TypeError:
        hit = None
    if hit is not None and hit[0] is state.laplacian:
        return hit[1]
    lap = state.laplacian
    L = lap.tocsr() if sp.issparse(lap) else sp.csr_matrix(np.asarray(lap, dtype=float))
    indptr = np.ascontiguousarray(L.indptr, dtype=np.uint64)  # unsigned: no wraparound test
    indices = np.ascontiguousarray(L.indices, dtype=np.uint32)
    data = np.ascontiguousarray(L.data, dtype=float)
    block_of = np.ascontiguousarray(state.block_of, dtype=np.int64)
    rows = np.repeat(np.arange(L.shape[0], dtype=np.int64), np.diff(L.indptr))
    same = np.ascontiguousarray(block_of[rows] == block_of[indices])
    off = ~same
    if off.any():
        pairs = np.unique(np.column_stack([block_of[rows[off]], block_of[indices[off]]]), axis=0)
        pk = np.ascontiguousarray(pairs[:, 0], dtype=np.int64)
        pj = np.ascontiguousarray(pairs[:, 1], dtype=np.int64)
    else:
        pk = pj = np.zeros(0, dtype=np.int64)
    root = d.root_block if d.has_spanning_tree else None
    if root is None or root.size < 2:
        root_idx, root_xi = np.zeros(0, dtype=np.int64), np.zeros(0)
    else:
        root_idx = np.ascontiguousarray(root.agents, dtype=np.int64)
        root_xi = np.ascontiguousarray(root.xi, dtype=float)
        if root.size == L.shape[0]:  # strongly connected: the kernel reads xi in agent order
            xi_all = np.zeros(root.size)
            xi_all[root_idx] = root_xi
            root_idx, root_xi = np.arange(root.size, dtype=np.int64), xi_all
    mid = d.max_in_degree
    h = 1 / mid if mid > 0 else 1.0
    ga = _Arrays(indptr, indices, data, same, block_of,
                 np.ascontiguousarray(state.xi_local, dtype=float),
                 np.ascontiguousarray(state.active_blocks, dtype=np.bool_), pk, pj, root_idx,
                 root_xi, int(state.n_blocks), float(h), int(L.nnz))
    try:
        _ARRAYS[d] = (lap, ga)
    except TypeError:
        pass
    return ga


_KIND: dict = {}


def rule_kind(rule) -> int | None:
    """The kernel's code for a rule (None: no compiled form, the numpy loop runs it)."""
    key = (type(rule), getattr(rule, "monitoring", None))
    if key not in _KIND:
        _KIND[key] = _rule_kind(rule)
    return _KIND[key]


class _Absent:
    """Stands for a formula class whose module is not imported: no rule is an instance of
    it, and no class holds its ``intervals``."""

    intervals = object()


def _formula_class(module: str, name: str):
    """The registry's class ``name`` of ``rules.<module>`` if that module is imported, else
    :class:`_Absent`. A rule's classes are imported once it exists, so the tests below
    give what they gave with every rule module imported, without importing the others
    (a run of thm5 loaded all sixteen rules' modules here, issue 20)."""
    mod = sys.modules.get(f"{__package__}.rules.{module}")
    return getattr(mod, name) if mod is not None else _Absent


def _rule_kind(rule):
    BandRule = _formula_class("band", "BandRule")
    DimarogonasRule = _formula_class("dimarogonas", "DimarogonasRule")
    DimarogonasSelfTriggered = _formula_class("dimarogonas", "DimarogonasSelfTriggered")
    ErrorNormRule = _formula_class("error_norm", "ErrorNormRule")
    LyapunovRule = _formula_class("lyapunov", "LyapunovRule")
    PeriodicRule = _formula_class("periodic", "PeriodicRule")
    Corollary4 = _formula_class("simple", "Corollary4")
    SimpleRule = _formula_class("simple", "SimpleRule")

    cls = type(rule)
    # only the registry's own formulas: a subclass may override intervals()
    if cls.intervals not in (ErrorNormRule.intervals, LyapunovRule.intervals,
                             SimpleRule.intervals, Corollary4.intervals, PeriodicRule.intervals,
                             BandRule.intervals, DimarogonasRule.intervals,
                             DimarogonasSelfTriggered.intervals):
        return None
    if isinstance(rule, ErrorNormRule):
        return 1 if rule.monitoring else 0
    if isinstance(rule, LyapunovRule):
        return 3 if rule.monitoring else 2
    if isinstance(rule, Corollary4):
        return 5
    if isinstance(rule, SimpleRule):
        return 4
    if isinstance(rule, (PeriodicRule, BandRule)):
        return 6
    if isinstance(rule, DimarogonasSelfTriggered):
        return 8
    if isinstance(rule, DimarogonasRule):
        return 7
    return None


def _call(K, kind, ga, Y, has_nu, t_end, tol, margin, max_events, zeno_floor, zeno_patience,
          gam, psi, const, nu, keep_out, record, jitter, deadline, on_event=None, floats=True):
    """Run every row of ``Y`` to its stop in chunks; returns ``(F, I, xfin, efin, log)``.

    ``floats`` (the plain-Python kernel only, ignored by the compiled one): the kernel's
    state, work vectors, parameters and graph arrays as Python lists, so that its
    per-entry arithmetic is on Python floats, not on numpy scalars: the same IEEE
    operations in the same order, so the same bits, in about half the time (found for the
    round-off check's noise twin, issue 24's cost, and taken by every run since: the run
    1.8-3.0x faster on the examples' ten rules; docs/PERFORMANCE.md section 12). ``False``: on numpy
    scalars, the path before, kept for the bit-for-bit test of the two."""
    # one argument type per parameter: numba compiles a signature per type (None and a
    # bool were two, and the second one's compile fell inside a budgeted run)
    keep_out = bool(keep_out)
    floats = bool(floats) and not K.USE_NUMBA
    R, m = Y.shape
    Kb = ga.K
    P = np.zeros((R, Kb), dtype=np.int64)
    F = np.zeros((R, K.NF))
    I = np.zeros((R, K.NI), dtype=np.int64)
    if keep_out:
        xfin, efin = np.empty((R, m)), np.empty((R, m))
    else:
        xfin = efin = np.zeros((1, 1))
    W = np.zeros((9, max(m, 1)))
    BW = np.zeros((6, Kb))
    sig = np.zeros(Kb, dtype=np.int64)
    M = np.zeros(Kb)
    if floats:   # the kernel indexes each as a row of rows (F[r][c]): lists serve
        Y, P, F, I, W, BW, sig, M, gam, psi, const, nu = (
            a.tolist() for a in (Y, P, F, I, W, BW, sig, M, gam, psi, const, nu))
    replay = on_event is not None
    log_on = record is not None or replay
    if replay:
        rec_idx, every = np.arange(m, dtype=np.int64), 1
    elif record is not None:
        rec_idx, every = np.ascontiguousarray(record[0], dtype=np.int64), int(record[1])
    else:
        rec_idx, every = np.zeros(0, dtype=np.int64), 1
    times, rows = [np.zeros(1)], []
    jit_h = float(jitter[0]) if jitter is not None else 0.0
    # the factors 1 + h w of a seed (cached for small graphs) or of the caller's generator
    rng = JitterStream(jit_h, jitter[1], m) if jitter is not None else None
    zero2 = np.zeros((1, 1))
    # chunks: at most 64 events (fewer on large graphs) at first, then growing 4x while a
    # chunk takes under 5 ms (about 5-40 ms of work each), so that a deadline is overshot
    # by one chunk at most; without logs, noise or deadline: the whole request at once
    chunked = deadline is not None or log_on or rng is not None
    first = max(1, min(64, 200_000 // (ga.nnz + 4 * m + 8)))
    budget = int(min(max_events, first)) if chunked else int(max_events) * R + 1
    r = 0
    cap_bytes = 8 << 20  # a chunk's state log and noise at most 8 MB each
    while r < R:
        if deadline is not None and time.perf_counter() > deadline:
            K.stop_runs(r, R, K.S_BUDGET, Kb, ga.block_of, has_nu, tol, margin, t_end, Y, P, F,
                        I, nu, xfin, efin, keep_out, M)
            break
        n_before = max(int(I[0][K.I_NTOT]), 1) if log_on else 1
        if log_on:
            b = budget
            if len(rec_idx):
                b = max(1, min(b, every * cap_bytes // (8 * len(rec_idx))))
            log_t = np.empty(b)
            rec_base = n_before // every + 1
            rec_e = np.empty(((n_before + b) // every - n_before // every, len(rec_idx)))
        else:
            b = budget
            log_t, rec_base, rec_e = np.zeros(1), 0, zero2
        if rng is not None:
            b = max(1, min(b, cap_bytes // (8 * max(m, 1))))
            J = rng.rows(b, floats)   # the chunk's factors at once (the kernel multiplies)
        else:
            J = zero2
        t0 = time.perf_counter()
        r = K.run_runs(kind, r, R, b, *ga.kernel_args(floats), Kb, has_nu, ga.h, gam, psi,
                       const, t_end, tol, margin, max_events, zeno_floor, zeno_patience, Y, P,
                       F, I, nu, xfin, efin, keep_out, W, BW, sig, M, log_on, log_t, n_before,
                       rec_idx, every, rec_e, rec_base, jit_h, J)
        if log_on:
            n_after = int(I[0][K.I_NTOT])
            times.append(log_t[:n_after - n_before].copy())
            k = n_after // every - n_before // every
            if k > 0:
                rows.append(rec_e[:k].copy())
            if replay:
                base = n_before // every + 1
                for j, tt in enumerate(times[-1]):
                    n = n_before + 1 + j
                    on_event(float(tt), rec_e[n // every - base], np.zeros(Kb, dtype=np.int64))
        dt = time.perf_counter() - t0
        if dt < 0.005 and budget < (1 << 20) and budget < max_events:
            budget = min(budget * 4, 1 << 20)
        elif dt > 0.04 and budget > 1:
            budget = max(1, budget // 2)
    if floats:
        F, I = np.array(F, dtype=float), np.array(I, dtype=np.int64)
    log = None
    if record is not None:
        ev = np.concatenate(times)
        rec = np.concatenate(rows) if rows else np.zeros((0, len(rec_idx)))
        log = (ev, rec)
    return F, I, xfin, efin, log


def run_compiled(backend, kind, graph, rules, states, run_of_rule, X0, *, t_end, tol, margin,
                 max_events, zeno_floor, zeno_patience, max_wall_time, keep_final=True,
                 record=None, jitter=None, on_event=None, floats=True, twin=None):
    """:func:`consensus.centralised.event_loop.run_events` on the compiled kernel.

    ``backend`` is ``"numba"`` or ``"python"``; ``kind`` is :func:`rule_kind` of the rule;
    ``floats``: the plain form on Python floats (:func:`_call`).
    ``record = (agents, every)`` logs every instant and, every ``every``-th, the agents'
    deviations (``EventRuns.events``, ``EventRuns.rec_e``); ``on_event`` is replayed
    after each chunk with ``(t, e, 0)`` (the deviations themselves, exponents 0).
    ``twin = (h, seed)`` (one run): its noise twin too, after it, from the same
    prepared arguments (``EventRuns.twin``; not run when the run met its deadline).
    """
    from .event_loop import EventRuns
    from .rules.base import RunParams

    start = time.perf_counter()
    deadline = None if max_wall_time is None else start + float(max_wall_time)
    if backend == "numba" and not _STATE["ready"]:
        warm()
    K = kernels(backend)
    state = states[0]
    d = graph.diagnostics
    R, m = X0.shape
    has_nu = bool(d.has_spanning_tree)
    ga = graph_arrays(state)
    X0 = np.ascontiguousarray(X0, dtype=float)
    Y = np.empty_like(X0)
    nu = np.empty(R)
    xi = np.ascontiguousarray(d.xi, dtype=float) if has_nu else np.zeros(m)
    K.deviations(X0, xi, has_nu, Y, nu)
    Y_twin = Y.copy() if twin is not None else None   # the kernel advances Y in place
    run = RunParams.of(rules, states, run_of_rule)
    gam = np.ascontiguousarray(run.gamma, dtype=float)
    psi = np.zeros((R, ga.K)) if run.params is None else \
        np.ascontiguousarray(run.params, dtype=float)
    const = np.ascontiguousarray(run.constant, dtype=float)
    F, I, xfin, efin, log = _call(K, int(kind), ga, Y, has_nu, float(t_end), float(tol),
                                  float(margin), int(max_events), float(zeno_floor),
                                  int(zeno_patience), gam, psi, const, nu, bool(keep_final),
                                  record, jitter, deadline, on_event, floats)
    st = I[:, K.I_STATUS]
    status = _STOPS[np.maximum(st, 1) - 1]
    zeno = st == K.S_ZENO
    out = EventRuns(F[:, K.F_T1].copy(), status, F[:, K.F_TFIN].copy(),
                    xfin if keep_final else None, efin if keep_final else None,
                    I[:, K.I_NUP].copy(), I[:, K.I_NTOT].copy(), F[:, K.F_GMIN].copy(),
                    F[:, K.F_GMAX].copy(), F[:, K.F_GSUM].copy(),
                    int(I[:, K.I_PASSES].max()) if R else 0,
                    np.where(zeno, F[:, K.F_ACC], math.nan))
    if log is not None:
        out.events, out.rec_e = log
    out.backend = backend
    if twin is not None and status[0] != "budget":
        out.twin = _twin(K, int(kind), ga, Y_twin, has_nu, t_end, tol, margin, max_events,
                         zeno_floor, zeno_patience, gam, psi, const, nu, twin, deadline, floats)
    return out


def _twin(K, kind, ga, Y, has_nu, t_end, tol, margin, max_events, zeno_floor, zeno_patience,
          gam, psi, const, nu, twin, deadline, floats):
    """The noise twin of the run just made (:attr:`EventRuns.twin`): ``(its instants, its
    T1, its status, its seconds)``, by :func:`_call` on the run's own arguments, without
    the states (only its instants are logged). Its deadline is the run's, and at least a
    millisecond from now (as the check after the run had)."""
    t0 = time.perf_counter()
    if deadline is not None:
        deadline = max(deadline, t0 + 1e-3)
    F, I, _, _, log = _call(K, kind, ga, Y, has_nu, float(t_end), float(tol), float(margin),
                            int(max_events), float(zeno_floor), int(zeno_patience), gam, psi,
                            const, nu, False, (np.zeros(0, dtype=np.int64), 1),
                            (float(twin[0]), twin[1]), deadline, None, floats)
    st = int(I[0, K.I_STATUS])
    return (log[0], float(F[0, K.F_T1]), str(_STOPS[max(st, 1) - 1]),
            time.perf_counter() - t0)
