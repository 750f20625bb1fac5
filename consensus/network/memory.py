"""Memory estimates before large allocations, and the memory available.

The package takes any graph that fits the machine; what does not fit should be
refused with one line naming the estimate and the memory available, before the
allocation, rather than by numpy's "Unable to allocate 298. GiB" or by the swap.
:func:`require` is that check; the estimates are upper bounds of the peak of the
step they guard, measured (``/usr/bin/time -v``, see docs/PERFORMANCE.md):

* :func:`generator_bytes`: a generator ``NAME:N`` (``complete:N`` and ``sym:N`` build
  a dense ``N x N`` matrix first);
* :func:`dense_bytes`: a dense ``n x n`` eigenvalue problem or solve
  (:mod:`consensus.network.linalg`);
* :func:`record_bytes`: the states a run records (one float per recorded agent per
  recorded instant, twice: ``x`` and its deviation).

>>> require(1024, "a test")
>>> format_bytes(3 * 2**30)
'3.0 GiB'
"""

from __future__ import annotations

import os

from ..errors import LimitExceededError

__all__ = ["available_bytes", "require", "format_bytes", "generator_bytes", "dense_bytes",
           "record_bytes"]

#: Bytes per link while a sparse graph is built (edge arrays, sort keys, COO -> CSR,
#: the Laplacian and its checks): complete:2000 and complete:3000 with their xi peaked at 229
#: and 516 MiB of allocations (tracemalloc; 248 and 536 MiB of RSS above the imported
#: package) against estimates of 275 and 618 MiB; info on complete:5000 at 1.5 GB.
BYTES_PER_LINK = 64
#: Bytes per agent outside the links (labels, degree vectors, x0).
BYTES_PER_AGENT = 200
#: Dense ``n x n`` float64 matrices alive at once in a dense eigenvalue problem
#: (the matrix, LAPACK's copy and workspace).
DENSE_COPIES = 3


def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _cgroup_available() -> int | None:
    """What a cgroup v2 memory limit leaves (``memory.max - memory.current``)."""
    try:
        with open("/sys/fs/cgroup/memory.max", encoding="ascii") as fh:
            limit = fh.read().strip()
        if limit == "max":
            return None
        with open("/sys/fs/cgroup/memory.current", encoding="ascii") as fh:
            used = int(fh.read().strip())
        return max(int(limit) - used, 0)
    except (OSError, ValueError):
        return None


def available_bytes() -> int:
    """The memory this process may still allocate: the least of the kernel's
    ``MemAvailable``, a cgroup limit's remainder and the address-space limit
    (``RLIMIT_AS``); the free physical pages where none of them can be read."""
    found = [v for v in (_meminfo_available(), _cgroup_available()) if v is not None]
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft not in (resource.RLIM_INFINITY, -1):
            found.append(int(soft))
    except (ImportError, OSError, ValueError):
        pass
    if not found:
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError, AttributeError):
            return 1 << 62
    return int(min(found))


def format_bytes(n: float) -> str:
    """``n`` bytes in the largest binary unit below it (``'3.0 GiB'``)."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{int(n)} B"


def require(nbytes: float, what: str) -> None:
    """Refuse, before allocating, work that needs more memory than is available.

    Parameters
    ----------
    nbytes : float
        The estimate (an upper bound of the step's peak).
    what : str
        Names the step in the message (``"--graph complete:200000"``).

    Raises
    ------
    LimitExceededError
        One line: the estimate and the memory available.
    """
    avail = available_bytes()
    if nbytes > avail:
        raise LimitExceededError(f"{what}: needs about {format_bytes(nbytes)} of memory, "
                                 f"beyond the {format_bytes(avail)} available")


def dense_bytes(n: int, copies: int = DENSE_COPIES) -> int:
    """A dense ``n x n`` float64 problem: ``copies`` matrices of ``8 n^2`` bytes."""
    return copies * 8 * int(n) ** 2


def generator_bytes(name: str, n: int) -> int:
    """The peak of building the generator graph ``name:n`` (an upper bound).

    ``complete`` holds a dense matrix (``8 n^2``) and then ``n (n - 1)`` sparse links;
    ``sym`` draws three dense ``n x n`` arrays (the random mask, the weights, the
    adjacency) before its links; the others have ``O(n)`` links.
    """
    n = int(n)
    links = {"complete": n * (n - 1), "sym": n * (n - 1) // 2, "ring": n, "star": 2 * n,
             "path": 2 * n, "tree": 2 * n, "scc": 4 * n}.get(name, 4 * n)
    dense = {"complete": 1, "sym": 4}.get(name, 0) * 8 * n * n
    return dense + BYTES_PER_LINK * links + BYTES_PER_AGENT * n


def record_bytes(recorded_instants: int, recorded_agents: int) -> int:
    """States a run keeps: ``x`` and ``x - nu 1`` per recorded instant and agent, and the
    final arrays (``np.asarray`` of the record: twice again at the end)."""
    return 4 * 8 * int(recorded_instants) * int(recorded_agents)
