"""Closed-form kinematics of the one-DOF mechanism (paper Section 3.1, Eqs. 1–5).

Every array function broadcasts like a numpy ufunc. Lengths are absolute
(``Lx = Ly = 1`` makes them normalised); hinge arrays ``l``, ``lam`` carry the four
hinge types on their **last axis**. θ is the panel counter-rotation in radians.

==========  =====================  ===============================================
paper       code                   meaning
==========  =====================  ===============================================
d_x, d_y    ``dx, dy``             pivot diagonals of the top-right panel (Eq. 1)
α_x, α_y    ``ax, ay``             their initial angles (Eq. 2)
ε_x, ε_y    ``eps_x, eps_y``       cell strains (Eq. 3)
ν           ``nu``                 ``-eps_y / eps_x`` (NaN where ``eps_x == 0``)
h_i         ``h``                  pop-up heights (Eq. 4)
A_i         ``A``                  opening areas ``h a sin(λ-θ)`` (Eq. 5)
θ*          ``theta_star``         θ of maximum positive ε_x (closed form)
==========  =====================  ===============================================

Values outside the valid range ``0 <= θ <= min λ`` are NaN (there is no rigid motion
there). The closed forms describe a real motion only for designs with the global
mechanism (:func:`kiriskin.design.global_mechanism`); the design-level wrappers carry
that flag.

>>> import numpy as np
>>> s = max_strain_state(0.0, 0.0, np.full(4, 0.3), np.full(4, np.pi / 4))
>>> round(float(s.theta_star), 4), round(float(s.eps_x), 4), round(float(s.nu), 3)
(0.3805, 0.077, -1.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.batch import flatten, for_blocks, min_last
from kiriskin.design import Design, Designs, design_args, is_design

#: Chunk size (designs) for :func:`max_strain_state`: keeps temporaries in cache.
DEFAULT_CHUNK = 65_536


def diagonals(wx, wy, l, Lx=1.0, Ly=1.0):  # noqa: E741
    """Pivot diagonals ``dx, dy`` and angles ``ax, ay`` (paper Eqs. 1, 2)."""
    l = np.asarray(l, dtype=float)  # noqa: E741
    Lx = np.asarray(Lx, dtype=float)
    Ly = np.asarray(Ly, dtype=float)
    cy = Ly - 2.0 * np.asarray(wy, dtype=float) - l[..., 0] - l[..., 2]
    cx = 2.0 * np.asarray(wx, dtype=float) + l[..., 1] + l[..., 3] - Lx
    return np.hypot(Lx, cy), np.hypot(Ly, cx), np.arctan2(cy, Lx), np.arctan2(cx, Ly)


def theta_max(lam):
    """Upper end of the valid range ``min_i λ_i`` (the first hinge folds flat there)."""
    return np.min(np.asarray(lam, dtype=float), axis=-1)


def _outside(theta, tmax):
    return (theta < 0) | (theta > tmax)


def _lever_arms(wx, wy, l, Lx, Ly):  # noqa: E741
    """``cy = dx sin αx`` and ``cx = dy sin αy`` of Eqs. (1)-(2)."""
    l = np.asarray(l, dtype=float)  # noqa: E741
    cy = np.asarray(Ly, dtype=float) - 2.0 * np.asarray(wy, dtype=float) - l[..., 0] - l[..., 2]
    cx = 2.0 * np.asarray(wx, dtype=float) + l[..., 1] + l[..., 3] - np.asarray(Lx, dtype=float)
    return cy, cx


def _strains_from_arms(theta, cy, cx, Lx, Ly):
    # dx cos(ax - θ) = Lx cos θ + cy sin θ, so eq. (3) is exactly 0 at θ = 0; cos θ - 1 = -2 sin²(θ/2)
    s, c1 = np.sin(theta), -2.0 * np.sin(0.5 * theta) ** 2
    return c1 + (cy / Lx) * s, c1 - (cx / Ly) * s


def strains(theta, wx, wy, l, Lx=1.0, Ly=1.0, lam=None):  # noqa: E741
    """Cell strains ``(eps_x, eps_y)`` at θ (paper Eq. 3).

    Evaluated as ``εx = cos θ - 1 + (cy/Lx) sin θ`` with ``cy = dx sin αx`` (and likewise
    for εy), which equals Eq. (3) and is exactly zero at θ = 0. With ``lam`` given, θ
    outside ``[0, min λ]`` gives NaN.
    """
    theta = np.asarray(theta, dtype=float)
    Lx = np.asarray(Lx, dtype=float)
    Ly = np.asarray(Ly, dtype=float)
    cy, cx = _lever_arms(wx, wy, l, Lx, Ly)
    ex, ey = _strains_from_arms(theta, cy, cx, Lx, Ly)
    if lam is not None:
        bad = _outside(theta, theta_max(lam))
        ex = np.where(bad, np.nan, ex)
        ey = np.where(bad, np.nan, ey)
    return ex, ey


def poisson_ratio(eps_x, eps_y):
    """``ν = -ε_y/ε_x``; NaN where ``ε_x == 0`` (undefined), never a warning."""
    eps_x = np.asarray(eps_x, dtype=float)
    eps_y = np.asarray(eps_y, dtype=float)
    zero = eps_x == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        nu = -eps_y / np.where(zero, 1.0, eps_x)
    return np.where(zero, np.nan, nu)


def _cos_ratio_sq(theta, lam):
    with np.errstate(invalid="ignore"):
        return (np.cos(lam) / np.cos(lam - theta)) ** 2


def popup_height(theta, l, lam):  # noqa: E741
    """Pop-up tip height ``h = ℓ sqrt(1 - cos²λ / cos²(λ-θ))`` (paper Eq. 4); NaN outside ``[0, λ]``."""
    theta = np.asarray(theta, dtype=float)
    l = np.asarray(l, dtype=float)  # noqa: E741
    lam = np.asarray(lam, dtype=float)
    bad = (theta < 0) | (theta > lam)
    r = _cos_ratio_sq(theta, lam)
    with np.errstate(invalid="ignore"):
        h = l * np.sqrt(np.clip(1.0 - r, 0.0, None))
    return np.where(bad, np.nan, h)


def opening_area(theta, l, lam, h=None):  # noqa: E741
    """Opening area ``A = h · (ℓ / cos λ) · sin(λ - θ)`` (paper Eq. 5); NaN outside ``[0, λ]``."""
    theta = np.asarray(theta, dtype=float)
    lam = np.asarray(lam, dtype=float)
    if h is None:
        h = popup_height(theta, l, lam)
    return h * (np.asarray(l, dtype=float) / np.cos(lam)) * np.sin(lam - theta)


@dataclass(frozen=True)
class KinematicState:
    """Kinematic state arrays at given θ (``h``, ``A`` have a trailing axis of 4)."""

    theta: np.ndarray
    eps_x: np.ndarray
    eps_y: np.ndarray
    nu: np.ndarray
    h: np.ndarray
    A: np.ndarray
    mechanism: bool | np.ndarray = True


@dataclass(frozen=True, kw_only=True)
class MaxStrainState:
    """State of maximum positive ε_x; where ``positive`` is False every value is NaN."""

    theta_star: np.ndarray
    eps_x: np.ndarray
    eps_y: np.ndarray
    nu: np.ndarray
    h: np.ndarray
    A: np.ndarray
    positive: np.ndarray
    theta_max: np.ndarray
    mechanism: bool | np.ndarray = True


def state(theta, wx, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0) -> KinematicState:  # noqa: E741
    """All closed-form quantities at θ (absolute units), broadcast over designs and θ.

    ``theta`` broadcasts against the design arrays ``wx, wy`` and ``l[..., 0]``;
    ``h`` and ``A`` get a trailing hinge axis. ``wx`` may be a design or a
    :class:`~kiriskin.design.Designs` instead of the arrays (results stay absolute).
    """
    if is_design(wx):
        _, wx, wy, l, lam, Lx, Ly = design_args(wx, absolute=True)  # noqa: E741
    theta = np.asarray(theta, dtype=float)
    lam = np.asarray(lam, dtype=float)
    ex, ey = strains(theta, wx, wy, l, Lx, Ly, lam=lam)
    h = popup_height(theta[..., None], l, lam)
    A = opening_area(theta[..., None], l, lam, h=h)
    return KinematicState(theta, ex, ey, poisson_ratio(ex, ey), h, A)


def _max_state_block(wx, wy, l, lam, Lx, Ly):  # noqa: E741
    cy, cx = _lever_arms(wx, wy, l, Lx, Ly)
    tmax = min_last(lam)
    positive = cy > 0  # αx > 0
    ts = np.where(positive, np.minimum(np.arctan2(cy, Lx), tmax), np.nan)
    ex, ey = _strains_from_arms(ts, cy, cx, Lx, Ly)
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = -ey / ex
    t = ts[..., None]
    phi = lam - t
    c = np.cos(lam)
    with np.errstate(invalid="ignore"):
        ratio = c / np.cos(phi)
        h = l * np.sqrt(np.clip(1.0 - ratio * ratio, 0.0, None))
        A = h * (l / c) * np.sin(phi)
    return ts, ex, ey, nu, h, A, positive, tmax


def max_strain_state(wx, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0, *, chunk: int = DEFAULT_CHUNK,  # noqa: E741
                     workers: int = 1) -> MaxStrainState:
    """State of maximum positive ε_x in closed form, for any batch of designs.

    ``θ* = α_x`` if ``0 < α_x <= min λ``, ``θ* = min λ`` if ``α_x > min λ``; for
    ``α_x <= 0`` there is no positive ε_x (``positive`` False, values NaN). The batch
    is processed in chunks of ``chunk`` designs so that temporaries stay in cache;
    ``workers > 1`` spreads the chunks over threads (numpy releases the GIL). ``wx`` may
    be a design or a :class:`~kiriskin.design.Designs` instead (results stay absolute).
    """
    if is_design(wx):
        _, wx, wy, l, lam, Lx, Ly = design_args(wx, absolute=True)  # noqa: E741
    f = flatten(wx, wy, l, lam, Lx, Ly)
    n = f.n
    out = [np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty((n, 4)), np.empty((n, 4)),
           np.empty(n, dtype=bool), np.empty(n)]

    def run(s, e):
        for o, r in zip(out, _max_state_block(*f.block(s, e))):
            o[s:e] = r

    for_blocks(n, chunk, run, workers)
    shape = f.shape
    shaped = [o.reshape(shape + o.shape[1:]) for o in out]
    return MaxStrainState(**dict(zip(("theta_star", "eps_x", "eps_y", "nu", "h", "A", "positive", "theta_max"),
                                     shaped)))


# ------------------------------------------------------------------ design level
def design_arrays(design):
    """Absolute ``(wx, wy, l, lam, Lx, Ly)`` of a design (floats, 4-arrays) or of a
    :class:`~kiriskin.design.Designs` (arrays); :meth:`Designs.absolute` is the one rule."""
    if isinstance(design, Design):
        return (design.wx_abs, design.wy_abs, np.array(design.l_abs), np.array(design.lam), design.Lx, design.Ly)
    return Designs.of(design).absolute()


def _normalisers(design):
    d = Designs.of(design)
    return d.hinge_scale, d.Lx * d.Ly


def _mechanism(design):
    return design.has_global_mechanism if isinstance(design, Design) else Designs.of(design).mechanism


def design_state(design, theta) -> KinematicState:
    """Kinematic state of a design (or a :class:`~kiriskin.design.Designs`) at θ, with
    **normalised** ``h̄ = h/L`` and ``Ā = A/(Lx Ly)``."""
    wx, wy, l, lam, Lx, Ly = design_arrays(design)  # noqa: E741
    s = state(theta, wx, wy, l, lam, Lx, Ly)
    hs, area = _normalisers(design)
    return KinematicState(s.theta, s.eps_x, s.eps_y, s.nu, s.h / hs, s.A / area[..., None] if np.ndim(area)
                          else s.A / area, _mechanism(design))


def design_max_state(design) -> MaxStrainState:
    """State of maximum positive ε_x of a design (or batch), normalised like :func:`design_state`."""
    wx, wy, l, lam, Lx, Ly = design_arrays(design)  # noqa: E741
    s = max_strain_state(wx, wy, l, lam, Lx, Ly)
    hs, area = _normalisers(design)
    A = s.A / area[..., None] if np.ndim(area) else s.A / area
    return MaxStrainState(theta_star=s.theta_star, eps_x=s.eps_x, eps_y=s.eps_y, nu=s.nu, h=s.h / hs, A=A,
                          positive=s.positive, theta_max=s.theta_max, mechanism=_mechanism(design))
