"""Export & share: figures (PNG/SVG/PDF/HTML), data, tables, the graph, and scenarios.

The pure helpers (``figure_file``, ``events_file``, ``table_file``, ``booktabs``,
``restore_values``; the scenarios' own in :mod:`app.compute.scenarios`) take plain
values and return ``dcc.send_*`` dicts or plain values, so the unit tests call
them (and the raw callbacks) directly. Static rendering goes through
:func:`consensus.readwrite.export.figure_bytes` (kaleido + the system Chromium, offline).

Scenarios come from untrusted URLs and files: :mod:`app.compute.scenarios` decodes
them within the dashboard's caps.
"""

from __future__ import annotations

import re
import time
from types import MappingProxyType

import numpy as np
import pandas as pd
from dash import Input, Output, Patch, State, ctx, dcc, no_update

from consensus import RULES, ConsensusError, ParameterError
from consensus.drawing import compare_figures
from consensus.readwrite.io import dumps_graph
from consensus.network.presets import PRESETS, preset
from consensus.readwrite.scenario import Scenario

from .. import ids
from ..limits.response_budget import (COMPARE_AGENTS, COMPARE_TRACE_POINTS, EXPORT_MARKERS, EXPORT_POINTS,
                                      cap_figure)
from ..components.export import DEFAULT_NAME, DEFAULT_SIZE, FIGURE_CHOICES, FIGURE_FORMATS
from ..compute.simulation import (COMPARE_WALL_TIME, CONTINUOUS_INLINE_AGENTS, MAX_EVENTS, check_size,
                                  make_x0, parse_a, parse_gamma, parse_positive, run_simulation,
                                  simulation_outputs)
from ..compute.scenarios import (is_scenario_query, same_graph, scenario_from_query, scenario_from_state,
                                 scenario_from_upload, scenario_graph, scenario_summary, share_url)
from ..compute.distributed import (PARAMETERS, distributed_outputs, is_distributed, parse_parameters,
                                   run_distributed)
from ..compute.stats_view import exported
from ..limits.field_ranges import number_between, whole_number
from ..messages import describe, error, ok
from ..components.rule_options import applicability
from ..state import graph_from_store, graph_to_store, paper_x0
from ..limits.validation import callback

__all__ = ["register", "safe_stem", "figure_size", "current_figure", "composite_figure",
           "figure_file", "events_file", "table_file", "graph_file", "booktabs", "image_options",
           "restore_values", "PLOTS", "GRAPH_SUFFIXES", "BUSY_TEXT"]

#: The figure settings' ranges (:func:`figure_size`).
MIN_PIXELS, MAX_PIXELS = 100, 4000
MIN_SCALE, MAX_SCALE = 0.5, 5.0
#: Kind -> the dcc.Graph it is shown in (the composite figure is built on demand).
PLOTS = MappingProxyType({"traj": ids.FIG_TRAJ, "lyap": ids.FIG_LYAP, "int": ids.FIG_INT,
         "compare": ids.FIG_COMPARE, "sweep": ids.FIG_SWEEP})
_KINDS = tuple(k for k, _ in FIGURE_CHOICES)
#: Shown beside the Download button while a figure renders (Dash's ``running``).
BUSY_TEXT = "rendering the figure… (PNG, SVG and PDF take a few seconds)"
_MIME = MappingProxyType({"png": "image/png", "svg": "image/svg+xml", "pdf": "application/pdf", "html": "text/html"})


# ------------------------------------------------------------------ settings
def safe_stem(name) -> str:
    """A file-name stem from the user's text: letters, digits, ``._-`` only."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", str(name or "").strip()).strip("-.")
    return stem[:80] or DEFAULT_NAME


def figure_size(width, height, scale) -> tuple[int, int, float]:
    """(width, height, scale) as typed, checked; a ``ParameterError`` names the field and its range.

    Width and height are whole numbers of pixels from :data:`MIN_PIXELS` to
    :data:`MAX_PIXELS`, the PNG scale a number from :data:`MIN_SCALE` to
    :data:`MAX_SCALE`; nothing is rounded or clipped.
    """
    return (whole_number("width (px)", width, MIN_PIXELS, MAX_PIXELS),
            whole_number("height (px)", height, MIN_PIXELS, MAX_PIXELS),
            number_between("PNG scale", scale, MIN_SCALE, MAX_SCALE))


def image_options(fmt, width, height, scale, name, kind) -> dict:
    """The modebar camera button's ``toImageButtonOptions`` for one plot."""
    try:
        w, h, s = figure_size(width, height, scale)
    except ParameterError:
        (w, h), s = DEFAULT_SIZE, 2.0
    cam = fmt if fmt in ("png", "svg") else "svg"   # the camera cannot write PDF or HTML
    return {"format": cam, "filename": f"{safe_stem(name)}-{kind}", "width": w, "height": h,
            "scale": s if cam == "png" else 1}


