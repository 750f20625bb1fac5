"""Issue 20: numba is a default dependency; the plain-Python twin stays the fallback.

``pip install etc-consensus`` ran the per-agent engine in plain Python (~100x slower):
numba was only in the ``fast`` and ``test`` extras. Now it is in
``[project].dependencies``; ``--json`` names the backend that ran; the kernels compile
once into numba's cache and the first run says so on stderr.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[2]
RUN = ["simulate", "--graph", "ring:12", "--rule", "seyboth", "--seed", "3", "--json",
       "--summary"]


def _cli(argv, **env):
    return subprocess.run([sys.executable, "-m", "app.entry", *argv], capture_output=True,
                          text=True, cwd=ROOT, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT), **env})


def test_numba_is_a_default_dependency():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {Requirement(r).name for r in project["dependencies"]}
    assert "numba" in names
    # the old extra stays as an alias, so `pip install etc-consensus[fast]` still works
    assert [Requirement(r).name for r in project["optional-dependencies"]["fast"]] == ["numba"]


def test_json_names_the_backend_and_the_fallback_gives_the_same_run():
    fast, plain = _cli(RUN), _cli(RUN, ETC_NO_NUMBA="1")
    assert fast.returncode == plain.returncode == 0, fast.stderr + plain.stderr
    a, b = json.loads(fast.stdout), json.loads(plain.stdout)
    assert a["backend"] == "numba" and b["backend"] == "python"
    for key in ("n_broadcasts", "T1", "status", "consensus_value"):
        assert a[key] == b[key], key


@pytest.mark.slow
def test_the_first_run_says_it_compiles_and_the_second_does_not(tmp_path):
    cache = str(tmp_path / "numba-cache")            # an empty cache: numba compiles
    first = _cli(RUN, NUMBA_CACHE_DIR=cache)
    assert first.returncode == 0, first.stderr
    assert "compiling (once)" in first.stderr
    second = _cli(RUN, NUMBA_CACHE_DIR=cache)
    assert second.returncode == 0 and "compiling" not in second.stderr
    a, b = json.loads(first.stdout), json.loads(second.stdout)
    same = [k for k in a if "time" not in k]           # the wall and CPU times differ
    assert same and {k: a[k] for k in same} == {k: b[k] for k in same}
