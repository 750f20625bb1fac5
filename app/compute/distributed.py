"""The Simulate tab for a per-agent rule (issue 13): parse, run, draw -- pure functions.

The run is :func:`consensus.distributed.engine.simulate_distributed` (exact and
asynchronous), within the same request budget as a centralised run
(:data:`app.compute.simulation.MAX_EVENTS` broadcasts, :data:`app.compute.simulation.WALL_TIME`
seconds). What is drawn:

* the exact trajectories: the vertices of the piecewise-linear ``x_i``
  (:func:`consensus.distributed.replay.trajectory_vertices`), no grid;
* the event raster (one row per agent, a tick per broadcast:
  :func:`consensus.drawing.raster.raster_figure`), its first
  :data:`app.limits.response_budget.RASTER_TICKS` ticks drawn and the rest named in a note;
* the disagreement ``||x(t) - c 1||`` with ``c = xi^T x(0)``: the rules have no
  Lyapunov function ``V`` of the paper's kind; it is exact at every broadcast
  instant (all states there are exact), and drawn as a polyline between them;
* the statistics: broadcasts, per-agent minimum inter-event time, ``T1``,
  status (``zeno`` names the agent), drift of the reached value from ``xi^T x(0)``.

Every figure goes through :func:`app.limits.response_budget.cap_figure`, as the centralised
runs do. Nothing here holds state.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields
from types import MappingProxyType

import numpy as np
import plotly.graph_objects as go

from consensus import ParameterError
from consensus.distributed.engine import simulate_distributed
from consensus.distributed.replay import trajectory_vertices
from consensus.drawing import figures as F
from consensus.drawing.raster import disagreement_figure, raster_figure
from consensus.distributed.admissible import admissible_ranges, check_parameters
from consensus.distributed.rules import DIST_RULES, is_distributed

from ..limits.response_budget import (COMPARE_TRACE_POINTS, FIGURE_POINTS, MARKER_POINTS, OUTPUT_BYTES,
                                      PLAYBACK_FRAMES, RASTER_TICKS, TRACE_POINTS, cap_figure, json_bytes)
from ..limits.caps import check_size
from .stats_view import shown

__all__ = ["PARAMETERS", "SYMBOLS", "is_distributed", "rule_parameters", "parameter_ranges",
           "parse_parameters", "run_distributed", "distributed_outputs", "distributed_view",
           "statistics_records", "disagreement_figure", "playback_from_vertices",
           "playback_broadcasts", "PLAYBACK_BROADCASTS", "BROADCAST_WINDOW_FRAMES",
           "formula_markdown", "PER_AGENT_ROWS", "distributed_request"]

#: The parameter fields of the row, in order (``eta0`` keeps its default: not a field);
#: ``ties`` is the tie semantics of :func:`consensus.distributed.engine.simulate_distributed`
#: (text: blank = ``simultaneous``, or ``sequential``), a field of every per-agent rule.
PARAMETERS = ("sigma", "a", "c0", "c1", "alpha", "beta", "theta", "period", "ties")
#: What the row's labels and the messages call them.
SYMBOLS = MappingProxyType({"sigma": "σ", "a": "a", "c0": "c0", "c1": "c1", "alpha": "α",
                            "beta": "β", "theta": "θ", "period": "h", "ties": "ties"})
#: Up to this many agents the statistics list every agent's broadcasts and minimum gap.
PER_AGENT_ROWS = 24
#: Broadcasts the playback marks on the drawing at most: the first ones in time, as many
#: as the raster draws (fewer when the playback's byte cap leaves less room).
PLAYBACK_BROADCASTS = RASTER_TICKS
#: A broadcast's ring on the drawing lasts this many playback frame steps (fading).
BROADCAST_WINDOW_FRAMES = 3
#: Bytes kept free below the playback's cap (the separators around the lists).
_SLACK_BYTES = 64


def rule_parameters(rule_id) -> tuple[str, ...]:
    """The fields of :data:`PARAMETERS` that ``rule_id`` uses (``period`` for all)."""
    cls = DIST_RULES.get(rule_id)
    if cls is None:
        return ()
    names = {f.name for f in fields(cls)} | {"ties"}
    return tuple(p for p in PARAMETERS if p in names)


def parameter_ranges(graph, rule_id) -> dict:
    """``name -> ParameterRange`` of the rule's fields on ``graph``
    (:func:`consensus.distributed.admissible.admissible_ranges`: from ``lambda_2`` and the degrees)."""
    ranges = admissible_ranges(rule_id, graph)
    return {p: ranges[p] for p in rule_parameters(rule_id) if p in ranges}


def _dashboard_message(exc) -> str:
    """The package's ``--sigma: must lie in (0, 1), got 2`` as ``σ (sigma): must lie ...``."""
    text = str(exc)
    for p in PARAMETERS:
        flag = f"--{p}:"
        if text.startswith(flag):
            return f"{SYMBOLS[p]} ({p}):{text[len(flag):]}"
    if text.startswith("--c0/--c1:"):
        return "c0, c1:" + text[len("--c0/--c1:"):]
    return text


