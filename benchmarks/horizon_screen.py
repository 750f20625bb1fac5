"""The per-agent horizon's screen on small graphs (issue 24, :data:`consensus.decided.SCREEN`).

On at most :data:`~consensus.decided.WORST_CASE_AGENTS` agents the per-agent horizon is
the worst case over the ulp box (one twin per agent), but those twins run only where the
first, random-sign twin flags an instant or comes within ``SCREEN`` of the tolerance. A
draw whose response stays further below, on a run whose worst case passes the
tolerance, misses the horizon: the horizon then depends on the draw.

``python -m benchmarks.horizon_screen [--start S] [--seeds N]`` runs both Seyboth rules
on ``N`` random graphs of 4-16 agents (:func:`random_case`, the graphs of
``tests/distributed/test_horizon.py``; default tolerance 1e-4) and prints, per run, the
worst case (the per-agent twins run to the end) and ten sign draws' largest responses
per ulp; then, per screen, the draws that miss a horizon and the runs whose engine draw
(seed 0) pays for the per-agent twins.

``--cost [--repeats R] [--screens 10,100]``: the check's CPU time over the run's,
through :func:`consensus.simulate_distributed` (the default check against
``check_roundoff=False``, interleaved, the median of ``R``), per run and in
distribution, at each screen given (the engine's own ``SCREEN`` by default).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from consensus import simulate_distributed
from consensus.decided import HORIZON_TOL, SCREEN
from consensus.distributed import horizon as H

__all__ = ["random_case", "screen_study", "cost"]

RULES = ("seyboth", "seyboth-dyn")
SCREENS = (10, 20, 30, 50, 100, 200)
DRAWS = 10


def random_case(seed):
    """A random graph of ``4 + seed % 13`` agents (strongly connected for odd seeds,
    symmetric with p = 0.4 for even ones) and x(0) uniform in [-5, 5] of the same seed."""
    from consensus.network.presets import random_strongly_connected, random_symmetric

    m = 4 + seed % 13
    g = (random_strongly_connected(m, seed=seed) if seed % 2
         else random_symmetric(m, p=0.4, seed=seed))
    return g, np.random.default_rng(seed).uniform(-5, 5, m)


def _responses(g, rule, x0):
    """(worst case over the ulp box, each of :data:`DRAWS` sign draws' largest response),
    per ulp, over the whole run."""
    res = simulate_distributed(g, rule, x0, check_roundoff=False)

    def again(x, **kw):
        return simulate_distributed(g, rule, x, check_roundoff=False, **kw)

    log = H._Log(res)
    n1 = H.TWIN_ULPS[0]
    draws = []
    for s in range(DRAWS):
        tw = again(H._moved(res.x0, n1, H._signs(s, res.n_agents)))
        r = H._per_instant(log, H.matched_distances(res, tw, log), min(res.t_final, tw.t_final))
        draws.append(float(np.nanmax(r, initial=0.0)) / n1)
    S, _, _ = H._per_agent(res, again, log, n1, res.t_final, None)
    return float(np.nanmax(S, initial=0.0)), draws, res.n_agents


def screen_study(start, seeds):
    rows = []
    for seed in range(start, start + seeds):
        g, x0 = random_case(seed)
        for rule in RULES:
            worst, draws, m = _responses(g, rule, x0)
            rows.append({"seed": seed, "rule": rule, "m": m, "worst": worst, "draws": draws})
            print(f"seed {seed} {rule} m={m}: worst {worst:.2e}; draws "
                  + " ".join(f"{d:.1e}" for d in draws), flush=True)
    hz = [r for r in rows if r["worst"] > HORIZON_TOL]
    print(f"\n{len(rows)} runs, {len(hz)} with a worst case past {HORIZON_TOL:g} per ulp "
          f"(the engine's SCREEN: {SCREEN:g})")
    for s in SCREENS:
        miss = sum(d <= HORIZON_TOL / s for r in hz for d in r["draws"])
        pay = sum(r["draws"][0] > HORIZON_TOL / s for r in rows)
        print(f"screen {s:>4}: draws missing a horizon {miss} of {DRAWS * len(hz)}; runs whose "
              f"seed-0 draw runs the per-agent twins {pay} of {len(rows)}")
    ratios = sorted(r["worst"] / d for r in hz for d in r["draws"] if 0 < d < np.inf)
    if ratios:
        print("largest worst case / draw where a horizon falls: "
              + ", ".join(f"{v:.1f}" for v in ratios[-5:]))
    return rows


def _cpu(f):
    t = time.process_time()
    f()
    return time.process_time() - t


def cost(start, seeds, repeats, screens=(SCREEN,)):
    """The check's CPU time over the run's per run, at each of ``screens`` (the engine's
    ``SCREEN`` set for the measurement), all interleaved."""
    ratios = {s: [] for s in screens}
    real = H.SCREEN
    try:
        for seed in range(start, start + seeds):
            g, x0 = random_case(seed)
            for rule in RULES:
                off, on = [], {s: [] for s in screens}
                for _ in range(repeats):
                    off.append(_cpu(lambda: simulate_distributed(g, rule, x0, check_roundoff=False)))
                    for s in screens:
                        H.SCREEN = s
                        on[s].append(_cpu(lambda: simulate_distributed(g, rule, x0)))
                line = []
                for s in screens:
                    ratios[s].append(float(np.median(on[s]) / np.median(off)))
                    line.append(f"{ratios[s][-1]:.2f}x at {s:g}")
                print(f"seed {seed} {rule} m={len(x0)}: " + ", ".join(line)
                      + f" (run {1e3 * np.median(off):.1f} ms)", flush=True)
    finally:
        H.SCREEN = real
    for s in screens:
        q = np.percentile(ratios[s], [50, 75, 90, 100])
        print(f"{len(ratios[s])} runs at SCREEN {s:g}: median {q[0]:.2f}x, 75 % {q[1]:.2f}x, "
              f"90 % {q[2]:.2f}x, largest {q[3]:.2f}x; mean {np.mean(ratios[s]):.2f}x")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return ratios


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.horizon_screen")
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--cost", action="store_true", help="the check's CPU time over the run's")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--screens", default=f"{SCREEN:g}",
                    help="with --cost: screens to measure, comma-separated (e.g. 10,100)")
    args = ap.parse_args(argv)
    if args.cost:
        return cost(args.start, args.seeds, args.repeats,
                    tuple(float(v) for v in args.screens.split(",")))
    return screen_study(args.start, args.seeds)


if __name__ == "__main__":
    main()
