"""``etc-consensus sweep``: a sweep's table, in-process or on a dask.distributed cluster.

``--graph G --rule R --gammas 0.1,0.5,0.9 --runs N --seed S`` (a centralised rule), or
``--rule seyboth --sweep-param alpha --values 0.5,1,2`` (a per-agent rule); one row per
value (:mod:`consensus.analysis.sweep_table`), as text, ``--json`` or ``--csv FILE``.

The (value, run) pairs run in fixed blocks
(:func:`~consensus.analysis.sweep_table.block_size`), grouped in chunks of about
``--chunk-seconds`` of engine work each: two blocks run first, here, and measure one;
the rest is cut into chunks of whole blocks and run here, or with ``--scheduler
tcp://HOST:PORT`` one task per chunk on the cluster (:mod:`consensus.cli.scheduler`).
Chunks do not change the rows: every block is the same batch wherever it runs. ``--max-wall`` stops the sweep with status ``budget`` and the
rows of the runs done; ``--progress`` (or a terminal) shows the runs done on stderr.
"""

from __future__ import annotations

import json
import math
import time

from ..errors import ParameterError

__all__ = ["add_arguments", "run", "chunk_size", "execute", "format_text", "CHUNK_SECONDS"]

#: Engine seconds one chunk (one task on a cluster) aims at.
CHUNK_SECONDS = 1.0


def add_arguments(q) -> None:
    """The ``sweep`` subcommand's flags."""
    from . import budget
    from .distributed import add_rule_arguments

    q.add_argument("--graph", required=True,
                   help="example1, example2, NAME:N[:SEED] or a file (as simulate)")
    q.add_argument("--rule", required=True, help="a centralised rule (thm5, thm6, thm9, ...) or "
                                                 "a per-agent one (dfj-dist, seyboth, ...)")
    q.add_argument("--gammas", default=None, metavar="G1,G2,...",
                   help="centralised rule: the gammas (default 0.1,0.2,...,0.9)")
    q.add_argument("--sweep-param", default=None, metavar="NAME",
                   help="per-agent rule: the parameter swept (default sigma for dfj-*, alpha "
                        "for seyboth-*)")
    q.add_argument("--values", default=None, metavar="V1,V2,...",
                   help="per-agent rule: its values (default: 9 across its admissible range)")
    q.add_argument("--runs", type=int, default=50, help="runs per value (default 50)")
    q.add_argument("--seed", type=int, default=0,
                   help="x(0) ~ U[-5,5]^m of the runs, drawn with this seed; run 1 is "
                        "simulate --seed's x(0) (default 0)")
    q.add_argument("--a", default=None, help="centralised rule: a (or a^1,a^2,... per SCC)")
    q.add_argument("--t-end", default="50", help="each run's end time (default 50)")
    q.add_argument("--tol", default="1e-4", help="consensus tolerance of T1 (default 1e-4)")
    q.add_argument("--max-events", type=int, default=100_000,
                   help="each run's cap on instants (broadcasts for a per-agent rule)")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.add_argument("--csv", default=None, metavar="FILE", help="also write the rows as CSV")
    q.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the chunks on this dask.distributed scheduler")
    q.add_argument("--chunk-seconds", default=None, metavar="S",
                   help=f"engine seconds per chunk (task) (default {CHUNK_SECONDS:g})")
    budget.add_arguments(q)
    add_rule_arguments(q)


