"""The decision horizon of a per-agent run (issue 24): x(0) twins, checked for linearity.

The centralised engine measures its horizon with one-ulp twins in the
multiprecision oracle (:mod:`consensus.centralised.simulate`); the per-agent
engine has no oracle. Its horizon is measured with two float64 twins of the run
whose ``x(0)`` moves by ``N`` ulps per agent, with random signs, half of them
negative (:func:`balanced_signs`; the same signs in both): ``N1 = 2^12`` and
``N2 = 2^16``.

* Each broadcast of the run is matched with the same agent's broadcast of the
  same rank in the twin (a reordering of two nearly simultaneous broadcasts is
  not a change); ``r_j`` is the relative distance of their times, and an
  instant's is the largest of its broadcasts'. A broadcast the twin does not
  make (or one more, which shifts the ranks) counts as an infinite distance.
* While the twin responds linearly, one ulp moves an instant by ``r_j / N1``.
  The horizon is the first instant where that passes :data:`HORIZON_TOL`
  (1e-9), as the centralised horizon counts it (instants as ``event_times``
  counts them, the first is 1).
* **An engine error cannot pass for it.** The twins' own round-off (a few ulps
  per step, amplified by the run) is the same in both twins, while the model's
  response to ``x(0)`` is 16 times larger in the second. Where the twins part
  and their distances do not scale (the median of ``r2 / r1`` over the last
  instants before the horizon, above the round-off floor, is below 4), the
  parting is float64 round-off: the horizon is then reported as the float64
  run's limit (``kind`` ``"float64"``), not the model's.

* **A discrete change is checked closer in.** Where the flagged instant's distance
  does not scale with the perturbation (``r2 / r1`` there below 4: a broadcast the
  4096-ulp twin adds, removes or moves by a jump, as crossing a tangency of the
  rule's condition does), the whole measurement is repeated with twins of
  :data:`CLOSE_ULPS` (64 and 1024 ulps). If those make no such change there, the
  4096-ulp twin had crossed a discontinuity that one ulp does not reach, and the
  closer twins' horizon is the run's (``ulps`` says which twins decided it).
  It was added when Example 1 under seyboth (tol 1e-4) was "decided to T1" for seven
  of ten draws of independent signs and flagged at instant 45 for the other three;
  that jump was an engine error in the 4096-ulp twin (Newton's first step past the
  root at the kink of ``|e|``, since fixed), not the model's: with the fixed engine no
  draw and none of 300 random runs has taken this path. It stays for a broadcast that a
  larger change adds or removes at a tangency of the condition.

* **The worst case on small graphs** (at most
  :data:`~consensus.decided.WORST_CASE_AGENTS` agents, :mod:`consensus.decided`).
  One direction's response is one point of the ulp box; the worst signs move an
  instant by the sum of the agents' own responses. Where the first twin flags an
  instant, or comes within :data:`~consensus.decided.SCREEN` of the tolerance, one
  twin per agent (``N1`` ulps, that agent alone) runs as far as the flagged instant
  (to the end when none is flagged), and the horizon is the first instant where
  their sum passes the tolerance, if earlier. The second twin then checks the
  linearity there as above. Where the wall-time budget stops a per-agent twin before
  the sum has passed, the run is reported unchecked from the first instant not every
  one of them reached. No random choice enters such a horizon: on Example 2
  at tol 1e-10 thirty sign draws had found it at instants 265-304 (seyboth-dyn;
  one draw none) and 309-330 (seyboth; two none), the direction deciding where the
  model sits near the tolerance; now every draw gives 265 and 309.

What it cannot see: on larger graphs, directions the random signs miss (one twin
measures one direction); on small graphs, a worst case the first twin does not bring
within :data:`~consensus.decided.SCREEN` of the tolerance (Examples 1 and 2 at the
default tolerance: their largest response is 1.4e-12, the screen 1e-11, their worst
case 1.6e-12). Nor the model's response to changes of less than 64 ulps (the
closer twins) where it is not linear (a broadcast that a 64-ulp change adds or
removes is counted as undecided, although one ulp may not change it: the horizon
errs early; a per-agent twin's such change is not counted). The second twin and the
per-agent twins run only when the first flags an instant (or comes near), and only as
far as that instant, so a decided run costs one more run of the kernel (the twins share
the run's set-up: the rule's parameters, ``xi``, the graph's arrays;
docs/PERFORMANCE.md section 12). The first twin depends on ``x(0)`` only
(:func:`first_twin_x0`), so the engine may run it on a second core beside the run and
hand it over (``measure_horizon(..., first=twin)``, the same result to the bit;
``simulate_distributed(roundoff_threads=...)``).
"""

