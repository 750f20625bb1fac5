"""Create and run the Dash app (``etc-consensus serve``).

Everything is served locally (``serve_locally=True``, no external scripts or
stylesheets, MathJax from dash's own bundle): the dashboard works offline.

Safe defaults (docs/RELIABILITY.md): debug off, bind 127.0.0.1 unless told
otherwise, a request-size cap (``MAX_CONTENT_LENGTH``) whose refusal is shown
beside the upload control, a ``/health`` route for the container's
HEALTHCHECK, and security headers on every response -- including a
Content-Security-Policy the page really satisfies (checked in headless
Chromium by tests/browser/test_security.py).
"""

from __future__ import annotations

import json
import os

import dash


from .bundled import bundled
from .limits.caps import MAX_UPLOAD_BYTES  # the upload's cap (5 MB), the dashboard's own

__all__ = ["create_app", "run", "check_listen_address", "ASSETS", "HEALTH_PATH", "MAX_UPLOAD_BYTES", "MAX_REQUEST_BYTES",
           "content_security_policy", "security_headers", "too_large_text"]

#: The dashboard's ``assets/`` (CSS and scripts): inside the installed package (a wheel),
#: else the checkout's top-level folder (:func:`app.bundled.bundled`).
ASSETS = bundled("assets")

#: The route the container's HEALTHCHECK polls.
HEALTH_PATH = "/health"

#: Flask's ``MAX_CONTENT_LENGTH``: a 5 MB file travels base64-encoded (4/3) inside
#: a JSON callback body, plus a little room for the rest of the request.
MAX_REQUEST_BYTES = (MAX_UPLOAD_BYTES * 4) // 3 + 256 * 1024


def content_security_policy(script_hashes=()) -> str:
    """The CSP header value.

    Scripts only from the app itself plus the hashes of Dash's inline
    renderer bootstrap (no ``'unsafe-inline'`` and no ``'unsafe-eval'`` for
    scripts). Plotly, cytoscape and MathJax set inline styles, so styles
    allow ``'unsafe-inline'``; images/fonts may be ``data:`` URIs (plotly's
    modebar, MathJax). No framing by other sites (``frame-ancestors 'none'``).
    """
    directives = {
        "default-src": ["'self'"],
        "script-src": ["'self'", *script_hashes],
        "style-src": ["'self'", "'unsafe-inline'"],
        "img-src": ["'self'", "data:", "blob:"],
        "font-src": ["'self'", "data:"],
        "connect-src": ["'self'"],
        "worker-src": ["'self'", "blob:"],
        "object-src": ["'none'"],
        "base-uri": ["'self'"],
        "form-action": ["'self'"],
        "frame-ancestors": ["'none'"],
    }
    return "; ".join(f"{k} {' '.join(v)}" for k, v in directives.items())


def security_headers(csp: str) -> tuple[tuple[str, str], ...]:
    """The headers added to every response (immutable)."""
    return (
        ("Content-Security-Policy", csp),
        ("X-Content-Type-Options", "nosniff"),
        ("X-Frame-Options", "DENY"),
        ("Referrer-Policy", "no-referrer"),
        ("Cross-Origin-Opener-Policy", "same-origin"),
        ("Permissions-Policy", "camera=(), microphone=(), geolocation=()"),
    )


#: A refused body up to this size is read and discarded before answering, so the
#: browser (which sends the whole body before reading) gets the answer instead of
#: a connection reset; larger ones are simply cut off.
DRAIN_BYTES = 32 * 2**20


def _drain(environ, limit: int = DRAIN_BYTES) -> bytes:
    """Read and discard a refused request body of known length (at most ``limit`` bytes).

    Returns its first 64 KiB (enough to see which callback it was for), or b"".
    """
    try:
        n = int(environ.get("CONTENT_LENGTH") or 0)
    except ValueError:
        return b""
    if not 0 < n <= limit:
        return b""
    stream = environ.get("wsgi.input")
    head = b""
    while stream is not None and n > 0:
        chunk = stream.read(min(n, 1 << 16))
        if not chunk:
            break
        if not head:
            head = chunk
        n -= len(chunk)
    return head


