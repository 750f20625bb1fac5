"""Long CLI work: ``--max-wall`` stops it with status ``budget`` (or one line, exit 3, where
there is nothing to print yet), output paths are refused before the run, and
``--progress`` puts a line on stderr (never on stdout)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from consensus.cli.commands import main

ROOT = Path(__file__).resolve().parents[2]


def _run(capsys, *argv):
    t0 = time.perf_counter()
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err, time.perf_counter() - t0


def test_max_wall_stops_a_long_simulate_with_what_it_did(capsys):
    # Theorem 9 on a 20,000-agent ring to t = 10^12: millions of instants (hours)
    code, out, err, took = _run(capsys, "simulate", "--graph", "ring:20000", "--rule", "thm9",
                                "--t-end", "1e12", "--max-events", "100000000",
                                "--max-wall", "1", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "budget"
    assert "stopped by the wall-time budget" in d["message"]
    assert "round-off check was not run" in d["message"]
    assert d["n_events_total"] > 10 and d["t_final"] > 0      # what it did
    assert took < 30                                         # not hours


def test_max_wall_stops_a_sweep_with_the_rows_done(capsys):
    # Theorem 9 on a 2,000-agent ring to t = 10^6: about 2 * 10^6 instants a run (its
    # diagnostics take no time: T0 needs the degrees only)
    code, out, err, took = _run(capsys, "sweep", "--graph", "ring:2000", "--rule", "thm9",
                                "--gammas", "0.5,0.9", "--runs", "20", "--t-end", "1e6",
                                "--max-events", "100000000", "--max-wall", "1", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "budget" and "stopped by --max-wall 1 s" in d["message"]
    done = sum(r["runs"] for r in d["rows"])
    assert done == d["runs_done"] < 40
    assert sum(r["budget"] for r in d["rows"]) >= 1            # a run cut short says so
    assert took < 30


@pytest.mark.slow
def test_work_without_a_clock_ends_with_one_line():
    """The oracle's diagnostics on 200 agents (mpmath's eigensolver, minutes) look at no
    clock: the hard stop ends them, one line and exit 3."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "app.entry", "simulate", "--graph", "ring:200",
                        "--rule", "thm5", "--digits", "50", "--max-wall", "1"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 3, p.stderr
    assert p.stdout == ""
    (line,) = p.stderr.strip().splitlines()
    assert line.startswith("etc-consensus: budget: simulate --rule thm5 --digits 50 was "
                           "stopped after") and "(--max-wall 1)" in line
    assert time.perf_counter() - t0 < 60


@pytest.mark.parametrize("value", ["0", "-3", "soon"])
def test_bad_max_wall(capsys, value):
    code, out, err, _ = _run(capsys, "simulate", "--graph", "example1", "--rule", "thm5",
                             "--max-wall", value)
    assert code == 2 and out == "" and err.count("\n") == 1 and "--max-wall" in err


def _kinds(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    yield str(fifo), "is a FIFO"
    yield str(tmp_path), "is a directory"
    yield str(tmp_path / "no" / "such.csv"), "no folder"
    if os.geteuid() != 0:                                     # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        yield str(ro / "x.csv"), "is not writable"


@pytest.mark.parametrize("command", [
    ["simulate", "--graph", "ring:20000", "--rule", "thm9", "--t-end", "1e12", "--csv"],
    ["simulate", "--graph", "example1", "--rule", "thm5", "--save-scenario"],
    ["simulate", "--graph", "example2", "--rule", "seyboth", "--csv"],
    ["sweep", "--graph", "ring:2000", "--rule", "thm6", "--t-end", "1e6", "--csv"],
    ["figure", "--graph", "example1", "--out"],
])
def test_output_paths_are_refused_before_the_run(capsys, tmp_path, command):
    for path, why in _kinds(tmp_path):
        code, out, err, took = _run(capsys, *command, path)
        assert code == 2 and out == "", (path, err)
        assert err.count("\n") == 1 and why in err and command[-1] in err, err
        assert took < 5, (path, took)                        # at once, not after the run


def test_dev_null_is_a_fine_output(capsys):
    code, out, err, _ = _run(capsys, "simulate", "--graph", "example1", "--rule", "thm5",
                             "--csv", os.devnull)
    assert code == 0, err


def test_progress_line_on_stderr(capsys):
    code, out, err, _ = _run(capsys, "sweep", "--graph", "example1", "--rule", "thm5",
                             "--gammas", "0.5,0.9", "--runs", "5", "--progress", "--json")
    assert code == 0
    json.loads(out)                                           # stdout: the JSON alone
    assert "sweep thm5" in err and "10/10" in err and "run" in err
    code, out, err, _ = _run(capsys, "simulate", "--graph", "ring:20000", "--rule", "thm9",
                             "--t-end", "1e12", "--max-wall", "1.5", "--progress", "--json")
    assert code == 0
    assert json.loads(out)["status"] == "budget"
    assert "simulate --rule thm9" in err and "of 1.5 s budget" in err


def test_no_progress_line_off_a_terminal_without_the_flag(capsys):
    code, out, err, _ = _run(capsys, "sweep", "--graph", "example1", "--rule", "thm5",
                             "--gammas", "0.5", "--runs", "3", "--json")
    assert code == 0 and err == ""


@pytest.mark.slow
def test_compiled_code_that_never_returns_ends_the_process():
    """seyboth on 3,000 agents computes lambda_2 by LAPACK's dense eigensolver (minutes
    here), one call the signal cannot interrupt: the watchdog ends the process, within
    its bound instead of minutes."""
    from consensus.cli.budget import GRACE, LAST_GRACE

    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "app.entry", "simulate", "--graph", "ring:3000",
                        "--rule", "seyboth", "--t-end", "1e9", "--max-wall", "1"],
                       capture_output=True, text=True, timeout=180, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    took = time.perf_counter() - t0
    assert p.returncode == 3, p.stderr[-500:]
    assert p.stdout == ""
    (line,) = [x for x in p.stderr.splitlines() if x.strip()]
    assert line.startswith("etc-consensus: budget: simulate --rule seyboth was stopped after")
    # inside LAPACK the watchdog ends it; on a loaded machine the signal may land before
    assert "cannot be interrupted" in line or "before it had a result to print" in line
    assert took < 1 + GRACE + LAST_GRACE + 30          # the imports, on a loaded machine


def test_a_paused_block_is_outside_the_hard_stop_and_the_rest_inside():
    """``hard_stop(...).paused()``: the compiled loop's loading (a sleep here, longer than
    the budget and its grace) is not counted; after it, the budget's remainder still is."""
    import time as _time

    from consensus.cli import budget as _budget

    start = _time.perf_counter()
    with pytest.raises(_budget.BudgetStop) as stop:
        with _budget.hard_stop(0.2, "the test") as clock:
            with clock.paused():
                _time.sleep(_budget.GRACE + 0.6)        # past 0.2 s + grace: not counted
            paused_until = _time.perf_counter()
            while _time.perf_counter() - paused_until < 30:   # the run's work: counted
                pass
    took = _time.perf_counter() - paused_until
    assert 0.2 <= took < 0.2 + _budget.GRACE + 1.0, took
    assert "the test was stopped after" in str(stop.value)
    assert _time.perf_counter() - start > _budget.GRACE + 0.6
