"""The CLI contract (issue 2): JSON keys, negative x0, exit code 2 with one line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from consensus.cli.commands import main
from consensus.network.presets import EXAMPLE1_X0


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_info_json_keys(capsys):
    code, out, _ = run(capsys, "info", "--graph", "example2", "--json")
    d = json.loads(out)
    assert code == 0
    for key in ("strongly_connected", "has_spanning_tree", "sccs", "xi", "lambda2", "beta_m",
                "a_default", "T0", "tau0"):
        assert key in d
    assert d["sccs"] == [[0, 1, 2, 3], [4, 5, 6]] and d["has_spanning_tree"]


def test_info_gamma_changes_T0_and_tau0(capsys):
    _, out1, _ = run(capsys, "info", "--graph", "example1", "--json", "--gamma", "0.1")
    _, out9, _ = run(capsys, "info", "--graph", "example1", "--json", "--gamma", "0.9")
    d1, d9 = json.loads(out1), json.loads(out9)
    assert round(d1["tau0"], 4) == 0.0044 and round(d9["tau0"], 4) == 0.0111  # Table 1
    assert d9["T0"] == pytest.approx(0.1)


@pytest.mark.parametrize("form", ["equals", "separate"])
def test_simulate_json_with_negative_x0(capsys, form):
    x0 = ",".join(str(v) for v in EXAMPLE1_X0)
    args = [f"--x0={x0}"] if form == "equals" else ["--x0", x0]
    code, out, _ = run(capsys, "simulate", "--graph", "example1", "--rule", "thm5", *args, "--json")
    d = json.loads(out)
    assert code == 0 and d["x0"] == list(EXAMPLE1_X0)
    for key in ("rule", "gamma", "a", "consensus_value", "event_times", "n_events",
                "min_interval", "T1", "status", "x0"):
        assert key in d
    assert d["event_times"][0] == 0 and round(d["consensus_value"], 4) == 1.6304


def test_simulate_seed_draws_x0(capsys):
    _, out, _ = run(capsys, "simulate", "--graph", "example1", "--rule", "thm6", "--seed", "3", "--json")
    x0 = json.loads(out)["x0"]
    assert np.allclose(x0, np.random.default_rng(3).uniform(-5, 5, 4))


def test_simulate_csv(tmp_path, capsys):
    path = tmp_path / "run.csv"
    code, _, _ = run(capsys, "simulate", "--graph", "example2", "--rule", "thm7", "--csv", str(path))
    import pandas as pd

    df = pd.read_csv(path)
    assert code == 0 and list(df.columns[:4]) == ["t", "kind", "decided", "x_1"] and df["t"].iloc[0] == 0
    assert set(df["decided"]) == {"yes"}       # Example 2 is decided to its end (issue 24)


def test_reproduce_json_keys(capsys):
    code, out, _ = run(capsys, "reproduce", "--table", "1", "--runs", "2", "--format", "json")
    rows = json.loads(out)
    assert code == 0 and len(rows) == 9
    for key in ("gamma", "tau0", "min_interval", "n_events", "T1", "paper_tau0",
                "paper_min_interval", "paper_n_events", "paper_T1"):
        assert key in rows[0]
    code, out, _ = run(capsys, "reproduce", "--table", "5", "--runs", "2", "--format", "json")
    rows = json.loads(out)
    assert [r["rule"] for r in rows] == ["thm7", "cor6", "thm8", "thm9", "continuous"]


def test_reproduce_latex_is_booktabs(capsys):
    code, out, _ = run(capsys, "reproduce", "--table", "4", "--runs", "2", "--format", "latex")
    assert code == 0 and r"\toprule" in out and r"\midrule" in out and r"\bottomrule" in out


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "--graph", "nofile.csv", "--rule", "thm5"], "no such file"),
    (["simulate", "--graph", "example1", "--rule", "thm99"], "unknown rule"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--gamma", "1.5"], "gamma"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--gamma", "abc"], "gamma"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--a", "0.5"], "out of range"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--x0=1,2"], "has 2 values"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--x0=1,b,2,3"], "not a number"),
    (["simulate", "--graph", "example1", "--rule", "cor5"], "symmetric"),
    (["simulate", "--graph", "example2", "--rule", "thm5"], "use thm7"),
    (["simulate", "--graph", "example1", "--rule", "thm5", "--tol", "-1"], "tol"),
    (["reproduce", "--table", "7"], "table"),
    (["info", "--graph", "ring:x"], "integers"),
    (["info"], "required"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, fragment):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


@pytest.mark.parametrize("content, fragment", [
    (b"0,1\n1,nan\n", "not finite"),
    (b"0,1,2\n1,0\n", "ragged"),
    (b"0,-1\n1,0\n", "negative"),
    (b"", "empty"),
])
def test_bad_files_through_the_real_console_script(tmp_path, content, fragment):
    path = tmp_path / "g.csv"
    path.write_bytes(content)
    proc = subprocess.run([sys.executable, "-m", "consensus.cli.commands", "info", "--graph", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert fragment in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_scenario_file_reproduces_the_run(tmp_path, capsys):
    path = tmp_path / "s.json"
    _, out1, _ = run(capsys, "simulate", "--graph", "example2", "--rule", "cor6", "--seed", "5",
                     "--gamma", "0.6", "--save-scenario", str(path), "--json")
    _, out2, _ = run(capsys, "simulate", "--scenario", str(path), "--json")
    a, b = json.loads(out1), json.loads(out2)
    assert a["event_times"] == b["event_times"] and b["gamma"] == 0.6 and b["rule"] == "cor6"


def test_missing_scenario_file(capsys):
    code, _, err = run(capsys, "simulate", "--scenario", "/nonexistent.json")
    assert code == 2 and "no such file" in err


def test_figure_exits_clean_and_leaves_no_browser_files(tmp_path):
    """A PNG through the real console entry: rc 0, one line out, nothing on stderr, and
    nothing of the export browser left in the temporary folder. tempfile's own finalizer
    used to remove the killed browser's profile at exit, raced its helpers and printed
    "OSError: Directory not empty" (about 1 run in 6); Chromium's singleton-socket
    folder was left behind on every run."""
    import tempfile
    from pathlib import Path

    # a short TMPDIR: Chromium's singleton socket path must fit in 108 bytes
    tmp = Path(tempfile.mkdtemp(prefix="etc-", dir="/tmp"))
    out = tmp_path / "f.png"
    env = {**__import__("os").environ, "TMPDIR": str(tmp)}
    proc = subprocess.run([sys.executable, "-m", "consensus.cli.commands", "figure", "--graph", "example1",
                           "--rules", "thm5", "--out", str(out)], capture_output=True, text=True,
                          env=env, cwd=Path(__file__).resolve().parents[2], timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {out}"
    assert proc.stderr == ""
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp.iterdir()) == []


def test_figure_says_when_the_browser_cannot_start_instead_of_hanging(tmp_path):
    """A TMPDIR too long for Chromium's singleton socket: Chromium closes right after
    starting, kaleido's server thread ends, and its calc_fig_sync used to wait forever."""
    from pathlib import Path

    tmp = tmp_path / ("x" * 80)
    tmp.mkdir()
    env = {**__import__("os").environ, "TMPDIR": str(tmp)}
    proc = subprocess.run([sys.executable, "-m", "consensus.cli.commands", "figure", "--graph", "example1",
                           "--rules", "thm5", "--out", str(tmp_path / "f.png")],
                          capture_output=True, text=True, env=env,
                          cwd=Path(__file__).resolve().parents[2], timeout=90)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"etc-consensus: error: static export to png failed: the export browser closed right "
        f"after starting "
        f"(is TMPDIR={str(tmp)!r} short enough for Chromium's socket path?)"]
    assert not (tmp_path / "f.png").exists()
