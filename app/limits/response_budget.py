"""What one request may send back: point budgets for figures, a small playback record.

A run within the request's event and wall-time budget can still hold 20,000
triggering instants of 200 agents (4 million states): drawn as it is, one
Simulate answer was 172 MB, a Compare 795 MB, and a 40-agent ring with
``t_end = 1e9`` froze the tab for minutes. So what reaches the browser is
bounded here, whatever the run:

* :func:`cap_figure` decimates every figure to :data:`FIGURE_POINTS` curve
  points in all. The trajectories are exactly piecewise linear between
  events, so a curve whose vertices fit is sent exactly; beyond that each
  curve keeps, per *time* bucket, its first, last, lowest and highest vertex
  (the M4 envelope: what a plot of that width can show, with every extreme
  kept). Exact triggering instants are marked up to :data:`MARKER_POINTS`
  (the first ones in time), and a large histogram is binned here rather
  than sent value by value. A note on the plot says what was thinned, e.g.
  "12,345 events: first 2,000 marked; curves min/max-decimated to 4,000
  points". The statistics, the events CSV and the run itself are exact.
* :func:`playback_frames` stores the playback as :data:`PLAYBACK_FRAMES`
  exact states on a uniform time grid (``x(k t_final / 120)``, interpolated
  exactly between events), not the whole record: a 33 MB copy of the record
  once came back to the server as a false "upload larger than 5 MB".
* :data:`OUTPUT_BYTES` caps each Simulate output in bytes: :func:`cap_figure`
  thins a figure again where its points alone would pass it, and
  :func:`app.compute.simulation.simulate_view` measures every output
  (:func:`json_bytes`) before it is sent.
* :func:`check_playback` refuses a forged playback store before use.

:data:`RESPONSE_BYTES` is the server's backstop on any callback answer
(``app/server.py``). Nothing here holds state.
"""

from __future__ import annotations

import json
import math
from types import MappingProxyType

import numpy as np
from consensus.drawing.plotly_objects import figure, trace_from_json

from .validation import InputError

__all__ = ["cap_figure", "decimate_indices", "playback_frames", "check_playback",
           "state_at_fraction", "json_bytes", "json_bound", "FIGURE_POINTS", "TRACE_POINTS", "MARKER_POINTS",
           "HISTOGRAM_VALUES", "COMPARE_AGENTS", "COMPARE_POINTS", "COMPARE_TRACE_POINTS", "PLAYBACK_FRAMES", "EXPORT_POINTS",
           "EXPORT_MARKERS", "OUTPUT_BYTES", "RESPONSE_BYTES", "MAX_PLAYBACK_AGENTS",
           "EVENTS_CSV_VALUES", "RASTER_TICKS"]

#: Curve points (x, y pairs) one figure sent to the browser may hold, in all its line traces.
FIGURE_POINTS = 16_000
#: Fewest points a decimated curve keeps (however many curves share the figure).
TRACE_POINTS = 800
#: Exact triggering instants marked on one figure (in all its marker traces).
MARKER_POINTS = 2_000
#: Values a histogram trace may send as they are; beyond, it is binned on the server.
HISTOGRAM_VALUES = 2_000
#: Points a figure rendered by the static export may hold (PNG/SVG/PDF/HTML), and its
#: exact event markers: a 200-agent trajectory plot at 20,000 points took 3-5 s to render
#: as PDF/SVG/PNG on the shared 2-core machine, at 40,000 points 7-9 s (the limit is 12 s).
EXPORT_POINTS = 20_000
EXPORT_MARKERS = 2_000
#: Agents drawn per panel of the Compare grid (two traces each, per rule).
COMPARE_AGENTS = 24
#: Curve points of the whole Compare figure, however many rules it shows (a Simulate
#: plot's), and the fewest one of its curves keeps: with all 20 rules on a 200-agent
#: graph the grid has up to 960 curves, and a Simulate plot's per-curve floor
#: (TRACE_POINTS each) made the answer 3.7 MB; with this floor it is about 1 MB.
COMPARE_POINTS = FIGURE_POINTS
COMPARE_TRACE_POINTS = 40
#: Frames of the playback (the play button's 120 steps from t = 0 to t_final).
PLAYBACK_FRAMES = 121
#: Agents a playback store may hold (the dashboard's agent cap).
MAX_PLAYBACK_AGENTS = 200
#: Bytes (JSON, before compression) each output of one Simulate answer may take. The
#: point budgets above keep most figures well below; :func:`cap_figure` thins a figure
#: further where its points need more digits than that (``max_bytes``), and
#: tests/app/test_response_budget.py checks each output on the worst runs the dashboard
#: accepts, also stopped early. An output still beyond its cap is replaced by a message,
#: never sent.
OUTPUT_BYTES = MappingProxyType({
    "traj": 900 * 1024, "lyap": 400 * 1024, "int": 400 * 1024, "stats": 16 * 1024,
    "playback": 400 * 1024,
})
#: Largest answer to one callback request (the server answers "no update" beyond it).
RESPONSE_BYTES = 16 * 2**20
#: Values (times x agents) the events CSV download may hold (about 8 MB of text).
EVENTS_CSV_VALUES = 400_000
#: Broadcast ticks the event raster of a per-agent run draws (the first ones in time; the
#: rest are summarised in the figure's note, the statistics count all of them).
RASTER_TICKS = 5_000

