"""The result of one simulation: a frozen, self-describing record.

The trajectory between triggering instants is exactly linear, so the states
at the events (plus the final state) define it completely: :meth:`state_at`
interpolates them exactly. Continuous control is evaluated with the matrix
exponential instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:   # pandas and scipy.linalg load only where a table or expm is asked for
    import pandas as pd

from ..errors import ParameterError

__all__ = ["SimulationResult", "Metrics", "STATUSES", "FIGURE_KINDS", "zeno_interval_bound",
           "horizon_summary", "horizon_advice", "horizon_text"]

#: Why a run stopped.
STATUSES = {
    "converged": "reached ||x(t) - nu 1|| <= tol (then ran the optional margin)",
    "t_end": "reached t_end before consensus within tol",
    "max_events": "reached max_events",
    "zeno": "inter-event times collapsed towards 0 (Zeno behaviour)",
    "settled": "the rule imposed no further trigger (disagreement exactly zero) before tol was met",
    "overflow": "the state stopped being finite (overflow): not consensus",
    "budget": "stopped by the wall-time budget",
}


@dataclass(frozen=True)
class Metrics:
    """The paper's table columns (Section 5), for one run.

    ``n_events`` counts the triggering instants ``t_k <= T1`` with ``t_1 = 0``
    included; the intervals are the gaps between those instants. When ``T1``
    was not reached, all instants of the run are used.
    """

    n_events: int
    min_interval: float
    mean_interval: float
    max_interval: float
    T1: float
    consensus_value: float

    def to_dict(self) -> dict:
        return {k: _py(v) for k, v in self.__dict__.items()}


def _py(v):
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if np.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One exact run of a triggering rule (or of continuous control).

    Attributes
    ----------
    graph, rule
        What was simulated.
    x0 : ndarray
        Initial state.
    consensus_value : float
        ``nu = xi^T x(0)`` (NaN without a spanning tree).
    event_times : ndarray
        Every triggering instant, in order, starting with 0.
    times, states : ndarray
        Recorded samples: ``states[j]`` is ``x(times[j])`` restricted to
        ``recorded_agents``. With the default recording these are all the
        event states plus the final state, which define the trajectory exactly.
    status, message : str
        Why the run stopped (see :data:`STATUSES`).
    T1 : float
        First ``t`` with ``||x(t) - nu 1|| <= tol``, exact (NaN if not reached).
    deviations : ndarray or None
        ``x(times[j]) - nu 1`` of the recorded agents as the engine holds them
        (deviation coordinates, :mod:`consensus.centralised.event_loop`): every digit of the
        disagreement, also where ``states - nu`` is only round-off. Without a
        spanning tree, relative to ``mean(x(0))``.
    horizon : dict or None
        The decision horizon (issue 24): ``{"instant": k, "time": t,
        "tolerance": 1e-9, "source": ...}`` where instant ``k`` (counted as
        ``n_events`` counts, ``t = 0`` is instant 1) is the first whose time
        one-ulp changes of ``x(0)`` move by more than ``tolerance``
        (relative); ``instant`` and ``time`` are None when the run is decided
        to its end. None when it was not measured (``check_roundoff=False``,
        the oracle, continuous control). See
        :func:`consensus.centralised.simulate.simulate`.
    """

    graph: object
    rule: object
    x0: np.ndarray
    consensus_value: float
    event_times: np.ndarray
    times: np.ndarray
    states: np.ndarray
    recorded_agents: np.ndarray
    t_final: float
    x_final: np.ndarray
    status: str
    message: str
    T1: float
    tol: float
    exact_record: bool = True
    wall_time: float = 0.0
    extras: dict = field(default_factory=dict)
    deviations: np.ndarray | None = None
    horizon: dict | None = None

    # ------------------------------------------------------------ derived
    @property
    def is_continuous(self) -> bool:
        return self.rule.mode == "continuous"

    @property
    def diagnostics(self):
        """The graph diagnostics the run used."""
        return self.graph.diagnostics

    @property
    def n_events_total(self) -> int:
        """Every triggering instant of the run (0 for continuous control)."""
        return 0 if self.is_continuous else len(self.event_times)

    @property
    def metrics(self) -> Metrics:
        """The paper's table columns for this run (see :class:`Metrics`)."""
        ev = self.event_times
        if self.is_continuous:
            return Metrics(0, np.nan, np.nan, np.nan, self.T1, self.consensus_value)
        upto = ev[ev <= self.T1] if np.isfinite(self.T1) else ev
        gaps = np.diff(upto)
        if len(gaps):
            mn, me, mx = gaps.min(), gaps.mean(), gaps.max()
        else:
            mn = me = mx = np.nan
        return Metrics(len(upto), float(mn), float(me), float(mx), self.T1, self.consensus_value)

    @property
    def intervals(self) -> np.ndarray:
        """All inter-event times ``t_{k+1} - t_k`` of the run."""
        return np.diff(self.event_times)

    # ------------------------------------------------------------ trajectory
    def state_at(self, t) -> np.ndarray:
        """Exact ``x(t)`` of the recorded agents, shape ``(len(t), n_recorded)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if np.any((t < 0) | (t > self.t_final * (1 + 1e-12))):
            raise ParameterError(f"t: must lie in [0, {self.t_final:g}]")
        if self.is_continuous:
            out = continuous_states(self.graph.laplacian, np.asarray(self.x0, dtype=float), t)
            return out[:, self.recorded_agents]
        if not self.exact_record:
            raise ParameterError("state_at: the run recorded only every n-th event; "
                             "rerun with record_every=1 for the exact trajectory")
        return np.column_stack([np.interp(t, self.times, self.states[:, j])
                                for j in range(self.states.shape[1])])

    def lyapunov(self, t=None) -> np.ndarray:
        """``V_k(t) = 1/2 (x^k - nu 1)^T Xi^k (x^k - nu 1)`` per SCC (eq. V, eq. VK-1r).

        Returns shape ``(len(t), K)`` in PF order; the root SCC's column is the
        paper's ``V`` of eq. (V). ``t`` defaults to the recorded times.
        """
        if len(self.recorded_agents) != self.graph.n_agents:
            raise ParameterError("lyapunov: needs every agent recorded")
        E = self._deviations_at(t)
        d = self.graph.diagnostics
        out = np.empty((len(E), d.n_scc))
        for blk in d.blocks:
            e = E[:, blk.agents]
            out[:, blk.index] = 0.5 * (e * e) @ blk.xi
        return out

    def _deviations_at(self, t):
        """``x(t) - nu 1``: the engine's exact deviations at the recorded times."""
        if t is None and self.deviations is not None and len(self.deviations) == len(self.times):
            return self.deviations
        t = self.times if t is None else np.atleast_1d(np.asarray(t, dtype=float))
        if self.deviations is not None and self.exact_record and not self.is_continuous:
            return np.column_stack([np.interp(t, self.times, self.deviations[:, j])
                                    for j in range(self.deviations.shape[1])])
        x = self.state_at(t) if (t is not self.times) else self.states
        return x - self.consensus_value

    def disagreement(self, t=None) -> np.ndarray:
        """``||x(t) - nu 1||`` at ``t`` (default: the recorded times)."""
        return np.linalg.norm(self._deviations_at(t), axis=1)

    # ------------------------------------------------------------ export
    def to_dataframe(self) -> pd.DataFrame:
        """One row per recorded sample: ``t``, ``kind`` (event/final/sample), ``decided``
        (where the decision horizon was measured: ``yes`` for an instant before it, ``no``
        from it on, ``unchecked`` where the check's budget stopped it; the final state
        counts as the instant after the last), ``x_<label>``."""
        labels = [self.graph.labels[i] for i in self.recorded_agents]
        import pandas as pd

        df = pd.DataFrame(self.states, columns=[f"x_{lab}" for lab in labels])
        if self.is_continuous:
            kind = ["sample"] * len(self.times)
        else:
            kind = np.where(np.isin(self.times, self.event_times), "event", "final").tolist()
        if self.horizon is not None and not self.is_continuous:
            k = self.horizon["instant"]
            # instant numbers as n_events counts them (t = 0 is instant 1); the final row last
            number = np.where(np.asarray(kind) == "event",
                              np.searchsorted(self.event_times, self.times) + 1,
                              len(self.event_times) + 1)
            later = "unchecked" if self.horizon.get("kind") == "unchecked" else "no"
            df.insert(0, "decided", ["yes" if k is None or j < k else later for j in number])
        df.insert(0, "kind", kind)
        df.insert(0, "t", self.times)
        return df

    def to_dict(self, include_states: bool = False) -> dict:
        """JSON-ready summary (the ``simulate --json`` contract)."""
        m = self.metrics
        params = self.rule.parameters()
        out = {
            "rule": self.rule.id,
            "theorem": self.rule.theorem,
            "gamma": float(self.rule.gamma),
            "a": _a_used(self),
            "parameters": params,
            "graph": self.graph.name or None,
            "n_agents": self.graph.n_agents,
            "x0": [float(v) for v in self.x0],
            "consensus_value": _py(self.consensus_value),
            "status": self.status,
            "message": self.message,
            "tol": self.tol,
            "T1": _py(self.T1),
            "n_events": m.n_events,
            "n_events_total": self.n_events_total,
            "min_interval": _py(m.min_interval),
            "mean_interval": _py(m.mean_interval),
            "max_interval": _py(m.max_interval),
            "t_final": float(self.t_final),
            "x_final": [float(v) for v in self.x_final],
            "event_times": [] if self.is_continuous else [float(v) for v in self.event_times],
            "arithmetic": self.extras.get("arithmetic", "float64"),
            "digits": self.extras.get("digits"),
        }
        if "event_loop" in self.extras:   # the event loop that ran (issue 20: JSON names it)
            out["event_loop"] = self.extras["event_loop"]
        if "zeno_at" in self.extras:
            out["zeno_at"] = self.extras["zeno_at"]
        out["horizon"] = None if self.horizon is None else {
            k: self.horizon[k] for k in ("instant", "time", "tolerance")}
        # where the round-off check's noise twin ran: beside the run (2 threads) or after it
        prec = self.extras.get("precision") or {}
        out["roundoff_check"] = None if not prec.get("checked") else {
            "threads": int(prec.get("threads", 1)), "beside_run": int(prec.get("threads", 1)) >= 2}
        if include_states:
            out["times"] = self.times.tolist()
            out["states"] = self.states.tolist()
        return out

    def __repr__(self) -> str:
        m = self.metrics
        head = (f"<SimulationResult {self.rule.id} gamma={self.rule.gamma:g}: {self.status}, "
                f"{m.n_events} events to T1={m.T1:.4g}")
        if self.horizon is None:
            return head + ">"
        return head + "\n  " + self.horizon_text() + ">"

    def horizon_text(self) -> str:
        """One line on the decision horizon (:attr:`horizon`), "" when it was not measured:
        :meth:`horizon_summary`, the tolerance, and :meth:`horizon_advice` where there is one."""
        return horizon_text(self.horizon, self.n_events_total, self.T1, self.t_final,
                            self.metrics.n_events)

    def horizon_summary(self) -> str:
        """The decision horizon in a few words, as the statistics show it ("" when it was not
        measured): "decided to T1", or "decided to instant k of N; beyond, ..." saying what
        moves the later instants (the last digits of x(0), float64 round-off, ...)."""
        return horizon_summary(self.horizon, self.n_events_total, self.T1, self.t_final)

    def horizon_advice(self) -> str:
        """What helps when the horizon falls before T1 ("" otherwise): the oracle at D digits
        decides the events for the exact input given; T1 rounded may still be decided."""
        return horizon_advice(self.horizon, self.T1, self.metrics.n_events)

    # ------------------------------------------------------------ notebooks
    def figure(self, kind: str = "trajectories", *, title: str | None = None):
        """The dashboard's figure of this run, as a plotly ``Figure``.

        ``kind``: ``"trajectories"`` (states ``x_i(t)`` with the triggering instants),
        ``"lyapunov"`` (``V(t)`` per SCC with the guaranteed decay bound where there is
        one) or ``"intervals"`` (inter-event times with Theorem 2's ``tau0``). Drawn by
        :mod:`consensus.drawing.figures` (imported here, on first use: the engine does not
        need plotly), full resolution: the dashboard thins its copies to its point budgets.

        >>> from consensus import example1, simulate
        >>> res = simulate(example1(), "thm6", [3.147, 4.058, -3.73, 4.134])
        >>> [len(res.figure(k).data) > 0 for k in FIGURE_KINDS]
        [True, True, True]
        """
        from ..drawing import figures as F

        t_range = [0.0, float(self.t_final)]
        if kind == "trajectories":
            return F.trajectories_figure(self, title=title, t_range=t_range)
        if kind == "lyapunov":
            from ..analysis.bounds import lyapunov_rate

            a = self.extras.get("a")
            rate = lyapunov_rate(self.rule, self.diagnostics, a=None if a is None else np.atleast_1d(a))
            return F.lyapunov_figure(self, rate, title=title, t_range=t_range)
        if kind == "intervals":
            return F.intervals_figure(self, zeno_interval_bound(self), title=title, t_range=t_range)
        raise ParameterError(f"kind: {kind!r} is not one of {', '.join(FIGURE_KINDS)}")

    def _repr_html_(self) -> str:
        """A notebook's view: the run in a line (rule, graph, status) and its statistics."""
        from ..display import html_table

        m, cont = self.metrics, self.is_continuous
        name = self.graph.name or "graph"
        head = (f"SimulationResult: {self.rule.id} ({self.rule.theorem}), gamma = {self.rule.gamma:g}, "
                f"{name} ({self.graph.n_agents} agents): {self.status}")
        rows = [("status", f"{self.status}: {STATUSES.get(self.status, '')}"),
                ("events (t ≤ T1)", "/" if cont else m.n_events),
                ("events (all)", "/" if cont else self.n_events_total),
                ("min interval", m.min_interval), ("mean interval", m.mean_interval),
                ("max interval", m.max_interval), ("T1", m.T1),
                ("consensus value ν", m.consensus_value), ("tol", self.tol),
                ("t_final", float(self.t_final)),
                ("arithmetic", str(self.extras.get("arithmetic", "float64"))),
                ("wall time (s)", float(self.wall_time))]
        note = self.message if self.status not in ("converged",) and self.message else None
        return html_table(head, rows, note)


