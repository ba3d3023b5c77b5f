"""A foam with shear: the Pasternak foundation, whose shear layer couples the contact points.

A Winkler layer is a bed of independent springs: a tip presses the foam under itself only. A real
foam's surface dips around a loaded point, so a point beside a pressed tip meets a lowered foam and a
tip's pressure spreads. Pasternak's two-parameter foundation keeps the springs and ties their tops
by a shear layer; its surface depression ``w`` (mm) under a pressure ``q`` (MPa) obeys::

    k w − G_p ∇²w = q,        k = E/t,   G_p = G t/3,   ℓ = √(G_p/k) = t √(G/(3E))

``E``, ``G`` the foam's Young's and shear moduli (MPa), ``t`` its thickness (mm). ``k`` is the
Winkler layer's modulus (:class:`~kiriskin.sim.contact.foundation.Winkler`, ``E/t``); ``G_p`` is the
shear layer of Vlasov & Leont'ev's reduction of an elastic layer on a rigid base, with the
displacement falling linearly through the thickness, the mode for which the springs are ``E/t``
(*Beams, Plates and Shells on Elastic Foundations*, 1960; Kerr, *J. Appl. Mech.* 31, 1964). ``ℓ`` is
the length over which a point's load spreads.

**Contact points as discs.** A point load ``P`` depresses the surface by ``P K₀(r/ℓ)/(2π G_p)``
(whose integral is ``P/k``, the Winkler total). A contact point ``i`` of tributary area ``A_i`` carries
a uniform pressure on a disc of radius ``a_i = √(A_i/π)``; its disc's mean depression under its own
load ``P_i`` is ``P_i (1 − 2 I₁(a_i/ℓ) K₁(a_i/ℓ))/(k A_i)``, and the mean depression of disc ``j``
under the load of disc ``i`` is ``P_i f_i f_j K₀(ρ_ij/ℓ)/(2π G_p)`` with ``f = (2ℓ/a) I₁(a/ℓ)``
(the field outside a loaded disc and the mean of ``K₀`` over a disc, by Graf's addition theorem:
exact for discs apart, ``r_ij ≥ a_i + a_j``). The distance is the in-plane one, ``ρ_ij = max(r_ij,
a_i + a_j)``: overlapping discs take the value of touching ones, which keeps the compliance matrix
``C`` positive definite (a factorisation that fails is an error) and bounded as ``ℓ → 0``. As ``G → 0``, ``C → diag(1/(k A_i))``:
the Winkler layer.

**Contact is a complementarity problem.** With ``δ_i`` the penetration of point ``i`` into the
*undeformed* foam surface and ``w = C P`` the depression at the points, the foam touches where it
pushes: ``P ≥ 0``, ``w − δ ≥ 0``, ``P·(w − δ) = 0`` (a point over a dip its neighbours press may
clear the foam although ``δ_i > 0``). ``C`` is symmetric positive definite, so the solution is unique
(it minimises ``½ PᵀCP − δᵀP`` over ``P ≥ 0``); :func:`solve` finds it by the primal–dual active
set method from a guess (the last active set), and by non-negative least squares if that does not
settle. On the active set ``A``, ``P_A = C_AA⁻¹ δ_A``: the forces are piecewise linear and continuous
in the penetrations, and :meth:`Solution.derivative` gives ``∂P/∂x`` exactly, the change of ``C``
with the points' in-plane moves included.

Checks (``tests/test_foam_pasternak.py``): ``G → 0`` is the Winkler law; a rigid circular punch of
radius ``R`` meets the closed form ``F = δ (k π R² + 2π R (G_p/ℓ) K₁(R/ℓ)/K₀(R/ℓ))`` as its points are
refined; the forces' derivative against central differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.errors import AnalysisError, bad_value
from kiriskin.sim.contact.foundation import Foundation, _positive_number

#: Pairs of points farther apart than this many spreads ℓ do not interact (``K₀`` has fallen below 1e-13
#: of its value at one spread there).
KERNEL_CUTOFF: float = 30.0
#: Primal–dual active set iterations of :func:`solve` before it falls back to non-negative least squares.
MAX_ACTIVE_SET_ITERATIONS: int = 50
#: A solution's complementarity residual (``min(w − δ)`` where ``P = 0``, ``min P``) may fall this far
#: below zero, relative to the largest penetration (respectively ``k A δ``), before :func:`solve` refuses it.
COMPLEMENTARITY_TOL: float = 1e-9


@dataclass(frozen=True)
class Pasternak(Foundation):
    """A linear foam with a shear layer (module docstring): ``thickness`` t (mm), ``modulus`` E (MPa)
    and ``shear_modulus`` G (MPa). Its forces are coupled, so they come from :func:`solve`, not from a
    per-point law: :meth:`normal` refuses.

    >>> f = Pasternak(thickness=6.0, modulus=0.25, shear_modulus=0.1)
    >>> round(f.spread, 3)  # ℓ = t √(G/(3E)), mm
    2.191
    """

    thickness: float
    modulus: float
    shear_modulus: float
    linear = True
    coupled = True

    def __post_init__(self) -> None:
        for key in ("thickness", "modulus", "shear_modulus"):
            _positive_number(key, getattr(self, key))

    @property
    def k(self) -> float:
        """The springs' modulus ``E/t`` (N/mm³)."""
        return self.modulus / self.thickness

    @property
    def shear_layer(self) -> float:
        """The shear layer's ``G_p = G t/3`` (N/mm)."""
        return self.shear_modulus * self.thickness / 3.0

    @property
    def spread(self) -> float:
        """``ℓ = √(G_p/k)`` (mm): the length over which a point's load spreads."""
        return float(np.sqrt(self.shear_layer / self.k))

    def response(self, strain):
        raise AnalysisError("a Pasternak foam's forces are coupled between the contact points: "
                            "use kiriskin.sim.contact.pasternak.solve, not a per-point law")

    def normal(self, area, penetration):
        return self.response(None)

    def forces(self, points, area, penetration) -> np.ndarray:
        """The normal forces (N) of contact points at in-plane ``points`` (n, 3, projected on the foam's
        plane) with ``area`` (mm²) and ``penetration`` (mm) of the undeformed foam: :func:`solve`."""
        return solve(self, points, area, penetration).force

    def stored_energy(self, points, area, penetration) -> float:
        """The foam's strain energy ``½ P·δ`` (N·mm) at those points (the springs' and the shear layer's)."""
        s = solve(self, points, area, penetration)
        return 0.5 * float(np.dot(s.force, np.maximum(np.asarray(penetration, float), 0.0)))

    def describe(self) -> str:
        return (f"Pasternak E {self.modulus:g} MPa, G {self.shear_modulus:g} MPa, t {self.thickness:g} mm "
                f"(spread {self.spread:.3g} mm)")


