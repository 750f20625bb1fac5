"""``--scheduler tcp://HOST:PORT``: a command's runs on a dask.distributed cluster.

dask is imported here only, and only when ``--scheduler`` is given (``pip install
'dask[distributed]'``; it is in the ``test`` extra). :func:`connect` gives a client or
one line (exit 2) when the scheduler cannot be reached within :data:`CONNECT_SECONDS`;
:func:`map_chunks` scatters the graph to every worker once and runs one task per chunk of (value, run) pairs
(:func:`consensus.analysis.sweep_table.run_pairs`), handing each chunk's runs back as
it completes.
"""

from __future__ import annotations

from ..errors import ParameterError

__all__ = ["CONNECT_SECONDS", "connect", "map_chunks", "workers"]

#: Seconds :func:`connect` waits for the scheduler.
CONNECT_SECONDS = 10.0

_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def connect(address: str, timeout: float | None = None):
    """A ``dask.distributed.Client`` of the scheduler at ``address`` (close it when done).

    Raises :class:`~consensus.errors.ParameterError` (one line, exit 2) for an address
    that is not ``tcp://HOST:PORT`` (or another dask scheme), when dask is not installed,
    and when the scheduler does not answer within ``timeout`` seconds.
    """
    timeout = CONNECT_SECONDS if timeout is None else float(timeout)
    addr = str(address).strip()
    if not addr.startswith(_SCHEMES) or addr.split("://", 1)[1] in ("", ":"):
        raise ParameterError(f"--scheduler: expected tcp://HOST:PORT, got {address!r}")
    try:
        from dask.distributed import Client
    except ImportError:
        raise ParameterError("--scheduler: needs dask.distributed "
                             "(pip install 'dask[distributed]')") from None
    import logging

    # a refused connection is one line here, not distributed's log of every retry
    for name in ("distributed", "distributed.comm", "distributed.client"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        return Client(addr, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ParameterError(f"--scheduler: cannot reach {addr} within {timeout:g} s "
                             f"({why[:160]})") from None


def workers(client) -> int:
    """Worker threads behind ``client`` (at least 1)."""
    try:
        return max(1, int(sum(client.nthreads().values())))
    except Exception:  # pragma: no cover - a client that cannot answer
        return 1


def map_chunks(client, graph, spec, bounds, deadline, on_done) -> None:
    """Run ``run_pairs(graph, spec, a, b, None, deadline)`` for each ``(a, b)`` of ``bounds``
    on the cluster; ``on_done(a, b, runs)`` as each task completes (any order).

    The graph is scattered to every worker once (``broadcast=True``), so a task carries
    only the spec and its bounds, and draws the initial states it needs itself
    (:meth:`~consensus.analysis.sweep_table.SweepSpec.x0s_for`); ``deadline`` is a
    ``time.time()`` value. Tasks are cancelled if this is interrupted (Ctrl-C, the budget).
    """
    from dask.distributed import as_completed

    from ..analysis.sweep_table import run_pairs

    if not bounds:
        return
    g = client.scatter(graph, broadcast=True, hash=False)
    futures = [client.submit(run_pairs, g, spec, a, b, None, deadline, pure=False)
               for a, b in bounds]
    where = {f.key: ab for f, ab in zip(futures, bounds)}
    try:
        for fut, runs in as_completed(futures, loop=client.loop, with_results=True):
            a, b = where[fut.key]
            on_done(a, b, runs)
    finally:
        client.cancel(futures)