_ARRAY_KEYS = ("x", "y", "text", "hovertext", "customdata")
_MARKER_ARRAY_KEYS = ("size", "color", "symbol", "opacity")


def json_bytes(obj) -> int:
    """Size in bytes of ``obj`` (a figure, a table, a store) as Dash sends it (uncompressed).

    Dash serialises every output with :func:`plotly.io.json.to_json_plotly` (orjson, a
    dependency, when installed: 5-10x faster than the standard library's encoder); the
    same function measures it here, so the size is the one sent."""
    from plotly.io.json import to_json_plotly

    return len(to_json_plotly(obj).encode())


#: Bytes of JSON a number takes at most ("-2.2250738585072014e-308" and its comma).
_NUMBER_BYTES = 26


def json_bound(obj) -> int:
    """An upper bound on :func:`json_bytes` of ``obj`` (a figure, a dict of plotly JSON),
    found without serialising it: a number counts 26 bytes, a string 6 per byte (JSON's
    ``\\uXXXX``), a numeric array 26 per value (plotly's base64 form is shorter). A figure of
    Example 1 measured in 0.5-1.1 ms; its bound takes microseconds."""
    if hasattr(obj, "to_plotly_json"):
        return json_bound(obj.to_plotly_json())
    if isinstance(obj, dict):
        return 2 + sum(6 * len(str(k).encode()) + 4 + json_bound(v) for k, v in obj.items())
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biuf":
            return 64 + _NUMBER_BYTES * obj.size
        return 2 + sum(json_bound(v) + 1 for v in obj.ravel().tolist())
    if isinstance(obj, (list, tuple)):
        return 2 + sum(json_bound(v) + 1 for v in obj)
    if isinstance(obj, str):
        return 6 * len(obj.encode()) + 2
    if obj is None or isinstance(obj, (bool, int, float, np.number, np.bool_)):
        return _NUMBER_BYTES
    return json_bytes(obj)       # anything else: measured


# the budgets work on each trace's plotly JSON (a dict), then build the figure anew
# without validation: setting arrays on a plotly trace validates every element (5,000
# tick colours of a per-agent raster took 0.7 s)
def _length(trace: dict) -> int:
    x = trace.get("x")
    return 0 if x is None else len(x)


def _mode(trace: dict) -> str:
    return trace.get("mode") or ""


def _is_markers_only(trace: dict) -> bool:
    return _mode(trace) == "markers"


def _has_markers(trace: dict) -> bool:
    return "markers" in _mode(trace)


