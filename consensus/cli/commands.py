"""Command-line interface: ``etc-consensus info | simulate | reproduce | figure | sweep``.

Bad input gets one line on stderr naming what is wrong, and exit code 2;
there is never a traceback. Run ``etc-consensus COMMAND --help`` for details.

This module is a client of the package and imports only downward (core,
analysis, readwrite, drawing), each command's modules only when it runs, so
``--help`` costs little more than importing numpy. The ``serve`` and ``bench``
commands belong to the dashboard and the benchmarks, which the package does
not import: the installed ``etc-consensus`` script is :mod:`app.entry`, which
adds them through the ``commands`` hook of :func:`main`.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from typing import Callable, Sequence


from ..errors import ConsensusError, ParameterError
from ..readwrite.spec import is_number_text, parse_graph_spec, parse_vector

__all__ = ["Command", "build_parser", "main", "parse_graph_spec", "parse_vector"]


@dataclass(frozen=True)
class Command:
    """A subcommand added to the parser by a client of the package (see :mod:`app.entry`).

    Parameters
    ----------
    name, help : str
        The subcommand and its one-line help.
    add_arguments : callable
        ``add_arguments(subparser)`` declares its flags.
    run : callable
        ``run(args) -> int`` runs it; a :class:`~consensus.errors.ConsensusError`
        it raises becomes one line on stderr and exit code 2, as for every command.
    """

    name: str
    help: str
    add_arguments: Callable
    run: Callable


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parse_a(text):
    if text is None or str(text).lower() == "auto":
        return None
    vals = parse_vector(text, "--a")
    return float(vals[0]) if len(vals) == 1 else tuple(vals.tolist())


def _gamma(text):
    if text is None:
        return 0.9
    try:
        return float(text)
    except ValueError:
        raise ParameterError(f"--gamma: {text!r} is not a number") from None


def _graph_args(q, required=True, matrix_kind=True):
    q.add_argument("--graph", required=required,
                   help="example1, example2, NAME:N[:SEED] (ring, star, tree, scc, sym, path, "
                        "complete) or a file (CSV matrix, edge list, GraphML, GML, JSON)")
    if matrix_kind:
        q.add_argument("--kind", choices=["adjacency", "laplacian"],
                       help="how to read a CSV matrix (default: detect)")
    q.add_argument("--gamma", default=None, help="gamma in (0, 1) (default 0.9)")
    q.add_argument("--a", default=None, help="a (or a^1,a^2,... per SCC), default 'auto'")
    q.add_argument("--json", action="store_true", help="print one JSON object")


def _info_arguments(q):
    _graph_args(q)


def _simulate_arguments(q):
    _graph_args(q, required=False)
    q.add_argument("--rule", default=None, help="rule id: thm1, thm5, cor3, thm6, thm9, ...")
    q.add_argument("--scenario", default=None, metavar="FILE",
                   help="a scenario JSON file (graph, rule, gamma, a, x0, seed); flags override it")
    q.add_argument("--save-scenario", default=None, metavar="FILE",
                   help="write this run's scenario as JSON")
    q.add_argument("--x0", default=None, help="initial state, e.g. --x0=-1.5,2,0.3,4")
    q.add_argument("--seed", type=int, default=None, help="draw x0 ~ U[-5,5]^m with this seed")
    q.add_argument("--t-end", default=None, help="end time (default 50)")
    q.add_argument("--tol", default=None, help="consensus tolerance of T1 (default 1e-4)")
    q.add_argument("--max-events", type=int, default=100_000)
    q.add_argument("--digits", default=None, metavar="D",
                   help="run the multiprecision oracle: the same rule and event loop in mpmath "
                        "at D decimal digits (graphs of up to ~50 agents; slow)")
    q.add_argument("--no-roundoff-check", action="store_true",
                   help="skip the float64 run's noise twin (about the run's own cost): no oracle "
                        "re-run where round-off is amplified, and no decision horizon")
    q.add_argument("--csv", default=None, metavar="FILE", help="write event times and states")
    from .distributed import add_arguments as _add_distributed_arguments

    _add_distributed_arguments(q)
    from . import budget as _budget

    _budget.add_arguments(q)


def _reproduce_arguments(q):
    q.add_argument("--table", required=True, help="1, 2, 3, 4 or 5")
    q.add_argument("--runs", type=int, default=50)
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--format", choices=["text", "csv", "json", "latex"], default="text")
    q.add_argument("--tol", default="1e-4", help="T1 tolerance (paper: 1e-4; Table 1 agrees with 1e-3)")
    q.add_argument("--per-agent", action="store_true",
                   help="tables 4, 5: the per-agent rules beside the centralised ones, counted "
                        "in broadcasts to T1 (a centralised instant = m broadcasts)")
    q.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the Monte Carlo chunks on this dask.distributed scheduler")
    from . import budget as _budget

    _budget.add_arguments(q, progress=False)


def _sweep_arguments(q):
    from .sweep import add_arguments as _add_sweep_command

    _add_sweep_command(q)


def _figure_arguments(q):
    _graph_args(q, required=False, matrix_kind=False)
    q.add_argument("--rules", default=None,
                   help="comma-separated rule ids (default thm5,cor3,thm6,thm9,continuous; "
                        "the first one for single-rule kinds and sweeps)")
    q.add_argument("--kind", dest="figure_kind", default=None,
                   choices=["compare", "trajectories", "lyapunov", "intervals", "sweep", "raster"],
                   help="default compare; raster (trajectories and one row of broadcast ticks "
                        "per agent) is the default for a per-agent rule")
    q.add_argument("--mode", choices=["grid", "overlay"], default="grid",
                   help="compare: small multiples (grid) or one disagreement panel (overlay)")
    q.add_argument("--agents", default=None, help="only these agents' labels, e.g. 1,3,5,7 (Figure 3)")
    q.add_argument("--x0", default=None, help="initial state, e.g. --x0=-1.5,2,0.3,4")
    q.add_argument("--seed", type=int, default=None)
    q.add_argument("--scenario", default=None, metavar="FILE")
    q.add_argument("--runs", type=int, default=50,
                   help="sweep: Monte Carlo runs per gamma (per value for a per-agent rule)")
    q.add_argument("--gammas", default=None, help="sweep: comma-separated gamma values")
    q.add_argument("--title", default=None)
    q.add_argument("--width", type=int, default=None)
    q.add_argument("--height", type=int, default=None)
    q.add_argument("--out", required=True, help="FILE.pdf, .svg, .png or .html")
    q.add_argument("--t-end", default=None, help="per-agent rules: end time (default 50)")
    q.add_argument("--max-events", type=int, default=None,
                   help="per-agent rules: at most this many broadcasts (default 20000)")
    from .distributed import add_rule_arguments as _add_rule_arguments
    from .distributed import add_sweep_arguments as _add_sweep_arguments

    _add_rule_arguments(q)
    _add_sweep_arguments(q)


#: The package's subcommands, in the order ``--help`` lists them: (name, help, declare
#: its arguments).
_OWN = (
    ("info", "graph diagnostics", _info_arguments),
    ("simulate", "simulate one rule exactly", _simulate_arguments),
    ("reproduce", "reproduce Table N of Section 5", _reproduce_arguments),
    ("sweep", "a sweep's table: rows per gamma or per-agent parameter value", _sweep_arguments),
    ("figure", "export a comparison, decay, interval or sweep figure", _figure_arguments),
)


def build_parser(commands: Sequence[Command] = (), *, only: str | None = None):
    """The argument parser of the package's commands, then ``commands`` (see :class:`Command`).

    ``only`` names the one subcommand whose arguments are declared (:func:`main` passes
    the one its command line runs); the others are listed, with their help line, but
    take no arguments. Declaring them all imports the modules behind their flags
    (the per-agent rules', the sweep's): ``info`` and ``simulate`` paid for those.
    """
    p = _Parser(prog="etc-consensus",
                description="Exact event-triggered consensus (Yi, Lu & Chen).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    every = [(name, text, declare) for name, text, declare in _OWN]
    every += [(c.name, c.help, c.add_arguments) for c in commands]
    for name, text, declare in every:
        q = sub.add_parser(name, help=text)
        if only is None or name == only:
            declare(q)
    return p


def _command_of(argv, names):
    """The subcommand ``argv`` runs (its first word that is not an option), or None when
    it names none of ``names`` (argparse then says what is wrong, from the full parser)."""
    for tok in argv:
        if not tok.startswith("-"):
            return tok if tok in names else None
    return None


def _fix_negative_values(argv):
    """Let ``--x0 -1,2`` work like ``--x0=-1,2`` (argparse reads -1,2 as an option)."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok in ("--x0", "--a", "--gamma", "--c0", "--c1", "--alpha", "--values") and i + 1 < len(argv) and argv[i + 1].startswith("-") \
                and is_number_text(argv[i + 1].split(",")[0]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def _cmd_info(args):
    g = parse_graph_spec(args.graph) if not args.kind else _read_kind(args)
    gamma = _gamma(args.gamma)
    from ..centralised.rules.base import check_gamma

    check_gamma(gamma, "--gamma")
    a = _parse_a(args.a)
    d = g.diagnostics
    if d.has_spanning_tree and a is not None:
        from ..centralised.rules.error_norm import resolve_a   # only a given --a is checked

        resolve_a(a, d)
    from ..network.infobudget import bounded_summary

    summary = bounded_summary(d, gamma, a if not isinstance(a, tuple) else None)
    if args.json:
        print(json.dumps(summary))
        return 0
    from ..readwrite.report import format_info

    print(format_info(g, summary))
    return 0


