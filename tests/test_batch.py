"""The column-wise reductions of kiriskin.batch against NumPy's own."""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin.batch import first_true_last, min_last


@pytest.mark.parametrize("shape", [(1000, 4), (7, 3, 4), (50, 1), (0, 4)])
def test_min_last_is_numpys_min_over_the_last_axis(shape):
    rng = np.random.default_rng(11)
    a = rng.normal(size=shape)
    if a.size:
        a.flat[rng.integers(0, a.size, max(a.size // 20, 1))] = np.nan
    np.testing.assert_array_equal(min_last(a), np.min(a, axis=-1))


@pytest.mark.parametrize("shape", [(1000, 8), (1000, 16), (5, 6, 3), (20, 1)])
def test_first_true_last_is_any_and_argmax(shape):
    rng = np.random.default_rng(12)
    bad = rng.random(shape) < 0.15
    want = np.where(bad.any(axis=-1), np.argmax(bad, axis=-1), -1)
    got = first_true_last(bad)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, want)
