"""Row-wise products of (n, 3) arrays of vectors, column by column: the same numbers as numpy's.

NumPy reduces an axis of length 3 slowly (a strided inner loop per row: ``np.linalg.norm(v, axis=1)``
of 54 000 vectors takes about 1 ms, the column-wise sum 0.2 ms), and ``np.cross`` moves axes around
on every call. These functions compute the same operations in the same order —
``(a₀b₀ + a₁b₁) + a₂b₂``, the order of NumPy's ``add.reduce`` over three elements, and
``a₁b₂ - a₂b₁`` … as ``np.cross`` does — so they give the same numbers to the last bit
(``tests/test_sim_vec3.py`` checks it against NumPy), only faster.

>>> import numpy as np
>>> a, b = np.array([[1.0, 2.0, 2.0]]), np.array([[0.0, 1.0, 0.0]])
>>> norm(a).tolist(), dot(a, b).tolist(), cross(a, b).tolist()
([3.0], [2.0], [[-2.0, 0.0, 1.0]])
"""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.sum(a * b, axis=1)`` of (n, 3) arrays."""
    return (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]) + a[:, 2] * b[:, 2]


def norm(a: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(a, axis=1)`` of an (n, 3) array."""
    return np.sqrt(dot(a, a))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (n, 3) arrays."""
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out
