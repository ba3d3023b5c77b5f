"""Parameters of a predicted drag test, their defaults and where the defaults come from.

The paper's friction test (Section 5.2, Appendix D.3) drags a tube, held open by a rod,
along a strip of rough polyethylene (PE) foam bonded to an acrylic plate at a distance ``d`` from
the tube axis, ±3 cm at 1 mm/s. Neither the foam's stiffness nor the friction coefficient is given
in the paper; the defaults below are estimates with their reasoning, and every one is a parameter
(``docs/friction.md`` shows how the prediction depends on them).

* **Foam modulus** ``FOAM_MODULUS = 0.25 MPa``: Gibson & Ashby's scaling for closed-cell foams,
  ``E*/E_s ≈ (ρ*/ρ_s)²`` (cell-edge bending, *Cellular Solids*, 2nd ed., 1997, Ch. 5), with LDPE
  ``E_s ≈ 0.2 GPa`` and a packaging foam of ~30 kg/m³ (``ρ*/ρ_s ≈ 0.033``) gives 0.22 MPa; the
  face-stretching term of closed cells adds a little.
* **Foam thickness** ``FOAM_THICKNESS = 6 mm``: a common PE foam strip; with the modulus it sets
  the Winkler stiffness ``E/t`` (pressure per mm of indentation).
* **Foam law** ``foam``: ``"linear"`` (default) the Winkler layer ``σ = E ε``; ``"crushable"`` the
  crushable foam of :class:`~kiriskin.sim.contact.CrushableFoam` (Avalle et al. 2001: elastic rise
  of slope ``E``, a plateau, densification diverging at the full thickness); or the path of a CSV
  stress–strain curve (:class:`~kiriskin.sim.contact.TabulatedFoam`). Same Gibson & Ashby reasoning
  (*Cellular Solids*, 2nd ed., 1997, Ch. 5, closed cells) for the crushable one's parameters, with
  ``ρ*/ρ_s ≈ 0.033``, LDPE ``E_s ≈ 0.2 GPa`` and yield strength ``σ_ys ≈ 10 MPa``:

  - **Plateau** ``FOAM_PLATEAU = 0.03 MPa``: the cells collapse at the lower of the elastic
    buckling stress ``σ_el* ≈ 0.05 (ρ*/ρ_s)² E_s ≈ 0.011 MPa`` and the plastic collapse stress
    ``σ_pl* ≈ σ_ys (0.3 (φ ρ*/ρ_s)^1.5 + 0.4 (1 − φ) ρ*/ρ_s)`` (0.02 to 0.05 MPa for a solid
    fraction ``φ`` in the cell edges from 1 to 0.7); past the collapse the closed cells' gas,
    compressed, adds ``p_at ε / (1 − ε − ρ*/ρ_s)`` (0.035 MPa at ε = 0.25, ``p_at = 0.1 MPa``),
    which a single plateau lumps in: 0.03 MPa, between the buckling stress and the buckling stress
    plus the gas's share at a quarter of the thickness (0.046 MPa).
  - **Densification strain** ``FOAM_DENSIFICATION_STRAIN = 0.95``: ``ε_D ≈ 1 − 1.4 ρ*/ρ_s``; the
    law's stress has doubled from its plateau there and diverges as ``ε → 1``.
* **Friction** ``MU_STATIC = 0.4``, ``MU_KINETIC = 0.3``: dry polymer on polymer (PETG on PE)
  lies between 0.2 and 0.5 in tribology handbooks; µs > µk lets stick–slip appear.
* **Roughness** of the foam (its open cut cells): random, ``ROUGHNESS_RMS = 0.15 mm`` and
  ``ROUGHNESS_CORRELATION = 1.0 mm`` — of the order of a PE foam's cell size (~1 mm).
* **Stick** regularisation ``TANGENTIAL_RATIO = 10``: the tangential penalty over the normal one.
* **Sliding between increments** ``kinetic_persists = True``: a point that slipped in a quasi-static
  increment is still sliding at the next one of its stroke (kinetic friction tests it); one that
  sticks comes to rest, and each stroke starts at rest, as does every point after a snap (an
  increment the sliding state cannot follow is tried again from rest: an inertial slip ends at rest). This is the quasi-static limit of a
  continuous drive: a contact driven through a compliance at a vanishing speed, with no inertia,
  breaks loose at ``µs N`` once and then slides on at ``µk N`` (its velocity never returns to zero,
  so static friction never re-applies); stick–slip then comes from the skin's snaps and from the
  points that do stop. ``False``: every increment starts at rest, as if the drive dwelt at each
  increment long enough for static friction to return; then every point saw-tooths at the scale
  ``(µs − µk) p / κ_t`` of the stick regularisation once the increment is below it, and the forces and
  slip events depend on the increment (docs/friction.md, *Sliding between increments*).
* **Gap** ``d``: the paper places the foam "slightly" beyond the largest half-diameter so that the
  end caps clear it (Appendix D.3's erratum, docs/friction.md: d ≈ 3.2 cm, not mm). Default: the
  distance from the axis to the cap's side facing the foam plus ``GAP_CLEARANCE = 0.5 mm``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.sim.calibration import PETG_PANELS

#: The skin the drag test models: PETG with stiffening panels and **every fold alike**
#: (``ridge_ratio = 1``), not the library's default unsprung ridges. The unsprung ridge corrects
#: the bar-and-hinge model's free-panel cell kinematics (docs/fe.md), but the pop-ups' stiffness
#: against the foam includes the ridge crease, and the drag of the unsprung-ridge skin is not yet
#: robust: the demo's 5 x 4 AP drag (5 mm strokes) does not cross the stroke reversal (its dynamic
#: crossing does not settle, and the damped retry fails its cuts too; measured:
#: docs/notes/README.md). ``kiriskin friction D --ridge-ratio 0`` runs it.
SKIN_PRESET = PETG_PANELS.with_(name="petg-panels-every-fold", ridge_ratio=1.0)
FOAM_MODULUS: float = 0.25  # MPa
FOAM_THICKNESS: float = 6.0  # mm
FOAM_PLATEAU: float = 0.03  # MPa
FOAM_DENSIFICATION_STRAIN: float = 0.95
#: The named foam laws of :attr:`DragSetup.foam` (any other value is the path of a CSV curve).
FOAM_LAWS = ("linear", "crushable")
MU_STATIC: float = 0.4
MU_KINETIC: float = 0.3
ROUGHNESS_RMS: float = 0.15  # mm
ROUGHNESS_CORRELATION: float = 1.0  # mm
GAP_CLEARANCE: float = 0.5  # mm
#: Tangential over normal penalty of each contact node: Coulomb's stick is regularised by a
#: tangential spring; ten times the foam's normal stiffness keeps the elastic stick range at about
#: µ δ / 10 (0.1 mm at δ = 2.5 mm), well below a stroke (the foam's own shear compliance is left out).
TANGENTIAL_RATIO: float = 10.0
OPEN_MM: float = 20.0
STROKE_MM: float = 30.0
RATE_MM_S: float = 1.0  # the paper's 1 mm/s: the time column of the predicted trace

#: The drag's increment is at most the foam's correlation length over this, and at most
#: :data:`MAX_INCREMENT_MM`: the random profile changes over a correlation length, and a node that
#: rides over an asperity in one increment lands on whichever branch Newton finds. Measured on the
#: 3 × 4 AP without friction on the default rough foam, the energy the increments created
#: (``EnergyLedger.created``): 17 % of the foam's work at 2 increments per mm, 5.0 % at 4, 1.5 % at 8;
#: the 5 × 4 AP of the demo (5 mm strokes) popped 2 hinges down at 2 per mm and none at 8, for 12 %
#: more time (docs/notes).
INCREMENTS_PER_CORRELATION: float = 8.0
#: Largest drag increment (mm) whatever the roughness: the reversals and snaps of a flat foam's drag
#: need it too (the 3 × 4 AP on the flat foam: 14 % of the work created at 2 per mm, 1.7 % at 8).
MAX_INCREMENT_MM: float = 0.125
#: Contact points per facet edge (:class:`~kiriskin.sim.contact.Contact`'s ``subdivisions``): the foam's
#: pressure integrated over the skin's facets. Node contact (1) puts each node's tributary area at the
#: node's depth — a pop-up tip pressed in carries a third of its flap at full depth — and overestimates
#: the foam's force 16x (median over 32 study-d strips; 5x on the coarse AP tube); at 8 the coarse AP
#: tube's normal force is 16 % above 16 subdivisions' and 20 % above its value with tips of 32
#: (``DragSetup.tip_subdivisions``), its anisotropy 0.02 above both, at the cost of node contact
#: (docs/friction.md, refinement study). The strip's contact points are its tips
#: (:data:`REACH_SUBDIVISIONS`).
SUBDIVISIONS: int = 8
#: Contact points per edge of the strip's tips: the parts of its facets within ``REACH_FACTOR`` × the
#: indentation of its top (:class:`~kiriskin.friction.strip.StripSetup`'s ``reach_subdivisions``; a
#: lattice of their own, :class:`~kiriskin.sim.contact.quadrature.CornerRefinement`). Under a sharp tip
#: the pressed corner is smaller than a sub-triangle of the facet's lattice. Against 32 at the tips, on
#: 32 random study-d designs (``benchmarks/bench_friction.py``'s): the facet lattice of 8 alone is 27 %
#: off in the normal force (median; 48 % at most) and 0.008 (0.021) in the anisotropy; 8 at the tips
#: 3.8 % (4.9 %) and 0.0007 (0.0044), but FIG4's anisotropy 1.010 against 0.997 (the wrong side of 1);
#: 16 at the tips 0.6 % (1.1 %) and 0.0003 (0.0021), FIG4 0.997 (docs/friction.md, refinement study).
REACH_SUBDIVISIONS: int = 16


#: The tube's tips (``DragSetup.tip_subdivisions``) are the parts of its facets within this distance (mm),
#: plus the rough foam's reach (:data:`TIP_ROUGHNESS_RMS`), of the foam's plane, in the opened tube before it
#: meets the foam:
#: the skin is pushed back by the foam, and this covers a panel's tilt toward it under the drag.
TIP_MARGIN_MM: float = 1.0
#: On a rough foam the tube's tips reach down by at most this many RMS heights of the profile (or by its
#: largest height ``Σ|a_m|``, if smaller): the random profile's heights are Gaussian, and a crest beyond
#: 4 RMS (a chance of about 3e-5 at a point) still meets the facet lattice, which the rest of the skin keeps.
TIP_ROUGHNESS_RMS: float = 4.0


def default_increments_per_mm(correlation_mm: float) -> float:
    """Drag increments per mm: the correlation length over :data:`INCREMENTS_PER_CORRELATION`, at
    most :data:`MAX_INCREMENT_MM` each.

    >>> default_increments_per_mm(1.0), default_increments_per_mm(0.5), default_increments_per_mm(4.0)
    (8.0, 16.0, 8.0)
    """
    return max(INCREMENTS_PER_CORRELATION / float(correlation_mm), 1.0 / MAX_INCREMENT_MM)


Facing = Literal["face", "corner"]


def _positive(name: str, v: float, *, allow_zero: bool = False) -> float:
    v = float(v)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise bad_value(name, ">= 0 and finite" if allow_zero else "> 0 and finite", v)
    return v


@dataclass(frozen=True)
class DragSetup:
    """One predicted drag test (mm, N, MPa).

    ``open_mm`` the tube's opening held by the rod; ``gap_mm`` the foam's distance from the tube
    axis (``None``: the cap clears it by :data:`GAP_CLEARANCE`); ``facing`` whether a face or a
    corner of the octagonal section looks at the foam; ``stroke_mm`` each stroke up (+x) and down;
    ``cycles`` up-and-down cycles, each starting with the ``first`` stroke (``"up"`` or ``"down"``);
    ``mu``/``mu_kinetic`` static/kinetic Coulomb coefficients;
    ``foam_modulus``/``foam_thickness`` the foam layer, ``foam`` its law (``"linear"``, ``"crushable"``
    or the path of a CSV stress–strain curve, whose own slope at 0 then replaces ``foam_modulus``) and
    ``foam_plateau``/``foam_densification`` the crushable law's plateau stress (MPa) and densification
    strain; ``foam_shear`` the linear foam's shear modulus (MPa; ``None``: none, the Winkler layer of
    independent springs; a value: the :class:`~kiriskin.sim.contact.Pasternak` layer, whose shear couples
    the contact points; the tube's drag only); ``roughness_rms``/``roughness_correlation``
    the random foam profile (``roughness_rms=0``: a flat foam); ``seed`` its realisation;
    ``increments_per_mm`` the quasi-static step density of the drag (``None``:
    :func:`default_increments_per_mm`); ``kinetic_persists`` the friction law of the drag's increments
    (the module docstring); ``rod_stiffness`` the machine's compliance in the drag direction (N/mm: the
    rod, load cell and crosshead between the drive and the tube, :func:`kiriskin.friction.tube.rod_spring`;
    ``None``: a rigid rod); ``subdivisions`` where the foam meets the skin: 1, at the nodes (their
    tributary areas); ``s > 1``, at a lattice of ``s`` subdivisions per edge on every facet
    (:class:`~kiriskin.sim.contact.Contact`'s ``subdivisions``: faces and edges meet the foam between nodes);
    ``tip_subdivisions`` the tube's finer lattice on the parts of its facets the foam can reach (within
    :data:`TIP_MARGIN_MM` and the roughness's reach of the foam's plane in the opened tube; ``None``: none;
    the strip's is ``StripSetup.reach_subdivisions``); ``sample_mm`` the test's data interval in drive
    travel (the logger's sample period times ``rate_mm_s``: 0.1 mm at 10 Hz and 1 mm/s): the predicted
    trace is recorded at it, as instantaneous samples of the drag, and so reduced (its peaks are what a
    test logging at that rate counts; :mod:`kiriskin.friction.trace`); ``None``: every drag increment.
    """

    open_mm: float = OPEN_MM
    gap_mm: float | None = None
    facing: Facing = "corner"
    stroke_mm: float = STROKE_MM
    cycles: int = 1
    mu: float = MU_STATIC
    mu_kinetic: float | None = MU_KINETIC
    foam_modulus: float = FOAM_MODULUS
    foam_thickness: float = FOAM_THICKNESS
    foam: str = "linear"
    foam_plateau: float = FOAM_PLATEAU
    foam_densification: float = FOAM_DENSIFICATION_STRAIN
    foam_shear: float | None = None
    roughness_rms: float = ROUGHNESS_RMS
    roughness_correlation: float = ROUGHNESS_CORRELATION
    seed: int = 0
    first: Literal["up", "down"] = "up"
    kinetic_persists: bool = True
    increments_per_mm: float | None = None
    rate_mm_s: float = RATE_MM_S
    rod_stiffness: float | None = None
    subdivisions: int = SUBDIVISIONS
    tip_subdivisions: int | None = None
    sample_mm: float | None = None

    def __post_init__(self) -> None:
        _positive("open_mm", self.open_mm, allow_zero=True)
        if self.gap_mm is not None:
            _positive("gap_mm", self.gap_mm)
        if self.facing not in ("face", "corner"):
            raise bad_value("facing", "'face' or 'corner'", self.facing)
        if not isinstance(self.kinetic_persists, (bool, np.bool_)):
            raise bad_value("kinetic_persists", "True or False", self.kinetic_persists)
        if self.first not in ("up", "down"):
            raise bad_value("first", "'up' or 'down' (the first stroke of each cycle)", self.first)
        _positive("stroke_mm", self.stroke_mm)
        if not isinstance(self.cycles, (int, np.integer)) or isinstance(self.cycles, bool) or self.cycles < 1:
            raise bad_value("cycles", "an integer >= 1", self.cycles)
        _positive("mu", self.mu, allow_zero=True)
        mk = self.mu if self.mu_kinetic is None else _positive("mu_kinetic", self.mu_kinetic, allow_zero=True)
        if mk > self.mu:
            raise bad_value("mu_kinetic", f"<= mu = {self.mu:g} (static friction is the larger)", mk)
        _positive("foam_modulus", self.foam_modulus)
        _positive("foam_thickness", self.foam_thickness)
        _positive("foam_plateau", self.foam_plateau)
        if not (np.isfinite(self.foam_densification) and 0 < self.foam_densification < 1):
            raise bad_value("foam_densification", "0 < foam_densification < 1", self.foam_densification)
        if not isinstance(self.foam, str) or not (self.foam in FOAM_LAWS or Path(self.foam).is_file()):
            raise bad_value("foam", "'linear', 'crushable' or the path of a CSV stress-strain curve (strain, "
                            "stress in MPa)", self.foam)
        if self.foam_shear is not None:
            _positive("foam_shear", self.foam_shear)
            if self.foam != "linear":
                raise bad_value("foam_shear", f"None with foam {self.foam!r} (the shear layer is built on the linear "
                                "foam only)", self.foam_shear)
        if self.foam not in FOAM_LAWS:
            self.foundation()  # the curve is read now: its errors before any run
        _positive("roughness_rms", self.roughness_rms, allow_zero=True)
        _positive("roughness_correlation", self.roughness_correlation)
        if self.increments_per_mm is not None:
            _positive("increments_per_mm", self.increments_per_mm)
        _positive("rate_mm_s", self.rate_mm_s)
        if self.rod_stiffness is not None:
            _positive("rod_stiffness", self.rod_stiffness)
        from kiriskin.sim.contact.quadrature import check_subdivisions

        check_subdivisions("subdivisions", self.subdivisions, note=" (contact points per facet edge)")
        check_subdivisions("tip_subdivisions", self.tip_subdivisions, optional=True)
        if self.sample_mm is not None:
            _positive("sample_mm", self.sample_mm)
            if self.sample_mm > self.stroke_mm:
                raise bad_value("sample_mm", f"<= the stroke, {self.stroke_mm:g} mm (one sample or none per stroke)",
                                self.sample_mm)
            step = 1.0 / self.per_mm
            if self.sample_mm < step * (1.0 - 1e-9):
                raise bad_value("sample_mm", f">= the drag's increment 1/increments_per_mm = {step:g} mm (finer "
                                "samples would only interpolate between increments): sample less often or give more "
                                "increments per mm", self.sample_mm)
        if self.tip_subdivisions is not None and self.subdivisions == 1:
            raise bad_value("tip_subdivisions", "None with subdivisions 1 (node contact has no tips)",
                            self.tip_subdivisions)

    @property
    def per_mm(self) -> float:
        """Drag increments per mm: ``increments_per_mm``, or :func:`default_increments_per_mm` of the foam's
        correlation length when it is ``None``."""
        if self.increments_per_mm is None:
            return default_increments_per_mm(self.roughness_correlation)
        return float(self.increments_per_mm)

    @property
    def stroke_increments(self) -> int:
        """Drag increments of one stroke (the stroke times the increments per mm, at least 1)."""
        return max(1, int(round(self.stroke_mm * self.per_mm)))

    @property
    def stroke_samples(self) -> int:
        """Samples of one stroke in the predicted trace: its increments, or the stroke over ``sample_mm``."""
        if self.sample_mm is None:
            return self.stroke_increments
        return max(1, int(np.floor(self.stroke_mm / self.sample_mm + 1e-9)))

    @property
    def mu_k(self) -> float:
        return self.mu if self.mu_kinetic is None else float(self.mu_kinetic)

    @property
    def winkler_stiffness(self) -> float:
        """Foam pressure per unit indentation, ``E/t`` (MPa/mm = N/mm³)."""
        return self.foam_modulus / self.foam_thickness

    def contact(self, surface, nodes, area, **kw):
        """The drag's :class:`~kiriskin.sim.contact.Contact` on ``surface``: at ``nodes`` with their
        tributary ``area`` (``subdivisions`` 1), or at the facet points of every facet (``s > 1``)."""
        from kiriskin.sim.contact import Contact

        where = (dict(nodes=nodes, area=area) if self.subdivisions == 1
                 else dict(nodes="all", subdivisions=int(self.subdivisions)))
        return Contact(surface=surface, mu=self.mu, mu_kinetic=self.mu_k, foundation=self.foundation(),
                       tangential_ratio=TANGENTIAL_RATIO, **where, **kw)

    def foundation(self):
        """The foam under the skin (:mod:`kiriskin.sim.contact.foundation`): a
        :class:`~kiriskin.sim.contact.Winkler` layer, a :class:`~kiriskin.sim.contact.CrushableFoam`
        or the :class:`~kiriskin.sim.contact.TabulatedFoam` of the CSV curve ``foam``.

        >>> DragSetup().foundation()
        Winkler(thickness=6.0, modulus=0.25)
        >>> DragSetup(foam="crushable").foundation().plateau
        0.03
        >>> DragSetup(foam_shear=0.1).foundation().describe()
        'Pasternak E 0.25 MPa, G 0.1 MPa, t 6 mm (spread 2.19 mm)'
        """
        from kiriskin.sim.contact.foundation import CrushableFoam, TabulatedFoam, Winkler
        from kiriskin.sim.contact.pasternak import Pasternak

        if self.foam == "linear" and self.foam_shear is not None:
            return Pasternak(thickness=self.foam_thickness, modulus=self.foam_modulus, shear_modulus=self.foam_shear)
        if self.foam == "linear":
            return Winkler(thickness=self.foam_thickness, modulus=self.foam_modulus)
        if self.foam == "crushable":
            return CrushableFoam(thickness=self.foam_thickness, modulus=self.foam_modulus, plateau=self.foam_plateau,
                                 densification_strain=self.foam_densification)
        return TabulatedFoam.from_csv(self.foam, thickness=self.foam_thickness)

    def with_(self, **kw) -> "DragSetup":
        return replace(self, **kw)
