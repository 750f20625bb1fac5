"""Graph files: upload (every format the package reads) and download."""

from __future__ import annotations

import base64
import binascii
from types import MappingProxyType

from dash import Input, Output, State, dcc, no_update

from consensus import ConsensusError, ParameterError
from consensus.readwrite.io import dumps_graph

from .. import ids
from ..limits.caps import load_untrusted
from ..messages import error, ok
from ..state import graph_from_store, graph_to_store
from ..limits.validation import callback

__all__ = ["register", "decode_upload", "download_name", "EXTENSIONS", "SUFFIXES"]

EXTENSIONS = MappingProxyType({"csv": "csv", "edgelist": "csv", "graphml": "graphml",
                               "gml": "gml", "json": "json"})
#: What each format adds to the file name, so that no two formats share one (both CSV
#: flavours end in .csv: the upload tells them apart by the edge list's header line).
SUFFIXES = MappingProxyType({"csv": "-adjacency", "edgelist": "-edgelist", "graphml": "",
                             "gml": "", "json": ""})


def download_name(graph_name: str | None, fmt: str) -> str:
    """The file name of the graph downloaded as ``fmt``: distinct per format, safe characters.

    The graph's name may come from an uploaded file, so only letters, digits, ``-``
    and ``_`` are kept (at most 60), with ``graph`` when nothing is left.
    """
    import re

    if fmt not in EXTENSIONS:
        raise ParameterError(f"download format: choose one of {', '.join(EXTENSIONS)}")
    stem = re.sub(r"[^A-Za-z0-9_-]+", "-", str(graph_name or "")).strip("-")[:60] or "graph"
    return f"{stem}{SUFFIXES[fmt]}.{EXTENSIONS[fmt]}"


def decode_upload(contents: str, filename: str | None):
    """A Graph from a ``dcc.Upload`` data URL (raises ``ConsensusError``)."""
    from consensus import GraphFormatError

    try:
        _, b64 = contents.split(",", 1)
        raw = base64.b64decode(b64, validate=False)
    except (ValueError, binascii.Error):
        raise GraphFormatError(f"{filename or 'upload'}: could not decode the upload") from None
    g = load_untrusted(raw, filename=filename)   # the dashboard's byte, node and edge caps
    stem = (filename or "uploaded").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    return g.with_(name=g.name or stem)


def register(app) -> None:
    @callback(
        app,
        Output(ids.GRAPH_STORE, "data", allow_duplicate=True),
        Output(ids.UPLOAD_MSG, "children"),
        Input(ids.UPLOAD, "contents"),
        State(ids.UPLOAD, "filename"),
        prevent_initial_call=True,
        message=(ids.UPLOAD_MSG, "children"),
    )
    def upload(contents, filename):
        if not contents:
            return no_update, no_update
        try:
            g = decode_upload(contents, filename)
        except ConsensusError as exc:
            return no_update, error(exc)
        return graph_to_store(g), ok(f"loaded {filename}: {g.n_agents} agents, {g.n_edges} links")

    @callback(
        app,
        Output(ids.DOWNLOAD, "data"),
        Input(ids.DOWNLOAD_BTN, "n_clicks"),
        State(ids.GRAPH_STORE, "data"),
        State(ids.DOWNLOAD_FMT, "value"),
        prevent_initial_call=True,
    )
    def download(_n, store, fmt):
        download_name("", fmt)              # refuses an unknown format before any work
        g = graph_from_store(store)
        return dcc.send_string(dumps_graph(g, fmt), download_name(g.name, fmt))