#: The kinds :meth:`SimulationResult.figure` draws.
FIGURE_KINDS = ("trajectories", "lyapunov", "intervals")


def zeno_interval_bound(res):
    """Theorem 2's lower bound ``tau0`` on the inter-event intervals of an error-norm rule on
    a strongly connected graph, else None (the intervals figure's reference line, here and
    in the dashboard)."""
    rule, d = res.rule, res.graph.diagnostics
    if rule.family != "error_norm" or not d.strongly_connected:
        return None
    a = res.extras.get("a")
    a = None if a is None else float(np.atleast_1d(a)[-1])
    t = d.tau0(rule.gamma, a)
    return t if np.isfinite(t) else None


def continuous_states(lap, x0, t) -> np.ndarray:
    """``x(t_j) = expm(L t_j) x0`` for continuous control (eq. mg4), shape ``(len(t),) + x0.shape``.

    ``x0`` may be a matrix ``(m, R)``: all its columns are propagated at once.

    The instants are visited in increasing order and propagated with
    ``expm(L (t_j - t_{j-1}))``; the propagator of each distinct step is
    computed once, so uniform grids cost one matrix exponential.
    """
    from scipy.linalg import expm
    from scipy.sparse.linalg import expm_multiply

    t = np.asarray(t, dtype=float)
    out = np.empty((len(t),) + np.shape(x0))
    if not sp.issparse(lap) and len(t) > 2 and t[0] == 0.0:
        gaps = np.diff(t)
        h = float(t[-1]) / (len(t) - 1)
        if h > 0 and np.all(np.abs(gaps - h) <= 1e-9 * h):
            # a uniform grid (np.linspace from 0): one propagator expm(L h), applied j times
            step = expm(lap * h)
            x = np.asarray(x0, dtype=float)
            out[0] = x
            for j in range(1, len(t)):
                x = step @ x
                out[j] = x
            return out
    order = np.argsort(t, kind="stable")
    cache = {}
    prev_t, x = 0.0, x0
    for k in order:
        dt = float(t[k] - prev_t)
        if dt != 0.0:
            if sp.issparse(lap):
                x = expm_multiply(lap * dt, x)
            else:
                key = round(dt, 14)
                if key not in cache:
                    cache[key] = expm(lap * dt)
                x = cache[key] @ x
        out[k] = x
        prev_t = float(t[k])
    return out