def _read_kind(args):
    from ..readwrite.io import read_graph

    return read_graph(args.graph, kind=args.kind)


def _scenario_from_args(args):
    """Merge ``--scenario FILE`` with the flags given (flags win).

    A per-agent rule takes its flags (``--sigma``, ``--a``, ``--c0``, ...) into the
    scenario's ``params``; when ``--rule`` changes the file's rule, the file's
    params (which belonged to that rule) are dropped."""
    from .distributed import check_flags, flag_values
    from ..readwrite.scenario import Scenario
    from ..distributed.ids import is_distributed

    base = Scenario.read(args.scenario).to_dict() if args.scenario else {}
    base.pop("scenario", None)
    if args.graph is not None:
        base["graph"] = args.graph
    if args.rule is not None:
        if str(args.rule).strip().lower() != str(base.get("rule", "")).strip().lower():
            base.pop("params", None)
        base["rule"] = args.rule
    if "rule" not in base:
        raise ParameterError("--rule: required (or give --scenario FILE)")
    rule_id = str(base["rule"]).strip().lower()
    if is_distributed(rule_id):
        params = dict(base.get("params") or {})
        params.update(check_flags(args, rule_id))
        base["params"] = params
        base.pop("a", None)
    else:
        given = flag_values(args)
        given.pop("a", None)
        if given:
            raise ParameterError(f"--{sorted(given)[0]}: only for the per-agent rules "
                                 f"(dfj-dist, seyboth, dfj-dyn, seyboth-dyn), not {args.rule or rule_id}")
        if args.gamma is not None:
            base["gamma"] = _gamma(args.gamma)
        if args.a is not None:
            base["a"] = _parse_a(args.a)
    ties = getattr(args, "ties", None)
    if is_distributed(rule_id):
        if ties is not None:
            base["ties"] = ties
    else:
        if ties is not None:
            raise ParameterError(f"--ties: only for the per-agent rules (dfj-dist, seyboth, "
                                 f"dfj-dyn, seyboth-dyn), not {args.rule or rule_id}")
        base.pop("ties", None)
    if args.x0 is not None:
        base["x0"] = tuple(parse_vector(args.x0).tolist())
        base["seed"] = None
    elif args.seed is not None:
        base["seed"], base["x0"] = args.seed, None
    for key, flag in (("t_end", args.t_end), ("tol", args.tol)):
        if flag is not None:
            try:
                base[key] = float(flag)
            except ValueError:
                raise ParameterError(f"--{key.replace('_', '-')}: {flag!r} is not a number") from None
    if "graph" not in base:
        raise ParameterError("--graph: required (or give --scenario FILE)")
    return Scenario(**base)


