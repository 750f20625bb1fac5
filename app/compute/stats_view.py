"""The statistics table as the Simulate tab shows it, and back as the exports write it.

The rows (quantity, value) are the CLI's words: :func:`consensus.drawing.figures.statistics_table`
for a centralised run, :func:`app.compute.distributed.statistics_records` for a per-agent one.
Presenting, at 18 px in a column of at most 353 px (1366×768), eleven of a per-agent run's
rows took two lines (issue 17): "distinct broadcast instants after t = 0", "min inter-event
time (all agents)", "value reached ξᵀx(t_final)", the parameters and the seven "agent i:
20 broadcasts · min gap 0.0312" rows. :func:`shown` gives the table the page shows, in both
modes:

* a long label shortened (:data:`SHORT`), its full name kept in the record's ``name`` (the
  table's hover, :func:`tooltips`); the counts keep the CLI's names;
* the parameters in rows of at most three, symbol and value ("c0, c1, α" · "0, 1, 2.076");
* the per-agent rows as one small table: a heading row ("per agent" · "broadcasts · min
  gap"), then "agent 3" · "20 · 0.0312".

Each shown record keeps what it replaces (``name``, ``full``; ``heading`` rows, ``part`` rows
after the first of a split one): :func:`exported` gives back the CLI's rows for the CSV and
LaTeX files, as before.
"""

from __future__ import annotations

import re
from types import MappingProxyType

__all__ = ["SHORT", "shown", "exported", "tooltips"]

#: Labels shortened for the room (the full name on hover and in the exports).
SHORT = MappingProxyType({
    "distinct broadcast instants after t = 0": "instants after t = 0",
    "min inter-event time (all agents)": "min gap",
    "value reached ξᵀx(t_final)": "ξᵀx(t_final)",
    "broadcasts per agent (min / max)": "per agent, min / max",
    "decision horizon": "horizon",
})
#: A parameter's symbol in the shown table.
SYMBOL = MappingProxyType({"alpha": "α", "beta": "β", "theta": "θ", "sigma": "σ"})
PARAMS_PER_ROW = 3
AGENT_HEAD = MappingProxyType({"quantity": "per agent", "value": "broadcasts · min gap"})
_AGENT = re.compile(r"^(\d+) broadcasts · min gap (\S+)$")


def _parameters(row: dict) -> list[dict] | None:
    pairs = [p.split("=", 1) for p in row["value"].split(", ")]
    if not pairs or any(len(p) != 2 for p in pairs):
        return None                                     # "defaults"
    out = []
    for k in range(0, len(pairs), PARAMS_PER_ROW):
        chunk = pairs[k:k + PARAMS_PER_ROW]
        rec = {"quantity": ", ".join(SYMBOL.get(n, n) for n, _ in chunk),
               "value": ", ".join(v for _, v in chunk), "name": row["quantity"], "full": row["value"]}
        if k:
            rec["part"] = "1"
        out.append(rec)
    return out


def shown(records: list[dict]) -> list[dict]:
    """The statistics ``records`` (quantity, value: the CLI's rows) as the page shows them."""
    out, agents = [], False
    for r in records:
        q, v = r.get("quantity"), r.get("value")
        if not isinstance(q, str) or not isinstance(v, str):
            out.append(r)
            continue
        m = _AGENT.match(v) if q.startswith("agent ") else None
        if m:
            if not agents:
                out.append({**AGENT_HEAD, "heading": "1"})
                agents = True
            out.append({"quantity": q, "value": f"{m.group(1)} · {m.group(2)}", "full": v})
        elif q == "parameters" and (parts := _parameters(r)):
            out += parts
        elif q in SHORT:
            out.append({"quantity": SHORT[q], "value": v, "name": q})
        else:
            out.append(r)
    return out


def exported(records: list[dict]) -> list[dict]:
    """The shown ``records`` back as the CLI's rows (quantity, value), for the files."""
    out = []
    for r in records or []:
        if r.get("heading") or r.get("part"):
            continue
        out.append({"quantity": r.get("name", r.get("quantity")), "value": r.get("full", r.get("value"))})
    return out


def tooltips() -> list[dict]:
    """The table's hover on a shortened label: its full name (``tooltip_conditional``)."""
    tips = [{"if": {"column_id": "quantity", "filter_query": f'{{quantity}} = "{short}"'},
             "type": "text", "value": full} for full, short in SHORT.items()]
    tips.append({"if": {"column_id": "value", "filter_query": '{quantity} contains "agent "'},
                 "type": "text", "value": "broadcasts after t = 0 · min inter-event time"})
    return tips
