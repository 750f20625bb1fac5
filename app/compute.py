"""Thin glue between the controls and the package: parse, call, build figures.

Everything here is a pure function of its arguments (no Dash, no globals),
so callbacks stay one-liners and the unit tests can call these directly.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from consensus import ParameterError, RULES, make_rule, random_x0, simulate
from consensus import presets
from consensus.analysis.bounds import lyapunov_rate
from consensus.drawing import figures as F
from consensus.limits import check_values

from .budget import FIGURE_POINTS, MARKER_POINTS, cap_figure, playback_frames
from .limits import MAX_EDGES, MAX_NODES, check_size
from .state import paper_x0

__all__ = ["parse_a", "parse_gamma", "parse_positive", "make_x0", "preset_graph", "relayout",
           "run_simulation", "simulation_outputs", "playback_payload", "check_size", "budget_note",
           "simulate_view", "simulate_request", "is_heavy",
           "MAX_EVENTS", "WALL_TIME", "COMPARE_WALL_TIME", "MAX_NODES", "MAX_EDGES"]

#: Per-request budget of one interactive run (events, wall-clock seconds).
MAX_EVENTS = 20_000
WALL_TIME = 3.0
#: Up to this many agents the continuous rule runs in the request itself (measured
#: <= 0.3 s for a 60-agent ring at any t_end); above, in a child process killed at
#: the budget (app/isolate.py), since the engine's continuous solver ignores it.
CONTINUOUS_INLINE_AGENTS = 60
#: Wall-clock budget of one Compare request, shared by all its rules.
COMPARE_WALL_TIME = 6.0
#: The dashboard's size caps and their check live in :mod:`app.limits` (re-exported here).


def budget_note(res) -> str | None:
    """A one-line note when a run did not converge (e.g. stopped by the request's budget)."""
    if res.status == "converged":
        return None
    if res.status in ("budget", "max_events"):
        return f"{res.rule.id} stopped early ({res.status}): {res.message}; shown up to there"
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
    from consensus.rules.base import check_gamma

    return check_gamma(value)


def parse_positive(name, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a positive number, got {value!r}") from None
    if not (v > 0) or not math.isfinite(v):
        raise ParameterError(f"{name}: must be a positive finite number, got {value!r}")
    return v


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


def make_x0(graph, mode: str, seed, text: str | None):
    """Initial state and a note: ('paper' | 'random' | 'edit').

    Returns ``(x0 list, note or None)``; raises ``ParameterError`` on bad
    edited values (the caller keeps the last good x0).
    """
    m = graph.n_agents
    if mode == "edit":
        try:
            vals = [float(p) for p in str(text or "").replace(";", ",").split(",") if p.strip()]
        except ValueError:
            raise ParameterError("x0: values must be numbers separated by commas") from None
        if len(vals) != m:
            raise ParameterError(f"x0: has {len(vals)} values but the graph has {m} agents")
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError("x0: values must be finite")
        check_values(vals, "x0")            # |x| in [1e-60, 1e60] or 0 (consensus.limits)
        return vals, None
    if mode == "paper":
        x0 = paper_x0(graph.name, m)
        if x0 is not None:
            return x0, f"paper's x(0) for {graph.name.replace('example', 'Example ')}"
        note = "the paper gives x(0) only for Examples 1-2: random x(0) used"
    else:
        note = None
    try:
        s = int(seed or 0)
    except (TypeError, ValueError):
        raise ParameterError(f"seed: must be an integer, got {seed!r}") from None
    return [round(float(v), 4) for v in random_x0(m, s)], note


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
    if RULES[rule_id].uses_a and a_val is not None:
        params["a"] = a_val
    rule = make_rule(rule_id, **params)
    wall = min(float(max_wall_time), WALL_TIME)
    if RULES[rule_id].mode == "continuous" and graph.n_agents > CONTINUOUS_INLINE_AGENTS \
            and not isolated:
        # the engine's continuous solver ignores max_wall_time (issue 11.6): a child
        # process with a hard deadline keeps the request within its budget
        from .isolate import run_with_deadline

        return run_with_deadline(simulate, graph, rule, x0, t_end=t_end, tol=tol,
                                 max_events=MAX_EVENTS, max_wall_time=wall, timeout=wall,
                                 what=f"{rule_id}")
    return simulate(graph, rule, x0, t_end=t_end, tol=tol, max_events=MAX_EVENTS,
                    max_wall_time=wall, digits=digits)


#: Seconds the figure building after a heavy run may take (in its child, app/isolate.py).
FIGURE_SECONDS = 4.0
#: Niceness added to the child that runs a heavy request.
HEAVY_NICE = 5


def is_heavy(graph) -> bool:
    """Whether requests on ``graph`` run in a child process (above 60 agents or 600 links)."""
    from .validation import HEAVY_AGENTS, HEAVY_LINKS

    return graph.n_agents > HEAVY_AGENTS or graph.n_edges > HEAVY_LINKS


def simulate_view(graph, rule_id, gamma, a, x0, t_end, tol, isolated=False) -> dict:
    """What the Simulate tab shows for one run: the three figures, the statistics, the
    playback store and the budget note (figures as plotly JSON when ``isolated``)."""
    res = run_simulation(graph, rule_id, gamma, a, x0, t_end, tol, isolated=isolated)
    out = simulation_outputs(res)
    if isolated:
        out = {k: (v.to_plotly_json() if k != "stats" else v) for k, v in out.items()}
    return {**out, "playback": playback_payload(res), "note": budget_note(res)}


def simulate_request(graph, rule_id, gamma, a, x0, t_end, tol) -> dict:
    """:func:`simulate_view`, in a low-priority child with a deadline for a heavy graph."""
    if not is_heavy(graph):
        return simulate_view(graph, rule_id, gamma, a, x0, t_end, tol)
    from .isolate import run_with_deadline

    return run_with_deadline(simulate_view, graph, rule_id, gamma, a, x0, t_end, tol,
                             isolated=True, timeout=WALL_TIME + FIGURE_SECONDS,
                             nice=HEAVY_NICE, what="simulate")


def _tau0(res):
    rule, d = res.rule, res.graph.diagnostics
    if rule.family != "error_norm" or not d.strongly_connected:
        return None
    a = res.extras.get("a")
    a = None if a is None else float(np.atleast_1d(a)[-1])
    t = d.tau0(rule.gamma, a)
    return t if np.isfinite(t) else None


def simulation_outputs(res, points: int = FIGURE_POINTS, markers: int = MARKER_POINTS) -> dict:
    """The four panels of the Simulate tab for one result, thinned to the point budgets
    (:func:`app.budget.cap_figure`)."""
    d = res.graph.diagnostics
    a = res.extras.get("a")
    rate = lyapunov_rate(res.rule, d, a=None if a is None else np.atleast_1d(a))
    t_range = [0.0, float(res.t_final)]
    stats = F.statistics_table(res).to_dict("records")
    return {
        "traj": cap_figure(F.trajectories_figure(res, t_range=t_range), points, markers),
        "lyap": cap_figure(F.lyapunov_figure(res, rate, t_range=t_range), points, markers),
        "int": cap_figure(F.intervals_figure(res, _tau0(res), t_range=t_range), points, markers),
        "stats": stats,
    }


def playback_payload(res) -> dict:
    """What the playback needs in the browser store: :data:`app.budget.PLAYBACK_FRAMES` exact
    states on a uniform grid (:func:`app.budget.playback_frames`), not the whole record."""
    return playback_frames(res)
