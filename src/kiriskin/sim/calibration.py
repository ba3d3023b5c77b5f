"""Automatic calibration of bar-and-hinge stiffnesses (Liu & Paulino 2017 / MERLIN2, 2018) and presets.

Units are consistent: with lengths in mm and ``E`` in MPa (N/mm²), forces are in N,
moments in N·mm and fold stiffnesses per unit length in N·mm/(mm·rad) = N/rad.

==========  ======================  ===============================================
symbol      code                    meaning
==========  ======================  ===============================================
G           ``plate_modulus``       ``E t³ / (12 (1 - ν²))``, plate bending modulus
k_f         ``fold_stiffness``      fold stiffness per length ``[1/(1/Kl + 1/Km)] / L_F``
Kl          —                       ``G L_F / L*``, ``L* = length_scale · L_F``
Km          —                       ``0.55 G (L_F / t)^(1/3)``
k_b         ``bending_stiffness``   panel bending per length ``G (D/t)^(1/3) / D``
==========  ======================  ===============================================

>>> round(float(plate_modulus(2200.0, 0.38, 0.05)), 6)
0.026784

"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.specimen.material import PETG, PETG_THIN, Compliance, Material

#: Default length-scale factor ``L* / L_F`` of the fold calibration.
DEFAULT_LENGTH_SCALE: float = 1.0
#: Limit angles of the kirigami folds' enhanced-linear law (:attr:`Preset.fold_limits`).
KIRIGAMI_FOLD_LIMITS: tuple[float, float] = (math.pi / 36, 2 * math.pi - math.pi / 36)


def plate_modulus(E, nu, t):
    """Plate bending modulus ``G = E t³ / (12 (1 - ν²))``."""
    return E * np.asarray(t, dtype=float) ** 3 / (12.0 * (1.0 - nu * nu))


def fold_stiffness(E, nu, t, fold_length, length_scale: float = DEFAULT_LENGTH_SCALE):
    """Fold stiffness per unit length ``k_f = [1/(1/Kl + 1/Km)] / L_F`` (Liu & Paulino 2017; MERLIN2)."""
    G = plate_modulus(E, nu, t)
    LF = np.asarray(fold_length, dtype=float)
    Kl = G * LF / (length_scale * LF)
    Km = 0.55 * G * (LF / t) ** (1.0 / 3.0)
    return 1.0 / (1.0 / Kl + 1.0 / Km) / LF


def bending_stiffness(E, nu, t, diagonal):
    """Panel bending stiffness per unit length ``k_b = G (D/t)^(1/3) / D`` (D the panel diagonal)."""
    G = plate_modulus(E, nu, t)
    D = np.asarray(diagonal, dtype=float)
    return G * (D / t) ** (1.0 / 3.0) / D


def quad_bar_areas(t, nu, W, H):
    """Areas of a quad's bars: edges 1, 3 (length ~W), edges 2, 4 (~H), spokes (Liu & Paulino 2017; MERLIN2)."""
    a13 = t * abs(H * H - nu * W * W) / (2.0 * H * (1.0 - nu * nu))
    a24 = t * abs(W * W - nu * H * H) / (2.0 * W * (1.0 - nu * nu))
    spoke = t * nu * (H * H + W * W) ** 1.5 / (2.0 * H * W * (1.0 - nu * nu))
    return a13, a24, spoke


def polygon_bar_area(t, nu, area, total_length):
    """Bar area of triangles (``total_length`` = perimeter) and larger polygons (edges + spokes)."""
    return 2.0 * t * area / (total_length * (1.0 - nu))


