"""Schema checks on every callback's inputs, before any work: a message, never a 500.

A callback request is JSON that anyone can forge: ``rule.value=[]``,
``graph-store.data=None``, ``cyto.elements="x"``, ``sweep-steps.value=Infinity``.
:func:`callback` registers a Dash callback exactly like ``app.callback`` but
wraps it:

1. every Input and State value is checked against the schema of its property
   (:func:`check_value`: the types and shapes the page itself sends); a value
   that does not fit is answered with a message naming the control, written
   to the callback's ``message`` output (the others are left as they are:
   the last good state stays);
2. a package error (:class:`~consensus.ConsensusError`) raised inside goes to
   the same message output;
3. anything else is logged with its traceback and answered with a generic
   message (a safety net: ``tests/app/test_fuzz_callbacks.py`` requires that
   it is never reached by its mutations).

Callbacks without a message output answer "no update" (HTTP 204) instead.
Nothing here holds state: the schema tables are read-only mappings.
"""

from __future__ import annotations

import functools
import logging
import math
from numbers import Real
from types import MappingProxyType

from dash import Output, no_update
from dash.exceptions import PreventUpdate

from consensus import ConsensusError
from consensus.limits import check_values

from .. import ids
from .caps import MAX_NODES

__all__ = ["callback", "check_value", "install_heavy_slot", "InputError", "NUMERIC_VALUES",
           "LIST_VALUES", "HEAVY_WAIT_SECONDS"]

logger = logging.getLogger(__name__)


class InputError(ConsensusError):
    """A callback input whose type or shape is not what the page sends."""


#: ``value`` props that hold a number (or the text of one, or nothing yet).
NUMERIC_VALUES = frozenset({
    ids.GAMMA_SLIDER, ids.GAMMA_INPUT, ids.T_END, ids.TOL, ids.X0_SEED, ids.SWEEP_GMIN,
    ids.SWEEP_GMAX, ids.SWEEP_STEPS, ids.SWEEP_RUNS, ids.SWEEP_SEED, ids.EXPORT_WIDTH,
    ids.EXPORT_HEIGHT, ids.EXPORT_SCALE, ids.PLAY_SLIDER, ids.PRESET_N, ids.PRESET_SEED,
    ids.EDGE_WEIGHT, *(v for k, v in ids.DIST_FIELDS.items() if k != "ties"),
})
#: ``value`` props that only ever hold a number (sliders the server drives).
_STRICT_NUMBERS = frozenset({ids.PLAY_SLIDER})
#: ``value`` props that hold a list of choices (checklists).
LIST_VALUES = frozenset({ids.COMPARE_RULES, ids.COMPARE_ORACLE, ids.DRAW_EDGE, ids.PLAY_COLOUR,
                         ids.AGENTS})
#: ``data`` props of stores that hold a list of numbers.
_NUMBER_LIST_DATA = frozenset({ids.X0_STORE})
#: ``data`` props that hold a list of records (tables).
_RECORDS_DATA = frozenset({ids.MATRIX, ids.STATS, ids.COMPARE_TABLE, ids.SWEEP_TABLE})
#: Most choices a checklist or multi-select may send (the agents chooser lists <= 200).
_MAX_CHOICES = 1_000
#: Longest text accepted in any text field or store (the upload has its own cap).
_MAX_TEXT = 10 * 2**20


def _is_number(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)


def _type(v) -> str:
    return "nothing" if v is None else type(v).__name__


def _fail(cid, prop, want, v):
    raise InputError(f"{cid}: {prop} must be {want}, got {_type(v)} {str(v)[:40]!r}")


def _text(cid, prop, v):
    if v is not None and not isinstance(v, str):
        _fail(cid, prop, "text", v)
    if v is not None and len(v) > _MAX_TEXT:
        raise InputError(f"{cid}: {prop} is longer than {_MAX_TEXT} characters")


def _dict(cid, prop, v):
    if v is not None and not isinstance(v, dict):
        _fail(cid, prop, "an object", v)


def _dicts(cid, prop, v):
    if v is not None and not (isinstance(v, list) and all(isinstance(x, dict) for x in v)):
        _fail(cid, prop, "a list of objects", v)


