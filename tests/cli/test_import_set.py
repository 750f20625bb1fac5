"""Issue 20: each command imports what it uses, no more (start-up by what a command uses).

``simulate --graph example1 --rule thm5 --json`` (5 ms of work) took 2.9x a bare
``import numpy, scipy.sparse``, ``info`` 2.0x: every command paid for scipy.optimize,
pandas and the rest. This test runs each command in a fresh interpreter and asserts
which of the heavy modules are in ``sys.modules`` afterwards -- not a timing (the
ratios are in docs/PERFORMANCE.md, section 13). The package's own modules are held to
it too: ``info`` and ``simulate`` declare only their own flags and load only the rules
they run (the parser built every command's flags, importing the per-agent rules and the
sweep; the registry imported all sixteen rules), and ``reproduce`` prints its rows
without pandas, which only ``--format csv`` loads (``DataFrame.to_csv``). ``reproduce
--table 4`` loads neither numba (a batch of at most ``compiled.SMALL_RUNS`` runs on a small
graph takes the event loop's plain-Python form) nor scipy.optimize (continuous control's
``T1`` is the root of the exact exponential, :mod:`consensus.centralised.ball_entry`).
Nor do ``info`` and ``simulate`` on the paper's examples load scipy.linalg,
scipy.sparse.linalg or scipy.sparse.csgraph (``DEFERRED``): numpy's eigenvalues and
the reachability matrix's SCCs stand in on small graphs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("scipy.optimize", "pandas", "plotly", "networkx", "mpmath", "numba", "dash")

_DRIVER = """
import contextlib, io, json, sys
from app.entry import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(sys.argv[2:])
heavy = json.loads(sys.argv[1])
print(json.dumps({"code": code, "loaded": sorted(m for m in heavy if m in sys.modules)}))
"""

#: (argv, the heavy modules the run needs)
CASES = [
    (["--help"], ()),
    (["info", "--graph", "example1"], ()),
    (["info", "--graph", "example2", "--json"], ()),
    (["info", "--graph", "ring:600"], ()),
    # what a run needs, it loads: the paper's examples run the event loop's plain-Python
    # form (the compiled loop's source, the same bits: numba's loading would be most of
    # their time), a larger graph or a batch the compiled loop (numba, issue 23), the
    # per-agent engine its kernels, the oracle its
    # multiprecision; a table is printed without pandas (only its CSV is pandas'); a row of
    # Tables 4 and 5 (up to compiled.SMALL_RUNS runs of a small graph) takes the kernel's
    # plain form too, and continuous control's T1 needs no scipy.optimize (the entry into
    # the ball is found on the eigen decomposition, or expm for a defective path graph)
    (["simulate", "--graph", "example1", "--rule", "thm5", "--json"], ()),
    (["simulate", "--graph", "example2", "--rule", "thm9", "--json"], ()),
    (["simulate", "--graph", "example1", "--rule", "cor3"], ()),
    (["simulate", "--graph", "ring:40", "--rule", "thm6", "--json"], ("numba",)),
    (["simulate", "--graph", "ring:12", "--rule", "seyboth", "--seed", "1", "--json",
      "--summary"], ("numba",)),
    (["simulate", "--graph", "example1", "--rule", "continuous", "--json"], ()),
    (["simulate", "--graph", "ring:9", "--rule", "continuous", "--json"], ()),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--digits", "30", "--json"],
     ("mpmath",)),
    # a gamma table is one batch of 9 x runs: above SMALL_RUNS at 8 runs, not at 7
    (["reproduce", "--table", "1", "--runs", "8"], ("numba",)),
    (["reproduce", "--table", "2", "--runs", "7", "--format", "json"], ()),
    (["reproduce", "--table", "4"], ()),
    (["reproduce", "--table", "4", "--runs", "2", "--format", "latex"], ()),
    (["reproduce", "--table", "4", "--runs", "2", "--format", "csv"], ("pandas",)),
    (["reproduce", "--table", "5", "--runs", "64", "--format", "json"], ()),
    (["reproduce", "--table", "4", "--runs", "65"], ("numba",)),
]

_RULE_MODULES = tuple(f"consensus.centralised.rules.{m}" for m in (
    "error_norm", "lyapunov", "simple", "periodic", "band", "continuous", "dimarogonas"))
#: The package's modules a command does not use, which it must not import.
_NOT_FOR_INFO = ("consensus.distributed.rules", "consensus.cli.distributed", "consensus.cli.sweep",
                 "consensus.cli.budget", "consensus.centralised.simulate",
                 "consensus.readwrite.scenario") + _RULE_MODULES
#: (argv, those of the package's modules it may load of ``OWN``)
OWN = _NOT_FOR_INFO + ("consensus.distributed", "consensus.analysis.experiments")
OWN_CASES = [
    (["info", "--graph", "example1"], ()),
    (["info", "--graph", "example2", "--json"], ()),
    (["info", "--graph", "example1", "--a", "0.05"], ("consensus.centralised.rules.error_norm",)),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--json"],
     ("consensus.cli.distributed", "consensus.cli.budget", "consensus.centralised.simulate",
      "consensus.readwrite.scenario", "consensus.distributed",
      "consensus.centralised.rules.error_norm")),
    (["simulate", "--graph", "example2", "--rule", "thm9", "--json"],
     ("consensus.cli.distributed", "consensus.cli.budget", "consensus.centralised.simulate",
      "consensus.readwrite.scenario", "consensus.distributed",
      "consensus.centralised.rules.periodic")),
]


#: Deferred by issue 20's second pass: scipy.linalg (and scipy.sparse.linalg, and csgraph,
#: whose import pulls both) cost 60-80 ms of a 0.4 s start. A small graph's eigenvalues
#: are numpy's (``numpy.linalg.eigvalsh``), its SCCs come from the reachability matrix
#: up to ``diagnostics.SCC_DENSE_LIMIT`` agents; the sparse solvers, csgraph above that
#: size, and continuous control's ``expm`` (a trajectory; a T1 search on more than 8
#: agents) load them.
DEFERRED = ("scipy.linalg", "scipy.sparse.linalg", "scipy.sparse.csgraph")
DEFERRED_CASES = [
    (["info", "--graph", "example1"], ()),
    (["info", "--graph", "example2", "--json"], ()),
    (["info", "--graph", "ring:64"], ()),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--json"], ()),
    (["simulate", "--graph", "example1", "--rule", "cor3"], ()),
    (["simulate", "--graph", "example2", "--rule", "thm9", "--json"], ()),
    (["simulate", "--graph", "example2", "--rule", "thm8", "--json"], ()),
    (["reproduce", "--table", "2", "--runs", "7", "--format", "json"], ()),
    # what needs them, loads them
    (["info", "--graph", "ring:65"], DEFERRED),
    (["simulate", "--graph", "example1", "--rule", "continuous", "--json"],
     ("scipy.linalg", "scipy.sparse.linalg")),
    (["reproduce", "--table", "4"], ()),   # its continuous row: eigen-sampled, no expm
    (["reproduce", "--table", "5", "--runs", "3", "--format", "json"], ()),
]


def _loaded(argv, watch=HEAVY):
    """Which of the modules ``watch`` are loaded after ``etc-consensus argv`` ran."""
    out = subprocess.run([sys.executable, "-c", _DRIVER, json.dumps(list(watch)), *argv],
                         capture_output=True, text=True, cwd=ROOT, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    if argv == ["--help"]:           # argparse exits after printing the help
        assert out.returncode == 0, out.stderr
        out = subprocess.run([sys.executable, "-c",
                              "import sys, json\nfrom app.entry import build_parser\n"
                              "build_parser()\n"
                              f"print(json.dumps({{'code': 0, 'loaded': sorted(m for m in "
                              f"{list(watch)!r} if m in sys.modules)}}))"],
                             capture_output=True, text=True, cwd=ROOT, timeout=600,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["code"] == 0, out.stderr
    return set(res["loaded"])


@pytest.mark.parametrize("argv,needs", CASES, ids=[" ".join(c[0][:4]) for c in CASES])
def test_each_command_imports_only_the_heavy_modules_it_uses(argv, needs):
    loaded = _loaded(argv)
    assert loaded == set(needs), f"{' '.join(argv)}: loaded {sorted(loaded)}, needs {sorted(needs)}"


@pytest.mark.parametrize("argv,uses", OWN_CASES, ids=[" ".join(c[0][:4]) for c in OWN_CASES])
def test_each_command_imports_only_the_package_modules_it_uses(argv, uses):
    """``info`` needs no rule module (but error_norm's ``resolve_a`` for a given ``--a``),
    no budget, no per-agent rule; ``simulate`` of a centralised rule loads that rule's
    module and no other rule's."""
    loaded = _loaded(argv, OWN)
    assert loaded == set(uses), (f"{' '.join(argv)}: loaded {sorted(loaded - set(uses))} it does "
                                 f"not use; did not load {sorted(set(uses) - loaded)}")


def test_the_json_of_a_file_read_loads_no_pandas_where_a_preset_does_not(tmp_path):
    """A CSV file is read by pandas' C engine (its one use here); a GraphML file by
    networkx; the same graph as a preset needs neither."""
    path = tmp_path / "ring.csv"
    path.write_text("source,target\n" + "".join(f"{i},{(i + 1) % 40}\n" for i in range(40)))
    assert _loaded(["info", "--graph", str(path), "--json"]) == {"pandas"}
    gml = tmp_path / "ring.graphml"
    from consensus.network.presets import directed_ring
    from consensus.readwrite.io import write_graph

    write_graph(directed_ring(6), gml)
    assert _loaded(["info", "--graph", str(gml)]) == {"networkx"}


@pytest.mark.parametrize("argv,needs", DEFERRED_CASES,
                         ids=[" ".join(c[0][:4]) for c in DEFERRED_CASES])
def test_scipy_linalg_loads_only_where_a_run_needs_it(argv, needs):
    loaded = _loaded(argv, DEFERRED)
    assert loaded == set(needs), f"{' '.join(argv)}: loaded {sorted(loaded)}, needs {sorted(needs)}"
