"""The skin in sand: the opened tube buried with its axis horizontal, dragged along it through dry grains.

:func:`predict_sand` takes the opened tube as a triangle mesh (:func:`kiriskin.fab.mesh.tube_mesh`,
``n_axial × n_circ`` cells, the simulator's size rule through
:func:`kiriskin.design.design_in_mm` and the drag preset's panel size, θ of the opening
``open_mm`` from :func:`kiriskin.friction.strip.tube_theta`, as the foam's strip predictor), lays
its axis along x at ``depth_mm`` below the free surface (``z = 0``, z up), and integrates granular
resistive force theory (:mod:`kiriskin.friction.rft`: Li et al.'s 2D stresses, Treers et al.'s 3D
frame) over its facets for a motion up (+x) and one down (−x).

**Which faces meet the grains.** The panels' **outer** faces only (the tube's inside holds the
actuator: no sand there); the pop-up flaps **both** faces (they stand out of the panel surface
into the sand), of which RFT loads the one that leads the motion. A panel slides in its own plane
(the prism's faces contain the axis), so it feels RFT's in-plane drag ``α_x(0, 0) |z|`` (and a
horizontal one also Li et al.'s lift); the flaps, tilted out of the surface, meet the grains at an
attack angle that differs up and down — the anisotropy. ``panels=False`` leaves the panels' in-plane
drag out (an upper estimate of wall friction, the least certain part of the model): the pop-ups
alone.

Results (:class:`SandResult`): the machine force up ``up_N > 0`` and down ``down_N < 0`` (minus the
grains' force along x, as the foam predictors' sign), ``anisotropy = |down| / |up|``, the shares
of the drag carried by the panels and the pop-ups of each hinge type (keys as the strip's:
``"panels"``, ``"1"``..``"4"``), the grains' vertical force on the skin per direction (lift > 0), and
the model's limits in plain words (:data:`ASSUMPTIONS`). The end caps and the actuator are not
part of the skin and are left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import bad_value, is_positive_number
from kiriskin.friction.params import OPEN_MM, SKIN_PRESET
from kiriskin.friction.rft import facet_forces, triangle_facets
from kiriskin.sim.calibration import Preset

#: Default RFT scale ζ (N/cm³): the value Treers, Cao & Stuart use for their glass beads (the
#: README of their reference implementation); Li et al.'s dry media span about 0.2 to 0.5.
ZETA: float = 0.33
#: Default depth of the tube's axis below the free surface (mm).
DEPTH_MM: float = 60.0
#: Default grain size (mm), a note for the continuum assumption (fine dry sand, 0.3 mm glass beads).
GRAIN_MM: float = 0.3
#: RFT treats the grains as a continuum: a warning when the skin's shallowest point is fewer grains
#: than this below the surface.
MIN_COVER_GRAINS: float = 10.0
#: Keys of the drag shares: the panels, then the pop-ups of hinge types 1-4 (as the strip's).
SHARE_KEYS: tuple[str, ...] = ("panels", "1", "2", "3", "4")

#: The model's limits, in plain words (returned with every result).
ASSUMPTIONS: tuple[str, ...] = (
    "quasi-static: slow steady drag, forces independent of speed (granular resistive force theory)",
    "no grain inertia and no dynamic (speed-squared) drag",
    "dry, cohesionless grains with depth much larger than the grain size (a continuum)",
    "stress grows linearly with depth below a flat free surface; no surface heave or grain pile-up",
    "each facet feels the grains independently: no occlusion, shielding or wake between facets",
    "rigid opened skin at its opening angle: flaps and panels do not deflect under the grains' load",
    "panels' outer faces and both faces of the pop-ups meet the grains; the inside holds the actuator",
    "generic RFT shape (Li et al. 2013) scaled by one number zeta; 3D frame of Treers et al. 2021",
    "end caps and actuator left out: the drag of the skin alone",
    "in-plane sliding of a panel gets RFT's plate drag alpha_x(0, 0), which Li et al. measured on a "
    "plate of finite thickness: an upper estimate of wall friction",
)


@dataclass(frozen=True)
class Sand:
    """A bed of dry granular medium: ``zeta`` its RFT scale (N/cm³: the vertical penetration
    stress per unit depth of a horizontal plate, Li et al.'s ζ), ``depth_mm`` of the tube's axis
    below the free surface (the surface is ``z = 0``, z up), ``grain_mm`` its grain size (a note:
    RFT needs the skin many grains deep; :data:`MIN_COVER_GRAINS`)."""

    zeta: float = ZETA
    depth_mm: float = DEPTH_MM
    grain_mm: float = GRAIN_MM

    def __post_init__(self) -> None:
        if not is_positive_number(self.zeta):
            raise bad_value("zeta", "> 0 (N/cm^3, the medium's RFT scale)", self.zeta)
        if not is_positive_number(self.depth_mm):
            raise bad_value("depth_mm", "> 0 (mm, the tube axis below the surface)", self.depth_mm)
        if not is_positive_number(self.grain_mm):
            raise bad_value("grain_mm", "> 0 (mm)", self.grain_mm)

    def with_(self, **kw) -> "Sand":
        return replace(self, **kw)


@dataclass(frozen=True)
class SandResult:
    """One design's drag in sand (N): see the module docstring. ``share_up``/``share_down``: the
    fraction of the drag along x carried by the panels and by each hinge type's pop-ups;
    ``vertical_up_N``/``vertical_down_N`` the grains' vertical force on the skin (lift > 0);
    ``length_mm`` the opened tube's axial length, ``outer_radius_mm`` its largest distance from the
    axis (pop-up tips included)."""

    design: Design
    theta: float
    sand: Sand
    up_N: float
    down_N: float
    anisotropy: float
    share_up: dict
    share_down: dict
    vertical_up_N: float
    vertical_down_N: float
    length_mm: float
    outer_radius_mm: float
    assumptions: tuple[str, ...] = ASSUMPTIONS
    warnings: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        """JSON-ready."""
        r = lambda v: round(float(v), 6)  # noqa: E731
        return {"design": self.design.label(), "medium": "sand", "theta": r(self.theta),
                "depth_mm": r(self.sand.depth_mm), "zeta": r(self.sand.zeta), "up_N": r(self.up_N),
                "down_N": r(self.down_N), "anisotropy": r(self.anisotropy),
                "share_up": {k: r(v) for k, v in self.share_up.items()},
                "share_down": {k: r(v) for k, v in self.share_down.items()},
                "vertical_up_N": r(self.vertical_up_N), "vertical_down_N": r(self.vertical_down_N),
                "length_mm": r(self.length_mm), "outer_radius_mm": r(self.outer_radius_mm),
                "assumptions": list(self.assumptions), "warnings": list(self.warnings)}


def _opened_mesh(design: Design, theta: float | None, open_mm: float, n_axial: int, n_circ: int, preset: Preset):
    from kiriskin.design import design_in_mm
    from kiriskin.fab.mesh import tube_mesh
    from kiriskin.friction.strip import tube_theta

    if theta is None:
        theta = float(tube_theta([design], open_mm, n_axial, preset=preset)[0])
    if not (np.isfinite(theta) and theta > 0):
        raise bad_value("design", "a design whose tube opens (a global mechanism with positive axial strain)",
                        design.label())
    d = design_in_mm(design, default_L=preset.L)
    return tube_mesh(d, theta, n_circ=n_circ, n_axial=n_axial), float(theta)


def _buried(msh, sand: Sand):
    """Facet sides meeting the grains for the motion along ``+x`` and ``−x``: ``(centres z, normals
    per direction, areas, group)`` and the tube's outer radius, after the depth check."""
    from kiriskin.fab.mesh import PANEL

    centre, normal, area = triangle_facets(msh.points, msh.triangles)
    radius = float(np.hypot(msh.points[:, 1], msh.points[:, 2]).max())
    if sand.depth_mm <= radius:
        raise bad_value("depth_mm", f"> the opened tube's outer radius {radius:.4g} mm (the whole skin below the "
                        "sand's surface)", sand.depth_mm)
    z = centre[:, 2] - sand.depth_mm
    group = np.where(msh.kind == PANEL, 0, msh.hinge_type).astype(int)
    return z, normal, area, group, radius, msh.kind == PANEL


def _drag(z, normal, area, group, panel, zeta: float, direction: float):
    """The grains' force (3,) on the skin moving along ``direction·x̂``, and its x part per group (5,)."""
    v = np.zeros_like(normal)
    v[:, 0] = direction
    side = np.sign(normal[:, 0] * direction)  # a flap's face toward the motion (either if tangential)
    side[side == 0] = 1.0
    n = np.where(panel[:, None], normal, normal * side[:, None])
    f = facet_forces(n, v, z, area, zeta)
    return f.sum(axis=0), np.bincount(group, weights=f[:, 0], minlength=5)[:5]


def _shares(fx_groups: np.ndarray) -> dict:
    tot = fx_groups.sum()
    vals = (fx_groups / tot if tot != 0 else np.zeros(5)) + 0.0  # no -0.0 for an unloaded group
    return dict(zip(SHARE_KEYS, (float(v) for v in vals)))


def predict_sand(design: Design, sand: Sand = Sand(), *, open_mm: float = OPEN_MM, theta: float | None = None,
                 n_axial: int = 5, n_circ: int = 4, preset: Preset = SKIN_PRESET, panels: bool = True) -> SandResult:
    """The drag of ``design``'s opened tube buried in ``sand`` (module docstring), dragged up and down.

    ``theta`` the opened panel rotation (rad; ``None``: the tube's at ``open_mm``, the foam
    predictors' default opening). A ``sand.depth_mm`` not beyond the tube's outer radius is refused.
    ``panels=False``: the pop-ups alone (the panels' in-plane drag left out).
    """
    msh, theta = _opened_mesh(design, theta, open_mm, n_axial, n_circ, preset)
    z, normal, area, group, radius, panel = _buried(msh, sand)
    if not panels:
        area = np.where(panel, 0.0, area)  # a facet without area is not loaded
    f_up, g_up = _drag(z, normal, area, group, panel, sand.zeta, +1.0)
    f_dn, g_dn = _drag(z, normal, area, group, panel, sand.zeta, -1.0)
    up, down = -float(f_up[0]), -float(f_dn[0])
    warnings = []
    cover = sand.depth_mm - radius
    if cover < MIN_COVER_GRAINS * sand.grain_mm:
        warnings.append(f"the skin is only {cover:.3g} mm ({cover / sand.grain_mm:.3g} grains) below the surface: "
                        "RFT needs many grains of cover")
    x = msh.points[:, 0]
    return SandResult(design=design, theta=theta, sand=sand, up_N=up, down_N=down,
                      anisotropy=abs(down) / abs(up) if up != 0 else float("nan"),
                      share_up=_shares(g_up), share_down=_shares(g_dn), vertical_up_N=float(f_up[2]),
                      vertical_down_N=float(f_dn[2]), length_mm=float(x.max() - x.min()),
                      outer_radius_mm=radius, warnings=tuple(warnings))


def sand_drag_per_mm(design: Design, sand: Sand, theta, *, n_axial: int = 5, n_circ: int = 4,
                     preset: Preset = SKIN_PRESET, panels: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``(forward, backward)`` drag per mm of skin (N/mm, both > 0) at each panel rotation ``theta``
    (rad, a scalar or a few values): the buried tube's drag (:func:`predict_sand`) moving +x
    (forward) and −x (backward), over its axial length at that θ. The crawl model's friction law
    in sand: ``theta -> (forward, backward)``."""
    th = np.atleast_1d(np.asarray(theta, float))
    fwd, bwd = np.empty(th.shape), np.empty(th.shape)
    for i, t in enumerate(th.ravel()):
        r = predict_sand(design, sand, theta=float(t), n_axial=n_axial, n_circ=n_circ, preset=preset, panels=panels)
        fwd.flat[i], bwd.flat[i] = abs(r.up_N) / r.length_mm, abs(r.down_N) / r.length_mm
    if np.ndim(theta) == 0:
        return fwd[0], bwd[0]
    return fwd, bwd


def predict_sand_many(designs: Sequence[Design], sand: Sand = Sand(), **kw) -> list[SandResult]:
    """:func:`predict_sand` of each design."""
    return [predict_sand(d, sand, **kw) for d in designs]