def _config(opts: dict) -> dict:
    """Every plot's config (:func:`app.components.plots.graph_config`: toolbar on hover,
    few buttons) with the camera's options. It once replaced that config with one
    without ``displayModeBar``: the toolbar was always shown, over the titles (issue 17)."""
    from ..components.plots import graph_config

    return {**graph_config(), "toImageButtonOptions": opts}


# ------------------------------------------------------------------ figures
def current_figure(kind: str, fig_json, store=None, rule_id=None, x0=None, gamma=None, a=None,
                   t_end=None, tol=None, rules=None, mode=None, job=None, values=None):
    """The plot ``kind`` rebuilt on the server from the inputs it was drawn from.

    The browser's copy (``fig_json``) only says whether the plot is showing
    anything; it is never rendered. Rendering a client-supplied figure in the
    server's Chromium would let a crafted request read local files or reach
    internal addresses (``layout.images`` sources, tile layers, ...).
    ``values`` are the per-agent parameter row's fields (``name -> text``), used by a
    per-agent rule in the Simulate plots and in the comparison, as on the page.
    """
    if not fig_json or not fig_json.get("data"):
        what = {"compare": "run the comparison", "sweep": "run a γ sweep"}.get(kind, "run a simulation")
        raise ParameterError(f"export: the {kind} plot is empty: {what} first")
    if kind in ("traj", "lyap", "int"):
        graph = graph_from_store(store)
        if is_distributed(rule_id):
            res = run_distributed(graph, rule_id, values, x0, t_end, tol)
            return distributed_outputs(res, EXPORT_POINTS, EXPORT_MARKERS)[kind]
        res = run_simulation(graph, rule_id, gamma, a, x0, t_end, tol)
        return simulation_outputs(res, EXPORT_POINTS, EXPORT_MARKERS)[kind]
    if kind == "compare":
        from .compare import compare_runs, per_agent_parameters

        graph = check_size(graph_from_store(store))
        per_agent_parameters(graph, rules, values)       # a bad value: named, before any run
        results, _ = compare_runs(graph, rules, gamma, x0, t_end, tol, values=values)
        return cap_figure(compare_figures.compare_figure(results, mode=mode if mode in ("grid", "overlay") else "grid",
                                           max_agents=COMPARE_AGENTS),
                          EXPORT_POINTS, EXPORT_MARKERS, floor=COMPARE_TRACE_POINTS)
    from .sweep import job_figure, sweep_title

    if not isinstance(job, dict) or not job.get("rows"):
        raise ParameterError("export: the sweep plot is empty: run a γ sweep first")
    try:
        return job_figure(job, sweep_title(job, runs=False))
    except (TypeError, ValueError, KeyError):
        raise ParameterError("export: the sweep's stored results are malformed") from None


def composite_figure(store, rules, x0, gamma, a, mode, t_end, tol):
    """The paper-style comparison of the Compare tab's rules (common time axis)."""
    from consensus.drawing.composer import compose_figure

    graph = graph_from_store(store)
    why = applicability(graph.diagnostics, gamma or 0.9)
    use = [r for r in rules or [] if r in RULES and why.get(r) is None]
    if not use:
        raise ParameterError("export: tick at least one applicable rule in the Compare tab")
    # one request's budget, shared by the rules (each runs twice: to T1, then to the common horizon)
    mode = mode if mode in ("grid", "overlay") else "grid"
    agents = None
    if mode == "grid" and graph.n_agents > COMPARE_AGENTS:     # at most 24 agents per panel
        keep = np.unique(np.linspace(0, graph.n_agents - 1, COMPARE_AGENTS).round().astype(int))
        agents = [graph.labels[i] for i in keep]
    kwargs = dict(gamma=parse_gamma(gamma), a=parse_a(a), mode=mode, agents=agents,
                  t_end=parse_positive("t_end", t_end), tol=parse_positive("tol", tol),
                  max_events=MAX_EVENTS, max_wall_time=COMPARE_WALL_TIME / (2 * len(use)))
    graph = check_size(graph)
    if any(RULES[r].mode == "continuous" for r in use) and graph.n_agents > CONTINUOUS_INLINE_AGENTS:
        from ..limits.isolate import run_with_deadline     # the continuous solver ignores the budget

        fig = run_with_deadline(compose_figure, "compare", graph, use, x0, timeout=COMPARE_WALL_TIME,
                                what="export: the composite figure", **kwargs)
    else:
        fig = compose_figure("compare", graph, use, x0, **kwargs)
    return cap_figure(fig, EXPORT_POINTS, EXPORT_MARKERS)


