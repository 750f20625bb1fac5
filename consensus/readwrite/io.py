"""Reading and writing graph files, safely.

Formats (``format=`` or detected from the file name and content):

========== ============================================================
``csv``    matrix, plain numbers, no header, one row per agent, in the
           paper's convention; adjacency vs Laplacian is detected (zero
           diagonal vs zero row sums) unless ``kind=`` says which
``edgelist`` ``source,target[,weight]`` rows, comma, tab or space separated,
           with or without that header; source -> target means the target
           listens to the source
``graphml`` GraphML, parsed only after a hardened parser (defusedxml) has
           refused DTDs and entities (billion laughs, external entities)
``gml``    GML
``json``   networkx node-link JSON, or ``{"adjacency": [[...]]}`` /
           ``{"laplacian": [[...]]}``
``mtx``    Matrix Market (``scipy.io.mmread``): the adjacency matrix, or the
           Laplacian with ``kind="laplacian"``
``npz``    a ``scipy.sparse.save_npz`` matrix, read with ``allow_pickle=False``
========== ============================================================

Any of them may be gzip-compressed (``graph.csv.gz``). CSV tables are read
vectorised (:mod:`~consensus.readwrite.tables`, pandas' C engine): 10^6 agents
and 6·10^6 links in a few seconds; a malformed row still gets the exact
reader's one line naming it.

The package reads any graph that fits the machine: no size cap by default.
``max_bytes`` and ``max_agents`` are the caps of a hostile source, the
dashboard's uploads (``app.limits.caps``), checked before the graph is built.

Nothing read is executed or unpickled. Every failure is a
:class:`~consensus.errors.GraphFormatError` (or another
:class:`~consensus.errors.GraphError`) whose message names the source and
the problem.
"""

from __future__ import annotations

import csv
import io as _io
import json
from pathlib import Path

import numpy as np

from ..errors import GraphError, GraphFormatError, LimitExceededError
from ..network.graph import Graph

__all__ = ["read_graph", "load_graph", "dumps_graph", "write_graph", "FORMATS", "READ_FORMATS",
           "MAX_JSON_DEPTH", "detect_format"]

#: The formats written and read (:func:`dumps_graph`, :func:`load_graph`).
FORMATS = ("csv", "edgelist", "graphml", "gml", "json")
#: The formats read: :data:`FORMATS` and the sparse-matrix files.
READ_FORMATS = FORMATS + ("mtx", "npz")
#: Deepest JSON nesting accepted.
MAX_JSON_DEPTH = 20
_EXT = {".csv": "csv", ".txt": "csv", ".tsv": "csv", ".graphml": "graphml", ".xml": "graphml",
        ".gml": "gml", ".json": "json", ".mtx": "mtx", ".npz": "npz"}


def read_graph(path, format: str | None = None, kind: str | None = None,
               max_bytes: int | None = None, max_agents: int | None = None) -> Graph:
    """Read a graph file (see the module doc for the formats).

    Parameters
    ----------
    path : str or Path
    format : str, optional
        One of :data:`READ_FORMATS` (default: from the extension and the content).
    kind : {"adjacency", "laplacian"}, optional
        How to read a matrix (default: detect; ``mtx`` and ``npz``: adjacency).
    max_bytes, max_agents : int, optional
        Caps for an untrusted source (none by default).

    Raises
    ------
    GraphFormatError
        Missing, unreadable, malformed or unsafe file.
    LimitExceededError
        Beyond ``max_bytes`` or ``max_agents``.
    """
    p = Path(path)
    if not p.exists():
        raise GraphFormatError(f"{path}: no such file")
    if not p.is_file():
        raise GraphFormatError(f"{path}: not a regular file")
    size = p.stat().st_size
    if max_bytes is not None and size > max_bytes:
        raise LimitExceededError(f"{path}: file is {size} bytes, beyond the cap of {max_bytes}")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise GraphFormatError(f"{path}: cannot read ({exc.strerror})") from None
    g = load_graph(data, filename=p.name, format=format, kind=kind, max_bytes=max_bytes,
                   max_agents=max_agents)
    if not g.name:
        stem = p.name[:-3] if p.name.lower().endswith(".gz") else p.name
        # the graph was built here and is seen by no one yet: naming it needs no second
        # validation (``with_`` re-checks every link: 1.2 s at 6e6 links)
        object.__setattr__(g, "name", Path(stem).stem)
    return g


