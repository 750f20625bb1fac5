"""Start-up of the command line against a bare ``import numpy, scipy.sparse`` (issues 10, 20).

Each command is a fresh interpreter, timed from outside, paired with the baseline: A B A B
..., so that a drift of the machine's speed hits both of a pair alike. CPU is the child's
user + system seconds as the kernel accounts them (``os.wait4``: its BLAS threads'
spinning included), wall the time from start to exit; the ratio is taken pair by pair and
its median reported. The code timed is this checkout's (``PYTHONPATH`` = the repository
root), run as the installed script runs it (``python -m app.entry``, the ``etc-consensus``
target), with the BLAS libraries' default threads (the harness's one-thread setting is
taken out of the children's environment). A missed target is reported, loudly, as a
REGRESSION; no test asserts on these times (tests/cli/test_import_set.py asserts what
each command imports). Issue 20 set ``info`` and ``simulate`` on Example 1 at 1.5x, and
``reproduce --table 4`` at 1.5x plus its computation: the CPU of the command's
``main(argv)`` -- parsing, the runs on the backend the command picks, printing -- in a
process that has first imported every module the command imports (listed by a run of
its own), measured here too; the command's CPU less that is its start-up. The report says whether the package's modules had
their ``.pyc`` files (``PYTHONDONTWRITEBYTECODE`` set and none written: every start
compiles them; ``python -m compileall consensus app`` writes them, as pip does).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

BASELINE = ("bare import", [sys.executable, "-c", "import numpy, scipy.sparse"])
#: (label, argv, target: at most this many times the baseline; None: 1.5 + computation)
COMMANDS = (
    ("etc-consensus --help", [sys.executable, "-m", "app.entry", "--help"], 1.5),
    ("etc-consensus info --graph example1",
     [sys.executable, "-m", "app.entry", "info", "--graph", "example1"], 1.5),
    ("etc-consensus simulate --graph example1 --rule thm5 --json",
     [sys.executable, "-m", "app.entry", "simulate", "--graph", "example1", "--rule", "thm5",
      "--json"], 1.5),
    ("etc-consensus reproduce --table 4",
     [sys.executable, "-m", "app.entry", "reproduce", "--table", "4"], None),
)
#: The table's computation alone, honestly: a first process runs the command and lists
#: the modules it imported; a second imports those modules (in the same order), then
#: times ``main(argv)`` -- parsing, the runs with the backend the command picks (the
#: event loop's plain-Python form for Table 4), formatting and printing -- in CPU
#: (``time.process_time``: all threads, as ``os.wait4`` counts them) and wall seconds.
_MODULES = """
import contextlib, io, json, sys
from app.entry import main
with contextlib.redirect_stdout(io.StringIO()):
    main(json.loads(sys.argv[1]))
print(json.dumps(list(sys.modules)))
"""
_COMPUTE = """
import contextlib, importlib, io, json, sys, time, warnings
warnings.simplefilter("ignore")
for name in json.loads(sys.argv[1]):
    try:
        importlib.import_module(name)
    except Exception:
        pass
from app.entry import main
argv = json.loads(sys.argv[2])
out = io.StringIO()
cpu, wall = time.process_time(), time.perf_counter()
with contextlib.redirect_stdout(out):
    code = main(argv)
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
print(json.dumps({"cpu": cpu, "wall": wall, "code": code, "printed": len(out.getvalue())}))
"""
REPRODUCE = ["reproduce", "--table", "4"]
_BLAS_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _bytecode() -> str:
    """Whether this checkout's modules are read from ``.pyc`` files or compiled at each start."""
    cached = any((ROOT / "consensus" / "cli" / "__pycache__").glob("commands.*.pyc"))
    if os.environ.get("PYTHONDONTWRITEBYTECODE") and not cached:
        return ("no `.pyc` files (`PYTHONDONTWRITEBYTECODE` set): the package's modules "
                "compiled at each start")
    return "the package's modules read from their `.pyc` files"


def _env():
    env = {k: v for k, v in os.environ.items() if k not in _BLAS_VARS}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    return env


def _timed(argv, env) -> tuple[float, float]:
    """``(cpu, wall)`` of one run of ``argv``: the child's user + system seconds as
    ``os.wait4`` reports them (microseconds; ``os.times`` counts clock ticks of 10 ms),
    and its wall seconds from start to exit."""
    with tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            raise RuntimeError(f"{' '.join(argv[1:])} exited {proc.returncode}: "
                               f"{err.read()[-500:]!r}")
    return usage.ru_utime + usage.ru_stime, wall


def computation(env, reps: int = 3, argv=REPRODUCE) -> float:
    """Median CPU seconds of ``etc-consensus argv`` in a process that has imported every
    module the command imports (see ``_COMPUTE``): the work, its imports excluded."""
    import json

    proc = subprocess.run([sys.executable, "-c", _MODULES, json.dumps(argv)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-500:])
    names = [m for m in json.loads(proc.stdout.splitlines()[-1])
             if m not in ("__main__", "__mp_main__") and not m.startswith("_frozen")]
    out = []
    for _ in range(reps):
        proc = subprocess.run([sys.executable, "-c", _COMPUTE, json.dumps(names), json.dumps(argv)],
                              cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr[-500:])
        res = json.loads(proc.stdout.splitlines()[-1])
        if res["code"] != 0 or not res["printed"]:
            raise RuntimeError(f"{' '.join(argv)}: {res}")
        out.append(res["cpu"])
    return float(np.median(out))