def _terms(f: Pasternak, area: np.ndarray):
    """``a`` (the discs' radii), ``x = a/ℓ``, the self-compliance ``(1 − 2 I₁K₁)/(k A)`` and ``log f``
    (exponentially scaled Bessel functions: no overflow as ``ℓ → 0``)."""
    from scipy.special import i1e, k1e

    a = np.sqrt(area / np.pi)
    x = a / f.spread
    self_c = (1.0 - 2.0 * i1e(x) * k1e(x)) / (f.k * area)
    log_fac = np.log(2.0 * i1e(x) / x) + x
    return a, x, self_c, log_fac


def compliance(f: Pasternak, points: np.ndarray, area: np.ndarray, *, derivative: bool = False):
    """``C`` (n, n, mm/N) of contact points at in-plane positions ``points`` (n, 3) with ``area`` (mm²); with
    ``derivative``, also ``C' = ∂C_ij/∂r_ij`` (0 where the distance is capped) and the in-plane unit vectors
    ``e_ij`` from ``j`` to ``i``. Overlapping discs (``r_ij < a_i + a_j``) take the value at touching."""
    from scipy.special import k0e, k1e

    area = np.asarray(area, float)
    p = np.asarray(points, float)
    n = len(p)
    a, _, self_c, log_fac = _terms(f, area)
    ell = f.spread
    # the pairs i < j nearer than KERNEL_CUTOFF spreads (the others are 0), from |p_i|² + |p_j|² − 2 p_i·p_j
    sq = np.einsum("ij,ij->i", p, p)
    r2 = sq[:, None] + sq[None, :] - 2.0 * (p @ p.T)
    i, j = np.nonzero(np.triu(r2 < (KERNEL_CUTOFF * ell) ** 2, 1))
    dij = p[i] - p[j]
    r = np.sqrt(np.einsum("ij,ij->i", dij, dij))
    cap = a[i] + a[j]
    z = np.maximum(r, cap) / ell
    # f_i f_j K0(z) = k0e(z) exp(log f_i + log f_j - z), the exponent <= 0 (log f < x, z >= x_i + x_j)
    common = np.exp(log_fac[i] + log_fac[j] - z) / (2.0 * np.pi * f.shear_layer)
    C = np.zeros((n, n))
    C[i, j] = C[j, i] = common * k0e(z)
    C[np.arange(n), np.arange(n)] = self_c
    if not derivative:
        return C
    dC = np.zeros((n, n))
    dC[i, j] = dC[j, i] = np.where(r > cap, -common * k1e(z) / ell, 0.0)  # K0' = -K1
    e = np.zeros((n, n, 3))
    u = dij / np.where(r > 0, r, 1.0)[:, None]
    e[i, j], e[j, i] = u, -u
    return C, dC, e


