"""Dihedral angle of a hinge, with analytic gradient and Hessian, all hinges at once.

The MERLIN2 definition (Liu & Paulino 2017; MERLIN2, 2018) for hinge ``[p1 p2 p3 p4]``
(axis ``p1 → p2``, wings ``p3``, ``p4``)::

    r_kj = x2 - x1,   r_ij = x3 - x1,   r_kl = x2 - x4
    m = r_ij × r_kj,  n = r_kj × r_kl
    θ = sgn · acos(m·n / |m||n|),  sgn = sign(n · r_ij)   (sign(0) := +1)

mapped to ``[0, 2π)``; a flat hinge has ``θ = π``. It is evaluated as the equal
``atan2(((m × n)·r_kj)/|r_kj|, m·n)``, accurate near flat and folded hinges.

Gradient: ``∂θ/∂x3 = |r_kj| m / |m|²``, ``∂θ/∂x4 = -|r_kj| n / |n|²`` and, with
``a = r_ij·r_kj/|r_kj|²``, ``b = r_kl·r_kj/|r_kj|²``,
``∂θ/∂x1 = (a - 1) ∂θ/∂x3 - b ∂θ/∂x4``, ``∂θ/∂x2 = (b - 1) ∂θ/∂x4 - a ∂θ/∂x3``.

Hessian: the exact derivative of these four expressions, obtained with the chain
rule through the (constant) Jacobians of ``r_kj, r_ij, r_kl`` with respect to the
12 nodal coordinates; every factor is analytic (no finite differences).

>>> import numpy as np
>>> x = np.array([[[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]]], dtype=float)
>>> round(float(dihedral_angle(x)[0]), 12) == round(np.pi, 12)
True
"""

from __future__ import annotations

import numpy as np

from kiriskin.sim import vec3


def _vectors(x: np.ndarray):
    rkj = x[:, 1] - x[:, 0]
    rij = x[:, 2] - x[:, 0]
    rkl = x[:, 1] - x[:, 3]
    return rkj, rij, rkl, vec3.cross(rij, rkj), vec3.cross(rkj, rkl)


def _angle(rkj, m, n) -> np.ndarray:
    """The MERLIN2 angle, computed as ``atan2(((m × n)·r_kj)/|r_kj|, m·n)`` mapped to [0, 2π).

    The same angle as ``sgn · acos(m·n / |m||n|)`` (to 1e-11 on random hinges), but accurate
    to round-off near flat and fully folded hinges, where ``acos`` loses half the digits
    (an error of ~1e-8 rad that stiff, flat plate hinges turn into a residual Newton cannot
    reduce).
    """
    y = vec3.dot(vec3.cross(m, n), rkj) / np.sqrt(vec3.dot(rkj, rkj))
    return np.mod(np.arctan2(y, vec3.dot(m, n)), 2.0 * np.pi)


def wing_sines(x: np.ndarray) -> np.ndarray:
    """The smaller of the two wing sines (nh,) of hinges with node coordinates ``x`` (nh, 4, 3):
    ``|r_ij × r_kj| / (|r_ij| |r_kj|)`` and ``|r_kj × r_kl| / (|r_kj| |r_kl|)``, the sines of the
    angles the wings make with the axis at node 1 and node 2. Near 0 a wing triangle has collapsed
    onto the axis' line: the angle is ill-defined there and its gradient, ``|r_kj| / |m|``, blows up.

    >>> x = np.array([[[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]]], dtype=float)
    >>> round(float(wing_sines(x)[0]), 6)   # both wings at atan(2) to the axis
    0.894427
    """
    rkj, rij, rkl, m, n = _vectors(np.asarray(x, dtype=float))
    s = np.linalg.norm(rkj, axis=1)
    sm = np.linalg.norm(m, axis=1) / np.maximum(s * np.linalg.norm(rij, axis=1), np.finfo(float).tiny)
    sn = np.linalg.norm(n, axis=1) / np.maximum(s * np.linalg.norm(rkl, axis=1), np.finfo(float).tiny)
    return np.minimum(sm, sn)


def dihedral_angle(x: np.ndarray) -> np.ndarray:
    """Dihedral angles (nh,) in ``[0, 2π)`` of hinges with node coordinates ``x`` (nh, 4, 3)."""
    rkj, rij, rkl, m, n = _vectors(x)
    return _angle(rkj, m, n)


#: Hinges per block of :func:`dihedral`: the Hessian's temporaries of one block stay in cache
#: (about 1 MB each), so the cost per hinge does not grow with the model, as it does in one piece
#: (measured: docs/notes/README.md).
BLOCK: int = 1024


def dihedral(x: np.ndarray, *, hessian: bool = True):
    """Angle (nh,), gradient (nh, 12) and Hessian (nh, 12, 12) (or ``None``) of all hinges."""
    x = np.asarray(x, dtype=float)
    if len(x) <= BLOCK:
        return _dihedral(x, hessian)
    theta = np.empty(len(x))
    grad = np.empty((len(x), 12))
    H = np.empty((len(x), 12, 12)) if hessian else None
    for i in range(0, len(x), BLOCK):
        t, g, h = _dihedral(x[i:i + BLOCK], hessian)
        theta[i:i + BLOCK], grad[i:i + BLOCK] = t, g
        if hessian:
            H[i:i + BLOCK] = h
    return theta, grad, H