def parse_parameters(graph, rule_id, values: dict) -> dict:
    """The row's values (text or numbers; blank = the default) checked against the graph's
    admissible ranges (:func:`consensus.distributed.admissible.check_parameters`). Fields the rule
    does not use are ignored. Raises ``ParameterError`` naming the field and its range."""
    used = rule_parameters(rule_id)
    given = {}
    ties = (values or {}).get("ties")
    ties = ties.strip() if isinstance(ties, str) else ties
    if ties:
        from consensus.distributed.engine import check_ties

        try:
            ties = check_ties(ties)
        except ParameterError:
            raise ParameterError(f"ties (ties): 'simultaneous' (blank) or 'sequential', "
                                 f"got {ties!r}") from None
    for name in used:
        if name == "ties":
            continue
        v = (values or {}).get(name)
        if v is None or (isinstance(v, str) and not v.strip()):
            continue
        if isinstance(v, str):
            try:
                v = float(v)
            except ValueError:
                raise ParameterError(f"{SYMBOLS[name]} ({name}): must be a number, got {v!r}") \
                    from None
        given[name] = v
    try:
        out = check_parameters(rule_id, graph, **given)
    except ParameterError as exc:
        raise ParameterError(_dashboard_message(exc)) from None
    if ties:
        out["ties"] = ties
    return out


def run_distributed(graph, rule_id, values, x0, t_end, tol, max_events=None, max_wall_time=None):
    """One exact asynchronous run of a per-agent rule within the request's budget; its
    round-off check on the request's thread (``roundoff_threads=1``: a web worker does
    not take a second core)."""
    from .simulation import MAX_EVENTS, WALL_TIME, parse_positive

    check_size(graph)
    if not is_distributed(rule_id):
        raise ParameterError(f"rule: {rule_id!r} is not a per-agent rule")
    params = parse_parameters(graph, rule_id, values)
    t_end = parse_positive("t_end", t_end)
    tol = parse_positive("tol", tol)
    wall = WALL_TIME if max_wall_time is None else min(float(max_wall_time), WALL_TIME)
    return simulate_distributed(graph, rule_id, x0, t_end=t_end, tol=tol,
                                max_events=MAX_EVENTS if max_events is None else int(max_events),
                                max_wall_time=wall, roundoff_threads=1, **params)


def _labels(res):
    labels = getattr(res.graph, "labels", None)
    return [str(v) for v in labels] if labels is not None else [str(i + 1) for i in
                                                               range(res.n_agents)]


def _g(v, digits=6) -> str:
    v = float(v)
    return f"{v:.{digits}g}" if math.isfinite(v) else "/"


def status_text(res) -> str:
    """The status; a Zeno stop names the agent and the estimated accumulation point, a
    divergence says so (the engine's message, in the statistics, names the growth)."""
    if res.status == "diverged":
        return "diverged: the disagreement grows without bound (see why it stopped)"
    if res.status == "zeno" and res.zeno_agent is not None:
        return (f"zeno: agent {_labels(res)[int(res.zeno_agent)]} "
                f"(t* ≈ {_g(res.zeno_time)})")
    return res.status


def statistics_records(res) -> list[dict]:
    """The statistics table (quantity, value) of one per-agent run."""
    labels = _labels(res)
    mie = res.min_inter_event
    per = res.per_agent_events
    finite = np.isfinite(mie)
    rows = [("status", status_text(res)),
            # named as the CLI names them (issue 17, trap 2): the m broadcasts of x(0) at
            # t = 0 are not counted here; Compare counts them, and says so
            ("broadcasts after t = 0", str(res.n_broadcasts)),
            ("broadcasts (t = 0 included)", str(res.n_broadcasts + res.n_agents)),
            ("distinct broadcast instants after t = 0", str(len(res.event_times))),
            ("T1", _g(res.T1)),
            ("min inter-event time (all agents)",
             f"{_g(mie[finite].min())} (agent {labels[int(np.argmin(np.where(finite, mie, np.inf)))]})"
             if finite.any() else "/ (no agent broadcast twice)"),
            ("value reached ξᵀx(t_final)", _g(res.consensus_value, 10)),
            ("ξᵀx(0)", _g(res.reference, 10)),
            ("drift from ξᵀx(0)", f"{res.drift:.3g}"),
            ("parameters", ", ".join(f"{k}={_g(v, 4)}" for k, v in res.params.items()
                                     if k in PARAMETERS and v is not None) or "defaults")]
    from consensus.drawing.figures import horizon_rows

    rows += horizon_rows(res)       # the decision horizon, the CLI's words (issue 24)
    if res.n_agents <= PER_AGENT_ROWS:
        rows += [(f"agent {labels[i]}", f"{int(per[i])} broadcasts · min gap {_g(mie[i], 4)}")
                 for i in range(res.n_agents)]
    else:
        rows.append(("broadcasts per agent (min / max)", f"{int(per.min())} / {int(per.max())}"))
    if res.status not in ("converged",):
        rows.append(("why it stopped", res.message))
    return [{"quantity": q, "value": v} for q, v in rows]


