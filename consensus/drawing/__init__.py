"""Drawing: plotly figure builders (no Dash).

* :mod:`~consensus.drawing.figures` -- pure functions from results to figures;
* :mod:`~consensus.drawing.composer` -- a named figure from a scenario (the CLI's
  ``figure`` command and the dashboard's export panel).

Imports the core and :mod:`consensus.analysis` (decay bounds, sweeps).
Submodules load when imported.
"""