def _a_used(res):
    if not res.rule.uses_a:
        return None
    a = res.extras.get("a")
    if a is None:
        return None
    return float(a[0]) if len(a) == 1 else [float(v) for v in a]


# ---------------------------------------------------------------- the decision horizon's words
def horizon_summary(h, n, T1, t_final) -> str:
    """:meth:`SimulationResult.horizon_summary` of a horizon dict ``h`` on a run of ``n``
    instants (shared with :class:`consensus.distributed.engine.DistributedResult`)."""
    if h is None:
        return ""
    k = h["instant"]
    if k is None:
        if np.isfinite(T1):
            return "decided to T1" + (" and to the run's end" if t_final > T1 else "")
        return "decided to its end"
    kind = h.get("kind", "x0")
    if kind == "float64":
        return (f"decided to instant {k} of {n} at most; beyond, float64 round-off could "
                f"move the events")
    if kind == "oracle":
        return (f"decided to instant {k} of {n} at most; beyond, the oracle at two "
                f"precisions disagrees")
    if kind == "unchecked":
        return (f"checked to instant {k - 1} of {n}; beyond, not checked (the wall-time "
                f"budget stopped the round-off check)")
    return f"decided to instant {k} of {n}; beyond, the events depend on the last digits of x(0)"


def horizon_advice(h, T1, n_to_T1) -> str:
    """:meth:`SimulationResult.horizon_advice`: what helps when the horizon ``h`` falls
    before ``T1`` (the ``n_to_T1``-th instant), "" otherwise. ``h["digits"]``: the
    oracle's digits (absent for a per-agent run: no oracle)."""
    if h is None or h["instant"] is None or not np.isfinite(T1) or h["instant"] > n_to_T1:
        return ""
    kind = h.get("kind", "x0")
    rounded = "T1 rounded to fewer digits may still be decided"
    if kind == "x0":
        if h.get("digits"):
            out = (f"the oracle at {h['digits']} digits decides them for the exact binary x(0) "
                   f"given, not for the decimals typed")
        else:
            out = ("they depend on x(0) below its last binary digit, which no precision of "
                   "the run can decide (the per-agent engine has no oracle)")
        if h.get("T1_decided"):
            return out + "; T1 itself is decided to that tolerance"
        return out + "; " + rounded
    if kind == "float64":
        if "digits" in h:
            return ("the multiprecision oracle (simulate --digits 50, graphs of up to about 50 "
                    "agents, or without the wall-time budget) decides them for the exact input; "
                    + rounded)
        return rounded
    if kind == "unchecked":
        return "a run without the wall-time budget (the CLI) checks every instant"
    return "more digits (simulate --digits) may decide them"


def horizon_text(h, n, T1, t_final, n_to_T1) -> str:
    """:meth:`SimulationResult.horizon_text` of a horizon dict (shared with the per-agent
    result)."""
    if h is None:
        return ""
    summary = horizon_summary(h, n, T1, t_final)
    if h["instant"] is None:
        return (f"{summary}: one-ulp changes of x(0) move no instant by more "
                f"than {h['tolerance']:g} (relative)")
    t = "" if h.get("time") is None else f" (t = {h['time']:.6g})"
    head, _, tail = summary.partition(";")
    text = f"{head}{t}{';' if tail else ''}{tail} (more than {h['tolerance']:g}, relative)"
    advice = horizon_advice(h, T1, n_to_T1)
    return text + (f"; {advice}" if advice else "")
