"""Several runs on one figure: the Compare tab and ``etc-consensus figure --rules a,b,c``.

Centralised (the paper's) and per-agent runs share one time axis: trajectories,
the disagreement ``‖x(t) − ν1‖`` with the tolerance line, and the triggering
instants or broadcasts of each run, in a grid or overlaid
(:func:`compare_figure`); :func:`compare_table` is the table beside it.

>>> from consensus import example1, simulate, EXAMPLE1_X0
>>> runs = [simulate(example1(), r, EXAMPLE1_X0, gamma=0.9) for r in ("thm5", "thm6")]
>>> list(compare_table(runs)["rule"])
['thm5', 'thm6']
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .figures import (_DIS, _T, _XI_T, PALETTE, TEMPLATE, _event_mask, _fmt, _short_theorem,
                      agent_colour, compare_label, empty_figure, is_per_agent, run_label)
from .figures import log_ticks
from .plotly_objects import scatter
from .text import plain

__all__ = ["compare_figure", "compare_table", "decided_cell", "compare_vertices", "compare_disagreement",
           "compare_broadcasts"]

#: Small multiples name their agents in a legend up to this many agents drawn.
LEGEND_AGENTS = 12


def compare_vertices(res, agents=None):
    """Per agent of ``agents`` (0-based; default all) the vertices ``(times, states)`` of the
    run's exact piecewise-linear trajectory: between two events the control is constant
    (eq. xs; for a per-agent rule, between two broadcasts an agent hears), so the polyline
    through them *is* the trajectory. A centralised run's vertices are its recorded event
    states (every agent at every instant); a per-agent run's are replayed from its broadcast
    log (:func:`consensus.distributed.replay.trajectory_vertices`)."""
    if is_per_agent(res):
        from ..distributed.replay import trajectory_vertices

        return trajectory_vertices(res, agents)
    t = np.asarray(res.times, dtype=float)
    cols = range(len(res.recorded_agents)) if agents is None else agents
    return [(t, np.asarray(res.states[:, j], dtype=float)) for j in cols]


def _agents_of(res) -> np.ndarray:
    """The 0-based agents a run's trajectories can show (a centralised run: those recorded)."""
    return np.arange(res.n_agents) if is_per_agent(res) else np.asarray(res.recorded_agents)


def compare_disagreement(res, vertices=None, samples: int = 400):
    """``(t, ||x(t) - c 1||)`` of one compared run, ``c = xi^T x(0)`` (the paper's ``nu``).

    Exact at every point: ``t`` holds every event instant (every broadcast, for a
    per-agent run), ``t_final`` and ``samples`` uniform instants, and ``x(t)`` there is
    read off the exact polyline (the norm of a linear function is not linear between
    events, hence the uniform instants). ``vertices``: a per-agent run's
    :func:`compare_vertices` of all agents, if already replayed.
    """
    if not is_per_agent(res):
        t = np.asarray(res.times) if res.is_continuous else \
            np.union1d(res.times, np.linspace(0, res.t_final, samples))
        return t, res.disagreement(t)
    vertices = compare_vertices(res) if vertices is None else vertices
    t = np.union1d(np.concatenate([[0.0, float(res.t_final)], res.broadcast_times]),
                   np.linspace(0.0, float(res.t_final), samples))
    x = np.column_stack([np.interp(t, ts, xs) for ts, xs in vertices])
    return t, np.linalg.norm(x - res.reference, axis=1)


def compare_broadcasts(res):
    """``(t, N(t))``: the cumulative broadcasts of one compared run, a staircase from
    ``t = 0`` (the m initial broadcasts) to ``t_final``, and ``(T1, N(T1))`` (``None``
    when ``T1`` was not reached), the count the Compare table gives
    (:mod:`consensus.analysis.distributed_compare`: a centralised instant is m broadcasts, a
    per-agent event one). ``None`` for continuous control (no broadcasts)."""
    m = res.n_agents if is_per_agent(res) else res.graph.n_agents
    if is_per_agent(res):
        from ..analysis.distributed_compare import distributed_broadcasts

        ev = np.asarray(res.broadcast_times, dtype=float)
        t = np.concatenate([[0.0], ev, [float(res.t_final)]])
        n = np.concatenate([[m], m + np.arange(1, len(ev) + 1), [m + len(ev)]])
        at_T1 = distributed_broadcasts(res)[1]
    else:
        if res.is_continuous:
            return None
        from ..analysis.distributed_compare import centralised_broadcasts

        ev = np.asarray(res.event_times, dtype=float)
        t = np.concatenate([ev, [float(res.t_final)]])
        n = np.concatenate([m * np.arange(1, len(ev) + 1), [m * len(ev)]])
        at_T1 = centralised_broadcasts(res)[1]
    T1 = float(res.T1)
    return t, n, ((T1, at_T1) if np.isfinite(T1) else None)


