"""The noise twin's factor stream (:mod:`consensus.centralised.jitter`, issue 24's cost).

A stream must hand out exactly the rows of ``1 + h * default_rng(seed).uniform(-1, 1,
size=(n, m))``, in order, however the loop cuts the run into chunks, on either side of
the cached block and in either form (arrays for the compiled kernel, lists of Python
floats for its plain form): the oracle is one direct draw of all the rows.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus.centralised import jitter
from consensus.centralised.jitter import CACHED_AGENTS, CACHED_ROWS, JitterStream

H = 2.0 ** -30


def _direct(h, seed, m, n):
    return 1.0 + h * np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, m))


def _take(stream, chunks, floats):
    out = []
    for b in chunks:
        rows = stream.rows(b, floats)
        assert len(rows) == b
        if floats:
            assert all(type(v) is float for row in rows for v in row)
        else:
            assert rows.dtype == np.float64 and rows.flags.c_contiguous and rows.flags.writeable
        out.extend(np.asarray(r, dtype=float) for r in rows)
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, CACHED_AGENTS + 8),
       chunks=st.lists(st.sampled_from([1, 3, 64, 256, 1000, CACHED_ROWS - 1, CACHED_ROWS + 5]),
                       min_size=1, max_size=5),
       floats=st.booleans())
def test_the_stream_is_the_seeds_draw_whatever_the_chunks(seed, m, chunks, floats):
    got = _take(JitterStream(H, seed, m), chunks, floats)
    assert np.array_equal(got, _direct(H, seed, m, sum(chunks)))


@pytest.mark.parametrize("floats", [True, False])
def test_a_generator_is_drawn_from_in_order(floats):
    rng, ref = np.random.default_rng(7), np.random.default_rng(7)
    got = _take(JitterStream(H, rng, 5), [64, 256, 3000], floats)
    assert np.array_equal(got, 1.0 + H * ref.uniform(-1.0, 1.0, size=(3320, 5)))


def test_the_cached_rows_are_shared_and_never_handed_out_writable():
    a = JitterStream(H, 0, 7).rows(10, False)
    a[:] = 0.0                      # a caller's copy: the cache keeps its rows
    b = JitterStream(H, 0, 7).rows(10, False)
    assert np.array_equal(b, _direct(H, 0, 7, 10))
    block = jitter._block(H, 0, 7)[0]
    assert not block.flags.writeable
    # the plain form's rows are the cache's own lists: the kernel only reads them
    assert JitterStream(H, 0, 7).rows(5, True) == _direct(H, 0, 7, 5).tolist()


def test_two_streams_of_one_seed_are_independent():
    s1, s2 = JitterStream(H, 3, 4), JitterStream(H, 3, 4)
    first = s1.rows(CACHED_ROWS + 10, True)
    assert s2.rows(CACHED_ROWS + 10, True) == first
    assert np.array_equal(np.array(s1.rows(20, True)), _direct(H, 3, 4, CACHED_ROWS + 30)[-20:])
