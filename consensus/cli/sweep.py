"""``etc-consensus sweep``: a sweep's table, in-process or on a dask.distributed cluster.

``--graph G --rule R --gammas 0.1,0.5,0.9 --runs N --seed S`` (a centralised rule), or
``--rule seyboth --sweep-param alpha --values 0.5,1,2`` (a per-agent rule); one row per
value (:mod:`consensus.analysis.sweep_table`), as text, ``--json`` or ``--csv FILE``.

The (value, run) pairs are cut into chunks of about ``--chunk-seconds`` of engine work
each: two small chunks run first, here, and measure the cost of a pair (a batch of the
centralised engine has a part paid once per batch); the rest is cut to that size and
run here, or with ``--scheduler tcp://HOST:PORT`` one task per chunk on the cluster
(:mod:`consensus.cli.scheduler`). Chunks do not change the rows: every run is the
same wherever it runs. ``--max-wall`` stops the sweep with status ``budget`` and the
rows of the runs done; ``--progress`` (or a terminal) shows the runs done on stderr.
"""

from __future__ import annotations

import json
import math
import sys
import time

from ..errors import ParameterError

__all__ = ["add_arguments", "run", "chunk_size", "execute", "format_text", "CHUNK_SECONDS",
           "MAX_CHUNK"]

#: Engine seconds one chunk (one task on a cluster) aims at.
CHUNK_SECONDS = 1.0
#: Largest chunk (pairs): a batch beyond this gains nothing (docs/PERFORMANCE.md, section 10).
MAX_CHUNK = 8192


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
    from ..distributed.rules import is_distributed
    from ..readwrite.spec import parse_vector
    from .distributed import check_flags, flag_values

    rule = str(args.rule).strip().lower()
    if getattr(args, "ties", None) is not None:
        raise ParameterError("--ties: a sweep runs the per-agent rules with simultaneous ties "
                             "(the default)")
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
    return sweep_spec(graph, rule, values, runs=args.runs, seed=args.seed, parameter=parameter,
                      t_end=_number("--t-end", args.t_end), tol=_number("--tol", args.tol),
                      max_events=args.max_events, **fixed)


def chunk_size(probes, target: float, remaining: int, per_agent: bool) -> int:
    """Pairs per chunk from the probes ``[(pairs, seconds), ...]`` so that one takes about
    ``target`` seconds.

    A per-agent chunk costs its runs in turn (linear in the pairs). A centralised
    chunk is one batch: a part paid once per batch (the Python of each instant) plus a
    part per run; two probes of different sizes give both, and the chunk is the
    target's worth of per-run work, or as much as the fixed part where that alone
    exceeds the target. Within ``1 .. min(remaining, MAX_CHUNK)``.
    """
    n2, t2 = probes[-1]
    per = max(t2, 1e-9) / max(n2, 1)
    fixed = 0.0
    if not per_agent and len(probes) > 1 and probes[-2][0] != n2:
        n1, t1 = probes[-2]
        slope = (t2 - t1) / (n2 - n1)
        if slope > 0:
            per, fixed = slope, max(0.0, t2 - slope * n2)
    size = int(max(target - fixed, fixed) / max(per, 1e-9))
    return int(max(1, min(size, remaining, MAX_CHUNK)))


def execute(graph, spec, client=None, deadline=None, target=CHUNK_SECONDS, show=False):
    """Every pair's run (:func:`~consensus.analysis.sweep_table.run_pairs`), in order;
    ``None`` for a pair the deadline left out. Returns ``(runs, tasks)``."""
    from ..analysis.sweep_table import run_pairs
    from . import progress

    x0s = spec.x0s(graph.n_agents)
    total = spec.total
    runs = [None] * total
    line = progress.bar(total, f"sweep {spec.rule}", "run", show)
    first = 1 if spec.per_agent else max(1, min(64, 1024 // max(1, graph.n_agents)))
    probes, pos, tasks = [], 0, 0
    try:
        for n in (first, 4 * first):                      # two probes, here
            if pos >= total:
                break
            b = min(total, pos + n)
            t0 = time.perf_counter()
            runs[pos:b] = run_pairs(graph, spec, pos, b, x0s, deadline)
            probes.append((b - pos, time.perf_counter() - t0))
            line.update(b - pos)
            pos, tasks = b, tasks + 1
        if pos >= total:
            return runs, tasks
        size = chunk_size(probes, target, total - pos, spec.per_agent)
        if client is not None:
            from .scheduler import map_chunks, workers

            size = min(size, -(-(total - pos) // workers(client)))  # every worker gets work
        bounds = [(a, min(total, a + size)) for a in range(pos, total, size)]

        def done(a, b, chunk):
            runs[a:b] = chunk
            line.update(b - a)

        if client is None:
            for a, b in bounds:
                done(a, b, run_pairs(graph, spec, a, b, x0s, deadline))
        else:
            map_chunks(client, graph, spec, x0s, bounds, deadline, done)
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
    start = time.time()
    deadline = None if wall is None else start + wall
    client = None
    if args.scheduler:
        from .scheduler import connect

        client = connect(args.scheduler)
    try:
        with budget.hard_stop(wall, "the sweep"):
            graph = parse_graph_spec(args.graph)
            spec = _spec(args, graph)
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
