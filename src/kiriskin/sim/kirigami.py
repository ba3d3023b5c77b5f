"""Bar-and-hinge model of a kirigami skin from the exact geometry (:mod:`kiriskin.geometry`).

* **Panels**: each octagon of :func:`kiriskin.geometry.cell_geometry`, with the flap
  corners ``Q`` inserted on its fold-line edges (``O → Q → R``; when the facing vertex
  has zero opening ``w``, ``Q`` is ``R``), becomes an N5B8-like polygon: a centre node
  at the polygon's area centroid (closed form), spoke bars, edge bars and super-linear
  bending springs across the spokes (:func:`kiriskin.sim.model.from_panels`).
* **Flaps**: the two triangles ``(O, P, Q±)`` of each hinge, as bars.
* **Folds** (enhanced linear): the ridge ``O → P`` between the two flaps and the two
  flap–panel folds ``O → Q±``. Pivots ``O`` are shared by both panels and both flaps.
* **Layouts**: a periodic ``cell`` (image nodes tied by :class:`~kiriskin.sim.bc.Periodic`
  pairs, macro strains εx, εy), a finite ``sheet`` of ``n × m`` cells (hinges on the outer
  boundary omitted: the panels' outer edges are free cut edges), and a ``tube`` of
  ``n_axial × n_circ`` cells wrapped into the regular ``2 n_circ``-gon whose corners are
  the horizontal lattice lines (panels flat on its faces, sheet ``+z`` outward), with
  rigid end caps: by default (``ends="hinged"``) the uncut strip bonded to each cap is a
  column of panels beyond each end, tied to the cap, joined to the end panels by the
  boundary hinges; ``ends="clamped"`` ties the end panels' outer edges to the caps.

Connectivity comes from the pattern's combinatorics (hinge table, cell offsets), never
from coincident coordinates. Units: mm, N, MPa (a normalised design is scaled to the
preset's ``L``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from functools import partial
from typing import Literal

import numpy as np

from kiriskin.admissibility import require_panel_edges
from kiriskin.design import Design, design_in_mm
from kiriskin.errors import bad_value, require_counts
from kiriskin.geometry import CORNERS, HINGES, PANEL_SENSE, cell_geometry
from kiriskin.sim.calibration import PETG_PANELS, Preset, kirigami_fold_k
from kiriskin.sim import compliance as compliance_
from kiriskin.sim.dihedral import dihedral_angle
from kiriskin.sim.layouts import layout_for
from kiriskin.sim.imperfection import Shape
from kiriskin.sim.laws import fold_enhanced_linear
from kiriskin.sim.model import FOLD, Groups, Laws, Model, Stiffness, from_panels
from kiriskin.sim.plates import MIN_FAN_ANGLE_DEG, merge_nodes, needle_edges
from kiriskin.sim.plates import subdivide as subdivide_polygons
from kiriskin.specimen.core import ModelOfSpecimen
from kiriskin.specimen.topology import Layout, Topology, minimum_image, section_map, topology

logger = logging.getLogger(__name__)

BAR_GROUPS = ("panel", "flap")
HINGE_GROUPS = ("ridge", "flap_fold", "bend")


@dataclass(frozen=True, kw_only=True)
class KirigamiModel(ModelOfSpecimen):
    """A kirigami bar-and-hinge model with the bookkeeping the observables need.

    ``hinge_nodes`` (nh, 4) ``[O, P, Q_cw, Q_ccw]`` per hinge instance, ``hinge_type``
    (1..4), ``hinge_popup`` (±1), ``hinge_normal`` (nh, 3) sheet normal at the hinge;
    ``octagons`` (np, 8) node of each octagon vertex per panel instance,
    ``panel_sense`` (±1, counter-clockwise positive), ``panel_normal`` (np, 3).
    ``bcs`` are the layout's boundary conditions without the loading.
    """

    model: Model
    design: Design
    preset: Preset
    layout: str
    n: int
    m: int
    hinge_nodes: np.ndarray
    hinge_type: np.ndarray
    hinge_popup: np.ndarray
    hinge_normal: np.ndarray
    octagons: np.ndarray
    panel_sense: np.ndarray
    panel_normal: np.ndarray
    bcs: tuple
    lattice: np.ndarray
    hinge_cell: np.ndarray
    hinge_key: np.ndarray
    flat_nodes: np.ndarray
    seed_strain: tuple[float, float] = (0.0, 0.0)
    ref_nodes: tuple[int, ...] = ()
    panel_centres: np.ndarray | None = None  # centre node of every octagon (same order)

    @property
    def flat_lattice(self) -> np.ndarray:
        """The flat lattice (``lattice``: the model's is never seeded)."""
        return self.lattice

    @property
    def material(self):
        return self.preset.material


def physical_design(design: Design, preset: Preset) -> Design:
    """The design in mm by the one size rule (:func:`kiriskin.design.design_in_mm`): its own
    physical size, or a normalised design (unit ``"1"``) scaled to ``preset.L``."""
    return design_in_mm(design, default_L=preset.L)


def _folded(d: Design, keys: list, X: np.ndarray, theta: float, conf=None) -> np.ndarray:
    """Positions of every keyed node in the rigidly folded state at ``theta`` (cells and sheets);
    ``conf`` the design's :func:`~kiriskin.configuration.configure` at ``theta`` if already made."""
    from kiriskin.configuration import configure

    if conf is None:
        conf = configure(d, theta)
    g = conf.geometry
    lat = conf.lattice
    out = np.empty_like(X)

    def place(key, x):
        kind = key[0]
        if kind == "img":
            base = place(key[1], None)
            return base + np.append(np.array(key[2], float) @ lat, 0.0)
        if kind == "P":
            c, k = key[1], key[2]
            return conf.tips[k] + np.append(np.array(c, float) @ lat, 0.0)
        if kind == "O":
            c, k = key[1], key[2]
            p, off = HINGES[k].cw
            flat = g.pivots[k] + np.array(c, float) @ g.lattice
        elif kind == "Q":
            c, k, side = key[1], key[2], key[3]
            p, off = (HINGES[k].cw, HINGES[k].ccw)[side]
            flat = g.flaps[k, side, 2] + np.array(c, float) @ g.lattice
        else:  # "R", "Op": panel-owned, flat position given
            c, p = key[1], key[2]
            off = (0, 0)
            flat = x[:2]
        cell = (c[0] + off[0], c[1] + off[1])
        return np.append(conf.panel_map(p, cell)(flat), 0.0)

    for i, key in enumerate(keys):
        out[i] = place(key, X[i])
    return out


def _fold_stiffness(model: Model, preset: Preset) -> Model:
    """The one place the preset's ``fold_k`` and ``ridge_ratio`` reach the model's folds.

    Without ``fold_k`` or ``crease_k`` the folds keep their calibration (:func:`~kiriskin.sim.model.from_panels`
    and the image hinges both use :func:`~kiriskin.sim.calibration.fold_stiffness`); with
    one, every fold gets the paper's connectors or the crease law (:func:`~kiriskin.sim.calibration.kirigami_fold_k`).
    Then the ridges get their share.
    """
    cal = preset.model
    given = cal.fold_k is not None or cal.crease_k is not None
    if not given and cal.ridge_ratio == 1.0:
        return model
    k = model.hinge_k.copy()
    if given:  # the kirigami folds (a specimen's tape-band creases keep the substrate's)
        folds = (model.hinge_law == FOLD) & (model.hinge_group < len(HINGE_GROUPS))
        k[folds] = kirigami_fold_k(preset, model.hinge_length[folds])
    k[model.hinge_group == HINGE_GROUPS.index("ridge")] *= cal.ridge_ratio
    return model.with_(hinge_k=k)


def build(design: Design, layout: Layout = "cell", n: int = 1, m: int = 1, *, preset: Preset = PETG_PANELS,
          shape: Shape = Shape(), ends: Literal["hinged", "clamped"] = "hinged") -> KirigamiModel:
    """Build the model of ``design`` for a layout.

    Parameters
    ----------
    layout : ``"cell"`` (periodic unit cell, ``n = m = 1``), ``"sheet"`` (``n × m`` cells
        along x, y), ``"tube"`` (``n`` cells along the axis = the cell's x, ``m`` around).
    preset : the specimen's material and size, and how it is modelled
        (:class:`~kiriskin.sim.calibration.Preset`): the fold stiffness (``fold_k``, the
        paper's connector stiffness ``k`` in N·mm/rad, three connectors per fold line, i.e.
        ``3 k / L_F`` per unit length; ``None``: calibrated from the substrate, Liu & Paulino
        2017), ``ridge_ratio`` (the ridge folds' stiffness over the others'; ``1``: all fold
        lines alike, as the specimen's dotted-cut creases are; ``0``: an unsprung ridge, the
        reading of the paper's FE, whose connectors sit "between pop-ups and octagonal panels"
        only, and the one the shell FE cross-check supports for panels, ``docs/fe.md``; it decides
        the branch free-panel AN and AP cells take, ``docs/simulator.md``, *Free-panel AN and AP*),
        the fold law's ``fold_limits``, the plate mesh of sheets and tubes (``subdivide`` ``r > 1``
        meshes every panel and flap as a plate of triangles, ``r`` segments to an edge,
        :func:`kiriskin.sim.plates.subdivide`: linear plate-bending hinges inside, ``r`` fold
        hinges along each fold line — a thin sheet that can buckle, where the default N5B8 panel
        can only crease along its spokes), a tube's ``tube_section`` (``"polygon"``: flat faces,
        the lattice lines at the corners of a regular ``2m``-gon; ``"circle"``: every node on the
        circle of the same circumference, as tubes without panels, paper Section 5.1) and its
        ``compliance`` (tubes only; a :class:`~kiriskin.specimen.Compliance` that is not rigid
        adds the fabricated tube's compliance, :mod:`kiriskin.sim.compliance`: elastic end strips
        (``ends="hinged"``), tape bands at the panel edges, perforated creases; not with plate
        meshes).
    shape : the stress-free imperfect reference (:class:`~kiriskin.sim.imperfection.Shape`: the
        seed and its size, random noise, a random field).
    ends : tubes only. ``"hinged"``: one column of strip panels beyond each end (the
        neighbours the end panels would have), every node of it following its cap
        (:class:`~kiriskin.sim.bc.RigidTie`), joined to the end panels by the ordinary
        boundary hinges; ``"clamped"``: the end panels' outer-edge nodes follow the cap,
        which locks their rotation (see ``docs/simulator.md``, *Tube ends*).
    """
    if not isinstance(shape, Shape):
        raise bad_value("shape", "a kiriskin.sim.imperfection.Shape", shape)
    imperfection, noise, noise_seed, field = shape.imperfection, shape.noise, shape.noise_seed, shape.field
    fold_limits = preset.model.fold_limits
    if layout not in ("cell", "sheet", "tube"):
        raise bad_value("layout", "one of 'cell', 'sheet', 'tube'", layout)
    subdivide = preset.model.subdivide if layout != "cell" else 1
    section = preset.tube_section if layout == "tube" else "polygon"
    seed = _check_options(design, layout, n, m, ends=ends, seed=shape.seed)
    spec = _check_specimen(preset, layout, ends=ends, subdivide=subdivide)
    topo = topology(layout, n, m, ends=ends)
    d = physical_design(design, preset)
    require_panel_edges(d)
    pl = _place(topo, d, cell_geometry(d), preset)
    circumference = 2 * m * d.Ly  # of a tube: its pattern's period around it
    # a tube's pattern is periodic around it: seam polygons are meshed across the seam
    period = (1, circumference) if layout == "tube" else None
    if subdivide > 1:  # cut edges too short to mesh (kiriskin.sim.plates, *Needles*) are welded
        _weld_needles(pl, period)
    seed_strain, lat_ref = _seed(pl, d, seed, imperfection)
    bands: list[int] = []
    if spec is not None and spec.end_strip > 0:  # the uncut substrate strips, elastic (Compliance)
        compliance_.stretch_end_strips(pl, spec.end_strip, preset.material.substrate)
    if spec is not None and spec.tape_band > 0:  # a band of bare substrate at every panel edge
        bands = compliance_.add_tape_bands(pl, spec.tape_band, preset.material.substrate, period=circumference)
    mesh = None
    if subdivide > 1:  # every panel and flap a plate mesh, conforming across the fold lines
        mesh = subdivide_polygons(pl.X, pl.polys, subdivide, period=period)
    X = pl.X if mesh is None else mesh.nodes
    normals = np.tile([0.0, 0.0, 1.0], (len(X), 1))
    if layout == "tube":
        tube = section_map(section, m, d.Ly)
        X, normals = tube(X)
        pl.flat = tube(pl.flat)[0]
    if noise:  # random out-of-plane imperfection (a fabricated sheet is never perfect)
        X = X + noise * np.random.default_rng(noise_seed).standard_normal(len(X))[:, None] * normals
    if field is not None:  # a spatially correlated one (kiriskin.sim.imperfection)
        X = field.displace(X, normals)
    model, centre_of = _model(pl, X, mesh, preset, fold_limits, lat_ref, bands=bands)
    if spec is not None:  # perforated creases: fold lines weaker than the uncut substrate
        model = compliance_.weaken_creases(model, pl.HN, spec.crease_factor,
                                         (HINGE_GROUPS.index("ridge"), HINGE_GROUPS.index("flap_fold")),
                                         springs=preset.model.crease_k is None or preset.model.fold_k is not None)
    edges = compliance_.strip_edges(pl) if spec is not None and spec.end_strip > 0 else None
    return _layout(topo, pl, model, X, normals, mesh, centre_of, d, preset, seed_strain, strip_edges=edges)


def _check_specimen(preset: Preset, layout: str, *, ends: str, subdivide: int):
    """The preset's :class:`~kiriskin.specimen.Compliance` if it applies (tubes; ``None``
    when rigid or absent), checked against the other options."""
    spec = preset.compliance
    if layout != "tube" or spec is None or spec.is_rigid:
        return None
    if spec.end_strip > 0 and ends != "hinged":
        raise bad_value("end_strip", "0 with ends='clamped' (the elastic strip replaces the hinged strip panels)",
                        spec.end_strip)
    if subdivide > 1:
        raise bad_value("subdivide", "1 for a specimen with compliance (Compliance.rigid() for plate meshes)",
                        subdivide)
    if spec.tape_band > 0 and preset.material.panel_thickness is None:
        raise bad_value("tape_band", "0 without stiffening panels (no tape)", spec.tape_band)
    return spec


def _check_options(design: Design, layout: str, n: int, m: int, *, ends, seed) -> str:
    """Check :func:`build`'s options; the seed kind (``"auto"`` resolved)."""
    require_counts(n=n, m=m)
    if layout == "cell" and (n, m) != (1, 1):
        raise bad_value("n, m", "1, 1 for a periodic cell", (n, m))
    if layout == "tube" and m < 2:
        raise bad_value("m", "m >= 2 cells around a tube", m)
    if ends not in ("hinged", "clamped"):
        raise bad_value("ends", "'hinged' or 'clamped'", ends)
    if seed == "auto":
        seed = "mechanism" if layout != "tube" and design.has_global_mechanism else "tips"
    if seed == "mechanism" and (layout == "tube" or not design.has_global_mechanism):
        raise bad_value("seed", "'tips' for tubes and designs without a global mechanism", seed)
    return seed


# --------------------------------------------------------------------- placement
@dataclass
class _Placement:
    """Nodes (keyed), polygons and the bookkeeping of a layout's flat placement (a builder)."""

    lat: np.ndarray
    pos: list = field(default_factory=list)
    keys: list = field(default_factory=list)
    index: dict = field(default_factory=dict)
    masters: list = field(default_factory=list)
    slaves: list = field(default_factory=list)
    shifts: list = field(default_factory=list)
    polys: list = field(default_factory=list)
    poly_t: list = field(default_factory=list)
    poly_group: list = field(default_factory=list)
    octagons: list = field(default_factory=list)
    sense: list = field(default_factory=list)
    panel_cell: list = field(default_factory=list)
    strip_polys: list = field(default_factory=list)
    skin_polys: list = field(default_factory=list)
    flap_attach: list = field(default_factory=list)  # (hinge instance, side, panel polygon, image shift)
    HN: np.ndarray | None = None
    n_panel_polys: int = 0
    X: np.ndarray | None = None
    flat: np.ndarray | None = None
    popup: np.ndarray | None = None
    htype: np.ndarray | None = None
    ell: np.ndarray | None = None

    def node(self, key, xy, shift=(0, 0)) -> int:
        """The node of ``key`` (made at ``xy`` the first time); an image of it for a shift."""
        if key not in self.index:
            self.index[key] = len(self.pos)
            self.pos.append(np.array([xy[0], xy[1], 0.0]))
            self.keys.append(key)
        i = self.index[key]
        if shift == (0, 0):
            return i
        ikey = ("img", key, shift)
        if ikey not in self.index:
            self.index[ikey] = len(self.pos)
            self.pos.append(self.pos[i] + np.append(np.array(shift, float) @ self.lat, 0.0))
            self.keys.append(ikey)
            self.masters.append(i)
            self.slaves.append(self.index[ikey])
            self.shifts.append(shift)
        return self.index[ikey]


def _place(topo: Topology, d: Design, g, preset: Preset) -> _Placement:
    """Flat placement: every hinge's ``O, P, Q±`` and every panel's boundary, keyed by the
    topology (shared pivots and flap corners; images across a periodic boundary)."""
    lat = g.lattice
    pl = _Placement(lat)
    hinge_set = set(topo.hinges)
    w_of = np.array([d.wy_abs if h.opening == "wy" else d.wx_abs for h in HINGES])
    hinge_idx = {hi: i for i, hi in enumerate(topo.hinges)}
    HN = np.zeros((len(topo.hinges), 4), np.int64)
    for i, (c, k) in enumerate(topo.hinges):
        off = np.array(c, float) @ lat
        HN[i] = (pl.node(("O", c, k), g.pivots[k] + off), pl.node(("P", c, k), g.tips[k] + off),
                 pl.node(("Q", c, k, 0), g.flaps[k, 0, 2] + off), pl.node(("Q", c, k, 1), g.flaps[k, 1, 2] + off))
    for c in topo.cells:
        off = np.array(c, float) @ lat
        for p in range(4):
            if not topo.kept(c[0], p):
                continue
            poly, octa = [], []
            for j in range(4):
                ci = 4 * p + j
                cs = CORNERS[ci]
                k = cs.hinge
                wr = topo.wrap(c[0] + cs.offset[0], c[1] + cs.offset[1])
                has = wr is not None and (wr[0], k) in hinge_set
                piv_in = (HINGES[k].e[0] == 0) == (j in (0, 2))
                R = None if has and w_of[k] == 0.0 else pl.node(("R", c, p, j), g.corner_R[ci] + off)
                if has:
                    ch, S = wr
                    side = 0 if HINGES[k].cw[0] == p else 1
                    O = pl.node(("O", ch, k), g.pivots[k] + np.array(ch, float) @ lat, S)
                    Q = pl.node(("Q", ch, k, side), g.flaps[k, side, 2] + np.array(ch, float) @ lat, S)
                    if w_of[k] == 0.0:
                        R, seq = Q, [O, Q]
                    else:
                        seq = [O, Q, R]
                    pl.flap_attach.append((hinge_idx[(ch, k)], side, len(pl.polys), S))
                else:
                    O = pl.node(("Op", c, p, j), (g.panels[p, 2 * j] if piv_in else g.panels[p, 2 * j + 1]) + off)
                    seq = [O, R]
                if not piv_in:
                    seq = seq[::-1]
                poly += seq
                octa += [O, R] if piv_in else [R, O]
            if topo.is_strip(c[0]):
                pl.strip_polys.append(len(pl.polys))
            else:
                pl.octagons.append(octa)
                pl.sense.append(PANEL_SENSE[p])
                pl.panel_cell.append((c, p))
                pl.skin_polys.append(len(pl.polys))
            pl.polys.append(poly)
            pl.poly_t.append(preset.material.panel_t)
            pl.poly_group.append(0)
    pl.n_panel_polys = len(pl.polys)
    for i in range(len(topo.hinges)):
        O, P, Q0, Q1 = HN[i]
        pl.polys += [[O, P, Q0], [O, Q1, P]]
        pl.poly_t += [preset.material.substrate] * 2
        pl.poly_group += [1, 1]
    pl.HN = HN
    pl.X = np.array(pl.pos)
    pl.flat = pl.X.copy()
    pl.popup = np.array([d.popup[k] for _, k in topo.hinges], float)
    pl.htype = np.array([g.hinge_type[k] for _, k in topo.hinges], np.int64)
    pl.ell = np.array([g.length[k] for _, k in topo.hinges])
    return pl


def _weld_needles(pl: _Placement, period) -> None:
    """Weld the ends of every free edge of ``pl`` whose fan triangle is a needle
    (:func:`kiriskin.sim.plates.needle_edges`) into one node at the edge's midpoint (the
    minimum image across a tube's seam), renumbering every node list of the placement. A welded
    node keeps a pivot's key when it has one (the boundary pivot sets look for them)."""
    pairs = needle_edges(pl.X, pl.polys, period=period)
    if not len(pairs):
        return
    n_old = len(pl.X)
    new = merge_nodes(n_old, pairs)
    first = np.unique(new, return_index=True)[1]  # the lowest old index of every new node
    n_new = len(first)
    # every welded node at the mean of the nodes it replaces (an edge's midpoint), unwrapped by the period
    rel = pl.X - pl.X[first[new]]
    if period is not None:
        rel[:, period[0]] = minimum_image(rel[:, period[0]], period[1])
    move = np.zeros((n_new, 3))
    np.add.at(move, new, rel)
    move /= np.bincount(new, minlength=n_new)[:, None]
    keys = [pl.keys[i] for i in first]
    for i in range(n_old):  # a pivot's key wins
        if isinstance(pl.keys[i], tuple) and pl.keys[i][0] in ("O", "Op"):
            keys[new[i]] = pl.keys[i]
    pl.X, pl.flat, pl.keys = pl.X[first] + move, pl.flat[first] + move, keys  # the flat placement alike
    pl.pos = list(pl.X)
    pl.index = {k: int(new[i]) for k, i in pl.index.items()}
    pl.polys = [_drop_repeats(new[np.asarray(p)]) for p in pl.polys]
    if any(len(p) < 3 for p in pl.polys):
        raise bad_value("polygons", "at least 3 distinct vertices after welding needle edges", len(pairs))
    pl.octagons = [new[np.asarray(o)].tolist() for o in pl.octagons]
    pl.HN = new[pl.HN]
    ties = [(int(new[a]), int(new[b]), s) for a, b, s in zip(pl.masters, pl.slaves, pl.shifts) if new[a] != new[b]]
    pl.masters, pl.slaves, pl.shifts = [t[0] for t in ties], [t[1] for t in ties], [t[2] for t in ties]
    logger.info("welded %d needle edges (cut edges of a fan apex < %g deg): %d -> %d nodes",
                len(pairs), MIN_FAN_ANGLE_DEG, n_old, n_new)


def _drop_repeats(p: np.ndarray) -> list[int]:
    """A polygon's vertex list without consecutive (cyclic) repeats."""
    keep = p != np.roll(p, 1)
    return p[keep].tolist() if keep.any() else p[:1].tolist()


def _seed(pl: _Placement, d: Design, seed: str, imperfection: float):
    """The stress-free imperfect reference (``seed`` ``"tips"``: tips raised by
    ``imperfection · ℓ``; ``"mechanism"``: the rigidly folded state at
    ``θ = imperfection · min λ``). Returns the seed's strains and lattice."""
    if imperfection and seed == "tips":
        pl.X[pl.HN[:, 1], 2] += imperfection * pl.ell * pl.popup
    elif imperfection:
        from kiriskin.configuration import configure

        theta_seed = imperfection * min(d.lam)
        conf = configure(d, theta_seed)
        pl.X = _folded(d, pl.keys, pl.X, theta_seed, conf)
        return conf.strains, np.asarray(conf.lattice, float)
    return (0.0, 0.0), pl.lat


# ------------------------------------------------------------------------- model
def _model(pl: _Placement, X: np.ndarray, mesh, preset: Preset, fold_limits, lat_ref, bands=()):
    """Elements and their calibration, the image hinges across a periodic boundary, the
    fold stiffness (:func:`_fold_stiffness`). Returns the model and each panel polygon's
    centre node. ``bands``: polygons of the specimen's tape bands (appended after the flaps):
    their folds with each other and with the shrunk panels form the hinge group ``"band"``."""
    n_panel_polys = pl.n_panel_polys
    n_flap_end = n_panel_polys + 2 * len(pl.HN)
    hinge_groups = HINGE_GROUPS + (("band",) if len(bands) else ())

    def fold_group(a, b):
        flap_a, flap_b = n_panel_polys <= a < n_flap_end, n_panel_polys <= b < n_flap_end
        if flap_a and flap_b:
            return 0
        if flap_a or flap_b:
            return 1
        return 3 if len(bands) else 1

    if mesh is None:
        model_polys, parent, tri_t, tri_group = pl.polys, None, np.array(pl.poly_t), pl.poly_group
    else:
        model_polys, parent = mesh.triangles, mesh.parent
        tri_t, tri_group = np.array(pl.poly_t)[parent], np.array(pl.poly_group)[parent]
    n_centre0 = len(pl.X)  # the panels' centre nodes follow the keyed nodes, in polygon order
    mat = preset.material
    law = partial(fold_enhanced_linear, limits=fold_limits)
    model = from_panels(X, model_polys, thickness=tri_t, parent=parent,
                        stiffness=Stiffness(E=mat.E, nu=mat.nu, fold_thickness=mat.substrate,
                                            length_scale=preset.model.length_scale),
                        laws=Laws(fold=law, plate=law),
                        groups=Groups(panel=tri_group, bars=BAR_GROUPS, fold=fold_group, hinges=hinge_groups))
    # flap-panel folds across a periodic boundary: the panel's centre as an image in the hinge's frame
    centre_of = {pi: n_centre0 + pi for pi in range(n_panel_polys)}  # from_panels adds centres in order
    extra_nodes, extra_h, extra_pairs = [], [], []
    for hi, side, pi, S in pl.flap_attach:
        if S == (0, 0):
            continue
        c_real = centre_of[pi]
        img = model.n_nodes + len(extra_nodes)
        extra_nodes.append(model.nodes[c_real] - np.append(np.array(S, float) @ lat_ref, 0.0))
        extra_pairs.append((c_real, img, (-S[0], -S[1])))
        O, P, Q0, Q1 = pl.HN[hi]
        extra_h.append((O, Q0 if side == 0 else Q1, P, img))
    if extra_h:
        nodes = np.concatenate([model.nodes, np.array(extra_nodes)])
        eh = np.array(extra_h, np.int64)
        Lf = np.linalg.norm(nodes[eh[:, 1]] - nodes[eh[:, 0]], axis=1)
        k_extra = kirigami_fold_k(preset, Lf)
        model = model.with_(
            nodes=nodes, hinges=np.concatenate([model.hinges, eh]),
            hinge_k=np.concatenate([model.hinge_k, k_extra]),
            hinge_rest=np.concatenate([model.hinge_rest, dihedral_angle(nodes[eh])]),
            hinge_length=np.concatenate([model.hinge_length, Lf]),
            hinge_law=np.concatenate([model.hinge_law, np.full(len(eh), FOLD)]),
            hinge_group=np.concatenate([model.hinge_group, np.full(len(eh), 1)]))
        for mm_, ss_, sh in extra_pairs:
            pl.masters.append(mm_)
            pl.slaves.append(ss_)
            pl.shifts.append(sh)
    return _fold_stiffness(model, preset), centre_of


# ------------------------------------------------------------------------ layout
def _layout(topo: Topology, pl: _Placement, model: Model, X, normals, mesh, centre_of, d: Design,
            preset: Preset, seed_strain, strip_edges=None) -> KirigamiModel:
    """The layout object's node sets and boundary conditions (:mod:`kiriskin.sim.layouts`:
    periodic cell; free sheet; tube on its caps), and the :class:`KirigamiModel` that owns them."""
    layout, lat, HN, flat = topo.layout, pl.lat, pl.HN, pl.flat
    octagons = np.array(pl.octagons, np.int64)
    parts = layout_for(topo, strip_edges=strip_edges).apply(topo, pl, model, X, normals, mesh, centre_of)
    model, normals = parts.model, parts.normals
    # the perfect reference of the keyed nodes (θ and strains are measured against it)
    flat = np.concatenate([flat, np.full((model.n_nodes - len(flat), 3), np.nan)])
    pn = normals[octagons[:, 0]] if layout == "tube" else np.tile([0.0, 0, 1], (len(octagons), 1))
    hn = normals[HN[:, 0]] if layout == "tube" else np.tile([0.0, 0, 1], (len(HN), 1))
    if layout == "tube":  # the normal at a pivot on a corner line: use the panel-side mean
        hn = normals[HN[:, 2]] + normals[HN[:, 3]]
        hn /= np.linalg.norm(hn, axis=1, keepdims=True)
    return KirigamiModel(
        model=model, design=d, preset=preset, layout=layout, n=topo.n, m=topo.m, hinge_nodes=HN,
        hinge_type=pl.htype, hinge_popup=pl.popup, hinge_normal=hn, octagons=octagons,
        panel_sense=np.array(pl.sense), panel_normal=pn, bcs=parts.bcs, lattice=lat,
        hinge_cell=np.array([c for c, _ in topo.hinges], np.int64).reshape(-1, 2),
        hinge_key=np.array([k for _, k in topo.hinges], np.int64), flat_nodes=flat, seed_strain=seed_strain,
        ref_nodes=parts.ref_nodes, panel_centres=np.array([centre_of[pi] for pi in pl.skin_polys], np.int64))
