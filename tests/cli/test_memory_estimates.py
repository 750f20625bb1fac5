"""Issue 20: before a large allocation the CLI estimates it and refuses what does not fit.

``info --graph complete:200000`` failed with numpy's "Unable to allocate 298. GiB";
``complete:5000`` took 1.5 GB. Now the generators, the dense eigenvalue problems and a
centralised run's recorded states are estimated first (consensus/network/memory.py)
and refused with one line naming the estimate and the memory available (exit 2),
before anything is allocated. The estimate is checked against the peak memory of the
builds it guards (an upper bound, and not a wild one).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from consensus.network.memory import available_bytes, format_bytes, generator_bytes

ROOT = Path(__file__).resolve().parents[2]


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "app.entry", *argv], capture_output=True,
                          text=True, cwd=ROOT, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def _peak_mib(code, traced=False):
    """Peak memory (MiB) of a fresh interpreter running ``code``, above what it holds once
    the package's modules are imported (the estimates are of the work, not the imports):
    its RSS high-water mark, or with ``traced`` the peak of the allocations tracemalloc
    sees (numpy's arrays included; deterministic where the RSS depends on the machine)."""
    probe = ("import resource, tracemalloc\nimport consensus.cli.commands, "
             "consensus.network.presets, consensus.network.diagnostics, "
             "consensus.network.linalg\n"
             "r0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
             + ("tracemalloc.start()\n" if traced else "") + code + "\n"
             + ("print(tracemalloc.get_traced_memory()[1] / 2**20)" if traced else
                "print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - r0) / 1024)"))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=ROOT, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0, out.stderr
    return float(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("spec", ["complete:200000", "sym:300000"])
def test_a_dense_generator_beyond_the_memory_is_refused_with_its_line(spec):
    out = _cli("info", "--graph", spec)
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith(f"etc-consensus: error: {spec}: needs about ")
    assert "of memory, beyond the" in lines[0] and lines[0].endswith("available")
    assert "Unable to allocate" not in out.stderr and "Traceback" not in out.stderr


def test_the_refusal_comes_before_the_allocation():
    """Refusing complete:200000 (2.3 TiB) costs a few MiB, not a failed 298 GiB array."""
    assert _peak_mib("from consensus.cli.commands import main\n"
                     "main(['info', '--graph', 'complete:200000'])") < 50


@pytest.mark.parametrize("n", [2000, 3000])
def test_the_estimate_bounds_the_build_it_guards(n):
    """complete:N and its diagnostics (what info --graph complete:N computes first)."""
    peak = _peak_mib(f"from consensus.network.presets import complete_graph\n"
                     f"g = complete_graph({n}); g.diagnostics.xi", traced=True)
    est = generator_bytes("complete", n) / 2**20
    assert est / 3 < peak <= est, (peak, est)


def test_complete_5000_runs_and_its_text_stays_short():
    assert generator_bytes("complete", 5000) < available_bytes()   # fits this machine
    out = _cli("info", "--graph", "complete:5000")
    assert out.returncode == 0, out.stderr
    assert "K5000: 5000 agents, 24995000 links" in out.stdout
    assert "symmetric and connected" in out.stdout
    assert len(out.stdout) < 3000                   # was 5,000 labels and 5,000 xi values
    assert "(5000 in all)" in out.stdout


def test_recorded_states_are_estimated_and_summary_records_none(tmp_path):
    # simulate records the states only for --csv (issue 20): that run is estimated first
    out = _cli("simulate", "--graph", "ring:200000", "--rule", "thm9", "--t-end", "1e12",
               "--csv", str(tmp_path / "run.csv"))
    assert out.returncode == 2
    line = out.stderr.strip()
    assert "recording the states of up to 100,000 events of 200,000 agents" in line
    assert "--summary" in line and "needs about" in line and "\n" not in line
    assert not (tmp_path / "run.csv").exists()
    ok = _cli("simulate", "--graph", "ring:2000", "--rule", "thm9", "--max-events", "40",
              "--summary", "--json", "--no-roundoff-check")
    assert ok.returncode == 0, ok.stderr
    res = json.loads(ok.stdout)
    assert res["n_agents"] == 2000 and res["n_events_total"] == 40
    assert "x0" not in res and "x_final" not in res and "event_times" not in res


def test_format_bytes():
    assert format_bytes(298 * 2**30) == "298.0 GiB" and format_bytes(512) == "512 B"


def test_summary_and_csv_of_a_centralised_run_are_refused_together(tmp_path):
    out = _cli("simulate", "--graph", "example1", "--rule", "thm5", "--summary", "--csv",
               str(tmp_path / "run.csv"))
    assert out.returncode == 2 and "--csv" in out.stderr and "--summary" in out.stderr
    assert not (tmp_path / "run.csv").exists()