@dataclass(frozen=True)
class Solution:
    """The foam's answer at contact points: ``force`` P (n, N), ``active`` (P > 0), ``clearance``, and with a
    tangent, over the active points, ``D = C_AA⁻¹`` (the stiffness ``∂P_A/∂δ_A``) and the compliance's
    derivatives ``dC``, ``e`` (:func:`compliance`) that :meth:`derivative` needs.

    **The reaction's direction.** The forces act along the undeformed surface's normal, as the Winkler
    layer's do (the vertical-reaction assumption of contact on two-parameter foundations). The foam's
    energy ``E = ½ P·δ = max over P >= 0 of (δ·P − ½ PᵀCP)`` also depends on the points' in-plane
    positions through ``C``: its in-plane gradient, ``P_i Σ_l C'_il P_l e_il``, is the tilt of the reaction
    on the slope of the dip the other points press. It sums to zero over the points (it moves load
    between them, not onto the foam) and is left out: it attracts neighbouring points, so that Newton's
    iterates on a pressed skin cycle (measured on the 3 × 4 AP tube, docs/notes), and at the slopes of a
    deep dip (``δ/ℓ`` near 1) the small-slope theory that gives it no longer holds. The forces are then the
    potential's gradient along the normal only, and a drag's energy account misses the tilt's work on
    the points' relative in-plane moves."""

    force: np.ndarray
    active: np.ndarray
    #: per point, its height above the depressed foam, ``w − δ`` (0 where it presses; ``−δ``, the gap to
    #: the undeformed foam, where it is clear of that: the depression there is not computed, and ``w >= 0``)
    clearance: np.ndarray
    D: np.ndarray | None = None
    dC: np.ndarray | None = None
    e: np.ndarray | None = None

    def derivative(self, G: np.ndarray) -> np.ndarray:
        """``Q[m, i] = ∂P_m/∂x_i`` (n_a, n_a, 3) over the active points, where ``∂δ_i/∂x_i = -G_i`` (the
        gap's gradient, (n_a, 3)): ``dP = D (dδ − dC P)``, ``C`` changing with the in-plane distances."""
        P = self.force[self.active]
        D = self.D
        # E[j, i] = ∂(C P)_j/∂x_i: from C_ji (i ≠ j) and from every C_jl (i = j)
        w = self.dC * P[None, :]  # c'_jl P_l
        E = -w[:, :, None] * self.e
        idx = np.arange(len(P))
        E[idx, idx] = np.einsum("jl,jld->jd", w, self.e)
        n = len(P)
        return -D[:, :, None] * G[None, :, :] - (D @ E.reshape(n, 3 * n)).reshape(n, n, 3)