def _count(cid, prop, v):
    if v is not None and not (isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**53):
        _fail(cid, prop, "a click count", v)


def _value(cid, prop, v):
    if v is None:
        return
    if cid in NUMERIC_VALUES:
        if isinstance(v, str) and cid not in _STRICT_NUMBERS:
            return _text(cid, prop, v)
        if not _is_number(v):
            _fail(cid, prop, "a finite number", v)
    elif cid in LIST_VALUES:
        if not (isinstance(v, list) and len(v) <= _MAX_CHOICES
                and all(isinstance(x, str) and len(x) <= 1000 for x in v)):
            _fail(cid, prop, f"a list of at most {_MAX_CHOICES} choices", v)
    elif isinstance(v, str):
        _text(cid, prop, v)
    elif not _is_number(v) and not isinstance(v, bool):
        _fail(cid, prop, "a choice, text or a finite number", v)


def _data(cid, prop, v):
    if cid in _NUMBER_LIST_DATA:
        if v is not None and not (isinstance(v, list) and len(v) <= MAX_NODES
                                  and all(_is_number(x) for x in v)):
            _fail(cid, prop, f"a list of at most {MAX_NODES} finite numbers", v)
        if v is not None:
            # the same range as a typed x(0) (consensus.limits): a forged store of 1e300
            # or 5e-324 would overflow or lose every digit in the engine
            try:
                check_values(v, f"{cid}: {prop}")
            except ConsensusError as exc:
                raise InputError(str(exc)) from None
    elif cid in _RECORDS_DATA:
        _dicts(cid, prop, v)
    elif isinstance(v, str):
        _text(cid, prop, v)
    elif v is not None and not isinstance(v, (dict, list)):
        _fail(cid, prop, "an object", v)


def _bool(cid, prop, v):
    if v is not None and not isinstance(v, bool):
        _fail(cid, prop, "true or false", v)


#: Property name -> its check (``data`` and ``value`` depend on the component too).
_PROPS = MappingProxyType({
    "n_clicks": _count, "n_intervals": _count, "data_timestamp": _count,
    "value": _value, "drag_value": _value, "data": _data, "elements": _dicts, "tapNodeData": _dict,
    "selectedNodeData": _dicts, "selectedEdgeData": _dicts, "figure": _dict,
    "relayoutData": _dict, "contents": _text, "filename": _text, "search": _text, "href": _text,
    "disabled": _bool, "columns": _dicts,
})


def check_value(component_id: str, prop: str, value) -> None:
    """Raise :class:`InputError` if ``value`` is not what the page sends for ``id.prop``."""
    check = _PROPS.get(prop)
    if check is not None:
        check(component_id, prop, value)


def _deps(args):
    outputs = [a for a in args if isinstance(a, Output)]
    inputs = [a for a in args if not isinstance(a, Output)]
    return outputs, inputs


def _flat_inputs(deps):
    out = []
    for d in deps:
        if isinstance(d, (list, tuple)):
            out.extend(_flat_inputs(d))
        else:
            out.append(d)
    return out


#: Seconds a heavy callback waits for its worker's heavy slot before answering "busy".
HEAVY_WAIT_SECONDS = 20.0
#: A request on a graph above this many agents (or links) is heavy: it computes only
#: while holding its worker's heavy slot. Smaller graphs (the paper's examples, the
#: presets) never wait behind one: their runs take milliseconds.
HEAVY_AGENTS = 60
HEAVY_LINKS = 600
_HEAVY_KEY = "etc_consensus_heavy_slot"


#: Heavy callbacks that may wait for a worker's heavy slot; more get "busy" at once, so that
#: waiting requests never take the threads light requests and ``/health`` need.
HEAVY_WAITERS = 1


def install_heavy_slot(server, slots: int = 1, waiters: int = HEAVY_WAITERS) -> None:
    """Give a Flask server its per-process semaphores of heavy callbacks (``create_app``).

    With several threads per gunicorn worker, at most ``slots`` heavy callbacks
    (simulate, compare, exports on graphs above :data:`HEAVY_AGENTS` agents)
    compute at once in one process and at most ``waiters`` more wait for a
    slot; beyond that a heavy request is answered "busy" at once. The other
    threads stay free for light requests and ``/health`` (with 4 threads and
    every attacker on one worker, a waiting queue without bound took them all:
    ``/health`` stalled 3-6 s in the load test).
    """
    import threading

    server.extensions[_HEAVY_KEY] = (threading.BoundedSemaphore(slots),
                                     threading.BoundedSemaphore(waiters))


