"""Issue 20: the size caps belong to the dashboard, not to the package.

The dashboard (uploads, share links, scenario files, the browser's graph store) keeps
its caps of 200 agents, 2,000 links and 5 MB; ``consensus.Graph``, the readers and the
CLI take any graph that fits the machine (before: "edges: 300000 agents is beyond the
cap of 200000", and "file is 100667179 bytes, beyond the cap of 5242880").
"""

from __future__ import annotations

import base64
import gzip

import numpy as np
import pytest

from app.callbacks.io import decode_upload
from app.compute.scenarios import scenario_graph
from app.limits.caps import MAX_NODES, MAX_UPLOAD_BYTES
from app.state import graph_from_store, graph_to_store
from consensus import Graph, LimitExceededError, ParameterError
from consensus.network.presets import directed_ring
from consensus.readwrite.io import load_graph, read_graph
from consensus.readwrite.scenario import Scenario


def _ring_csv(n):
    rows = [f"{i},{(i + 1) % n}" for i in range(n)]
    return ("source,target\n" + "\n".join(rows) + "\n").encode()


def _upload(data, name):
    return "data:text/csv;base64," + base64.b64encode(data).decode()


def test_the_dashboard_refuses_201_agents_while_graph_takes_300000():
    assert MAX_NODES == 200
    with pytest.raises(LimitExceededError, match="201 agents is beyond the dashboard's cap of 200"):
        decode_upload(_upload(_ring_csv(201), "g.csv"), "g.csv")
    assert decode_upload(_upload(_ring_csv(200), "g.csv"), "g.csv").n_agents == 200
    with pytest.raises(ParameterError, match="at most 200 agents"):
        scenario_graph(Scenario(graph="ring:201", rule="thm5"))
    # the package: the same ring of 300,000 agents, from the API and from a file
    n = 300_000
    g = Graph.from_edges(np.column_stack([np.arange(n), (np.arange(n) + 1) % n,
                                          np.ones(n)]), n_agents=n)
    assert g.n_agents == n and g.n_edges == n
    h = load_graph(_ring_csv(n), filename="ring.csv")
    assert h.n_agents == n and h.n_edges == n
    # the reader orders the labels 0..n-1, so its Laplacian is the API's
    assert (h.laplacian != g.laplacian).nnz == 0
    assert directed_ring(n).n_agents == n


def test_the_upload_keeps_its_5_mb_and_a_gzip_bomb_is_cut_at_the_cap(tmp_path):
    big = b"source,target\n" + b"0,1\n" * (MAX_UPLOAD_BYTES // 4 + 1)
    with pytest.raises(LimitExceededError, match="is beyond the dashboard's cap of 5242880"):
        decode_upload(_upload(big, "g.csv"), "g.csv")
    bomb = gzip.compress(big)
    assert len(bomb) < 100_000                       # small on the wire
    with pytest.raises(LimitExceededError, match="decompresses to more than the dashboard's cap"):
        decode_upload(_upload(bomb, "g.csv.gz"), "g.csv.gz")
    # the package's own reader takes the same file (well over 5 MB once decompressed)
    path = tmp_path / "big.csv.gz"
    path.write_bytes(gzip.compress(b"source,target\n" + b"".join(
        f"{i},{i + 1}\n".encode() for i in range(400_000))))
    assert read_graph(path).n_agents == 400_001


def test_the_graph_store_keeps_the_dashboards_agent_cap():
    store = graph_to_store(directed_ring(150))
    assert graph_from_store(store).n_agents == 150
    big = {"json": '{"adjacency": ' + str(np.eye(201, k=1).tolist()) + "}"}
    with pytest.raises(LimitExceededError, match="beyond the dashboard's cap of 200"):
        graph_from_store(big)
