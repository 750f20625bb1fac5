"""The finite range of numbers the package accepts, and bounded JSON parsing.

Every weight, initial value and JSON number that reaches the package is
checked against one documented range, so that every quantity computed from
it (Laplacian products, quadratic forms such as ``e^T L^T L e``, the norms
and eigenvalues of the diagnostics) stays finite and normal in float64:

* a **link weight** is 0 (no link) or lies in ``[WEIGHT_MIN, WEIGHT_MAX]`` =
  ``[1e-60, 1e60]``;
* an **initial value** ``x_i(0)`` is 0 or has ``|x_i(0)|`` in
  ``[VALUE_MIN, VALUE_MAX]`` = ``[1e-60, 1e60]``;
* an **integer in JSON** has at most :data:`JSON_MAX_DIGITS` digits, and
  every JSON float is finite (``NaN``/``Infinity`` and ``1e400`` are refused).

Why these bounds: with at most ``m = 2^31`` agents
(:data:`consensus.network.graph.MAX_AGENTS`), ``|L x|`` is at most
``m * WEIGHT_MAX * VALUE_MAX * 2 < 5e129`` and a quadratic form ``x^T L^T L x``
at most ``m * (5e129)**2 < 6e268``, below the float64 maximum (1.8e308); at the small end ``(1e-60)**4 = 1e-240`` is still
a normal number (subnormals such as ``5e-324`` lose all precision).

>>> check_weights([0.0, 1.0, 2.5], "w")
>>> check_weights([1e308], "w")
Traceback (most recent call last):
...
consensus.errors.GraphError: w: 1e+308 is outside the accepted range of weights [1e-60, 1e+60] (or 0)
>>> loads_bounded('{"n": 3}', "scenario")
{'n': 3}
"""

from __future__ import annotations

import json
import math

import numpy as np

from .errors import GraphError, GraphFormatError, ParameterError

__all__ = ["WEIGHT_MIN", "WEIGHT_MAX", "VALUE_MIN", "VALUE_MAX", "JSON_MAX_DIGITS",
           "check_weights", "check_values", "loads_bounded"]

WEIGHT_MIN = 1e-60
WEIGHT_MAX = 1e60
VALUE_MIN = 1e-60
VALUE_MAX = 1e60
#: Longest integer literal accepted in JSON (Python's own int() limit is 4,300).
JSON_MAX_DIGITS = 300


def _first_outside(values, lo, hi):
    """Index of the first value that is neither 0 nor of magnitude in [lo, hi], or None."""
    a = np.abs(np.asarray(values, dtype=float).ravel())
    bad = (a != 0) & ~((a >= lo) & (a <= hi))
    hit = np.flatnonzero(bad)
    return int(hit[0]) if len(hit) else None


def check_weights(values, what: str, where=None) -> None:
    """Refuse link weights outside ``[WEIGHT_MIN, WEIGHT_MAX]`` (0 is allowed).

    Parameters
    ----------
    values : array_like
        The weights (any shape; zeros mean "no link").
    what : str
        Names the field in the message.
    where : callable, optional
        ``where(k)`` -> a text naming the position of flat index ``k``
        (e.g. ``"entry (2, 3)"``); the message names the value only otherwise.

    Raises
    ------
    GraphError
        Naming the field, the position and the accepted range.
    """
    k = _first_outside(values, WEIGHT_MIN, WEIGHT_MAX)
    if k is not None:
        v = float(np.asarray(values, dtype=float).ravel()[k])
        pos = f" {where(k)}" if where is not None else ""
        raise GraphError(f"{what}{pos}: {v:g} is outside the accepted range of weights "
                         f"[{WEIGHT_MIN:g}, {WEIGHT_MAX:g}] (or 0)")


def check_values(values, what: str = "x0") -> None:
    """Refuse initial values with ``|x|`` outside ``[VALUE_MIN, VALUE_MAX]`` (0 is allowed).

    Raises
    ------
    ParameterError
        Naming the field and the (1-based) position.
    """
    try:
        arr = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: values must be numbers") from None
    nonfinite = np.flatnonzero(~np.isfinite(arr))
    if len(nonfinite):
        k = int(nonfinite[0])
        raise ParameterError(f"{what}: value {k + 1} is not finite ({arr[k]})")
    k = _first_outside(arr, VALUE_MIN, VALUE_MAX)
    if k is not None:
        raise ParameterError(f"{what}: value {k + 1} ({arr[k]:g}) is outside the accepted range: "
                             f"|x| in [{VALUE_MIN:g}, {VALUE_MAX:g}], or 0")


def loads_bounded(text, where: str, error=GraphFormatError):
    """``json.loads`` that refuses huge integers, non-finite numbers and ``NaN``/``Infinity``.

    Raises ``error`` (a :class:`~consensus.errors.ConsensusError` class) naming
    ``where``; a syntax error is reported with its line and column.
    """
    def parse_int(s):
        if len(s.lstrip("-")) > JSON_MAX_DIGITS:
            raise error(f"{where}: an integer of {len(s.lstrip('-'))} digits is beyond the "
                        f"cap of {JSON_MAX_DIGITS} digits")
        return int(s)

    def parse_float(s):
        v = float(s)
        if not math.isfinite(v):
            raise error(f"{where}: the number {s[:40]} is not a finite float64")
        return v

    def parse_constant(s):
        raise error(f"{where}: {s} is not a number JSON allows")

    try:
        return json.loads(text, parse_int=parse_int, parse_float=parse_float,
                          parse_constant=parse_constant)
    except RecursionError:
        raise error(f"{where}: JSON nesting is too deep") from None
    except json.JSONDecodeError as exc:
        raise error(f"{where}: invalid JSON at line {exc.lineno}, column {exc.colno}: "
                    f"{exc.msg}") from None
    except ValueError as exc:       # e.g. a bytes/str decoding issue
        if isinstance(exc, error):
            raise
        raise error(f"{where}: invalid JSON ({exc})") from None