def dihedral_later(x: np.ndarray):
    """Angle (nh,) and gradient (nh, 12) of all hinges, and a function that returns their Hessian
    (nh, 12, 12): :func:`dihedral`'s three arrays, the same numbers, the Hessian formed only if it is
    asked for (from the quantities the gradient kept)."""
    x = np.asarray(x, dtype=float)
    if len(x) <= BLOCK:
        theta, grad, args = _parts(x)
        return theta, grad, lambda: _hessian(*args)
    theta = np.empty(len(x))
    grad = np.empty((len(x), 12))
    kept = []
    for i in range(0, len(x), BLOCK):
        theta[i:i + BLOCK], grad[i:i + BLOCK], args = _parts(x[i:i + BLOCK])
        kept.append(args)

    def hessian() -> np.ndarray:
        H = np.empty((len(x), 12, 12))
        for i, args in zip(range(0, len(x), BLOCK), kept):
            H[i:i + BLOCK] = _hessian(*args)
        return H

    return theta, grad, hessian


def _dihedral(x: np.ndarray, hessian: bool):
    theta, grad, args = _parts(x)
    return theta, grad, _hessian(*args) if hessian else None


def _parts(x: np.ndarray):
    """Angle, gradient and the arguments of :func:`_hessian` of the hinges ``x``."""
    rkj, rij, rkl, m, n = _vectors(x)
    theta = _angle(rkj, m, n)
    mm = vec3.dot(m, m)
    nn = vec3.dot(n, n)
    s2 = vec3.dot(rkj, rkj)
    s = np.sqrt(s2)
    a = vec3.dot(rij, rkj) / s2
    b = vec3.dot(rkl, rkj) / s2
    g3 = (s / mm)[:, None] * m
    g4 = -(s / nn)[:, None] * n
    g1 = (a - 1.0)[:, None] * g3 - b[:, None] * g4
    g2 = (b - 1.0)[:, None] * g4 - a[:, None] * g3
    grad = np.concatenate([g1, g2, g3, g4], axis=1)
    return theta, grad, (rkj, rij, rkl, m, n, mm, nn, s, s2, a, b, g3, g4)


def _skew_fast(v: np.ndarray) -> np.ndarray:
    """``[v]×`` of (n, 3) vectors, (n, 3, 3), by assignment."""
    S = np.zeros((len(v), 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return S


def _hessian(rkj, rij, rkl, m, n, mm, nn, s, s2, a, b, g3, g4) -> np.ndarray:
    """The Hessian (nh, 12, 12): the chain rule through the (3 × 12) Jacobians of ``r_kj, r_ij,
    r_kl`` (the first implementation, now the reference in ``tests/test_sim_elements.py``) with the constant
    Jacobians of ``r_kj, r_ij, r_kl`` applied by hand — each 3 × 3 node block of ``∂m``, ``∂n`` is
    ``±[v]×`` of one vector, and ``P [v]× = [v]× - (2/|m|²) m ⊗ (m × v)`` for
    ``P = I - 2 m mᵀ/|m|²`` — so no (3 × 3)·(3 × 12) products are formed."""
    nh = len(m)
    outer = lambda u, v: u[:, :, None] * v[:, None, :]  # noqa: E731
    PS = lambda P, w, v: _skew_fast(v) - (2.0 / P)[:, None, None] * outer(w, vec3.cross(w, v))  # noqa: E731
    mij, mkj = PS(mm, m, rij), PS(mm, m, rkj)
    nkl, nkj = PS(nn, n, rkl), PS(nn, n, rkj)
    # (s/|m|²) P_m ∂m and -(s/|n|²) P_n ∂n, (nh, 3, 12), node blocks 1..4
    fm, fn = (s / mm)[:, None, None], -(s / nn)[:, None, None]
    J3 = np.zeros((nh, 3, 12))
    J3[:, :, 0:3], J3[:, :, 3:6], J3[:, :, 6:9] = fm * (mkj - mij), fm * mij, -fm * mkj
    J4 = np.zeros((nh, 3, 12))
    J4[:, :, 0:3], J4[:, :, 3:6], J4[:, :, 9:12] = fn * nkl, fn * (nkj - nkl), -fn * nkj
    # ∂|r_kj|, ∂a, ∂b (nh, 12)
    e = rkj / s[:, None]
    inv = (1.0 / s2)[:, None]
    ta, tb = (2.0 * a)[:, None] * inv * rkj, (2.0 * b)[:, None] * inv * rkj
    Js = np.zeros((nh, 12))
    Js[:, 0:3], Js[:, 3:6] = -e, e
    Ja = np.zeros((nh, 12))
    Ja[:, 0:3], Ja[:, 3:6], Ja[:, 6:9] = -(rkj + rij) * inv + ta, rij * inv - ta, rkj * inv
    Jb = np.zeros((nh, 12))
    Jb[:, 0:3], Jb[:, 3:6], Jb[:, 9:12] = -rkl * inv + tb, (rkj + rkl) * inv - tb, -rkj * inv
    J3 += outer(m / mm[:, None], Js)
    J4 -= outer(n / nn[:, None], Js)
    H = np.empty((nh, 12, 12))
    G = outer(g3, Ja) - outer(g4, Jb)
    c = lambda v: v[:, None, None]  # noqa: E731
    H[:, 0:3] = G + c(a - 1.0) * J3 - c(b) * J4
    H[:, 3:6] = c(b - 1.0) * J4 - c(a) * J3 - G
    H[:, 6:9], H[:, 9:12] = J3, J4
    return 0.5 * (H + np.transpose(H, (0, 2, 1)))