def decimate_indices(x, y, budget: int) -> np.ndarray:
    """Indices of the vertices of the polyline ``(x, y)`` to draw within ``budget`` points.

    All of them when they fit. Otherwise ``[x_0, x_end]`` is cut into
    ``budget // 4`` equal time buckets and each keeps its first, last, lowest
    and highest vertex (the M4 decimation): every local extreme of the
    drawing at that width survives, and every kept point is an exact vertex.
    ``x`` must be non-decreasing (times).
    """
    n = len(x)
    if n <= budget:
        return np.arange(n)
    xx = np.asarray(x, dtype=float)
    yy = np.asarray(y, dtype=float)
    buckets = max(1, budget // 4)
    span = xx[-1] - xx[0]
    if not span > 0:
        pos = np.zeros(n, dtype=np.int64)
    else:
        pos = np.minimum(((xx - xx[0]) / span * buckets).astype(np.int64), buckets - 1)
    starts = np.flatnonzero(np.r_[True, pos[1:] != pos[:-1]])
    ends = np.r_[starts[1:], n] - 1
    seg = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, n]))
    finite = np.isfinite(yy)
    lo_v = np.where(finite, yy, np.inf)
    hi_v = np.where(finite, yy, -np.inf)
    seg_lo = np.minimum.reduceat(lo_v, starts)
    seg_hi = np.maximum.reduceat(hi_v, starts)
    _, first_lo = np.unique(seg[lo_v == seg_lo[seg]], return_index=True)
    _, first_hi = np.unique(seg[hi_v == seg_hi[seg]], return_index=True)
    idx_lo = np.flatnonzero(lo_v == seg_lo[seg])[first_lo]
    idx_hi = np.flatnonzero(hi_v == seg_hi[seg])[first_hi]
    return np.unique(np.concatenate([starts, ends, idx_lo, idx_hi]))


def _subsample(trace: dict, idx: np.ndarray, n: int) -> None:
    for key in _ARRAY_KEYS:
        v = trace.get(key)
        if v is not None and not isinstance(v, str) and np.ndim(v) >= 1 and len(v) == n:
            trace[key] = np.asarray(v)[idx]
    marker = trace.get("marker")
    if marker:
        marker = trace["marker"] = dict(marker)
        for key in _MARKER_ARRAY_KEYS:
            v = marker.get(key)
            if v is not None and not isinstance(v, str) and np.ndim(v) >= 1 and len(v) == n:
                marker[key] = np.asarray(v)[idx]


def _marked(trace: dict) -> int:
    """Points of ``trace`` drawn with a visible marker."""
    if not _has_markers(trace):
        return 0
    size = (trace.get("marker") or {}).get("size")
    if size is not None and np.ndim(size) >= 1:
        return int(np.count_nonzero(np.asarray(size) > 0))
    return _length(trace)


def _bin_histogram(trace: dict) -> dict:
    """A horizontal bar chart of ``trace``'s counts (what plotly would draw), for a long one."""
    y = np.asarray(trace["y"], dtype=float)
    y = y[np.isfinite(y)]
    bins = int(trace.get("nbinsy") or 30)
    lo, hi = (float(y.min()), float(y.max())) if y.size else (0.0, 1.0)
    if not hi > lo:
        half = 0.5 * (abs(lo) * 1e-3 or 0.5)
        lo, hi = lo - half, hi + half
    counts, edges = np.histogram(y, bins=bins, range=(lo, hi))
    out = dict(type="bar", y=0.5 * (edges[:-1] + edges[1:]), x=counts, orientation="h",
               width=float(edges[1] - edges[0]), name=trace.get("name"), showlegend=False,
               marker=trace.get("marker"),
               hovertemplate="interval ≈ %{y:.4g}<br>count = %{x}<extra></extra>")
    for key in ("xaxis", "yaxis"):
        if trace.get(key) is not None:
            out[key] = trace[key]
    return {k: v for k, v in out.items() if v is not None}


#: Attempts :func:`cap_figure` makes at a byte cap, each with fewer points than the last.
_BYTE_TRIES = 4


