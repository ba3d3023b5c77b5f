r"""The reduced crawl: a kirigami skin stretched and released by an actuator inside it, on the ground.

A linear actuator inside the tube stretches the skin from its rest length ``L`` by a ``stroke`` and
lets it return, ``cycles`` times. Nothing holds the skin: its motion over the ground is decided by
the friction each part of it develops, forward or backward, quasi-statically.

The model
---------
The skin is a 1D body along its axis, material coordinate ``X ∈ [0, L]`` from the rear cap
(``X = 0``) to the front cap (``X = L``), cut into ``sections`` equal sections. Each section has an
axial strain ``ε(X)`` (its cells' εx; uniform by default: every section at the tube's mean strain
``u · stroke / L`` at the stroke fraction ``u ∈ [0, 1]``), hence an opening ``θ(ε)`` (the closed
form of :mod:`kiriskin.kinematics`) and a friction per unit length ``f₊(θ)`` resisting motion
forward (+x) and ``f₋(θ)`` resisting motion backward (−x) (a friction table,
:mod:`kiriskin.locomotion.table`).

A half-cycle (extension ``u: 0 → 1``, then contraction ``u: 1 → 0``) is integrated in increments of
the stroke. In an increment the strain changes by ``Δε(X)``, and the section at ``X`` moves by

``Δx(X) = D(X) + c``,   ``D(X) = ∫₀^X Δε dX'``,

where ``c`` (the rear cap's displacement) is the rigid shift the ground decides. The actuator's
force is internal; the only external forces are the friction, which (Coulomb, rate-independent)
opposes each section's motion with its full value, or takes any value in ``[−f₊, f₋]`` on a section
at rest. Quasi-static force balance, ``G(c) = ∫ (f₋ [Δx < 0] − f₊ [Δx > 0]) dX = 0``, fixes ``c``:
``G`` does not increase with ``c`` (moving every section further forward only turns backward
friction into forward), ``G(−max D) >= 0 >= G(−min D)``, so a bracketing root find (Brent) on
``[−max D, −min D]`` is robust. The **anchor** is the section at rest, ``D(s) + c = 0``. Within a
section ``D`` is linear (the sections' strains are piecewise constant), so ``G`` is continuous and
piecewise linear in ``c`` and its root is found to round-off; the friction of an increment is the
table's at the strain of the increment's middle (the opening, hence the friction, changes during
the stroke).

Closed form: uniform extension, constant friction
-------------------------------------------------
Let the body extend uniformly (``Δε`` the same everywhere, ``D(X) = Δε X``) with constant ``f₊`` and
``f₋``. The anchor ``s`` splits the body: the front ``X > s`` moves forward (``Δx = Δε (X − s) > 0``)
and is resisted by ``f₊``, the rear ``X < s`` moves backward and is resisted by ``f₋``. Balance:

``f₊ (L − s) = f₋ s``   ⇒   ``s* = L f₊ / (f₊ + f₋)`` (extension, from the rear).

In contraction (``Δε < 0``) the front moves backward and the rear forward:
``f₋ (L − s') = f₊ s'``, so ``s' = L f₋ / (f₊ + f₋)``. Over a stroke ``δ = L Σ Δε`` the rear cap
moves by ``−δ s*/L`` in extension and by ``+δ s'/L`` in contraction (``Δx(0) = −Δε s``), and the body is back
to its rest length, so every section has moved by

``Δ = δ (s' − s*) / L = δ (f₋ − f₊) / (f₊ + f₋)`` per cycle,

forward when the skin resists backward motion more (``f₋ > f₊``), with an efficiency
``Δ / δ = (f₋ − f₊)/(f₊ + f₋)`` between −1 and 1 (a perfect ratchet, ``f₊ = 0``, gives 1). Isotropic
friction gives no net motion, and swapping ``f₊`` and ``f₋`` reverses it. With friction that changes
with the opening the anchor moves during the stroke and ``Δ = ∫₀^δ (f₋ − f₊)/(f₊ + f₋) dδ`` (uniform
strain): the model integrates that in its increments (tests/test_crawl.py checks both, and a
non-uniform strain, against quadratures).

What the model leaves out: inertia (quasi-static, any actuator speed — ``frequency`` only turns the
stride into a speed), the difference of static and kinetic friction (one value per direction), the
skin's axial compliance against the friction (the strain is prescribed), and any change of the
normal load along the skin during the stroke.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import bad_value
from kiriskin.locomotion import table as T

#: Sections of the body along its axis.
SECTIONS: int = 50
#: Increments of the stroke per half-cycle (the friction is the table's at each increment's middle).
INCREMENTS: int = 32
#: Cycles and actuator frequency (Hz) of a crawl by default.
CYCLES: int = 10
FREQUENCY_HZ: float = 1.0
#: The default stroke, as a fraction of the design's mechanism range ``εx* L`` (the paper's 20 mm
#: over a 5-cell tube is half the AP's range; the SN's whole range is 19.3 mm).
DEFAULT_STROKE_FRACTION: float = 0.5
#: The anchor's root find stops at this fraction of its bracket (the spread of ``D``).
ROOT_XTOL: float = 1e-12
#: ``|efficiency|`` below which the skin does not crawl (``direction`` None): round-off of the
#: solves and of a strip's µk ratio (its Newton tolerance is 1e-6 in force).
ZERO_MOTION_TOL: float = 1e-5
#: Strain distributions of :func:`crawl`: every section at the tube's mean strain, or the strain along
#: the bar-and-hinge tube run (:mod:`kiriskin.locomotion.strain`).
STRAINS: tuple[str, ...] = ("uniform", "tube")


def section_fractions(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fractions of each section (between nodes ``j`` and ``j + 1``) where the linearly varying nodal
    values ``a`` are positive and negative (a section with ``a`` zero throughout: neither).

    >>> p, n = section_fractions(np.array([-1.0, 1.0, 3.0, 0.0, 0.0]))
    >>> p.tolist(), n.tolist()
    ([0.5, 1.0, 1.0, 0.0], [0.5, 0.0, 0.0, 0.0])
    """
    a0, a1 = a[:-1], a[1:]
    da = a1 - a0
    flat = da == 0
    safe = np.where(flat, 1.0, da)
    pos = np.where(flat, (a0 > 0).astype(float), (np.maximum(a1, 0.0) - np.maximum(a0, 0.0)) / safe)
    neg = np.where(flat, (a0 < 0).astype(float), (np.maximum(-a0, 0.0) - np.maximum(-a1, 0.0)) / safe)
    return pos + 0.0, neg + 0.0  # no signed zeros


