"""Helpers to call the dashboard's callbacks directly, without a browser."""

from __future__ import annotations

from contextvars import copy_context

import pytest


@pytest.fixture(scope="module")
def dash_app():
    from app import create_app

    return create_app()


@pytest.fixture
def call(dash_app):
    """``call(output_substring, trigger_prop_id, *args)`` runs the raw callback."""
    from dash._callback_context import context_value
    from dash._utils import AttributeDict

    def run(output_key: str, trigger: str, *args):
        matches = [k for k in dash_app.callback_map if output_key in k]
        assert matches, f"no callback writes {output_key}"
        fn = dash_app.callback_map[matches[0]]["callback"].__wrapped__

        def inner():
            context_value.set(AttributeDict(triggered_inputs=[{"prop_id": trigger, "value": None}]))
            return fn(*args)

        return copy_context().run(inner)

    return run
