"""The reproduced tables without pandas (issue 20): ``reproduce_rows`` is ``reproduce_table``.

``etc-consensus reproduce`` prints :func:`reproduce_rows` (a list of dicts) so that it
imports no pandas; the means are taken by ``_nanmean``, which must be pandas'
``Series.mean()`` to the last bit, and every format but CSV renders the rows as it
renders the DataFrame.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from consensus.analysis import experiments
from consensus.analysis.experiments import reproduce_rows, reproduce_table
from consensus.analysis.paper import table_spec
from consensus.readwrite.report import format_table


@pytest.mark.parametrize("seed", range(40))
def test_nanmean_and_nanmin_are_pandas_to_the_last_bit(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    v = rng.lognormal(0.0, 3.0, n) * rng.choice([-1.0, 1.0], n)
    v[rng.random(n) < rng.random()] = np.nan
    s = pd.Series(v)
    for got, want in ((experiments._nanmean(v), s.mean()), (experiments._nanmin(v), s.min())):
        assert (np.isnan(got) and np.isnan(want)) or got.hex() == float(want).hex()
    ints = rng.integers(0, 10**6, n)
    assert experiments._nanmean(ints).hex() == float(pd.Series(ints).mean()).hex()


def test_nanmean_of_nothing_is_nan():
    assert np.isnan(experiments._nanmean([np.nan, None]))
    assert np.isnan(experiments._nanmin([]))


@pytest.mark.parametrize("table", [1, 4])
def test_the_rows_are_the_table_and_print_the_same(table):
    rows = reproduce_rows(table, runs=4, seed=3)
    df = reproduce_table(table, runs=4, seed=3)
    pd.testing.assert_frame_equal(pd.DataFrame(rows), df, check_exact=True)
    assert all(v is None or isinstance(v, (float, str)) for r in rows for v in r.values())
    spec = table_spec(table)
    for fmt in ("text", "json", "latex", "csv"):
        assert format_table(rows, spec, fmt, runs=4, seed=3) == format_table(df, spec, fmt, runs=4,
                                                                              seed=3), fmt
