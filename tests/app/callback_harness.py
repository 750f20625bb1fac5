"""Fixtures for calling the dashboard's raw callbacks without a browser.

A module, not a conftest.py: a second conftest.py clashes with
tests/browser/conftest.py under --doctest-modules (import file mismatch). Test
modules import the fixtures: ``from callback_harness import call, dash_app``.
"""

from __future__ import annotations

from contextvars import copy_context

import pytest


@pytest.fixture(scope="module")
def dash_app():
    """A fresh app per test module (no state is shared between apps)."""
    from app import create_app

    return create_app()


@pytest.fixture
def call(dash_app):
    """``call(output_substring, trigger_prop_id, *args)`` runs the raw callback whose
    outputs contain ``output_substring`` (where several do, the one whose first output it
    is), with ``trigger_prop_id`` as what fired it."""
    from dash._callback_context import context_value
    from dash._utils import AttributeDict

    def first_output(key: str) -> str:
        return key.strip(".").split("...")[0].split("@")[0]

    def run(output_key: str, trigger: str, *args):
        matches = [k for k in dash_app.callback_map if output_key in k]
        if len(matches) > 1:        # e.g. fig-traj.figure: the simulation, not a Patch writer
            matches = [k for k in matches if first_output(k) == output_key]
        assert len(matches) == 1, f"{output_key}: {matches}"
        fn = dash_app.callback_map[matches[0]]["callback"].__wrapped__

        def inner():
            context_value.set(AttributeDict(triggered_inputs=[{"prop_id": trigger, "value": None}]))
            return fn(*args)

        return copy_context().run(inner)

    return run


def sent_figure(fig):
    """A figure as the dashboard sends it (plotly JSON, arrays as base64 typed arrays),
    back as a :class:`plotly.graph_objects.Figure` whose arrays are numpy arrays again,
    so that a test reads ``fig.data[0].x`` as the browser's plotly.js does."""
    import base64

    import numpy as np
    import plotly.graph_objects as go

    def decode(v):
        if isinstance(v, dict) and set(v) >= {"dtype", "bdata"}:
            a = np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"])
            shape = v.get("shape")
            if shape:
                a = a.reshape([int(s) for s in str(shape).split(",")])
            return a
        if isinstance(v, dict):
            return {k: decode(x) for k, x in v.items()}
        if isinstance(v, list):
            return [decode(x) for x in v]
        return v

    if isinstance(fig, go.Figure):
        return fig
    return go.Figure(decode(fig))