def figure_file(fig, fmt: str, width, height, scale, name: str, kind: str) -> dict:
    """``dcc.Download`` data for ``fig`` rendered as ``fmt`` (raises ``ConsensusError``)."""
    from consensus.readwrite.export import figure_bytes

    if fmt not in FIGURE_FORMATS:
        raise ParameterError(f"format: choose one of {', '.join(FIGURE_FORMATS)}")
    w, h, s = figure_size(width, height, scale)
    data = figure_bytes(fig, fmt, width=w, height=h, scale=s if fmt == "png" else 1.0)
    return dcc.send_bytes(data, f"{safe_stem(name)}-{kind}.{fmt}", type=_MIME[fmt])


# ------------------------------------------------------------------ data and tables
def events_file(res, name) -> dict:
    """Event times and states of one run (``SimulationResult.to_dataframe``), as CSV.

    Refused beyond :data:`app.limits.response_budget.EVENTS_CSV_VALUES` values (the CLI writes any size).
    """
    from consensus import LimitExceededError

    from ..limits.response_budget import EVENTS_CSV_VALUES

    values = len(res.times) * (len(res.recorded_agents) + 1)
    if values > EVENTS_CSV_VALUES:
        raise LimitExceededError(
            f"events: this run has {len(res.times):,} instants x {len(res.recorded_agents)} agents "
            f"({values:,} values), beyond the download's cap of {EVENTS_CSV_VALUES:,}; "
            f"'etc-consensus simulate --csv FILE' writes any size")
    df = res.to_dataframe()
    text = df.to_csv(index=False)
    return dcc.send_string(text, f"{safe_stem(name)}-events.csv", type="text/csv")


def broadcasts_file(res, name) -> dict:
    """The exact broadcast log of one per-agent run, as CSV: time, agent (its label) and the
    value it broadcast, in time order (``DistributedResult.broadcast_*``; the times are the
    engine's roots, written with ``repr`` so they round-trip). Refused beyond
    :data:`app.limits.response_budget.EVENTS_CSV_VALUES` values, as :func:`events_file` is."""
    from consensus import LimitExceededError

    from ..limits.response_budget import EVENTS_CSV_VALUES

    values = 3 * res.n_broadcasts
    if values > EVENTS_CSV_VALUES:
        raise LimitExceededError(
            f"events: this run has {res.n_broadcasts:,} broadcasts ({values:,} values), beyond "
            f"the download's cap of {EVENTS_CSV_VALUES:,}; 'etc-consensus simulate --json' "
            f"writes any size")
    labels = np.asarray(res.graph.labels, dtype=object)
    df = pd.DataFrame({"time": res.broadcast_times, "agent": labels[res.broadcast_agents],
                       "value": res.broadcast_values})
    if res.horizon is not None:           # the decision horizon (issue 24), as the CLI writes it
        df["decided"] = res.broadcast_decided()
    text = df.to_csv(index=False, float_format=lambda v: repr(float(v)))
    return dcc.send_string(text, f"{safe_stem(name)}-broadcasts.csv", type="text/csv")


_TEX_ESCAPE = MappingProxyType({"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
               "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
               "^": r"\textasciicircum{}"})
_TEX_MATH = (("ν", r"$\nu$"), ("≤", r"$\le$"), ("γ", r"$\gamma$"), ("τ", r"$\tau$"),
             ("‖", r"$\|$"), ("−", "-"))


