"""What a skin is made of, and how a fabricated one departs from an ideal one.

* :class:`Material` — the sheet's elastic constants, the substrate's and the panel region's
  thickness and the density (paper Appendix C: PETG, ``E = 2.2 GPa``, ``ν = 0.38``, a 0.05 mm
  substrate, 0.5 mm stiffening panels bonded with tape).
* :class:`Compliance` — the compliance a fabricated tube has and a tube of rigidly bonded
  panels lacks: elastic end strips, tape bands at the panel edges, perforated creases.

Units: mm, MPa (N/mm²), t/mm³ (so that forces come out in N and times in s).

>>> PETG.panel_t, PETG_THIN.panel_t
(0.55, 0.05)
>>> Compliance.rigid().is_rigid
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from kiriskin.errors import bad_value, is_positive_number

#: Density of PETG, 1.27 g/cm³ = 1.27e-9 t/mm³ (manufacturers' data sheets, ISO 1183).
PETG_DENSITY: float = 1.27e-9
#: PETG's tensile yield strength (MPa): 50, from manufacturers' data sheets (Eastman Spectar, generic
#: PETG filaments: 47-53 MPa, ISO 527); a tube whose mean substrate stress passes it would not survive.
PETG_YIELD: float = 50.0
#: Ligament fraction of the fold lines' dotted cuts: dashes 0.5 mm at a 1 mm pitch (paper Appendix
#: (fabrication): "dots approximately 1 mm distant"; :class:`kiriskin.fab.layout.Perforation`'s defaults).
CREASE_LIGAMENT: float = 0.5
#: The default perforated crease's stiffness per unit length of fold line (N·mm/rad per mm = N/rad), from
#: first principles: the CalculiX virtual test of :mod:`kiriskin.fe.crease` (0.05 mm PETG substrate,
#: dashes 0.5 mm at a 1 mm pitch, 0.1 mm kerf, 1 mm free width between the panels), Richardson-extrapolated
#: over its mesh study (docs/crease.md, *Mesh convergence*, which tests/test_fe_crease.py regenerates;
#: tests/test_crease_backends.py checks this value against it). A crease law for
#: :class:`~kiriskin.sim.calibration.BarHinge`'s ``crease_k``.
PETG_CREASE_K: float = 0.01917


@dataclass(frozen=True)
class Material:
    """The sheet: ``E`` (MPa), the material's Poisson ratio ``nu``, the ``substrate`` thickness
    (mm), the ``panel_thickness`` of the panel region (substrate + stiffening panel + tape, mm;
    ``None``: no stiffening panels, panels as thin as the folds), ``density`` (t/mm³) and the
    ``yield_stress`` (MPa) past which a real sheet would not survive.

    ``nu`` is the material's Poisson ratio; the cell's is
    :attr:`kiriskin.kinematics.MaxStrainState.nu`.
    """

    name: str = "petg"
    E: float = 2200.0
    nu: float = 0.38
    substrate: float = 0.05
    panel_thickness: float | None = 0.55
    density: float = PETG_DENSITY
    yield_stress: float = PETG_YIELD

    def __post_init__(self) -> None:
        for key in ("E", "substrate", "density", "yield_stress"):
            v = getattr(self, key)
            if not is_positive_number(v):
                raise bad_value(key, f"{key} > 0", v)
        if not (isinstance(self.nu, (int, float)) and -1.0 < self.nu < 0.5):
            raise bad_value("nu", "-1 < nu < 0.5", self.nu)
        if self.panel_thickness is not None and not is_positive_number(self.panel_thickness):
            raise bad_value("panel_thickness", "panel_thickness > 0 or None", self.panel_thickness)

    @property
    def panel_t(self) -> float:
        """Thickness used for panels (the substrate's when there are no stiffening panels)."""
        return self.substrate if self.panel_thickness is None else self.panel_thickness

    @property
    def has_panels(self) -> bool:
        return self.panel_thickness is not None

    def with_(self, **changes) -> "Material":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


#: PETG with 0.5 mm stiffening panels (panel region 0.55 mm) on a 0.05 mm substrate.
PETG = Material()
#: The same substrate without stiffening panels: a thin skin.
PETG_THIN = Material("petg-no-panels", panel_thickness=None)


@dataclass(frozen=True)
class Compliance:
    """The compliance a fabricated tube has and a tube of rigidly bonded panels lacks (mm).

    Tubes only; the defaults are the paper's specimen (Section 5.1, fabrication appendix).

    ``end_strip`` : free length (mm) of the uncut substrate strip between the boundary
        hinges' pivot line and the cap it is bonded to: the strip panels beyond each end
        become elastic substrate (no stiffening panel) reaching that far, and only their
        outer edge follows the cap. Default 10 mm, the uncut strip of the substrate pattern
        (:func:`kiriskin.fab.layout.tube_layout`'s ``strip``). ``0``: a rigid strip
        (every strip node tied to its cap). Needs hinged ends.
    ``tape_band`` : width (mm) of a band of bare substrate along every edge of every skin
        panel: the stiffening panel, cut with its tape and placed by hand, does not bond the
        substrate rigidly up to the edge. ``0``: panels bonded up to their edges.
    ``crease_factor`` : the perforated creases' stiffness (fold springs and the bars along
        the fold lines) over the uncut substrate's: the ligament fraction of the dotted cut
        (:data:`CREASE_LIGAMENT`). ``1``: uncut folds.
    """

    end_strip: float = 10.0
    tape_band: float = 1.0
    crease_factor: float = CREASE_LIGAMENT

    def __post_init__(self) -> None:
        for key in ("end_strip", "tape_band"):
            v = getattr(self, key)
            if isinstance(v, bool) or not (isinstance(v, (int, float, np.floating, np.integer))
                                           and math.isfinite(v) and v >= 0):
                raise bad_value(key, f"a finite {key} >= 0 mm (0: off)", v)
        f = self.crease_factor
        if isinstance(f, bool) or not (isinstance(f, (int, float, np.floating, np.integer))
                                       and math.isfinite(f) and 0 < f <= 1):
            raise bad_value("crease_factor", "0 < crease_factor <= 1 (1: uncut folds)", f)

    @classmethod
    def rigid(cls) -> "Compliance":
        """Every compliance off: rigid strips, panels bonded to their edges, uncut folds."""
        return cls(end_strip=0.0, tape_band=0.0, crease_factor=1.0)

    @property
    def is_rigid(self) -> bool:
        return self.end_strip == 0 and self.tape_band == 0 and self.crease_factor == 1