@dataclass(frozen=True)
class BarHinge:
    """The bar-and-hinge model's own choices, apart from the specimen it models: how its folds are
    calibrated, how its panels are meshed and how its tubes pass their snaps.

    The fold stiffness is set from here, in one place (:func:`kirigami_fold_k`): ``length_scale`` is
    the calibration's ``L* / L_F`` (Liu & Paulino 2017), ``fold_k`` the paper's connector stiffness
    ``k`` (N·mm/rad, three connectors per fold line; ``None``: calibrated from the substrate),
    ``crease_k`` a crease law's stiffness per unit length of fold line (N·mm/rad per mm = N/rad, e.g.
    the perforated crease's first-principles :data:`~kiriskin.specimen.material.CREASE_K`; used when
    ``fold_k`` is ``None``; it already includes the perforation, so a fabricated tube's
    ``crease_factor`` then weakens only the bars along the fold lines), ``ridge_ratio`` the ridge folds'
    stiffness over the others'. ``fold_limits``: the limit angles
    ``θ1 < θ2`` of the folds' enhanced-linear law. MERLIN2's default 45°/315° would stiffen hinges
    that legitimately fold flat (the ridge of a hinge reaches 360° at ``θ = λ``; AN's and AP's small
    hinges pass 345° before ``0.95 θ*``), so kirigami folds default to 5°/355°, a penetration guard
    only (:data:`KIRIGAMI_FOLD_LIMITS`). ``subdivide``: plate segments to an edge of the panels of
    sheets and tubes (``1``: N5B8 panels; cells always). ``snap``: a tube's path jumps past limit
    points under displacement control (a thin skin's), unless its stepping decides.

    >>> PANELS.ridge_ratio, THIN.subdivide, THIN.snap
    (0.0, 2, True)
    """

    name: str = "bar-and-hinge"
    length_scale: float = DEFAULT_LENGTH_SCALE
    fold_k: float | None = None
    crease_k: float | None = None
    ridge_ratio: float = 1.0
    fold_limits: tuple[float, float] = KIRIGAMI_FOLD_LIMITS
    subdivide: int = 1
    snap: bool = False

    def __post_init__(self) -> None:
        v = self.length_scale
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise bad_value("length_scale", "length_scale > 0", v)
        if self.fold_k is not None and not self.fold_k >= 0:
            raise bad_value("fold_k", "fold_k >= 0 (N mm / rad per connector)", self.fold_k)
        ck = self.crease_k
        if ck is not None and not (isinstance(ck, (int, float)) and not isinstance(ck, bool)
                                   and math.isfinite(ck) and ck > 0):
            raise bad_value("crease_k", "crease_k > 0 (N mm / rad per mm of fold line)", self.crease_k)
        try:
            ridge_ok = bool(np.isfinite(self.ridge_ratio) and self.ridge_ratio >= 0)
        except TypeError:
            ridge_ok = False
        if not ridge_ok:
            raise bad_value("ridge_ratio", "a finite ridge_ratio >= 0", self.ridge_ratio)
        sub = self.subdivide
        if isinstance(sub, bool) or not isinstance(sub, (int, np.integer)) or sub < 1:
            raise bad_value("subdivide", "an integer >= 1 (segments per edge)", sub)
        try:
            lo, hi = (float(v) for v in self.fold_limits)
            limits_ok = 0 < lo < np.pi < hi < 2 * np.pi
        except (TypeError, ValueError):
            limits_ok = False
        if not limits_ok:
            raise bad_value("fold_limits", "two angles 0 < theta1 < pi < theta2 < 2 pi (rad)", self.fold_limits)
        if self.snap not in (True, False):
            raise bad_value("snap", "True or False", self.snap)

    def with_(self, **changes) -> "BarHinge":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


#: The fields of :class:`BarHinge` (a :class:`Preset`'s ``with_`` and ``overridden`` put them into its model).
MODEL_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(BarHinge) if f.name != "name")