def _tex(cell) -> str:
    text = "" if cell is None else str(cell)
    if text == "/":
        return "--"
    text = "".join(_TEX_ESCAPE.get(c, c) for c in text)
    text = re.sub(r"\bT1\b", r"$T_1$", text)
    for u, t in _TEX_MATH:
        text = text.replace(u, t)
    return text


def _numeric(values) -> bool:
    seen = False
    for v in values:
        if v in ("/", None, ""):
            continue
        try:
            float(v)
        except (TypeError, ValueError):
            return False
        seen = True
    return seen


def booktabs(df: pd.DataFrame, caption: str = "") -> str:
    """A booktabs ``table`` for a dashboard table (statistics or rules compared).

    Numeric columns are right-aligned, the paper's "/" cells become "--", text
    is escaped and the unicode symbols the tables use become LaTeX math.
    """
    cols = list(df.columns)
    align = "".join("r" if _numeric(df[c].tolist()) else "l" for c in cols)
    lines = [r"\begin{table}[htbp]", r"\centering", rf"\begin{{tabular}}{{{align}}}", r"\toprule",
             " & ".join(_tex(c) for c in cols) + r" \\", r"\midrule"]
    for row in df.itertuples(index=False):
        lines.append(" & ".join(_tex(v) for v in row) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    if caption:
        lines.append(rf"\caption{{{_tex(caption)}}}")
    lines.append(r"\end{table}")
    return "\n".join(lines) + "\n"


def table_file(records, which: str, fmt: str, name, caption: str = "") -> dict:
    """The statistics or compare table (as shown) as CSV or LaTeX booktabs."""
    if which not in ("stats", "compare") or fmt not in ("csv", "latex"):
        raise ParameterError("table: choose the statistics or compare table, as CSV or LaTeX")
    label = {"stats": "statistics", "compare": "compare"}[which]
    if not records:
        hint = "run the comparison first" if which == "compare" else "run a simulation first"
        raise ParameterError(f"table: the {label} table is empty: {hint}")
    if which == "stats":           # the CLI's rows, not the page's shortened ones
        records = exported(records)
    df = pd.DataFrame.from_records(records)
    stem = f"{safe_stem(name)}-{label}"
    if fmt == "latex":
        return dcc.send_string(booktabs(df, caption), f"{stem}.tex", type="text/x-tex")
    return dcc.send_string(df.to_csv(index=False), f"{stem}.csv", type="text/csv")


#: Graph format -> the end of its file name: one name per format (the adjacency matrix and
#: the edge list are both CSV, and both once downloaded as ``consensus-graph.csv``).
GRAPH_SUFFIXES = MappingProxyType({"csv": "graph-adjacency.csv", "edgelist": "graph-edges.csv",
                                   "graphml": "graph.graphml", "gml": "graph.gml",
                                   "json": "graph.json"})


def graph_file(store, fmt: str, name) -> dict:
    """The graph in any format the package writes, each format under its own file name
    (:data:`GRAPH_SUFFIXES`; the package reads every one of them back by its name)."""
    if fmt not in GRAPH_SUFFIXES:
        raise ParameterError(f"graph format: choose one of {', '.join(GRAPH_SUFFIXES)}")
    g = graph_from_store(store)
    return dcc.send_string(dumps_graph(g, fmt), f"{safe_stem(name)}-{GRAPH_SUFFIXES[fmt]}")


# ------------------------------------------------------------------ restoring a scenario
def _exact(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def restore_values(s: Scenario) -> dict:
    """The control values that reproduce ``s`` in the dashboard (raises ``ConsensusError``).

    ``x0`` is :meth:`Scenario.initial_state`'s, as the CLI runs it: the scenario's own, or
    ``random_x0(seed)``, or with neither the paper's x(0) on one of its examples (a
    teacher sharing ``?graph=example1`` means the paper's Example 1). It is shown as the
    paper's or the dashboard's random draw when it is one, else typed in full precision
    (``repr``) so the run is the same to the bit.
    """
    graph = scenario_graph(s)
    m = graph.n_agents
    paper = paper_x0(graph.name, m)
    x0 = [float(v) for v in s.initial_state(graph)]
    if len(x0) != m:
        raise ParameterError(f"scenario x0: has {len(x0)} values but the graph has {m} agents")
    seed = s.seed if s.seed is not None else 0
    if x0 == paper:
        mode, text = "paper", no_update
    elif s.seed is not None and x0 == make_x0(graph, "random", seed, None)[0]:
        mode, text = "random", no_update
    else:
        mode, text = "edit", _exact(x0)
    a = "auto" if s.a is None else _exact(np.atleast_1d(s.a))
    if s.distributed:     # its parameters are checked against this graph's ranges too
        parse_parameters(graph, s.rule, s.params or {})
    params = {p: (_exact([s.params[p]]) if s.params and p in s.params else "") for p in PARAMETERS}
    params["ties"] = "sequential" if s.ties == "sequential" else ""   # blank = simultaneous
    return {"store": graph_to_store(graph), "rule": s.rule, "gamma": float(s.gamma), "a": a,
            "x0_mode": mode, "seed": seed, "x0_text": text, "t_end": s.t_end, "tol": s.tol,
            "x0": x0, "params": params}


# ------------------------------------------------------------------ callbacks
def register(app) -> None:
    @callback(
        app,
        *[Output(fid, "config") for fid in PLOTS.values()],
        *[Output(fid, "figure", allow_duplicate=True) for fid in PLOTS.values()],
        Input(ids.EXPORT_FORMAT, "value"),
        Input(ids.EXPORT_WIDTH, "value"),
        Input(ids.EXPORT_HEIGHT, "value"),
        Input(ids.EXPORT_SCALE, "value"),
        Input(ids.EXPORT_NAME, "value"),
        prevent_initial_call="initial_duplicate",
    )
    def camera_options(fmt, width, height, scale, name):
        # dcc.Graph applies a new config only when it redraws: a one-key figure Patch
        # (layout.meta, which nothing reads) makes it redraw with the new camera options.
        try:
            figure_size(width, height, scale)
        except ParameterError:              # `check_settings` says why; the last good options stay
            return (no_update,) * (2 * len(PLOTS))
        opts = [image_options(fmt, width, height, scale, name, kind) for kind in PLOTS]
        patches = []
        for o in opts:
            p = Patch()
            p["layout"]["meta"] = {"image": o["filename"]}
            patches.append(p)
        return (*[_config(o) for o in opts], *patches)

    @callback(
        app,
        Output(ids.EXPORT_FIG_MSG, "children", allow_duplicate=True),
        Input(ids.EXPORT_WIDTH, "value"),
        Input(ids.EXPORT_HEIGHT, "value"),
        Input(ids.EXPORT_SCALE, "value"),
        prevent_initial_call=True,
        message=(ids.EXPORT_FIG_MSG, "children"),
    )
    def check_settings(width, height, scale):
        """Beside the settings, at once: a width, height or scale out of its range, named."""
        figure_size(width, height, scale)           # a ParameterError becomes the message
        return ""

    @callback(
        app,
        Output(ids.EXPORT_FIG_DOWNLOAD, "data"),
        Output(ids.EXPORT_FIG_MSG, "children"),
        Input(ids.EXPORT_FIG_BTN, "n_clicks"),
        State(ids.EXPORT_FIGURE, "value"), State(ids.EXPORT_FORMAT, "value"),
        State(ids.EXPORT_WIDTH, "value"), State(ids.EXPORT_HEIGHT, "value"),
        State(ids.EXPORT_SCALE, "value"), State(ids.EXPORT_NAME, "value"),
        # what the plots show is rebuilt on the server; the small tables and the playback
        # store say whether each plot shows anything (the figures themselves, megabytes,
        # are not posted back: 5 of them once made a request beyond the upload's cap)
        State(ids.STATS, "data"), State(ids.COMPARE_TABLE, "data"),
        State(ids.GRAPH_STORE, "data"), State(ids.X0_STORE, "data"),
        State(ids.GAMMA_SLIDER, "value"), State(ids.A_INPUT, "value"),
        State(ids.COMPARE_RULES, "value"), State(ids.COMPARE_MODE, "value"),
        State(ids.T_END, "value"), State(ids.TOL, "value"),
        State(ids.RULE, "value"), State(ids.SWEEP_STORE, "data"),
        *[State(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        prevent_initial_call=True,
        message=(ids.EXPORT_FIG_MSG, "children"),
        heavy=True,
        # PNG/SVG/PDF take seconds (kaleido starts a browser): say so at once, and keep the
        # button from queueing a second render meanwhile
        running=[(Output(ids.EXPORT_FIG_BTN, "disabled"), True, False),
                 (Output(ids.EXPORT_FIG_BUSY, "children"), BUSY_TEXT, ""),
                 (Output(ids.EXPORT_FIG_BUSY, "className"), "export-busy msg msg-info", "export-busy")],
    )
    def download_figure(_n, kind, fmt, width, height, scale, name, stats, compared,
                        store, x0, gamma, a, rules, mode, t_end, tol, rule_id, job, *dist_values):
        started = time.perf_counter()
        sim = {"data": [1]} if stats else None
        shown = dict(zip(PLOTS, (sim, sim, sim, {"data": [1]} if compared else None,
                                 {"data": [1]} if isinstance(job, dict) and job.get("rows") else None)))
        try:
            if kind not in _KINDS:
                raise ParameterError(f"figure: choose one of {', '.join(_KINDS)}")
            figure_size(width, height, scale)          # fail fast, before any rendering
            fig = (composite_figure(store, rules, x0, gamma, a, mode, t_end, tol)
                   if kind == "composite" else
                   current_figure(kind, shown[kind], store, rule_id, x0, gamma, a, t_end, tol,
                                  rules, mode, job, dict(zip(PARAMETERS, dist_values))))
            data = figure_file(fig, fmt, width, height, scale, name, kind)
        except ConsensusError as exc:
            return no_update, error(exc)
        text = f"saved {data['filename']} ({time.perf_counter() - started:.1f} s)"
        left_out = [r for r in rules or [] if is_distributed(r)] if kind == "composite" else []
        if left_out:     # the paper-style composite draws the paper's (centralised) rules only
            text += (f"; left out of the composite: {', '.join(left_out)} (per-agent: export "
                     f"the Compare figure to draw them)")
        return data, ok(text)

    @callback(
        app,
        Output(ids.EXPORT_DATA_DOWNLOAD, "data"),
        Output(ids.EXPORT_DATA_MSG, "children"),
        Input(ids.EXPORT_EVENTS_BTN, "n_clicks"),
        Input(ids.EXPORT_TABLE_BTN, "n_clicks"),
        Input(ids.EXPORT_GRAPH_BTN, "n_clicks"),
        State(ids.EXPORT_NAME, "value"),
        State(ids.EXPORT_TABLE, "value"), State(ids.EXPORT_TABLE_FMT, "value"),
        State(ids.EXPORT_GRAPH_FMT, "value"),
        State(ids.STATS, "data"), State(ids.COMPARE_TABLE, "data"),
        State(ids.GRAPH_STORE, "data"), State(ids.X0_STORE, "data"),
        State(ids.RULE, "value"), State(ids.GAMMA_SLIDER, "value"), State(ids.A_INPUT, "value"),
        State(ids.T_END, "value"), State(ids.TOL, "value"),
        *[State(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        prevent_initial_call=True,
        message=(ids.EXPORT_DATA_MSG, "children"),
        heavy=True,
    )
    def download_data(_e, _t, _g, name, which, table_fmt, graph_fmt, stats, compared, store, x0,
                      rule_id, gamma, a, t_end, tol, *dist_values):
        trigger = ctx.triggered_id
        values = dict(zip(PARAMETERS, dist_values))
        try:
            if trigger == ids.EXPORT_EVENTS_BTN:
                graph = graph_from_store(store)
                if is_distributed(rule_id):
                    data = broadcasts_file(run_distributed(graph, rule_id, values, x0, t_end, tol), name)
                else:
                    data = events_file(run_simulation(graph, rule_id, gamma, a, x0, t_end, tol), name)
            elif trigger == ids.EXPORT_TABLE_BTN:
                on = graph_from_store(store).name or "the graph"
                if which == "compare":
                    caption = f"Rules compared on {on}, γ = {parse_gamma(gamma):g}"
                elif is_distributed(rule_id):
                    given = parse_parameters(graph_from_store(store), rule_id, values)
                    caption = (f"{rule_id} on {on}, "
                               + (", ".join(f"{k} = {v:g}" if not isinstance(v, str)
                                            else f"{k} = {v}" for k, v in given.items())
                                  or "default parameters"))
                else:
                    caption = f"{rule_id} on {on}, γ = {parse_gamma(gamma):g}"
                data = table_file(compared if which == "compare" else stats, which,
                                  table_fmt, name, caption)
            elif trigger == ids.EXPORT_GRAPH_BTN:
                data = graph_file(store, graph_fmt, name)
            else:
                return no_update, no_update
        except ConsensusError as exc:
            return no_update, error(exc)
        return data, ok(f"saved {data['filename']}")

    @callback(
        app,
        Output(ids.SHARE_URL, "value"),
        Output(ids.SHARE_DOWNLOAD, "data"),
        Output(ids.SHARE_MSG, "children"),
        Input(ids.SHARE_BTN, "n_clicks"),
        Input(ids.SHARE_JSON_BTN, "n_clicks"),
        State(ids.LOCATION, "href"),
        State(ids.GRAPH_STORE, "data"), State(ids.RULE, "value"),
        State(ids.GAMMA_SLIDER, "value"), State(ids.A_INPUT, "value"),
        State(ids.X0_STORE, "data"), State(ids.X0_MODE, "value"), State(ids.X0_SEED, "value"),
        State(ids.T_END, "value"), State(ids.TOL, "value"), State(ids.EXPORT_NAME, "value"),
        *[State(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        prevent_initial_call=True,
        message=(ids.SHARE_MSG, "children"),
    )
    def share(_s, _j, href, store, rule_id, gamma, a, x0, mode, seed, t_end, tol, name, *dist_values):
        try:
            s = scenario_from_state(store, rule_id, gamma, a, x0, mode, seed, t_end, tol,
                                    dict(zip(PARAMETERS, dist_values)))
        except ConsensusError as exc:
            return no_update, no_update, error(exc)
        url = share_url(href, s)
        if ctx.triggered_id == ids.SHARE_JSON_BTN:
            fname = f"{safe_stem(name)}-scenario.json"
            return url, dcc.send_string(s.to_json(), fname, type="application/json"), \
                ok(f"saved {fname}")
        return url, no_update, ok("link ready: opening it reproduces this run")

    @callback(
        app,
        Output(ids.GRAPH_STORE, "data", allow_duplicate=True),
        Output(ids.RULE, "value", allow_duplicate=True),
        Output(ids.GAMMA_SLIDER, "value", allow_duplicate=True),
        Output(ids.GAMMA_INPUT, "value", allow_duplicate=True),
        Output(ids.A_INPUT, "value"),
        Output(ids.X0_MODE, "value"),
        Output(ids.X0_SEED, "value"),
        Output(ids.X0_TEXT, "value", allow_duplicate=True),
        Output(ids.T_END, "value"),
        Output(ids.TOL, "value"),
        Output(ids.PRESET, "value"),
        *[Output(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        Output(ids.SHARE_MSG, "children", allow_duplicate=True),
        Input(ids.LOCATION, "search"),
        Input(ids.SCENARIO_UPLOAD, "contents"),
        State(ids.SCENARIO_UPLOAD, "filename"),
        prevent_initial_call="initial_duplicate",
        message=(ids.SHARE_MSG, "children"),
    )
    def restore(search, contents, filename):
        from_file = ctx.triggered_id == ids.SCENARIO_UPLOAD
        keep = (no_update,) * len(PARAMETERS)         # the per-agent parameter fields
        if (from_file and not contents) or (not from_file and not is_scenario_query(search)):
            return (no_update,) * 11 + keep + (no_update,)
        try:
            s = scenario_from_upload(contents, filename) if from_file else scenario_from_query(search)
            v = restore_values(s)
        except ConsensusError as exc:
            text = describe(exc)
            if not from_file and not text.startswith("scenario"):
                text = f"scenario link: {text}"
            return (no_update,) * 11 + keep + (error(text),)
        what = f"loaded {filename}" if from_file else "scenario restored from the link"
        g = graph_from_store(v["store"])
        # the preset dropdown names the paper's example when that is what was restored
        shown_preset = g.name if g.name in PRESETS and same_graph(g, preset(g.name)) else no_update
        return (v["store"], v["rule"], v["gamma"], v["gamma"], v["a"], v["x0_mode"], v["seed"],
                v["x0_text"], v["t_end"], v["tol"], shown_preset, *[v["params"][p] for p in PARAMETERS],
                ok(f"{what}: {scenario_summary(s)}"))
