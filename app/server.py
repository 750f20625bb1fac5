"""Create and run the Dash app (``etc-consensus serve``).

Everything is served locally (``serve_locally=True``, no external scripts or
stylesheets, MathJax from dash's own bundle): the dashboard works offline.
"""

from __future__ import annotations

from pathlib import Path

import dash

__all__ = ["create_app", "run", "ASSETS"]

#: The repository's top-level ``assets/`` folder (CSS).
ASSETS = Path(__file__).resolve().parent.parent / "assets"


def create_app(**kwargs) -> dash.Dash:
    """A new, fully wired Dash app; each call is independent (no shared state)."""
    from .callbacks import register_all
    from .layout import build_layout

    app = dash.Dash(
        __name__, title="Event-triggered consensus", serve_locally=True,
        assets_folder=str(ASSETS), external_stylesheets=[], external_scripts=[],
        suppress_callback_exceptions=False, update_title=None, **kwargs,
    )
    app.layout = build_layout
    register_all(app)
    return app


def run(host: str = "127.0.0.1", port: int = 8050, debug: bool = False) -> None:
    """Serve the dashboard (debug off unless asked)."""
    app = create_app()
    app.run(host=host, port=port, debug=bool(debug))