def _cmd_simulate(args):
    from . import budget, progress

    budget.check_output(args.csv, "--csv")
    budget.check_output(args.save_scenario, "--save-scenario")
    wall = budget.max_wall(args)
    sc = _scenario_from_args(args)
    if sc.distributed:
        from .distributed import run_simulate

        return run_simulate(args, sc)
    import numpy as np

    from ..centralised.simulate import simulate

    if getattr(args, "summary", False) and args.csv:   # before a large graph is read
        raise ParameterError("--csv: writes the recorded states, which --summary leaves out "
                             "(a centralised rule); give one of them")
    digits = None
    if args.digits is not None:
        try:
            digits = int(args.digits)
        except ValueError:
            raise ParameterError(f"--digits: {args.digits!r} is not an integer") from None
    summary = getattr(args, "summary", False)
    what = f"simulate --rule {sc.rule}" + (f" --digits {digits}" if digits else "")
    with budget.hard_stop(wall, what) as clock, progress.clock(what, wall, progress.wanted(args)):
        g = _read_kind(args) if (args.kind and args.graph) else sc.build_graph(allow_files=True)
        rule = sc.build_rule()
        if digits is None and rule.mode != "continuous":
            with clock.paused():          # loading the compiled loop is not the run's work
                budget.warm_event_loop(g.n_agents)
        # the states at every instant only for --csv, estimated first (the rest needs none
        # of them: on 10^5 agents they would be gigabytes)
        keep = _record_agents(g, args.max_events, summary) if args.csv else np.zeros(0, dtype=int)
        res = simulate(g, rule, sc.initial_state(g), t_end=sc.t_end, tol=sc.tol,
                       max_events=args.max_events, digits=digits, max_wall_time=wall,
                       check_roundoff=not args.no_roundoff_check, record_agents=keep)
    if args.save_scenario:
        _write_text(args.save_scenario, sc.to_json(), "--save-scenario")
    if args.csv:
        try:
            res.to_dataframe().to_csv(args.csv, index=False)
        except OSError as exc:
            raise ParameterError(f"--csv: cannot write {args.csv} ({exc.strerror})") from None
    if args.json:
        out = res.to_dict()
        out["x0_source"] = sc.initial_state_source(g)
        if summary:                 # the per-agent lists, left out (--summary)
            for key in ("x0", "x_final", "event_times"):
                out.pop(key, None)
        print(json.dumps(out))
        return 0
    from ..readwrite.report import format_result

    print(format_result(res))
    print(f"x(0)        {sc.initial_state_source(g)}")
    return 0


