"""The tools people use instead of the exact engine, written as their authors would.

Both peers simulate the same closed loop ``x' = L x(t_k)`` under the same
trigger condition as our rule, stop at the same ``T1`` (first
``||x(t) - nu 1|| <= tol``) and report their event times:

* :func:`solve_ivp_peer`: scipy's ``solve_ivp`` (DOP853, rtol = atol = 1e-10)
  with the trigger condition as a terminal event function and ``T1`` as a
  second terminal event, restarted from the new state at each trigger;
* :func:`euler_peer`: forward Euler with a fixed step ``dt``, the trigger
  checked at every step. A careful author vectorises the check: the Euler
  iterates of a segment, ``x_k + j dt u`` (the control is held), are formed
  a block of steps at a time and the condition is evaluated on the whole
  block with a few matrix products; the event is the first step of the
  block at which the condition fails.

The condition is the one of the event-triggered theorems (Theorems 1/4 for
the error-norm rules, Corollaries 1/2 for the Lyapunov-derivative rules),
per SCC with the rule's own constants (``psi^k``, ``xi^k``, ``L^{k,k}``) from
:meth:`Rule.prepare`: the peers are charged for simulating, not for the
graph analysis. These fixed-step loops live only here, never in
``consensus/``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

__all__ = ["Condition", "solve_ivp_peer", "euler_peer"]


class Condition:
    """Per-SCC trigger residuals ``lhs - rhs`` (``<= 0`` while the condition holds).

    Vectorised over a block of candidate states ``X`` (shape ``(n, m)``);
    the residual of the whole graph is the max over SCCs.
    """

    def __init__(self, graph, rule, x0):
        st = rule.prepare(graph, np.asarray(x0, dtype=float))
        self.family = rule.family
        if self.family not in ("error_norm", "lyapunov"):
            raise ValueError(f"no event-triggered condition for rule family {rule.family}")
        self.gamma = rule.gamma
        self.nu = st.nu
        m = graph.n_agents
        LB = st.L_block.toarray() if sp.issparse(st.L_block) else np.asarray(st.L_block)
        # G = Xi L_block (block-diagonal), so e^T G v summed per SCC is (e * (v @ G^T)) @ S
        self.GT = (st.xi_local[:, None] * LB).T.copy()
        S = np.zeros((m, st.n_blocks))
        S[np.arange(m), st.block_of] = 1.0
        self.S = S
        self.active = np.asarray(st.active_blocks, dtype=bool)
        self.psi = None if st.params is None else np.broadcast_to(st.params, (st.n_blocks,))

    def residual(self, X, xk):
        """``max_k`` of the per-SCC residuals for each row of ``X``."""
        X = np.atleast_2d(X)
        e = X - self.nu
        q3 = (e * (e @ self.GT)) @ self.S             # e^T Q^k e (<= 0)
        if self.family == "error_norm":
            d = xk - X
            r = (d * d) @ self.S + self.psi * q3
        else:
            lhs = (e * ((xk - X) @ self.GT)) @ self.S
            r = np.abs(lhs) + self.gamma * q3
        r = np.where(self.active, r, -np.inf)
        return r.max(axis=1)


def solve_ivp_peer(graph, rule, x0, *, tol=1e-4, t_end=50.0, max_events=10_000,
                   rtol=1e-10, atol=1e-10):
    """Event times and ``T1`` from ``solve_ivp`` (DOP853) with terminal events, restarted per trigger."""
    lap = graph.laplacian
    cond = Condition(graph, rule, x0)
    nu = cond.nu
    tol2 = tol * tol
    x = np.asarray(x0, dtype=float).copy()
    t = 0.0
    events = [0.0]
    T1 = np.nan
    while t < t_end and len(events) < max_events:
        u = lap @ x
        xk = x.copy()

        def rhs(_t, _y, u=u):
            return u

        def trigger(_t, y, xk=xk):
            return cond.residual(y, xk)[0]

        def reached(_t, y):
            e = y - nu
            return float(e @ e) - tol2

        trigger.terminal, trigger.direction = True, 1.0
        reached.terminal, reached.direction = True, -1.0
        sol = solve_ivp(rhs, (t, t_end), x, method="DOP853", rtol=rtol, atol=atol,
                        events=[trigger, reached])
        if sol.t_events[1].size:
            T1 = float(sol.t_events[1][0])
            break
        if not sol.t_events[0].size:
            break
        t = float(sol.t_events[0][0])
        x = sol.y_events[0][0].copy()
        events.append(t)
    return np.asarray(events), T1


def euler_peer(graph, rule, x0, dt, *, tol=1e-4, t_end=50.0, max_events=10_000, block=None):
    """Event times and ``T1`` from forward Euler with step ``dt``, the trigger checked every step."""
    lap = graph.laplacian
    cond = Condition(graph, rule, x0)
    nu = cond.nu
    tol2 = tol * tol
    if block is None:  # about one block per inter-event interval of the paper's examples
        block = int(min(8192, max(64, round(0.05 / dt))))
    steps = np.arange(1, block + 1, dtype=float)[:, None]
    x = np.asarray(x0, dtype=float).copy()
    n = 0  # steps taken so far: t = n dt
    n_end = int(round(t_end / dt))
    events = [0.0]
    T1 = np.nan
    while n < n_end and len(events) < max_events:
        u = lap @ x
        xk = x
        j0 = 0
        hit = None
        while hit is None and n + j0 < n_end:
            X = xk + (j0 + steps) * dt * u         # the Euler iterates of this block
            e = X - nu
            done = np.flatnonzero(np.einsum("ij,ij->i", e, e) <= tol2)
            bad = np.flatnonzero(cond.residual(X, xk) > 0)
            first_done = done[0] if done.size else block
            first_bad = bad[0] if bad.size else block
            if first_done < block and first_done <= first_bad:
                T1 = (n + j0 + first_done + 1) * dt
                return np.asarray(events), T1
            if first_bad < block:
                hit = j0 + first_bad + 1
                x = X[first_bad].copy()
            else:
                j0 += block
        if hit is None:
            break
        n += hit
        events.append(n * dt)
    return np.asarray(events), T1