def net_friction(c: float, D: np.ndarray, dX: np.ndarray, f_fwd: np.ndarray, f_bwd: np.ndarray) -> float:
    """Total friction (N, +x) on the body when the sections move by ``D + c``: ``G(c)`` of the module
    docstring, which does not increase with ``c``."""
    pos, neg = section_fractions(D + c)
    return float(np.dot(dX, f_bwd * neg - f_fwd * pos))


def anchor_shift(D: np.ndarray, dX: np.ndarray, f_fwd: np.ndarray, f_bwd: np.ndarray) -> float:
    """The rigid shift ``c`` of force balance, ``G(c) = 0``, by Brent's method on ``[−max D, −min D]``."""
    from scipy.optimize import brentq

    lo, hi = -float(D.max()), -float(D.min())
    if hi <= lo:  # no strain change: nothing moves
        return lo
    g_lo, g_hi = (net_friction(c, D, dX, f_fwd, f_bwd) for c in (lo, hi))
    if g_lo <= 0.0:
        return lo
    if g_hi >= 0.0:
        return hi
    return float(brentq(net_friction, lo, hi, args=(D, dX, f_fwd, f_bwd), xtol=ROOT_XTOL * (hi - lo)))


@dataclass(frozen=True)
class CrawlResult:
    """A crawl: ``time_s`` (T,), node positions ``x_mm`` (T, sections + 1; rear cap first) and the
    sections' ``strain`` (T, sections) at every increment of every half-cycle; ``anchor_extend`` and
    ``anchor_contract`` (cycles × increments) the anchor's place (fraction of ``L`` from the rear:
    the share of the body moving backward in extension, forward in contraction) in each increment."""

    length_mm: float
    stroke_mm: float
    cycles: int
    frequency_hz: float
    time_s: np.ndarray
    x_mm: np.ndarray
    strain: np.ndarray
    anchor_extend: np.ndarray
    anchor_contract: np.ndarray
    assumptions: tuple[str, ...] = ()
    theta: np.ndarray | None = field(default=None, compare=False)

    @property
    def mid_mm(self) -> np.ndarray:
        """Position of the skin's middle (material ``X = L/2``) over time."""
        n = self.x_mm.shape[1] - 1
        return 0.5 * (self.x_mm[:, n // 2] + self.x_mm[:, (n + 1) // 2])

    @property
    def displacement_per_cycle_mm(self) -> float:
        """Net displacement per cycle (mm, +x forward): the middle's over the run, over the cycles."""
        mid = self.mid_mm
        return float((mid[-1] - mid[0]) / self.cycles)

    @property
    def efficiency(self) -> float:
        """Net displacement per cycle over the stroke."""
        return self.displacement_per_cycle_mm / self.stroke_mm

    @property
    def direction(self) -> str | None:
        """``"+x"`` or ``"-x"``; ``None`` when ``|efficiency| < ZERO_MOTION_TOL`` (no net crawl)."""
        e = self.efficiency
        return None if abs(e) < ZERO_MOTION_TOL else ("+x" if e > 0 else "-x")

    @property
    def speed_mm_s(self) -> float:
        return self.displacement_per_cycle_mm * self.frequency_hz

    @property
    def anchor_fraction_extend(self) -> float:
        """Mean anchor place over the extension strokes (fraction of ``L`` from the rear)."""
        return float(np.mean(self.anchor_extend))

    @property
    def anchor_fraction_contract(self) -> float:
        return float(np.mean(self.anchor_contract))

    def summary(self, design: str, medium: str) -> dict:
        """The JSON record of ``kiriskin crawl --json``."""
        return {"design": design, "medium": medium, "stroke_mm": float(self.stroke_mm), "cycles": int(self.cycles),
                "displacement_per_cycle_mm": self.displacement_per_cycle_mm, "efficiency": self.efficiency,
                "direction": self.direction, "anchor_fraction_extend": self.anchor_fraction_extend,
                "anchor_fraction_contract": self.anchor_fraction_contract, "speed_mm_s": self.speed_mm_s,
                "assumptions": list(self.assumptions)}


def _count(name: str, v, low: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
        raise bad_value(name, f"an integer >= {low}", v)
    return int(v)


def crawl_body(length_mm: float, strain_at: Callable, friction_at: Callable, *, sections: int = SECTIONS,
               cycles: int = CYCLES, increments: int = INCREMENTS, frequency_hz: float = FREQUENCY_HZ,
               assumptions=()) -> CrawlResult:
    """Crawl of a 1D body of rest length ``length_mm`` (module docstring).

    ``strain_at(u, X)``: the sections' axial strains (array like ``X``, the sections' centres in mm
    from the rear) at the stroke fraction ``u ∈ [0, 1]`` (``strain_at(0, X)`` is the rest state; the
    contraction retraces the extension's strains). ``friction_at(strain)``: ``(f_forward, f_backward)``
    per mm of each section (N/mm) at those strains."""
    sections = _count("sections", sections)
    cycles = _count("cycles", cycles)
    increments = _count("increments", increments)
    if not (np.isfinite(length_mm) and length_mm > 0):
        raise bad_value("length_mm", "> 0 and finite", length_mm)
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise bad_value("frequency", "> 0 and finite (Hz)", frequency_hz)
    from kiriskin import limits

    n_states = 1 + 2 * increments * cycles
    limits.check("rows", n_states, "crawl: the states of the run, 1 + 2 x increments x cycles")
    limits.check("elements", n_states * sections, "crawl: the section states of the run, states x sections")
    nodes = np.linspace(0.0, float(length_mm), sections + 1)
    dX = np.diff(nodes)
    centres = 0.5 * (nodes[:-1] + nodes[1:])
    u = np.linspace(0.0, 1.0, increments + 1)
    eps = np.array([np.broadcast_to(np.asarray(strain_at(v, centres), float), centres.shape) for v in u])
    mid = np.array([np.broadcast_to(np.asarray(strain_at(v, centres), float), centres.shape)
                    for v in 0.5 * (u[:-1] + u[1:])])
    # one half-cycle's increments (rate-independent: every cycle repeats them, shifted)
    D_ext = np.concatenate([np.zeros((increments, 1)), np.cumsum(np.diff(eps, axis=0) * dX, axis=1)], axis=1)
    fric = [friction_at(e) for e in mid]
    f_fwd = np.array([np.broadcast_to(np.asarray(f[0], float), centres.shape) for f in fric])
    f_bwd = np.array([np.broadcast_to(np.asarray(f[1], float), centres.shape) for f in fric])
    if not (np.all(np.isfinite(f_fwd) & (f_fwd >= 0)) and np.all(np.isfinite(f_bwd) & (f_bwd >= 0))):
        raise bad_value("friction", ">= 0 and finite (N per mm) at every section", (f_fwd.min(), f_bwd.min()))
    x = np.empty((n_states, sections + 1))
    strain = np.empty((n_states, sections))
    x[0] = nodes + np.concatenate([[0.0], np.cumsum(eps[0] * dX)])
    strain[0] = eps[0]
    # the moves of one cycle's increments (rate-independent: every cycle makes the same ones, from
    # wherever the last one ended): extension with u rising, then contraction through the same strains
    du_ext = np.array([D_ext[i] + anchor_shift(D_ext[i], dX, f_fwd[i], f_bwd[i]) for i in range(increments)])
    du_con = np.array([-D_ext[i] + anchor_shift(-D_ext[i], dX, f_fwd[i], f_bwd[i])
                       for i in reversed(range(increments))])
    a_one_ext = np.array([float(np.dot(dX, section_fractions(du)[1])) / length_mm for du in du_ext])
    a_one_con = np.array([float(np.dot(dX, section_fractions(du)[0])) / length_mm for du in du_con])
    a_ext = np.tile(a_one_ext, (cycles, 1))
    a_con = np.tile(a_one_con, (cycles, 1))
    moves = np.concatenate([du_ext, du_con])
    strains = np.concatenate([eps[1:], eps[-2::-1]])
    k = 0
    for c in range(cycles):
        for du, e in zip(moves, strains):
            x[k + 1], strain[k + 1] = x[k] + du, e
            k += 1
    stroke = float(np.dot(eps[-1] - eps[0], dX))
    if not stroke > 0:
        raise bad_value("stroke", "> 0 (the body must lengthen in extension)", stroke)
    time = np.arange(n_states) / (2.0 * increments * frequency_hz)
    return CrawlResult(float(length_mm), stroke, cycles, float(frequency_hz), time, x, strain, a_ext.ravel(),
                       a_con.ravel(), tuple(assumptions))


# ------------------------------------------------------------------ a design's crawl
def stroke_range_mm(design: Design, n_axial: int = T.N_AXIAL) -> float:
    """The largest stroke of the design's mechanism: ``εx* L`` (mm) of a tube of ``n_axial`` cells."""
    T.require_mechanism(design)
    return float(T.strain_of_theta(design, T.theta_star(design))) * T.tube_length_mm(design, n_axial)


def default_stroke_mm(design: Design, n_axial: int = T.N_AXIAL) -> float:
    """:data:`DEFAULT_STROKE_FRACTION` of :func:`stroke_range_mm`."""
    return DEFAULT_STROKE_FRACTION * stroke_range_mm(design, n_axial)


def check_stroke(design: Design, stroke_mm: float, n_axial: int = T.N_AXIAL, *, name: str = "stroke_mm") -> float:
    """``stroke_mm`` if it lies in ``(0, εx* L]``; else an error naming ``name`` and the range."""
    top = stroke_range_mm(design, n_axial)
    length = T.tube_length_mm(design, n_axial)
    v = float(stroke_mm)
    if not (np.isfinite(v) and 0 < v <= top * (1 + 1e-12)):
        raise bad_value(name, f"0 < stroke <= {top:.4g} mm (the mechanism range of {design.label()}: εx* = "
                        f"{top / length:.4g} over the {length:.4g} mm tube)", stroke_mm)
    return v


def crawl(design: Design, table, stroke_mm: float | None = None, *, n_axial: int = T.N_AXIAL,
          strain="uniform", cycles: int = CYCLES, frequency_hz: float = FREQUENCY_HZ,
          sections: int = SECTIONS, increments: int = INCREMENTS) -> CrawlResult:
    """The reduced crawl of ``design``'s tube of ``n_axial`` cells on the medium of ``table`` (a
    :class:`~kiriskin.locomotion.table.FrictionTable`), ``stroke_mm`` per cycle (``None``:
    :func:`default_stroke_mm`; past :func:`stroke_range_mm` refused). ``strain``: ``"uniform"``,
    ``"tube"`` (the tube run, :func:`kiriskin.locomotion.strain.tube_strain`, run here) or a
    :class:`~kiriskin.locomotion.strain.TubeStrain` already run to this stroke."""
    from kiriskin.locomotion.strain import TubeStrain, tube_strain

    T.require_mechanism(design)
    if not isinstance(table, T.FrictionTable):
        raise bad_value("table", "a friction table (medium, assumptions, theta -> (f_forward, f_backward))",
                        type(table).__name__)
    if not isinstance(strain, TubeStrain) and strain not in STRAINS:
        raise bad_value("strain", " or ".join(repr(s) for s in STRAINS) + " or a TubeStrain", strain)
    stroke = default_stroke_mm(design, n_axial) if stroke_mm is None else check_stroke(design, stroke_mm, n_axial)
    length = T.tube_length_mm(design, n_axial)
    if strain == "tube":
        strain = tube_strain(design, stroke, n_axial=n_axial)
    if isinstance(strain, TubeStrain):
        if abs(strain.stroke_mm - stroke) > 1e-9 * stroke or abs(strain.length_mm - length) > 1e-9 * length:
            raise bad_value("strain", f"a tube run to this stroke ({stroke:.6g} mm) of this {length:.6g} mm tube",
                            (strain.stroke_mm, strain.length_mm))
        strain_at = strain
        how = (f"strain along the skin from the bar-and-hinge tube run of {strain.design.label()} to the stroke (the "
               "rings of panels; end strips rigid); the contraction retraces the opening")
    else:
        eps = stroke / length

        def strain_at(u, X):
            return np.full(X.shape, u * eps)

        how = "uniform strain: every section at the tube's mean axial strain"

    def friction_at(e):
        return table(T.theta_of_strain(design, e))

    notes = ("quasi-static: the actuator moves slowly, no inertia, friction independent of the sliding speed",
             "one friction value per direction (no difference of static and kinetic friction)", how,
             "the strain is prescribed (the skin does not stretch under the friction)")
    res = crawl_body(length, strain_at, friction_at, sections=sections, cycles=cycles, increments=increments,
                     frequency_hz=frequency_hz, assumptions=notes + tuple(table.assumptions))
    return _with_theta(res, design)


def _with_theta(res: CrawlResult, design: Design) -> CrawlResult:
    from dataclasses import replace

    return replace(res, theta=T.theta_of_strain(design, res.strain))


def closed_form(f_forward: float, f_backward: float, stroke_mm: float, length_mm: float = 1.0) -> dict:
    """The closed form of a uniformly extending body with constant friction (module docstring):
    anchors ``s*/L``, ``s'/L`` and the net displacement per cycle.

    >>> closed_form(1.0, 3.0, 20.0)
    {'anchor_fraction_extend': 0.25, 'anchor_fraction_contract': 0.75, 'displacement_per_cycle_mm': 10.0}
    """
    fp, fm = float(f_forward), float(f_backward)
    return {"anchor_fraction_extend": fp / (fp + fm), "anchor_fraction_contract": fm / (fp + fm),
            "displacement_per_cycle_mm": stroke_mm * (fm - fp) / (fp + fm)}
