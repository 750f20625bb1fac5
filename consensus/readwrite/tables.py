"""Large graph files, read vectorised: CSV edge lists and matrices, Matrix Market, ``.npz``.

:func:`consensus.readwrite.io.load_graph` reads a CSV table here first, in pandas'
C engine (one pass, no Python loop per row: 10^6 agents and 6·10^6 links in a few
seconds, ``benchmarks/read_large.py``). Whatever this fast path cannot vouch for --
a cell that is not a number, a short or long row, a negative weight, a self-loop, a
duplicate link, a comment after data, an empty label -- it hands back to the exact
row-by-row reader of :mod:`~consensus.readwrite.io`, on the file's lines up to the
offending row only, so the message is the one that reader gives ("line 7: ...") and
costs what that prefix costs. The two readers build the same graph: the fast one
only when every row is plainly well formed.

Matrix Market files go through ``scipy.io.mmread`` and ``.npz`` files through
``scipy.sparse.load_npz`` with ``allow_pickle=False`` (nothing read is unpickled).
Both hold the adjacency matrix in the paper's convention (``a_ij``: link ``j -> i``)
unless ``kind="laplacian"``.
"""

from __future__ import annotations

import io as _io
import re

import numpy as np

from ..errors import GraphFormatError

__all__ = ["read_table", "edge_arrays", "first_duplicate", "first_data_line", "row_alone",
           "read_mtx", "read_npz", "gunzip"]

_COMMENT_LINE = re.compile(rb"(?m)^[ \t]*#")
_INT_TEXT = re.compile(r"[+-]?\d+")
_LONG_ROW = re.compile(r"Expected \d+ fields in line \d+, saw (\d+)")


class Fallback(Exception):
    """The fast path cannot vouch for the table; ``row`` (0-based data row after the
    header, or None) is where the exact reader should look."""

    def __init__(self, row=None, loop=None):
        super().__init__(row)
        self.row = row
        self.loop = loop          # the label of a self-loop's agent at ``row``


def first_data_line(text: str) -> str:
    """The first line that is neither blank nor a ``#`` comment (``""`` if none)."""
    pos = 0
    n = len(text)
    while pos < n:
        end = text.find("\n", pos)
        end = n if end < 0 else end
        line = text[pos:end]
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            return line
        pos = end + 1
    return ""


def _data_line(text: str, row: int, header: bool):
    """``(line number, line)`` of data row ``row`` (0-based, after the header when there is
    one), rows counted as pandas counts them (blank and ``#`` lines skipped); None if the
    text has fewer rows."""
    want = row + (1 if header else 0)
    if "\n\n" not in text and "#" not in text and "\n \n" not in text \
            and "\n\r\n" not in text and not text[:1].isspace():
        # every line is a row (the large files as written): count the newlines only
        start = 0
        for _ in range(want):
            start = text.find("\n", start) + 1
            if start == 0:
                return None
        end = text.find("\n", start)
        line = text[start:end if end >= 0 else len(text)]
        return (want + 1, line) if line.strip() else None
    pos, seen, number, n = 0, -1, 0, len(text)
    while pos < n:
        end = text.find("\n", pos)
        end = n if end < 0 else end
        number += 1
        stripped = text[pos:end].strip()
        if stripped and not stripped.startswith("#"):
            seen += 1
            if seen == want:
                return number, text[pos:end]
        pos = end + 1
    return None


def row_alone(text: str, row: int, header: bool) -> str | None:
    """A text of the header, blank lines and data row ``row`` alone on its own line
    number: the exact reader names that row as it would in the whole file, at the cost
    of the blank lines (None if there is no such row)."""
    found = _data_line(text, row, header)
    if found is None:
        return None
    number, line = found
    head = first_data_line(text) if header else ""
    skip = number - 1 - (1 if header else 0)
    return (head + "\n" if header else "") + "\n" * skip + line + "\n"


def _separator(line: str) -> str | None:
    if "," in line:
        return ","
    if "\t" in line:
        return "\t"
    return None