def compare_table(results) -> pd.DataFrame:
    """One row per rule in the layout of the paper's Tables 4-5.

    Columns: rule, theorem, min interval, events, T1 ("/" where undefined,
    as in the paper: no interval for continuous control or the periodic rule's
    fixed period is shown as is).
    """
    rows = []
    for res in results:
        m = res.metrics
        cont = res.is_continuous
        rows.append({
            "rule": run_label(res),
            "theorem": res.rule.theorem,
            "min interval": "/" if cont else _fmt(m.min_interval),
            "events": "/" if cont else str(m.n_events),
            "T1": _fmt(m.T1),
            "decided": decided_cell(res),
            "status": res.status,
        })
    return pd.DataFrame(rows, columns=["rule", "theorem", "min interval", "events", "T1", "decided",
                                       "status"])


def decided_cell(res) -> str:
    """The decision horizon in a table cell (issue 24): "to T1", "to instant k of N" (with
    what limits it when it is not x(0)'s last digits), "/" where it was not measured."""
    h = getattr(res, "horizon", None)
    if h is None:
        return "/"
    if h["instant"] is None:
        return "to T1" if np.isfinite(res.T1) else "to its end"
    k = h["instant"]
    n = getattr(res, "n_events_total", None) or len(res.event_times)
    why = {"float64": " (float64 round-off)", "oracle": " (the oracle's limit)",
           "unchecked": " (checked no further)"}.get(h.get("kind"), "")
    if h.get("kind") == "unchecked":
        return f"to instant {k - 1} of {n}{why}"
    return f"to instant {k} of {n}{why}"


