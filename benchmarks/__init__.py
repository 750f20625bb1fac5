"""Benchmarks of the exact event-driven engine against its peers (``python -m benchmarks``).

Modules: :mod:`benchmarks.peers` (solve_ivp and forward-Euler peers),
:mod:`benchmarks.montecarlo` (batch engine, scalar loop, dask),
:mod:`benchmarks.sparse` (10^4-10^5-agent graphs built as CSR),
:mod:`benchmarks.dashboard` (server-side callback latency of app/).
The runner is :func:`benchmarks.__main__.main`; it writes docs/PERFORMANCE.md.
"""