def cap_figure(fig, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS, *,
               events: int | None = None, floor: int = TRACE_POINTS, max_bytes: int | None = None):
    """``fig`` (a plotly Figure) thinned to the point budgets: ``fig`` itself when it
    fits, else a new figure (``fig``'s traces are left as they were).

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
    points : int
        Curve points of all line traces together (:func:`decimate_indices` per curve,
        at least ``floor`` each).
    markers : int
        Markers of the whole figure: when more would be drawn, markers-only traces
        (the triggering instants) keep their first ones in time, and each curve drawn
        with markers loses them to a marker trace of its first vertices.
    events : int, optional
        Triggering instants of the run, named in the note.
    floor : int
        The fewest points a decimated curve keeps (:data:`TRACE_POINTS`; the Compare
        figure's many small panels take :data:`COMPARE_TRACE_POINTS`).
    max_bytes : int, optional
        The figure's byte cap (:data:`OUTPUT_BYTES`). A point costs about 21 bytes of JSON
        as base64 float64 arrays, up to 37 as lists of 17-digit decimals, so ``points``
        alone does not keep a figure under its cap: 14,000-16,400 intervals of a 200-agent
        run made 410-465 kB against a cap of 400 kB. Where the thinned figure may be
        larger (:func:`json_bound`) and is (:func:`json_bytes`), it is thinned again from
        ``fig`` with the budgets scaled by the measured excess.

    Returns
    -------
    plotly.graph_objects.Figure
        ``fig``, with a note at its foot when anything was thinned.
    """
    out, n_lines, n_marked, bound = _thin(fig, points, markers, events, floor)
    if max_bytes is None or bound <= max_bytes:       # no need to serialise it here
        return out
    for _ in range(_BYTE_TRIES):
        size = json_bytes(out)
        if size <= max_bytes:
            break
        # scaled from what was drawn, not from the budget: a figure under its point
        # budget is thinned only when the new budget is below its own count
        scale = 0.9 * max_bytes / size
        points = max(1, int(min(points, n_lines) * scale))
        markers = max(1, int(min(markers, n_marked) * scale))
        floor = max(1, int(floor * scale))
        out = _thin(fig, points, markers, events, floor)[0]
    return out


