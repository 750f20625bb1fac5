"""Sweeps on a figure: a centralised rule over gamma, a per-agent rule over one parameter.

:func:`sweep_figure` draws a gamma sweep (minimum interval, events and T1 against
gamma, the paper's Tables 1-3 beside it when given); :func:`parameter_sweep_figure`
the same for a per-agent rule's parameter (sigma, c0, c1, alpha, ...).
"""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .figures import PALETTE, ROOT_COLOUR, TEMPLATE
from .plotly_objects import scatter
from .text import plain

__all__ = ["sweep_figure", "parameter_sweep_figure", "PARAMETER_SYMBOLS"]


# ---------------------------------------------------------------- sweep
def sweep_figure(df: pd.DataFrame, *, title: str | None = None, paper: pd.DataFrame | None = None,
                 paper_label: str = "paper") -> go.Figure:
    """Events, minimum interval vs ``tau0``, and ``T1`` against ``gamma`` (Tables 1-3).

    Parameters
    ----------
    df : DataFrame
        Columns ``gamma, tau0, min_interval, n_events, T1`` (as returned by
        :func:`consensus.analysis.experiments.gamma_sweep`).
    paper : DataFrame, optional
        Published values with the same columns, drawn as open markers.
    paper_label : str
        The markers' legend entry (say which table they are).

    Notes
    -----
    The legend is one row at the very bottom of the figure (anchored to the
    figure, not to the plots), below the γ axis titles, in a bottom margin
    that holds two legend rows; the title and the panel titles are above the
    plots. So the legend never covers a title or an axis
    (``tests/browser/test_sweep_browser.py`` compares their rendered boxes).
    """
    fig = make_subplots(rows=1, cols=3, subplot_titles=(
        "number of events", "minimum interval vs <i>τ</i><sub>0</sub>", "<i>T</i><sub>1</sub>"),
        horizontal_spacing=0.08)
    legend_font = 12
    fig.update_layout(template=TEMPLATE, title_text=title or "γ sweep",
                      margin=dict(t=70, b=58 + 2 * (legend_font + 12)),
                      legend=dict(orientation="h", yref="container", y=0.0, yanchor="bottom",
                                  xanchor="center", x=0.5, font=dict(size=legend_font),
                                  bgcolor="rgba(0,0,0,0)"))
    if df is None or len(df) == 0:
        return fig
    df = df.sort_values("gamma")
    g = df["gamma"]
    line = dict(width=2)
    fig.add_trace(scatter(x=g, y=df["n_events"], mode="lines+markers", name="events",
                          line=dict(color=PALETTE[0], **line)), row=1, col=1)
    fig.add_trace(scatter(x=g, y=df["min_interval"], mode="lines+markers", name="min interval",
                          line=dict(color=PALETTE[1], **line)), row=1, col=2)
    if "tau0" in df and df["tau0"].notna().any():
        fig.add_trace(scatter(x=g, y=df["tau0"], mode="lines+markers", name="<i>τ</i><sub>0</sub> (Thm 2)",
                              line=dict(color=ROOT_COLOUR, dash="dash", width=1.5)), row=1, col=2)
    fig.add_trace(scatter(x=g, y=df["T1"], mode="lines+markers", name="T1",
                          line=dict(color=PALETTE[2], **line)), row=1, col=3)
    if not pd.to_numeric(df["T1"], errors="coerce").notna().any():
        # no run reached tol before t_end: an empty panel says why (a 40-agent ring at
        # t_end 50, seen in the gallery, docs/GALLERY.md)
        fig.add_annotation(text="no run reached tol<br>before t_end", xref="x3 domain",
                           yref="y3 domain", x=0.5, y=0.5, showarrow=False,
                           font=dict(color="#52606d"), name="no-T1")
    if paper is not None and len(paper):
        for col, key in ((1, "n_events"), (2, "min_interval"), (3, "T1")):
            fig.add_trace(scatter(x=paper["gamma"], y=paper[key], mode="markers",
                                  name=paper_label, legendgroup="paper", showlegend=(col == 1),
                                  marker=dict(symbol="diamond-open", size=9, color="#52606d")),
                          row=1, col=col)
    for c in (1, 2, 3):
        fig.update_xaxes(title_text="<i>γ</i>", title_standoff=6, row=1, col=c)
    fig.update_annotations(font_size=12)
    return fig


#: How the per-agent sweep's axis names a parameter (plotly's HTML subset).
PARAMETER_SYMBOLS = {"sigma": "<i>σ</i>", "c0": "<i>c</i><sub>0</sub>", "c1": "<i>c</i><sub>1</sub>",
                     "alpha": "<i>α</i>", "beta": "<i>β</i>", "theta": "<i>θ</i>",
                     "period": "period <i>h</i>"}


def parameter_sweep_figure(df: pd.DataFrame, parameter: str, *,
                           title: str | None = None) -> go.Figure:
    """Mean broadcasts to ``T1`` and mean ``T1`` against one parameter of a per-agent rule.

    Parameters
    ----------
    df : DataFrame
        Columns ``parameter, broadcasts, T1, reached`` (as returned by
        :func:`consensus.analysis.parameter_sweep.parameter_sweep`).
    parameter : str
        The swept parameter (the x axis).

    Notes
    -----
    Both means are over the runs that reached ``T1``; a third panel shows the
    fraction of runs that did, when it is below 1 for some value (so that a
    mean over few runs is read as such). The legend sits at the bottom, as in
    :func:`sweep_figure`.
    """
    partial = df is not None and len(df) and bool((df["reached"] < 1).any())
    titles = ["broadcasts to <i>T</i><sub>1</sub> (mean)", "<i>T</i><sub>1</sub> (mean)"]
    if partial:
        titles.append("runs that reached <i>T</i><sub>1</sub>")
    fig = make_subplots(rows=1, cols=len(titles), subplot_titles=titles, horizontal_spacing=0.08)
    legend_font = 12
    fig.update_layout(template=TEMPLATE, title_text=title or f"{plain(parameter)} sweep",
                      margin=dict(t=70, b=58 + 2 * (legend_font + 12)),
                      legend=dict(orientation="h", yref="container", y=0.0, yanchor="bottom",
                                  xanchor="center", x=0.5, font=dict(size=legend_font),
                                  bgcolor="rgba(0,0,0,0)"))
    symbol = PARAMETER_SYMBOLS.get(parameter, plain(parameter))
    for c in range(1, len(titles) + 1):
        fig.update_xaxes(title_text=symbol, title_standoff=6, row=1, col=c)
    fig.update_annotations(font_size=12)
    if df is None or len(df) == 0:
        return fig
    df = df.sort_values(parameter)
    x = df[parameter]
    traces = [("broadcasts", "broadcasts", PALETTE[0]), ("T1", "T1", PALETTE[2])]
    if partial:
        traces.append(("reached", "reached T1", PALETTE[1]))
    for col, (key, name, colour) in enumerate(traces, start=1):
        fig.add_trace(scatter(x=x, y=df[key], mode="lines+markers", name=name,
                              line=dict(color=colour, width=2)), row=1, col=col)
    if partial:
        fig.update_yaxes(range=[0, 1.05], row=1, col=3)
    return fig