@dataclass(frozen=True)
class Preset:
    """A named kind of skin and its bar-and-hinge model (paper Appendices C and E): the specimen's
    :class:`~kiriskin.specimen.Material`, its size, a fabricated tube's
    :class:`~kiriskin.specimen.Compliance` and a tube's section — what a
    :class:`~kiriskin.specimen.Specimen` holds — and the ``model`` (:class:`BarHinge`: the fold
    calibration, the plate mesh, the snaps).

    ``material``: the sheet (``E``, ``nu``, substrate and panel thickness, density). ``L`` (mm):
    the size a normalised design is scaled to (:func:`kiriskin.design.design_in_mm`).
    ``tube_section``: a tube's cross-section (``"polygon"``: flat panels; ``"circle"``: a thin skin
    wraps to a circle). ``compliance``: the fabricated tube's compliance (``None``, as in
    :data:`PETG_PANELS`: the rigidly bonded model; :data:`PETG_SPECIMEN` carries the paper's
    defaults, which ``kiriskin simulate --tube`` uses). The library's
    :func:`~kiriskin.sim.analysis.run_tube` and ``kiriskin simulate --tube`` read the same preset;
    :func:`kiriskin.sim.backend.preset_for` makes the one of a :class:`~kiriskin.specimen.Specimen`.

    >>> PETG_PANELS.with_(fold_k=0.02).model.fold_k     # a model field goes to the model
    0.02
    """

    name: str
    material: Material = PETG
    model: BarHinge = BarHinge()
    L: float = 25.0
    tube_section: str = "polygon"
    compliance: Compliance | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.material, Material):
            raise bad_value("material", "a kiriskin.specimen.Material", self.material)
        if not isinstance(self.model, BarHinge):
            raise bad_value("model", "a kiriskin.sim.calibration.BarHinge", self.model)
        v = self.L
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise bad_value("L", "L > 0", v)
        if self.tube_section not in ("polygon", "circle"):
            raise bad_value("tube_section", "'polygon' or 'circle'", self.tube_section)
        if self.compliance is not None and not isinstance(self.compliance, Compliance):
            raise bad_value("compliance", "a kiriskin.specimen.Compliance or None", self.compliance)

    def with_(self, **changes) -> "Preset":
        """A copy with some fields changed (validated again); the :class:`BarHinge` fields
        (:data:`MODEL_FIELDS`) change the model."""
        model = {k: changes.pop(k) for k in list(changes) if k in MODEL_FIELDS}
        if model:
            changes["model"] = replace(changes.get("model", self.model), **model)
        return replace(self, **changes)

    def overridden(self, **options) -> "Preset":
        """This preset with the options that are not ``None`` put in (``fold_k``, ``ridge_ratio`` ...).

        >>> PETG_PANELS.overridden(fold_k=None, ridge_ratio=0.0).model.ridge_ratio
        0.0
        """
        changes = {k: v for k, v in options.items() if v is not None}
        return self.with_(**changes) if changes else self


def kirigami_fold_k(preset: Preset, fold_length):
    """Stiffness per unit length of kirigami folds of length ``fold_length`` (mm).

    ``3 fold_k / L_F`` (the paper's three connectors per fold line) where the preset
    gives ``fold_k``, else its ``crease_k`` (a crease law per unit length, whatever the length), else
    calibrated from the substrate (:func:`fold_stiffness`).
    """
    L = np.asarray(fold_length, dtype=float)
    if preset.model.fold_k is not None:
        return 3.0 * preset.model.fold_k / L
    if preset.model.crease_k is not None:
        return np.full(L.shape, float(preset.model.crease_k))
    mat = preset.material
    return fold_stiffness(mat.E, mat.nu, mat.substrate, L, preset.model.length_scale)


#: The model of a skin with stiffening panels: unsprung ridges (``ridge_ratio = 0``). The shell FE
#: cross-check (``docs/fe.md``), every fold line a crease strip alike, follows the closed-form
#: kinematics of free-panel AN and AP cells, as the bar-and-hinge cell does with unsprung ridges and
#: does not with every fold alike (its panels crinkle off the mechanism, a property of the
#: discretisation).
PANELS = BarHinge("petg-panels", ridge_ratio=0.0)
#: The model of a thin skin without panels: every fold alike, panels meshed as plates (2 segments to
#: an edge) that buckle, its tubes jumping past their limit points (``docs/simulator.md``).
THIN = BarHinge("petg-no-panels", subdivide=2, snap=True)

#: PETG specimen with 0.5 mm stiffening panels (panel region 0.55 mm) on a 0.05 mm substrate,
#: modelled with :data:`PANELS`.
PETG_PANELS = Preset("petg-panels", model=PANELS)
#: The PETG tube as fabricated: :data:`PETG_PANELS` with the specimen's compliance
#: (:class:`~kiriskin.specimen.Compliance` defaults: 10 mm elastic end strips, 1 mm tape bands, creases
#: at half the substrate's stiffness).
PETG_SPECIMEN = PETG_PANELS.with_(name="petg-specimen", compliance=Compliance())
#: The same substrate without stiffening panels: a thin circular skin modelled with :data:`THIN`.
PETG_NO_PANELS = Preset("petg-no-panels", PETG_THIN, model=THIN, tube_section="circle")
