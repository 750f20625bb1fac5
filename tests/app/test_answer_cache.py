"""A class's repeated scenarios are answered from the process's recent answers (issue 18),
and only answers that a rerun would give again are kept."""

from __future__ import annotations

import pytest

from app.compute.answer_cache import AnswerCache, answer_key
from app.compute.distributed import PARAMETERS
from app.state import graph_to_store
from consensus import EXAMPLE1_X0
from consensus.network import presets

from callback_harness import call, dash_app  # noqa: F401 -- fixtures


def _panels(call, x0, gamma, rule="thm5"):
    return call("fig-traj.figure", "gamma-slider.value", graph_to_store(presets.example1()), x0,
                rule, gamma, "auto", 20, 1e-4, [], *[""] * len(PARAMETERS))


def test_the_same_scenario_is_answered_from_the_cache_with_the_same_answer(call, dash_app):
    answers = dash_app.server.extensions["etc_answers"]
    x0 = list(EXAMPLE1_X0)
    first = _panels(call, x0, 0.437)
    hits = answers.hits
    again = _panels(call, x0, 0.437)
    assert answers.hits == hits + 1
    assert again == first
    other = _panels(call, x0, 0.438)              # another γ: computed, and different
    assert answers.hits == hits + 1 and other[0] != first[0]
    moved = _panels(call, [x0[0] + 1e-9, *x0[1:]], 0.437)     # another x(0): computed
    assert answers.hits == hits + 1 and moved[0] != first[0]


def test_a_run_cut_by_its_wall_time_budget_is_not_kept(call, dash_app, monkeypatch):
    answers = dash_app.server.extensions["etc_answers"]
    monkeypatch.setattr("app.compute.simulation.WALL_TIME", 1e-9)
    before = len(answers)
    out = _panels(call, [9.0, -3.0, 2.5, 0.125], 0.61)
    assert "budget" in str(out[5])                # stopped by the budget, and said so
    assert len(answers) == before


def test_the_cache_keeps_its_byte_bound_least_recent_out_first():
    cache = AnswerCache(max_bytes=1000, max_entry_bytes=600)
    keys = [answer_key("k", i) for i in range(5)]
    answer = {"s": "x" * 292}                     # 300 bytes of JSON: {"s":"xx...x"}
    for k in keys[:3]:
        cache.put(k, answer)
    assert cache.nbytes == 900
    cache.get(keys[0])                            # now the most recent
    cache.put(keys[3], answer)                    # keys[1] goes out
    assert cache.get(keys[1]) is None and cache.get(keys[0]) == answer
    assert cache.nbytes == 900
    cache.put(keys[4], {"s": "x" * 692})          # beyond one entry's bound: not kept
    assert cache.get(keys[4]) is None
    assert sum(cache.get(k) is not None for k in keys) == 3


def test_the_cache_holds_json_bytes_and_gives_back_what_dash_would_send():
    """Kept as JSON, not objects (their memory is about twice their JSON): the bound in
    bytes is what the cache holds, and a hit sends the same bytes as the first answer."""
    import numpy as np
    from plotly.io.json import to_json_plotly

    cache = AnswerCache(max_bytes=10_000)
    answer = {"fig": {"data": [{"x": np.linspace(0, 1, 5), "y": [0.1, float("nan"), 2.0]}]},
              "note": "", "deterministic": True}
    cache.put("k", answer)
    assert all(isinstance(v, bytes) for v in cache._items.values())
    assert cache.nbytes == len(to_json_plotly(answer).encode())
    assert to_json_plotly(cache.get("k")) == to_json_plotly(answer)
    assert cache.get("k") is not cache.get("k")   # decoded afresh: a caller cannot alter it


def test_keys_tell_apart_what_json_would_merge():
    assert answer_key(1, 2) != answer_key([1, 2]) != answer_key(1.0000000000000002, 2)
    assert answer_key({"a": 1, "b": 2}) == answer_key({"b": 2, "a": 1})
