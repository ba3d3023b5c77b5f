"""Batches of designs as flat arrays, processed in cache-sized blocks.

The vectorised core functions (:func:`kiriskin.kinematics.max_strain_state`,
:func:`kiriskin.admissibility.classify`) broadcast their design arrays once with
:func:`flatten`, then evaluate blocks of ``step`` designs with :func:`for_blocks`:
temporaries of a block stay in cache, which is several times faster than one call on
10⁶ designs, and blocks can be spread over threads (numpy releases the GIL).

>>> import numpy as np
>>> f = flatten(np.zeros((2, 3)), 0.0, np.full(4, 0.3), np.full((3, 4), 0.7), 1.0, 1.0)
>>> f.shape, f.n, f.l.shape
((2, 3), 6, (6, 4))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class FlatDesigns:
    """Broadcast design arrays, flattened: scalars per design ``(n,)``, hinges ``(n, 4)``."""

    shape: tuple[int, ...]
    wx: np.ndarray
    wy: np.ndarray
    l: np.ndarray  # noqa: E741
    lam: np.ndarray
    Lx: np.ndarray
    Ly: np.ndarray

    @property
    def n(self) -> int:
        return int(self.wx.shape[0])

    def block(self, s: int, e: int):
        """``(wx, wy, l, lam, Lx, Ly)`` of designs ``s:e``."""
        return self.wx[s:e], self.wy[s:e], self.l[s:e], self.lam[s:e], self.Lx[s:e], self.Ly[s:e]


def flatten(wx, wy, l, lam, Lx=1.0, Ly=1.0) -> FlatDesigns:  # noqa: E741
    """Broadcast the design arrays (hinge arrays on a last axis of 4) and flatten them."""
    l = np.asarray(l, dtype=float)  # noqa: E741
    lam = np.asarray(lam, dtype=float)
    shape = np.broadcast_shapes(np.shape(wx), np.shape(wy), l.shape[:-1], lam.shape[:-1],
                                np.shape(Lx), np.shape(Ly))
    n = int(np.prod(shape, dtype=np.int64))
    flat = [np.broadcast_to(np.asarray(a, dtype=float), shape).reshape(n) for a in (wx, wy, Lx, Ly)]
    return FlatDesigns(shape, flat[0], flat[1], np.broadcast_to(l, shape + (4,)).reshape(n, 4),
                       np.broadcast_to(lam, shape + (4,)).reshape(n, 4), flat[2], flat[3])


def min_last(a: np.ndarray) -> np.ndarray:
    """``np.min(a, axis=-1)`` for a short last axis (the 4 hinges), as a chain of
    ``np.minimum`` over its columns: NumPy's reduction over a last axis of 4 is about
    15 times slower. Equal to ``np.min`` (NaN propagates alike).

    >>> a = np.array([[3.0, 1.0, 2.0, 4.0], [0.5, np.nan, 1.0, 2.0]])
    >>> min_last(a).tolist()[0], bool(np.isnan(min_last(a)[1]))
    (1.0, True)
    """
    a = np.asarray(a)
    out = a[..., 0]
    for j in range(1, a.shape[-1]):
        out = np.minimum(out, a[..., j])
    return out


def first_true_last(bad: np.ndarray) -> np.ndarray:
    """Index of the first True along the last axis, ``-1`` where there is none
    (``np.where(bad.any(-1), np.argmax(bad, -1), -1)``), one column at a time, last to first.

    >>> first_true_last(np.array([[False, True, True], [False, False, False]])).tolist()
    [1, -1]
    """
    bad = np.asarray(bad, dtype=bool)
    code = np.full(bad.shape[:-1], -1, dtype=np.int64)
    for j in range(bad.shape[-1] - 1, -1, -1):
        code[bad[..., j]] = j
    return code


def for_blocks(n: int, step: int, func: Callable[[int, int], None], workers: int = 1) -> None:
    """Call ``func(s, e)`` on consecutive blocks of ``step`` of ``range(n)``, on ``workers`` threads."""
    step = max(int(step), 1)
    spans = [(s, min(s + step, n)) for s in range(0, n, step)]
    if workers > 1 and len(spans) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=int(workers)) as pool:
            list(pool.map(lambda se: func(*se), spans))
    else:
        for s, e in spans:
            func(s, e)