def detect_format(filename: str | None, text: str) -> str:
    """Guess the format from the extension, else from the content."""
    if filename:
        ext = Path(filename).suffix.lower()
        if ext in _EXT:
            fmt = _EXT[ext]
            if fmt == "csv" and _looks_like_edgelist(text):
                return "edgelist"
            return fmt
    head = text[:65536].lstrip()[:200].lower()
    if head.startswith("<"):
        return "graphml"
    if head.startswith("{") or head.startswith("["):
        return "json"
    if head.startswith("graph") or "graph [" in head:
        return "gml"
    return "edgelist" if _looks_like_edgelist(text) else "csv"


def _looks_like_edgelist(text: str) -> bool:
    """A ``source``/``target`` header (a headerless one is told from a matrix in
    :func:`load_graph`, when the matrix reading fails)."""
    head = text[:65536].lstrip()
    first = head.partition("\n")[0].lower() if head.strip() else ""
    if "source" in first and "target" in first:
        return True
    return False


def load_graph(data: bytes | str, filename: str | None = None, format: str | None = None,
               kind: str | None = None, max_bytes: int | None = None,
               max_agents: int | None = None) -> Graph:
    """Parse a graph from bytes or text (an upload, say).

    ``max_bytes`` (of the data, and of a gzip file's content) and ``max_agents`` (checked
    before the graph is built) are the caps of an untrusted source; none by default.

    >>> load_graph(b"0,1\\n1,0\\n").laplacian
    array([[-1.,  1.],
           [ 1., -1.]])
    """
    where = filename or "input"
    if isinstance(data, str):
        data = data.encode("utf-8")
    if max_bytes is not None and len(data) > max_bytes:
        raise LimitExceededError(f"{where}: {len(data)} bytes is beyond the cap of {max_bytes}")
    name = (filename or "").lower()
    if name.endswith(".gz") or (format is None and data[:2] == b"\x1f\x8b"):
        from .tables import gunzip

        data = gunzip(data, where, max_bytes)
        filename = filename[:-3] if name.endswith(".gz") else filename
        name = (filename or "").lower()
    fmt = (format or _EXT.get(Path(name).suffix, "")).lower()
    if fmt in ("mtx", "npz") or (not format and data[:4] == b"PK\x03\x04"):
        return _read_sparse_file(data, where, "npz" if fmt != "mtx" else "mtx", kind, max_agents)
    if not data.strip():
        raise GraphFormatError(f"{where}: file is empty")
    if b"\x00" in data:
        raise GraphFormatError(f"{where}: binary data, not a text graph file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GraphFormatError(f"{where}: not UTF-8 text (byte {exc.start})") from None
    fmt = (format or detect_format(filename, text)).lower()
    if fmt not in FORMATS:
        raise GraphFormatError(f"{where}: unknown format {fmt!r}; choose one of "
                               f"{', '.join(READ_FORMATS)}")
    if kind is not None and kind not in ("adjacency", "laplacian"):
        raise GraphFormatError(f"kind: must be 'adjacency' or 'laplacian', got {kind!r}")
    try:
        if fmt in ("csv", "edgelist"):
            try:
                fast = _read_table_fast(data, text, where, fmt, kind, format is not None,
                                        max_agents)
            except GraphError:
                raise
            except (IndexError, ValueError, TypeError, KeyError, AttributeError, OverflowError):
                fast = None              # a table the fast path misjudged: the exact reader's
            if fast is not None:
                return fast
        _cap_guard[0] = max_agents
        if fmt == "csv":
            try:
                return _read_matrix_csv(text, where, kind)
            except _NotAMatrix as exc:
                # a square file of 3 columns that is neither an adjacency matrix nor a
                # Laplacian, whose rows read as "source target weight" (say, a headerless
                # edge list with a negative weight, once reported as a self-loop), is
                # the edge list it is; anything else keeps the matrix's message
                # (rows of 3, fewer than 3 of them, stay a matrix's error: "0,1,1 / 1,0,1")
                # (issue 20) a table of 2 or 3 columns and more rows than columns is no
                # matrix at all: it is read as the edge list it is, whose reader names a
                # bad row ("line 7: ..."), rather than called a matrix that is not square
                rows = _cells(text)
                if format is None and (_edge_rows(rows) if not isinstance(exc, _NotSquare)
                                       else (len(rows[0]) in (2, 3) and len(rows) > len(rows[0]))):
                    return _read_edgelist(text, where)
                raise
        if fmt == "edgelist":
            return _read_edgelist(text, where)
        if fmt == "graphml":
            return _read_graphml(text, where)
        if fmt == "gml":
            return _read_gml(text, where)
        return _read_json(text, where, kind)
    except GraphError as exc:
        msg = str(exc)
        if not msg.startswith(where):
            msg = f"{where}: {msg}"
        raise type(exc)(msg) from None
    except RecursionError:
        raise GraphFormatError(f"{where}: nesting is too deep") from None
    except (TypeError, AttributeError, KeyError) as exc:  # a structure of the wrong shape
        raise GraphFormatError(f"{where}: malformed graph ({type(exc).__name__}: {exc})") from None
    finally:
        _cap_guard[0] = None


#: The agent cap of the read in progress (``max_agents``), seen by the exact readers.
_cap_guard = [None]


def _check_agents(n, where, max_agents=None):
    """Refuse ``n`` agents beyond an untrusted source's cap, before the graph is built."""
    cap = max_agents if max_agents is not None else _cap_guard[0]
    if cap is not None and n > cap:
        raise LimitExceededError(f"{where}: {n} agents is beyond the cap of {cap}")


def _read_sparse_file(data, where, fmt, kind, max_agents):
    """A Matrix Market or ``.npz`` matrix as a graph (adjacency unless ``kind`` says)."""
    from .tables import read_mtx, read_npz

    mat = read_mtx(data, where) if fmt == "mtx" else read_npz(data, where)
    if mat.ndim != 2 or mat.shape[0] != mat.shape[1]:
        raise GraphFormatError(f"{where}: matrix must be square, got {mat.shape[0]} rows x "
                               f"{mat.shape[1]} columns")
    _check_agents(mat.shape[0], where, max_agents)
    try:
        if kind == "laplacian":
            return Graph.from_laplacian(mat)
        return Graph.from_adjacency(mat)
    except GraphError as exc:
        raise type(exc)(f"{where}: {exc}") from None


def _read_table_fast(data, text, where, fmt, kind, explicit, max_agents):
    """A CSV matrix or edge list read vectorised (:mod:`~consensus.readwrite.tables`), or
    ``None`` when the exact reader must judge it; a defect the fast path locates is
    judged by the exact reader on the lines up to it, so its message is the exact one."""
    from .tables import (Fallback, edge_arrays, first_data_line, first_duplicate, read_table,
                         row_alone)

    line = first_data_line(text)
    if not line:
        return None
    try:
        df, header, sep, strip = read_table(data, line)
    except Fallback:
        return None
    rows, width = df.shape
    edges = fmt == "edgelist" or header
    numeric = all(k in "iuf" for k in df.dtypes.map(lambda d: d.kind))
    if not edges:
        if rows == width and numeric:
            _check_agents(rows, where, max_agents)
            mat = df.to_numpy(dtype=float)
            if not np.isfinite(mat).all():
                return None              # a short row (NaN) or a non-finite cell: named exactly
            try:
                return _from_matrix(mat, where, kind)
            except _NotAMatrix:
                if not explicit and rows == 3:
                    return None          # 3 x 3: the exact reader tells matrix from edges
                raise
        if rows == width or not numeric or width not in (2, 3) or (width == 3 and rows <= 3):
            return None                  # the exact reader's error (or its edge rows)
        ids = df.iloc[:, :2]
        if any(k not in "iu" for k in ids.dtypes.map(lambda d: d.kind)):
            return None
        w = df.iloc[:, 2].to_numpy(dtype=float) if width == 3 else None
        if np.any(ids.iloc[:, 0].to_numpy() == ids.iloc[:, 1].to_numpy()) or \
                (w is not None and np.any(~np.isfinite(w) | (w == 0))):
            return None                  # not plain edge rows: the matrix's error
    try:
        src, dst, w, labels = edge_arrays(df, header, strip=strip)
    except Fallback as fb:
        if fb.loop is not None:          # Graph.from_edges' message, by label
            raise GraphError(f"edge {fb.row}: self-loop at node {fb.loop!r}") from None
        if fb.row is None:
            return None
        alone = row_alone(text, fb.row, header)
        if alone is not None:
            _read_edgelist(alone, where)  # the row alone: the exact reader's message
        return None                      # the row alone reads well: judge the whole file
    _check_agents(len(labels), where, max_agents)
    try:
        return Graph._from_index_arrays(src, dst, w, len(labels), labels=labels)
    except GraphError:
        k = first_duplicate(src, dst, len(labels))
        if k is not None:                # Graph.from_edges' message, by label
            raise GraphError(f"edge {k}: duplicate edge {labels[src[k]]!r} -> "
                             f"{labels[dst[k]]!r}") from None
        raise


# ---------------------------------------------------------------- CSV
def _delimiter(text) -> str | None:
    """``","`` when the data rows hold a comma, else ``"\t"`` when they hold a tab, else
    ``None`` (runs of spaces): edge lists and matrices as people write them (issue 17,
    trap 9: a space-separated edge list failed with "expected 2 fields, got 1")."""
    body = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if any("," in ln for ln in body):
        return ","
    if any("\t" in ln for ln in body):
        return "\t"
    return None


def _cells(text, lines=None):
    """The non-blank, non-comment rows of ``text``, cells stripped (comma, tab or space
    separated: :func:`_delimiter`); ``lines`` (a list) receives each kept row's line
    number in the file."""
    rows = []
    sep = _delimiter(text)
    if sep:
        reader = csv.reader(_io.StringIO(text), delimiter=sep)
        numbered = ((reader.line_num, r) for r in reader)
    else:
        numbered = enumerate((ln.split() for ln in text.splitlines()), start=1)
    for line, r in numbered:
        r = [c.strip() for c in r]
        if not r or all(c == "" for c in r):
            continue
        if r[0].startswith("#"):
            continue
        rows.append(r)
        if lines is not None:
            lines.append(line)
    return rows


def _number(cell, row, col, where):
    try:
        return float(cell)
    except ValueError:
        raise GraphFormatError(f"{where}: row {row + 1}, column {col + 1}: {cell!r} is not a number") from None


def _read_matrix_csv(text, where, kind):
    rows = _cells(text)
    if not rows:
        raise GraphFormatError(f"{where}: no rows")
    n = len(rows)
    _check_agents(n, where)
    width = len(rows[0])
    for i, r in enumerate(rows):
        if len(r) != width:
            raise GraphFormatError(
                f"{where}: row {i + 1} has {len(r)} values but row 1 has {width} "
                "(ragged or truncated matrix)")
    if width != n:
        raise _NotSquare(f"{where}: matrix must be square, got {n} rows x {width} columns")
    mat = np.array([[_number(c, i, j, where) for j, c in enumerate(r)] for i, r in enumerate(rows)])
    return _from_matrix(mat, where, kind)


def _from_matrix(mat, where, kind):
    mat = np.asarray(mat, dtype=float)
    bad = np.argwhere(~np.isfinite(mat))
    if len(bad):
        i, j = (int(v) for v in bad[0])
        raise GraphError(f"{where}: row {i + 1}, column {j + 1}: {mat[i, j]} is not finite")
    if kind is None:
        kind = _detect_kind(mat, where)
    if kind == "adjacency":
        return Graph.from_adjacency(mat)
    return Graph.from_laplacian(mat)


class _NotAMatrix(GraphFormatError):
    """A square table that is neither an adjacency matrix nor a Laplacian."""


class _NotSquare(_NotAMatrix):
    """A table of rows of one width that is not square."""


def _edge_rows(rows, width: int = 3) -> bool:
    """Whether ``rows`` read as a headerless ``source target [weight]`` list: ``width``
    fields each, two different agent labels (whole numbers) and a non-zero number (a link
    of weight 0 is no link: a 0 in the third column is a matrix's, as in a Laplacian
    ``-1,1,0 / 0,-1,1 / 1,0,0`` that does not sum to zero)."""
    try:
        return bool(rows) and all(len(r) == width and _is_int(r[0]) and _is_int(r[1])
                                  and int(r[0]) != int(r[1])
                                  and (width == 2 or (np.isfinite(float(r[2])) and float(r[2]) != 0))
                                  for r in rows)
    except ValueError:
        return False


def _detect_kind(mat, where):
    if mat.ndim != 2 or mat.shape[0] != mat.shape[1]:
        return "adjacency"  # let the Graph constructor name the shape problem
    diag = np.diag(mat)
    if np.all(diag == 0):
        return "adjacency"
    rowsum = mat.sum(axis=1)
    if np.all(diag <= 0) and np.all(np.abs(rowsum) <= 1e-9 * (np.abs(mat).sum(axis=1) + 1)):
        return "laplacian"
    i = int(np.flatnonzero(diag != 0)[0])
    raise _NotAMatrix(
        f"{where}: neither an adjacency matrix (diagonal entry {i + 1} is {diag[i]:g}, a self-loop) "
        "nor a Laplacian (rows do not all sum to zero); pass kind='adjacency' or 'laplacian'")


def _read_edgelist(text, where):
    line_of = []
    rows = _cells(text, line_of)
    if not rows:
        raise GraphFormatError(f"{where}: no rows")
    header = [c.lower() for c in rows[0]]
    if "source" in header and "target" in header:
        si, ti = header.index("source"), header.index("target")
        wi = header.index("weight") if "weight" in header else None
        body, line_of = rows[1:], line_of[1:]
    else:
        si, ti, wi = 0, 1, 2 if len(rows[0]) >= 3 else None
        body = rows
    labels, edges = [], []
    seen = {}
    for k, r in enumerate(body):
        need = max(si, ti, wi if wi is not None else 0) + 1
        if len(r) < need:
            raise GraphFormatError(
                f"{where}: line {line_of[k]}: expected {need} fields (source, target"
                f"{', weight' if wi is not None else ''}), got {len(r)}: {' '.join(r)!r}")
        s, t = r[si], r[ti]
        w = _number(r[wi], line_of[k] - 1, wi, where) if wi is not None else 1.0
        if w < 0:
            raise GraphFormatError(f"{where}: line {line_of[k]}: weight {w:g} of the link {s} → {t} "
                                   "is negative; link weights must be positive")
        for v in (s, t):
            if v not in seen:
                seen[v] = len(labels)
                labels.append(v)
        edges.append((s, t, w))
    if not labels:
        raise GraphFormatError(f"{where}: the edge list has no edges (0 agents)")
    _check_agents(len(labels), where)
    if all(_is_int(v) for v in labels):
        order = sorted(labels, key=lambda v: int(v))
        labels = order
    return Graph.from_edges(edges, labels=labels)


def _is_int(v):
    try:
        int(v)
        return True
    except ValueError:
        return False


# ---------------------------------------------------------------- XML / GML / JSON
def _read_graphml(text, where):
    import defusedxml.ElementTree as safe_et
    from defusedxml import DefusedXmlException

    try:
        safe_et.fromstring(text.encode("utf-8"), forbid_dtd=True, forbid_entities=True,
                           forbid_external=True)
    except DefusedXmlException as exc:
        raise GraphFormatError(f"{where}: unsafe XML refused ({type(exc).__name__}: "
                               "DTDs and entities are not allowed)") from None
    except Exception as exc:  # ParseError
        raise GraphFormatError(f"{where}: malformed XML ({exc})") from None
    import networkx as nx   # the XML, GML and JSON formats only: CSV never loads it

    try:
        g = nx.parse_graphml(text)
    except Exception as exc:
        raise GraphFormatError(f"{where}: not valid GraphML ({exc})") from None
    return _from_nx(g, where)


def _read_gml(text, where):
    import networkx as nx

    try:
        g = nx.parse_gml(text.splitlines(), label="label")
    except Exception:
        try:
            g = nx.parse_gml(text.splitlines(), label="id")
        except Exception as exc:
            raise GraphFormatError(f"{where}: not valid GML ({exc})") from None
    return _from_nx(g, where)


def _from_nx(g, where):
    if g.is_multigraph():
        pairs = [(u, v) for u, v, _ in g.edges(keys=True)]
        dup = next((p for p in pairs if pairs.count(p) > 1), None)
        raise GraphFormatError(f"{where}: duplicate edge {dup[0]!r} -> {dup[1]!r}")
    _check_agents(g.number_of_nodes(), where)
    for u, v, d in g.edges(data=True):
        w = d.get("weight", 1.0)
        try:
            float(w)
        except (TypeError, ValueError):
            raise GraphFormatError(f"{where}: edge {u!r} -> {v!r}: weight {str(w)[:40]!r} is not a number") from None
        except OverflowError:       # a GML integer of thousands of digits
            digits = int(w.bit_length() * 0.30103) + 1 if isinstance(w, int) else "too many"
            raise GraphFormatError(f"{where}: edge {u!r} -> {v!r}: weight of about {digits} digits is "
                                   f"beyond float64 (accepted weights: 0, or 1e-60 to 1e60)") from None
    return Graph.from_networkx(g)


def _depth(obj):
    depth, stack = 0, [(obj, 1)]
    while stack:
        o, d = stack.pop()
        depth = max(depth, d)
        if depth > MAX_JSON_DEPTH:
            return depth
        if isinstance(o, dict):
            stack.extend((v, d + 1) for v in o.values())
        elif isinstance(o, list):
            stack.extend((v, d + 1) for v in o)
    return depth


def _read_json(text, where, kind):
    from ..limits import loads_bounded

    data = loads_bounded(text, where)   # refuses huge integers, 1e400, NaN/Infinity
    if _depth(data) > MAX_JSON_DEPTH:
        raise GraphFormatError(f"{where}: JSON nesting deeper than {MAX_JSON_DEPTH} levels")
    if not isinstance(data, dict):
        raise GraphFormatError(f"{where}: expected a JSON object (node-link graph), got {type(data).__name__}")
    for key in ("adjacency", "laplacian"):
        if key in data:
            mat = data[key]
            if not isinstance(mat, list) or not all(isinstance(r, list) for r in mat):
                raise GraphFormatError(f"{where}: {key!r} must be a list of rows")
            width = {len(r) for r in mat}
            if len(width) > 1:
                raise GraphFormatError(f"{where}: {key!r} rows have different lengths (ragged matrix)")
            _check_agents(len(mat), where)
            try:
                arr = np.array(mat, dtype=float)
            except (TypeError, ValueError):
                raise GraphFormatError(f"{where}: {key!r} has cells that are not numbers") from None
            labels = data.get("labels") or ()
            if not isinstance(labels, (list, tuple)) or not all(isinstance(v, (str, int)) for v in labels):
                raise GraphFormatError(f"{where}: 'labels' must be a list of strings")
            g = _from_matrix(arr, where, kind or key)
            return g.with_(labels=labels) if labels else g
    if "nodes" not in data:
        raise GraphFormatError(f"{where}: JSON has neither 'nodes' (node-link) nor 'adjacency'/'laplacian'")
    edges_key = "links" if "links" in data else "edges"
    nodes, links = data.get("nodes"), data.get(edges_key, [])
    if not isinstance(nodes, list) or not isinstance(links, list):
        raise GraphFormatError(f"{where}: 'nodes' and '{edges_key}' must be lists")
    for k, node in enumerate(nodes):
        if not isinstance(node, dict) or not isinstance(node.get("id"), (str, int, float)) \
                or isinstance(node.get("id"), bool):
            raise GraphFormatError(f"{where}: nodes[{k}] needs an 'id' that is a string or a number")
    ids = {n["id"] for n in nodes}
    for k, link in enumerate(links):
        if not isinstance(link, dict):
            raise GraphFormatError(f"{where}: {edges_key}[{k}] is not an object")
        for end in ("source", "target"):
            if not isinstance(link.get(end), (str, int, float)) or link.get(end) not in ids:
                raise GraphFormatError(f"{where}: {edges_key}[{k}]: unknown node id {link.get(end)!r}")
    import networkx as nx

    try:
        g = nx.node_link_graph(data, directed=bool(data.get("directed", True)),
                               multigraph=bool(data.get("multigraph", False)), edges=edges_key)
    except Exception as exc:
        raise GraphFormatError(f"{where}: not a node-link graph ({type(exc).__name__}: {exc})") from None
    return _from_nx(g, where)


# ---------------------------------------------------------------- writing
def dumps_graph(graph: Graph, format: str = "csv") -> str:
    """Serialise a graph as text in one of :data:`FORMATS` (round-trips with :func:`load_graph`)."""
    fmt = format.lower()
    if fmt == "csv":
        adj = graph.adjacency
        adj = adj.toarray() if hasattr(adj, "toarray") else adj
        return "\n".join(",".join(repr(float(v)) for v in row) for row in adj) + "\n"
    if fmt == "edgelist":
        lines = ["source,target,weight"]
        lines += [f"{graph.labels[s]},{graph.labels[t]},{w!r}" for s, t, w in graph.edges()]
        return "\n".join(lines) + "\n"
    import networkx as nx

    g = _labelled_nx(graph)
    if fmt == "graphml":
        return "\n".join(nx.generate_graphml(g))
    if fmt == "gml":
        return "\n".join(nx.generate_gml(g)) + "\n"
    if fmt == "json":
        data = nx.node_link_data(g, edges="links")
        return json.dumps(data, indent=1)
    raise GraphFormatError(f"format: unknown format {format!r}; choose one of {', '.join(FORMATS)}")


def _labelled_nx(graph):
    import networkx as nx

    g = nx.DiGraph(name=graph.name) if graph.name else nx.DiGraph()
    for lab in graph.labels:
        attrs = {}
        if lab in graph.positions:
            attrs = {"x": float(graph.positions[lab][0]), "y": float(graph.positions[lab][1])}
        g.add_node(lab, **attrs)
    for s, t, w in graph.edges():
        g.add_edge(graph.labels[s], graph.labels[t], weight=float(w))
    return g


def write_graph(graph: Graph, path, format: str | None = None) -> Path:
    """Write ``graph`` to ``path`` (format from the extension unless given)."""
    p = Path(path)
    fmt = format or _EXT.get(p.suffix.lower(), "csv")
    p.write_text(dumps_graph(graph, fmt), encoding="utf-8")
    return p
