"""The statistics as the page shows them (app/compute/stats_view.py, issue 17): short labels,
the parameters in rows of three, the per-agent rows as a small table; and the CSV/LaTeX
files keep the CLI's rows, full names and values, as before."""

from __future__ import annotations

import io

import pandas as pd
import pytest

from app.callbacks.export import table_file
from app.compute.distributed import PARAMETERS, run_distributed, statistics_records
from app.compute.simulation import make_x0, run_simulation
from app.compute.stats_view import SHORT, exported, shown
from consensus.drawing import figures as F
from consensus.network.presets import example1, example2


@pytest.fixture(scope="module")
def seyboth_dyn():
    g = example2()
    x0, _ = make_x0(g, "paper", 0, "")
    return run_distributed(g, "seyboth-dyn", {p: "" for p in PARAMETERS}, x0, 50, 1e-4)


def test_a_per_agent_runs_table_as_shown(seyboth_dyn):
    full = statistics_records(seyboth_dyn)
    rows = shown(full)
    got = {r["quantity"]: r["value"] for r in rows}
    # the counts keep the CLI's names; the long labels are short, their full name kept
    assert got["broadcasts after t = 0"] == str(seyboth_dyn.n_broadcasts)
    assert got["broadcasts (t = 0 included)"] == str(seyboth_dyn.n_broadcasts + 7)
    assert "instants after t = 0" in got and "distinct broadcast instants after t = 0" not in got
    assert {r["name"] for r in rows if "name" in r} >= {"distinct broadcast instants after t = 0",
                                                       "min inter-event time (all agents)",
                                                       "value reached ξᵀx(t_final)", "parameters"}
    # the parameters, three to a row; the agents' small table under its heading row
    assert got["c0, c1, α"] == "0, 1, 2.076" and got["β, θ"] == "1, 1"
    head = [i for i, r in enumerate(rows) if r.get("heading")]
    assert len(head) == 1 and rows[head[0]]["value"] == "broadcasts · min gap"
    agents = rows[head[0] + 1:head[0] + 8]
    assert [r["quantity"] for r in agents] == [f"agent {i}" for i in range(1, 8)]
    n = int(seyboth_dyn.per_agent_events[2])
    assert got["agent 3"].startswith(f"{n} · ") and "broadcasts" not in got["agent 3"]
    assert exported(rows) == full


def test_a_centralised_runs_table_as_shown():
    g = example1()
    x0, _ = make_x0(g, "paper", 0, "")
    full = F.statistics_table(run_simulation(g, "thm5", 0.9, "auto", x0, 20, 1e-4)).to_dict("records")
    rows = shown(full)
    assert [r["quantity"] for r in rows] == [SHORT.get(r["quantity"], r["quantity"]) for r in full]
    assert exported(rows) == full


@pytest.mark.parametrize("fmt", ["csv", "latex"])
def test_the_files_keep_the_clis_rows(seyboth_dyn, fmt):
    full = statistics_records(seyboth_dyn)
    content = table_file(shown(full), "stats", fmt, "lesson")["content"]
    if fmt == "csv":
        df = pd.read_csv(io.StringIO(content), dtype=str, keep_default_na=False)
        assert df.to_dict("records") == full
    else:
        assert "distinct broadcast instants after t = 0" in content and "per agent" not in content
        assert "broadcasts · min gap" in content            # the agents' own rows, whole
