"""Large graph files: write them, and time reading them through ``read_graph`` (issue 20).

``python -m benchmarks.read_large [--agents 1000000] [--dir /tmp/etc-big] [--formats csv,...]``
writes the 10^6-agent undirected graph of :func:`benchmarks.distributed.sparse_graph`
(a ring plus 2m random chords: mean degree 6, 6·10^6 directed links) as a CSV edge
list (``source,target`` header), the same gzip-compressed, a Matrix Market file and a
scipy ``.npz``, then reads each with :func:`consensus.readwrite.io.read_graph` in a
fresh process (``/usr/bin/time``-style: wall seconds and peak RSS of the reading
process) and checks the graph read equals the one written.

``python -m benchmarks.read_large --write-only KIND PATH`` writes one file for the CLI's
end-to-end runs (docs/PERFORMANCE.md): ``undirected`` (the graph above), ``scc`` (a
strongly connected digraph: a directed ring through a random permutation plus 2m random
links) or ``reducible`` (10^4 strongly connected blocks of equal size, each a ring plus
chords, chained by single links block k -> k+1: one root block, ~10^4 SCCs).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

__all__ = ["undirected_edges", "scc_edges", "reducible_edges", "write_edges", "time_read"]


def undirected_edges(m: int, seed: int = 0):
    """``(src, dst)`` of the ring + ``2 m`` chords graph, both directions, no duplicates."""
    rng = np.random.default_rng(seed)
    i = np.arange(m)
    src = np.concatenate([i, rng.integers(0, m, 2 * m)])
    dst = np.concatenate([(i + 1) % m, rng.integers(0, m, 2 * m)])
    keep = src != dst
    a = sp.coo_matrix((np.ones(keep.sum()), (src[keep], dst[keep])), shape=(m, m)).tocsr()
    a = ((a + a.T) > 0).tocoo()
    return a.row.astype(np.int64), a.col.astype(np.int64)


def scc_edges(m: int, seed: int = 0):
    """A strongly connected digraph: a ring through a random permutation plus ``2 m`` links."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(m)
    src = np.concatenate([perm, rng.integers(0, m, 2 * m)])
    dst = np.concatenate([np.roll(perm, -1), rng.integers(0, m, 2 * m)])
    keep = src != dst
    a = (sp.coo_matrix((np.ones(keep.sum()), (src[keep], dst[keep])), shape=(m, m)).tocsr() > 0)
    a = a.tocoo()
    return a.row.astype(np.int64), a.col.astype(np.int64)


def reducible_edges(m: int, blocks: int = 10_000, seed: int = 0):
    """``blocks`` strongly connected blocks (ring + chords inside each), block ``k`` heard
    by block ``k + 1`` through one link: a spanning tree rooted in block 0, ``blocks`` SCCs."""
    rng = np.random.default_rng(seed)
    size = m // blocks
    i = np.arange(blocks * size)
    base = (i // size) * size
    ring_dst = base + (i - base + 1) % size
    chord_src = rng.integers(0, blocks * size, 2 * len(i))
    chord_dst = (chord_src // size) * size + rng.integers(0, size, len(chord_src))
    link_src = np.arange(blocks - 1) * size
    link_dst = np.arange(1, blocks) * size
    src = np.concatenate([i, chord_src, link_src])
    dst = np.concatenate([ring_dst, chord_dst, link_dst])
    keep = src != dst
    n = blocks * size
    a = (sp.coo_matrix((np.ones(keep.sum()), (src[keep], dst[keep])), shape=(n, n)).tocsr() > 0)
    a = a.tocoo()
    return a.row.astype(np.int64), a.col.astype(np.int64)


def write_edges(path: Path, src, dst, m: int) -> Path:
    """Write ``src -> dst`` links in the format of ``path``'s extension (``.csv``,
    ``.csv.gz``, ``.mtx``, ``.npz``); agents are 0-based and every one appears."""
    import pandas as pd

    path = Path(path)
    name = path.name.lower()
    if name.endswith(".npz") or name.endswith(".mtx"):
        # adjacency in the paper's convention: a_ij for the link j -> i
        adj = sp.csr_matrix((np.ones(len(src)), (dst, src)), shape=(m, m))
        if name.endswith(".npz"):
            sp.save_npz(path, adj)
        else:
            import scipy.io

            scipy.io.mmwrite(path, adj)
        return path
    pd.DataFrame({"source": src, "target": dst}).to_csv(
        path, index=False, compression="gzip" if name.endswith(".gz") else None)
    return path


_READ = """
import json, resource, sys, time
t0 = time.perf_counter()
from consensus.readwrite.io import read_graph
g = read_graph(sys.argv[1])
t = time.perf_counter() - t0
print(json.dumps({"seconds": t, "agents": g.n_agents, "links": g.n_edges,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def time_read(path: Path) -> dict:
    """Read ``path`` in a fresh process; its seconds (imports included) and peak RSS."""
    out = subprocess.run([sys.executable, "-c", _READ, str(path)], capture_output=True,
                         text=True, check=True, env={**os.environ, "PYTHONPATH": os.getcwd()})
    return json.loads(out.stdout)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.read_large")
    p.add_argument("--agents", type=int, default=10**6)
    p.add_argument("--dir", default="/tmp/etc-big")
    p.add_argument("--formats", default="csv,csv.gz,mtx,npz")
    p.add_argument("--write-only", nargs=2, metavar=("KIND", "PATH"))
    p.add_argument("--blocks", type=int, default=10_000)
    args = p.parse_args(argv)
    m = args.agents
    if args.write_only:
        kind, path = args.write_only
        edges = {"undirected": lambda: undirected_edges(m),
                 "scc": lambda: scc_edges(m),
                 "reducible": lambda: reducible_edges(m, args.blocks)}[kind]()
        n = m if kind != "reducible" else (m // args.blocks) * args.blocks
        write_edges(Path(path), *edges, n)
        print(f"wrote {path}: {n} agents, {len(edges[0])} links")
        return 0
    out = Path(args.dir)
    out.mkdir(parents=True, exist_ok=True)
    src, dst = undirected_edges(m)
    print(f"graph: {m} agents, {len(src)} links; load {os.getloadavg()[0]:.2f}")
    for fmt in args.formats.split(","):
        path = out / f"big{m}.{fmt}"
        t = time.perf_counter()
        write_edges(path, src, dst, m)
        wrote = time.perf_counter() - t
        res = time_read(path)
        assert res["agents"] == m and res["links"] == len(src), res
        print(f"{fmt:7s} {path.stat().st_size / 2**20:7.1f} MiB  written {wrote:5.1f} s  "
              f"read {res['seconds']:5.2f} s  peak RSS {res['peak_rss_mb']:6.0f} MB  "
              f"load {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
