"""The noise twin's jitter factors ``1 + h w``, ``w ~ U[-1, 1]``, as a stream (issue 24).

The noise twin of :func:`consensus.centralised.simulate.roundoff_amplification`
multiplies every entry of its state by a factor after every step: step ``j`` of an
``m``-agent run takes row ``j`` of

    ``1 + h * numpy.random.default_rng(seed).uniform(-1, 1, size=(n, m))``.

numpy's ``uniform`` draws one double per entry, in order, so the rows do not depend on
how the run is cut into chunks (``tests/centralised/test_jitter.py``). That lets a
:class:`JitterStream` serve the first :data:`CACHED_ROWS` rows of a small graph from a
block drawn once per ``(h, seed, m)`` (and kept as Python lists for the plain-Python
kernel), and continue with the generator beyond it: the same factors, without a new
generator, its draws and their conversion on every call (docs/PERFORMANCE.md section 12).
A stream built on a caller's ``numpy.random.Generator`` simply draws from it.
"""

from __future__ import annotations

import functools
import numbers

import numpy as np

__all__ = ["JitterStream", "CACHED_ROWS", "CACHED_AGENTS"]

#: Rows (steps) of a seed's stream kept per ``(h, seed, m)``: more than the paper's
#: examples take under any rule of Tables 4-5 at t_end 50 (166 at most, Example 2, thm4).
CACHED_ROWS = 2048

#: Largest graph whose stream is cached (the plain-Python kernel's graphs and a little
#: more: at most 2048 x 64 doubles, 1 MB, per entry).
CACHED_AGENTS = 64


@functools.lru_cache(maxsize=8)
def _block(h: float, seed: int, m: int):
    """The first :data:`CACHED_ROWS` rows of seed ``seed``'s factors (read-only), the
    generator's state after them, and the same rows as lists (built on first use)."""
    rng = np.random.default_rng(seed)
    J = 1.0 + h * rng.uniform(-1.0, 1.0, size=(CACHED_ROWS, m))
    J.setflags(write=False)
    return J, rng.bit_generator.state, {}


class JitterStream:
    """The factors of one noise twin, row after row (see the module docstring).

    Parameters
    ----------
    h : float
        The relative jitter.
    source : int or numpy.random.Generator
        A seed (its stream is cached for graphs of at most :data:`CACHED_AGENTS`
        agents) or a generator to draw from.
    m : int
        Agents (entries per row).
    """

    __slots__ = ("h", "m", "_rng", "_pos", "_seed")

    def __init__(self, h: float, source, m: int):
        self.h, self.m, self._pos = float(h), int(m), 0
        cached = isinstance(source, numbers.Integral) and not isinstance(source, bool) \
            and 0 < self.m <= CACHED_AGENTS
        self._seed = int(source) if cached else None
        if isinstance(source, np.random.Generator):
            self._rng = source
        elif self._seed is None:
            self._rng = np.random.default_rng(source)
        else:
            self._rng = None      # the cached block first, then a generator (lazily)

    def rows(self, b: int, floats: bool):
        """The next ``b`` rows: a ``(b, m)`` float64 array, or a list of ``b`` lists of
        Python floats (``floats``, the plain-Python kernel's form)."""
        b = int(b)
        parts = []
        if self._seed is not None and self._pos < CACHED_ROWS:
            J, _, lists = _block(self.h, self._seed, self.m)
            k = min(b, CACHED_ROWS - self._pos)
            if floats:
                rows = lists.get("rows")
                if rows is None:
                    rows = lists.setdefault("rows", J.tolist())
                parts.append(rows[self._pos:self._pos + k])
            else:
                parts.append(J[self._pos:self._pos + k])
            self._pos += k
            b -= k
        if b and self._rng is None:   # past the cached rows: the generator after them
            self._rng = np.random.Generator(np.random.PCG64())
            self._rng.bit_generator.state = _block(self.h, self._seed, self.m)[1]
        if b or not parts:
            more = 1.0 + self.h * self._rng.uniform(-1.0, 1.0, size=(b, self.m))
            self._pos += b
            parts.append(more.tolist() if floats else more)
        if floats:
            return parts[0] if len(parts) == 1 else parts[0] + parts[1]
        # a writable C array of its own (numba types a read-only array apart)
        return np.array(parts[0]) if len(parts) == 1 else np.concatenate(parts)