def _thin(fig, points: int, markers: int, events: int | None, floor: int):
    """:func:`cap_figure` at one set of point budgets: the figure, the curve points and
    markers ``fig`` holds, and an upper bound on the figure's bytes (:func:`json_bound`)."""
    data = [t.to_plotly_json() for t in fig.data]
    notes = []
    binned = 0
    for i, t in enumerate(data):
        if t.get("type") == "histogram" and t.get("y") is not None and len(t["y"]) > HISTOGRAM_VALUES:
            binned = max(binned, len(t["y"]))
            data[i] = _bin_histogram(t)
    # curves: scatter traces drawn as lines (a filled polygon is decimated by its builder)
    lines = [t for t in data if t.get("type") == "scatter" and _length(t) > 0
             and not _is_markers_only(t) and t.get("fill") != "toself"]
    n_lines = sum(_length(t) for t in lines)
    total_marked = sum(_marked(t) for t in data if _length(t) > 0)
    extra = []
    marked_first = None
    if total_marked > markers:
        rugs = [t for t in data if _is_markers_only(t) and _length(t) > 0]
        curves = [t for t in lines if _has_markers(t)]
        if rugs:
            per = max(1, markers // len(rugs))
            for t in rugs:
                n = _length(t)
                if n > per:
                    _subsample(t, np.arange(per), n)
            marked_first = per
            for t in curves:
                t["mode"] = "lines"
        elif curves:
            per = max(1, markers // len(curves))
            for t in curves:
                idx = np.arange(min(per, _length(t)))
                m = dict(type="scatter", x=np.asarray(t["x"])[idx], y=np.asarray(t["y"])[idx],
                         mode="markers", marker=dict(t.get("marker") or {}), showlegend=False,
                         hoverinfo="skip")
                for key in ("legendgroup", "xaxis", "yaxis"):
                    if t.get(key) is not None:
                        m[key] = t[key]
                size = m["marker"].get("size")
                if size is not None and np.ndim(size) >= 1:
                    m["marker"]["size"] = np.asarray(size)[idx]
                t["mode"] = "lines"
                extra.append(m)
            marked_first = per
    drawn_per, n_decimated = None, 0
    if n_lines > points:
        per = max(floor, points // max(1, len(lines)))
        for t in lines:
            n = _length(t)
            if n > per:
                y = t["y"] if t.get("y") is not None else np.zeros(n)
                _subsample(t, decimate_indices(t["x"], y, per), n)
                drawn_per = max(drawn_per or 0, _length(t))
                n_decimated += 1
    if marked_first is not None:
        what = f"{events:,} events" if events is not None else f"{total_marked:,} markers"
        notes.append(f"{what}: first {marked_first:,} marked")
    if drawn_per is not None:
        notes.append(f"curves min/max-decimated to ≤ {drawn_per:,} points"
                     + (" each" if n_decimated > 1 else "") + f" (of {n_lines:,})")
    if binned:
        notes.append(f"histogram of {binned:,} intervals binned on the server")
    if notes:                         # the figure anew from its changed traces, unvalidated
        fig = figure(data=[trace_from_json(t) for t in data + extra], **fig.layout.to_plotly_json())
        text = "; ".join(notes) + " — statistics and CSV are exact"
        fig.add_annotation(text=text, xref="paper", yref="paper", x=0, y=-0.16, xanchor="left",
                           yanchor="top", showarrow=False, font=dict(size=10, color="#7b8794"),
                           name="thinned")
    return fig, n_lines, total_marked, json_bound({"data": data + extra,
                                                   "layout": fig.layout.to_plotly_json()})


def playback_frames(res, frames: int = PLAYBACK_FRAMES) -> dict:
    """The playback store: exact states at ``frames`` uniform instants of ``[0, t_final]``."""
    times = np.asarray(res.times, dtype=float)
    states = np.asarray(res.states, dtype=float)
    t_final = float(res.t_final)
    grid = np.linspace(0.0, t_final, frames)
    x = np.column_stack([np.interp(grid, times, states[:, j]) for j in range(states.shape[1])]) \
        if states.size else np.zeros((frames, 0))
    nu = res.consensus_value
    return {"t_final": t_final, "frames": x.round(10).tolist(),
            "labels": [res.graph.labels[i] for i in res.recorded_agents],
            "lo": float(states.min()) if states.size else 0.0,
            "hi": float(states.max()) if states.size else 1.0,
            "nu": float(nu) if np.isfinite(nu) else None}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_playback(sim) -> dict:
    """``sim`` if it has the shape :func:`playback_frames` gives, else :class:`InputError`."""
    where = "sim-store: playback data"
    if not isinstance(sim, dict):
        raise InputError(f"{where} must be an object")
    frames, labels = sim.get("frames"), sim.get("labels")
    if not (_number(sim.get("t_final")) and sim["t_final"] >= 0 and _number(sim.get("lo"))
            and _number(sim.get("hi")) and (sim.get("nu") is None or _number(sim.get("nu")))):
        raise InputError(f"{where}: t_final, lo, hi and nu must be finite numbers")
    if not (isinstance(labels, list) and len(labels) <= MAX_PLAYBACK_AGENTS
            and all(isinstance(v, str) for v in labels)):
        raise InputError(f"{where}: labels must be at most {MAX_PLAYBACK_AGENTS} texts")
    if not (isinstance(frames, list) and 2 <= len(frames) <= PLAYBACK_FRAMES
            and all(isinstance(r, list) and len(r) == len(labels) and all(map(_number, r))
                    for r in frames)):
        raise InputError(f"{where}: frames must be 2 to {PLAYBACK_FRAMES} rows of one finite "
                         f"number per agent")
    return sim


def state_at_fraction(sim: dict, frac) -> tuple[np.ndarray, float]:
    """``(x(t), t)`` at ``t = frac * t_final`` from a checked playback store.

    Exact at the frames (the play button's steps); linear between them.
    """
    sim = check_playback(sim)
    f = float(np.clip(float(frac or 0.0), 0.0, 1.0))
    frames = np.asarray(sim["frames"], dtype=float)
    pos = f * (len(frames) - 1)
    k = min(int(pos), len(frames) - 2)
    w = pos - k
    return (1 - w) * frames[k] + w * frames[k + 1], f * float(sim["t_final"])
