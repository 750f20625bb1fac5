"""Issue 20: graph files of every format the readers take, read vectorised.

The oracle is ``Graph.from_edges`` on the same links given as Python tuples (its
label path, a loop over the links that shares nothing with the pandas reader). A
bad row in a long file is still named by its line, as the exact reader names it;
a ``.npz`` holding pickled objects is refused, never unpickled. The large file
(10^6 agents, 6·10^6 links) is timed in benchmarks/read_large.py, not here.
"""

from __future__ import annotations

import gzip
import io

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

from consensus import Graph, GraphError, GraphFormatError
from consensus.cli.commands import main
from consensus.readwrite.io import load_graph, read_graph


def _links(n=500, extra=1500, seed=3):
    """Distinct links on agents 0..n-1 (a ring, so every agent appears) with weights."""
    rng = np.random.default_rng(seed)
    pairs = {(i, (i + 1) % n) for i in range(n)}
    while len(pairs) < n + extra:
        s, t = (int(v) for v in rng.integers(0, n, 2))
        if s != t:
            pairs.add((s, t))
    pairs = sorted(pairs, key=lambda p: rng.random())
    w = rng.uniform(0.5, 2.0, len(pairs)).round(6)
    return [(s, t, float(x)) for (s, t), x in zip(pairs, w)]


LINKS = _links()
N = 500


def _oracle(links=LINKS, n=N):
    return Graph.from_edges([(str(s), str(t), w) for s, t, w in links],
                            labels=[str(i) for i in range(n)])


def _text(links, sep=",", header=True, weights=True):
    head = [sep.join(["source", "target"] + (["weight"] if weights else []))] if header else []
    rows = [sep.join([str(s), str(t)] + ([repr(w)] if weights else [])) for s, t, w in links]
    return "\n".join(head + rows) + "\n"


def _same(g, h):
    assert g.labels == h.labels
    diff = abs(g.laplacian - h.laplacian)
    assert (diff.max() if sp.issparse(diff) else np.max(diff)) == 0


@pytest.mark.parametrize("sep", [",", "\t", " "])
@pytest.mark.parametrize("header", [True, False])
def test_edge_lists_comma_tab_space_with_or_without_header(sep, header):
    _same(load_graph(_text(LINKS, sep, header), filename="g.csv"), _oracle())


def test_unweighted_and_labelled_edge_lists():
    ones = [(s, t, 1.0) for s, t, _ in LINKS]
    _same(load_graph(_text(LINKS, weights=False), filename="g.csv"), _oracle(ones))
    # text labels keep their order of first appearance, as the exact reader orders them
    named = [(f"a{s}", f"a{t}", w) for s, t, w in LINKS]
    order = list(dict.fromkeys(v for s, t, _ in named for v in (s, t)))
    g = load_graph(_text(named), filename="g.csv")
    want = Graph.from_edges(named, labels=order)
    _same(g, want)


def test_comments_blank_lines_and_a_bom():
    text = "# a comment\n\n" + _text(LINKS).replace("\n", "\n\n", 3)
    _same(load_graph(("\ufeff" + text).encode("utf-8"), filename="g.csv"), _oracle())


def test_gzip_mtx_and_npz(tmp_path):
    want = _oracle()
    gz = tmp_path / "g.csv.gz"
    gz.write_bytes(gzip.compress(_text(LINKS).encode()))
    g = read_graph(gz)
    _same(g, want)
    assert g.name == "g"
    adj = sp.csr_matrix(([w for _, _, w in LINKS], ([t for _, t, _ in LINKS],
                                                    [s for s, _, _ in LINKS])), shape=(N, N))
    mtx = tmp_path / "g.mtx"
    scipy.io.mmwrite(mtx, adj)
    npz = tmp_path / "g.npz"
    sp.save_npz(npz, adj)
    for path in (mtx, npz):
        h = read_graph(path)
        assert h.n_agents == N and h.name == "g"
        np.testing.assert_array_equal(h.laplacian.toarray(), want.laplacian.toarray())
    # a Laplacian in Matrix Market, and a gzip-compressed .mtx
    lap = tmp_path / "l.mtx.gz"
    buf = io.BytesIO()
    scipy.io.mmwrite(buf, want.laplacian)
    lap.write_bytes(gzip.compress(buf.getvalue()))
    np.testing.assert_array_equal(read_graph(lap, kind="laplacian").laplacian.toarray(),
                                  want.laplacian.toarray())


