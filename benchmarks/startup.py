"""Start-up of the command line against a bare ``import numpy, scipy.sparse`` (issues 10, 20).

Each command is a fresh interpreter, timed from outside (wall clock, start to
exit), the three in turn so that a drift of the machine's speed hits them
alike; the ratio is taken run by run and its median reported. The code timed
is this checkout's (``PYTHONPATH`` = the repository root), run as the
installed script runs it (``python -m app.entry``, the ``etc-consensus``
target). A missed target is reported, loudly, as a REGRESSION; no test
asserts on these times (tests/cli/test_import_set.py asserts what each command imports).
Issue 20 set ``info`` and ``simulate`` on Example 1 at 1.5x. The report says whether the
package's modules had their ``.pyc`` files (``PYTHONDONTWRITEBYTECODE`` set and none
written: every start compiles them).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

BASELINE = ("bare import", [sys.executable, "-c", "import numpy, scipy.sparse"])
#: (label, argv, target: at most this many times the baseline)
COMMANDS = (
    ("etc-consensus --help", [sys.executable, "-m", "app.entry", "--help"], 1.5),
    ("etc-consensus info --graph example1",
     [sys.executable, "-m", "app.entry", "info", "--graph", "example1"], 1.5),
    ("etc-consensus simulate --graph example1 --rule thm5 --json",
     [sys.executable, "-m", "app.entry", "simulate", "--graph", "example1", "--rule", "thm5",
      "--json"], 1.5),
)


def _bytecode() -> str:
    """Whether this checkout's modules are read from ``.pyc`` files or compiled at each start."""
    cached = any((ROOT / "consensus" / "cli" / "__pycache__").glob("commands.*.pyc"))
    if os.environ.get("PYTHONDONTWRITEBYTECODE") and not cached:
        return ("no `.pyc` files (`PYTHONDONTWRITEBYTECODE` set): the package's modules "
                "compiled at each start")
    return "the package's modules read from their `.pyc` files"


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    return env


def _wall(argv, env) -> float:
    t = time.perf_counter()
    proc = subprocess.run(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, timeout=120)
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv[1:])} exited {proc.returncode}: {proc.stderr[-500:]}")
    return dt


def measure(reps: int = 11, warmup: int = 1) -> dict:
    """Median wall seconds of the baseline and each command, and the paired ratios.

    Returns
    -------
    dict
        ``{"baseline": s, "rows": [{"label", "seconds", "ratio", "target", "ok"}, ...], "reps"}``.
    """
    env = _env()
    everything = [BASELINE] + [(label, argv) for label, argv, _ in COMMANDS]
    for _ in range(warmup):  # page cache and .pyc files, not counted
        for _, argv in everything:
            _wall(argv, env)
    times = {label: [] for label, _ in everything}
    for _ in range(reps):
        for label, argv in everything:
            times[label].append(_wall(argv, env))
    base = np.array(times[BASELINE[0]])
    rows = []
    for label, _, target in COMMANDS:
        t = np.array(times[label])
        ratio = float(np.median(t / base))
        rows.append({"label": label, "seconds": float(np.median(t)), "ratio": ratio,
                     "target": target, "ok": ratio <= target})
    return {"baseline": float(np.median(base)), "rows": rows, "reps": reps,
            "bytecode": _bytecode(), "load": os.getloadavg()[0]}


def render(result: dict) -> list[str]:
    """The report's lines (markdown) for :func:`measure`'s result."""
    L = [f"Each command in a fresh interpreter, wall clock from outside, the baseline "
         f"`python -c \"import numpy, scipy.sparse\"` and the commands in turn, {result['reps']} "
         "rounds after one warm-up; *ratio* = median over rounds of command / baseline "
         "(`benchmarks/startup.py`)"
         + (f"; {result['bytecode']}" if result.get("bytecode") else "")
         + (f"; 1-minute load average {result['load']:.1f} at the end" if "load" in result else "")
         + ".\n"]
    rows = [["bare `import numpy, scipy.sparse`", f"{result['baseline'] * 1e3:.0f}", "1", "—", "—"]]
    for r in result["rows"]:
        rows.append([f"`{r['label']}`", f"{r['seconds'] * 1e3:.0f}", f"{r['ratio']:.2f}",
                     f"≤ {r['target']:g}", "met" if r["ok"] else "**REGRESSION**"])
    L.append("| command | wall [ms] | ratio | target | verdict |")
    L.append("|---|---|---|---|---|")
    L += ["| " + " | ".join(r) + " |" for r in rows]
    missed = [r for r in result["rows"] if not r["ok"]]
    L.append("")
    if missed:
        L.append("**REGRESSION: start-up target missed: " + "; ".join(
            f"`{r['label']}` {r['ratio']:.2f}x the bare import (target {r['target']:g}x)"
            for r in missed) + ".** Find the new import with `python -X importtime -m app.entry "
            "--help`.\n")
    else:
        L.append("All start-up targets met.\n")
    return L
