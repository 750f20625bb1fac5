"""CLI helpers for the per-agent rules (``simulate --rule dfj-dist|seyboth|dfj-dyn|seyboth-dyn``).

:mod:`consensus.cli.commands` calls :func:`add_arguments` on the ``simulate`` parser
and hands a run to :func:`run_simulate` when the rule id is a distributed
one; parsing and formatting live here so the main CLI stays small.
"""

from __future__ import annotations

import json
import sys

from ..errors import ParameterError
from ..distributed.ids import is_distributed

__all__ = ["add_arguments", "add_rule_arguments", "run_simulate", "is_distributed", "announce_compiling",
           "format_result", "flag_values", "check_flags", "add_sweep_arguments",
           "run_sweep_figure"]

_FLOAT_FLAGS = ("sigma", "c0", "c1", "alpha", "beta", "theta", "period")


def add_arguments(q) -> None:
    """The per-agent rules' flags on ``simulate`` (refused with a centralised rule)."""
    g = add_rule_arguments(q)
    g.add_argument("--summary", action="store_true",
                   help="with --json: leave out the lists (broadcasts, event_times, x0, "
                        "x_final, ...); a centralised rule then records no trajectory "
                        "(O(m) memory however many events)")


def add_rule_arguments(q):
    """The per-agent rules' parameter flags (``simulate`` and ``figure``); returns the group."""
    g = q.add_argument_group("per-agent rules (dfj-dist, seyboth, dfj-dyn, seyboth-dyn)")
    g.add_argument("--sigma", default=None, help="sigma in (0, 1) for every agent (default 0.5)")
    g.add_argument("--c0", default=None, help="seyboth: c0 >= 0 (default 0)")
    g.add_argument("--c1", default=None, help="seyboth: c1 >= 0 (default 1)")
    g.add_argument("--alpha", default=None, help="seyboth: 0 < alpha < lambda_2 (default lambda_2/2)")
    g.add_argument("--beta", default=None, help="dynamic rules: beta > 0 (default 1)")
    g.add_argument("--theta", default=None, help="dynamic rules: theta > 0 (default 1)")
    g.add_argument("--period", default=None, metavar="H",
                   help="sampled variant: check the condition only at t = n H")
    g.add_argument("--ties", default=None, choices=("simultaneous", "sequential"),
                   help="agents due at the same instant: 'simultaneous' (default; each decides "
                        "from the values held just before it, then a cascade; sampled: once "
                        "per sample) or 'sequential' (one at a time, lowest index first, the "
                        "engine before issue 21); a --scenario file without it: sequential")
    return g


def _number(flag, text):
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ParameterError(f"--{flag}: {text!r} is not a number") from None


def flag_values(args) -> dict:
    """The per-agent flags that were given, as numbers (``--a`` only when not ``auto``)."""
    out = {}
    for flag in _FLOAT_FLAGS:
        v = getattr(args, flag, None)
        if v is not None:
            out[flag] = _number(flag, v)
    a = getattr(args, "a", None)
    if a is not None and str(a).lower() != "auto":
        out["a"] = _number("a", a)
    return out


def check_flags(args, rule_id) -> dict:
    """The flags of a per-agent rule run; refuses foreign ones (``--gamma``, a flag the
    rule does not have) with the flag's name."""
    from dataclasses import fields

    if getattr(args, "gamma", None) is not None:
        raise ParameterError(f"--gamma: rule {rule_id} has no gamma (use --sigma, --c0, ...)")
    from ..distributed.rules import DIST_RULES

    cls = DIST_RULES[rule_id]
    allowed = {f.name for f in fields(cls)}
    out = flag_values(args)
    for flag in out:
        if flag not in allowed:
            only = " (only dfj-dist, dfj-dyn)" if flag == "a" else ""
            raise ParameterError(f"--{flag}: not a parameter of rule {rule_id}{only}")
    return out


def announce_compiling() -> None:
    """Say on stderr, before a per-agent run, that numba compiles the engine's kernels first
    (the first run after an installation: tens of seconds; later runs load them from
    numba's cache)."""
    from ..distributed.engine import kernels_cached

    if not kernels_cached():
        print("etc-consensus: compiling (once) the per-agent engine's kernels with numba; "
              "later runs load them from its cache", file=sys.stderr, flush=True)


