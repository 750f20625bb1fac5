"""Exact trajectories of a per-agent run, replayed from its broadcast log.

Between two broadcasts that concern agent ``i`` (its own, or one of an agent
it listens to) its control ``u_i`` is constant, so ``x_i`` is linear there:
the polyline through ``x_i`` at ``t = 0``, at every change of ``u_i`` and at
``t_final`` *is* the trajectory. :func:`trajectory_vertices` replays the log
of a :class:`~consensus.distributed.engine.DistributedResult` with the engine's own
arithmetic (a listener's control moves by ``a_ri * dxh``, the broadcaster's is
summed afresh over its row) and returns those vertices; nothing is sampled
on a grid. The work is ``O(sum of deg(j) over the broadcasts)``, bounded by
``max_broadcasts``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .engine import kernels
from .rules import adjacency_csr

__all__ = ["trajectory_vertices", "MAX_REPLAY_BROADCASTS"]

#: Default bound on the broadcasts replayed for a figure.
MAX_REPLAY_BROADCASTS = 200_000


def trajectory_vertices(res, agents=None, max_broadcasts: int = MAX_REPLAY_BROADCASTS):
    """The vertices of the exact piecewise-linear trajectories of ``agents``.

    Parameters
    ----------
    res : DistributedResult
    agents : sequence of int, optional
        0-based agents (default: all).
    max_broadcasts : int
        Refuse (``ParameterError``) a log longer than this.

    Returns
    -------
    list of (ndarray, ndarray)
        Per requested agent, the vertex times (from 0 to ``t_final``) and the
        states there (absolute coordinates).
    """
    n = res.n_broadcasts
    if n > max_broadcasts:
        raise ParameterError(f"--max-events: a trajectory figure replays at most "
                             f"{max_broadcasts:,} broadcasts; this run has {n:,} "
                             "(lower --max-events or --t-end)")
    m = res.n_agents
    agents = list(range(m)) if agents is None else [int(a) for a in agents]
    for a in agents:
        if not 0 <= a < m:
            raise ParameterError(f"--agents: agent {a + 1} is not in 1..{m}")
    A = adjacency_csr(res.graph)
    AT = A.T.tocsr()
    ip, ix, dat = A.indptr, A.indices, A.data
    rp, rx, rdat = AT.indptr, AT.indices, AT.data
    c = res.reference
    y = np.asarray(res.x0, float) - c
    xh = y.copy()
    u = np.zeros(m)
    # the engine's own control: summed in order over the row
    for i in range(m):
        acc = 0.0
        for p in range(ip[i], ip[i + 1]):
            acc += dat[p] * (xh[ix[p]] - xh[i])
        u[i] = acc
    wanted = np.zeros(m, dtype=bool)
    wanted[agents] = True
    first = y + c                                  # the vertices at t = 0, as before
    ag = np.asarray(res.broadcast_agents, dtype=np.int64)
    tm = np.asarray(res.broadcast_times, dtype=float)
    # the replay loop, compiled with the engine's kernels (a 20,000-broadcast, 200-agent
    # log took 1.4 s in Python: most of a per-agent answer's figure time)
    K = kernels(getattr(res, "backend", "auto") or "auto")
    cap = int(n + np.diff(rp)[ag].sum()) if n else 0
    out_a = np.zeros(cap, dtype=np.int64)
    out_t = np.zeros(cap + m)
    out_y = np.zeros(cap)
    nv = K.replay_vertices(m, ip, ix, dat, rp, rx, rdat, y, xh, u, ag, tm, wanted,
                           out_a, out_t, out_y)
    tau = out_t[cap:]
    va, vtime, vy = out_a[:nv], out_t[:nv], out_y[:nv]
    order = np.argsort(va, kind="stable")          # per agent, in log (time) order
    bounds = np.searchsorted(va[order], np.arange(m + 1))
    tf = float(res.t_final)
    out = []
    for a in agents:
        sl = order[bounds[a]:bounds[a + 1]]
        ts = np.concatenate([[0.0], vtime[sl]])
        xs = np.concatenate([[first[a]], vy[sl] + c])
        if tf > ts[-1]:
            ts = np.append(ts, tf)
            xs = np.append(xs, y[a] + u[a] * (tf - tau[a]) + c)
        out.append((ts, xs))
    return out