def _is_upload(head: bytes) -> bool:
    """Whether a callback body's head is the graph upload's (its output or its input id)."""
    import re

    from . import ids

    return ids.UPLOAD_MSG.encode() in head or \
        re.search(rb'"id"\s*:\s*"' + re.escape(ids.UPLOAD.encode()) + rb'"', head) is not None


def _too_large_response():
    """What a refused (413) callback request gets: the message beside the upload.

    The upload's callback (its body names its outputs first) gets a regular
    Dash response updating the upload message (the graph store is left alone:
    the last good graph is kept). Anything else gets a plain 413.
    """
    import flask

    from . import ids

    limit = f"{MAX_UPLOAD_BYTES / 2**20:g} MB"
    head = _drain(flask.request.environ)
    # only the upload's own request gets the upload message (a large store posted back by
    # another callback once produced a false "upload larger than 5 MB"); Dash puts the
    # output spec and the input ids before the values, so they are in the body's head
    if flask.request.path.endswith("_dash-update-component") and _is_upload(head):
        text = f"upload: the file is larger than the server's limit of {limit}"
        span = {"type": "Span", "namespace": "dash_html_components",
                "props": {"children": text, "className": "msg msg-error", "title": text}}
        body = {"multi": True, "response": {ids.UPLOAD_MSG: {"children": span}}}
        return flask.Response(json.dumps(body), status=200, mimetype="application/json")
    return flask.Response(too_large_text(flask.request.environ), status=413, mimetype="text/plain")


def too_large_text(environ) -> str:
    """The honest answer to an oversized request that is not the graph upload: its size and
    the server's request limit (not the upload's file limit: nothing was uploaded)."""
    try:
        size = f"of {int(environ.get('CONTENT_LENGTH') or 0) / 2**20:.1f} MB "
    except ValueError:
        size = ""
    return (f"request {size}is larger than the server's request limit of "
            f"{MAX_REQUEST_BYTES / 2**20:.1f} MB; no answer of the dashboard posts that much back, "
            f"so this is a bug worth reporting\n")


def _cap_response(response):
    """The backstop on answer size: a callback answer beyond ``app.limits.response_budget.RESPONSE_BYTES``
    becomes "no update" (204) and is logged. The budgets of app/limits/response_budget.py keep every
    answer far below it; this only catches what they missed."""
    import flask

    from .limits.response_budget import RESPONSE_BYTES

    size = response.content_length
    if (size is not None and size > RESPONSE_BYTES
            and flask.request.path.endswith("_dash-update-component")):
        import logging

        logging.getLogger(__name__).warning(
            "callback answer of %d bytes replaced by 'no update' (cap %d)", size, RESPONSE_BYTES)
        return flask.Response(status=204)
    return response


def _harden(app: dash.Dash) -> None:
    """Limits, the health route and the security headers on ``app.server``."""
    import flask

    from .limits import request_body
    from .limits.validation import install_heavy_slot

    server = app.server
    server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES
    request_body.install(app, MAX_REQUEST_BYTES)   # malformed callback bodies: a 4xx, one log line
    install_heavy_slot(server)          # one heavy callback at a time per process
    headers = security_headers(content_security_policy(app.csp_hashes()))

    @server.route(HEALTH_PATH)
    def health():
        return flask.jsonify(status="ok")

    @server.errorhandler(413)
    def too_large(_exc):
        return _too_large_response()

    @server.after_request
    def add_headers(response):
        response = _cap_response(response)
        for key, value in headers:
            response.headers.setdefault(key, value)
        return response