def _compact(fig, title):
    fig.update_layout(title=dict(text=title), autosize=True,
                      margin=dict(l=60, r=20, t=58, b=48), showlegend=False)
    return fig


def _states_at(vertices, times):
    """Exact ``x(times)`` from the piecewise-linear vertices (linear between them)."""
    return np.column_stack([np.interp(times, ts, xs) for ts, xs in vertices])


def playback_broadcasts(res, room_bytes: int, cap: int = None) -> dict:
    """The broadcasts the playback marks on the drawing (``assets/playback.js``), from the
    exact log ``(res.broadcast_agents, res.broadcast_times)`` of
    :func:`consensus.distributed.engine.simulate_distributed`.

    Parameters
    ----------
    res : DistributedResult
    room_bytes : int
        JSON bytes the two lists may take (what the playback output's cap
        :data:`app.limits.response_budget.OUTPUT_BYTES` leaves after the frames).
    cap : int, optional
        Broadcasts sent at most (default :data:`PLAYBACK_BROADCASTS`, the raster's
        :data:`app.limits.response_budget.RASTER_TICKS`: the ticks drawn are the ones marked).

    Returns
    -------
    dict
        ``agents`` (0-based) and ``times`` of the first broadcasts in time, unrounded;
        ``total`` (all of the run's), ``capped_by`` (``None``, ``"count"`` or ``"bytes"``),
        ``window`` (a ring lasts ``Δt`` = :data:`BROADCAST_WINDOW_FRAMES` frame steps),
        ``colours`` (per agent, the raster's tick colour
        :func:`consensus.drawing.figures.agent_colour`).
    """
    cap = PLAYBACK_BROADCASTS if cap is None else int(cap)
    agents = res.broadcast_agents[:cap].tolist()
    times = res.broadcast_times[:cap].tolist()
    total = int(res.n_broadcasts)
    capped_by = "count" if total > len(times) else None
    # JSON cost of entry k as Dash sends it (compact, :func:`json_bytes`): its time (repr,
    # never shorter than orjson's), its agent and their two "," separators
    cost = np.cumsum([len(json.dumps(t)) + len(str(a)) + 2 for a, t in zip(agents, times)])
    fit = int(np.searchsorted(cost, room_bytes, side="right"))
    if fit < len(times):
        agents, times, capped_by = agents[:fit], times[:fit], "bytes"
    steps = max(1, PLAYBACK_FRAMES - 1)
    return {"agents": agents, "times": times, "total": total, "capped_by": capped_by,
            "cap": cap, "window": BROADCAST_WINDOW_FRAMES * float(res.t_final) / steps,
            "window_frames": BROADCAST_WINDOW_FRAMES,
            "colours": [F.agent_colour(i) for i in range(res.n_agents)]}


def playback_from_vertices(res, vertices, frames: int = PLAYBACK_FRAMES) -> dict:
    """The playback store (the shape :func:`app.limits.response_budget.check_playback` accepts): exact
    states at ``frames`` uniform instants of ``[0, t_final]``, and the broadcasts the
    drawing marks (:func:`playback_broadcasts`), within the playback's byte cap
    (:data:`app.limits.response_budget.OUTPUT_BYTES`)."""
    t_final = float(res.t_final)
    grid = np.linspace(0.0, t_final, frames)
    x = _states_at(vertices, grid)
    lo = min(float(xs.min()) for _, xs in vertices)
    hi = max(float(xs.max()) for _, xs in vertices)
    nu = res.consensus_value
    out = {"t_final": t_final, "frames": x.round(10).tolist(), "labels": _labels(res),
           "lo": lo, "hi": hi, "nu": float(nu) if np.isfinite(nu) else None}
    empty = playback_broadcasts(res, 0, cap=0)
    room = OUTPUT_BYTES["playback"] - json_bytes({**out, "broadcasts": empty}) - _SLACK_BYTES
    out["broadcasts"] = playback_broadcasts(res, max(0, room))
    if json_bytes(out) > OUTPUT_BYTES["playback"]:        # never: the costs above are exact
        out["broadcasts"] = {**empty, "capped_by": "bytes"}
    return out


