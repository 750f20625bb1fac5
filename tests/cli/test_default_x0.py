"""One default x(0) everywhere (issue 17, "the same seed is the same x(0)").

Without ``--x0`` or ``--seed`` the CLI runs the paper's examples from the paper's x(0)
(Section 5), as the dashboard's page opens them; any other graph from seed 0's draw; a
seed is the same draw in the CLI, the Python API and the dashboard, to the bit. Each
case compares the CLI's JSON with what the dashboard computes for its own default
controls (the layout's x(0) radio and seed box), not with a copy of the expected numbers.
"""

import json

import numpy as np
import pytest

from app import ids
from app.compute.simulation import make_x0
from consensus import random_x0
from consensus.cli.commands import main
from consensus.network.presets import (EXAMPLE1_X0, EXAMPLE2_X0, example1, example2,
                                       paper_example)
from consensus.readwrite.io import read_graph


def cli_json(capsys, *argv):
    assert main(list(argv) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def cli_text(capsys, *argv):
    assert main(list(argv)) == 0
    return capsys.readouterr().out


def dashboard_defaults():
    """The x(0) radio's and the seed box's values on a fresh page (app.layout)."""
    from app.layout import build_layout

    found = {}

    def walk(node):
        if getattr(node, "id", None) in (ids.X0_MODE, ids.X0_SEED):
            found[node.id] = node.value
        children = getattr(node, "children", None)
        for child in children if isinstance(children, (list, tuple)) else [children]:
            if child is not None and hasattr(child, "to_plotly_json"):
                walk(child)

    walk(build_layout())
    return found[ids.X0_MODE], found[ids.X0_SEED]


@pytest.mark.parametrize("name, build, paper, rule", [
    ("example1", example1, EXAMPLE1_X0, "thm5"),
    ("example2", example2, EXAMPLE2_X0, "thm8"),
    ("example2", example2, EXAMPLE2_X0, "seyboth"),
])
def test_without_x0_the_cli_runs_what_the_dashboard_opens_on(capsys, name, build, paper, rule):
    mode, seed = dashboard_defaults()
    shown, _ = make_x0(build(), mode, seed, "")
    out = cli_json(capsys, "simulate", "--graph", name, "--rule", rule)
    assert out["x0"] == shown == list(paper)
    assert out["x0_source"] == f"the paper's (Example {name[-1]}, Section 5)"
    text = cli_text(capsys, "simulate", "--graph", name, "--rule", rule)
    assert f"x(0)        the paper's (Example {name[-1]}, Section 5)" in text.splitlines()


@pytest.mark.parametrize("seed", [0, 3, 2**32 - 1])
def test_a_seed_is_one_x0_in_the_cli_the_api_and_the_dashboard(capsys, seed):
    """Up to the dashboard's largest seed (2**32 - 1; the CLI takes any)."""
    out = cli_json(capsys, "simulate", "--graph", "example1", "--rule", "thm5", "--seed", str(seed))
    shown, _ = make_x0(example1(), "random", str(seed), "")
    api = random_x0(4, seed)
    assert out["x0"] == shown == [float(v) for v in api]       # bit for bit, not rounded
    assert out["x0"] != list(EXAMPLE1_X0)
    assert out["x0_source"] == f"random, seed {seed}"


def test_other_graphs_default_to_seed_zero(capsys):
    out = cli_json(capsys, "simulate", "--graph", "ring:5", "--rule", "thm5")
    assert out["x0"] == [float(v) for v in random_x0(5, 0)]
    assert out["x0_source"] == "random, seed 0"


def test_an_edited_example_is_not_the_papers_network(tmp_path, capsys):
    """Example 1 with one weight changed keeps 4 agents but is another network: the
    paper's x(0) is not its default (the dashboard's rule, ``paper_example``)."""
    lap = _dense(example1().laplacian)
    edited = lap.copy()
    edited[0, 1], edited[0, 0] = 3.0, -3.0   # agent 1 listens to 2 at 3, not 2
    for name, matrix in (("same.csv", lap), ("edited.csv", edited)):
        np.savetxt(tmp_path / name, _adjacency(matrix), delimiter=",")
    same = cli_json(capsys, "simulate", "--graph", str(tmp_path / "same.csv"), "--rule", "thm5")
    other = cli_json(capsys, "simulate", "--graph", str(tmp_path / "edited.csv"), "--rule", "thm5")
    assert paper_example(read_graph(str(tmp_path / "same.csv"))) == "example1"
    assert same["x0"] == list(EXAMPLE1_X0)
    assert other["x0"] == [float(v) for v in random_x0(4, 0)]
    assert other["x0_source"] == "random, seed 0"


def _dense(m):
    return np.array(m.toarray() if hasattr(m, "toarray") else m, dtype=float)


def _adjacency(laplacian):
    a = np.array(laplacian, dtype=float)   # L = A - D (Section 2): off the diagonal, A
    np.fill_diagonal(a, 0.0)
    return a
