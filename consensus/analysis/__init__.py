"""Analysis: what the paper derives from runs of the core.

* :mod:`~consensus.analysis.bounds` -- the theorems' guaranteed decay rates;
* :mod:`~consensus.analysis.paper` -- the published numbers of Section 5, each with its table;
* :mod:`~consensus.analysis.experiments` -- Monte Carlo, gamma sweeps, the paper's tables;
* :mod:`~consensus.analysis.parameter_sweep` -- a per-agent rule's sweep of one of its parameters;
* :mod:`~consensus.analysis.sweep_table` -- a sweep's table (``etc-consensus sweep``), in chunks.

Imports only the core (:mod:`consensus.network.graph`, :mod:`consensus.centralised.simulate`, ...);
nothing here reads or writes files or draws. Submodules load when imported.
"""
