"""Granular resistive force theory (RFT): the force of dry granular media on moving plate elements.

**2D RFT** (Li, Zhang & Goldman, "A terradynamics of legged locomotion on granular media",
*Science* 339, 1408–1412, 2013; arXiv:1303.7065). A small plate element at depth ``|z|`` below
the free surface, moving slowly through the medium, feels a stress proportional to its depth,
``σ = α(β, γ) |z|``, whose two components (per unit depth, N/cm³) depend only on two angles in
the vertical plane of the motion:

* ``β``, the **attack angle**: the angle of the plate's surface from the horizontal,
  counter-clockwise positive, in the (x, z) plane whose +x is the horizontal direction its
  leading face looks to; the leading face's outward normal is ``(sin β, −cos β)``
  (``β = 0``: a horizontal plate whose lower face leads; ``β = π/2``: a vertical plate facing +x);
* ``γ``, the **motion (intrusion) angle**: the angle of the velocity below the horizontal,
  ``v ∝ (cos γ, −sin γ)`` (``γ = π/2``: moving straight down, ``γ = 0``: moving along +x,
  ``γ = −π/2``: straight up).

The force on the element of area ``dA`` is ``dF = (−α_x x̂ + α_z ẑ) |z| dA`` (``α_x > 0``
resists motion along +x, ``α_z > 0`` lifts), for elements below the surface (``z < 0``) and only
on the face that leads the motion (``n · v > 0``). Li et al. found that the stresses measured in
every dry medium they tested follow one generic shape scaled by one number ``ζ``,
``α(β, γ) = ζ α^generic(β, γ)``, with ``α^generic`` the first-order Fourier fit

    α_z = A00 + A10 cos 2β + B11 sin(2β + γ) + B01 sin γ + B−11 sin(−2β + γ)
    α_x = C11 cos(2β + γ) + C01 cos γ + C−11 cos(−2β + γ) + D10 sin 2β

i.e. the series ``Σ_{m=−1..1} Σ_{n=0..1} [A_mn cos 2π(mβ/π + nγ/2π) + B_mn sin 2π(mβ/π + nγ/2π)]``
for ``α_z`` (``C_mn``, ``D_mn`` for ``α_x``) of their text, truncated to the nine terms their
supplementary material keeps, with the generic coefficients (N/cm³, ``ζ = 1``; :data:`GENERIC`)
A00 = 0.206, A10 = 0.169, B11 = 0.212, B01 = 0.358, B−11 = 0.055, C11 = −0.124, C01 = 0.253,
C−11 = 0.007, D10 = 0.088. They sum to ``α_z(0, π/2) = 1`` exactly, so ``ζ`` is the vertical
penetration stress per unit depth of the medium in N/cm³ (a horizontal plate pushed down).
The fit is π-periodic in β (a plate is a line) and obeys the mirror law ``α_z(−β, π−γ) = α_z(β, γ)``,
``α_x(−β, π−γ) = −α_x(β, γ)`` by construction, so it is used over the whole circle of γ.

*Sources and what was checked:* the nine generic values and the Fourier form are those quoted
from the paper's supplementary material by several independent public RFT implementations and
summaries (they agree digit for digit); the supplementary table's own number could not be read
here, so it is not cited by number (docs/sand.md).

**3D extension** (Treers, Cao & Stuart, "Granular resistive force theory implementation for
three-dimensional trajectories", *IEEE RA-L* 6(2), 2021, doi:10.1109/LRA.2021.3057052). For a
facet whose motion leaves the vertical plane of its normal, each facet gets its own frame:
``e2`` the horizontal direction of its leading normal (for a horizontal facet, the horizontal
direction of its velocity), ``e1 = e2 × ẑ``, ``ẑ`` up. The unit velocity splits into
``v1 = (v·e1) e1`` (out of the plane) and ``v23 = v − v1`` (in the plane of ẑ and e2); the 2D
RFT is evaluated in that plane with ``β = atan2(n_z, n·e2) + π/2`` and
``γ = −atan2(v23_z, v23·e2)``, and the stress is

    σ/|z| = −f1(|v1|) α1 sign(v·e1) e1 − f23(|v23|) α_x e2 + f23(|v23|) α_z ẑ

with the out-of-plane stress ``α1 = α_x(β = 0, γ = 0)`` (the simplest form the authors give for
it; their code also carries a linear fit in β of their glass beads, 0.2035 − 0.0015 β in degrees,
not used here: medium-specific, and its range of β is not stated) and their sigmoid fits ``f1(s) = c1 (tanh(c2 s − c3) + tanh c3) / c4``,
``f23(s) = d1 (atanh(d2 s − d3) + atanh d3) / d4`` (:data:`F1_FIT`, :data:`F23_FIT`). The
constants and the frame are those of the authors' published reference implementation
(github.com/embodied-dexterity-group/granular_rft_3D, ``rft_3D_body.m``), not read from the
paper's equations; their ``c4``, ``d4`` make ``f1(1) = f23(1) = 1`` (to round-off), so a motion in
the plane of the normal is exactly the 2D RFT.
The authors' own 2D stresses in that code are placeholders; the 2D stresses here are Li et al.'s.

**Tangential facets.** A facet sliding in its own plane (``n · v = 0``, a tube's panel dragged
along the axis) has no leading side in the strict sense; RFT's limit from either side is the
in-plane drag ``α1 |z| dA`` (Li et al.'s ``α_x(0, 0)``, which they measured on a plate moving in
its plane), counted once: a side is leading when ``n · v̂ > −`` :data:`TANGENT_COS_TOL`.

Units: depths and areas in mm, forces in N (``α`` [N/cm³] · ``|z|`` [mm] · ``A`` [mm²] · 10⁻³).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np

from kiriskin.errors import bad_value


@dataclass(frozen=True)
class Fourier:
    """The nine Fourier coefficients of a medium's ``α_z``, ``α_x`` (N/cm³); names as Li et al.'s,
    ``Bm11``/``Cm11`` for B−11/C−11."""

    A00: float
    A10: float
    B11: float
    B01: float
    Bm11: float
    C11: float
    C01: float
    Cm11: float
    D10: float


#: Li, Zhang & Goldman (2013), the generic coefficients (ζ = 1), N/cm³.
GENERIC = Fourier(A00=0.206, A10=0.169, B11=0.212, B01=0.358, Bm11=0.055,
                  C11=-0.124, C01=0.253, Cm11=0.007, D10=0.088)

#: Treers, Cao & Stuart (2021), reference implementation: ``f1`` (out-of-plane) fit ``c1..c4``.
F1_FIT = (0.440850096954369, 3.62263982880971, 1.60910808139526, 0.832324700111401)
#: ... and ``f23`` (in-plane) fit ``d1..d4``.
F23_FIT = (1.99392673405210, 1.61146827229181, 0.973746396532650, 5.81083560370960)

#: A facet side leads the motion when ``n · v̂ > −TANGENT_COS_TOL`` (sliding in its plane counts once).
TANGENT_COS_TOL: float = 1e-9
#: A facet whose unit normal has ``|n_z| >= 1 − HORIZONTAL_NZ_TOL`` is horizontal: its frame's ``e2``
#: is the horizontal direction of its velocity (the reference implementation's 1e-3).
HORIZONTAL_NZ_TOL: float = 1e-3
#: α [N/cm³] · |z| [mm] · A [mm²] → N.
N_PER_CM3_MM3: float = 1e-3


def alpha(beta, gamma, zeta: float = 1.0, coeffs: Fourier = GENERIC):
    """``(α_z, α_x)`` in N/cm³ at attack angle ``beta`` and motion angle ``gamma`` (rad, arrays
    broadcast), the Fourier fit ``coeffs`` scaled by ``zeta`` (module docstring for the angles).

    >>> az, ax = alpha(0.0, np.pi / 2)          # a horizontal plate pushed down
    >>> round(float(az), 6), round(float(ax), 6)
    (1.0, 0.0)
    >>> [round(float(v), 3) for v in alpha(np.pi / 2, 0.0)]   # a vertical plate moving along +x
    [0.037, 0.37]
    """
    A00, A10, B11, B01, Bm11, C11, C01, Cm11, D10 = astuple(coeffs)
    b2 = 2.0 * np.asarray(beta, float)
    g = np.asarray(gamma, float)
    az = A00 + A10 * np.cos(b2) + B11 * np.sin(b2 + g) + B01 * np.sin(g) + Bm11 * np.sin(-b2 + g)
    ax = C11 * np.cos(b2 + g) + C01 * np.cos(g) + Cm11 * np.cos(-b2 + g) + D10 * np.sin(b2)
    return zeta * az, zeta * ax


def _sigmoid(fit, s, inverse: bool):
    k1, k2, k3, k4 = fit
    f = np.arctanh if inverse else np.tanh
    return k1 * (f(k2 * s - k3) + f(k3)) / k4


def f1(s):
    """Treers et al.'s out-of-plane factor of ``|v1|`` (0 at 0, 1 at 1)."""
    return _sigmoid(F1_FIT, s, False)