def run_simulate(args, scenario) -> int:
    """``simulate`` for a per-agent rule: exact asynchronous engine, JSON or text.

    ``scenario`` (:class:`~consensus.readwrite.scenario.Scenario`) already merges
    ``--scenario FILE`` with the flags."""
    from ..distributed.engine import simulate_distributed
    from ..readwrite.io import read_graph

    if getattr(args, "digits", None) is not None:
        raise ParameterError("--digits: the multiprecision oracle covers the centralised rules only")
    from . import budget, progress

    wall = budget.max_wall(args)
    what = f"simulate --rule {scenario.rule}"
    with budget.hard_stop(wall, what), progress.clock(what, wall, progress.wanted(args)):
        g = read_graph(args.graph, kind=args.kind) if (getattr(args, "kind", None) and args.graph) \
            else scenario.build_graph(allow_files=True)
        announce_compiling()
        res = simulate_distributed(g, scenario.build_rule(), scenario.initial_state(g),
                                   t_end=scenario.t_end, tol=scenario.tol,
                                   max_events=args.max_events, ties=scenario.ties,
                                   max_wall_time=wall,
                                   check_roundoff=not getattr(args, "no_roundoff_check", False))
    if getattr(args, "save_scenario", None):
        try:
            with open(args.save_scenario, "w", encoding="utf-8") as fh:
                fh.write(scenario.to_json())
        except OSError as exc:
            raise ParameterError(f"--save-scenario: cannot write {args.save_scenario} "
                                 f"({exc.strerror})") from None
    if args.csv:
        import pandas as pd

        try:
            cols = {"agent": res.broadcast_agents, "time": res.broadcast_times,
                    "value": res.broadcast_values, "step": res.broadcast_steps}
            if res.horizon is not None:       # the decision horizon (issue 24), per broadcast
                cols["decided"] = res.broadcast_decided()
            pd.DataFrame(cols).to_csv(args.csv, index=False)
        except OSError as exc:
            raise ParameterError(f"--csv: cannot write {args.csv} ({exc.strerror})") from None
    if args.json:
        out = res.to_dict(summary=args.summary)
        out["x0_source"] = scenario.initial_state_source(g)
        print(json.dumps(out))
    else:
        print(format_result(res))
        print(f"x(0)        {scenario.initial_state_source(g)}")
    return 0


#: Broadcasts of a figure's run unless ``--max-events`` says otherwise.
FIGURE_MAX_EVENTS = 20_000


def run_figure(args, scenario) -> int:
    """``figure`` for a per-agent rule: ``--kind raster`` (default: trajectories above,
    one row of broadcast ticks per agent below) or ``--kind trajectories``."""
    from ..distributed.engine import simulate_distributed
    from ..distributed.replay import trajectory_vertices
    from ..drawing.raster import raster_figure
    from ..readwrite.export import write_figure

    kind = args.figure_kind or "raster"
    if kind == "sweep":
        return run_sweep_figure(args, scenario)
    if kind not in ("raster", "trajectories"):
        raise ParameterError(f"--kind: a per-agent rule draws raster, trajectories or sweep, "
                             f"not {kind}")
    for flag, value in (("--sweep-param", args.sweep_param), ("--values", args.values)):
        if value is not None:
            raise ParameterError(f"{flag}: only with --kind sweep")
    g = scenario.build_graph(allow_files=True)
    max_events = FIGURE_MAX_EVENTS if args.max_events is None else int(args.max_events)
    if max_events < 1:
        raise ParameterError(f"--max-events: must be >= 1, got {max_events}")
    agents = None
    if args.agents:
        labels = [str(v) for v in getattr(g, "labels", None) or range(1, g.n_agents + 1)]
        index = {lab: i for i, lab in enumerate(labels)}
        agents = []
        for a in args.agents.split(","):
            key = a.strip()
            if key not in index:
                raise ParameterError(f"--agents: no agent labelled {key!r}")
            agents.append(index[key])
    announce_compiling()
    res = simulate_distributed(g, scenario.build_rule(), scenario.initial_state(g),
                               t_end=scenario.t_end, tol=scenario.tol, max_events=max_events,
                               ties=scenario.ties)
    vertices = trajectory_vertices(res, agents)
    fig = raster_figure(res, vertices, agents=agents, title=args.title,
                        raster=kind == "raster")
    path = write_figure(fig, args.out, width=args.width, height=args.height)
    print(f"wrote {path}: {res.n_broadcasts} broadcasts, {res.status}")
    return 0