from __future__ import annotations

import functools

import numpy as np

from ..decided import HORIZON_TOL, SCREEN, WORST_CASE_AGENTS, worst_case

__all__ = ["HORIZON_TOL", "TWIN_ULPS", "CLOSE_ULPS", "measure_horizon", "matched_distances",
           "balanced_signs", "first_twin_x0"]

#: Ulps per agent by which the two twins move x(0).
TWIN_ULPS = (4096, 65536)
#: Ulps of the closer twins that re-measure a horizon the first twins flag by a discrete change.
CLOSE_ULPS = (64, 1024)
#: Distances below this are the twins' own round-off (about 64 ulps of a time).
_FLOOR = 64 * 2.0 ** -52
#: Instants before the horizon used for the linearity check.
_WINDOW = 20


class _Log:
    """What the comparisons read of the run's log, computed once for both twins: its
    instants (:attr:`event_times`), each broadcast's instant (:attr:`broadcast_instants`)
    and its rank among its agent's broadcasts."""

    def __init__(self, run):
        self.a = np.asarray(run.broadcast_agents)
        self.t = t = np.asarray(run.broadcast_times)
        self.m = m = run.n_agents
        n = len(t)
        # the log is in time order, so each instant's broadcasts are one run of the log:
        # the instants are where the time changes (what np.unique finds by sorting), and
        # an instant's maximum is one reduceat (np.maximum.at where the order says otherwise)
        ordered = n > 0 and bool((t[1:] >= t[:-1]).all())
        if ordered:
            new = np.empty(n, dtype=bool)
            new[0] = True
            np.not_equal(t[1:], t[:-1], out=new[1:])
            self.starts = np.flatnonzero(new)
            self.times = t[self.starts]
            self.inst = np.cumsum(new, dtype=np.int64) - 1
        else:
            self.times, inv = np.unique(t, return_inverse=True)
            self.inst = inv.astype(np.int64)
            self.starts = None
        self.rank = np.empty(n, dtype=np.int64)
        if n:
            ca = np.bincount(self.a, minlength=m)
            sa = np.concatenate(([0], np.cumsum(ca)[:-1]))
            self.rank[np.argsort(self.a, kind="stable")] = np.arange(n) - np.repeat(sa, ca)


def matched_distances(run, twin, log=None) -> np.ndarray:
    """Per broadcast of ``run`` (log order), the relative distance of its time to the twin's
    broadcast of the same agent and rank (``inf`` where the twin has none). ``log``: the
    run's :class:`_Log`, when it is at hand."""
    L = _Log(run) if log is None else log
    a, ta, m, rank = L.a, L.t, L.m, L.rank
    b, tb = np.asarray(twin.broadcast_agents), np.asarray(twin.broadcast_times)
    out = np.full(len(ta), np.inf)
    if not len(ta):
        return out
    ob = np.argsort(b, kind="stable")
    cb = np.bincount(b, minlength=m)
    sb = np.concatenate(([0], np.cumsum(cb)[:-1]))
    ok = rank < cb[a]
    j = ob[(sb[a] + rank)[ok]]
    t = ta[ok]
    with np.errstate(invalid="ignore", divide="ignore"):
        out[ok] = np.where(t == tb[j], 0.0, np.abs(t - tb[j]) / np.maximum(np.abs(t), 1e-300))
    return out