def _number(flag, text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ParameterError(f"{flag}: {text!r} is not a number") from None
    return v


def _spec(args, graph):
    from ..analysis.sweep_table import sweep_spec
    from ..distributed.ids import is_distributed
    from ..readwrite.spec import parse_vector
    from .distributed import check_flags, flag_values

    rule = str(args.rule).strip().lower()
    ties = getattr(args, "ties", None)
    if ties is not None and not is_distributed(rule):
        raise ParameterError(f"--ties: only for the per-agent rules (dfj-dist, seyboth, "
                             f"dfj-dyn, seyboth-dyn), not {rule}")
    if is_distributed(rule):
        if args.gammas is not None:
            raise ParameterError(f"--gammas: rule {rule} has no gamma; give the swept values "
                                 "with --values (and the parameter with --sweep-param)")
        fixed = check_flags(args, rule)
        values = None if args.values is None else parse_vector(args.values, "--values").tolist()
        parameter = args.sweep_param
    else:
        for flag, value in (("--sweep-param", args.sweep_param), ("--values", args.values)):
            if value is not None:
                raise ParameterError(f"{flag}: only for the per-agent rules (a centralised "
                                     "rule sweeps gamma: --gammas)")
        given = flag_values(args)
        given.pop("a", None)
        if given:
            raise ParameterError(f"--{sorted(given)[0]}: only for the per-agent rules "
                                 f"(dfj-dist, seyboth, dfj-dyn, seyboth-dyn), not {rule}")
        fixed = {}
        if args.a is not None and str(args.a).lower() != "auto":
            from .commands import _parse_a

            fixed["a"] = _parse_a(args.a)
        values = None if args.gammas is None else parse_vector(args.gammas, "--gammas").tolist()
        parameter = None
    spec = sweep_spec(graph, rule, values, runs=args.runs, seed=args.seed, parameter=parameter,
                      t_end=_number("--t-end", args.t_end), tol=_number("--tol", args.tol),
                      max_events=args.max_events, **fixed)
    if ties is not None:        # every run's tie semantics (issue 21; simultaneous by default)
        from dataclasses import replace

        from ..distributed.engine import check_ties

        spec = replace(spec, fixed={**spec.fixed, "ties": check_ties(ties)})
    return spec


def chunk_size(block: int, seconds: float, target: float, remaining: int) -> int:
    """Pairs per chunk: whole blocks of ``block`` pairs, as many as take about ``target``
    seconds when one block took ``seconds`` (at least one; at most ``remaining`` pairs,
    rounded up to whole blocks)."""
    blocks = int(max(1, target / max(seconds, 1e-9)))
    return int(min(blocks * block, -(-remaining // block) * block))


def execute(graph, spec, client=None, deadline=None, target=CHUNK_SECONDS, show=False):
    """Every pair's run (:func:`~consensus.analysis.sweep_table.run_pairs`), in order;
    ``None`` for a pair the deadline left out. Returns ``(runs, tasks)``.

    The first two blocks run here (the first pays for the graph's diagnostics; the
    second measures a block); the rest in chunks of whole blocks of about ``target``
    seconds, here or as tasks on ``client``'s cluster (then at least one per worker).
    Chunks start and end on block boundaries, so the runs are the same either way.
    """
    from ..analysis.sweep_table import block_size, run_pairs
    from . import progress

    x0s = spec.x0s(graph.n_agents)
    total = spec.total
    runs = [None] * total
    line = progress.bar(total, f"sweep {spec.rule}", "run", show)
    B = block_size(spec, graph.n_agents)
    pos, tasks, took = 0, 0, None
    try:
        for _ in range(2):                                # two probes, here
            if pos >= total:
                break
            b = min(total, pos + B)
            t0 = time.perf_counter()
            runs[pos:b] = run_pairs(graph, spec, pos, b, x0s, deadline)
            took = time.perf_counter() - t0
            line.update(b - pos)
            pos, tasks = b, tasks + 1
        if pos >= total:
            return runs, tasks
        size = chunk_size(B, took, target, total - pos)
        if client is not None:
            from .scheduler import map_chunks, workers

            share = -(-(total - pos) // workers(client))      # every worker gets work
            size = min(size, max(B, -(-share // B) * B))
        bounds = [(a, min(total, a + size)) for a in range(pos, total, size)]

        def done(a, b, chunk):
            runs[a:b] = chunk
            line.update(b - a)

        if client is None:
            for a, b in bounds:
                done(a, b, run_pairs(graph, spec, a, b, x0s, deadline))
        else:
            map_chunks(client, graph, spec, bounds, deadline, done)
        return runs, tasks + len(bounds)
    finally:
        line.close()


def _clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _cell(v) -> str:
    if isinstance(v, float):
        return "/" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def format_text(cols, rows, head: str, status_line: str) -> str:
    """The table for the terminal: a heading, the columns, one line per row, the status."""
    cells = [[_cell(r[c]) for c in cols] for r in rows]
    widths = [max(len(c), *(len(x[i]) for x in cells)) if cells else len(c)
              for i, c in enumerate(cols)]
    out = [head, "  ".join(c.rjust(w) for c, w in zip(cols, widths)),
           "  ".join("-" * w for w in widths)]
    out += ["  ".join(x.rjust(w) for x, w in zip(line, widths)) for line in cells]
    out.append(status_line)
    return "\n".join(out)


def _write_csv(path, cols, rows):
    import csv

    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for r in rows:
                w.writerow(["" if _clean(r[c]) is None else r[c] for c in cols])
    except OSError as exc:
        raise ParameterError(f"--csv: cannot write {path} ({exc.strerror})") from None


def run(args) -> int:
    """``etc-consensus sweep``: check everything, run, print (and write ``--csv``)."""
    from ..analysis.sweep_table import columns, table_rows
    from ..readwrite.spec import parse_graph_spec
    from . import budget, progress

    budget.check_output(args.csv, "--csv")
    wall = budget.max_wall(args)
    target = CHUNK_SECONDS if args.chunk_seconds is None else _number("--chunk-seconds",
                                                                      args.chunk_seconds)
    if not target > 0:
        raise ParameterError(f"--chunk-seconds: must be positive, got {args.chunk_seconds}")
    from ..analysis import experiments, parameter_sweep  # noqa: F401  (the engines load
    #                                                      before the clock starts)
    start = time.time()
    deadline = None if wall is None else start + wall
    client = None
    if args.scheduler:
        from .scheduler import connect

        client = connect(args.scheduler)
    try:
        from ..distributed.ids import is_distributed

        if not is_distributed(str(args.rule).strip().lower()):
            budget.warm_event_loop()
        with budget.hard_stop(wall, "the sweep"):
            graph = parse_graph_spec(args.graph)
            spec = _spec(args, graph)
            ready = time.time() - start
            runs, tasks = execute(graph, spec, client, deadline, target, progress.wanted(args))
    finally:
        if client is not None:
            client.close()
    rows = table_rows(spec, runs)
    cols = columns(spec)
    done = sum(r is not None for r in runs)
    stopped = sum(r is not None and r[2] == "budget" for r in runs)
    where = f"on {args.scheduler}" if args.scheduler else "in-process"
    if done == spec.total and not stopped:
        status, message = "done", (f"{len(spec.values)} values x {spec.runs} runs, "
                                   f"{tasks} chunk{'' if tasks == 1 else 's'} {where}")
    elif done == 0:
        status = "budget"
        message = (f"stopped by --max-wall {wall:g} s before the first run ended (the graph "
                   f"and its diagnostics took {ready:.1f} s): no run done")
    else:
        status = "budget"
        message = (f"stopped by --max-wall {wall:g} s: {done} of {spec.total} runs done "
                   f"({stopped} of them cut short, status budget); the rows count the runs done")
    wall_time = time.time() - start
    if args.csv:
        _write_csv(args.csv, cols, rows)
    if args.json:
        print(json.dumps({
            "command": "sweep", "graph": getattr(graph, "name", None) or args.graph,
            "n_agents": graph.n_agents, "rule": spec.rule, "parameter": spec.parameter,
            "values": list(spec.values), "runs": spec.runs, "seed": spec.seed,
            "t_end": spec.t_end, "tol": spec.tol, "max_events": spec.max_events,
            "fixed": {k: (list(v) if isinstance(v, tuple) else v) for k, v in spec.fixed.items()},
            "status": status, "message": message, "runs_done": done, "tasks": tasks,
            "scheduler": args.scheduler, "wall_time": wall_time, "columns": cols,
            "rows": [{c: _clean(r[c]) for c in cols} for r in rows]}))
        return 0
    count = ("broadcasts to T1, the m initial ones included" if spec.per_agent
             else "instants to T1, t = 0 included")
    head = (f"sweep of {spec.rule} on {getattr(graph, 'name', '') or args.graph} "
            f"({graph.n_agents} agents): {spec.parameter}, {spec.runs} runs per value, seed "
            f"{spec.seed}; {spec.count} = {count}; means and standard errors (se) over the "
            f"converged runs")
    print(format_text(cols, rows, head, f"status {status}: {message} ({wall_time:.1f} s)"))
    return 0