class _heavy_slot:
    """Hold the current server's heavy slot (a no-op outside a request, e.g. in tests)."""

    def __enter__(self):
        import flask

        self.sem = None
        pair = flask.current_app.extensions.get(_HEAVY_KEY) if flask.has_app_context() else None
        if pair is None:
            return self
        sem, waiting = pair
        if not sem.acquire(blocking=False):
            if not waiting.acquire(blocking=False):
                raise InputError("server: busy with other heavy requests; try again in a moment")
            try:
                if not sem.acquire(timeout=HEAVY_WAIT_SECONDS):
                    raise InputError(f"server: busy with other heavy requests for "
                                     f"{HEAVY_WAIT_SECONDS:g} s; try again in a moment")
            finally:
                waiting.release()
        self.sem = sem
        return self

    def __exit__(self, *exc):
        if self.sem is not None:
            self.sem.release()
        return False


def _is_heavy(keys, values) -> bool:
    """Whether a request's graph store holds a graph above :data:`HEAVY_AGENTS`/``LINKS``."""
    import json

    for (cid, prop), v in zip(keys, values):
        if (cid, prop) == (ids.GRAPH_STORE, "data") and isinstance(v, dict) \
                and isinstance(v.get("json"), str):
            try:
                data = json.loads(v["json"])
            except ValueError:
                return False                  # refused later, cheaply
            if not isinstance(data, dict):
                return False
            nodes, links = data.get("nodes"), data.get("links", data.get("edges"))
            return (isinstance(nodes, list) and len(nodes) > HEAVY_AGENTS) or \
                (isinstance(links, list) and len(links) > HEAVY_LINKS)
    return False


def callback(app, *args, message: tuple[str, str] | None = None, heavy: bool = False, **kwargs):
    """``app.callback(*args, **kwargs)`` with its inputs schema-checked (module docstring).

    Parameters
    ----------
    app : dash.Dash
    *args
        Outputs, Inputs and States, as for ``app.callback``.
    message : (component id, property), optional
        The output that shows a refusal; without one a refusal is "no update".
    heavy : bool
        On a graph above :data:`HEAVY_AGENTS` agents or :data:`HEAVY_LINKS` links, compute
        only while holding the worker's heavy slot (:func:`install_heavy_slot`).
    **kwargs
        As for ``app.callback`` (``background=True`` jobs get ``set_progress`` first).
    """
    outputs, deps = _deps(args)
    deps = [d for d in _flat_inputs(deps) if hasattr(d, "component_property")]
    keys = [(str(d.component_id), d.component_property) for d in deps]
    n_out = len(outputs)
    slot = None
    if message is not None:
        slot = next(i for i, o in enumerate(outputs)
                    if (str(o.component_id), o.component_property) == tuple(message))
    background = bool(kwargs.get("background"))

    def answer(text):
        if slot is None:
            raise PreventUpdate
        from ..messages import error

        if n_out == 1:
            return error(text)
        out = [no_update] * n_out
        out[slot] = error(text)
        return tuple(out)

    def decorate(fn):
        @functools.wraps(fn)
        def guarded(*values):
            user = values[1:] if background else values
            try:
                for (cid, prop), v in zip(keys, user):
                    check_value(cid, prop, v)
                if heavy and _is_heavy(keys, user):
                    with _heavy_slot():
                        return fn(*values)
                return fn(*values)
            except PreventUpdate:
                raise
            except ConsensusError as exc:
                from ..messages import describe

                return answer(describe(exc))
            except Exception as exc:  # noqa: BLE001 -- the safety net: never a 500
                logger.exception("callback %s failed on unexpected input", fn.__name__)
                return answer(f"{fn.__name__}: could not handle this request "
                              f"({type(exc).__name__}); nothing was changed")

        return app.callback(*args, **kwargs)(guarded)

    return decorate