def add_sweep_arguments(q) -> None:
    """``figure --kind sweep`` of a per-agent rule: which parameter, which values."""
    g = q.add_argument_group("per-agent sweep (figure --kind sweep --rules seyboth ...)")
    g.add_argument("--sweep-param", default=None, metavar="NAME",
                   help="the parameter to sweep: sigma, c0, c1, alpha, beta, theta or period "
                        "(default sigma for dfj-*, alpha for seyboth-*)")
    g.add_argument("--values", default=None, metavar="V1,V2,...",
                   help="its values, each admissible on the graph (default: 9 across its range)")


def run_sweep_figure(args, scenario) -> int:
    """``figure --kind sweep`` for a per-agent rule: a Monte Carlo sweep of one of its
    parameters (:func:`consensus.analysis.parameter_sweep.parameter_sweep`), drawn by
    :func:`consensus.drawing.sweep_figures.parameter_sweep_figure`. The rule's other flags
    (``--sigma``, ``--c0``, ...) fix the other parameters."""
    from ..analysis.parameter_sweep import parameter_sweep
    from ..drawing.sweep_figures import parameter_sweep_figure
    from ..readwrite.export import write_figure
    from ..readwrite.spec import parse_vector

    if args.gammas is not None:
        raise ParameterError(f"--gammas: rule {scenario.rule} has no gamma; give the swept "
                             "values with --values (and the parameter with --sweep-param)")
    if args.agents:
        raise ParameterError("--agents: a sweep shows means over all agents")
    if args.runs < 1:
        raise ParameterError(f"--runs: must be >= 1, got {args.runs}")
    max_events = FIGURE_MAX_EVENTS if args.max_events is None else int(args.max_events)
    if max_events < 1:
        raise ParameterError(f"--max-events: must be >= 1, got {max_events}")
    values = None if args.values is None else parse_vector(args.values, "--values").tolist()
    g = scenario.build_graph(allow_files=True)
    announce_compiling()
    df = parameter_sweep(g, scenario.rule, args.sweep_param, values, runs=args.runs,
                         seed=scenario.seed or 0, t_end=scenario.t_end, tol=scenario.tol,
                         max_events=max_events, **(scenario.params or {}))
    parameter = df.columns[0]
    title = args.title or (f"{scenario.rule} on {getattr(g, 'name', '') or 'graph'}: "
                           f"{parameter} sweep, mean of {args.runs} runs")
    path = write_figure(parameter_sweep_figure(df, parameter, title=title), args.out,
                        width=args.width, height=args.height)
    reached = float(df["reached"].mean())
    print(f"wrote {path}: {len(df)} values of {parameter} x {args.runs} runs, "
          f"{reached:.0%} of the runs reached T1")
    return 0


def format_result(res) -> str:
    """A few lines for the terminal."""
    d = res.to_dict(summary=True)
    per = res.per_agent_events
    lines = [
        f"rule      {res.rule.id}: {res.rule.source}",
        f"condition {res.rule.condition}" + (f", sampled every {res.rule.period:g}"
                                             if res.rule.period else ""),
        "params    " + ", ".join(f"{k}={v}" for k, v in d["parameters"].items()
                                 if k not in ("degree", "k")),
        f"status    {res.status}: {res.message}",
        f"T1        {res.T1:.6g}   broadcasts after t = 0 {res.n_broadcasts}   distinct "
        f"instants after t = 0 {len(res.event_times)}",
        f"ties      {res.ties}: {res.n_shared} broadcasts share their instant, at most "
        f"{int(res.steps.max()) + 1 if res.n_broadcasts else 0} steps at one instant",
        f"value     reached {res.consensus_value:.12g}, xi^T x(0) {res.reference:.12g}, "
        f"drift {res.drift:.3g}",
        f"per agent broadcasts min {per.min() if len(per) else 0}, max "
        f"{per.max() if len(per) else 0}; min inter-event {res.min_inter_event.min():.4g}",
    ]
    if res.horizon is not None:
        lines.append(f"horizon   {res.horizon_text()}")
    return "\n".join(lines)

