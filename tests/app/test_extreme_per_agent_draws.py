"""Issue 18's extreme per-agent parameters on 200-agent graphs (all inside the admissible
ranges): each run stops at the engine's own budget (its broadcasts, or t_end) and the
Simulate tab draws what was done, every agent, within the output's byte cap.

On the old code the engine stopped, but the States plot of any 200-agent per-agent run
with many broadcasts was replaced by "traj: 2,080,031 bytes is beyond this output's
cap": each of the 200 curves kept a Simulate curve's 800-point floor.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.compute.distributed import PARAMETERS, distributed_request, distributed_view
from app.limits.response_budget import OUTPUT_BYTES, json_bytes
from consensus.network import presets

from callback_harness import sent_figure

CASES = [("dfj-dist", {"sigma": "1e-12"}), ("dfj-dist", {"sigma": "0.999999999"}),
         ("seyboth", {"c1": "1e-300"}), ("seyboth", {"alpha": "1e-300"}),
         ("seyboth", {"c0": "1e300", "c1": "1e300"}), ("dfj-dyn", {"beta": "1e-300", "theta": "1e300"}),
         ("seyboth", {})]                         # the defaults: 11,926 broadcasts


@pytest.fixture(scope="module")
def graph():
    return presets.random_symmetric(200, p=0.03, seed=1)


def _x0():
    return list(np.random.default_rng(0).uniform(-5, 5, 200))


def _values(over):
    return {**{p: "" for p in PARAMETERS}, **over}


def _curves(fig):
    """The curves the browser draws (arrays decoded as plotly.js reads them)."""
    return [t for t in sent_figure(fig).data
            if (t.mode or "lines") != "markers" and t.x is not None and len(t.x) > 1]


@pytest.mark.parametrize("rule,over", CASES, ids=[f"{r}-{'-'.join(o) or 'defaults'}" for r, o in CASES])
def test_an_extreme_run_stops_at_its_own_budget_and_draws_every_agent(graph, rule, over):
    out = distributed_view(graph, rule, _values(over), _x0(), 20.0, 1e-4)
    note = out["note"] or ""
    assert "max_events" in note or "t_end" in note, note       # the engine's own stop
    assert "wall-time budget" not in note and "not drawn" not in str(out["traj"])
    curves = _curves(out["traj"])
    assert len(curves) == 200                                    # every agent, drawn
    assert json_bytes(out["traj"]) <= OUTPUT_BYTES["traj"]
    # drawn to where the run stopped, from t = 0
    t_last = max(float(np.max(np.asarray(t.x, dtype=float))) for t in curves)
    t_first = min(float(np.min(np.asarray(t.x, dtype=float))) for t in curves)
    stats = {r["quantity"]: r["value"] for r in out["stats"]}
    assert t_first == 0.0 and t_last > 0.0
    assert "status" in stats and stats["status"] in note


def test_the_request_path_answers_with_the_plots_before_its_deadline(graph):
    """Through the low-priority child with its deadline, as a student's request runs."""
    out = distributed_request(graph, "dfj-dist", _values({"sigma": "1e-12"}), _x0(), 20.0, 1e-4)
    assert "max_events" in (out["note"] or "")
    assert len(_curves(out["traj"])) == 200
