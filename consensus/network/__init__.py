"""The network: directed weighted graphs and every quantity the paper reads off them.

* :mod:`~consensus.network.graph` -- :class:`~consensus.network.graph.Graph`, the paper's
  convention (Section 2: ``a_ij > 0`` is a link j -> i), dense or sparse Laplacian;
* :mod:`~consensus.network.presets` -- the paper's Examples 1 and 2 (Section 5), their
  x(0), and named families (``ring:N``, ``complete:N``, ...);
* :mod:`~consensus.network.diagnostics` -- SCCs in Perron-Frobenius order, xi and xi^k
  (Lemmas 1-2), lambda_2, beta_m, rho, the admissible ``a`` range, T0 and tau0;
* :mod:`~consensus.network.linalg` -- the dense/sparse linear algebra behind them;
* :mod:`~consensus.network.infobudget` -- the diagnostics within a time budget;
* :mod:`~consensus.network.memory` -- memory estimates before large allocations, and the
  memory available.

Imports only :mod:`consensus.errors` and :mod:`consensus.limits`; knows no rule and no run.
"""
