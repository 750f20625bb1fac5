"""One run on a figure: trajectories, V(t), inter-event intervals, the statistics table.

The house style every figure shares is here too (:data:`TEMPLATE`, the palettes,
the run labels); several runs on one figure are :mod:`consensus.drawing.compare_figures`,
sweeps :mod:`consensus.drawing.sweep_figures`.

Every builder is a pure function ``(result(s), ...) -> plotly.graph_objects.Figure``
with no Dash import and no global state, drawn in one clean, print-friendly
theme (:data:`TEMPLATE`): white background, thin axes, the colour-blind-safe
Okabe--Ito palette.

Trajectories are drawn through the recorded event states only: between two
triggering instants the state is exactly linear (eq. xs), so a polyline
through them *is* the trajectory; nothing is resampled.

>>> from consensus import example1, simulate, EXAMPLE1_X0
>>> res = simulate(example1(), "thm6", EXAMPLE1_X0, gamma=0.9)
>>> fig = trajectories_figure(res)
>>> [t.name for t in fig.data if t.name.startswith("agent")]
['agent 1', 'agent 2', 'agent 3', 'agent 4']
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from .text import plain
from .plotly_objects import bar, figure, scatter

__all__ = [
    "log_ticks", "log_range_of", "mark_level", "TEMPLATE", "PALETTE", "SCC_PALETTE", "agent_colour", "scc_colour",
    "trajectories_figure", "lyapunov_figure", "intervals_figure",
    "compare_label", "is_per_agent", "run_label", "statistics_table", "horizon_rows", "HORIZON_ROW",
    "empty_figure", "lyapunov_grid", "interval_histogram", "emptiest_corner",
]

#: Okabe--Ito, colour-blind safe; agents cycle through it.
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9",
           "#000000", "#F0E442")  # the pale yellow last: weak on white paper
#: Soft fills for strongly connected components (PF order; root SCC uses the last slot).
SCC_PALETTE = ("#8ecae6", "#ffb703", "#90be6d", "#f4a3c0", "#bdb2ff", "#ffd6a5",
               "#caffbf", "#a0c4ff")
ROOT_COLOUR = "#e63946"

# Axis labels in LaTeX-style math, in plotly's HTML subset (no MathJax, so static
# export needs no CDN): italic variables, upright digits and operators.
_T = "<i>t</i>"
_XI_T = "<i>x</i><sub><i>i</i></sub>(<i>t</i>)"
_V_T = "<i>V</i>(<i>t</i>)"
_GAP = "<i>t</i><sub><i>k</i>+1</sub> − <i>t</i><sub><i>k</i></sub>"
_DIS = "‖<i>x</i>(<i>t</i>) − <i>ν</i><b>1</b>‖"

_FONT = "Inter, 'Segoe UI', Helvetica, Arial, sans-serif"

TEMPLATE = go.layout.Template(
    layout=dict(
        font=dict(family=_FONT, size=14, color="#1f2933"),
        paper_bgcolor="white",
        plot_bgcolor="white",
        colorway=list(PALETTE),
        margin=dict(l=60, r=20, t=46, b=48),
        title=dict(x=0.01, xanchor="left", font=dict(size=16)),
        hovermode="closest",
        # the legend sits beside the plot, never over the title or an axis
        # (tests/browser/test_layout.py compares the rendered boxes)
        legend=dict(orientation="v", yanchor="top", y=1.0, xanchor="left", x=1.02,
                    bgcolor="rgba(255,255,255,0.85)", font=dict(size=13), tracegroupgap=2),
        # axis titles stand off their tick labels (sub- and superscripts included)
        xaxis=dict(showline=True, linecolor="#52606d", ticks="outside", tickcolor="#52606d",
                   gridcolor="#eef1f4", zeroline=False, mirror=False, automargin=True,
                   title=dict(standoff=8)),
        yaxis=dict(showline=True, linecolor="#52606d", ticks="outside", tickcolor="#52606d",
                   gridcolor="#eef1f4", zeroline=False, automargin=True, title=dict(standoff=10)),
    )
)


def agent_colour(i: int) -> str:
    """Colour of agent ``i`` (0-based) in every figure."""
    return PALETTE[i % len(PALETTE)]


def scc_colour(k: int) -> str:
    """Fill colour of the SCC with PF index ``k``."""
    return SCC_PALETTE[k % len(SCC_PALETTE)]


#: TEMPLATE as plotly JSON, made once (each figure gets it without plotly's validation).
_TEMPLATE_JSON = TEMPLATE.to_plotly_json()


def _base(title: str | None = None, data=None, **layout) -> go.Figure:
    """A figure in :data:`TEMPLATE` with ``data``: plotly validates traces added later
    (``add_trace``) whatever the figure, so the builders pass theirs here."""
    return figure(data=data, template=_TEMPLATE_JSON, title_text=title, **layout)


def empty_figure(message: str = "", title: str | None = None) -> go.Figure:
    """A blank figure carrying a centred message (used when there is nothing to plot)."""
    fig = _base(title)
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    if message:
        fig.add_annotation(text=message, x=0.5, y=0.5, xref="paper", yref="paper",
                           showarrow=False, font=dict(size=14, color="#7b8794"))
    return fig


def _short_theorem(res) -> str:
    """``Theorem 5`` / ``Corollary 3`` for the paper's rules, else the run's short label."""
    theorem = str(res.rule.theorem)
    return theorem if theorem.startswith(("Theorem", "Corollary")) else compare_label(res)


def _event_mask(res) -> np.ndarray:
    """Which recorded samples are triggering instants (all but a trailing final state)."""
    if res.is_continuous:
        return np.zeros(len(res.times), dtype=bool)
    mask = np.ones(len(res.times), dtype=bool)
    if len(res.times) and len(res.event_times) and res.times[-1] > res.event_times[-1]:
        mask[-1] = False
    return mask


# ---------------------------------------------------------------- (a) trajectories
def trajectories_figure(res, *, title: str | None = None, markers: bool = True,
                        show_consensus: bool = True, t_range=None) -> go.Figure:
    """State trajectories ``x_i(t)`` with trigger markers (the paper's Figures 2-3).

    Parameters
    ----------
    res : SimulationResult
    title : str, optional
        Defaults to "States x_i(t)".
    markers : bool
        Mark each agent's state at every triggering instant, and add a rug of
        the triggering instants along the bottom of the plot.
    show_consensus : bool
        Dotted line at the predicted agreement value ``nu = xi^T x(0)``.
    t_range : (float, float), optional
        Shared time-axis range (defaults to ``[0, t_final]``).
    """
    labels = [plain(res.graph.labels[i]) for i in res.recorded_agents]
    t = np.asarray(res.times)
    mask = _event_mask(res)
    # one trace per agent: the polyline through the event states, marked at the events
    # (a zero-size marker at a trailing final state), so the browser draws half the traces
    sizes = np.where(mask, 5, 0)
    show = markers and mask.any()
    traces = []
    for j, lab in enumerate(labels):
        col = agent_colour(int(res.recorded_agents[j]))
        traces.append(scatter(
            x=t, y=res.states[:, j], mode="lines+markers" if show else "lines", name=f"agent {lab}",
            line=dict(color=col, width=2), legendgroup=lab,
            marker=dict(color=col, size=sizes, symbol="circle-open", line=dict(width=1.2)) if show else None,
            hovertemplate=f"t = %{{x:.4f}}<br>agent {lab}<br>x = %{{y:.4f}}<extra></extra>",
        ))
    rug = markers and not res.is_continuous and len(res.event_times)
    if rug:
        ev = np.asarray(res.event_times)
        traces.append(scatter(
            x=ev, y=np.zeros(len(ev)), mode="markers", name="events <i>t</i><sub><i>k</i></sub>",
            marker=dict(symbol="line-ns-open", size=9, color="#52606d", line=dict(width=1)),
            yaxis="y2", hovertemplate="t<sub>k</sub> = %{x:.4f}<extra></extra>",
        ))
    # the layout in one dict: plotly's update_* and add_hline validate every key (about
    # half of a γ change's figure time on Example 1), these are our own fixed names
    layout = dict(xaxis=dict(title=dict(text=_T),
                             range=list(t_range) if t_range else [0, float(res.t_final)]),
                  yaxis=dict(title=dict(text=_XI_T)))
    if rug:
        layout["yaxis2"] = dict(overlaying="y", range=[0, 1], visible=False, fixedrange=True)
    if show_consensus and np.isfinite(res.consensus_value):
        nu = float(res.consensus_value)
        layout["shapes"] = [dict(type="line", xref="x domain", x0=0, x1=1, yref="y", y0=nu, y1=nu,
                                 line=dict(color="#7b8794", dash="dot", width=1))]
        layout["annotations"] = [dict(text=f"ν = {nu:.4f}", xref="x domain", x=1, xanchor="right",
                                      yref="y", y=nu, yanchor="bottom", showarrow=False,
                                      font=dict(size=11))]
    return _base(title or f"States {_XI_T}", data=traces, **layout)


# ---------------------------------------------------------------- legend placement
def plain_html(text: str) -> str:
    """``text`` without plotly's HTML tags (what the reader sees, to measure it)."""
    import re

    return re.sub(r"<[^>]+>", "", str(text))


def emptiest_corner(fig: go.Figure, *, log_y: bool = False, axes_px=(230, 230)) -> dict:
    """Legend position inside the axes, in the corner its traces leave emptiest.

    Like matplotlib's ``loc="best"``: the legend's box is estimated from its entries
    (13 px type: 40 px of symbol plus 7.5 px per character of the longest name, 20 px
    per entry) on axes of ``axes_px`` (the smallest the dashboard draws), and the
    corner whose box holds the fewest points of the traces (in axes fractions;
    ``log_y`` for a log y-axis) wins; ties go to top right, top left, bottom left,
    bottom right. Inside the axes the legend can't cover the title or an axis label.

    Returns
    -------
    dict
        ``layout.legend`` keys: ``x``, ``y``, ``xanchor``, ``yanchor``.
    """
    xs, ys = [], []
    for tr in fig.data:
        if tr.x is None or tr.y is None or tr.showlegend is False:
            continue
        x = np.asarray(tr.x, dtype=float)
        y = np.asarray(tr.y, dtype=float)
        if log_y:
            with np.errstate(divide="ignore", invalid="ignore"):
                y = np.log10(y)
        ok = np.isfinite(x) & np.isfinite(y)
        xs.append(x[ok])
        ys.append(y[ok])
    names = [plain_html(tr.name) for tr in fig.data if tr.showlegend is not False and tr.name]
    corners = (("right", "top"), ("left", "top"), ("left", "bottom"), ("right", "bottom"))
    if not xs or not sum(len(x) for x in xs):
        xa, ya = corners[0]
    else:
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        xr = fig.layout.xaxis.range
        x0, x1 = (xr[0], xr[1]) if xr else (x.min(), x.max())
        u = (x - x0) / ((x1 - x0) or 1.0)
        v = (y - y.min()) / ((y.max() - y.min()) or 1.0)
        longest = max((len(n) for n in names), default=4)
        w = min(0.95, (40 + 7.5 * longest) / axes_px[0])
        h = min(0.9, (8 + 20 * max(1, len(names))) / axes_px[1])
        def count(c):
            inx = u >= 1 - w if c[0] == "right" else u <= w
            iny = v >= 1 - h if c[1] == "top" else v <= h
            return int(np.count_nonzero(inx & iny & (u >= 0) & (u <= 1)))
        xa, ya = min(corners, key=count)
    return dict(x=0.98 if xa == "right" else 0.02, xanchor=xa,
                y=0.98 if ya == "top" else 0.02, yanchor=ya)


# ---------------------------------------------------------------- (b) Lyapunov
def lyapunov_grid(res, n: int = 600) -> np.ndarray:
    """Times at which ``V(t)`` is evaluated: every event plus a uniform grid.

    ``V`` is quadratic between events, so the grid only smooths the curve;
    every event value is included exactly.
    """
    if res.is_continuous:
        return np.asarray(res.times)
    grid = np.linspace(0.0, float(res.t_final), n)
    return np.union1d(np.asarray(res.times), grid)


def lyapunov_figure(res, rate: float | None = None, *, title: str | None = None,
                    t_range=None) -> go.Figure:
    """``V(t)`` per SCC on a log scale, with the guaranteed bound where one exists.

    Parameters
    ----------
    res : SimulationResult
    rate : float, optional
        Decay rate of the bound ``V(t) <= V(0) exp(-rate t)`` on the root SCC
        (:func:`consensus.analysis.bounds.lyapunov_rate`); drawn dashed when given.
    """
    d = res.graph.diagnostics
    if not d.has_spanning_tree:
        return empty_figure("V(t) is undefined: the graph has no spanning tree",
                            title or f"Lyapunov {_V_T}")
    t = lyapunov_grid(res)
    V = res.lyapunov(t)
    K = V.shape[1]
    root = d.root_sccs[-1]
    floor = None
    traces = []
    for k in range(K):
        v = V[:, k]
        pos = v > 0
        if not pos.any():
            continue
        lo = float(v[pos].min())
        floor = lo if floor is None else min(floor, lo)
        agents = ", ".join(plain(res.graph.labels[i]) for i in d.sccs[k])
        # short legend names (the legend sits inside small axes); the members are in the hover
        if K == 1:
            name = "V(t)"
        else:
            name = f"V<sub>{k + 1}</sub>{' (root)' if k == root else ''}"
        scc = f"SCC {k + 1} {{{agents}}}" if K > 1 else ""
        traces.append(scatter(
            x=t[pos], y=v[pos], mode="lines", name=name,
            line=dict(width=2.2, color=PALETTE[k % len(PALETTE)]),
            hovertemplate="t = %{x:.4f}<br>V = %{y:.3e}<extra>" + scc + "</extra>",
        ))
    if rate is not None and np.isfinite(rate) and rate > 0:
        v0 = float(V[0, root])
        if v0 > 0:
            tb = np.linspace(0.0, float(res.t_final), 200)
            vb = v0 * np.exp(-rate * tb)
            if floor is not None:
                keep = vb >= floor * 1e-2
                tb, vb = tb[keep], vb[keep]
            traces.append(scatter(
                x=tb, y=vb, mode="lines", name=f"<i>V</i>(0) e<sup>−{rate:.2g}<i>t</i></sup>",
                line=dict(color="#52606d", dash="dash", width=1.5),
                hovertemplate=(f"guaranteed bound V(0) e<sup>−{rate:.6g} t</sup><br>"
                               "t = %{x:.4f}<br>bound = %{y:.3e}<extra></extra>"),
            ))
    fig = _base(title or f"Lyapunov {_V_T}", data=traces,
                xaxis=dict(title=dict(text=_T),
                           range=list(t_range) if t_range else [0, float(res.t_final)]))
    # inside the axes (clear of the title and the axis labels), in the corner the curves
    # leave emptiest; the layout set directly (plotly's update_* validate every key)
    span = log_range_of(fig)
    fig.layout.legend = dict(**emptiest_corner(fig, log_y=True), bgcolor="rgba(255,255,255,0.6)")
    fig.layout.yaxis = dict(type="log", title=dict(text=_V_T, standoff=20), exponentformat="power",
                            automargin=True, **(log_ticks(*span) if span else {}))
    return fig


_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _pow10_text(mantissa: int, exp: int) -> str:
    if -1 <= exp <= 2:                       # 0.1 ... 500: plain numbers read best
        v = mantissa * 10.0 ** exp
        return f"{v:g}"
    power = f"10{str(exp).translate(_SUP)}"
    return power if mantissa == 1 else f"{mantissa}·{power}"


def log_ticks(lo, hi, most: int = 7) -> dict:
    """Ticks of a log axis over ``[lo, hi]`` (data values > 0): powers of ten written as
    10⁻⁴ (not plotly's "100μ"), with 2 and 5 (or every digit) added when the range spans
    less than a decade or two, so that there are always labels and never two on one spot
    (issue 17, trap 4: "1" over "9", minor labels "9 8 7 … 2" without an exponent).

    >>> log_ticks(1e-5, 3.0)["ticktext"]
    ['10⁻⁵', '10⁻⁴', '10⁻³', '10⁻²', '0.1', '1']
    >>> log_ticks(0.93, 0.99)["ticktext"]
    ['0.94', '0.96', '0.98']
    >>> log_ticks(0.35, 0.9)["ticktext"]
    ['0.4', '0.5', '0.6', '0.7', '0.8', '0.9']
    """
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
        return {}
    e0, e1 = int(np.floor(np.log10(lo) + 1e-12)), int(np.ceil(np.log10(hi) - 1e-12))
    for mantissas in ((1,), (1, 2, 5), tuple(range(1, 10))):
        vals = [(m, e) for e in range(e0, e1 + 1) for m in mantissas
                if lo * (1 - 1e-9) <= m * 10.0 ** e <= hi * (1 + 1e-9)]
        if len(vals) >= 3 or mantissas[-1] == 9:
            break
    if len(vals) < 2:                        # inside one digit: evenly spaced, 3 digits
        unit = 10.0 ** e0
        for step in (0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001):
            k = np.arange(np.ceil(lo / (step * unit) - 1e-9), np.floor(hi / (step * unit) + 1e-9) + 1)
            if len(k) >= 3:
                break
        ticks = [float(f"{v:.12g}") for v in k * step * unit][:max(2, most)]
        return {"tickmode": "array", "tickvals": ticks, "ticktext": [f"{v:.3g}" for v in ticks]} \
            if len(ticks) >= 2 else {}
    step = max(1, int(np.ceil(len(vals) / most)))
    vals = vals[::step]
    return {"tickmode": "array", "tickvals": [m * 10.0 ** e for m, e in vals],
            "ticktext": [_pow10_text(m, e) for m, e in vals]}


def log_range_of(fig, axis: str = "y") -> tuple[float, float] | None:
    """``(lo, hi)`` of the positive finite values the traces of ``fig`` draw on ``axis``."""
    vals = [np.asarray(getattr(t, axis), dtype=float) for t in fig.data
            if getattr(t, axis, None) is not None and len(getattr(t, axis)) > 0]
    vals = [v[np.isfinite(v) & (v > 0)] for v in vals]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    return float(min(v.min() for v in vals)), float(max(v.max() for v in vals))


def mark_level(fig, y: float, text: str, *, log_y: bool = True, colour: str = "#7b8794",
               **axes) -> None:
    """A dotted horizontal reference line at ``y`` with its label on the line.

    plotly's ``add_hline(annotation_text=...)`` puts the label at ``y`` in *log10 units*
    on a log axis (the "tol" of 1e-4 appeared near 0.7): the label is placed here at
    ``log10(y)``."""
    fig.add_hline(y=y, line=dict(color=colour, dash="dot", width=1), **axes)
    yref = axes.get("yref", "y")
    fig.add_annotation(text=text, x=0.0, xref="x domain" if yref == "y" else
                       f"{axes.get('xref', 'x')} domain", xanchor="left",
                       y=float(np.log10(y)) if log_y else y, yref=yref, yanchor="bottom",
                       showarrow=False, font=dict(color=colour, size=11), name="level")


# ---------------------------------------------------------------- (c) intervals
def interval_histogram(gaps, max_bins: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Bin edges and counts of the inter-event intervals, drawn as bars.

    Equal intervals (Theorem 9's periodic sampling, or any run whose intervals agree
    to 1e-9 relative) get one bar of width 10% of the interval centred on it: plotly's
    own histogram of a constant column draws nothing visible.

    >>> edges, counts = interval_histogram([0.1, 0.1, 0.1])
    >>> counts.tolist(), [round(float(e), 3) for e in edges]
    ([3], [0.095, 0.105])
    >>> edges, counts = interval_histogram([1.0, 2.0, 2.0, 3.0], max_bins=2)
    >>> counts.tolist()
    [1, 3]
    """
    g = np.asarray(gaps, dtype=float)
    lo, hi = float(g.min()), float(g.max())
    if hi - lo <= 1e-9 * max(abs(hi), 1e-300):
        half = 0.05 * abs(hi) if hi != 0 else 0.5
        return np.array([lo - half, hi + half]), np.array([len(g)])
    bins = int(min(max_bins, max(5, len(g) // 3)))
    counts, edges = np.histogram(g, bins=min(bins, max_bins), range=(lo, hi))
    return edges, counts


def intervals_figure(res, tau0: float | None = None, *, title: str | None = None,
                     t_range=None) -> go.Figure:
    """Inter-event intervals ``t_{k+1} - t_k`` against ``t_k``, plus their histogram.

    Parameters
    ----------
    res : SimulationResult
    tau0 : float, optional
        Zeno lower bound of Theorem 2 (eq. tau0), drawn as a horizontal line.
    """
    title = title or "Inter-event intervals"
    if res.is_continuous:
        return empty_figure("continuous control: no triggering instants", title)
    ev = np.asarray(res.event_times)
    if len(ev) < 2:
        return empty_figure("fewer than two triggering instants", title)
    gaps = np.diff(ev)
    # two x-axes side by side on one y-axis, laid out directly (make_subplots costs ~15 ms)
    t_rng = list(t_range) if t_range else [0, float(res.t_final)]
    edges, counts = interval_histogram(gaps)
    top = float(max(gaps.max(), tau0 or 0.0, edges[-1]))
    traces = [
        scatter(x=ev[:-1], y=gaps, mode="lines+markers", name=_GAP,
                line=dict(color=PALETTE[0], width=1, shape="hv"),
                marker=dict(size=5, color=PALETTE[0]),
                hovertemplate="t<sub>k</sub> = %{x:.4f}<br>interval = %{y:.4f}<extra></extra>"),
        bar(y=0.5 * (edges[:-1] + edges[1:]), x=counts, width=np.diff(edges), orientation="h",
            name="histogram", marker=dict(color=PALETTE[5], line=dict(color="white", width=0.5)),
            xaxis="x2", customdata=np.column_stack([edges[:-1], edges[1:]]),
            hovertemplate="interval ∈ [%{customdata[0]:.4g}, %{customdata[1]:.4g})<br>"
                          "count = %{x}<extra></extra>"),
    ]
    fig = _base(title, data=traces, bargap=0.05, showlegend=False,
                xaxis=dict(domain=[0.0, 0.71], title=dict(text=_T), range=t_rng),
                xaxis2=dict(domain=[0.73, 1.0], anchor="y", title=dict(text="count"),
                            showgrid=False, rangemode="tozero"),
                # headroom above the largest interval: equal intervals (Theorem 9) do not
                # sit on the top border
                yaxis=dict(title=dict(text=_GAP), range=[0.0, 1.15 * top]))
    if tau0 is not None and np.isfinite(tau0) and tau0 > 0:
        fig.update_layout(shapes=[dict(type="line", xref="paper", x0=0, x1=1, yref="y",
                                       y0=tau0, y1=tau0,
                                       line=dict(color=ROOT_COLOUR, dash="dash", width=1.5))])
        fig.add_annotation(text=f"<i>τ</i><sub>0</sub> = {tau0:.4f}", x=0.0, y=tau0, xref="x",
                           yref="y", xanchor="left", yanchor="bottom", showarrow=False,
                           font=dict(color=ROOT_COLOUR, size=11))
    return fig


# ---------------------------------------------------------------- (d) statistics
def _fmt(v, digits=4):
    if v is None:
        return "/"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if not np.isfinite(v):
        return "/"
    return f"{v:.{digits}f}"


#: The statistics' names of the two counts of a centralised run (issue 17, trap 2).
INSTANTS = "instants (t = 0 included)"
EVENTS_AFTER_0 = "events after t = 0"


#: The statistics' row that shows the decision horizon (issue 24).
HORIZON_ROW = "decision horizon"


def statistics_table(res) -> pd.DataFrame:
    """The statistics of one run as a two-column table (quantity, value)."""
    m = res.metrics
    cont = res.is_continuous
    rows = [
        ("status", res.status),
        # one count convention on every panel (issue 17, trap 2), named where it is shown:
        # the triggering instants to T1 with t_0 = 0 (the paper's and the CLI's n_events,
        # the event stepper's "of N"), and the events that fired after t = 0
        (INSTANTS, "/" if cont else str(m.n_events)),
        (EVENTS_AFTER_0, "/" if cont else str(max(0, m.n_events - 1))),
        ("min interval", _fmt(m.min_interval)),
        ("mean interval", _fmt(m.mean_interval)),
        ("max interval", _fmt(m.max_interval)),
        ("T1", _fmt(m.T1)),
        ("consensus value ν", _fmt(m.consensus_value)),
        ("arithmetic", arithmetic_note(res)),
    ]
    if res.status in ("zeno", "overflow", "settled"):
        rows.append(("why it stopped", res.message))
    rows += horizon_rows(res)
    return pd.DataFrame(rows, columns=["quantity", "value"])


def horizon_rows(res) -> list:
    """The statistics' decision-horizon rows (issue 24), the CLI's words: "decided to T1",
    or "decided to instant k of N; beyond, ..." and what helps when that is before T1.
    None where it was not measured (the round-off check off, continuous control)."""
    summary = getattr(res, "horizon_summary", lambda: "")()
    if not summary:
        return []
    rows = [(HORIZON_ROW, summary)]
    advice = res.horizon_advice()
    if advice:
        rows.append(("what may decide it", advice))
    return rows


def run_label(res) -> str:
    """A result's name in legends and tables: its rule id, plus the oracle's digits."""
    digits = res.extras.get("digits")
    if digits and (res.extras.get("precision") or {}).get("escalated"):
        # handed to the oracle by the round-off check, not asked for (issue 24)
        return f"{res.rule.id} (oracle, {digits} digits)"
    return f"{res.rule.id} @{digits} digits" if digits else res.rule.id


def arithmetic_note(res) -> str:
    """How exact the run is: float64 in deviation coordinates, or the mpmath oracle's digits."""
    if res.is_continuous:
        return "float64 · expm"
    digits = res.extras.get("digits")
    if digits:
        return f"mpmath · {digits} digits"
    return "float64 · exact (x − ν1)"


# ---------------------------------------------------------------- compare
def is_per_agent(res) -> bool:
    """Whether ``res`` is a per-agent run (:class:`consensus.distributed.engine.DistributedResult`)."""
    return getattr(res.rule, "mode", None) == "distributed"


def compare_label(res) -> str:
    """A compared run's name in the Compare figure: ``seyboth (per-agent)`` for a per-agent
    rule, :func:`run_label` for the paper's (centralised) rules."""
    return f"{res.rule.id} (per-agent)" if is_per_agent(res) else run_label(res)