def _cholesky(C: np.ndarray, spread: float):
    from scipy.linalg import LinAlgError, cho_factor

    try:
        return cho_factor(C, lower=True, check_finite=False)
    except LinAlgError as exc:  # the capped disc means of very close points, or a foam that moves as one
        raise AnalysisError(f"the Pasternak foam's compliance of {len(C)} contact points is not positive "
                            f"definite to round-off (points much closer than their discs' radii, or a spread "
                            f"{spread:.3g} mm so long against their distances that they sink as one)") from exc


def solve(f: Pasternak, points, area, penetration, *, guess: np.ndarray | None = None,
          tangent: bool = False) -> Solution:
    """The contact forces of the foam ``f`` at contact points (module docstring): in-plane ``points``
    (n, 3), ``area`` (n, mm²), ``penetration`` (n, mm, of the undeformed surface; ``<= 0`` clear of it).
    ``guess``: an active set to start from (bool, n). ``tangent``: also what :meth:`Solution.derivative`
    needs."""
    from scipy.linalg import cho_solve, solve_triangular
    from scipy.optimize import nnls

    if not isinstance(f, Pasternak):
        raise bad_value("foundation", "a Pasternak foam", f)
    delta = np.asarray(penetration, float).reshape(-1)
    n = len(delta)
    force = np.zeros(n)
    act = np.zeros(n, bool)
    cand = np.flatnonzero(delta > 0)  # a point clear of the undeformed foam never touches (w >= 0)
    empty = np.zeros((0, 0))
    if len(cand) == 0:
        return Solution(force, act, -delta, empty, empty, np.zeros((0, 0, 3)))
    pts = np.asarray(points, float)[cand]
    ar = np.asarray(area, float).reshape(-1)[cand]
    dl = delta[cand]
    parts = compliance(f, pts, ar, derivative=tangent)
    C = parts[0] if tangent else parts
    A = dl > 0 if guess is None else np.asarray(guess, bool)[cand]
    if not A.any():
        A = np.ones(len(cand), bool)
    diag = np.diag(C)
    for _ in range(MAX_ACTIVE_SET_ITERATIONS):
        P = np.zeros(len(cand))
        if A.any():
            P[A] = cho_solve(_cholesky(C[np.ix_(A, A)], f.spread), dl[A], check_finite=False)
        y = C @ P - dl  # the gap between the skin and the depressed foam (0 on A)
        new = P - y / diag > 0
        if np.array_equal(new, A):
            break
        A = new
    else:
        L = _cholesky(C, f.spread)[0]
        L = np.tril(L)
        P = nnls(L.T, solve_triangular(L, dl, lower=True, check_finite=False))[0]
        A = P > 0
        y = C @ P - dl
    scale = float(dl.max())
    if (np.any(P < -COMPLEMENTARITY_TOL * f.k * ar * scale)
            or np.any(y[~A] < -COMPLEMENTARITY_TOL * scale)):  # pragma: no cover - a solver's failure
        raise AnalysisError("the Pasternak foam's contact problem did not settle")
    P = np.where(A, np.maximum(P, 0.0), 0.0)
    force[cand] = P
    act[cand] = A
    clear = -delta
    clear[cand] = np.where(A, 0.0, np.maximum(y, 0.0))
    if not tangent:
        return Solution(force, act, clear)
    ia = np.flatnonzero(A)
    on = np.ix_(ia, ia)
    D = cho_solve(_cholesky(C[on], f.spread), np.eye(len(ia)), check_finite=False)
    return Solution(force, act, clear, D, parts[1][on], parts[2][on])


def in_plane(x: np.ndarray, normal) -> np.ndarray:
    """Positions ``x`` (n, 3) projected on the plane through the origin normal to ``normal``: their
    in-plane distances are those of the foam's surface."""
    nu = np.asarray(normal, float)
    nu = nu / np.linalg.norm(nu)
    return x - np.outer(x @ nu, nu)
