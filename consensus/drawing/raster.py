"""The event raster of a per-agent run, with its exact trajectories.

The standard figure of the distributed-triggering literature: one row per
agent, one tick per broadcast, on the time axis of the agents' states. This
module only draws. The run comes from
:func:`consensus.distributed.engine.simulate_distributed`, the trajectory vertices
from :func:`consensus.distributed.replay.trajectory_vertices` (exact polylines,
no grid), both passed in.

>>> import numpy as np
>>> from consensus.distributed.engine import simulate_distributed
>>> from consensus.distributed.replay import trajectory_vertices
>>> from consensus.network.presets import path_graph
>>> res = simulate_distributed(path_graph(4), "seyboth", np.array([1.0, -2, 0.5, 3]))
>>> fig = raster_figure(res, trajectory_vertices(res))
>>> sum(len(t.x) for t in fig.data if t.name == "broadcasts") == res.n_broadcasts
True
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from ..errors import ParameterError
from .text import plain
from .figures import TEMPLATE, agent_colour, log_range_of, log_ticks, mark_level
from .plotly_objects import figure, scatter

__all__ = ["raster_figure", "disagreement_figure", "shared_instants", "MAX_RASTER_TICKS",
           "MAX_RASTER_ROWS"]

#: Budgets of one figure: ticks drawn, rows (agents) drawn.
MAX_RASTER_TICKS = 200_000
MAX_RASTER_ROWS = 200

_T = "<i>t</i>"
_XI_T = "<i>x</i><sub><i>i</i></sub>(<i>t</i>)"


def _labels(graph, m):
    labels = getattr(graph, "labels", None)
    return [plain(v) for v in labels] if labels is not None and len(labels) == m else \
        [str(i + 1) for i in range(m)]


def shared_instants(res):
    """Per broadcast: how many broadcasts share its instant (equal float times; issue 21),
    and its step there (:attr:`~consensus.distributed.engine.DistributedResult.broadcast_steps`)."""
    inst = res.broadcast_instants
    size = np.bincount(inst, minlength=len(res.event_times))[inst] if len(inst) else \
        np.zeros(0, dtype=np.int64)
    return size, np.asarray(res.steps)


def _shared_ticks(fig, res, sel, y, labels, row):
    """A ring on every tick whose broadcast shares its instant with another (the ticks of
    one instant: one column of rings), its hover naming the instant's size and step."""
    size, steps = shared_instants(res)
    size, steps = size[sel], steps[sel]
    on = size > 1
    if not on.any():
        return
    # (size, step) per ring: a few bytes each (the ticks' own hover names the agent)
    data = np.column_stack([size[on], steps[on] + 1]).astype(np.int64)
    fig.add_trace(scatter(
        x=res.broadcast_times[sel][on], y=y[on], mode="markers", name="shared instant",
        showlegend=True, marker=dict(symbol="circle-open", size=7, color="#1f2933",
                                     line=dict(width=1.0)),
        customdata=data, hovertemplate="one of %{customdata[0]} broadcasts at this instant, "
                                       "step %{customdata[1]}<br>t=%{x:.9g}<extra></extra>"),
        row=row, col=1)


