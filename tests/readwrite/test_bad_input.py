"""Every bad input gets a clear answer (issue 6): one table, run through the CLI and the API.

Each case names the problem the message must mention. The CLI must exit 2 with
exactly one line on stderr and no traceback; the API must raise the package's
own exception, a subclass of ValueError.
"""

import json

import pytest

from consensus import ConsensusError, Graph, make_rule, simulate
from consensus.cli.commands import main, parse_graph_spec
from consensus.readwrite.io import read_graph
from consensus.network.presets import complete_graph, example1, example2
from test_io import BILLION_LAUGHS, EXTERNAL_ENTITY

DEEP_JSON = b"[" * 100 + b"]" * 100
# (id, file name, file content, extra CLI flags, fragment the message must contain)
FILE_CASES = [
    ("empty", "g.csv", b"", [], "empty"),
    ("binary", "g.csv", bytes(range(256)) * 4, [], "binary"),
    ("latin1", "g.csv", "0,1\n1,0 é".encode("latin-1"), [], "UTF-8"),
    ("truncated", "g.csv", b"0,1,1\n1,0,1\n1,", [], "truncated"),
    ("non-square", "g.csv", b"0,1,1\n1,0,1\n", [], "square"),
    ("ragged", "g.csv", b"0,1\n1,0,0\n", [], "ragged"),
    ("non-numeric", "g.csv", b"0,one\n1,0\n", [], "not a number"),
    ("nan", "g.csv", b"0,nan\n1,0\n", [], "not finite"),
    ("inf", "g.csv", b"0,inf\n1,0\n", [], "not finite"),
    ("negative-weight", "g.csv", b"0,-2\n1,0\n", [], "negative"),
    ("laplacian-rowsum", "g.csv", b"-1,2\n1,-1\n", ["--kind", "laplacian"], "sums to"),
    ("self-loop", "g.csv", b"source,target,weight\na,a,1\n", [], "self-loop"),
    ("duplicate-edge", "g.csv", b"source,target,weight\na,b,1\na,b,1\n", [], "duplicate"),
    ("zero-agents", "g.csv", b"source,target,weight\n", [], "0 agents"),
    ("unknown-node", "g.json",
     json.dumps({"nodes": [{"id": 1}], "links": [{"source": 1, "target": 7}]}).encode(),
     [], "unknown node id 7"),
    ("billion-laughs", "g.graphml", BILLION_LAUGHS, [], "unsafe XML"),
    ("external-entity", "g.graphml", EXTERNAL_ENTITY, [], "unsafe XML"),
    ("malformed-xml", "g.graphml", b"<graphml><graph", [], "malformed"),
    ("deep-json", "g.json", DEEP_JSON, [], "deeper"),
    ("json-not-object", "g.json", b'"just a string"', [], "JSON object"),
    ("bad-gml", "g.gml", b"graph [ node [ id 0 ", [], "GML"),
    # issue 18: a GML integer weight of 4,000 digits was an OverflowError, without the file's name
    ("gml-huge-integer", "g.gml", b"graph [ directed 1 node [ id 0 ] node [ id 1 ] edge [ source 0 "
     b"target 1 weight " + b"1" * 4000 + b" ] edge [ source 1 target 0 weight 1 ] ]", [],
     "weight of about 4000 digits is beyond float64"),
    # issue 11: numbers outside the finite range of consensus.limits
    ("weight-1e308", "g.csv", b"0,1e308,0\n0,0,1e308\n1e308,0,0\n", [], "outside the accepted range"),
    ("weight-subnormal", "g.csv", b"0,5e-324\n1,0\n", [], "outside the accepted range"),
    ("edgelist-weight-1e100", "g.csv", b"source,target,weight\na,b,1e100\nb,a,1\n", [],
     "outside the accepted range"),
    ("json-huge-integer", "g.json",
     b'{"nodes": [{"id": 1}, {"id": 2}], "links": [{"source": 1, "target": 2, "weight": '
     + b"9" * 5000 + b"}]}", [], "digits"),
    ("json-1e400", "g.json",
     b'{"nodes": [{"id": 1}, {"id": 2}], "links": [{"source": 1, "target": 2, "weight": 1e400}]}',
     [], "not a finite"),
    ("json-infinity", "g.json", b'{"adjacency": [[0, Infinity], [1, 0]]}', [], "Infinity"),
    ("json-matrix-1e200", "g.json", b'{"adjacency": [[0, 1e200], [1, 0]]}', [],
     "outside the accepted range"),
]