def _record_agents(graph, max_events, summary):
    """Which agents' states a centralised run records: all of them (the exact trajectory,
    ``--csv``), after estimating that record -- one state per event, up to ``max_events``,
    kept twice (x and its deviation) -- against the memory available; none with
    ``--summary`` (the final state and the instants only: O(m) memory at any length)."""
    import numpy as np

    from ..network.memory import record_bytes, require

    if summary:
        return np.zeros(0, dtype=np.int64)
    m = graph.n_agents
    require(record_bytes(int(max_events) + 2, m),
            f"simulate: recording the states of up to {int(max_events):,} events of {m:,} "
            "agents (--summary records none; or lower --max-events)")
    return None


def _write_text(path, text, flag):
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise ParameterError(f"{flag}: cannot write {path} ({exc.strerror})") from None


def _cmd_figure(args):
    from .budget import check_output

    check_output(args.out, "--out")
    from ..drawing.composer import compose_figure
    from ..readwrite.export import write_figure
    from ..distributed.ids import is_distributed

    rules = [r.strip() for r in args.rules.split(",") if r.strip()] if args.rules else None
    args.rule = rules[0] if rules else (None if args.scenario else "thm5")
    args.tol = None
    sc = _scenario_from_args(args)
    if rules and any(is_distributed(r) for r in rules):
        if len(rules) > 1:
            raise ParameterError("--rules: a per-agent rule's figure shows that one rule only, "
                                 f"got {', '.join(rules)}")
    if sc.distributed:
        from .distributed import run_figure

        return run_figure(args, sc)
    for flag, value in (("--t-end", args.t_end), ("--max-events", args.max_events),
                        ("--sweep-param", args.sweep_param), ("--values", args.values)):
        if value is not None:
            raise ParameterError(f"{flag}: only for the per-agent rules' figures"
                                 + (" (a centralised sweep takes --gammas)"
                                    if flag in ("--sweep-param", "--values") else ""))
    kind = args.figure_kind or "compare"
    if kind == "raster":
        raise ParameterError("--kind: raster is the figure of the per-agent rules "
                             "(dfj-dist, seyboth, dfj-dyn, seyboth-dyn)")
    g = sc.build_graph(allow_files=True)
    rules = rules or ([sc.rule] if args.scenario else ["thm5", "cor3", "thm6", "thm9", "continuous"])
    agents = [a.strip() for a in args.agents.split(",")] if args.agents else None
    gammas = tuple(parse_vector(args.gammas, "--gammas").tolist()) if args.gammas else None
    if args.runs < 1:
        raise ParameterError(f"--runs: must be >= 1, got {args.runs}")
    fig = compose_figure(kind, g, rules, sc.initial_state(g), gamma=sc.gamma, a=sc.a,
                         agents=agents, mode=args.mode, gammas=gammas, runs=args.runs,
                         seed=sc.seed or 0, title=args.title)
    path = write_figure(fig, args.out, width=args.width, height=args.height)
    print(f"wrote {path}")
    return 0


