"""kiriskin.sim.vec3 gives NumPy's numbers to the last bit (the element kernels and the contact law use it)."""

import numpy as np
import pytest

from kiriskin.sim import vec3


@pytest.mark.parametrize("n", [1, 2, 7, 1000, 200_000])
def test_row_products_are_numpys_to_the_last_bit(n):
    rng = np.random.default_rng(n)
    # magnitudes over many decades, some components tiny beside the others: round-off shows the order
    a = rng.standard_normal((n, 3)) * np.exp(rng.uniform(-8, 8, (n, 1)))
    b = rng.standard_normal((n, 3)) * np.exp(rng.uniform(-8, 8, (n, 3)))
    a[::3, 1] *= 1e-9
    assert np.array_equal(vec3.dot(a, b), np.sum(a * b, axis=1))
    assert np.array_equal(vec3.norm(a), np.linalg.norm(a, axis=1))
    assert np.array_equal(vec3.norm(a), np.sqrt(np.sum(a * a, axis=1)))
    assert np.array_equal(vec3.cross(a, b), np.cross(a, b))
    # on views (columns of larger arrays), as the kernels pass them
    big = rng.standard_normal((n, 4, 3))
    assert np.array_equal(vec3.dot(big[:, 1], big[:, 2]), np.sum(big[:, 1] * big[:, 2], axis=1))
    assert np.array_equal(vec3.cross(big[:, 0], big[:, 3]), np.cross(big[:, 0], big[:, 3]))


def test_the_other_order_would_differ():
    """The check above can tell the orders apart: a sum in another order differs on such data."""
    rng = np.random.default_rng(0)
    a = rng.standard_normal((100_000, 3)) * np.exp(rng.uniform(-8, 8, (100_000, 3)))
    other = a[:, 0] * a[:, 0] + (a[:, 1] * a[:, 1] + a[:, 2] * a[:, 2])
    assert not np.array_equal(other, np.sum(a * a, axis=1))
