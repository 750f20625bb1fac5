"""The dashboard's γ sweep: the package's batch engine in sizeable chunks, its fields, its paper markers.

Correctness only (no timings: the speed is measured in benchmarks/sweep_weight.py):

* the job's rows equal ``gamma_sweep``'s for the same seed, bit for bit, however
  the (γ, run) pairs are cut into chunks;
* progress arrives chunk by chunk, the first one small and the later ones
  large (not run by run);
* every sweep field out of its range is named with the range, never replaced;
* the paper's markers appear only on the paper's own graph, with the finding
  of docs/REPRODUCTION.md beside them and a route that serves it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from app.callbacks import sweep as sweep_cb

from app.compute import sweep as sweep_job
from app.compute.simulation import MAX_EVENTS
from app.editor.editing import add_edge
from app.compute.paper_markers import (REPRODUCTION_PATH, REPRODUCTION_ROUTE, paper_frame, paper_graph,
                               paper_note, section_link)
from app.state import graph_to_store
from consensus import ParameterError, example1, example2
from consensus.analysis.experiments import gamma_sweep, initial_states, sweep_pairs
from consensus.analysis.paper import TABLES
from consensus.network.presets import GENERATORS

from callback_harness import dash_app  # noqa: F401 -- fixture

_COLS = ["min_interval", "n_events", "T1"]


def _job(rule="thm5", gmin=0.1, gmax=0.9, steps=30, runs=500, seed=0, graph=None):
    return sweep_job.new_job(graph_to_store(graph or example1()), rule, gmin, gmax, steps, runs, seed)


def test_the_dashboard_sweep_equals_gamma_sweep_and_arrives_in_chunks(monkeypatch):
    """30 γ × 500 runs (the issue's case): the rows are gamma_sweep's, bit for bit, and the
    progress comes in a few growing chunks, the first small."""
    job = _job()
    seen = []
    # chunk: the seconds a chunk aims at; so large, and the slow-chunk ceiling so high, that
    # the sizes depend on no clock (they grow by CHUNK_GROWTH from the first, up to
    # MAX_CHUNK_RUNS). With the real 2 s ceiling a loaded machine (a 64-pair chunk slower
    # than 0.5 s) rightly shrank the second chunk, and this test failed on CI's clock.
    monkeypatch.setattr(sweep_job, "CHUNK_CEILING", 1e12)
    out = sweep_job.run_job(job, seen.append, chunk=1e9)
    assert out["state"] == "done" and out["stopped"] == 0
    ref = gamma_sweep(example1(), "thm5", job["gammas"], runs=500, seed=0, max_events=MAX_EVENTS)
    got = sweep_cb.job_frame(out)
    np.testing.assert_array_equal(got["gamma"].to_numpy(), ref["gamma"].to_numpy())
    np.testing.assert_array_equal(got[_COLS].to_numpy(), ref[_COLS].to_numpy())
    np.testing.assert_allclose(got["tau0"].to_numpy(float), ref["tau0"].to_numpy(), rtol=1e-15)

    done = [p["done_runs"] for p in seen]
    sizes = np.diff([0, *done]).tolist()
    assert done[-1] == 15_000
    # the first chunk is small (first progress soon), the second 4x larger, then 16x (the
    # cost model of two chunks says: more), up to 8,192 pairs; the last 2,392 pairs join the
    # last chunk: 4 publications for 15,000 runs, not 15,000
    assert sweep_job.first_chunk(4, 500) == 64
    assert sizes == [64, 256, 4096, 15_000 - 4_416]
    rows = [len(p["rows"]) for p in seen]
    assert rows == sorted(rows) and rows[-1] == 30
    assert all(set(p) >= {"rows", "done_runs", "state"} and "graph" not in p for p in seen)
    seen.clear()
    sweep_job.run_job(_job(steps=3, runs=40), seen.append, chunk=0.0)
    assert [p["done_runs"] for p in seen] == [40, 80, 120]             # target 0: the first size


@pytest.mark.parametrize("cuts", [(7, 13, 40), (1, 2, 3, 59), (30,)])
def test_any_cut_into_chunks_gives_the_same_runs(cuts):
    """sweep_pairs over consecutive chunks = the runs of one batch, whatever the cuts
    (inside a γ or across several)."""
    g, gammas, runs = example2(), [0.2, 0.5, 0.8], 20
    x0s = initial_states(g.n_agents, runs, 5)
    bounds = [0, *cuts, len(gammas) * runs]
    parts = [sweep_pairs(g, "thm8", gammas, x0s, a, b, max_events=MAX_EVENTS)
             for a, b in zip(bounds, bounds[1:])]
    whole = sweep_pairs(g, "thm8", gammas, x0s, 0, len(gammas) * runs, max_events=MAX_EVENTS)
    chunked = pd.DataFrame([r for p in parts for r in p])
    pd.testing.assert_frame_equal(chunked, pd.DataFrame(whole))
    ref = gamma_sweep(g, "thm8", gammas, runs=runs, seed=5, max_events=MAX_EVENTS)
    means = chunked.groupby(np.repeat(np.arange(3), runs))[_COLS].mean()   # another summation order
    np.testing.assert_allclose(means.to_numpy(), ref[_COLS].to_numpy(), rtol=1e-14)
    with pytest.raises(ParameterError, match="start, stop"):
        sweep_pairs(g, "thm8", gammas, x0s, 10, 61)


def test_chunk_sizes_adapt_to_the_graph_and_to_what_a_chunk_cost():
    assert sweep_job.first_chunk(4, 500) == 64 and sweep_job.first_chunk(4, 10) == 10
    assert sweep_job.first_chunk(200, 500) == 5 and sweep_job.first_chunk(2000, 500) == 1
    # 64 runs in 0.01 s, aiming at 0.5 s: grows 4x per chunk, up to MAX_CHUNK_RUNS
    assert sweep_job.next_chunk(64, 0.01, 0.5, 64) == 256
    assert sweep_job.next_chunk(4096, 0.1, 0.5, 64) == sweep_job.MAX_CHUNK_RUNS
    assert sweep_job.next_chunk(64, 0.3, 0.5, 5) == 128                 # near the target: 2x
    assert sweep_job.next_chunk(64, 0.01, 0.0, 7) == 7                  # target 0: the smallest
    assert sweep_job.next_chunk(64, 0.6, 0.5, 5) == 128                 # a second point for the model
    assert sweep_job.next_chunk(64, 4.0, 0.5, 5) == 32                  # beyond the ceiling
    # two chunks measure the fixed and the per-run cost: 25 pairs 0.18 s, 100 pairs 0.30 s
    # (a 40-agent ring) -> 0.0016 s per run, 0.14 s fixed -> 0.36 s of runs: 225 pairs
    assert sweep_job.next_chunk(100, 0.30, 0.5, 25, before=(25, 0.18)) == 225
    # fixed part beyond the target (0.8 s): as many runs as the fixed part costs (800), but
    # never more than CHUNK_CEILING's worth at the chunk's own cost per pair
    assert sweep_job.next_chunk(100, 0.9, 0.5, 25, before=(25, 0.825)) == 222   # 2 s at 9 ms/pair
    assert sweep_job.next_chunk(100, 0.3, 0.5, 25, before=(25, 0.29)) == 666    # noisy: capped
    assert sweep_job.next_chunk(256, 0.05, 0.5, 64, before=(64, 0.036)) == 4096   # 16x at most


def test_a_chunk_stops_at_the_sweeps_deadline():
    """A chunk never runs past the sweep's budget: its runs stop with status "budget",
    are counted as stopped early, and the job ends in state "budget"."""
    import time

    ring = GENERATORS["ring"](40)
    t0 = time.perf_counter()
    # 3 x 400 runs: about 2.7 s in the compiled loop, warm (3 x 64 took 0.43 s, near the
    # budget: one run of the suite finished it inside 0.3 s)
    job = sweep_job.run_job(_job(graph=ring, steps=3, runs=400), budget=0.3)
    assert time.perf_counter() - t0 < 5.0
    assert job["state"] == "budget" and job["stopped"] > 0


@pytest.mark.parametrize("field, args, needle", [
    ("γ from", (0.0, 0.9, 9, 10, 0), "γ from: must be a number strictly between 0 and 1, got 0"),
    ("γ from", (None, 0.9, 9, 10, 0), "γ from: must be a number strictly between 0 and 1, got nothing"),
    ("γ to", (0.1, 1.0, 9, 10, 0), "γ to: must be a number strictly between 0 and 1, got 1"),
    ("steps", (0.1, 0.9, 1.5, 10, 0), "steps: must be a whole number from 1 to 99, got 1.5"),
    ("steps", (0.1, 0.9, 100, 10, 0), "steps: must be a whole number from 1 to 99, got 100"),
    ("steps", (0.1, 0.9, 0, 10, 0), "steps: must be a whole number from 1 to 99, got 0"),
    ("runs", (0.1, 0.9, 9, 501, 0), "runs: must be a whole number from 1 to 500, got 501"),
    ("runs", (0.1, 0.9, 9, 2.5, 0), "runs: must be a whole number from 1 to 500, got 2.5"),
    ("seed", (0.1, 0.9, 9, 10, -1), "seed: must be a whole number from 0 to 2^63 - 1, got -1"),
    ("seed", (0.1, 0.9, 9, 10, 1.5), "seed: must be a whole number from 0 to 2^63 - 1, got 1.5"),
    ("seed", (0.1, 0.9, 9, 10, None), "seed: must be a whole number from 0 to 2^63 - 1, got nothing"),
    ("seed", (0.1, 0.9, 9, 10, 2**63), "seed: must be a whole number from 0 to 2^63 - 1, got 9223372036854775808"),
])
def test_every_sweep_field_out_of_range_is_named_with_its_range(field, args, needle):
    with pytest.raises(ParameterError) as err:
        sweep_job.new_job(graph_to_store(example1()), "thm5", *args)
    assert str(err.value).startswith(needle)


def test_sweep_fields_are_used_as_typed():
    job = sweep_job.new_job(graph_to_store(example1()), "thm5", 0.2, 0.8, 4.0, 3.0, 2**53 + 1)
    assert job["gammas"] == [0.2, 0.4, 0.6, 0.8] and job["runs"] == 3 and job["seed"] == 2**53 + 1


def test_the_start_callback_shows_the_field_message(dash_app):
    """`started` puts the message beside the sweep controls and starts nothing."""
    from dash import no_update

    from app import ids

    (key,) = [k for k, v in dash_app.callback_map.items()
              if k.startswith(f"..{ids.SWEEP_PENDING}.data")]
    started = dash_app.callback_map[key]["callback"].__wrapped__
    pending, msg, handoff, *view = started(1, graph_to_store(example1()), "thm5", 0.1, 0.9, 9, 10, -1)
    assert pending is no_update and handoff is no_update and "msg-error" in msg.className
    assert all(v is no_update for v in view)
    assert msg.children.startswith("seed: must be a whole number from 0 to 2^63 - 1, got -1")


# ---------------------------------------------------------------- the paper's markers
def test_paper_markers_only_on_the_papers_own_graph():
    g = example1()
    assert paper_graph(g) == "example1" and paper_graph(example2()) == "example2"
    edited = add_edge(g, g.labels[0], g.labels[2], 1.0)
    assert edited.name == "example1" and paper_graph(edited) is None
    assert _job(steps=3, runs=2, graph=edited)["paper"] is None
    assert _job(steps=3, runs=2)["paper"] == "example1"


def test_paper_frame_is_the_published_table():
    t1 = paper_frame("example1", "thm5")
    assert t1.to_dict("records") == list(TABLES[1]["rows"])
    t5 = paper_frame("example2", "cor6")                      # Table 5, its row at γ = 0.9
    assert t5.to_dict("records")[0] == {"gamma": 0.9, "tau0": pytest.approx(np.nan, nan_ok=True),
                                        "min_interval": 0.0402, "n_events": 36.42, "T1": 2.1177}
    assert paper_frame("example2", "thm5") is None and paper_frame(None, "thm5") is None


@pytest.mark.parametrize("graph, rule, table, needles", [
    ("example1", "thm5", 1, ("1e-3", "1e-4", "Table 4")),
    ("example1", "cor3", 2, ("3 standard errors",)),
    ("example1", "thm6", 3, ("3 standard errors",)),
    ("example1", "thm9", 4, ("T1/T0",)),
    ("example2", "thm7", 5, ("4.3 more instants",)),
    ("example2", "cor6", 5, ("4.7 more instants",)),
    ("example2", "thm8", 5, ("agrees",)),
])
def test_paper_note_says_why_and_names_a_real_section(graph, rule, table, needles):
    number, text, section = paper_note(graph, rule)
    assert number == table and all(n in text for n in needles)
    doc = REPRODUCTION_PATH.read_text()
    assert f"\n## {section}\n" in doc
    link = section_link(section)
    assert link.startswith(REPRODUCTION_ROUTE + "#:~:text=%23%23%20Table%20")


def test_the_note_beside_the_plot_and_the_route_it_links_to(dash_app):
    from app import ids

    job = sweep_job.published(sweep_job.run_job(_job(rule="thm6", steps=3, runs=2)))
    aside = sweep_cb.paper_aside(job)
    text = str(aside.to_plotly_json())
    assert "Table 3" in text and "3 standard errors" in text
    fig = sweep_cb.job_figure(job, "t")
    assert [t.name for t in fig.data if t.showlegend is not False][-1] == "paper (Table 3)"
    assert sweep_cb.paper_aside({**job, "paper": None}) is None
    (key,) = [k for k in dash_app.callback_map if k.startswith(f"{ids.SWEEP_PAPER_NOTE}.children")]
    assert dash_app.callback_map[key]["inputs"] == [{"id": ids.SWEEP_STORE, "property": "data"}]
    client = dash_app.server.test_client()
    r = client.get(REPRODUCTION_ROUTE)
    assert r.status_code == 200 and r.mimetype == "text/plain"
    assert "Table 2 (Corollary 3) and Table 3 (Theorem 6) — agree" in r.get_data(as_text=True)