def read_table(data: bytes, first_line: str):
    """The CSV table ``data`` as a pandas DataFrame (a header row when the first data
    line names ``source`` and ``target``), read by pandas' C engine.

    Returns
    -------
    (DataFrame, bool, str or None, bool)
        The table, whether it had a header, the separator (None: runs of spaces), and
        whether a cell may end in spaces (then the labels are stripped).

    Raises
    ------
    Fallback
        When pandas cannot read it as a plain table (ragged rows, ``#`` after data, ...).
    """
    import pandas as pd

    sep = _separator(first_line)
    low = first_line.lower()
    header = "source" in low and "target" in low
    hashes = data.count(b"#")
    if hashes and hashes != len(_COMMENT_LINE.findall(data)):
        raise Fallback()          # a '#' inside a row: pandas would cut the row there
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    names, body = None, data
    for _ in range(4):
        try:
            df = pd.read_csv(_io.BytesIO(body), sep=sep if sep else r"\s+",
                             header=0 if header and names is None else None, names=names,
                             comment="#" if hashes else None, skipinitialspace=True, engine="c",
                             skip_blank_lines=True, keep_default_na=False, na_values=[""],
                             low_memory=False)
            # a cell may end in spaces only where a space precedes a separator or a newline
            strip = bool(sep) and any(t in data for t in (b" " + sep.encode(), b" \n", b" \r",
                                                          b"\t" + sep.encode()))
            return df, header, sep, strip
        except pd.errors.ParserError as exc:
            # a row longer than the first: the exact reader ignores the extra fields, so
            # read again with room for them (pandas fills the shorter rows with NaN)
            wide = _LONG_ROW.search(str(exc))
            if not wide:
                break
            cells = (first_line.split(sep) if sep else first_line.split()) if header else []
            names = [c.strip() for c in cells] + [f"_extra{k}" for k in
                                                  range(int(wide.group(1)) - len(cells))]
            if header:                   # pandas sizes rows by the header: read past it
                at = data.find(first_line.encode("utf-8"))
                body = data[data.find(b"\n", at) + 1:] if at >= 0 else data
        except (pd.errors.EmptyDataError, ValueError, UnicodeDecodeError, IndexError):
            break
    raise Fallback()


def _first(mask) -> int | None:
    hit = np.flatnonzero(mask)
    return int(hit[0]) if len(hit) else None


def _ids(col, strip: bool):
    """A column of agent ids as ``("int", int64 array)`` or ``("text", str array)``;
    ``strip``: some cell may end in spaces (the exact reader strips every cell)."""
    kind = col.dtype.kind
    if kind in "iu":
        return "int", col.to_numpy(dtype=np.int64)
    if kind == "O":
        empty = _first(col.isna().to_numpy())
        if empty is not None:
            raise Fallback(empty)
        vals = col.str.strip() if strip else col
        bad = _first((vals == "").to_numpy()) if strip else None
        if bad is not None:
            raise Fallback(bad)
        return "text", vals.to_numpy(dtype=object)
    # floats: an empty cell (NaN) or a non-integer id ("1.5", "1.0"): the exact reader decides
    raise Fallback(_first(~np.isfinite(col.to_numpy(dtype=float))) or 0)


