"""The command line says "compiling (once)" on stderr when the compiled event loop's cache is
cold (issue 23), and nothing when it is warm."""

import pytest

from consensus.centralised import compiled
from consensus.cli.commands import main

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")


def _simulate(capsys, graph="ring:40"):
    # a graph above compiled.SMALL_AGENTS: the run takes the compiled loop
    code = main(["simulate", "--graph", graph, "--rule", "thm5"])
    return code, capsys.readouterr()


def test_a_cold_cache_is_announced_once(capsys, monkeypatch):
    compiled.warm()  # compiled for real; then pretend this process has not loaded it yet
    monkeypatch.setitem(compiled._STATE, "ready", False)
    monkeypatch.setattr(compiled, "cache_is_warm", lambda: False)
    code, out = _simulate(capsys)
    assert code == 0
    assert out.err.count("compiling (once)") == 1
    assert "compiling" not in out.out


def test_the_papers_examples_compile_nothing(capsys, monkeypatch):
    """Example 1 runs the kernel's plain-Python form (the same source): no compile, so
    no notice, even with a cold cache."""
    monkeypatch.setitem(compiled._STATE, "ready", False)
    monkeypatch.setattr(compiled, "cache_is_warm", lambda: False)
    warmed = []
    monkeypatch.setattr(compiled, "warm", lambda: warmed.append(1))
    code, out = _simulate(capsys, "example1")
    assert code == 0 and "compiling" not in out.err and warmed == []


def test_a_warm_cache_says_nothing(capsys):
    compiled.warm()
    code, out = _simulate(capsys)
    assert code == 0 and "compiling" not in out.err
