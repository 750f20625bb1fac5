"""The Plotly Dash dashboard of etc-consensus (``etc-consensus serve``).

``create_app()`` builds a fresh app; all per-user state lives in the
browser (``dcc.Store``), so any number of gunicorn workers can serve it.
"""

__all__ = ["create_app"]


def create_app(**kwargs):
    """Build the Dash app (see :func:`app.server.create_app`)."""
    from .server import create_app as _create

    return _create(**kwargs)