def _compare_overlay(results, title):
    """The disagreement of every run on one log panel (events as markers), above the
    cumulative broadcasts of every run that broadcasts (T1 marked on each)."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.6, 0.4],
                        vertical_spacing=0.1, subplot_titles=(
                            f"disagreement {_DIS}, <i>ν</i> = <i>ξ</i><sup>T</sup><i>x</i>(0)",
                            "broadcasts so far (a centralised instant = <i>m</i>; "
                            "● = at <i>T</i><sub>1</sub>)"))
    # the rules' legend in rows at the foot (the plots keep the figure's whole width)
    foot = 64 + 22 * int(np.ceil(len(results) / 3))
    fig.update_layout(template=TEMPLATE, title_text=title or f"Disagreement {_DIS} per rule",
                      height=500 + foot, margin=dict(t=80, b=foot),
                      legend=dict(orientation="h", yref="container", y=0.0, yanchor="bottom",
                                  xanchor="left", x=0.0, tracegroupgap=0))
    for k, res in enumerate(results):
        col = PALETTE[k % len(PALETTE)]
        name = compare_label(res)
        dotted = dict(dash="dot") if res.extras.get("digits") else {}
        verts = compare_vertices(res) if is_per_agent(res) else None
        t, dis = compare_disagreement(res, verts)
        pos = dis > 0
        fig.add_trace(scatter(
            x=t[pos], y=dis[pos], mode="lines",
            name=name if is_per_agent(res) else f"{name} ({res.rule.theorem})",
            line=dict(color=col, width=2, **dotted), legendgroup=name, meta=name,
            hovertemplate=f"{name}<br>t = %{{x:.4f}}<br>‖x−ν1‖ = %{{y:.3e}}<extra></extra>",
        ), row=1, col=1)
        ev = np.zeros(0) if not is_per_agent(res) and res.is_continuous else \
            np.asarray(res.event_times, dtype=float)
        if len(ev):
            if is_per_agent(res):
                x = np.column_stack([np.interp(ev, ts, xs) for ts, xs in verts])
                dev = np.linalg.norm(x - res.reference, axis=1)
            else:
                dev = res.disagreement(ev)
            keep = dev > 0
            fig.add_trace(scatter(
                x=ev[keep], y=dev[keep], mode="markers", showlegend=False, legendgroup=name,
                meta=name, marker=dict(color=col, size=4),
                hovertemplate=f"{name} event<br>t = %{{x:.4f}}<extra></extra>",
            ), row=1, col=1)
        stairs = compare_broadcasts(res)
        if stairs is None:
            continue
        tb, nb, at_T1 = stairs
        fig.add_trace(scatter(
            x=tb, y=nb, mode="lines", line=dict(color=col, width=2, shape="hv", **dotted),
            showlegend=False, legendgroup=name, meta=name,
            hovertemplate=f"{name}<br>t = %{{x:.4f}}<br>broadcasts = %{{y:,}}<extra></extra>",
        ), row=2, col=1)
        if at_T1 is not None:
            fig.add_trace(scatter(
                x=[at_T1[0]], y=[at_T1[1]], mode="markers", showlegend=False, legendgroup=name,
                meta=name, marker=dict(color=col, size=8, symbol="circle"),
                hovertemplate=f"{name}: %{{y:,}} broadcasts to T1 = %{{x:.4f}}<extra></extra>",
            ), row=2, col=1)
    ys = [np.asarray(t.y, dtype=float) for t in fig.data if t.yaxis in (None, "y")
          and t.y is not None and len(t.y)]
    ys = np.concatenate(ys) if ys else np.zeros(0)
    ys = ys[np.isfinite(ys) & (ys > 0)]
    fig.update_yaxes(type="log", title_text=_DIS, exponentformat="power", row=1, col=1,
                     **(log_ticks(float(ys.min()), float(ys.max())) if ys.size else {}))
    fig.update_yaxes(type="log", title_text="broadcasts", dtick=1, row=2, col=1)  # powers of 10
    fig.update_xaxes(title_text=_T, row=2, col=1)
    fig.update_annotations(font_size=12)
    return fig


def compare_figure(results, *, mode: str = "grid", title: str | None = None,
                   max_agents: int | None = None) -> go.Figure:
    """Several rules on the same graph and x(0): the paper's rules and the per-agent ones.

    ``mode="grid"``: small multiples of the state trajectories (one panel per
    rule, shared axes, trigger markers: a per-agent run marks each agent's own
    broadcasts). ``mode="overlay"``: the disagreement ``||x(t) - nu 1||``
    (``nu = xi^T x(0)``) of every rule on one log-scale panel, triggering
    instants as markers, above the broadcasts so far of every rule on one log
    panel (a centralised instant counts as m broadcasts,
    :mod:`consensus.analysis.distributed_compare`), ``T1`` marked. A per-agent run is
    named ``<id> (per-agent)`` (:func:`compare_label`) and drawn through its
    exact vertices (:func:`compare_vertices`). ``max_agents`` (grid only) draws at
    most that many agents per panel, evenly chosen, and says so in the subtitle (beyond
    :data:`LEGEND_AGENTS` agents drawn, with no legend of their names):
    two traces per agent and rule made 2,000 traces for 200 agents and 5 rules.
    Every trace carries its run's name in ``meta``.
    """
    results = list(results)
    if not results:
        return empty_figure("choose at least one rule", title)
    if mode == "overlay":
        return _compare_overlay(results, title)
    n = len(results)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    # short panel titles (a third of the figure's width each): the paper's theorem and γ for
    # its rules (what a reader of the paper looks for), the short label for the others
    titles = [compare_label(r) if is_per_agent(r) or r.rule.mode == "continuous"
              else f"{_short_theorem(r)}, γ = {r.rule.gamma:g}" for r in results]
    # unused cells get no axes at all (an empty axis would join the shared range at [-1, 4])
    specs = [[{} if r * cols + c < n else None for c in range(cols)] for r in range(rows)]
    n_first = len(_agents_of(results[0]))
    if max_agents is not None:
        n_first = min(n_first, max_agents)
    # the agents' legend in rows at the foot of the figure (anchored to the figure, below
    # the time axis titles), never over the title or a panel title, whatever the width;
    # beyond LEGEND_AGENTS a legend of names is rows of noise (six of them for 24 agents of
    # a 40-ring, which left its panels 95 px presenting): none, and the subtitle says so
    legend = n_first <= LEGEND_AGENTS
    foot = 64 + (22 * int(np.ceil(n_first / 6)) if legend else 0)
    n_rec = max(len(_agents_of(r)) for r in results)
    thinned = max_agents is not None and n_rec > max_agents
    # a subtitle line (what is drawn) needs 40 px more above the panel titles (presenting:
    # the title 22 px, the subtitle and the panel titles 18)
    panel, gap, top = 270, 56, (110 if thinned or not legend else 70)
    height = max(300, panel * rows + gap * (rows - 1)) + top + foot
    fig = make_subplots(rows=rows, cols=cols, shared_xaxes=True, shared_yaxes=True, specs=specs,
                        subplot_titles=titles, horizontal_spacing=0.04,
                        vertical_spacing=gap / (height - top - foot) if rows > 1 else 0.1)
    fig.update_layout(template=TEMPLATE, title_text=title or "State trajectories per rule",
                      height=height, margin=dict(t=top, b=foot),
                      legend=dict(orientation="h", yref="container", y=0.0, yanchor="bottom",
                                  xanchor="left", x=0.0, tracegroupgap=0))
    t_max = max(float(r.t_final) for r in results)
    drawn_of, verts_of = [], []
    for res in results:
        drawn = np.arange(len(_agents_of(res)))
        if max_agents is not None and len(drawn) > max_agents:
            drawn = np.unique(np.linspace(0, len(drawn) - 1, max_agents).round().astype(int))
        drawn_of.append(drawn)
        verts_of.append(compare_vertices(res, [int(j) for j in drawn]))
    drawn_note = f"{max_agents} of {n_rec} agents drawn, evenly chosen" if thinned else f"{n_rec} agents"
    if not legend:
        drawn_note += "; hover a line for its agent"
    if thinned or not legend:
        # on a line of its own under the title, which alone fits a third of the screen
        # the title held at the figure's top (plotly centres it in the top margin, which
        # moved the subtitle down onto the panel titles as the margin grew)
        fig.update_layout(title=dict(subtitle_text=drawn_note, yref="container", y=1.0,
                                     yanchor="top", pad=dict(t=8)))
    finite = [xs for verts in verts_of for _, xs in verts if xs.size]
    lo = min((float(np.min(xs)) for xs in finite), default=0.0)
    hi = max((float(np.max(xs)) for xs in finite), default=1.0)
    pad = 0.05 * (hi - lo or 1.0)
    for k, res in enumerate(results):
        r, c = divmod(k, cols)
        name = compare_label(res)
        per_agent = is_per_agent(res)
        mask = None if per_agent else _event_mask(res)
        agents = _agents_of(res)
        for j, (ts, xs) in zip(drawn_of[k], verts_of[k]):
            ag = int(agents[j])
            lab = plain(res.graph.labels[ag])
            col = agent_colour(ag)
            fig.add_trace(scatter(
                x=ts, y=xs, mode="lines", name=f"agent {lab}", meta=name,
                line=dict(color=col, width=1.8), legendgroup=lab, showlegend=(k == 0 and legend),
                hovertemplate=f"{name}<br>t = %{{x:.4f}}<br>agent {lab}<br>x = %{{y:.4f}}<extra></extra>",
            ), row=r + 1, col=c + 1)
            if per_agent:    # this agent's own broadcasts: x_i there is the value it sent
                own = np.asarray(res.broadcast_agents) == ag
                mx, my = np.asarray(res.broadcast_times)[own], np.asarray(res.broadcast_values)[own]
            elif mask.any():
                mx, my = ts[mask], xs[mask]
            else:
                continue
            if len(mx):
                fig.add_trace(scatter(
                    x=mx, y=my, mode="markers", showlegend=False, meta=name,
                    legendgroup=lab, marker=dict(color=col, size=4, symbol="circle-open"),
                    hoverinfo="skip",
                ), row=r + 1, col=c + 1)
        fig.update_xaxes(range=[0, t_max], row=r + 1, col=c + 1)
        fig.update_yaxes(range=[lo - pad, hi + pad], row=r + 1, col=c + 1)
        # the bottom panel of each column carries the time axis title
        if k + cols >= n:
            fig.update_xaxes(title_text=_T, showticklabels=True, row=r + 1, col=c + 1)
    for r in range(rows):
        fig.update_yaxes(title_text=_XI_T, row=r + 1, col=1)
    fig.update_annotations(font_size=12)
    return fig