def _cmd_reproduce(args):
    from ..analysis.experiments import reproduce_rows
    from ..analysis.paper import table_spec
    from ..readwrite.report import format_table
    from . import budget

    spec = table_spec(args.table)
    if not 0 <= args.seed < 2**63:
        raise ParameterError(f"--seed: must be a whole number from 0 to 2^63 - 1, got {args.seed}")
    if args.runs < 1:
        raise ParameterError(f"--runs: must be >= 1, got {args.runs}")
    try:
        tol = float(args.tol)
    except ValueError:
        raise ParameterError(f"--tol: {args.tol!r} is not a number") from None
    if not tol > 0:
        raise ParameterError(f"--tol: must be positive, got {args.tol}")
    if args.scheduler:
        if args.per_agent:
            raise ParameterError("--scheduler: the per-agent table runs in-process")
        return _reproduce_on(args, spec, tol)
    if args.per_agent:
        from ..analysis.distributed_compare import compare_table, format_table as format_compare

        if str(args.table).strip() not in ("4", "5"):
            raise ParameterError(f"--per-agent: only with --table 4 or 5, got --table {args.table}")
        if args.format == "latex":
            raise ParameterError("--format: the per-agent table is text, csv or json")
        from .distributed import announce_compiling

        announce_compiling()
        with budget.hard_stop(budget.max_wall(args), f"reproduce --table {args.table}"):
            df = compare_table(int(args.table), runs=args.runs, seed=args.seed, tol=tol)
        print(format_compare(df, int(args.table), args.runs, args.seed, tol, args.format))
        return 0
    # the largest batch: a gamma table's every (gamma, run) pair, a rule table's runs of
    # one rule (Tables 4 and 5: small enough for the kernel's plain form, no numba)
    from ..network.presets import preset

    batch = args.runs * (len(spec["rows"]) if spec["kind"] == "gamma" else 1)
    budget.warm_event_loop(preset(spec["graph"]).n_agents, batch)
    with budget.hard_stop(budget.max_wall(args), f"reproduce --table {args.table}"):
        rows = reproduce_rows(int(args.table), runs=args.runs, seed=args.seed, tol=tol)
    # the rows, not reproduce_table's DataFrame: pandas is imported for --format csv only
    print(format_table(rows, spec, args.format, runs=args.runs, seed=args.seed, tol=tol))
    return 0


def _reproduce_on(args, spec, tol):
    """``reproduce --scheduler``: the table's batches as tasks of a dask cluster.

    Each batch of the in-process table (one per rule; one for a whole gamma table) is one
    task, so the rows are the in-process ones to the last bit (a batch split in parts
    rounds its runs' last bits differently); the tables are small (50 runs of 4 to 10
    agents), so this is for uniformity, not speed."""
    from ..analysis.experiments import reproduce_rows
    from ..readwrite.report import format_table
    from . import budget
    from .scheduler import connect

    wall = budget.max_wall(args)
    client = connect(args.scheduler)
    try:
        with budget.hard_stop(wall, f"reproduce --table {args.table}"):
            rows = reproduce_rows(int(args.table), runs=args.runs, seed=args.seed, tol=tol,
                                  executor=client.get_executor(), chunks=1)
    finally:
        client.close()
    print(format_table(rows, spec, args.format, runs=args.runs, seed=args.seed, tol=tol))
    return 0


def _cmd_sweep(args):
    from .sweep import run

    return run(args)


def _announce_compiling():
    """Say on stderr when the compiled event loop is about to be compiled (a cold cache)."""
    from ..centralised import compiled

    def say():
        print("etc-consensus: compiling (once) the event loop; numba caches it for later runs",
              file=sys.stderr, flush=True)

    compiled.ANNOUNCE = say


def main(argv=None, commands: Sequence[Command] = ()) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code.

    ``commands`` adds client subcommands (``serve``, ``bench``: :mod:`app.entry`).
    """
    argv = _fix_negative_values(list(sys.argv[1:] if argv is None else argv))
    names = [name for name, _, _ in _OWN] + [c.name for c in commands]
    parser = build_parser(commands, only=_command_of(argv, names))
    args = parser.parse_args(argv)
    handlers = {"info": _cmd_info, "simulate": _cmd_simulate, "reproduce": _cmd_reproduce,
                "figure": _cmd_figure, "sweep": _cmd_sweep, **{c.name: c.run for c in commands}}
    handler = handlers[args.command]
    if args.command in ("simulate", "reproduce", "figure", "sweep"):
        _announce_compiling()
    try:
        return handler(args)
    except (ConsensusError, OverflowError, FloatingPointError) as exc:
        print(f"etc-consensus: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, MemoryError) as exc:
        print(f"etc-consensus: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("etc-consensus: interrupted", file=sys.stderr)
        return 130
    except BaseException as exc:
        # a --max-wall stop (budget.BudgetStop); only a command that set a budget imported
        # that module, so the others need not import it to recognise the stop
        budget = sys.modules.get(f"{__package__}.budget")
        if budget is None or not isinstance(exc, budget.BudgetStop):
            raise
        return budget.report_stop(exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
