"""Thin glue between the controls and the package: parse, call, build figures.

Everything here is a pure function of its arguments (no Dash, no globals),
so callbacks stay one-liners and the unit tests can call these directly.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from consensus import ParameterError, RULES, make_rule, random_x0, simulate
from consensus.network import presets
from consensus.network.presets import paper_example
from consensus.centralised.result import zeno_interval_bound
from consensus.analysis.bounds import lyapunov_rate
from consensus.drawing import figures as F
from consensus.limits import check_values

from .agent_view import ALL_AGENTS_UP_TO, AgentsView, band_traces, picked_columns
from .stats_view import shown
from ..limits.response_budget import FIGURE_POINTS, MARKER_POINTS, OUTPUT_BYTES, cap_figure, json_bytes, playback_frames
from ..limits.caps import MAX_EDGES, MAX_NODES, check_size
from ..state import paper_x0

__all__ = ["parse_a", "parse_gamma", "parse_positive", "parse_seed", "a_range_text", "make_x0",
           "paper_example", "check_x0_values", "preset_graph", "relayout",
           "run_simulation", "simulation_outputs", "playback_payload", "check_size", "budget_note",
           "simulate_view", "simulate_request", "is_heavy", "trajectories_view", "bounded",
           "MAX_EVENTS", "WALL_TIME", "CHECK_WALL_TIME", "COMPARE_WALL_TIME", "MAX_NODES", "MAX_EDGES"]

#: Per-request budget of one interactive run (events, wall-clock seconds).
MAX_EVENTS = 20_000
WALL_TIME = 3.0
#: Wall-clock budget of one run's round-off check (issue 24), beside the run's own: the noise
#: twin costs about one more run (measured 4-20 ms on Examples 1-2); a run the twin hands to
#: the multiprecision oracle (4 oracle runs, ~2.1 s CPU on issue 24's 7-agent Corollary 6
#: case) needs seconds. Where the budget stops the check, the statistics say so.
CHECK_WALL_TIME = 3.0
#: Up to this many agents the continuous rule runs in the request itself (measured
#: <= 0.3 s for a 60-agent ring at any t_end); above, in a child process killed at
#: the budget (app/limits/isolate.py), since the engine's continuous solver ignores it.
CONTINUOUS_INLINE_AGENTS = 60
#: Wall-clock budget of one Compare request, shared by all its rules.
COMPARE_WALL_TIME = 6.0
#: The dashboard's size caps and their check live in :mod:`app.limits.caps` (re-exported here).


def answer_budgets() -> tuple:
    """The budgets an answer depends on besides its inputs, as they stand now (part of an
    answer's cache key: app.compute.answer_cache)."""
    import sys

    me = sys.modules[__name__]
    return tuple(getattr(me, name, None) for name in
                 ("MAX_EVENTS", "WALL_TIME", "CHECK_WALL_TIME", "FIGURE_POINTS", "MARKER_POINTS",
                  "OUTPUT_BYTES"))


def replayable(res) -> bool:
    """Whether the same request gives this answer again: not when a wall-time budget cut
    the run, its round-off check or an oracle re-run (every such stop says "wall-time
    budget" in the run's message), since a busier machine stops them elsewhere."""
    return res.status != "budget" and "wall-time budget" not in str(res.message)


def budget_note(res) -> str | None:
    """A one-line note when a run did not converge (e.g. stopped by the request's budget)."""
    if res.status == "converged":
        return None
    if res.status in ("budget", "max_events"):
        return f"{res.rule.theorem} stopped early ({res.status}): {res.message}; shown up to there"
    return f"{res.status}: {res.message}"

_GENERATORS = MappingProxyType({
    "ring": lambda n, s: presets.directed_ring(n),
    "star": lambda n, s: presets.star(n),
    "tree": lambda n, s: presets.random_spanning_tree_digraph(n, seed=s),
    "scc": lambda n, s: presets.random_strongly_connected(n, seed=s),
    "sym": lambda n, s: presets.random_symmetric(n, seed=s),
})


def parse_gamma(value) -> float:
    """gamma from a form field, validated by the package's own rule."""
    from consensus.centralised.rules.base import check_gamma

    return check_gamma(value)


def parse_positive(name, value) -> float:
    """A positive finite number from a form field, else a message naming ``name`` and the range."""
    if value is None or (isinstance(value, str) and not value.strip()):
        raise ParameterError(f"{name}: is empty; enter a number > 0")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a number > 0, got {value!r}") from None
    if not (v > 0) or not math.isfinite(v):
        raise ParameterError(f"{name}: must be a finite number > 0, got {v:g}")
    return v


#: Seeds of the random x(0): what numpy's generator takes, as a whole number the field shows.
MAX_SEED = 2**32 - 1


def parse_seed(value, name: str = "x(0) seed") -> int:
    """A seed from a form field: a whole number from 0 to :data:`MAX_SEED` (never rounded)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return 0
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if not (math.isfinite(v) and v == int(v) and 0 <= v <= MAX_SEED):
        raise ParameterError(f"{name}: must be a whole number from 0 to {MAX_SEED}, got {value!r}")
    return int(v)


def a_range_text(d) -> str:
    """The admissible range of ``a`` on this graph (Theorem 1 / Theorem 4), as text."""
    if d.strongly_connected:
        return f"0 < a < 2λ₂/β_m = {d.a_range[1]:.4g}"
    ranges = ", ".join(f"(0, {b.a_max:.4g})" for b in d.blocks if math.isfinite(b.a_max))
    return f"one a^k per SCC in PF order with 0 < a^k < 2ρ₂(−Q^k)/ρ(Q̂^k): {ranges}"


def parse_a(text):
    """'auto' (or blank) -> None; a number, or comma-separated numbers (one per SCC)."""
    if text is None:
        return None
    t = str(text).strip().lower()
    if t in ("", "auto"):
        return None
    try:
        vals = [float(p) for p in t.replace(";", ",").split(",") if p.strip()]
    except ValueError:
        raise ParameterError(f"a: must be 'auto', a number or one number per SCC, got {text!r}") from None
    if not vals:
        return None
    if not all(math.isfinite(v) for v in vals):
        raise ParameterError(f"a: must be finite, got {text!r}")
    return vals[0] if len(vals) == 1 else tuple(vals)


def check_x0_values(graph, vals) -> list:
    """``vals`` if every value is within the package's accepted range, else a message
    naming the agent and the range (:func:`consensus.limits.check_values`)."""
    from consensus.limits import VALUE_MAX as MAX_ABS, VALUE_MIN as MIN_ABS

    for lab, v in zip(graph.labels, vals):
        if v != 0 and not (MIN_ABS <= abs(v) <= MAX_ABS):
            raise ParameterError(f"x(0): agent {lab}'s value {v:g} is outside the accepted range "
                                 f"|x| ∈ [{MIN_ABS:g}, {MAX_ABS:g}] (or 0)")
    check_values(vals, "x0")
    return vals


def make_x0(graph, mode: str, seed, text: str | None):
    """Initial state and a note: ('paper' | 'random' | 'edit').

    Returns ``(x0 list, note or None)``; raises ``ParameterError`` on bad
    edited values or a bad seed (the caller keeps the last good x0). "paper"
    on a graph that is not one of the paper's examples (:func:`paper_example`)
    draws a random x(0) and says so; the caller switches the radio to "random".
    """
    m = graph.n_agents
    if mode == "edit":
        try:
            vals = [float(p) for p in str(text or "").replace(";", ",").split(",") if p.strip()]
        except ValueError:
            raise ParameterError("x(0): values must be numbers separated by commas") from None
        if len(vals) != m:
            raise ParameterError(f"x(0): has {len(vals)} values but the graph has {m} agents")
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError("x(0): values must be finite numbers")
        return check_x0_values(graph, vals), None
    s = parse_seed(seed)
    if mode == "paper":
        example = paper_example(graph)
        if example is not None:
            return paper_x0(example, m), f"paper's x(0) for {example.replace('example', 'Example ')}"
        note = (f"the paper gives x(0) only for its Examples 1 and 2 (this graph is neither): "
                f"random x(0), seed {s}")
    else:
        note = None
    # full precision: the seed's x(0) is the CLI's and the API's, bit for bit
    # (random_x0(m, seed)); only the box shows it rounded (initial_state)
    return [float(v) for v in random_x0(m, s)], note


def preset_graph(name: str, n=6, seed=0):
    """A preset or generated graph (validated by the package)."""
    if name == "example1":
        return presets.example1()
    if name == "example2":
        return presets.example2()
    if name not in _GENERATORS:
        raise ParameterError(f"preset: unknown preset {name!r}")
    try:
        n = int(n)
        seed = int(seed or 0)
    except (TypeError, ValueError):
        raise ParameterError("preset: size and seed must be integers") from None
    if n > 60:
        raise ParameterError(f"n: the dashboard draws at most 60 agents, got {n}")
    return _GENERATORS[name](n, seed)


def relayout(graph, method: str):
    """New drawing positions computed server-side with networkx."""
    import networkx as nx

    if method in (None, "keep"):
        return graph
    g = nx.DiGraph()
    g.add_nodes_from(range(graph.n_agents))
    g.add_edges_from((s, t) for s, t, _ in graph.edges())
    u = g.to_undirected()
    if method == "circular":
        pos = nx.circular_layout(u)
    elif method == "spring":
        pos = nx.spring_layout(u, seed=0)
    elif method == "kamada_kawai":
        pos = nx.kamada_kawai_layout(u) if graph.n_agents > 1 else {0: (0, 0)}
    elif method == "shell":
        shells = [list(map(int, s)) for s in graph.diagnostics.sccs[::-1]]
        pos = nx.shell_layout(u, nlist=shells)
    elif method == "spectral":
        pos = nx.spectral_layout(u) if graph.n_agents > 2 else nx.circular_layout(u)
    else:
        raise ParameterError(f"layout: unknown layout {method!r}")
    return graph.with_(positions={lab: (float(pos[i][0]), float(pos[i][1]))
                                  for i, lab in enumerate(graph.labels)})


def run_simulation(graph, rule_id: str, gamma, a, x0, t_end, tol, max_wall_time=WALL_TIME,
                   isolated=False, digits=None):
    """One interactive run within the request's budget (raises ``ConsensusError`` on bad input).

    Stops at :data:`MAX_EVENTS` triggering instants or ``max_wall_time``
    seconds (status ``"max_events"`` / ``"budget"``), whichever comes first.
    ``isolated``: already in a child process with a deadline (no second child
    for the continuous rule). ``digits``: the multiprecision oracle (Compare's
    "same rule at 50 digits" line).
    """
    check_size(graph)
    if rule_id not in RULES:
        raise ParameterError(f"rule: choose a rule (got {rule_id!r})")
    gamma = parse_gamma(gamma)
    t_end = parse_positive("t_end", t_end)
    tol = parse_positive("tol", tol)
    params = {"gamma": gamma}
    a_val = parse_a(a)
    if a_val is not None and not all(v > 0 for v in np.atleast_1d(a_val)):
        raise ParameterError(f"a: must be 'auto' or {a_range_text(graph.diagnostics)}, "
                             f"got {a!r}")
    if RULES[rule_id].uses_a and a_val is not None:
        params["a"] = a_val
    rule = make_rule(rule_id, **params)
    wall = min(float(max_wall_time), WALL_TIME)
    if RULES[rule_id].mode == "continuous" and graph.n_agents > CONTINUOUS_INLINE_AGENTS \
            and not isolated:
        # the engine's continuous solver ignores max_wall_time (issue 11.6): a child
        # process with a hard deadline keeps the request within its budget
        from ..limits.isolate import run_with_deadline

        return run_with_deadline(simulate, graph, rule, x0, t_end=t_end, tol=tol,
                                 max_events=MAX_EVENTS, max_wall_time=wall, timeout=wall,
                                 what=f"{rule_id}")
    # the CLI's run: the round-off check (noise twin, the oracle where round-off is
    # amplified, the decision horizon) within the same budget (issue 24)
    return simulate(graph, rule, x0, t_end=t_end, tol=tol, max_events=MAX_EVENTS,
                    max_wall_time=wall, digits=digits,
                    check_wall_time=CHECK_WALL_TIME * wall / WALL_TIME,
                    roundoff_threads=1)      # a web worker does not take a second core


#: Seconds the figure building after a heavy run may take (in its child, app/limits/isolate.py).
FIGURE_SECONDS = 4.0
#: Niceness added to the child that runs a heavy request.
HEAVY_NICE = 5


def is_heavy(graph) -> bool:
    """Whether requests on ``graph`` run in a child process (above 60 agents or 600 links)."""
    from ..limits.validation import HEAVY_AGENTS, HEAVY_LINKS

    return graph.n_agents > HEAVY_AGENTS or graph.n_edges > HEAVY_LINKS


def simulate_view(graph, rule_id, gamma, a, x0, t_end, tol, isolated=False, agents=None) -> dict:
    """What the Simulate tab shows for one run: the three figures, the statistics, the
    playback store and the budget note (figures as plotly JSON dicts), each
    within its byte cap (:func:`bounded`)."""
    res = run_simulation(graph, rule_id, gamma, a, x0, t_end, tol, isolated=isolated)
    out = simulation_outputs(res, agents=agents)
    return bounded({**out, "playback": playback_payload(res), "note": budget_note(res),
                    "deterministic": replayable(res)})


def simulate_request(graph, rule_id, gamma, a, x0, t_end, tol, agents=None) -> dict:
    """:func:`simulate_view`, in a low-priority child with a deadline for a heavy graph."""
    if not is_heavy(graph):
        return simulate_view(graph, rule_id, gamma, a, x0, t_end, tol, agents=agents)
    from ..limits.isolate import run_with_deadline

    return run_with_deadline(simulate_view, graph, rule_id, gamma, a, x0, t_end, tol,
                             isolated=True, agents=agents,
                             timeout=WALL_TIME + CHECK_WALL_TIME + FIGURE_SECONDS,
                             nice=HEAVY_NICE, what="simulate")


def trajectories_view(res, agents=None, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS):
    """The States figure: every agent up to :data:`app.compute.agent_view.ALL_AGENTS_UP_TO`, else a
    band per SCC (exact min-max envelope and mean) plus the agents picked in the chooser
    (``agents``: labels), thinned to the budgets (:func:`app.limits.response_budget.cap_figure`)."""
    cols = picked_columns(res, agents)
    many = len(res.recorded_agents) > ALL_AGENTS_UP_TO
    fig = F.trajectories_figure(AgentsView(res, cols), t_range=[0.0, float(res.t_final)])
    if many:
        bands = band_traces(res)
        fig.add_traces(bands)
        k = len(bands)
        fig.data = fig.data[-k:] + fig.data[:-k]        # bands under the single agents
        fig.add_annotation(
            text=(f"{len(res.recorded_agents)} agents: band per SCC"
                  + (f", agents {', '.join(res.graph.labels[int(res.recorded_agents[c])] for c in cols)}"
                     if cols else "; pick agents in the chooser")),
            xref="paper", yref="paper", x=0, y=1.0, xanchor="left", yanchor="bottom",
            showarrow=False, font=dict(size=11, color="#52606d"), name="agents")
    return cap_figure(fig, points, markers, events=_events(res), max_bytes=OUTPUT_BYTES["traj"])


def _events(res):
    return None if res.is_continuous else int(len(res.event_times))


def simulation_outputs(res, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS,
                       agents=None) -> dict:
    """The four panels of the Simulate tab for one result, thinned to the point budgets
    (:func:`app.limits.response_budget.cap_figure`); ``agents``: the chooser's labels."""
    d = res.graph.diagnostics
    a = res.extras.get("a")
    rate = lyapunov_rate(res.rule, d, a=None if a is None else np.atleast_1d(a))
    t_range = [0.0, float(res.t_final)]
    stats = shown(F.statistics_table(res).to_dict("records"))
    ev = _events(res)
    return {
        "traj": trajectories_view(res, agents, points, markers),
        "lyap": cap_figure(F.lyapunov_figure(res, rate, t_range=t_range), points, markers, events=ev,
                           max_bytes=OUTPUT_BYTES["lyap"]),
        "int": cap_figure(F.intervals_figure(res, zeno_interval_bound(res), t_range=t_range), points, markers,
                          events=ev, max_bytes=OUTPUT_BYTES["int"]),
        "stats": stats,
    }


def bounded(out: dict) -> dict:
    """``out`` with any output beyond its byte cap (:data:`app.limits.response_budget.OUTPUT_BYTES`) replaced
    by a message (a figure) or a one-row table: the budgets keep every output below its
    cap, this makes sure nothing larger is ever sent.

    Figures come back as plotly JSON dicts (what Dash sends for a ``figure``): each is
    converted once here, where its size is measured, not a second time by Dash."""
    res = {k: (v.to_plotly_json() if hasattr(v, "to_plotly_json") else v) for k, v in out.items()}
    for key, cap in OUTPUT_BYTES.items():
        if key not in res:
            continue
        size = json_bytes(res[key])
        if size <= cap:
            continue
        text = f"{key}: {size:,} bytes is beyond this output's cap of {cap:,} bytes: not drawn"
        if key == "stats":
            res[key] = [{"quantity": "statistics", "value": text}]
        elif key == "playback":
            res[key] = None
        else:
            res[key] = F.empty_figure(text).to_plotly_json()
    return res


def playback_payload(res) -> dict:
    """What the playback needs in the browser store: :data:`app.limits.response_budget.PLAYBACK_FRAMES` exact
    states on a uniform grid (:func:`app.limits.response_budget.playback_frames`), not the whole record."""
    return playback_frames(res)
