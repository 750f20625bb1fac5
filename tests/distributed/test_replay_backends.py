"""The replay of a broadcast log (the figures' exact trajectories) runs in the engine's
compiled kernel: the same vertices, bit for bit, from the numba and the plain-Python
kernels, and against the dense replay of tests/distributed/dist_oracle.py."""

import numpy as np
import pytest

from consensus import random_x0, simulate_distributed
from consensus.distributed.engine import numba_available
from consensus.distributed.replay import trajectory_vertices
from consensus.network import presets

from dist_oracle import segments


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("rule", ["dfj-dist", "seyboth", "seyboth-dyn"])
def test_numba_and_python_replays_are_identical(rule):
    g = presets.random_symmetric(40, p=0.1, seed=3)
    runs = [simulate_distributed(g, rule, random_x0(40, 1), t_end=10, backend=b)
            for b in ("python", "numba")]
    assert runs[0].n_broadcasts == runs[1].n_broadcasts > 20
    for agents in (None, [5, 2, 39]):
        a, b = (trajectory_vertices(r, agents=agents) for r in runs)
        assert len(a) == len(b)
        for (t1, x1), (t2, x2) in zip(a, b):
            assert np.array_equal(t1, t2) and np.array_equal(x1, x2)


def test_vertices_match_the_dense_replay():
    g = presets.directed_ring(12)
    res = simulate_distributed(g, "seyboth", random_x0(12, 2), t_end=10)
    verts = trajectory_vertices(res)
    for t0, t1, x, xh, u, ev, A, deg in segments(res):
        for i, (ts, xs) in enumerate(verts):
            # x_i at the segment's start is on agent i's polyline
            assert np.interp(t0, ts, xs) == pytest.approx(x[i], rel=1e-12, abs=1e-12)
