"""What one request may send back: point budgets for figures, a small playback record.

A run within the request's event and wall-time budget can still hold 20,000
triggering instants of 200 agents (4 million states): drawn as it is, one
Simulate answer was 172 MB, a Compare 795 MB. So what reaches the browser is
bounded here, whatever the run:

* :func:`cap_figure` decimates every figure to :data:`FIGURE_POINTS` points
  in all (each line trace keeps, per bucket of samples, its minimum and its
  maximum, so the envelope of the curve is kept), and marks at most
  :data:`MARKER_POINTS` exact triggering instants (evenly chosen beyond
  that); a note on the plot says what was thinned. The statistics, the
  events CSV and the run itself are exact: only the drawing is thinned.
* :func:`playback_frames` stores the playback as :data:`PLAYBACK_FRAMES`
  exact states on a uniform time grid (``x(k t_final / 120)``, interpolated
  exactly between events), not the whole record: the store travels back to
  the server on every slider move (``State``/``Input`` of the playback
  callbacks), and a 33 MB copy of it once came back as a false "upload larger
  than 5 MB".
* :func:`check_playback` refuses a forged playback store before use.

:data:`RESPONSE_BYTES` is the server's backstop on any callback answer
(``app/server.py``). Nothing here holds state.
"""

from __future__ import annotations

import math

import numpy as np

from .validation import InputError

__all__ = ["cap_figure", "playback_frames", "check_playback", "state_at_fraction",
           "FIGURE_POINTS", "MARKER_POINTS", "COMPARE_AGENTS", "PLAYBACK_FRAMES", "EXPORT_POINTS", "EXPORT_MARKERS",
           "RESPONSE_BYTES", "MAX_PLAYBACK_AGENTS", "EVENTS_CSV_VALUES"]

#: Points (x, y pairs) one figure sent to the browser may hold, in all its traces.
FIGURE_POINTS = 40_000
#: Exact triggering instants marked on one figure (markers-only traces, in all).
MARKER_POINTS = 5_000
#: Points a figure rendered by the static export may hold (PNG/SVG/PDF/HTML), and its
#: exact event markers: a 200-agent trajectory plot at 20,000 points took 3-5 s to render
#: as PDF/SVG/PNG on the shared 2-core machine, at 40,000 points 7-9 s (the limit is 12 s).
EXPORT_POINTS = 20_000
EXPORT_MARKERS = 2_000
#: Agents drawn per panel of the Compare grid (two traces each, per rule).
COMPARE_AGENTS = 24
#: Frames of the playback (the play button's 120 steps from t = 0 to t_final).
PLAYBACK_FRAMES = 121
#: Agents a playback store may hold (the dashboard's agent cap).
MAX_PLAYBACK_AGENTS = 200
#: Largest answer to one callback request (the server answers "no update" beyond it).
RESPONSE_BYTES = 16 * 2**20
#: Values (times x agents) the events CSV download may hold (about 8 MB of text).
EVENTS_CSV_VALUES = 400_000

_ARRAY_KEYS = ("x", "y", "text", "hovertext", "customdata")
_MARKER_ARRAY_KEYS = ("size", "color", "symbol", "opacity")


def _length(trace) -> int:
    x = trace.x
    return 0 if x is None else len(x)


def _is_markers_only(trace) -> bool:
    return (getattr(trace, "mode", None) or "") == "markers"


def _envelope_indices(y, budget: int) -> np.ndarray:
    """Indices keeping the first, the last, and each bucket's min and max of ``y``."""
    n = len(y)
    buckets = max(1, budget // 2 - 1)
    k = math.ceil(n / buckets)
    yy = np.asarray(y, dtype=float)
    pad = buckets * k - n
    if pad:
        yy = np.concatenate([yy, np.full(pad, yy[-1])])
    blocks = np.where(np.isfinite(yy), yy, 0.0).reshape(buckets, k)
    base = np.arange(buckets) * k
    idx = np.concatenate([base + blocks.argmin(axis=1), base + blocks.argmax(axis=1), [0, n - 1]])
    return np.unique(np.clip(idx, 0, n - 1))


def _even_indices(n: int, budget: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, max(2, budget)).round().astype(int))


def _subsample(trace, idx: np.ndarray, n: int) -> None:
    changes = {}
    for key in _ARRAY_KEYS:
        v = getattr(trace, key, None)
        if v is not None and not isinstance(v, str) and np.ndim(v) >= 1 and len(v) == n:
            changes[key] = np.asarray(v)[idx]
    marker = getattr(trace, "marker", None)
    if marker is not None:
        for key in _MARKER_ARRAY_KEYS:
            v = getattr(marker, key, None)
            if v is not None and not isinstance(v, str) and np.ndim(v) >= 1 and len(v) == n:
                changes[f"marker.{key}"] = np.asarray(v)[idx]
    trace.update({k: v for k, v in changes.items() if "." not in k})
    for k, v in changes.items():
        if "." in k:
            trace.marker[k.split(".", 1)[1]] = v


def cap_figure(fig, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS):
    """Thin ``fig`` (a plotly Figure, changed in place and returned) to the point budgets.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
    points : int
        Points of all line traces together.
    markers : int
        Points of all markers-only traces (the triggering instants) together.

    Returns
    -------
    plotly.graph_objects.Figure
        ``fig``, with a note at its foot when anything was thinned.
    """
    traces = [t for t in fig.data if _length(t) > 0]
    lines = [t for t in traces if not _is_markers_only(t)]
    marks = [t for t in traces if _is_markers_only(t)]
    n_lines = sum(_length(t) for t in lines)
    n_marks = sum(_length(t) for t in marks)
    notes = []
    if n_lines > points:
        per = max(8, points // max(1, len(lines)))
        for t in lines:
            n = _length(t)
            if n > per:
                y = t.y if t.y is not None else np.zeros(n)
                _subsample(t, _envelope_indices(y, per), n)
        shown = sum(_length(t) for t in lines)
        notes.append(f"curves: {shown:,} of {n_lines:,} points drawn (min/max per bucket)")
    if n_marks > markers:
        per = max(2, markers // max(1, len(marks)))
        for t in marks:
            n = _length(t)
            if n > per:
                _subsample(t, _even_indices(n, per), n)
        shown = sum(_length(t) for t in marks)
        notes.append(f"{shown:,} of {n_marks:,} triggering instants marked, evenly chosen")
    if notes:
        text = "thinned for display: " + "; ".join(notes) + " (statistics and CSV are exact)"
        fig.add_annotation(text=text, xref="paper", yref="paper", x=0, y=-0.16, xanchor="left",
                           yanchor="top", showarrow=False, font=dict(size=10, color="#7b8794"),
                           name="thinned")
    return fig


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
