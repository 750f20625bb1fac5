"""Which agents the trajectories plot draws, and the exact per-SCC band of the others.

Up to :data:`ALL_AGENTS_UP_TO` agents every agent is drawn. Beyond, the plot
draws each strongly connected component as a band from its lowest to its
highest agent, with the SCC's mean, plus the agents picked in the chooser
(app/components/agents.py): a legend of 40 agents helps nobody.

Between two triggering instants every state is linear in ``t`` (eq. (39) of
the paper, ``x(t) = (t - t_k) L x(t_k) + x(t_k)``), so the mean of an SCC is
linear there too, but its minimum and maximum are not: where two agents cross
inside an interval the envelope has a kink. :func:`lower_envelope` finds those
kinks exactly, so the band is exactly as wide as the agents spread (drawn
through the event values only, it would be wider than any agent ever is: the
minimum of lines is concave, above its chord).
"""

from __future__ import annotations

import numpy as np
from consensus.drawing.plotly_objects import scatter

from consensus.drawing import figures as F
from consensus.drawing.text import plain

from ..limits.response_budget import decimate_indices

__all__ = ["ALL_AGENTS_UP_TO", "MAX_PICKED", "BAND_GROUPS", "lower_envelope", "upper_envelope",
           "picked_columns", "band_groups", "band_traces", "AgentsView"]

#: Graphs up to this many agents draw every agent by default.
ALL_AGENTS_UP_TO = 10
#: Agents the chooser may add as single curves.
MAX_PICKED = 10
#: SCCs drawn as a band each; with more, the root SCC(s) keep theirs and the others share one.
BAND_GROUPS = 6
#: Points each band edge keeps (time-bucket min/max, :func:`app.limits.response_budget.decimate_indices`).
BAND_POINTS = 2_000


