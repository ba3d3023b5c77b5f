"""Compliant foundations under a rigid counter-surface: the linear Winkler layer (the paper's foam),
a crushable foam and a foam of a measured stress–strain curve.

Every foundation is a layer of thickness ``t`` (mm) of independent springs whose uniaxial
compressive stress is ``σ(ε)`` (MPa) at the nominal strain ``ε = δ/t`` of a penetration ``δ``
(mm). Lumped on the contact nodes with tributary areas ``A_i`` (mm²), the normal force of node
``i`` is ``f_i(δ) = A_i σ(δ/t)`` (N) and its stiffness ``f_i'(δ) = A_i σ'(δ/t)/t`` (N/mm); the
stored energy is ``A_i t ∫₀^ε σ dε`` (N·mm). The penetration is the foam's physical compression,
not an error to be closed, so a foundation is used with ``method="penalty"``.

* :class:`Winkler` — ``σ = E ε``: the linear case, a node-to-surface penalty ``κ_i = E A_i / t``.
* :class:`CrushableFoam` — elastic rise, plateau of cell collapse, densification that diverges as
  ``ε → 1`` (Avalle, Belingardi & Montanini 2001).
* :class:`TabulatedFoam` — a measured curve, interpolated monotonically (PCHIP), continued past its
  last point so that ``ε → 1`` stays unreachable.

The nonlinear laws are evaluated up to :data:`CRUSH_LIMIT`; beyond it they continue linearly with
the slope they have there, so the force stays finite and C¹ and pushes an overshooting Newton
iterate back. A converged state gets there only under a stress above the law's at the limit
(about 10⁴ plateaus for the crushable law's defaults; for a curve, what its continuation gives).
``ContactSetup.kappa`` is always the initial stiffness ``E A_i / t`` (``E = σ'(0)``): it sets the
tangential penalty.

>>> w = Winkler(thickness=10.0, modulus=0.05)
>>> float(w.stiffness(4.0))
0.02
>>> foam = CrushableFoam(thickness=10.0, modulus=0.05, plateau=0.01)
>>> round(float(foam.stress(0.5)), 4)  # near the plateau
0.0093
>>> round(float(foam.stress(0.9)) / foam.plateau, 2)  # the densification term doubles it at ε_D
1.99
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kiriskin.errors import bad_value

#: Nominal strain up to which a nonlinear law is evaluated; past it the law continues linearly (C¹).
CRUSH_LIMIT: float = 0.999
#: Gauss–Legendre points of the crushable law's strain energy (in ``u = -ln(1 - ε)``, where the
#: integrand is smooth up to the crush limit).
ENERGY_QUADRATURE_POINTS: int = 64
#: Strains at which the crushable law's slope is checked positive when ``shape > 0`` (its first term
#: then falls past ``ε = 1/(1 + m)`` and the densification term must outgrow it).
MONOTONE_CHECK_POINTS: int = 4001
#: A measured curve needs at least this many points, the origin included.
MIN_CURVE_POINTS: int = 3


def _real(v) -> bool:
    """``v`` is a finite real number (numpy scalars included, booleans not)."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and bool(np.isfinite(v))


def _positive_number(key: str, v) -> None:
    if not (_real(v) and v > 0):
        raise bad_value(key, f"{key} > 0", v)