def test_an_npz_of_pickled_objects_is_refused_not_unpickled(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, data=np.array([object()], dtype=object), format=np.array("csr"),
             shape=np.array([1, 1]), indices=np.array([0]), indptr=np.array([0, 1]))
    with pytest.raises(GraphFormatError, match="not a scipy.sparse .npz matrix"):
        read_graph(path)
    (tmp_path / "junk.mtx").write_text("%%MatrixMarket matrix coordinate real general\n3 x\n")
    with pytest.raises(GraphFormatError, match="not a valid Matrix Market file"):
        read_graph(tmp_path / "junk.mtx")
    (tmp_path / "bad.csv.gz").write_bytes(b"\x1f\x8bnot gzip at all")
    with pytest.raises(GraphFormatError, match="not a valid gzip file"):
        read_graph(tmp_path / "bad.csv.gz")


BAD_ROWS = [
    # (row text replacing line 1501, message fragment naming it)
    ("7,8,1.0.0", "row 1501, column 3: '1.0.0' is not a number"),
    ("7,8", "line 1501: expected 3 fields (source, target, weight), got 2"),
    ("7,8,-2.0", "line 1501: weight -2 of the link 7 → 8 is negative"),
    ("7,8,oops", "row 1501, column 3: 'oops' is not a number"),
]


@pytest.mark.parametrize("row,fragment", BAD_ROWS)
def test_a_bad_row_in_a_long_file_is_named_by_its_line(row, fragment):
    lines = _text(LINKS).splitlines()
    lines[1500] = row                                   # line 1501 of the file
    with pytest.raises(GraphError) as err:
        load_graph("\n".join(lines) + "\n", filename="g.csv")
    assert fragment in str(err.value), str(err.value)
    assert str(err.value).startswith("g.csv: ")


def test_self_loops_and_duplicates_in_a_long_file_are_named():
    s, t, w = LINKS[1200]
    dup = _text(LINKS + [(s, t, 3.0)])
    with pytest.raises(GraphError, match=f"edge {len(LINKS)}: duplicate edge '{s}' -> '{t}'"):
        load_graph(dup, filename="g.csv")
    loop = _text(LINKS[:900] + [(4, 4, 1.0)] + LINKS[900:])
    with pytest.raises(GraphError, match="edge 900: self-loop at node '4'"):
        load_graph(loop, filename="g.csv")


def test_a_headerless_weighted_list_of_many_rows_is_an_edge_list():
    """Before, rows of 3 that were not square were called a matrix that is not square."""
    _same(load_graph(_text(LINKS, ",", header=False), filename="g.csv"), _oracle())
    with pytest.raises(GraphError, match="square"):       # 2 rows of 3: a broken matrix
        load_graph("0,1,1\n1,0,1\n", filename="g.csv")


def test_a_large_matrix_csv_reads_as_the_matrix():
    rng = np.random.default_rng(0)
    adj = (rng.random((450, 450)) < 0.02) * rng.uniform(0.5, 2, (450, 450)).round(4)
    np.fill_diagonal(adj, 0)
    text = "\n".join(",".join(repr(float(v)) for v in row) for row in adj) + "\n"
    np.testing.assert_array_equal(load_graph(text, filename="a.csv").adjacency.toarray(), adj)


def test_the_cli_reads_a_compressed_file(tmp_path, capsys):
    path = tmp_path / "big.csv.gz"
    path.write_bytes(gzip.compress(_text(LINKS).encode()))
    assert main(["info", "--graph", str(path), "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["n_agents"] == N and out["n_edges"] == len(LINKS)