def _crossings(t, work, y0, slope, lo_w, dt):
    """The envelope's vertices inside the intervals ``work``: a sweep from s = 0 to 1 along
    the lowest line, which hands over to the line that crosses it first (all at once
    for every interval). ``y0``, ``slope``: (intervals, k) start values and changes of the
    lines that may be lowest there (the others may be left out, or be ``y0 = inf``)."""
    m = y0.shape[1]
    rows = np.arange(work.size)
    # the current lowest line at s = 0: among ties, the one falling fastest
    ties = y0 <= lo_w[:, None]
    cur = np.where(ties, slope, np.inf).argmin(axis=1)
    s = np.zeros(work.size)
    extra_t, extra_y = [], []
    active = np.ones(work.size, dtype=bool)
    for _ in range(m):
        if not active.any():
            break
        yc, sc = y0[rows, cur], slope[rows, cur]
        falling = slope < sc[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = np.where(falling, (y0 - yc[:, None]) / (sc[:, None] - slope), np.inf)
        cross = np.where(cross > s[:, None] + 1e-12, cross, np.inf)
        nxt = cross.min(axis=1)
        done = ~(nxt < 1.0) | ~active
        hit = active & ~done
        if hit.any():
            at = np.isclose(cross, nxt[:, None], rtol=0, atol=1e-12) & hit[:, None]
            new = np.where(at, slope, np.inf).argmin(axis=1)
            r = rows[hit]
            extra_t.append(t[work[r]] + nxt[r] * dt[r])
            extra_y.append(yc[r] + nxt[r] * sc[r])
            cur = np.where(hit, new, cur)
            s = np.where(hit, nxt, s)
        active &= ~done
    return extra_t, extra_y


#: Intervals whose candidate lines number at most this many are swept on compact arrays.
_FEW = 8


def lower_envelope(t, Y):
    """The exact lower envelope ``min_j Y[:, j](t)`` of piecewise linear columns.

    Parameters
    ----------
    t : (n,) array
        Non-decreasing vertex times.
    Y : (n, m) array
        Column ``j`` is a curve, linear between consecutive times.

    Returns
    -------
    (times, values) : arrays
        The envelope's vertices: every ``t`` plus each crossing inside an
        interval where the lowest curve changes.

    Only the lines that can be lowest inside an interval take part in its sweep: a line
    whose two ends lie above ``max(lo_start, the start's lowest line at the end)`` stays
    above that line, so above the envelope (a 200-agent ring's 12,000 instants under
    thm9: 2.5 of 200 lines per interval on average; 0.18 -> 0.11 s, best of 5 at load 8).
    """
    t = np.asarray(t, dtype=float)
    Y = np.asarray(Y, dtype=float)
    n, m = Y.shape
    lo = Y.min(axis=1)
    if m == 1 or n < 2:
        return t, lo
    arg = Y.argmin(axis=1)
    # an interval is exact as a chord when one curve is lowest at both of its ends
    # (two lines ordered at both ends are ordered in between)
    work = np.flatnonzero(Y[np.arange(1, n), arg[:-1]] > lo[1:])
    if not work.size:
        return t, lo
    y0, slope = Y[work], Y[work + 1] - Y[work]
    dt = t[work + 1] - t[work]
    bound = np.maximum(lo[work], Y[work + 1, arg[work]])
    cand = np.minimum(Y[work], Y[work + 1]) <= bound[:, None]
    few = cand.sum(axis=1) <= _FEW
    extra_t, extra_y = [], []
    if few.any():
        k = min(_FEW, m)
        cols = np.argsort(~cand[few], axis=1, kind="stable")[:, :k]     # candidates first
        r = np.arange(cols.shape[0])[:, None]
        keep = cand[few][r, cols]
        cy0 = np.where(keep, y0[few][r, cols], np.inf)
        csl = np.where(keep, slope[few][r, cols], 0.0)
        et, ey = _crossings(t, work[few], cy0, csl, lo[work[few]], dt[few])
        extra_t += et
        extra_y += ey
    if (~few).any():
        et, ey = _crossings(t, work[~few], y0[~few], slope[~few], lo[work[~few]], dt[~few])
        extra_t += et
        extra_y += ey
    if not extra_t:
        return t, lo
    tt = np.concatenate([t, *extra_t])
    yy = np.concatenate([lo, *extra_y])
    order = np.argsort(tt, kind="stable")
    return tt[order], yy[order]


def upper_envelope(t, Y):
    """The exact upper envelope ``max_j Y[:, j](t)`` (:func:`lower_envelope` of ``-Y``)."""
    tt, yy = lower_envelope(t, -np.asarray(Y, dtype=float))
    return tt, -yy


def picked_columns(res, picked) -> list[int]:
    """Columns of ``res.states`` to draw as single curves.

    ``picked`` (labels from the chooser) empty or ``None``: every agent up to
    :data:`ALL_AGENTS_UP_TO` agents, none beyond (the bands show them). Labels
    not in the graph are ignored; at most :data:`MAX_PICKED`.
    """
    labels = [res.graph.labels[int(i)] for i in res.recorded_agents]
    if not picked:
        return list(range(len(labels))) if len(labels) <= ALL_AGENTS_UP_TO else []
    where = {lab: j for j, lab in enumerate(labels)}
    cols = list(dict.fromkeys(where[p] for p in picked if p in where))
    return cols[:MAX_PICKED]


def band_groups(res) -> list[tuple[str, list[int], int]]:
    """``(name, columns, colour index)`` of each band: one per SCC, or, with more than
    :data:`BAND_GROUPS` SCCs, one per root SCC and one for all the others."""
    d = res.graph.diagnostics
    col_of = {int(a): j for j, a in enumerate(res.recorded_agents)}
    sccs = [[col_of[int(a)] for a in scc if int(a) in col_of] for scc in d.sccs]
    roots = set(int(r) for r in d.root_sccs)
    if len(sccs) <= BAND_GROUPS:
        return [(f"SCC {k + 1}" + (" (root)" if k in roots else ""), cols, k)
                for k, cols in enumerate(sccs) if cols]
    out = [(f"SCC {k + 1} (root)", sccs[k], k) for k in sorted(roots) if sccs[k]]
    rest = [c for k, cols in enumerate(sccs) if k not in roots for c in cols]
    if rest:
        out.append((f"the other {len(sccs) - len(roots)} SCCs", rest, len(sccs) - 1))
    return out


def band_traces(res, points: int = BAND_POINTS) -> list:
    """Per band: a filled min-max polygon (exact envelope, decimated per time bucket)
    and a dotted mean line, one legend entry per band."""
    t = np.asarray(res.times, dtype=float)
    X = np.asarray(res.states, dtype=float)
    traces = []
    for name, cols, k in band_groups(res):
        colour = F.scc_colour(k)
        Y = X[:, cols]
        n_agents = len(cols)
        if n_agents > 1:
            tl, yl = lower_envelope(t, Y)
            th, yh = upper_envelope(t, Y)
            il, ih = decimate_indices(tl, yl, points), decimate_indices(th, yh, points)
            traces.append(scatter(
                x=np.concatenate([tl[il], th[ih][::-1]]), y=np.concatenate([yl[il], yh[ih][::-1]]),
                mode="lines", fill="toself", fillcolor=colour, opacity=0.55,
                line=dict(color=colour, width=0.5), name=f"{plain(name)}<br>min–max, {n_agents} agents",
                legendgroup=f"band{k}", hoverinfo="skip"))
        mean = Y.mean(axis=1)
        im = decimate_indices(t, mean, points)
        traces.append(scatter(
            x=t[im], y=mean[im], mode="lines", line=dict(color="#52606d", width=1.2, dash="dot"),
            name=f"{plain(name)}: mean" if n_agents > 1 else
            f"{plain(name)}: agent {plain(res.graph.labels[int(res.recorded_agents[cols[0]])])}",
            legendgroup=f"band{k}", showlegend=n_agents == 1,
            hovertemplate="t = %{x:.4f}<br>" + plain(name) + " mean = %{y:.4f}<extra></extra>"))
    return traces


class AgentsView:
    """``res`` seen through a subset of its recorded agents (columns), for the figure builders.

    Everything but ``recorded_agents`` and ``states`` is ``res``'s own.
    """

    def __init__(self, res, columns):
        cols = np.asarray(columns, dtype=int)
        self._res = res
        self.recorded_agents = np.asarray(res.recorded_agents)[cols]
        self.states = np.asarray(res.states)[:, cols] if cols.size else \
            np.zeros((len(res.times), 0))

    def __getattr__(self, name):
        return getattr(self._res, name)