def create_app(**kwargs) -> dash.Dash:
    """A new, fully wired Dash app; each call is independent (no shared state)."""
    from .jobs.background import manager, warm_on_first_request
    from .callbacks import register_all
    from .layout import build_layout
    from .memory import configure_allocator, trim_after_requests

    configure_allocator()       # before gunicorn forks its workers: memory that comes back

    kwargs.setdefault("background_callback_manager", manager())
    # compress=True: flask-compress answers every client that asks (Accept-Encoding) with
    # br/gzip; the first load shrinks from ~10 MB to ~3 MB (docs/PERFORMANCE.md, section 10)
    kwargs.setdefault("compress", True)
    app = dash.Dash(
        __name__, title="Event-triggered consensus", serve_locally=True,
        assets_folder=str(ASSETS), external_stylesheets=[], external_scripts=[],
        suppress_callback_exceptions=False, update_title=None, **kwargs,
    )
    app.layout = build_layout
    register_all(app)
    _harden(app)
    warm_on_first_request(app.server)
    trim_after_requests(app.server)
    warm_event_loop_on_first_request(app.server)
    import_before_serving()
    return app


def warm_event_loop_on_first_request(server) -> None:
    """Compile (or load from numba's cache) the compiled event loop in a background thread,
    once per web process, at its first request (issue 23).

    Until it is ready the engine's ``"auto"`` loop is the numpy one, so no request waits
    for the compiler (:func:`consensus.centralised.compiled.warm_in_background`). Per
    process and not in :func:`create_app`, for the reason :func:`warm_on_first_request`
    gives: under ``gunicorn --preload`` a thread started in the master does not survive
    the fork into the workers.
    """
    from flask import request

    from .preload import is_warm_up

    warmed: set[int] = set()

    @server.before_request
    def _warm_event_loop_once():
        pid = os.getpid()
        if pid not in warmed and not is_warm_up(request):   # the master loads it itself
            warmed.add(pid)
            from consensus.centralised.compiled import warm_in_background

            warm_in_background()


#: Modules plotly's JSON encoder looks up in ``sys.modules`` without importing them
#: (``get_module(name, should_load=False)`` in ``plotly/io/_json.py``).
PLOTLY_PEEKS = ("numpy", "pandas", "PIL.Image")


def import_before_serving() -> None:
    """Finish every import that plotly's encoder peeks at, before any request thread runs.

    Plotly answers each callback through ``to_json_plotly``, which takes ``PIL.Image``
    (and numpy, pandas) straight from ``sys.modules``. A module sits there from the start
    of its import, half built, so while one request thread imports Pillow (our byte
    budget's ``plotly.utils``, or the GIF export) another thread's encoder met a
    partially initialised ``PIL.Image`` and the callback failed with an AttributeError
    (CI, stop 15: the gunicorn smoke load and the playback test). Importing them here, in
    the one thread that builds the app, closes that window. A module that is not
    installed is simply skipped: plotly then finds nothing, as it should.
    """
    import importlib

    import plotly.utils  # noqa: F401  (imports Pillow itself when present)

    for name in PLOTLY_PEEKS:
        try:
            importlib.import_module(name)
        except ImportError:
            pass


def check_listen_address(host, port) -> None:
    """Refuse, with one :class:`~consensus.ParameterError` line, an address we cannot serve on.

    The port must be a whole number from 1 to 65535, the host must resolve, and
    the address must be free (checked by binding it once, then letting it go).
    """
    import socket

    from consensus import ParameterError

    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ParameterError(f"--port: must be a whole number from 1 to 65535, got {port!r}")
    try:
        infos = socket.getaddrinfo(str(host), port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError, ValueError) as exc:
        raise ParameterError(f"--host: cannot use {host!r} ({exc})") from None
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as sock:
        try:
            sock.bind(addr)
        except OSError as exc:
            raise ParameterError(f"--port: cannot listen on {host}:{port} "
                                 f"({exc.strerror or exc}; is another server using it?)") from None


def run(host: str = "127.0.0.1", port: int = 8050, debug: bool = False) -> None:
    """Serve the dashboard (debug off unless asked)."""
    check_listen_address(host, port)
    app = create_app()
    app.run(host=host, port=port, debug=bool(debug))
