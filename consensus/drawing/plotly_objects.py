"""Plotly figures and traces built without plotly's per-property validation.

``plotly.graph_objects`` checks and copies every property it is given, trace by trace
and key by key. For the dashboard's three Simulate figures that was most of a γ
change's server time: on Example 1, building them took 58 ms of 73 ms for one run
(PERFORMANCE.md §5). The properties here are fixed names in our own code, never a
user's, so validation at run time can only repeat what the tests check once:
``tests/drawing/test_plotly_objects.py`` rebuilds every kind of figure through
plotly's validating constructor (:func:`validated`) and asserts the same JSON.

The objects are ordinary :class:`plotly.graph_objects.Figure` / ``Scatter`` /
``Bar`` instances: ``write_image``, ``to_json``, ``update_layout`` and the rest work
as usual (later updates of such a figure are not validated either). Arrays are kept
by reference, not copied: build a figure from arrays that are not changed afterwards.

>>> import numpy as np
>>> fig = figure(data=[scatter(x=np.arange(3.0), y=[1, 4, 9], mode="lines")], title_text="t")
>>> validated(fig).to_plotly_json() == fig.to_plotly_json()
True
"""

from __future__ import annotations

import plotly.graph_objects as go

__all__ = ["figure", "scatter", "bar", "trace_from_json", "validated"]


def figure(data=None, **layout) -> go.Figure:
    """A :class:`go.Figure` with ``data`` (traces) and ``layout`` keys, not validated."""
    return go.Figure(data=data, layout=layout or None, _validate=False)


def scatter(**props) -> go.Scatter:
    """A :class:`go.Scatter` trace with ``props``, not validated."""
    return go.Scatter(_validate=False, **props)


def bar(**props) -> go.Bar:
    """A :class:`go.Bar` trace with ``props``, not validated."""
    return go.Bar(_validate=False, **props)


#: The trace classes :func:`trace_from_json` builds without validation.
_TRACES = {"scatter": go.Scatter, "bar": go.Bar, "histogram": go.Histogram}


def trace_from_json(props: dict):
    """A trace from its plotly JSON (``props["type"]`` one of :data:`_TRACES`), not
    validated; any other type goes through plotly's validating constructor.

    >>> trace_from_json({"type": "bar", "x": [1, 2], "y": [3, 4]}).to_plotly_json()["type"]
    'bar'
    """
    props = dict(props)
    kind = props.pop("type", "scatter")
    if kind in _TRACES:
        return _TRACES[kind](_validate=False, **props)
    return go.Figure(data=[{"type": kind, **props}]).data[0]


def validated(fig) -> go.Figure:
    """``fig`` rebuilt by plotly's validating constructor: raises on any invalid property."""
    return go.Figure(fig.to_plotly_json() if hasattr(fig, "to_plotly_json") else fig)
