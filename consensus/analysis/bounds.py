"""Guaranteed decay rates of the Lyapunov function, where the paper gives one.

``V(t) <= V(0) exp(-rate t)`` with (root SCC quantities; the whole graph
when it is strongly connected):

* error-norm rule, Theorem 1 eq. (speed):
  ``rate = (1 - a beta_m / (2 lambda_2)) * 2 lambda_2 (1 - gamma) / mu_m``;
* Lyapunov-derivative rule, proof of Corollary 1:
  ``rate = 2 lambda_2 (1 - gamma) / mu_m``;
* continuous control: ``V' = x^T R x <= -(2 lambda_2/mu_m) V`` (the same
  argument with ``Delta x = 0``), ``rate = 2 lambda_2 / mu_m``.

The other rules (Theorems 6, 8, 9, Corollaries 4, 5) come with convergence
but no explicit rate, and for the non-root SCCs of a reducible graph the
paper proves exponential decay without a constant; those return None.
"""

from __future__ import annotations

import numpy as np

__all__ = ["lyapunov_rate"]


def lyapunov_rate(rule, diagnostics, a=None) -> float | None:
    """Rate of the exponential bound on the root SCC's ``V`` (None where the paper gives none)."""
    d = diagnostics
    if not d.has_spanning_tree or d.root_block.trivial:
        return None
    blk = d.root_block
    lam2, beta_m, mu_m = blk.rho2, blk.rho_hat, d.mu_m
    g = rule.gamma
    if rule.family == "error_norm":
        if a is None:
            a = getattr(rule, "a", None)
        if a is None:
            a_root = blk.a_default
        else:
            vals = np.atleast_1d(np.asarray(a, dtype=float))
            a_root = float(vals[-1] if vals.size > 1 else vals[0])
        return float((1 - a_root * beta_m / (2 * lam2)) * 2 * lam2 * (1 - g) / mu_m)
    if rule.family == "lyapunov":
        return float(2 * lam2 * (1 - g) / mu_m)
    if rule.family == "continuous":
        return float(2 * lam2 / mu_m)
    return None
