"""Plain-text, CSV, JSON and LaTeX (booktabs) renderings of diagnostics, runs and tables.

Shared by the CLI and the dashboard's export panel; no computing happens here.
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # tables arrive as DataFrames or lists of dicts; pandas is not needed here
    import pandas as pd

__all__ = ["format_info", "format_result", "format_table", "latex_booktabs", "table_json"]


def _f(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "/"
    if isinstance(v, float):
        return f"{v:.{digits}f}" if abs(v) >= 10 ** -digits or v == 0 else f"{v:.3g}"
    return str(v)


def _g(v, spec=".6g"):
    """A number for the info text, or "/" where the quantity is undefined (None, NaN)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "/"
    return format(v, spec)


#: Longest list the info text writes out in full; a longer one shows its ends and its
#: length (``--json`` lists every item): complete:5000 printed 5,000 labels and 5,000 xi.
CLIP = 24


def _clip(items, sep, n: int = CLIP) -> str:
    """``items`` joined by ``sep``; a list longer than ``n`` as its first and last few and
    how many there are."""
    items = list(items)
    if len(items) <= n:
        return sep.join(items)
    return (sep.join(items[:n - 4]) + f"{sep}...{sep}" + sep.join(items[-2:])
            + f" ({len(items)} in all)")


def format_info(graph, s: dict) -> str:
    lines = [f"graph       {graph.name or '(unnamed)'}: {s['n_agents']} agents, {s['n_edges']} links",
             f"class       {s['graph_class']}"]
    labels = graph.labels
    sccs = _clip(("{" + _clip((labels[i] for i in c), ",") + "}" for c in s["sccs"]), " < ")
    lines.append(f"SCCs (PF)   {sccs}   (root last)")
    a_range = s.get("a_range") or [None, None]
    if s["no_consensus_reason"]:
        lines.append(f"WARNING     {s['no_consensus_reason']}")
    else:
        lines.append("xi          " + _clip((f"{v:.4f}" for v in s["xi"] or ()), ", "))
        if "xi_residual" in s:
            lines.append(f"  residual  ||L^T xi|| = {s['xi_residual']:.2g}   ({s['xi_method']})")
        lines.append(f"lambda2     {_g(s.get('lambda2'))}    lambda_m {_g(s.get('lambda_m'))}")
        lines.append(f"beta_m      {_g(s.get('beta_m'))}    mu_m {_g(s.get('mu_m'))}")
        lines.append(f"a default   {_g(s.get('a_default'))}    admissible 0 < a < {_g(a_range[1])}")
        if len(s.get("a_k") or ()) > 1:
            lines.append("a^k         " + ", ".join(_g(v, ".4f") for v in s["a_k"]))
        lines.append(f"tau0        {_f(s.get('tau0'))}   (Theorem 2, gamma={s['gamma']:g}, "
                     f"a={_g(s.get('a'), '.4g')})")
    lines.append(f"T0          {_g(s['T0'])}   (Theorem 9, gamma={s['gamma']:g})")
    lines.append(f"symmetric   {s['symmetric']}")
    if s.get("skipped"):
        lines.append(f"skipped     {s['skipped']}")
    return "\n".join(lines)


def format_result(res) -> str:
    m = res.metrics
    lines = [f"rule        {res.rule.id} ({res.rule.theorem}, {res.rule.mode}), gamma={res.rule.gamma:g}",
             f"status      {res.status}: {res.message}",
             f"consensus   {_f(res.consensus_value, 6)}",
             f"T1          {_f(m.T1, 6)}",
             f"instants    {m.n_events} up to T1, t = 0 included ({max(0, m.n_events - 1)} events "
             f"after t = 0; {res.n_events_total} instants in the run)",
             f"interval    min {_f(m.min_interval, 6)}  mean {_f(m.mean_interval, 6)}  max {_f(m.max_interval, 6)}"]
    if getattr(res, "horizon", None) is not None:
        lines.append(f"horizon     {res.horizon_text()}")
    return "\n".join(lines)


_HEAD = {"gamma": "gamma", "rule": "rule", "tau0": "tau0", "min_interval": "min interval",
         "n_events": "events", "T1": "T1"}
_TEX = {"gamma": r"$\gamma$", "rule": "rule", "tau0": r"$\tau_0$", "min_interval": "min interval",
        "n_events": "events", "T1": r"$T_1$"}


def _columns(table) -> list:
    """The column names of a table: a DataFrame's, or the keys of a list of dicts (its rows)."""
    if isinstance(table, list):
        return list(dict.fromkeys(k for row in table for k in row))
    return list(table.columns)