def edge_arrays(df, header: bool, columns=None, strip: bool = True):
    """``(source, target, weight, labels)`` of an edge-list table: 0-based agent indices,
    float weights and the labels (sorted by value when every label is a whole number,
    else in order of first appearance, as the exact reader orders them).

    Parameters
    ----------
    df : DataFrame
        From :func:`read_table`.
    header : bool
        Whether ``df``'s columns are a ``source,target[,weight]`` header.
    columns : (int, int, int or None), optional
        Positions of source, target, weight (default: from the header, else 0, 1, 2).

    Raises
    ------
    Fallback
        Naming the first row the exact reader must judge.
    """
    import pandas as pd

    if columns is None:
        if header:
            names = [str(c).strip().lower() for c in df.columns]
            if len(set(names)) != len(names) or "source" not in names or "target" not in names:
                raise Fallback()
            si, ti = names.index("source"), names.index("target")
            wi = names.index("weight") if "weight" in names else None
        else:
            si, ti, wi = 0, 1, (2 if df.shape[1] >= 3 else None)
    else:
        si, ti, wi = columns
    if len(df) == 0 or df.shape[1] <= max(si, ti, -1 if wi is None else wi):
        raise Fallback()
    ks, s = _ids(df.iloc[:, si], strip)
    kt, t = _ids(df.iloc[:, ti], strip)
    if wi is None:
        w = np.ones(len(df))
    else:
        col = df.iloc[:, wi]
        if col.dtype.kind not in "iuf":
            raise Fallback(_first(pd.to_numeric(col, errors="coerce").isna().to_numpy()) or 0)
        w = col.to_numpy(dtype=float)
        bad = _first(~np.isfinite(w) | (w < 0))
        if bad is not None:
            raise Fallback(bad)
    if ks == kt == "int":
        both = np.concatenate([s, t])
        lo, hi = int(both.min()), int(both.max())
        if hi - lo < 4 * len(both) + 1024:
            # ids in a compact range (0..m-1, 1..m): rank by a presence table, no sort
            present = np.zeros(hi - lo + 1, dtype=bool)
            present[both - lo] = True
            rank = np.cumsum(present, dtype=np.int64) - 1
            uniq, inverse = np.flatnonzero(present) + lo, rank[both - lo]
        else:
            uniq, inverse = np.unique(both, return_inverse=True)
        labels = uniq.astype(str).tolist()
    else:
        pairs = np.empty(2 * len(s), dtype=object)
        pairs[0::2] = s.astype(str).astype(object) if ks == "int" else s
        pairs[1::2] = t.astype(str).astype(object) if kt == "int" else t
        codes, uniq = pd.factorize(pairs)
        labels = [str(v) for v in uniq]
        if all(_INT_TEXT.fullmatch(v) for v in labels):
            order = np.argsort(np.array([int(v) for v in labels]), kind="stable")
            rank = np.empty(len(order), dtype=np.int64)
            rank[order] = np.arange(len(order))
            codes, labels = rank[codes], [labels[i] for i in order]
        inverse = np.empty(2 * len(s), dtype=np.int64)
        inverse[: len(s)] = codes[0::2]
        inverse[len(s):] = codes[1::2]
    src, dst = inverse[: len(s)].astype(np.int64), inverse[len(s):].astype(np.int64)
    loop = _first(src == dst)
    if loop is not None:
        raise Fallback(loop, loop=labels[src[loop]])
    return src, dst, w, labels


def first_duplicate(src, dst, n: int) -> int | None:
    """The first row (in file order) whose link ``src -> dst`` an earlier row gave."""
    import pandas as pd

    return _first(pd.Series(dst * n + src).duplicated(keep="first").to_numpy())


# ---------------------------------------------------------------- binary and sparse formats
def gunzip(data: bytes, where: str, max_bytes: int | None = None) -> bytes:
    """``data`` decompressed, refusing more than ``max_bytes`` of output (a gzip bomb)."""
    import gzip
    import zlib

    try:
        if max_bytes is None:
            return gzip.decompress(data)
        d = zlib.decompressobj(16 + zlib.MAX_WBITS)
        out = d.decompress(data, max_bytes + 1)
        if len(out) > max_bytes or d.unconsumed_tail:
            from ..errors import LimitExceededError

            raise LimitExceededError(f"{where}: decompresses to more than the cap of "
                                     f"{max_bytes} bytes")
        return out + d.flush()
    except (zlib.error, gzip.BadGzipFile, EOFError) as exc:
        raise GraphFormatError(f"{where}: not a valid gzip file ({exc})") from None


def read_mtx(data: bytes, where: str):
    """The matrix of a Matrix Market file (``scipy.io.mmread``), as CSR or dense."""
    import scipy.io
    import scipy.sparse as sp

    try:
        mat = scipy.io.mmread(_io.BytesIO(data))
    except Exception as exc:          # scipy raises ValueError, IndexError, ... by the defect
        raise GraphFormatError(f"{where}: not a valid Matrix Market file "
                               f"({type(exc).__name__}: {str(exc)[:120]})") from None
    if sp.issparse(mat):
        return sp.csr_matrix(mat, dtype=float)
    mat = np.asarray(mat)
    if mat.dtype.kind not in "iuf":
        raise GraphFormatError(f"{where}: a Matrix Market matrix of real numbers is needed, "
                               f"got {mat.dtype}")
    return mat.astype(float)


def read_npz(data: bytes, where: str):
    """The sparse matrix of a ``scipy.sparse.save_npz`` file, read with ``allow_pickle=False``."""
    import scipy.sparse as sp

    try:
        mat = sp.load_npz(_io.BytesIO(data))
    except Exception as exc:          # a zip of the wrong arrays, an object array, a bad zip
        raise GraphFormatError(f"{where}: not a scipy.sparse .npz matrix "
                               f"({type(exc).__name__}: {str(exc)[:120]})") from None
    if mat.dtype.kind not in "iuf":
        raise GraphFormatError(f"{where}: a matrix of real numbers is needed, got {mat.dtype}")
    return sp.csr_matrix(mat, dtype=float)
