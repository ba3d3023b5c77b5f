"""A perforated crease from first principles: its moment–rotation law per unit length.

The crease of a skin is a strip of bare substrate (thickness ``t``) between the edges of two
bonded stiffening panels, ``width`` apart, perforated along its middle line by dashes (slots
``dash`` long and ``kerf`` wide, one every ``pitch``). Folding the panels by a total angle ``φ``
bends the strip; the law wanted is the moment per unit length of crease ``m(φ)`` and its
small-angle slope ``k = dm/dφ`` (N·mm/rad per mm = N/rad).

Two routes, independent of each other:

* **Plate theory** (:class:`Crease`'s properties). An uncut strip between rigid panels, bent by
  its edges' rotations under pure moment, takes a constant curvature ``φ / w`` in cylindrical
  bending: ``m = D φ / w`` with ``D = E t³ / (12 (1 − ν²))``, exactly, at any angle (an
  inextensible Kirchhoff strip). The dashes remove the fraction ``f_cut = dash / pitch`` of the
  cut line; the energy principles bracket the perforated strip's stiffness
  (:meth:`Crease.bounds`):

  - *upper* (kinematic, Voigt-like): the uniform cylindrical curvature is admissible in the
    perforated strip too, so ``k ≤ (D / w) (1 − dash·kerf / (pitch·w))`` (the material's area
    fraction);
  - *lower* (static, Reuss-like): the ligaments alone carry the moment — fibres across the
    crease through the ligaments, ``M_yy = m / f`` (``f = 1 − dash/pitch``), the fibres through
    the dashes unloaded, ``M_xx = M_xy = 0`` — a statically admissible field whose
    complementary energy gives ``k ≥ f E t³ / (12 w)``.

  Between the two, the *series* estimate (:meth:`Crease.series`) puts a band of width ``b``
  around the cut line whose moment flows through the ligaments only in series with the uncut
  rest: ``k = D / (w + b (1/f − 1))``. With ``b = kerf`` it is the naive "ligaments of length
  kerf" estimate; the virtual test measures the band that fits (:func:`effective_band`).

* **A CalculiX virtual test** (:func:`virtual_test`): one period of the crease (``n_pitch`` of them)
  meshed with S6 shells (:func:`kiriskin.fe.mesh.mesh_polygons`), the dash cut out as a rectangular
  slot, plus one element row of panel on each side. The panel bands carry a bonded 0.55 mm panel's
  bending stiffness (:data:`PANEL_STIFFENING`) and their nodes are prescribed: panel A turns by ``−φ/2``
  about its fixed edge line, panel B by ``+φ/2`` about its edge line, which translates freely (pure
  moment). The ends along the crease are mirror planes of the infinite crease (default) or tied
  periodically (:data:`ENDS`). ``*STATIC, NLGEOM`` to large angles. The moment is that of panel A's
  reactions about its edge line; the strain energy gives a second route; :func:`fit_linear` fits ``k``
  on the small-angle part and :func:`validity_angle` gives the angle where the secant leaves the linear
  law by more than 5 %.

Units mm, N, MPa. See ``docs/crease.md``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from kiriskin.errors import bad_value, is_positive_number
from kiriskin.fe import deck as D
from kiriskin.fe.runner import Ccx, run
from kiriskin.specimen.material import PETG_YIELD

#: Default kerf (mm): the cut width of a CO2 laser in thin PETG/PET film, 0.1 mm (a focused CO2
#: beam's spot is 0.1–0.2 mm; docs/fabrication.md's example compensates 0.15 mm). A parameter.
DEFAULT_KERF = 0.1
#: Default free width (mm) between the bonded panels' edges. A 0.5 mm panel on the inner side of a
#: fold by ``φ`` touches the other panel unless the bent strip is at least ``h φ`` wide (the panel
#: edges' inner corners meet at the centre of curvature when ``R = w / φ`` falls to ``h``); 1 mm
#: lets the 0.5 mm panels fold by 2 rad (115°) either way.
DEFAULT_WIDTH = 1.0
#: The panel bands' modulus over the substrate's: a bonded 0.55 mm panel's bending stiffness carried by a
#: band of substrate thickness, ``(0.55 / 0.05)³``. The bands' nodes are prescribed; their stiffness keeps
#: the shell's through-thickness fibres in them from turning on their own (with the substrate's modulus a
#: clamp through the mid-surface alone measured 4 % soft at w = 1 mm, ν = 0).
PANEL_STIFFENING = (0.55 / 0.05) ** 3
#: The secant's departure from the linear fit that ends the law's range of validity.
VALIDITY_TOL = 0.05
#: Fold angles (rad) of the linear fit: the increments up to this angle.
FIT_ANGLE = math.radians(10.0)
#: PETG's yield stress (MPa): the specimen layer's (:data:`kiriskin.specimen.material.PETG_YIELD`).
YIELD_STRESS = PETG_YIELD


def _finite(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class Crease:
    """One perforated crease (mm, MPa): substrate thickness ``t``, ``dash`` length (0: uncut),
    ``pitch`` of the dashes, ``kerf`` (the slots' width), free ``width`` between the panels'
    edges, the substrate's ``E`` and ``nu``.

    >>> c = Crease()
    >>> round(c.k_plate, 5), c.ligament
    (0.02678, 0.5)
    >>> Crease(dash=1.2)
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignError: crease pitch must satisfy pitch > dash = 1.2 mm (a ligament between dashes), got 1.0
    """

    t: float = 0.05
    dash: float = 0.5
    pitch: float = 1.0
    kerf: float = DEFAULT_KERF
    width: float = DEFAULT_WIDTH
    E: float = 2200.0
    nu: float = 0.38

    def __post_init__(self) -> None:
        for name in ("t", "pitch", "width", "E"):
            v = getattr(self, name)
            if not (_finite(v) and is_positive_number(v)):
                raise bad_value(f"crease {name}", f"a finite {name} > 0", v)
        for name in ("dash", "kerf"):
            v = getattr(self, name)
            if not (_finite(v) and v >= 0):
                raise bad_value(f"crease {name}", f"a finite {name} >= 0 mm", v)
        if not (_finite(self.nu) and -1.0 < self.nu < 0.5):
            raise bad_value("crease nu", "-1 < nu < 0.5", self.nu)
        if not self.pitch > self.dash:
            raise bad_value("crease pitch", f"pitch > dash = {self.dash:g} mm (a ligament between dashes)", self.pitch)
        if self.dash > 0 and not self.kerf > 0:
            raise bad_value("crease kerf", "kerf > 0 mm when the crease is perforated (a slot to mesh)", self.kerf)
        if self.dash > 0 and not self.kerf < 0.5 * self.width:
            raise bad_value("crease kerf", f"kerf < width / 2 = {0.5 * self.width:g} mm (the slot inside the strip)",
                            self.kerf)

    def with_(self, **changes) -> "Crease":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    @property
    def D(self) -> float:
        """Plate bending modulus ``E t³ / (12 (1 − ν²))`` (N·mm)."""
        return self.E * self.t ** 3 / (12.0 * (1.0 - self.nu ** 2))

    @property
    def B(self) -> float:
        """Beam bending modulus per width ``E t³ / 12`` (N·mm; no anticlastic restraint)."""
        return self.E * self.t ** 3 / 12.0

    @property
    def ligament(self) -> float:
        """Ligament fraction of the cut line ``f = 1 − dash / pitch``."""
        return 1.0 - self.dash / self.pitch

    @property
    def k_plate(self) -> float:
        """The uncut strip's stiffness per unit length ``D / w`` (N/rad), exact at any angle."""
        return self.D / self.width

    def bounds(self) -> tuple[float, float]:
        """``(lower, upper)`` bracket of the linear stiffness per length (N/rad), from the energy principles:
        ``f E t³ / (12 w)`` (ligaments alone, static) and ``(D / w)(1 − dash kerf / (pitch w))`` (uniform
        curvature over the material, kinematic). An uncut crease has ``lower = B / w < D / w = upper``."""
        lower = self.ligament * self.B / self.width
        upper = self.k_plate * (1.0 - self.dash * self.kerf / (self.pitch * self.width))
        return lower, upper

    def series(self, band: float | None = None) -> float:
        """The series estimate ``D / (w + b (1/f − 1))`` (N/rad): a band ``b`` (default the kerf) carried by
        the ligaments only, in series with the uncut strip. Not a bound."""
        b = self.kerf if band is None else float(band)
        if not (_finite(b) and 0 <= b <= self.width):
            raise bad_value("band", f"0 <= band <= width = {self.width:g} mm", band)
        return self.D / (self.width + b * (1.0 / self.ligament - 1.0))

    def surface_mises(self, angle):
        """The uncut strip's surface von Mises stress (MPa) at the fold ``angle`` (rad): cylindrical bending,
        ``σ_yy = E t κ / (2 (1 − ν²))`` with ``κ = φ / w``, ``σ_xx = ν σ_yy`` (no strain along the crease),
        so ``σ_vM = σ_yy √(1 − ν + ν²)``."""
        s_yy = self.E * self.t * (np.asarray(angle, float) / self.width) / (2.0 * (1.0 - self.nu ** 2))
        return s_yy * math.sqrt(1.0 - self.nu + self.nu ** 2)

    def yield_angle(self, yield_stress: float = YIELD_STRESS) -> float:
        """Fold angle (rad) at which the uncut strip's surface reaches ``yield_stress`` (MPa, PETG's 50) in
        von Mises (:meth:`surface_mises`). The perforated crease's ligaments get there earlier
        (:attr:`CreaseTest.ligament_stress`)."""
        return float(yield_stress / self.surface_mises(1.0))


def effective_band(crease: Crease, k: float) -> float:
    """The band ``b`` (mm) for which the series estimate gives ``k``: ``(D / k − w) / (1/f − 1)``;
    ``D / k`` itself is the width of an uncut strip of the same stiffness."""
    if crease.dash == 0:
        raise bad_value("crease dash", "dash > 0 (an uncut crease has no band)", crease.dash)
    return (crease.D / k - crease.width) / (1.0 / crease.ligament - 1.0)


# --- the virtual test's mesh -------------------------------------------------------------------------------


#: End conditions along the crease. ``"mirror"`` (the default): both ends are mirror planes of the
#: infinite crease (the ligaments' middles, the dashes being centred in the period): ``u_x = 0`` and the
#: rotations about y and z held (ccx makes each end node a knot, its through-thickness fibre rigid).
#: ``"periodic"``: each end node's translations tied to its image one period on (``*EQUATION``); ccx ties
#: the shell's mid-surface nodes only, so the end fibres turn freely (``M_xx = 0`` there) and the strip is
#: soft near its ends by an amount that falls like ``1 / L`` (measured in docs/crease.md). ``"symmetric"``:
#: ``u_x = 0`` on the mid-surface of both ends (the same freedom as ``"periodic"``).
ENDS = ("mirror", "periodic", "symmetric")


@dataclass(frozen=True)
class CreaseModel:
    """The strip's shell model and its bookkeeping: length ``L`` along the crease, ``size``, the panel
    bands ``band_a`` (y <= −w/2, turned about the fixed line y = −w/2) and ``band_b`` (y >= w/2, turned
    about the line y = w/2, which is free to translate) with their offsets ``dy`` from their lines,
    ``master_b`` (a node of line B that carries band B's translation), the dummy ``turn`` node (its
    prescribed displacement is ``(cos α − 1, sin α)`` of B's turn), the end pairs ``(slaves, masters)``
    (``ends == "periodic"``) or the end nodes ``end_nodes`` (``"mirror"``, ``"symmetric"``)."""

    model: D.ShellModel
    crease: Crease
    L: float
    size: float
    band_a: np.ndarray
    band_b: np.ndarray
    dy_a: np.ndarray
    dy_b: np.ndarray
    master_b: int
    turn: int
    ends: str
    slaves: np.ndarray
    masters: np.ndarray
    end_nodes: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.model.n_nodes

    @property
    def n_elements(self) -> int:
        return len(self.model.elements)


def crease_model(crease: Crease, size: float = 0.05, *, n_pitch: int = 1, kerf_size: float | None = None,
                 ends: str = "mirror", panel_band: float | None = None, round_ends: bool = False) -> CreaseModel:
    """Mesh ``n_pitch`` pitches of the crease (S6, element size ``size`` mm; ``kerf_size``, default
    ``size / 2``, in the band of the dashes) with one element row of panel beyond each edge, the dashes
    ``dash × kerf`` cut out, centred at ``(i + ½) pitch``, so the ends ``x = 0, L`` lie in the middle of a
    ligament. ``panel_band``: the width of the prescribed panel bands (default one element, at most w/2; the
    law does not depend on it: 0.05 and 0.2 mm gave the same k to 2e-6 on the uncut strip). ``round_ends``:
    the slots end in semicircles of radius kerf/2 (a laser's slot; the burned length stays ``dash``), the
    material round them meshed as fans of triangles; default square ends (a rectangle ``dash × kerf``)."""
    from kiriskin.fe.mesh import mesh_polygons

    if not (_finite(size) and size > 0):
        raise bad_value("size", "size > 0 (mm)", size)
    if not (isinstance(n_pitch, (int, np.integer)) and not isinstance(n_pitch, bool) and n_pitch >= 1):
        raise bad_value("n_pitch", "an integer >= 1", n_pitch)
    if ends not in ENDS:
        raise bad_value("ends", f"one of {ENDS}", ends)
    ks = 0.5 * size if kerf_size is None else kerf_size
    if not (_finite(ks) and ks > 0):
        raise bad_value("kerf_size", "kerf_size > 0 (mm)", kerf_size)
    if round_ends not in (True, False):
        raise bad_value("round_ends", "True or False", round_ends)
    c = crease
    p, w = c.pitch, c.width
    L = n_pitch * p
    cut = c.dash > 0
    r = 0.5 * c.kerf
    if cut and round_ends and not c.dash >= c.kerf:
        raise bad_value("crease dash", f"dash >= kerf = {c.kerf:g} mm for round-ended slots", c.dash)
    xs = [0.0]
    for i in range(n_pitch):
        xc = (i + 0.5) * p
        if cut and round_ends:  # the caps' chords: where each semicircle starts
            xs += [xc - 0.5 * c.dash, xc - 0.5 * c.dash + r, xc + 0.5 * c.dash - r, xc + 0.5 * c.dash]
        elif cut:
            xs += [xc - 0.5 * c.dash, xc + 0.5 * c.dash]
        xs.append((i + 1) * p)
    band = min(size, 0.5 * w) if panel_band is None else panel_band
    if not (_finite(band) and band > 0):
        raise bad_value("panel_band", "None or panel_band > 0 (mm)", panel_band)
    band = float(band)
    inner = [-0.5 * c.kerf, 0.5 * c.kerf] if cut else [0.0]
    ys = [-0.5 * w - band, -0.5 * w] + inner + [0.5 * w, 0.5 * w + band]
    kerf_row = 2 if cut else -1  # the row of the dashes (between ys[2] and ys[3])
    V = {(i, j): (x, y) for i, x in enumerate(xs) for j, y in enumerate(ys)}
    polys, sizes = [], []
    per = 5 if round_ends else 3  # intervals of xs per pitch
    fine = min(size, float(ks), c.kerf)
    n_arc = max(2, int(math.ceil(0.5 * math.pi * r / fine)))  # segments of each quarter circle
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            q = i % per
            if j != kerf_row or (not round_ends and q != 1) or (round_ends and q in (0, 4)):
                poly = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                if j == kerf_row and round_ends:  # a ligament: the cap's apex on its edge toward the slot
                    mid = ("apex", i + 1) if q == 0 else ("apex", i)
                    V[mid] = (xs[i + 1] if q == 0 else xs[i], 0.0)
                    poly = poly[:2] + [mid] + poly[2:] if q == 0 else poly + [mid]
                polys.append(poly)
                sizes.append(fine if j == kerf_row else size)
                continue
            if not round_ends or q == 2:  # the slot
                continue
            # a cap (q = 1: the left end, its apex at xs[i]; q = 3: the right end, apex at xs[i + 1]):
            # the material around the semicircle, as fans of triangles from the cell's two outer corners
            apex_i, chord_i = (i, i + 1) if q == 1 else (i + 1, i)
            xa, xch = xs[apex_i], xs[chord_i]
            sgn = 1.0 if xa > xch else -1.0
            V[("apex", apex_i)] = (xa, 0.0)
            for side, jj in ((1.0, j + 1), (-1.0, j)):
                arc = [(chord_i, jj)]
                for k in range(1, n_arc):
                    th = 0.5 * math.pi * k / n_arc
                    key = ("arc", chord_i, side, k)
                    V[key] = (xch + sgn * r * math.sin(th), side * r * math.cos(th))
                    arc.append(key)
                arc.append(("apex", apex_i))
                corner = (apex_i, jj)
                for a, b in zip(arc[:-1], arc[1:]):
                    tri = [corner, a, b]
                    P = np.array([V[k] for k in tri])
                    if (P[1, 0] - P[0, 0]) * (P[2, 1] - P[0, 1]) - (P[1, 1] - P[0, 1]) * (P[2, 0] - P[0, 0]) < 0:
                        tri = tri[::-1]
                    polys.append(tri)
                    sizes.append(fine)
    m = mesh_polygons(V, polys, size, sizes)
    N = len(m.nodes)
    tol = 1e-7 * max(L, w)
    x, y = m.nodes[:, 0], m.nodes[:, 1]
    band_a = np.flatnonzero(y < -0.5 * w + tol)
    band_b = np.flatnonzero(y > 0.5 * w - tol)
    line_b = band_b[np.abs(y[band_b] - 0.5 * w) < tol]
    master_b = int(line_b[np.argmin(np.abs(x[line_b] - 0.5 * L))])
    in_band = np.zeros(N, bool)
    in_band[band_a] = in_band[band_b] = True
    left = np.flatnonzero((np.abs(x) < tol) & ~in_band)
    right = np.flatnonzero((np.abs(x - L) < tol) & ~in_band)
    left, right = left[np.argsort(y[left])], right[np.argsort(y[right])]
    if len(left) != len(right) or np.max(np.abs(y[left] - y[right]), initial=0.0) > tol:
        raise bad_value("crease mesh", "matching nodes on the two periodic ends", (len(left), len(right)))
    X = np.concatenate([np.column_stack([m.nodes, np.zeros(N)]), [[0.5 * L, 0.5 * w, 0.0]]])
    turn = N
    sec = D.Section("crease", c.t, c.E, c.nu)
    panel = D.Section("panel", c.t, c.E * PANEL_STIFFENING, c.nu)
    section = np.zeros(len(m.elements), np.int64)
    cy = m.nodes[m.elements[:, :3], 1].mean(axis=1)
    section[np.abs(cy) > 0.5 * w] = 1
    sets = {"BANDA": band_a, "BANDB": band_b, "MASTERB": np.array([master_b]), "TURN": np.array([turn])}
    model = D.ShellModel(X, m.elements, "S6", section, (sec, panel), sets)
    periodic = ends == "periodic"
    empty = np.zeros(0, np.int64)
    dy_a, dy_b = y[band_a] + 0.5 * w, y[band_b] - 0.5 * w
    dy_a[np.abs(dy_a) < tol] = 0.0
    dy_b[np.abs(dy_b) < tol] = 0.0
    return CreaseModel(model, c, L, float(size), band_a, band_b, dy_a, dy_b,
                       master_b, turn, ends, right if periodic else empty, left if periodic else empty,
                       empty if periodic else np.concatenate([left, right]))


#: Points per increment of the amplitude tables of the panels' turns (cos α − 1, sin α).
TABLE_POINTS = 4


def deck(cm: CreaseModel, angle: float, increments: int = 20, *, stress: bool = False) -> str:
    """The ``.inp`` text: the strip folded to the total ``angle`` (rad) in ``increments`` equal increments
    (``*STATIC, NLGEOM``; ccx may cut an increment back).

    Panel A's band turns by ``−α(t)``, ``α = angle · t / 2``, about the fixed line ``y = −w/2``: its nodes'
    displacements are prescribed, ``u = (0, dy (cos α − 1), −dy sin α)`` (``dy`` the offset from the line);
    panel B's band turns by ``+α`` about the line ``y = w/2`` and translates with its master node:
    ``u_i = u_master + dy (0, cos α − 1, sin α)`` (``*EQUATION`` through the dummy node ``TURN``, whose
    displacement is prescribed to ``(0, cos α − 1, sin α)``). The amplitude tables hold the exact values
    at :data:`TABLE_POINTS` times per increment."""
    if not (_finite(angle) and 0 < angle < 2 * math.pi):
        raise bad_value("angle", "0 < angle < 2 pi (rad)", angle)
    if not (isinstance(increments, (int, np.integer)) and increments >= 1):
        raise bad_value("increments", "an integer >= 1", increments)
    cards = D.model_cards(cm.model)
    tt = np.linspace(0.0, 1.0, TABLE_POINTS * increments + 1)
    alpha = 0.5 * angle * tt
    for name, vals in (("COSM1", np.cos(alpha) - 1.0), ("SIN", np.sin(alpha))):
        cards.append(f"*AMPLITUDE, NAME={name}")
        pairs = [f"{D.num(a)}, {D.num(b)}" for a, b in zip(tt, vals)]
        cards += [", ".join(pairs[i:i + 4]) for i in range(0, len(pairs), 4)]
    eq = ["*EQUATION"]
    if cm.ends == "periodic":
        for s, mm in zip(cm.slaves, cm.masters):
            for dof in (1, 2, 3):
                eq += ["2", f"{s + 1}, {dof}, 1., {mm + 1}, {dof}, -1."]
    for n, dy in zip(cm.band_b, cm.dy_b):
        if n == cm.master_b:
            continue
        for dof in (2, 3):
            eq += ["3", f"{n + 1}, {dof}, 1., {cm.master_b + 1}, {dof}, -1., {cm.turn + 1}, {dof}, {D.num(-dy)}"]
    cards += eq
    cards += ["*BOUNDARY"] + D.boundary(cm.band_a, 1, 1) + D.boundary(cm.band_b, 1, 1) + D.boundary([cm.turn], 1, 1)
    if cm.ends in ("symmetric", "mirror"):
        cards += D.boundary(cm.end_nodes, 1, 1)
    if cm.ends == "mirror":
        cards += D.boundary(cm.end_nodes, 5, 6)
    dt = 1.0 / increments
    cards += [f"*STEP, NLGEOM, INC={50 * increments}", "*STATIC", f"{D.num(dt)}, 1.0, {D.num(dt * 1e-4)}, {D.num(dt)}"]
    cards += ["*BOUNDARY, AMPLITUDE=COSM1"]
    moving = [(n, dy) for n, dy in zip(cm.band_a, cm.dy_a) if dy != 0]
    cards += [f"{n + 1}, 2, 2, {D.num(dy)}" for n, dy in moving] + [f"{cm.turn + 1}, 2, 2, 1."]
    cards += ["*BOUNDARY, AMPLITUDE=SIN"]
    cards += [f"{n + 1}, 3, 3, {D.num(-dy)}" for n, dy in moving] + [f"{cm.turn + 1}, 3, 3, 1."]
    line_a = [n for n, dy in zip(cm.band_a, cm.dy_a) if dy == 0]
    cards += ["*BOUNDARY"] + D.boundary(line_a, 2, 3)
    cards += ["*NODE PRINT, NSET=BANDA", "U, RF", "*NODE PRINT, NSET=MASTERB", "U",
              "*EL PRINT, ELSET=EALL, TOTALS=ONLY", "ELSE"]
    if stress:  # the expanded shells' stresses at their top, middle and bottom nodes
        cards += ["*EL FILE, OUTPUT=3D", "S"]
    cards += ["*END STEP"]
    return "\n".join(cards) + "\n"


# --- the run and its law --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CreaseTest:
    """One virtual test: ``angle`` (n,) the total fold (rad) of every converged increment, ``moment`` (n,) the
    moment per unit length (N·mm/mm = N) from panel A's reactions, ``energy`` (n,) the strain energy per
    length (N·mm/mm), ``net_force`` (n,) panel A's largest reaction-force component over the moment's scale
    ``|M| / w`` (pure moment: ~0); ``k`` the linear fit (N/rad), ``valid_to`` the angle (rad) where the
    secant leaves it by :data:`VALIDITY_TOL` (``nan``: not within the run); the mesh's ``size``, pitches,
    ends, nodes and elements, ccx's wall time (s), ``completed`` (the whole step converged) and ccx's
    message when it did not."""

    crease: Crease
    angle: np.ndarray
    moment: np.ndarray
    energy: np.ndarray
    net_force: np.ndarray
    k: float
    valid_to: float
    size: float
    n_pitch: int
    ends: str
    n_nodes: int
    n_elements: int
    seconds: float
    completed: bool
    message: str = ""
    ligament_stress: np.ndarray = field(default_factory=lambda: np.zeros(0))
    peak_stress: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def energy_moment(self) -> np.ndarray:
        """The moment per length from the energy, ``dU/dφ`` at the increments' midpoints (n − 1,) — the
        second route to the moment."""
        a = np.concatenate([[0.0], self.angle])
        u = np.concatenate([[0.0], self.energy])
        return np.diff(u) / np.diff(a)

    @property
    def max_angle(self) -> float:
        return float(self.angle[-1]) if len(self.angle) else 0.0


def fit_linear(angle, moment, upto: float = FIT_ANGLE) -> float:
    """Least-squares slope through the origin of ``moment`` against ``angle`` over ``angle <= upto``
    (at least the first point)."""
    a, m = np.asarray(angle, float), np.asarray(moment, float)
    sel = a <= upto * (1 + 1e-9)
    if not sel.any():
        sel = np.zeros(len(a), bool)
        sel[np.argmin(a)] = True
    return float(np.dot(a[sel], m[sel]) / np.dot(a[sel], a[sel]))


def validity_angle(angle, moment, k: float, tol: float = VALIDITY_TOL) -> float:
    """The first angle where the secant ``moment / angle`` departs from ``k`` by more than ``tol``, linearly
    interpolated between increments (``nan`` when it never does over the run)."""
    a, m = np.asarray(angle, float), np.asarray(moment, float)
    dev = np.abs(m / (k * a) - 1.0)
    over = np.flatnonzero(dev > tol)
    if len(over) == 0:
        return float("nan")
    i = over[0]
    if i == 0:
        return float(a[0])
    d0, d1 = dev[i - 1], dev[i]
    return float(a[i - 1] + (tol - d0) / (d1 - d0) * (a[i] - a[i - 1]))


#: Default largest fold of the virtual test (rad): 150°.
MAX_ANGLE = math.radians(150.0)


@dataclass(frozen=True)
class CreaseMesh:
    """How :func:`virtual_test` meshes the crease (:func:`crease_model`'s options): element ``size`` (mm),
    ``n_pitch`` pitches, ``kerf_size`` in the band of the dashes (``None``: ``size / 2``), the ``ends``
    (``"mirror"`` or ``"periodic"``) and ``round_ends`` (round-ended slots)."""

    size: float = 0.05
    n_pitch: int = 1
    kerf_size: float | None = None
    ends: str = "mirror"
    round_ends: bool = False


def virtual_test(crease: Crease, ccx: Ccx, *, mesh: CreaseMesh = CreaseMesh(), angle: float = MAX_ANGLE,
                 increments: int = 30, job: str = "crease", stress: bool = False) -> CreaseTest:
    """Fold the crease, meshed as ``mesh`` says (:class:`CreaseMesh`), to ``angle`` (rad, total) in ccx
    (``ccx.folder`` required; ``ccx.threads``, ``ccx.timeout``) and read its law. A run that stops early
    returns what converged (``completed = False`` and ccx's message); one with nothing converged raises
    :class:`~kiriskin.fe.runner.CalculixError`. ``stress``: also write the stresses and read the surface
    von Mises stress at the ligament's middle and its peak over the strip (:func:`surface_stresses`)."""
    from kiriskin.fe.results import read_kept
    from kiriskin.fe.runner import CalculixError

    if ccx.folder is None:
        raise bad_value("ccx.folder", "a folder for the crease's deck and results", ccx.folder)
    cm = crease_model(crease, mesh.size, n_pitch=mesh.n_pitch, kerf_size=mesh.kerf_size, ends=mesh.ends,
                      round_ends=mesh.round_ends)
    text = deck(cm, angle, increments, stress=stress)
    t0 = time.perf_counter()
    failed: Exception | None = None
    try:
        r = run(text, ccx.folder, job=job, threads=ccx.threads, timeout=ccx.timeout)
        dat_path = r.path(".dat")
    except CalculixError as exc:
        failed = exc
        dat_path = Path(ccx.folder) / f"{job}.dat"
    seconds = time.perf_counter() - t0
    dat = read_kept(dat_path, "BANDA", failed)
    out = law(cm, dat, angle, seconds, failed)
    if stress:
        lig, peak = surface_stresses(cm, Path(ccx.folder) / f"{job}.frd", out.angle / angle)
        out = replace(out, ligament_stress=lig, peak_stress=peak)
    return out


def mises(S) -> np.ndarray:
    """Von Mises stress of stress rows ``(…, 6)`` ordered xx, yy, zz, xy, yz, zx."""
    S = np.asarray(S, float)
    xx, yy, zz, xy, yz, zx = (S[..., i] for i in range(6))
    return np.sqrt(0.5 * ((xx - yy) ** 2 + (yy - zz) ** 2 + (zz - xx) ** 2) + 3.0 * (xy ** 2 + yz ** 2 + zx ** 2))


def surface_stresses(cm: CreaseModel, frd_path, times) -> tuple[np.ndarray, np.ndarray]:
    """From the ``.frd`` stresses of the expanded shells (``OUTPUT=3D``) at each step time of ``times``: the
    von Mises stress (MPa) at the surfaces' point of the period's end line ``x = 0`` nearest the crease's
    middle ``y = 0`` (the middle of a ligament, or of the uncut strip), the larger of the two faces, and the
    peak over every surface node of the strip (panel bands and their edge lines left out; at the slots'
    corners the stress is singular, so the peak grows with mesh refinement)."""
    from kiriskin.fe.results import FRD_TIME_TOL, read_frd
    from kiriskin.fe.runner import CalculixError

    frd = read_frd(frd_path)
    X = frd.nodes
    c = cm.crease
    tol = 1e-6 * max(cm.L, c.width)
    surf = np.abs(np.abs(X[:, 2]) - 0.5 * c.t) < 1e-6 * max(c.t, 1.0)
    strip = surf & (np.abs(X[:, 1]) < 0.5 * c.width - tol)
    end = strip & (np.abs(X[:, 0]) < tol)
    y_mid = np.min(np.abs(X[end, 1]))
    mid = end & (np.abs(np.abs(X[:, 1]) - y_mid) < tol)
    index = {int(n): i for i, n in enumerate(frd.node_ids)}
    blocks = frd.select("STRESS")
    values = np.array([b.value for b in blocks])
    lig, peak = [], []
    for t in np.asarray(times, float):
        hit = np.flatnonzero(np.abs(values - t) <= FRD_TIME_TOL * max(abs(t), 1e-12))
        if len(hit) == 0:
            raise CalculixError(f"no .frd stress block at step time {t:g} in {Path(frd_path).parent}")
        b = blocks[hit[0]]
        vm = np.full(len(X), np.nan)
        rows = np.array([index[int(n)] for n in b.ids])
        vm[rows] = mises(b.values[:, :6])
        lig.append(np.nanmax(vm[mid]))
        peak.append(np.nanmax(vm[strip]))
    return np.array(lig), np.array(peak)


def yield_angle(angle, stress, yield_stress: float = YIELD_STRESS) -> float:
    """The fold angle where ``stress`` (MPa, rising from 0 at 0) first reaches ``yield_stress``, interpolated
    linearly (from the origin before the first increment); ``nan`` if it never does."""
    a = np.concatenate([[0.0], np.asarray(angle, float)])
    s = np.concatenate([[0.0], np.asarray(stress, float)])
    over = np.flatnonzero(s >= yield_stress)
    if len(over) == 0:
        return float("nan")
    i = over[0]
    return float(a[i - 1] + (yield_stress - s[i - 1]) / (s[i] - s[i - 1]) * (a[i] - a[i - 1]))


def law(cm: CreaseModel, dat, angle: float, seconds: float = float("nan"),
        failed: Exception | None = None) -> CreaseTest:
    """The :class:`CreaseTest` of a run's ``.dat`` tables (:func:`virtual_test`'s reader) for a deck folded to
    ``angle``: the moment is that of panel A's reactions about its line, ``−Σ (r − r_A) × f`` (deformed
    positions ``r``), the fold ``angle · t``."""
    t, ids, U = dat.series("displacements", "BANDA")
    _, ids_f, F = dat.series("forces", "BANDA")
    if len(ids_f) != len(ids) or np.any(ids_f != ids):
        raise bad_value("crease .dat", "the same nodes in the displacement and force tables of BANDA", "others")
    X = cm.model.nodes[ids - 1]
    r = X[None] + U
    ry = r[:, :, 1] + 0.5 * cm.crease.width
    rz = r[:, :, 2]
    m_total = -np.sum(ry * F[:, :, 2] - rz * F[:, :, 1], axis=1)  # the strip's moment on panel A, about x
    moment = m_total / cm.L
    n = len(t)
    try:
        energy = dat.series("total internal energy", "EALL")[2][:, 0, 0] / cm.L
    except Exception:  # noqa: BLE001 - a missing totals table leaves the energy route out
        energy = np.full(n, np.nan)
    scale = np.maximum(np.abs(m_total), 1e-300) / cm.crease.width
    net = np.max(np.abs(F.sum(axis=1)), axis=1) / scale
    phi = angle * t
    k = fit_linear(phi, moment)
    valid = validity_angle(phi, moment, k)
    completed = failed is None and n > 0 and abs(t[-1] - 1.0) < 1e-6
    return CreaseTest(cm.crease, phi, moment, energy, net, k, valid, cm.size, int(round(cm.L / cm.crease.pitch)),
                      cm.ends, cm.n_nodes, cm.n_elements, seconds, completed, "" if failed is None else str(failed))


# --- studies and their tables -----------------------------------------------------------------------------


#: Element sizes (mm) of the mesh-convergence study: halved each time.
CONVERGENCE_SIZES = (0.1, 0.05, 0.025)
#: Element size (mm) of the parameter study (coarse: its error is read off the convergence table).
STUDY_SIZE = 0.1
#: The parameter study: each parameter's values, the others at the default crease.
STUDY = {"t": (0.03, 0.05, 0.08), "dash": (0.0, 0.25, 0.5, 0.75), "pitch": (0.75, 1.0, 1.5, 2.0),
         "kerf": (0.05, 0.1, 0.2), "width": (0.5, 1.0, 2.0)}


def _sub(ccx: Ccx, name: str) -> Ccx:
    return replace(ccx, folder=Path(ccx.folder) / name)


def small_angle(crease: Crease, ccx: Ccx, *, size: float, job: str, n_pitch: int = 1,
                ends: str = "mirror") -> CreaseTest:
    """The linear stiffness's run: folded to :data:`FIT_ANGLE` in 2 increments (the same two fit points,
    5° and 10°, as the default 30-increment run to 150°)."""
    return virtual_test(crease, _sub(ccx, job), mesh=CreaseMesh(size=size, n_pitch=n_pitch, ends=ends),
                        angle=FIT_ANGLE, increments=2, job="crease")


def convergence(crease: Crease, ccx: Ccx, sizes=CONVERGENCE_SIZES, *, uncut: bool = True) -> list:
    """:func:`small_angle` at every element size of ``sizes`` (``ccx.folder``/``conv-<i>``): a list of
    ``(perforated, uncut)`` pairs, the uncut strip (``dash = 0``) at the same size the check against the
    exact ``D / w`` (``None`` with ``uncut=False``)."""
    out = []
    for i, s in enumerate(sizes):
        ref = small_angle(crease.with_(dash=0.0), ccx, size=s, job=f"conv-uncut-{i}") if uncut else None
        out.append((small_angle(crease, ccx, size=s, job=f"conv-{i}"), ref))
    return out


def parameter_study(ccx: Ccx, base: Crease = Crease(), values: dict = STUDY, size: float = STUDY_SIZE) -> dict:
    """``{parameter: [CreaseTest, ...]}``: :func:`small_angle` with one parameter changed at a time."""
    out = {}
    for name, vals in values.items():
        out[name] = [small_angle(base.with_(**{name: v}), ccx, size=size, job=f"study-{name}-{i}")
                     for i, v in enumerate(vals)]
    return out


def exponent(x, k) -> float:
    """Least-squares slope of ``log k`` against ``log x`` (the scaling exponent)."""
    lx, lk = np.log(np.asarray(x, float)), np.log(np.asarray(k, float))
    return float(np.polyfit(lx, lk, 1)[0])


def _f(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}" if math.isfinite(v) else "—"


def law_markdown(test: CreaseTest, angles_deg=(10, 30, 60, 90, 120, 150)) -> str:
    """The moment–rotation table of a crease's run, with its fitted law."""
    c = test.crease
    rows = ["| fold φ (°) | m (N·mm/mm) | m / (k φ) | m / (D φ / w) |", "|---|---|---|---|"]
    for a in angles_deg:
        i = int(np.argmin(np.abs(np.degrees(test.angle) - a)))
        rows.append(f"| {np.degrees(test.angle[i]):.0f} | {test.moment[i]:.4g} "
                    f"| {test.moment[i] / (test.k * test.angle[i]):.4f} "
                    f"| {test.moment[i] / (c.k_plate * test.angle[i]):.4f} |")
    end = f"{np.degrees(test.max_angle):.0f}°"
    valid = f"beyond the run's {end}" if not math.isfinite(test.valid_to) else f"{np.degrees(test.valid_to):.0f}°"
    two = validity_angle(test.angle, test.moment, test.k, 0.02)
    two = f"beyond {end}" if not math.isfinite(two) else f"{np.degrees(two):.0f}°"
    what = (f"dash {c.dash:g} mm at pitch {c.pitch:g} mm, kerf {c.kerf:g} mm" if c.dash > 0 else "uncut")
    line = (f"Crease t = {c.t:g} mm, {what}, w = {c.width:g} mm, E = {c.E:g} MPa, ν = {c.nu:g}; "
            f"S6 mesh {test.size:g} mm, "
            f"{test.n_nodes} nodes, {len(test.angle)} increments: **k = {test.k:.4g} N/rad** per mm of crease "
            f"(= {test.k / c.k_plate:.4f} D/w); secant within {VALIDITY_TOL:.0%} of k up to {valid} "
            f"(within 2 % up to {two})")
    if c.dash > 0:
        lo, hi = c.bounds()
        line += (f"; bracket [{lo:.4g}, {hi:.4g}]; effective width D/k = {c.D / test.k:.3f} mm, "
                 f"band b = {effective_band(c, test.k):.3f} mm")
    rows += ["", line + "."]
    return "\n".join(rows) + "\n"


def convergence_markdown(pairs: list) -> str:
    """The mesh-convergence table of k (:func:`convergence`'s pairs), with the uncut strip's k over ``D / w``."""
    rows = ["| element size (mm) | kerf-band size (mm) | nodes | S6 elements | k (N/rad per mm) | k / (D/w) "
            "| change from the previous | uncut strip: k / (D/w) | k / k_uncut (same mesh) |",
            "|---|---|---|---|---|---|---|---|---|"]
    prev = None
    tests = [p for p, _ in pairs]
    for t, u in pairs:
        ks = min(0.5 * t.size, t.crease.kerf)
        ch = "—" if prev is None else f"{(t.k / prev - 1) * 100:+.2f} %"
        ref = "—" if u is None else f"{u.k / u.crease.k_plate:.4f}"
        rel = "—" if u is None else f"{t.k / u.k:.4f}"
        rows.append(f"| {t.size:g} | {ks:g} | {t.n_nodes} | {t.n_elements} | {t.k:.4g} | {t.k / t.crease.k_plate:.4f} "
                    f"| {ch} | {ref} | {rel} |")
        prev = t.k
    if len(tests) >= 3:
        k1, k2, k3 = (t.k for t in tests[-3:])
        if (k2 - k1) * (k3 - k2) > 0 and abs(k2 - k1) > abs(k3 - k2):
            r = (k2 - k1) / (k3 - k2)
            order = math.log(r) / math.log(2.0)
            kinf = k3 + (k3 - k2) / (r - 1.0)
            rows += ["", f"Observed order {order:.2f}; Richardson extrapolation k∞ = {kinf:.4g} N/rad "
                     f"({(tests[-1].k / kinf - 1) * 100:+.2f} % at the finest mesh)."]
    return "\n".join(rows) + "\n"


_UNITS = {"t": "mm", "dash": "mm", "pitch": "mm", "kerf": "mm", "width": "mm"}


def study_markdown(study: dict) -> str:
    """The parameter study: k, k against D/w and the bracket, the band b, and each parameter's exponent."""
    rows = ["| parameter | value | k (N/rad per mm) | k / (D/w) | lower, upper bound | band b (mm) |",
            "|---|---|---|---|---|---|"]
    exps = []
    for name, tests in study.items():
        for t in tests:
            c = t.crease
            lo, hi = c.bounds()
            b = effective_band(c, t.k) if c.dash > 0 else float("nan")
            rows.append(f"| {name} | {getattr(c, name):g} {_UNITS[name]} | {t.k:.4g} | {t.k / c.k_plate:.3f} "
                        f"| {lo:.4g}, {hi:.4g} | {_f(b, 3)} |")
        pts = [(getattr(t.crease, name), t.k) for t in tests if getattr(t.crease, name) > 0]
        if len(pts) >= 2:
            exps.append(f"{name}: {exponent(*zip(*pts)):+.2f}")
    rows += ["", "Log–log exponents of k (least squares over the values > 0): " + "; ".join(exps) + "."]
    return "\n".join(rows) + "\n"


def ends_markdown(tests: list[CreaseTest]) -> str:
    """The end conditions compared (k of the same crease with mirror or periodic ends, 1 or 3 pitches)."""
    rows = ["| crease | ends | pitches | k (N/rad per mm) | k / (D/w) |", "|---|---|---|---|---|"]
    for t in tests:
        what = "uncut" if t.crease.dash == 0 else "default"
        rows.append(f"| {what} | {t.ends} | {t.n_pitch} | {t.k:.4g} | {t.k / t.crease.k_plate:.4f} |")
    return "\n".join(rows) + "\n"


#: The stress runs: fold and increments (15° steps).
STRESS_ANGLE = math.radians(60.0)
STRESS_INCREMENTS = 4


def stress_runs(crease: Crease, ccx: Ccx, sizes=CONVERGENCE_SIZES, *, round_ends: bool = False) -> list[CreaseTest]:
    """The crease folded to :data:`STRESS_ANGLE` with its stresses, at every element size of ``sizes``
    (``ccx.folder``/``stress-<i>``, ``stress-round-<i>`` with round-ended slots)."""
    tag = "stress-round" if round_ends else "stress"
    return [virtual_test(crease, _sub(ccx, f"{tag}-{i}"), mesh=CreaseMesh(size=s, round_ends=round_ends),
                         angle=STRESS_ANGLE, increments=STRESS_INCREMENTS, stress=True) for i, s in enumerate(sizes)]


def yield_markdown(tests: list[CreaseTest], yield_stress: float = YIELD_STRESS) -> str:
    """First yield (von Mises = ``yield_stress``) of each stress run: at the ligament's middle and anywhere
    (the slots' corners), against the uncut strip's closed form."""
    a0 = f"{np.degrees(tests[0].angle[0]):.0f}°"
    rows = [f"| crease | element size (mm) | σ_vM at the ligament's middle, {a0} (MPa) | yield there at φ | "
            f"peak σ_vM, {a0} (MPa) | peak yields at φ |", "|---|---|---|---|---|---|"]
    for t in tests:
        c = t.crease
        what = "uncut" if c.dash == 0 else f"dash {c.dash:g} / pitch {c.pitch:g}"
        a_l = yield_angle(t.angle, t.ligament_stress, yield_stress)
        a_p = yield_angle(t.angle, t.peak_stress, yield_stress)
        rows.append(f"| {what} | {t.size:g} | {t.ligament_stress[0]:.3g} | {_f(np.degrees(a_l), 3)}° "
                    f"| {t.peak_stress[0]:.3g} | {_f(np.degrees(a_p), 3)}° |")
    c = tests[0].crease.with_(dash=0.0)
    s0 = float(c.surface_mises(tests[0].angle[0]))
    rows += ["", f"Uncut strip, closed form (cylindrical bending): σ_vM = {s0:.3g} "
             f"MPa at {a0}, yield ({yield_stress:g} MPa) at {np.degrees(c.yield_angle(yield_stress)):.3g}°."]
    return "\n".join(rows) + "\n"


#: Element sizes (mm) of the round-ended slots' runs.
ROUND_SIZES = (0.1, 0.05, 0.025)


def round_runs(crease: Crease, ccx: Ccx, sizes=ROUND_SIZES) -> list[tuple[CreaseTest | None, CreaseTest]]:
    """Round-ended slots at every size of ``sizes``: ``(small-angle k run or None at the coarsest size,
    stress run)`` pairs (``ccx.folder``/``round-<i>``, ``stress-round-<i>``)."""
    stresses = stress_runs(crease, ccx, sizes, round_ends=True)
    out = []
    for i, (s, st) in enumerate(zip(sizes, stresses)):
        k = None if i == 0 else virtual_test(crease, _sub(ccx, f"round-{i}"), mesh=CreaseMesh(size=s, round_ends=True),
                                             angle=FIT_ANGLE, increments=2)
        out.append((k, st))
    return out


def round_markdown(pairs, yield_stress: float = YIELD_STRESS) -> str:
    """The round-ended slots: k (where run), the ligament's and the slot ends' first yield, by mesh."""
    a0 = f"{np.degrees(pairs[0][1].angle[0]):.0f}°"
    rows = [f"| element size (mm) | nodes | k (N/rad per mm) | k / (D/w) | σ_vM at the ligament's middle, {a0} (MPa) "
            f"| yield there at φ | peak σ_vM (slot ends), {a0} (MPa) | peak yields at φ |",
            "|---|---|---|---|---|---|---|---|"]
    for k, st in pairs:
        kk = "—" if k is None else f"{k.k:.4g}"
        kr = "—" if k is None else f"{k.k / k.crease.k_plate:.4f}"
        a_l = yield_angle(st.angle, st.ligament_stress, yield_stress)
        a_p = yield_angle(st.angle, st.peak_stress, yield_stress)
        rows.append(f"| {st.size:g} | {st.n_nodes} | {kk} | {kr} | {st.ligament_stress[0]:.3g} "
                    f"| {_f(np.degrees(a_l), 3)}° "
                    f"| {st.peak_stress[0]:.3g} | {_f(np.degrees(a_p), 3)}° |")
    return "\n".join(rows) + "\n"
