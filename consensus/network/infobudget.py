"""Diagnostics within a time budget (``etc-consensus info``, the dashboard's card).

The structural part of :meth:`consensus.network.diagnostics.Diagnostics.summary`
(class, SCCs, ξ, T0) costs milliseconds even at 150,000 agents, but its
spectral part (λ2, λm, βm, μm, ‖L‖, a, τ0) solves dense eigenvalue and
singular-value problems, O(m³): 21-24 s for ``ring:3000``, about 126 s for
``path:5000``. :func:`bounded_summary` computes the spectral part only up to
:data:`SPECTRAL_MAX_AGENTS` agents (about 1 s) and otherwise returns the
structural part with those fields ``None`` and a ``skipped`` entry saying
which quantities were left out and why.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bounded_summary", "SPECTRAL_MAX_AGENTS", "SPECTRAL_FIELDS"]

#: Largest graph whose dense spectral diagnostics are computed (≈ 1 s on one core; ring:1000 took 4-6 s).
SPECTRAL_MAX_AGENTS = 500
#: The summary fields that need dense eigenvalue problems.
SPECTRAL_FIELDS = ("lambda2", "lambda_m", "beta2", "beta_m", "mu2", "mu_m", "norm_L", "a_default",
                   "a_range", "a_k", "rho2_k", "rho_hat_k", "a", "tau0")


def bounded_summary(d, gamma: float = 0.9, a: float | None = None,
                    max_agents: int = SPECTRAL_MAX_AGENTS) -> dict:
    """``d.summary(gamma, a)``, or its structural part only for graphs above ``max_agents``.

    Parameters
    ----------
    d : consensus.network.diagnostics.Diagnostics
    gamma, a : float
        As for :meth:`~consensus.network.diagnostics.Diagnostics.summary`.
    max_agents : int
        Graphs with more agents get no spectral quantities.

    Returns
    -------
    dict
        The summary; ``summary["skipped"]`` is ``None``, or a sentence naming
        the quantities left out and why.
    """
    m = d.graph.n_agents
    if m <= max_agents:
        return {**d.summary(gamma, a), "skipped": None}
    st = d.has_spanning_tree
    out = {
        "n_agents": m, "n_edges": d.graph.n_edges, "strongly_connected": d.strongly_connected,
        "has_spanning_tree": st, "symmetric": d.is_symmetric, "graph_class": d.graph_class,
        "n_scc": d.n_scc, "sccs": [s.tolist() for s in d.sccs], "root_sccs": list(d.root_sccs),
        "permutation": d.permutation.tolist(), "no_consensus_reason": d.no_consensus_reason,
        "gamma": float(gamma), "T0": d.T0(gamma), "max_in_degree": d.max_in_degree,
        "xi": d.xi.tolist() if st else None,
        "xi_method": d.xi_method if st else None, "xi_residual": d.xi_residual if st else None,
        **{k: None for k in SPECTRAL_FIELDS},
        "skipped": (f"{', '.join(SPECTRAL_FIELDS)} skipped: they need dense eigenvalue "
                    f"problems (O(m^3)), and {m} agents is beyond the time budget's "
                    f"{max_agents}; the Python API (graph.diagnostics) computes them"),
    }
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in out.items()}