def _per_instant(log, r, upto=None):
    """The largest distance per instant of the run (its :class:`_Log`; instants of
    broadcasts at times ``<= upto`` only; later ones are NaN: not compared)."""
    n = len(log.times)
    out = np.zeros(n)
    if log.starts is not None:
        out[log.inst[log.starts]] = np.maximum(out[log.inst[log.starts]],
                                               np.maximum.reduceat(r, log.starts))
    else:
        np.maximum.at(out, log.inst, r)
    if upto is not None:
        out[log.times > upto] = np.nan
    return out


def balanced_signs(rng, m) -> np.ndarray:
    """Random twin signs with (almost) no component along ``1``: ``m // 2`` of them -1
    and the rest +1, in a random order drawn from ``rng`` (a :class:`numpy.random.Generator`).

    Every rule's event times are unchanged when all of x(0) moves by the same amount
    (``L 1 = 0``, and every triggering condition reads differences of states), so the
    share of a perturbation along ``1`` moves no instant and only dilutes the twin's
    response. Independent signs put most of it there now and then (all seven +1 in 2
    of 128 draws on Example 2): on Example 2 under seyboth-dyn (tol 1e-10, thirty
    draws) they found no horizon in 4 draws where the others found one at instants
    265-304, and under seyboth in 7; balanced signs missed it in 1 and 2.
    """
    s = np.ones(m)
    s[: m // 2] = -1.0
    return rng.permutation(s)


@functools.lru_cache(maxsize=64)
def _signs(seed, m):
    """The twins' signs for an integer ``seed`` (:func:`balanced_signs` of
    ``default_rng(seed)``): drawn once per ``(seed, m)``, read-only (a generator's
    construction took longer than the comparison)."""
    out = balanced_signs(np.random.default_rng(seed), m)
    out.setflags(write=False)
    return out


def _median(v) -> float:
    """``np.median`` of a few NaN-free values (at most :data:`_WINDOW`), by sorting them
    in Python: the middle one, or the mean ``(a + b) / 2`` of the two middle ones, as
    numpy computes it."""
    q = sorted(v.tolist())
    k = len(q)
    return float(q[k // 2] if k % 2 else (q[k // 2 - 1] + q[k // 2]) / 2)


def _moved(x0, ulps, signs):
    """``x(0)`` moved by ``ulps`` ulps per agent along ``signs``: a twin's ``x(0)``."""
    x = np.asarray(x0, dtype=float)
    return x + signs * ulps * np.spacing(np.abs(x))


def _twin(run, simulate, ulps, signs, **kw):
    return simulate(_moved(run.x0, ulps, signs), **kw)


def first_twin_x0(x0, seed=0) -> np.ndarray:
    """The first twin's ``x(0)`` (:data:`TWIN_ULPS` ``[0]`` ulps along the signs of the
    integer ``seed``): it depends on ``x(0)`` only, not on the run, so the engine can run
    that twin beside the run and hand it to :func:`measure_horizon` (``first=``)."""
    if not isinstance(seed, (int, np.integer)):
        raise TypeError("first_twin_x0: an integer seed (the signs must be the measurement's)")
    x = np.asarray(x0, dtype=float)
    return _moved(x, TWIN_ULPS[0], _signs(int(seed), len(x)))


def measure_horizon(run, simulate, seed=0, first=None) -> dict:
    """The decision horizon of the per-agent ``run``; ``simulate(x0, **kw)`` re-runs it
    from another ``x(0)`` (the same graph, rule, ties and stops, no check) and returns
    what is read of a twin: ``broadcast_agents``, ``broadcast_times``, ``T1``,
    ``t_final`` and ``status`` (a :class:`~consensus.distributed.engine.DistributedResult`,
    or the leaner :class:`~consensus.distributed.engine.TwinRun` the engine's twins are).

    Returns ``{"instant", "time", "tolerance", "source", "kind", "T1_decided",
    "ulps", "linearity"}``; ``instant`` and ``time`` are None when the run is decided
    to its end. ``kind``: ``"x0"`` (the model's horizon), ``"float64"`` (the twins
    part without scaling with their perturbation: float64 round-off), ``"unchecked"``
    (a twin was stopped by the wall-time budget before it parted). ``ulps``: the two
    twins' perturbations (:data:`TWIN_ULPS`, or :data:`CLOSE_ULPS` where those re-measured
    a discrete change).

    ``first``: the first twin, already run (what ``simulate`` returns, from
    :func:`first_twin_x0` ``(run.x0, seed)``: the per-agent engine runs it on a second
    core beside the run); the result is then the one ``simulate`` would have given
    through that twin. Only with an integer ``seed`` (the signs must be the same).
    """
    if isinstance(seed, (int, np.integer)):
        signs = _signs(int(seed), run.n_agents)
    else:  # None (fresh entropy every call) or a generator's seed: drawn here, as always
        if first is not None:
            raise TypeError("measure_horizon: first= needs an integer seed")
        signs = balanced_signs(np.random.default_rng(seed), run.n_agents)
    return _measure(run, simulate, signs, TWIN_ULPS, first=first)


def _per_agent(run, simulate, log, n, upto, k_cap=None):
    """The worst case over the ulp box (:func:`consensus.decided.worst_case`): one twin per
    agent, moved alone by ``n`` ulps, as far as instant ``k_cap + 1`` (index ``k_cap``; to
    the end when None), and each later twin only as far as the first instant the sum of
    those before it passes the tolerance (the whole sum passes it there or earlier).
    Returns ``(per-instant sum per ulp, NaN beyond where every twin reached; T1's worst
    case per ulp, or None where a twin did not reach T1; any twin stopped by the budget)``."""
    m = run.n_agents
    S, dT1, cut = None, 0.0, False
    for i in range(m):
        kw = {}
        if k_cap is not None:   # the later twins need not pass an instant the sum has passed
            n_bc = int(np.searchsorted(run.broadcast_times, log.times[k_cap], side="right"))
            kw["max_events"] = n_bc + m + 1
            dT1 = None
        e = np.zeros(m)
        e[i] = 1.0
        tw = _twin(run, simulate, n, e, **kw)
        cut |= tw.status == "budget"
        r = worst_case([_per_instant(log, matched_distances(run, tw, log), min(upto, tw.t_final))])
        S = r if S is None else S + r        # the running sum of worst_case
        if dT1 is not None and np.isfinite(run.T1) and run.T1 > 0 and np.isfinite(tw.T1):
            dT1 += abs(tw.T1 - run.T1) / run.T1
        else:
            dT1 = None
        part = np.flatnonzero(S / n > HORIZON_TOL)
        if len(part) and (k_cap is None or part[0] < k_cap):
            k_cap = int(part[0])
    return S / n, (None if dT1 is None else dT1 / n), cut


def _measure(run, simulate, signs, ulps, first=None) -> dict:
    """:func:`measure_horizon` with twins moved by ``ulps`` along ``signs`` (``first``:
    the first of them, already run)."""
    n1, n2 = ulps
    t1 = first if first is not None else _twin(run, simulate, n1, signs)
    cut = t1.status == "budget" and run.status != "budget"
    # the runs stop at their own T1 (or budget): compare where both ran
    upto = min(run.t_final, t1.t_final)
    log = _Log(run)
    r1 = _per_instant(log, matched_distances(run, t1, log), upto)
    est = r1 / n1
    over = np.flatnonzero(est > HORIZON_TOL)
    T1_decided = None
    if np.isfinite(run.T1) and np.isfinite(t1.T1) and run.T1 > 0:
        T1_decided = bool(abs(t1.T1 - run.T1) / run.T1 / n1 <= HORIZON_TOL)
    elif np.isfinite(run.T1):
        T1_decided = False
    base = {"tolerance": HORIZON_TOL, "T1_decided": T1_decided, "ulps": tuple(ulps)}
    worst = None     # the first instant (index) the worst case over the ulp box flags
    if (run.n_agents <= WORST_CASE_AGENTS and not cut
            and np.nanmax(est, initial=0.0) > HORIZON_TOL / SCREEN):
        # a small graph: one twin per agent, as far as the random twin's flagged instant
        # (to first order the worst case is at least any one direction's response there)
        S, dT1, cut_w = _per_agent(run, simulate, log, n1, upto,
                                   int(over[0]) if len(over) else None)
        w = np.flatnonzero(S > HORIZON_TOL)
        if len(w) and (not len(over) or w[0] < over[0]):
            worst = int(w[0])
        if dT1 is not None and not len(over) and not cut_w:   # they all reached T1
            T1_decided = bool(dT1 <= HORIZON_TOL)
        if cut_w and worst is None:
            # the budget stopped a per-agent twin: the worst case is known only as far as
            # every one of them ran (and not at all beyond), so say from where
            n = min(len(S), len(est))
            limit = int(over[0]) if len(over) else n
            idx = np.flatnonzero(np.isnan(S[:n]) & ~np.isnan(est[:n]))
            idx = idx[idx < limit]
            if len(idx):
                j = int(idx[0])
                return {**base, "T1_decided": None,
                        "instant": j + 1, "time": float(log.times[j]), "kind": "unchecked",
                        "source": "per-agent x(0) twins (stopped by the wall-time budget)",
                        "linearity": None}
    if worst is not None:
        over = np.array([worst])
    base["T1_decided"] = T1_decided       # the per-agent twins may have decided it
    times = log.times
    if not len(over):
        if cut:
            k = int(np.count_nonzero(times <= t1.t_final)) + 1
            if k <= len(times):
                return {**base, "instant": k, "time": float(times[k - 1]), "kind": "unchecked",
                        "source": "x(0) twins (stopped by the wall-time budget)",
                        "linearity": None}
        return {**base, "instant": None, "time": None, "kind": None,
                "source": f"x(0) twins ({n1} and {n2} ulps)", "linearity": None}
    k0 = int(over[0])
    # the second twin, as far as the flagged instant (its broadcasts and one more round)
    n_bc = int(np.searchsorted(run.broadcast_times, times[k0], side="right"))
    t2 = _twin(run, simulate, n2, signs, max_events=n_bc + run.n_agents + 1)
    r2 = _per_instant(log, matched_distances(run, t2, log), min(upto, t2.t_final))
    lo = max(0, k0 - 200)
    win = np.arange(lo, k0 + 1)
    good = win[np.isfinite(r1[win]) & (r1[win] > _FLOOR) & ~np.isnan(r2[win])]
    good = good[-_WINDOW:]
    ratio = _median(r2[good] / r1[good]) if len(good) else None
    linear = ratio is None or ratio >= 4.0
    kind = "x0" if linear else "float64"
    if ratio is not None:
        source = f"x(0) twins ({n1} and {n2} ulps, scaling {ratio:.3g})"
    elif worst is not None:   # the random direction stays below its round-off there
        source = f"x(0) twins ({n1} and {n2} ulps; linearity not measured)"
    else:
        source = f"x(0) twins ({n1} and {n2} ulps; the log changes discretely)"
    if worst is not None:
        source += f"; the worst case over the ulp box: {run.n_agents} twins of one agent each"
    if not linear:
        source = f"float64 round-off (x(0) twins part without scaling: {ratio:.3g} for 16)"
    with np.errstate(invalid="ignore", divide="ignore"):
        # inf / inf, or a jump both twins make (the random twins' own flag only: where the
        # per-agent twins flagged first, their responses there are finite by construction)
        discrete = worst is None and not (r2[k0] / r1[k0] >= 4.0)
    if discrete and tuple(ulps) != CLOSE_ULPS:
        closer = _measure(run, simulate, signs, CLOSE_ULPS)
        if closer["instant"] is None or closer["instant"] > k0 + 1:
            note = (f"; a {n1}-ulp twin's discrete change at instant {k0 + 1} is not one a "
                    f"{CLOSE_ULPS[0]}-ulp change makes")
            return {**closer, "source": closer["source"] + note}
    return {**base, "instant": k0 + 1, "time": float(times[k0]), "kind": kind, "source": source,
            "linearity": ratio}
