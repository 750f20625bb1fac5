"""Graph files: upload (every format the package reads) and download."""

from __future__ import annotations

import base64
import binascii
from types import MappingProxyType

from dash import Input, Output, State, dcc, no_update

from consensus import ConsensusError, ParameterError
from consensus.readwrite.io import dumps_graph, load_graph

from .. import ids
from ..compute import check_size
from ..messages import error, ok
from ..state import graph_from_store, graph_to_store
from ..validation import callback

__all__ = ["register", "decode_upload", "EXTENSIONS"]

EXTENSIONS = MappingProxyType({"csv": "csv", "edgelist": "csv", "graphml": "graphml",
                               "gml": "gml", "json": "json"})


def decode_upload(contents: str, filename: str | None):
    """A Graph from a ``dcc.Upload`` data URL (raises ``ConsensusError``)."""
    from consensus import GraphFormatError

    try:
        _, b64 = contents.split(",", 1)
        raw = base64.b64decode(b64, validate=False)
    except (ValueError, binascii.Error):
        raise GraphFormatError(f"{filename or 'upload'}: could not decode the upload") from None
    g = check_size(load_graph(raw, filename=filename))   # the dashboard's node/edge cap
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
        if fmt not in EXTENSIONS:
            raise ParameterError(f"download format: choose one of {', '.join(EXTENSIONS)}")
        g = graph_from_store(store)
        name = (g.name or "graph") + ("-edges" if fmt == "edgelist" else "")
        return dcc.send_string(dumps_graph(g, fmt), f"{name}.{EXTENSIONS.get(fmt, fmt)}")
