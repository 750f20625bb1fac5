"""CLI helpers for the per-agent rules (``simulate --rule dfj-dist|seyboth|dfj-dyn|seyboth-dyn``).

:mod:`consensus.cli` calls :func:`add_arguments` on the ``simulate`` parser
and hands a run to :func:`run_simulate` when the rule id is a distributed
one; parsing and formatting live here so the main CLI stays small.
"""

from __future__ import annotations

import json

from .errors import ParameterError
from .rules.distributed import DIST_RULES, is_distributed

__all__ = ["add_arguments", "run_simulate", "is_distributed", "format_result"]

_FLOAT_FLAGS = ("sigma", "c0", "c1", "alpha", "beta", "theta", "period")


def add_arguments(q) -> None:
    """The per-agent rules' flags (ignored by the centralised rules)."""
    g = q.add_argument_group("per-agent rules (dfj-dist, seyboth, dfj-dyn, seyboth-dyn)")
    g.add_argument("--sigma", default=None, help="sigma in (0, 1) for every agent (default 0.5)")
    g.add_argument("--c0", default=None, help="seyboth: c0 >= 0 (default 0)")
    g.add_argument("--c1", default=None, help="seyboth: c1 >= 0 (default 1)")
    g.add_argument("--alpha", default=None, help="seyboth: 0 < alpha < lambda_2 (default lambda_2/2)")
    g.add_argument("--beta", default=None, help="dynamic rules: beta > 0 (default 1)")
    g.add_argument("--theta", default=None, help="dynamic rules: theta > 0 (default 1)")
    g.add_argument("--period", default=None, metavar="H",
                   help="sampled variant: check the condition only at t = n H")
    g.add_argument("--summary", action="store_true",
                   help="with --json: leave out the lists (broadcasts, event_times, ...)")


def _number(flag, text):
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ParameterError(f"--{flag}: {text!r} is not a number") from None


def rule_params(args, rule_id) -> dict:
    """The rule's parameters from the flags (``None``: default); refuses foreign ones."""
    from dataclasses import fields

    cls = DIST_RULES[rule_id]
    allowed = {f.name for f in fields(cls)}
    out = {}
    for flag in _FLOAT_FLAGS:
        v = getattr(args, flag, None)
        if v is None:
            continue
        if flag not in allowed:
            raise ParameterError(f"--{flag}: not a parameter of rule {rule_id}")
        out[flag] = _number(flag, v)
    a = getattr(args, "a", None)
    if a is not None and str(a).lower() != "auto":
        if "a" not in allowed:
            raise ParameterError(f"--a: not a parameter of rule {rule_id} (only dfj-dist, dfj-dyn)")
        out["a"] = _number("a", a)
    if getattr(args, "gamma", None) is not None:
        raise ParameterError(f"--gamma: rule {rule_id} has no gamma (use --sigma, --c0, ...)")
    return out


def run_simulate(args) -> int:
    """``simulate`` for a per-agent rule: exact asynchronous engine, JSON or text."""
    from .async_engine import simulate_distributed
    from .readwrite.spec import parse_graph_spec, parse_vector
    from .readwrite.io import read_graph
    from .simulate import random_x0

    if args.graph is None:
        raise ParameterError("--graph: required for the per-agent rules")
    if args.scenario:
        raise ParameterError("--scenario: not supported for the per-agent rules yet")
    if getattr(args, "digits", None) is not None:
        raise ParameterError("--digits: the multiprecision oracle covers the centralised rules only")
    rule_id = str(args.rule).strip().lower()
    g = read_graph(args.graph, kind=args.kind) if getattr(args, "kind", None) else \
        parse_graph_spec(args.graph)
    if args.x0 is not None:
        x0 = parse_vector(args.x0)
    else:
        x0 = random_x0(g.n_agents, 0 if args.seed is None else args.seed)
    t_end = 50.0 if args.t_end is None else _number("t-end", args.t_end)
    tol = 1e-4 if args.tol is None else _number("tol", args.tol)
    res = simulate_distributed(g, rule_id, x0, t_end=t_end, tol=tol,
                               max_events=args.max_events, **rule_params(args, rule_id))
    if args.csv:
        import pandas as pd

        try:
            pd.DataFrame({"agent": res.broadcast_agents, "time": res.broadcast_times,
                          "value": res.broadcast_values}).to_csv(args.csv, index=False)
        except OSError as exc:
            raise ParameterError(f"--csv: cannot write {args.csv} ({exc.strerror})") from None
    if args.json:
        print(json.dumps(res.to_dict(summary=args.summary)))
    else:
        print(format_result(res))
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
        f"T1        {res.T1:.6g}   broadcasts {res.n_broadcasts}   distinct instants "
        f"{len(res.event_times)}",
        f"value     reached {res.consensus_value:.12g}, xi^T x(0) {res.reference:.12g}, "
        f"drift {res.drift:.3g}",
        f"per agent broadcasts min {per.min() if len(per) else 0}, max "
        f"{per.max() if len(per) else 0}; min inter-event {res.min_inter_event.min():.4g}",
    ]
    return "\n".join(lines)