def measure(reps: int = 21, warmup: int = 1) -> dict:
    """Paired runs of each command against the baseline; medians of the paired ratios.

    Returns
    -------
    dict
        ``{"baseline": cpu s, "baseline_wall": s, "rows": [{"label", "cpu", "wall",
        "ratio", "ratio_wall", "target", "ok"}, ...], "reps", "bytecode", "load",
        "computation"}``.
    """
    env = _env()
    load = [os.getloadavg()[0]]
    comp = computation(env)
    rows, base_all, base_wall = [], [], []
    for label, argv, target in COMMANDS:
        for _ in range(warmup):  # page cache (and .pyc files where they may be written)
            _timed(argv, env), _timed(BASELINE[1], env)
        a, b = [], []
        for _ in range(reps):
            a.append(_timed(argv, env))
            b.append(_timed(BASELINE[1], env))
        a, b = np.array(a), np.array(b)
        base_all += list(b[:, 0])
        base_wall += list(b[:, 1])
        ratio = float(np.median(a[:, 0] / b[:, 0]))
        limit = target if target is not None else 1.5 + comp / float(np.median(b[:, 0]))
        rows.append({"label": label, "cpu": float(np.median(a[:, 0])),
                     "wall": float(np.median(a[:, 1])), "ratio": ratio,
                     "ratio_wall": float(np.median(a[:, 1] / b[:, 1])),
                     "spread": (float(np.min(a[:, 0] / b[:, 0])), float(np.max(a[:, 0] / b[:, 0]))),
                     "target": limit, "plus_computation": target is None, "ok": ratio <= limit})
        load.append(os.getloadavg()[0])
    return {"baseline": float(np.median(base_all)), "baseline_wall": float(np.median(base_wall)),
            "rows": rows, "reps": reps, "bytecode": _bytecode(), "load": (min(load), max(load)),
            "computation": comp}


def render(result: dict) -> list[str]:
    """The report's lines (markdown) for :func:`measure`'s result."""
    lo, hi = result["load"] if isinstance(result.get("load"), tuple) else (result["load"],) * 2
    L = [f"Each command in a fresh interpreter, paired with the baseline "
         f"`python -c \"import numpy, scipy.sparse\"` (A B A B ..., {result['reps']} pairs "
         "after one warm-up pair); CPU = the child's user + system seconds (`os.wait4`), wall = start to "
         "exit; *ratio* = median of the paired CPU ratios (wall beside it; min-max of the "
         "CPU ratios in brackets); the BLAS libraries' default threads "
         "(`benchmarks/startup.py`)"
         + (f"; {result['bytecode']}" if result.get("bytecode") else "")
         + f"; 1-minute load average {lo:.1f}-{hi:.1f}. The table's computation "
         "(`reproduce --table 4`'s `main(argv)` in a process that has imported every module "
         f"the command imports) took {result['computation']:.3f} CPU s"
         + "".join(f"; the command's start-up (its CPU less that) "
                   f"{(r['cpu'] - result['computation']) / result['baseline']:.2f}x the bare import"
                   for r in result["rows"] if r["plus_computation"]) + ".\n"]
    rows = [["bare `import numpy, scipy.sparse`", f"{result['baseline']:.3f}",
             f"{result['baseline_wall']:.3f}", "1", "—", "—"]]
    for r in result["rows"]:
        lim = (f"≤ 1.5 + computation = {r['target']:.2f}" if r["plus_computation"]
               else f"≤ {r['target']:g}")
        rows.append([f"`{r['label']}`", f"{r['cpu']:.3f}", f"{r['wall']:.3f}",
                     f"{r['ratio']:.2f} (wall {r['ratio_wall']:.2f}; {r['spread'][0]:.2f}-"
                     f"{r['spread'][1]:.2f})", lim, "met" if r["ok"] else "**REGRESSION**"])
    L.append("| command | CPU [s] | wall [s] | ratio | target | verdict |")
    L.append("|---|---|---|---|---|---|")
    L += ["| " + " | ".join(r) + " |" for r in rows]
    missed = [r for r in result["rows"] if not r["ok"]]
    L.append("")
    if missed:
        L.append("**REGRESSION: start-up target missed: " + "; ".join(
            f"`{r['label']}` {r['ratio']:.2f}x the bare import (target {r['target']:.2f}x)"
            for r in missed) + ".** Find the new import with `python -X importtime -m app.entry "
            "...`.\n")
    else:
        L.append("All start-up targets met.\n")
    return L


if __name__ == "__main__":   # python -m benchmarks.startup [--reps N]
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=21, help="paired runs per command (default 21)")
    print("\n".join(render(measure(reps=ap.parse_args().reps))))