class Foundation:
    """The interface of every foundation (see the module docstring).

    A subclass has ``thickness`` (mm) and ``modulus`` (MPa, the initial slope ``σ'(0)``) and
    implements ``_law(x)``, the stress and its slope at strains ``0 <= x <= CRUSH_LIMIT``, and
    ``_law_energy(x)``, ``∫₀^x σ dε``; ``linear`` is True for :class:`Winkler` only.
    """

    linear: bool = False
    #: True when the points' forces are coupled (:class:`~kiriskin.sim.contact.pasternak.Pasternak`): they
    #: come from one solve over the points, not from this per-point law
    coupled: bool = False
    thickness: float
    modulus: float

    def _law(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _law_energy(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def response(self, strain) -> tuple[np.ndarray, np.ndarray]:
        """``σ(ε)`` (MPa) and ``σ'(ε)`` at nominal strains ``ε``: zero for ``ε <= 0``, the law up to
        :data:`CRUSH_LIMIT`, its linear continuation beyond."""
        e = np.asarray(strain, dtype=float)
        x = np.clip(e, 0.0, CRUSH_LIMIT)
        s, ds = self._law(x)
        return s + ds * np.maximum(e - x, 0.0), np.where(e > 0, ds, 0.0)

    def stress(self, strain) -> np.ndarray:
        """Compressive stress ``σ(ε)`` (MPa) at nominal strains ``ε``."""
        return self.response(strain)[0]

    def tangent(self, strain) -> np.ndarray:
        """Slope ``σ'(ε)`` (MPa) at nominal strains ``ε``."""
        return self.response(strain)[1]

    def strain_energy(self, strain) -> np.ndarray:
        """``∫₀^ε σ dε`` (MPa = N·mm/mm³) at nominal strains ``ε`` (zero for ``ε <= 0``)."""
        e = np.asarray(strain, dtype=float)
        x = np.clip(e, 0.0, CRUSH_LIMIT)
        s, ds = self._law(x)
        over = np.maximum(e - CRUSH_LIMIT, 0.0)
        return self._law_energy(x) + s * over + 0.5 * ds * over**2

    def stiffness(self, area) -> np.ndarray:
        """Initial normal stiffness per node ``E A / t`` (N/mm) of tributary areas ``area`` (mm²)."""
        return self.modulus * np.asarray(area, dtype=float) / self.thickness

    def pressure(self, penetration) -> np.ndarray:
        """Normal pressure ``σ(δ/t)`` (MPa) at penetrations ``δ`` (mm)."""
        return self.stress(np.asarray(penetration, dtype=float) / self.thickness)

    def normal(self, area, penetration) -> tuple[np.ndarray, np.ndarray]:
        """Normal force ``A σ(δ/t)`` (N) and its derivative ``A σ'(δ/t)/t`` (N/mm) per node."""
        a = np.asarray(area, dtype=float)
        s, ds = self.response(np.asarray(penetration, dtype=float) / self.thickness)
        return a * s, a * ds / self.thickness

    def force(self, area, penetration) -> np.ndarray:
        """Normal force ``A σ(δ/t)`` (N) per node."""
        return self.normal(area, penetration)[0]

    def force_derivative(self, area, penetration) -> np.ndarray:
        """``d f/d δ = A σ'(δ/t)/t`` (N/mm) per node."""
        return self.normal(area, penetration)[1]

    def energy(self, area, penetration) -> np.ndarray:
        """Stored energy ``A t ∫₀^{δ/t} σ dε`` (N·mm) per node."""
        return (np.asarray(area, dtype=float) * self.thickness
                * self.strain_energy(np.asarray(penetration, dtype=float) / self.thickness))

    def describe(self) -> str:  # pragma: no cover - every foundation has its own
        raise NotImplementedError


@dataclass(frozen=True)
class Winkler(Foundation):
    """Winkler layer: ``thickness`` (mm) and ``modulus`` (MPa = N/mm²); ``σ = E ⟨ε⟩``, no limit."""

    thickness: float
    modulus: float
    linear = True

    def __post_init__(self) -> None:
        for key in ("thickness", "modulus"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise bad_value(key, f"{key} > 0", v)

    def pressure(self, penetration) -> np.ndarray:
        """Normal pressure ``E ⟨δ⟩ / t`` (MPa) at penetrations ``δ`` (mm)."""
        return self.modulus * np.maximum(np.asarray(penetration, dtype=float), 0.0) / self.thickness

    def response(self, strain) -> tuple[np.ndarray, np.ndarray]:
        e = np.asarray(strain, dtype=float)
        return self.modulus * np.maximum(e, 0.0), np.where(e > 0, self.modulus, 0.0)

    def strain_energy(self, strain) -> np.ndarray:
        return 0.5 * self.modulus * np.maximum(np.asarray(strain, dtype=float), 0.0) ** 2

    def normal(self, area, penetration) -> tuple[np.ndarray, np.ndarray]:
        """``κ ⟨δ⟩`` and ``κ`` (``0`` out of contact), ``κ = E A / t``: the penalty law."""
        k = self.stiffness(area)
        d = np.asarray(penetration, dtype=float)
        return k * np.maximum(d, 0.0), np.where(d > 0, k, 0.0)

    def describe(self) -> str:
        return f"Winkler E {self.modulus:g} MPa, t {self.thickness:g} mm"


@dataclass(frozen=True)
class CrushableFoam(Foundation):
    """A crushable foam: Avalle, Belingardi & Montanini, "Characterization of polymeric structural
    foams under compressive impact loading by means of energy-absorption diagram", *Int. J. Impact
    Eng.* 25 (2001), their phenomenological law of the compressive curve::

        σ(ε) = A (1 − exp(−(E/A) ε (1 − ε)^m)) + B (ε / (1 − ε))^n

    ``thickness`` t (mm); ``modulus`` E (MPa), the initial slope ``σ'(0) = E`` (``n > 1``); ``plateau``
    A (MPa), the collapse stress of the cells the first term rises to; ``densification_strain``
    ``ε_D`` (Gibson & Ashby, *Cellular Solids*, 2nd ed., 1997, Ch. 5: ``ε_D ≈ 1 − 1.4 ρ*/ρ_s``),
    which sets ``B = A ((1 − ε_D)/ε_D)^n`` so that the densification term equals the plateau at
    ``ε_D`` (the stress has doubled there); ``exponent`` n > 1 of the densification; ``shape`` m >= 0
    (0: a flat plateau; m > 0 lets the first term fall in densification, as Avalle et al. fit it; the
    law is refused unless its slope stays positive). The law is C∞ on ``0 < ε < 1``, increasing,
    and diverges as ``ε → 1`` like ``B (1 − ε)^(−n)``: the penetration never reaches the thickness
    below :data:`CRUSH_LIMIT` (beyond it, see the module docstring).
    """

    thickness: float
    modulus: float
    plateau: float
    densification_strain: float = 0.9
    exponent: float = 2.0
    shape: float = 0.0

    def __post_init__(self) -> None:
        for key in ("thickness", "modulus", "plateau"):
            _positive_number(key, getattr(self, key))
        eD = self.densification_strain
        if not (_real(eD) and 0 < eD < 1):
            raise bad_value("densification_strain", "0 < densification_strain < 1", eD)
        if not (_real(self.exponent) and self.exponent > 1):
            raise bad_value("exponent", "exponent > 1 (the initial slope is then the modulus)", self.exponent)
        if not (_real(self.shape) and self.shape >= 0):
            raise bad_value("shape", "shape >= 0", self.shape)
        if self.shape > 0:
            u = np.linspace(0.0, -np.log1p(-CRUSH_LIMIT), MONOTONE_CHECK_POINTS)[1:]
            slope = self._law(-np.expm1(-u))[1]
            if not np.all(slope > 0):
                bad = float(-np.expm1(-u[np.argmin(slope)]))
                raise bad_value("shape", f"a slope σ'(ε) > 0 on 0 < ε < 1 (negative at ε = {bad:.3g}: lower "
                                "shape or raise the densification)", self.shape)

    @property
    def densification(self) -> float:
        """Avalle et al.'s ``B`` (MPa)."""
        r = (1.0 - self.densification_strain) / self.densification_strain
        return self.plateau * r**self.exponent

    def _law(self, x):
        E, A, B, n, m = self.modulus, self.plateau, self.densification, self.exponent, self.shape
        one = 1.0 - x
        arg = (E / A) * x * one**m
        ex = np.exp(-arg)
        q = x / one
        s = A * -np.expm1(-arg) + B * q**n
        ds = E * one ** (m - 1.0) * (1.0 - (1.0 + m) * x) * ex + n * B * q ** (n - 1.0) / one**2
        return s, ds

    def _law_energy(self, x):
        # ∫₀^x σ dε with ε = 1 - exp(-u): ∫₀^U σ(1 - e^-u) e^-u du, U = -ln(1 - x), Gauss–Legendre
        xi, wi = np.polynomial.legendre.leggauss(ENERGY_QUADRATURE_POINTS)
        U = -np.log1p(-np.asarray(x, float))
        u = U[..., None] * (0.5 * (xi + 1.0))
        e = -np.expm1(-u)
        return 0.5 * U * np.sum(wi * self._law(e)[0] * np.exp(-u), axis=-1)

    def describe(self) -> str:
        return (f"crushable (Avalle 2001) E {self.modulus:g} MPa, plateau {self.plateau:g} MPa, "
                f"densification strain {self.densification_strain:g}, n {self.exponent:g}, m {self.shape:g}, "
                f"t {self.thickness:g} mm")


@dataclass(frozen=True)
class TabulatedFoam(Foundation):
    """A foam of a measured uniaxial compression curve: ``strains`` (-) and ``stresses`` (MPa), both
    strictly increasing, from ``(0, 0)`` (prepended when the first strain is positive), the last
    strain below :data:`CRUSH_LIMIT`; ``thickness`` (mm); ``source`` names the curve in errors.

    Between the points: the monotone cubic Hermite interpolant (PCHIP, Fritsch–Carlson; scipy's
    ``PchipInterpolator``), C¹ and increasing, with its exact derivative. Past the last point
    ``(ε_L, σ_L)``, slope ``s_L`` (the interpolant's there, > 0): the hyperbola
    ``σ = σ_L + s_L (1 − ε_L)(ε − ε_L)/(1 − ε)``, C¹ at ``ε_L``, increasing, diverging as ``ε → 1``
    (then the linear continuation past :data:`CRUSH_LIMIT`). ``modulus`` is the interpolant's slope
    at 0 (required > 0).
    """

    thickness: float
    strains: tuple
    stresses: tuple
    source: str = "curve"
    modulus: float = field(init=False, repr=False)
    _pchip: object = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import PchipInterpolator

        _positive_number("thickness", self.thickness)
        src = self.source
        eps = np.asarray(self.strains, dtype=float).reshape(-1)
        sig = np.asarray(self.stresses, dtype=float).reshape(-1)
        if eps.shape != sig.shape:
            raise bad_value(f"{src}: strain, stress", "as many strains as stresses", (eps.size, sig.size))
        for name, col, v in (("strain", 1, eps), ("stress", 2, sig)):
            if not np.all(np.isfinite(v)):
                i = int(np.flatnonzero(~np.isfinite(v))[0])
                raise bad_value(f"{src}: {name} (column {col})", "finite values", f"{v[i]} at point {i + 1}")
            if np.any(v < 0):
                i = int(np.flatnonzero(v < 0)[0])
                raise bad_value(f"{src}: {name} (column {col})", "values >= 0", f"{v[i]:g} at point {i + 1}")
        if eps.size and eps[0] == 0.0 and sig[0] != 0.0:
            raise bad_value(f"{src}: stress (column 2)", "stress 0 at strain 0 (the curve starts at (0, 0))",
                            float(sig[0]))
        if not (eps.size and eps[0] == 0.0):
            eps, sig = np.r_[0.0, eps], np.r_[0.0, sig]
        if eps.size < MIN_CURVE_POINTS:
            raise bad_value(f"{src}: strain, stress", f"at least {MIN_CURVE_POINTS} points with (0, 0)",
                            f"{eps.size} points")
        for name, col, v in (("strain", 1, eps), ("stress", 2, sig)):
            bad = np.flatnonzero(np.diff(v) <= 0)
            if len(bad):
                i = int(bad[0]) + 1
                raise bad_value(f"{src}: {name} (column {col})", f"{name} strictly increasing along the curve",
                                f"{v[i]:g} after {v[i - 1]:g} (at strain {eps[i]:g})")
        if not eps[-1] < CRUSH_LIMIT:
            raise bad_value(f"{src}: strain (column 1)", f"a last strain < {CRUSH_LIMIT:g} (the thickness is "
                            "reached at strain 1)", float(eps[-1]))
        p = PchipInterpolator(eps, sig, extrapolate=False)
        d0, dL = (float(v) for v in p.derivative()(eps[[0, -1]]))
        if not d0 > 0:
            raise bad_value(f"{src}: stress (column 2)", "a positive initial slope of the interpolated curve "
                            "(add points of the elastic rise)", d0)
        if not dL > 0:
            raise bad_value(f"{src}: stress (column 2)", "a positive slope at the last point (end the curve "
                            "on a rising branch)", dL)
        object.__setattr__(self, "strains", tuple(eps.tolist()))
        object.__setattr__(self, "stresses", tuple(sig.tolist()))
        object.__setattr__(self, "modulus", d0)
        object.__setattr__(self, "_pchip", (p, p.derivative(), p.antiderivative(), float(eps[-1]),
                                            float(sig[-1]), dL))

    @classmethod
    def from_csv(cls, path, thickness: float) -> "TabulatedFoam":
        """The curve of a CSV file: two columns, strain (-) and stress (MPa); an optional header row,
        blank lines and ``#`` comments are skipped. Errors name the file, the column and the condition."""
        import csv

        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8-sig")
        except OSError as exc:
            raise bad_value("foam curve", "a readable CSV file", str(path)) from exc
        rows = [(k + 1, r) for k, r in enumerate(csv.reader(text.splitlines()))
                if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
        out = []
        for j, (line, r) in enumerate(rows):
            if len(r) != 2:
                raise bad_value(f"{path}: line {line}", "two columns: strain [-], stress [MPa]", r)
            try:
                out.append((float(r[0]), float(r[1])))
            except ValueError:
                if j == 0:  # a header
                    continue
                col = 1 if _not_float(r[0]) else 2
                raise bad_value(f"{path}: {('strain', 'stress')[col - 1]} (column {col}), line {line}",
                                "a number", r[col - 1]) from None
        a = np.array(out, dtype=float).reshape(-1, 2)
        return cls(thickness=thickness, strains=tuple(a[:, 0].tolist()), stresses=tuple(a[:, 1].tolist()),
                   source=str(path))

    def _law(self, x):
        p, dp, _, eL, sL, dL = self._pchip
        inside = x <= eL
        xi = np.minimum(x, eL)
        s_in, ds_in = p(xi), dp(xi)
        one = 1.0 - x
        c = dL * (1.0 - eL)
        s_out = sL + c * (x - eL) / one
        ds_out = c * (1.0 - eL) / one**2
        return np.where(inside, s_in, s_out), np.where(inside, ds_in, ds_out)

    def _law_energy(self, x):
        _, _, P, eL, sL, dL = self._pchip
        xi = np.minimum(x, eL)
        w_in = P(xi)
        h = np.maximum(x - eL, 0.0)
        c = dL * (1.0 - eL)
        w_out = sL * h + c * ((1.0 - eL) * np.log((1.0 - eL) / (1.0 - eL - h)) - h)
        return w_in + w_out

    def describe(self) -> str:
        return (f"tabulated {Path(self.source).name} ({len(self.strains)} points, E {self.modulus:.3g} MPa), "
                f"t {self.thickness:g} mm")


def _not_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return True
    return False


def tributary_area(model) -> np.ndarray:
    """Tributary area (mm²) of every node: each panel's area shared equally by its vertices.

    Raises when the model has no panels (give ``Contact(area=...)`` then).
    """
    from kiriskin.errors import AnalysisError
    if not model.panels:
        raise AnalysisError("Contact.area is needed for a foundation on a model without panels")
    area = np.zeros(model.n_nodes)
    sizes = np.array([len(p) for p in model.panels])
    for k in np.unique(sizes):  # the panels of k vertices at once (the fan of _polygon_area_centroid)
        idx = np.array([p for p, n in zip(model.panels, sizes) if n == k], np.int64)
        P = model.nodes[idx]
        a = P - P.mean(axis=1, keepdims=True)
        cr = np.cross(a, np.roll(a, -1, axis=1))
        nvec = cr.sum(axis=1)
        unit = nvec / np.linalg.norm(nvec, axis=1, keepdims=True)
        A = np.abs(0.5 * np.einsum("pvi,pi->p", cr, unit))
        np.add.at(area, idx.ravel(), np.repeat(A / k, k))
    return area
