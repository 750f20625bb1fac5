"""Issue 20: each command imports what it uses, no more (start-up by what a command uses).

``simulate --graph example1 --rule thm5 --json`` (5 ms of work) took 2.9x a bare
``import numpy, scipy.sparse``, ``info`` 2.0x: every command paid for scipy.optimize,
pandas and the rest. This test runs each command in a fresh interpreter and asserts
which of the heavy modules are in ``sys.modules`` afterwards -- not a timing (the
ratios are measured with farm-bench in docs/PERFORMANCE.md).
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
    # per-agent engine its kernels, continuous control its root search, the oracle its
    # multiprecision, a table its DataFrame
    (["simulate", "--graph", "example1", "--rule", "thm5", "--json"], ()),
    (["simulate", "--graph", "example2", "--rule", "thm9", "--json"], ()),
    (["simulate", "--graph", "example1", "--rule", "cor3"], ()),
    (["simulate", "--graph", "ring:40", "--rule", "thm6", "--json"], ("numba",)),
    (["simulate", "--graph", "ring:12", "--rule", "seyboth", "--seed", "1", "--json",
      "--summary"], ("numba",)),
    (["simulate", "--graph", "example1", "--rule", "continuous", "--json"], ("scipy.optimize",)),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--digits", "30", "--json"],
     ("mpmath",)),
    (["reproduce", "--table", "1", "--runs", "2"], ("pandas", "numba")),
    (["reproduce", "--table", "4", "--runs", "2"], ("pandas", "scipy.optimize", "numba")),
]


def _loaded(argv):
    out = subprocess.run([sys.executable, "-c", _DRIVER, json.dumps(HEAVY), *argv],
                         capture_output=True, text=True, cwd=ROOT, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    if argv == ["--help"]:           # argparse exits after printing the help
        assert out.returncode == 0, out.stderr
        out = subprocess.run([sys.executable, "-c",
                              "import sys, json\nfrom app.entry import build_parser\n"
                              "build_parser()\n"
                              f"print(json.dumps({{'code': 0, 'loaded': sorted(m for m in "
                              f"{list(HEAVY)!r} if m in sys.modules)}}))"],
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
