"""WSGI entry point: ``gunicorn app.wsgi:server``."""

from .server import create_app

app = create_app()
server = app.server