def raster_figure(res, vertices=None, *, agents=None, title: str | None = None,
                  trajectories: bool = True, raster: bool = True,
                  fixed_height: bool = True) -> go.Figure:
    """Trajectories (top) and event raster (bottom) of one per-agent run.

    Parameters
    ----------
    res : DistributedResult
    vertices : list of (ndarray, ndarray), optional
        Per drawn agent, the trajectory's vertex times and states (in the order of
        ``agents``); required when ``trajectories``.
    agents : sequence of int, optional
        0-based agents to draw (default all; at most :data:`MAX_RASTER_ROWS`).
    trajectories, raster : bool
        Which panels to draw.
    fixed_height : bool
        Set the figure's height from its rows (a standalone figure); ``False``: leave it
        to the page (the dashboard's panels).

    Marks ``T1`` (dashed), the broadcasts that share their instant with another (a
    ring on each of their ticks, trace ``shared instant``: issue 21) and, for a Zeno
    stop, the estimated accumulation point of the named agent (red, dotted).
    """
    if not (trajectories or raster):
        raise ParameterError("figure: draw the trajectories, the raster or both")
    m = res.n_agents
    agents = list(range(m)) if agents is None else [int(a) for a in agents]
    if len(agents) > MAX_RASTER_ROWS:
        raise ParameterError(f"--agents: a raster draws at most {MAX_RASTER_ROWS} agents; this run "
                             f"has {len(agents)} (choose some with --agents)")
    if trajectories and (vertices is None or len(vertices) != len(agents)):
        raise ParameterError("figure: the trajectories need one vertex list per drawn agent")
    sel = np.isin(res.broadcast_agents, agents)
    n_ticks = int(sel.sum())
    if raster and n_ticks > MAX_RASTER_TICKS:
        raise ParameterError(f"--max-events: a raster draws at most {MAX_RASTER_TICKS:,} "
                             f"broadcasts; these agents have {n_ticks:,} (lower --max-events or "
                             "--t-end, or choose --agents)")
    labels = _labels(res.graph, m)
    rows = int(trajectories) + int(raster)
    # the subplot grid's layout, then every trace at once without plotly's validation
    # (add_trace validated each of 200 agents' traces and 20,000 tick colours: 3.5 s of
    # a 200-agent answer); row r's axes are x{r}/y{r}
    tx_row, rs_row = (1, 2) if rows == 2 else ((1, None) if trajectories else (None, 1))

    def axes(row):
        return dict(xaxis="x" if row == 1 else f"x{row}", yaxis="y" if row == 1 else f"y{row}")

    traces = []
    if trajectories:
        for k, a in enumerate(agents):
            ts, xs = vertices[k]
            traces.append(scatter(x=ts, y=xs, mode="lines", name=f"agent {labels[a]}",
                                  legendgroup=f"a{a}", line=dict(color=agent_colour(a), width=1.4),
                                  hovertemplate=f"agent {labels[a]}<br>t=%{{x:.6g}}<br>"
                                                "x=%{y:.6g}<extra></extra>", **axes(tx_row)))
    if raster:
        ag = res.broadcast_agents[sel]
        tm = res.broadcast_times[sel]
        row_of = {a: r for r, a in enumerate(agents)}
        y = np.fromiter((row_of[int(a)] for a in ag), dtype=float, count=len(ag))
        colours = [agent_colour(int(a)) for a in ag]
        # SVG, not WebGL: a machine without a GPU (headless Chromium, many classroom PCs)
        # shows "WebGL is not supported" in place of a GL trace (issue 17, trap 5);
        # the dashboard thins the ticks to its budget (app.limits.response_budget.RASTER_TICKS)
        traces.append(scatter(
            x=tm, y=y, mode="markers", name="broadcasts", showlegend=False,
            marker=dict(symbol="line-ns-open", size=9, color=colours, line=dict(width=1.3)),
            customdata=np.asarray([labels[int(a)] for a in ag], dtype=object),
            hovertemplate="agent %{customdata}<br>broadcast at t=%{x:.9g}<extra></extra>",
            **axes(rs_row)))
    fig = figure(data=traces)
    fig.set_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                     row_heights=[0.55, 0.45] if rows == 2 else [1.0])
    if trajectories:
        fig.update_yaxes(title_text=_XI_T, row=tx_row, col=1)
    if raster:
        _shared_ticks(fig, res, sel, y, labels, rs_row)
        fig.update_yaxes(title_text="agent", tickmode="array", tickvals=list(range(len(agents))),
                         ticktext=[labels[a] for a in agents], autorange="reversed",
                         range=[len(agents) - 0.5, -0.5], showgrid=False, row=rs_row, col=1)
        if len(agents) > 40:
            fig.update_yaxes(tickvals=list(range(0, len(agents), max(1, len(agents) // 20))),
                             ticktext=[labels[agents[r]] for r in
                                       range(0, len(agents), max(1, len(agents) // 20))],
                             row=rs_row, col=1)
    fig.update_xaxes(title_text=_T, row=rows, col=1)
    fig.update_xaxes(range=[0.0, float(res.t_final)])
    if np.isfinite(res.T1):
        fig.add_vline(x=float(res.T1), line=dict(color="#52606d", dash="dash", width=1),
                      annotation_text="T1", annotation_position="top")
    if res.status == "zeno" and res.zeno_agent is not None and np.isfinite(res.zeno_time):
        fig.add_vline(x=float(res.zeno_time), line=dict(color="#e63946", dash="dot", width=1.5),
                      annotation_text=f"Zeno: agent {labels[res.zeno_agent]}, "
                                      f"t* ≈ {res.zeno_time:.6g}",
                      annotation_position="bottom right")
    head = plain(title) if title else (
        f"{res.rule.id}: {res.n_broadcasts:,} broadcasts, {res.status}"
        f"<br><sup>{plain(res.rule.source)}</sup>")
    if fixed_height:
        fig.update_layout(height=260 + 18 * len(agents) if raster else 420)
    fig.update_layout(template=TEMPLATE, title=dict(text=head),
                      legend=dict(orientation="v", yanchor="top", y=1.0, xanchor="left", x=1.01))
    return fig


def disagreement_figure(res, vertices):
    """``||x(t) - c 1||`` (``c = xi^T x(0)``) at ``t = 0``, every broadcast instant and
    ``t_final`` (exact there: the trajectories are linear between the ``vertices`` of
    :func:`consensus.distributed.replay.trajectory_vertices`), on a log axis with ``tol``
    and ``T1`` marked (its label inside the plot, clear of the subtitle). The dashboard's second panel of a per-agent run."""
    times = np.unique(np.concatenate([[0.0], res.broadcast_times, [float(res.t_final)]]))
    x = np.column_stack([np.interp(times, ts, xs) for ts, xs in vertices])
    dis = np.linalg.norm(x - res.reference, axis=1)
    fig = figure(data=[scatter(x=times, y=np.maximum(dis, 1e-300), mode="lines",
                               name="‖x − c1‖", line=dict(color="#1f77b4", width=1.5),
                               hovertemplate="t=%{x:.6g}<br>‖x − c1‖=%{y:.4g}<extra></extra>")])
    mark_level(fig, float(res.tol), f"tol = {res.tol:g}")
    if np.isfinite(res.T1):
        # inside the plot, left of the line: a converged run ends at T1, and the label
        # above the plot's top right corner sat on the subtitle's end (issue 17)
        fig.add_vline(x=float(res.T1), line=dict(color="#52606d", dash="dash", width=1),
                      annotation_text="T1", annotation_position="top left")
    span = log_range_of(fig)
    span = (min(span[0], float(res.tol)), max(span[1], float(res.tol))) if span else None
    fig.update_layout(template=TEMPLATE, title=dict(
        text="Disagreement ‖x − c1‖<br><sup>c = ξᵀx(0) (per-agent: no V)</sup>"),
        xaxis=dict(title="<i>t</i>", range=[0.0, float(res.t_final)]),
        yaxis=dict(title="‖x − c1‖", type="log", exponentformat="power",
                   **(log_ticks(*span) if span else {})), showlegend=False)
    return fig