def _rows(table):
    """The rows of a table, each indexable by column: a list of dicts as it is, a
    DataFrame's rows (``iterrows``)."""
    if isinstance(table, list):
        return table
    return [r for _, r in table.iterrows()]


def _keys(df):
    columns = _columns(df)
    first = "gamma" if "gamma" in columns else "rule"
    return first, [k for k in ("tau0", "min_interval", "n_events", "T1") if k in columns]


def format_table(df: pd.DataFrame | list[dict], spec: dict, fmt: str = "text", runs: int = 50,
                 seed=0, tol: float = 1e-4) -> str:
    """Render a reproduced table (``ours``, ``paper``, ``diff`` per column).

    ``df`` is :func:`~consensus.analysis.experiments.reproduce_table`'s DataFrame or
    :func:`~consensus.analysis.experiments.reproduce_rows`' list of dicts (every number
    a float or None): the same text. Only CSV is written by pandas (``DataFrame.to_csv``,
    its number format), so only ``csv`` imports it for a list.
    """
    if fmt == "csv":
        if isinstance(df, list):
            import pandas as pd

            df = pd.DataFrame(df)
        return df.to_csv(index=False).rstrip("\n")
    if fmt == "json":
        return table_json(df)
    if fmt == "latex":
        return latex_booktabs(df, spec["caption"] + f"; ours: mean of {runs} runs, seed {seed}, "
                                  f"T1 tolerance {tol:g}")
    first, keys = _keys(df)
    head = [_HEAD[first]] + [f"{_HEAD[k]} (ours | paper | diff)" for k in keys]
    rows = []
    for r in _rows(df):
        cells = [_f(r[first], 1) if first == "gamma" else str(r[first])]
        for k in keys:
            d = 2 if k == "n_events" else 4
            cells.append(f"{_f(r[k], d)} | {_f(r['paper_' + k], d)} | {_signed(r['diff_' + k], d)}")
        rows.append(cells)
    widths = [max(len(h), *(len(c[i]) for c in rows)) for i, h in enumerate(head)]
    out = [spec["caption"] + f"  [ours: mean of {runs} runs, seed {seed}, T1 tolerance {tol:g}]",
           "  ".join(h.ljust(w) for h, w in zip(head, widths)),
           "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(cells, widths)) for cells in rows]
    return "\n".join(out)


def _signed(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "/"
    return f"{v:+.{digits}f}"


def table_json(df: pd.DataFrame | list[dict]) -> str:
    """One JSON object per row; ``None`` for the paper's "/" cells (a DataFrame's NaN)."""
    recs = []
    for rec in (df if isinstance(df, list) else df.to_dict(orient="records")):
        recs.append({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                     for k, v in rec.items()})
    return json.dumps(recs)


def latex_booktabs(df: pd.DataFrame | list[dict], caption: str = "") -> str:
    """A booktabs ``tabular`` with ours and the paper's value side by side."""
    first, keys = _keys(df)
    cols = "l" + "rr" * len(keys)
    head1 = " & ".join([""] + [rf"\multicolumn{{2}}{{c}}{{{_TEX[k]}}}" for k in keys])
    rule = "".join(rf"\cmidrule(lr){{{2 + 2 * i}-{3 + 2 * i}}}" for i in range(len(keys)))
    head2 = " & ".join([_TEX[first]] + ["ours", "paper"] * len(keys))
    body = []
    for r in _rows(df):
        cells = [_f(r[first], 1) if first == "gamma" else _tex_rule(r[first])]
        for k in keys:
            d = 2 if k == "n_events" else 4
            cells += [_f(r[k], d), _f(r["paper_" + k], d)]
        body.append(" & ".join(cells) + r" \\")
    lines = [r"\begin{table}[htbp]", r"\centering", rf"\begin{{tabular}}{{{cols}}}", r"\toprule",
             head1 + r" \\", rule, head2 + r" \\", r"\midrule", *body, r"\bottomrule",
             r"\end{tabular}"]
    if caption:
        lines.append(rf"\caption{{{caption}}}")
    lines.append(r"\end{table}")
    return "\n".join(lines).replace("/ ", "-- ").replace("& / ", "& -- ")


def _tex_rule(rule_id):
    from ..centralised.rules import RULES

    cls = RULES.get(rule_id)
    if cls is None:
        return str(rule_id)
    return "continuous control" if cls.mode == "continuous" else cls.theorem