def f23(s):
    """Treers et al.'s in-plane factor of ``|v23|`` (0 at 0, 1 at 1)."""
    return _sigmoid(F23_FIT, s, True)


def _check_zeta(zeta) -> float:
    if not (np.isfinite(zeta) and zeta > 0):
        raise bad_value("zeta", "> 0 (N/cm^3, the medium's RFT scale)", zeta)
    return float(zeta)


def plate_force_2d(beta, gamma, depth_mm, area_mm2, zeta: float = 1.0, coeffs: Fourier = GENERIC):
    """``(F_x, F_z)`` in N on a plate element of 2D RFT (arrays broadcast): ``(−α_x, α_z) |z| A``,
    ``depth_mm`` the depth of its centre below the surface (> 0; 0 above it)."""
    az, ax = alpha(beta, gamma, _check_zeta(zeta), coeffs)
    scale = np.clip(np.asarray(depth_mm, float), 0.0, None) * np.asarray(area_mm2, float) * N_PER_CM3_MM3
    return -ax * scale, az * scale


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def facet_forces(normals, velocities, z_mm, areas_mm2, zeta: float = 1.0, coeffs: Fourier = GENERIC):
    """Force (N, shape ``(n, 3)``, z up) of the medium on each facet side: unit-or-not outward
    ``normals`` ``(n, 3)`` of the sides that meet the grains, ``velocities`` ``(n, 3)`` (only their
    directions matter: RFT is rate independent), ``z_mm`` ``(n,)`` the heights of the facet centres
    (the surface at 0; only ``z < 0`` is loaded, by ``|z|``), ``areas_mm2`` ``(n,)``. A side that
    trails the motion (``n · v̂ <= −TANGENT_COS_TOL``) gets nothing. 3D RFT of Treers et al. (the
    module docstring): in the plane of the normal it is Li et al.'s 2D RFT."""
    zeta = _check_zeta(zeta)
    n = _unit(np.atleast_2d(np.asarray(normals, float)))
    v = _unit(np.atleast_2d(np.asarray(velocities, float)))
    z = np.asarray(z_mm, float).reshape(-1)
    area = np.asarray(areas_mm2, float).reshape(-1)
    if not (n.shape == v.shape and n.shape[1:] == (3,) and z.shape == area.shape == n.shape[:1]):
        raise bad_value("normals, velocities, z_mm, areas_mm2", "(n, 3), (n, 3), (n,), (n,) arrays",
                        (n.shape, v.shape, z.shape, area.shape))
    out = np.zeros_like(n)
    on = (np.einsum("ij,ij->i", n, v) > -TANGENT_COS_TOL) & (z < 0) & (area > 0) & np.any(v != 0, axis=1)
    if not on.any():
        return out
    n, v = n[on], v[on]
    ez = np.array([0.0, 0.0, 1.0])
    horiz_v = v * [1.0, 1.0, 0.0]
    horiz_v[np.all(horiz_v == 0, axis=1)] = [1.0, 0.0, 0.0]  # straight down or up: any horizontal e2
    horizontal = np.abs(n[:, 2]) >= 1.0 - HORIZONTAL_NZ_TOL
    e2 = _unit(np.where(horizontal[:, None], horiz_v, n * [1.0, 1.0, 0.0]))
    e1 = np.cross(e2, ez)
    v1s = np.einsum("ij,ij->i", v, e1)
    v23 = v - v1s[:, None] * e1
    beta = np.arctan2(n[:, 2], np.einsum("ij,ij->i", n, e2)) + 0.5 * np.pi
    gamma = -np.arctan2(v23[:, 2], np.einsum("ij,ij->i", v23, e2))
    az, ax = alpha(beta, gamma, 1.0, coeffs)
    a1 = alpha(0.0, 0.0, 1.0, coeffs)[1]
    s23 = np.clip(np.linalg.norm(v23, axis=1), 0.0, 1.0)
    g1, g23 = f1(np.abs(v1s)), f23(s23)
    stress = (-(g1 * a1 * np.sign(v1s))[:, None] * e1 - (g23 * ax)[:, None] * e2 + (g23 * az)[:, None] * ez)
    out[on] = stress * (zeta * (-z[on]) * area[on] * N_PER_CM3_MM3)[:, None]
    return out


def triangle_facets(points, triangles):
    """``(centres, unit normals, areas)`` of a triangle mesh's triangles (normals by the winding,
    counter-clockwise seen from their side)."""
    P = np.asarray(points, float)[np.asarray(triangles)]
    cross = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    two_a = np.linalg.norm(cross, axis=1)
    return P.mean(axis=1), _unit(cross), 0.5 * two_a
