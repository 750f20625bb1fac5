"""Input and output: graph files, graph specs, scenarios, reports, static export.

* :mod:`~consensus.readwrite.io` -- CSV / edge list / GraphML / GML / JSON / .mtx / .npz graphs
  (gzip-compressed too), no size cap unless the caller (the dashboard) sets one;
* :mod:`~consensus.readwrite.tables` -- large CSV tables read vectorised (pandas' C engine),
  Matrix Market and ``.npz`` matrices;
* :mod:`~consensus.readwrite.spec` -- one-string graph specs (``example1``, ``ring:6``, a path);
* :mod:`~consensus.readwrite.scenario` -- shareable scenarios (URL query, JSON file);
* :mod:`~consensus.readwrite.report` -- text / CSV / JSON / LaTeX renderings;
* :mod:`~consensus.readwrite.export` -- figures to PNG / SVG / PDF / HTML (kaleido).

Imports only the core; figures to export are built by :mod:`consensus.drawing`.
Submodules load when imported.
"""