def _cap_raster(fig, points, ticks, n_broadcasts):
    """The raster within its tick budget; the rings of shared instants
    (:func:`consensus.drawing.raster.raster_figure`) do not take from it: they are put
    back on the ticks drawn only (the first ones in time)."""
    rings = [t for t in fig.data if t.name == "shared instant"]
    fig.data = [t for t in fig.data if t.name != "shared instant"]
    fig = cap_figure(fig, points, ticks, events=n_broadcasts)
    if rings:
        drawn = next((t for t in fig.data if t.name == "broadcasts"), None)
        last = float(np.max(drawn.x)) if drawn is not None and len(drawn.x) else -np.inf
        r = rings[0]
        keep = np.flatnonzero(np.asarray(r.x, dtype=float) <= last)[:ticks]
        if len(keep):
            fig.add_trace(r.update(x=np.asarray(r.x)[keep], y=np.asarray(r.y)[keep],
                                   customdata=np.asarray(r.customdata)[keep]))
    return fig


def distributed_outputs(res, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS,
                        ticks: int = RASTER_TICKS) -> dict:
    """The Simulate panels of one per-agent run: ``traj``, ``lyap`` (the disagreement),
    ``int`` (the event raster), ``stats`` and ``playback``, within the point budgets."""
    vertices = trajectory_vertices(res)
    head = f"{res.rule.id}: {res.n_broadcasts:,} broadcasts, {status_text(res)}"
    # a short title over a subtitle: one line of "State trajectories · seyboth: 134
    # broadcasts, converged" was clipped and overprinted at 1366×768 (issue 17, trap 4)
    traj = _compact(raster_figure(res, vertices, raster=False, fixed_height=False),
                    f"State trajectories<br><sup>{head}</sup>")
    raster = _compact(raster_figure(res, trajectories=False, fixed_height=False),
                      f"Event raster<br><sup>one row per agent, a tick per broadcast"
                      f"{' (○: shares its instant)' if res.n_shared else ''} · {head}</sup>")
    # every agent is a curve: with 200 agents, 800 points each (a Simulate curve's floor)
    # made 2 MB, beyond the output's cap, and the plot was not drawn at all; so the floor
    # is the agents' share of the figure's budget (80 each at 200 agents, min/max per
    # time bucket), never below a Compare panel's
    share = max(COMPARE_TRACE_POINTS, min(TRACE_POINTS, points // max(1, len(res.x_final))))
    return {
        "traj": cap_figure(traj, points, markers, floor=share, max_bytes=OUTPUT_BYTES["traj"]),
        "lyap": cap_figure(disagreement_figure(res, vertices), points, markers,
                           max_bytes=OUTPUT_BYTES["lyap"]),
        "int": _cap_raster(raster, points, ticks, res.n_broadcasts),
        "stats": shown(statistics_records(res)),     # the room's table (stats_view)
        "playback": playback_from_vertices(res, vertices),
    }


def budget_note(res) -> str | None:
    """A one-line note when the run did not converge."""
    if res.status == "converged":
        return None
    return f"{res.rule.id} stopped ({status_text(res)}): {res.message}; shown up to there"


def distributed_view(graph, rule_id, values, x0, t_end, tol, isolated=False) -> dict:
    """What the Simulate tab shows for a per-agent rule (figures as plotly JSON dicts),
    each output within its byte cap (:func:`app.compute.simulation.bounded`)."""
    from .simulation import bounded

    res = run_distributed(graph, rule_id, values, x0, t_end, tol)
    out = distributed_outputs(res)
    from .simulation import replayable

    return bounded({**out, "note": budget_note(res), "deterministic": replayable(res)})


def distributed_request(graph, rule_id, values, x0, t_end, tol) -> dict:
    """:func:`distributed_view`, in a low-priority child with a deadline for a heavy graph
    (as :func:`app.compute.simulation.simulate_request` does for the centralised rules)."""
    from .simulation import FIGURE_SECONDS, HEAVY_NICE, WALL_TIME, is_heavy

    if not is_heavy(graph):
        return distributed_view(graph, rule_id, values, x0, t_end, tol)
    from ..limits.isolate import run_with_deadline

    return run_with_deadline(distributed_view, graph, rule_id, values, x0, t_end, tol,
                             isolated=True, timeout=WALL_TIME + FIGURE_SECONDS, nice=HEAVY_NICE,
                             what="simulate")


def formula_markdown(rule_id) -> str:
    """Markdown (MathJax) of a per-agent rule's condition, with its source."""
    cls = DIST_RULES.get(rule_id)
    if cls is None:
        return ""
    graphs = "undirected, connected graphs" if cls.undirected_only else \
        "graphs with a spanning tree (digraphs: the reached value drifts from ξᵀx(0))"
    return (f"**{cls.source}** — {cls.name}  \n"
            f"per-agent (each agent from its own and its neighbours' broadcast values) · "
            f"for: {graphs} · sampled variant with h\n\n"
            f"$$ {cls.condition_tex or cls.condition} $$")