@pytest.mark.parametrize("case", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_bad_file_cli(case, tmp_path, capsys):
    _, name, content, flags, fragment = case
    path = tmp_path / name
    path.write_bytes(content)
    code = main(["info", "--graph", str(path), *flags])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and name in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize("case", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_bad_file_api(case, tmp_path):
    _, name, content, flags, fragment = case
    path = tmp_path / name
    path.write_bytes(content)
    kind = flags[1] if flags else None
    with pytest.raises(ConsensusError, match=fragment) as info:
        read_graph(path, kind=kind)
    assert isinstance(info.value, ValueError)


# (id, CLI argv, API call, fragment)
PARAM_CASES = [
    ("missing-file", ["info", "--graph", "/no/such/graph.csv"],
     lambda: read_graph("/no/such/graph.csv"), "no such file"),
    # issue 20: no agent cap below the index range; what does not fit the memory is refused
    # before the allocation (complete:200000 needs about 2.3 TiB), naming the estimate
    ("beyond-memory", ["info", "--graph", "complete:200000"],
     lambda: complete_graph(200000), "of memory, beyond the"),
    ("beyond-index-range", ["info", "--graph", f"ring:{2**31}"],
     lambda: Graph.from_edges([(0, 1, 1.0)], n_agents=2**31), "beyond the index range"),
    ("gamma-above-1", ["simulate", "--graph", "example1", "--rule", "thm5", "--gamma", "1.2"],
     lambda: make_rule("thm5", gamma=1.2), "gamma"),
    ("gamma-zero", ["simulate", "--graph", "example1", "--rule", "thm6", "--gamma", "0"],
     lambda: make_rule("thm6", gamma=0.0), "gamma"),
    ("a-out-of-range", ["simulate", "--graph", "example1", "--rule", "thm5", "--a", "1"],
     lambda: simulate(example1(), "thm5", seed=0, a=1.0), "out of range"),
    ("a-negative", ["simulate", "--graph", "example1", "--rule", "thm5", "--a=-0.1"],
     lambda: make_rule("thm5", a=-0.1), "positive"),
    ("x0-length", ["simulate", "--graph", "example1", "--rule", "thm5", "--x0=1,2,3"],
     lambda: simulate(example1(), "thm5", [1, 2, 3]), "has 3 values"),
    ("x0-text", ["simulate", "--graph", "example1", "--rule", "thm5", "--x0=1,2,x,4"],
     lambda: simulate(example1(), "thm5", [1, 2, "x", 4]), "not a number"),
    ("unknown-rule", ["simulate", "--graph", "example1", "--rule", "rule2"],
     lambda: make_rule("rule2"), "unknown rule"),
    ("rule-outside-class", ["simulate", "--graph", "example2", "--rule", "cor3"],
     lambda: simulate(example2(), "cor3", seed=0), "use cor6"),
    ("symmetric-rule-on-digraph", ["simulate", "--graph", "example1", "--rule", "cor5"],
     lambda: simulate(example1(), "cor5", seed=0), "symmetric"),
    ("negative-t-end", ["simulate", "--graph", "example1", "--rule", "thm5", "--t-end=-1"],
     lambda: simulate(example1(), "thm5", seed=0, t_end=-1), "t_end"),
    ("bad-generator", ["info", "--graph", "ring:1"],
     lambda: parse_graph_spec("ring:1"), "size must be"),
    # issue 11
    ("generator-negative-seed", ["info", "--graph", "tree:5:-1"],
     lambda: parse_graph_spec("tree:5:-1"), "seed"),
    ("generator-zero-agents", ["info", "--graph", "ring:0"],
     lambda: parse_graph_spec("ring:0"), "at least 1 agent"),
    ("reproduce-negative-seed", ["reproduce", "--table", "4", "--seed", "-1"],
     lambda: _reproduce_seed(-1), "--seed"),
    ("serve-port-99999", ["serve", "--port", "99999"],
     lambda: _check_listen("127.0.0.1", 99999), "--port"),
    ("serve-bad-host", ["serve", "--host", "999.1.1.1", "--port", "8123"],
     lambda: _check_listen("999.1.1.1", 8123), "--host"),
    ("x0-1e300", ["simulate", "--graph", "example1", "--rule", "thm5", "--x0=1e300,2,3,4"],
     lambda: _scenario_x0((1e300, 2, 3, 4)), "outside the accepted range"),
    ("x0-subnormal", ["simulate", "--graph", "example1", "--rule", "thm5", "--x0=5e-324,2,3,4"],
     lambda: _scenario_x0((5e-324, 2, 3, 4)), "outside the accepted range"),
    ("scenario-huge-integer", None,
     lambda: _scenario_json('{"rule": "thm5", "seed": ' + "1" * 5000 + "}"), "digits"),
]


def _command(argv):
    """The ``etc-consensus`` command: ``serve`` lives in the dashboard's entry point."""
    if argv[0] == "serve":
        from app.entry import main as entry_main

        return entry_main(argv)
    return main(argv)


def _reproduce_seed(seed):
    from argparse import Namespace

    from consensus.cli.commands import _cmd_reproduce

    return _cmd_reproduce(Namespace(table="4", runs=1, seed=seed, format="text", tol="1e-4"))


def _check_listen(host, port):
    from app.server import check_listen_address

    check_listen_address(host, port)


def _scenario_x0(x0):
    from consensus.readwrite.scenario import Scenario

    return Scenario(graph="example1", rule="thm5", x0=x0)


def _scenario_json(text):
    from consensus.readwrite.scenario import Scenario

    return Scenario.from_json(text)


@pytest.mark.parametrize("case", PARAM_CASES, ids=[c[0] for c in PARAM_CASES])
def test_bad_parameter_cli(case, capsys):
    _, argv, _, fragment = case
    if argv is None:
        pytest.skip("API-only case")
    code = _command(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and fragment in lines[0], err


@pytest.mark.parametrize("case", PARAM_CASES, ids=[c[0] for c in PARAM_CASES])
def test_bad_parameter_api(case):
    _, _, call, fragment = case
    with pytest.raises(ConsensusError, match=fragment) as info:
        call()
    assert isinstance(info.value, ValueError)


def test_the_table_is_at_least_25_cases():
    assert len(FILE_CASES) + len(PARAM_CASES) >= 25


def test_serve_on_a_port_in_use_exits_2(capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code = _command(["serve", "--port", str(port)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "in use" in err[0], err


@pytest.mark.parametrize("spec", ["star:5", "star:2", "tree:6:3"])
def test_info_on_graphs_with_a_one_agent_root_scc(spec, capsys):
    """format_info once crashed (a_range None) for any graph whose root SCC is one agent."""
    code = main(["info", "--graph", spec])
    out = capsys.readouterr()
    assert code == 0 and "Traceback" not in out.err and "T0" in out.out, out


def test_info_on_large_sparse_graphs_skips_the_dense_spectra(capsys):
    """ring:3000 took 21-24 s and path:5000 126 s: now the spectral part is skipped, and said so."""
    for spec in ("ring:3000", "path:5000"):
        assert main(["info", "--graph", spec]) == 0
        out = capsys.readouterr().out
        assert "skipped" in out and "lambda2" in out and "3000" in out or "5000" in out
    assert main(["info", "--graph", "ring:3000", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["lambda2"] is None and "dense eigenvalue" in s["skipped"] and len(s["xi"]) == 3000


def test_simulate_with_weights_1e308_is_refused_not_called_consensus(tmp_path, capsys):
    path = tmp_path / "big.csv"
    path.write_text("0,1e308,0\n0,0,1e308\n1e308,0,0\n")
    code = main(["simulate", "--graph", str(path), "--rule", "thm9"])
    out = capsys.readouterr()
    assert code == 2 and "converged" not in out.out and "outside the accepted range" in out.err
