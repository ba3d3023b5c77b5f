"""Bar elements, total Lagrangian, all bars at once (Liu & Paulino 2017; MERLIN2, 2018).

For a bar with reference vector ``X = X_j - X_i`` (length ``L``) and current vector
``x = X + Δu``, the Green strain is ``E = (X·Δu)/L² + |Δu|²/(2L²) = (|x|² - L²)/(2L²)``.
With ``b = [-x, x] / L²`` (``∂E/∂U``) and ``V = A L``:

* energy ``V W(E)``,
* internal force ``V S b``,
* tangent ``V (C b bᵀ + S G / L²)``, ``G = [[I, -I], [-I, I]]`` — material ``V C b bᵀ``
  plus geometric ``A S / L · G``.

>>> import numpy as np
>>> from kiriskin.sim.laws import linear
>>> X = np.array([[[0.0, 0, 0], [2.0, 0, 0]]])
>>> r = bar_response(X, X + [[[0, 0, 0], [0.2, 0, 0]]], np.array([1.0]), np.array([10.0]), linear)
>>> round(float(r.strain[0]), 6), round(float(r.force[0, 3]), 6)
(0.105, 1.155)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.sim import vec3

_G = np.block([[np.eye(3), -np.eye(3)], [-np.eye(3), np.eye(3)]])


@dataclass(frozen=True)
class BarResponse:
    """Per-bar arrays: ``strain, stress, energy`` (nb,), ``force`` (nb, 6), ``stiffness`` (nb, 6, 6)."""

    strain: np.ndarray
    stress: np.ndarray
    energy: np.ndarray
    force: np.ndarray
    stiffness: np.ndarray | None
    modulus: np.ndarray


def green_strain(X: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Green strain of bars with reference end points ``X`` and current ``x`` (both (nb, 2, 3))."""
    L2 = np.sum((X[:, 1] - X[:, 0]) ** 2, axis=1)
    l2 = np.sum((x[:, 1] - x[:, 0]) ** 2, axis=1)
    return 0.5 * (l2 - L2) / L2


def bar_response(X: np.ndarray, x: np.ndarray, area: np.ndarray, C0: np.ndarray, law,
                 *, tangent: bool = True) -> BarResponse:
    """Strain, stress, energy, internal force and tangent of all bars.

    ``X``, ``x``: (nb, 2, 3) reference and current end points; ``law(E, C0) -> (W, S, C)``.
    """
    Xv = X[:, 1] - X[:, 0]
    L2 = vec3.dot(Xv, Xv)
    L = np.sqrt(L2)
    xv = x[:, 1] - x[:, 0]
    E = 0.5 * (vec3.dot(xv, xv) - L2) / L2
    W, S, C = law(E, C0)
    V = area * L
    b = np.concatenate([-xv, xv], axis=1) / L2[:, None]
    force = (V * S)[:, None] * b
    K = None
    if tangent:
        K = (V * C)[:, None, None] * b[:, :, None] * b[:, None, :] + (area * S / L)[:, None, None] * _G
    return BarResponse(E, S, V * W, force, K, C)


def bar_geometric(X: np.ndarray, area: np.ndarray, stress: np.ndarray) -> np.ndarray:
    """Geometric stiffness ``A S / L · G`` (nb, 6, 6) of bars carrying stress ``stress``."""
    L = np.sqrt(np.sum((X[:, 1] - X[:, 0]) ** 2, axis=1))
    return (area * stress / L)[:, None, None] * _G
