"""Smoke test of the benchmark runner: `python -m benchmarks --quick` runs and reports.

No timing thresholds here (CI machines are shared and noisy); the numbers
live in docs/PERFORMANCE.md, written by the full run.
"""

import pytest
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_quick_benchmark_runs_and_writes_its_report(tmp_path):
    out = tmp_path / "PERFORMANCE.md"
    proc = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = out.read_text()
    for needle in ("## Machine", "CPU model", "solve_ivp DOP853", "Euler dt=0.0001",
                   "ours (exact)", "## 2. Vectorised Monte Carlo", "## 3. Large sparse graphs",
                   "## 6. Start-up of the command line", "`etc-consensus --help`",
                   "## 7. Large-graph numerics", "| ring+chords | 2,000 |",
                   "## 8. Distributed (per-agent) triggering", "## 9. The exact engine"):
        assert needle in text, needle
    assert "| Example 1, thm5 | ours (exact) |" in proc.stdout


def test_main_is_importable_and_rejects_bad_flags():
    from benchmarks.__main__ import main

    try:
        main(["--no-such-flag"])
    except SystemExit as exc:
        assert exc.code == 2
    else:  # pragma: no cover
        raise AssertionError("argparse accepted an unknown flag")


def test_dashboard_latency_probe_calls_every_server_side_gamma_callback():
    """The full run's section 5 (quick mode skips it): every server-side callback that
    listens to the gamma slider answers through the real dispatch (it once POSTed the
    slider sync after that had moved to the browser, and the full run died on a 500)."""
    from benchmarks import dashboard
    from consensus.network.presets import EXAMPLE1_X0, example1

    lat = dashboard.gamma_change_latency(example1(), EXAMPLE1_X0, "thm5", gammas=(0.9,), reps=1)
    assert {"fig-traj.figure", "diagnostics.children", "total"} <= set(lat)
    assert lat["total"] == sum(v for k, v in lat.items() if k != "total")


def test_horizon_screen_study_counts_what_it_prints(capsys):
    """benchmarks.horizon_screen (the SCREEN of consensus/decided.py): on one small graph,
    each run's worst case is at least as large as the first-order bound of its draws
    (a draw's response is one point of the ulp box), and the totals count the runs."""
    from benchmarks import horizon_screen

    rows = horizon_screen.screen_study(0, 1)
    assert len(rows) == 2 and all(len(r["draws"]) == horizon_screen.DRAWS for r in rows)
    for r in rows:     # seed 0, 4 agents: far from the tolerance, first order holds
        assert max(r["draws"]) <= r["worst"] * (1 + 1e-3), r
    out = capsys.readouterr().out
    assert "2 runs, 0 with a worst case past 1e-09" in out
    assert out.count("draws missing a horizon 0 of 0") == len(horizon_screen.SCREENS)
