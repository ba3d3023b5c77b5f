"""The paper's drag test, predicted: a 5 × 4 tube with panels, opened, held and dragged along foam.

The sequence (paper Section 5.2 and Appendix D.3):

1. **Open** the tube to ``open_mm`` between its end caps (:func:`kiriskin.sim.analysis.run_tube`,
   displacement control) — the rod then holds both caps where they are.
2. **Place the foam**: a plane parallel to the axis at ``gap_mm`` from it, looking at a corner or a
   face of the octagonal section (:func:`counter_surface`), with a random roughness and a Winkler
   layer (modulus ``E``, thickness ``t``: pressure ``E·δ/t``) or another foam law of
   ``DragSetup.foundation()``, pressing on the skin's facets at the contact points of
   ``DragSetup.subdivisions`` (1: at the nodes, each with its tributary area, :func:`nodal_areas`).
   The opened skin's pop-ups and bulge reach past the plane into the foam.
3. **Drag**: the tube moves up (+x) by ``stroke_mm`` relative to the foam and back down, for
   ``cycles``; kiriskin moves the foam instead (the same relative motion), so the caps stay held.
   The machine force is the force on the rod: minus the total friction force on the skin along x
   (``F > 0`` up, ``F < 0`` down, as the lab traces).

The trace is written in the lab CSV layout (``time_s, displacement_mm, force_N``), read back by the
lab reader and reduced by :func:`kiriskin.lab.friction.analyse_friction` — the same reduction a
measurement gets.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import AnalysisError
from kiriskin.friction.params import SKIN_PRESET, DragSetup
from kiriskin.sim.calibration import Preset
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube

log = logging.getLogger(__name__)


def cap_radius(km) -> float:
    """Largest half-diameter of the octagonal end cap (its circumradius), mm: the regular
    ``2·n_circ``-gon whose sides are the panels' width ``Ly``."""
    n_faces = 2 * km.m
    return km.Ly / (2.0 * math.sin(math.pi / n_faces))


def facing_direction(km, facing: str) -> np.ndarray:
    """Unit vector from the tube axis toward the foam: through the first corner line of the
    section (``"corner"``, the line ``y = -Ly`` of the flat sheet, which carries hinges 2 and 4) or
    through the middle of the first face (``"face"``)."""
    n_faces = 2 * km.m
    ang = 0.0 if facing == "corner" else -math.pi / n_faces
    return np.array([0.0, math.cos(ang), math.sin(ang)])


def default_gap(km, clearance: float) -> float:
    """The paper's foam distance: just beyond the cap's largest half-diameter (erratum: docs/friction.md)."""
    return cap_radius(km) + clearance


def nodal_areas(model) -> np.ndarray:
    """Tributary area (mm²) of every node: each panel and flap polygon's area shared equally
    among its vertices (the centre nodes of the N5B8 panels get none).

    >>> import numpy as np
    >>> from kiriskin.sim.model import from_panels
    >>> from kiriskin.sim.model import Stiffness
    >>> m = from_panels(np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0.]]), [[0, 1, 2, 3]], stiffness=Stiffness(E=1.0))
    >>> nodal_areas(m).round(3).tolist()
    [0.5, 0.5, 0.5, 0.5, 0.0]
    """
    X = model.nodes
    out = np.zeros(model.n_nodes)
    by_size: dict[int, list] = {}
    for p in model.panels:
        by_size.setdefault(len(p), []).append(p)
    for k, group in by_size.items():
        P = np.asarray(group, np.int64)  # (np, k)
        V = X[P]
        c = np.cross(V, np.roll(V, -1, axis=1)).sum(axis=1)  # 2·(vector area)
        area = 0.5 * np.linalg.norm(c, axis=1)
        np.add.at(out, P.ravel(), np.repeat(area / k, k))
    return out


@dataclass(frozen=True)
class TubePrediction:
    """A predicted drag test of one design.

    Arrays are per converged increment of the drag: ``time_s``, ``displacement_mm`` (the tube's
    travel relative to the foam, up +), ``force_N`` (on the rod), ``normal_N`` (foam on skin),
    ``direction`` (+1 up, −1 down), ``cycle``, ``friction_N`` the foam's total friction on the skin
    along x and ``surface_x_N`` the foam's total force on it along x, friction plus the x part of
    the normal force on a sloped (rough) foam (quasi-static equilibrium: ``force_N = -surface_x_N``;
    on a flat foam ``surface_x_N = friction_N``); ``energy`` the drag's :class:`EnergyLedger`. ``slip_events`` per direction; ``touch_share``:
    for each direction, the share of the normal force carried by the pop-ups of each hinge type
    (keys 1–4) and by the panels (key 0), averaged over the steady part of its strokes.
    ``snapshots``: deformed node positions at a stick and at a slip of each direction.
    """

    design: Design
    setup: DragSetup
    gap_mm: float
    open_mm: float
    opened: bool
    time_s: np.ndarray
    displacement_mm: np.ndarray
    force_N: np.ndarray
    normal_N: np.ndarray
    direction: np.ndarray
    cycle: np.ndarray
    slip_events: dict
    touch_share: dict
    snapshots: dict = field(default_factory=dict)
    km: object = None
    surface: object = None
    message: str = ""
    friction_N: np.ndarray | None = None  # total friction of the foam on the skin along x (= -force_N)
    jumps: tuple[int, ...] = ()  # drag increments (history indices) reached by a snap of the skin
    popped_down: np.ndarray | None = None  # hinge instances pushed from pop-up to pop-down by the foam
    compression_mm: float = float("nan")  # the foam's largest compression over the drag (mm)
    surface_x_N: np.ndarray | None = None  # total force of the foam on the skin along x: friction + normal
    energy: "EnergyLedger | None" = None  # the drag's energy account (from the end of the approach)
    #: contact points the run's solves latched onto kinetic friction (``sim.contact.driver.LATCH_RESTICKS``: points
    #: at rest that had no quasi-static state), the approach included
    latched: int = 0

    @property
    def compression_warning(self) -> str | None:
        """A warning when the foam is compressed past :data:`FOAM_LINEAR_LIMIT` of its thickness (the
        linear Winkler foam no longer describes it) or, a nonlinear foam, past its law's crush limit;
        ``None`` otherwise."""
        return foam_compression_warning(self.compression_mm, self.setup.foam_thickness,
                                        linear=self.setup.foam == "linear")

    @property
    def observations(self):
        """The drag as the one :class:`~kiriskin.specimen.Observations` record: ``lam`` the time (s),
        ``displacement`` the tube's travel (mm, up +), ``force`` the rod force (N), ``force_left`` the
        foam's friction on the skin (N); ``jumps`` the snaps. The skin's kinematics are not measured here."""
        from kiriskin.specimen import Observations

        n = len(self.time_s)
        friction = self.friction_N if self.friction_N is not None else np.full(n, np.nan)
        return Observations.of(np.arange(n), lam=np.asarray(self.time_s), displacement=np.asarray(self.displacement_mm),
                               force=np.asarray(self.force_N), force_left=np.asarray(friction),
                               jumps=np.asarray(self.jumps, np.int64))


#: The foam starts this far (mm) beyond the skin's outermost point, then is pressed to the gap.
APPROACH_CLEARANCE: float = 0.2
#: Increments of the approach of the foam to its gap.
APPROACH_INCREMENTS: int = 6
#: Newton iterations of a drag increment before it is cut: a reversal changes which nodes stick,
#: slide or touch, and the active set settles over a few tens of iterations. (More iterations on every
#: increment let Newton wander through active-set cycles onto other branches: with 160 the mirrored
#: drags of the mirror test parted by 1 %; the driver's last attempt of a failed increment doubles them.)
DRAG_MAX_ITER: int = 80
#: Largest nodal move (mm) of one drag increment followed quasi-statically: none. As the friction
#: reverses, a pop-up pressed deep into the foam can snap through to a pop-down (the tip moves
#: ~14 mm in the 3 x 4 AP tube); Newton lands on that equilibrium in one increment and the trace
#: records the force drop, as a displacement-controlled test does (the dynamic crossing of
#: :mod:`kiriskin.sim.contact` does not converge through it; measured: docs/notes/README.md).
DRAG_MAX_JUMP: float = np.inf
#: How the drag's Newton treats active-set cycles (the stepping's ``damping`` in
#: :func:`kiriskin.sim.contact.run_steps`): ``"retry"``, full Newton steps first, and a failed
#: increment (its cuts and dynamic crossing included) tried again with the strip's damped steps. Neither
#: fixed choice follows every drag (with damped steps the 5 × 4 AP drag stops early, with full steps the
#: demo's 8 mm drag does).
DRAG_DAMPING: str = "retry"
#: A linear (Winkler) foam describes a compression up to about this fraction of its thickness; past it a
#: real foam collapses and densifies, and past its whole thickness the skin would reach the plate.
FOAM_LINEAR_LIMIT: float = 0.5


def foam_compression_warning(compression_mm: float, thickness_mm: float, *, linear: bool = True) -> str | None:
    """The warning for a foam compressed ``compression_mm`` of its ``thickness_mm`` (``None`` below
    :data:`FOAM_LINEAR_LIMIT`; for a nonlinear foam, ``linear=False``, ``None`` below the crush limit
    :data:`~kiriskin.sim.contact.foundation.CRUSH_LIMIT` of its law, which densifies before it).

    >>> foam_compression_warning(1.0, 6.0) is None
    True
    >>> foam_compression_warning(7.9, 6.0)[:48]
    'the foam is compressed 7.9 mm, 132% of its 6 mm '
    """
    from kiriskin.sim.contact.foundation import CRUSH_LIMIT

    limit = FOAM_LINEAR_LIMIT if linear else CRUSH_LIMIT
    if not (np.isfinite(compression_mm) and compression_mm > limit * thickness_mm):
        return None
    share = compression_mm / thickness_mm
    beyond = ("the skin would pass through it to the plate" if share >= 1 else
              f"past the {FOAM_LINEAR_LIMIT:.0%} a linear foam describes (a real foam collapses and densifies)"
              if linear else f"past the {CRUSH_LIMIT:.1%} crush limit of the foam's law (its linear continuation)")
    return (f"the foam is compressed {compression_mm:.3g} mm, {share:.0%} of its {thickness_mm:g} mm thickness: "
            f"{beyond}; the predicted forces are not credible there")


#: A drag increment in which some node moves more than this (mm) is reported as a snap.
JUMP_MM: float = 1.0
#: Length (mm) of the foam strip, the period of its random profile: the foam is one object, the same
#: whatever the stroke (a period that grew with the stroke gave every stroke another foam). It is
#: longer than the 5 x 4 tube with its end strips and both 3 cm strokes; a drag that would leave it is
#: refused.
FOAM_STRIP_MM: float = 600.0


def foam_profile(setup: DragSetup):
    """The foam's random profile (:class:`~kiriskin.sim.contact.RandomProfile`): its roughness, correlation
    length and seed over the :data:`FOAM_STRIP_MM` strip — the same foam for every stroke and tube.

    >>> foam_profile(DragSetup(stroke_mm=10.0)) == foam_profile(DragSetup(stroke_mm=30.0))  # one foam
    True
    """
    from kiriskin.sim.contact import RandomProfile

    return RandomProfile(rms=setup.roughness_rms, correlation_length=setup.roughness_correlation, seed=setup.seed,
                         extent=max(FOAM_STRIP_MM, 4 * setup.roughness_correlation))


def counter_surface(km, setup: DragSetup, x_open: np.ndarray):
    """The foam at its gap: ``(surface, start_offset, gap, reach)``. The surface is a plane (with
    the random profile when ``roughness_rms > 0``) at ``gap`` from the axis, normal toward the
    axis; it starts ``reach - gap + APPROACH_CLEARANCE`` farther out (``start_offset`` along the
    facing direction), ``reach`` being the opened skin's outermost distance along it."""
    from kiriskin.sim.contact import Plane, RoughPlane

    from kiriskin.friction.params import GAP_CLEARANCE

    u = facing_direction(km, setup.facing)
    gap = default_gap(km, GAP_CLEARANCE) if setup.gap_mm is None else float(setup.gap_mm)
    reach = float(np.max(x_open @ u))
    plane = Plane(point=tuple(gap * u), normal=tuple(-u))
    surf = plane
    if setup.roughness_rms > 0:
        surf = RoughPlane(plane=plane, profile=foam_profile(setup))
        needed = float(np.ptp(x_open[:, 0])) + 2 * setup.stroke_mm
        if needed > FOAM_STRIP_MM:
            from kiriskin.errors import bad_value

            raise bad_value("stroke_mm", f"a drag that stays on the {FOAM_STRIP_MM:g} mm foam strip (the tube's "
                            f"{np.ptp(x_open[:, 0]):.4g} mm + 2 strokes <= {FOAM_STRIP_MM:g} mm)", setup.stroke_mm)
    start = max(reach - gap, 0.0) + APPROACH_CLEARANCE
    return surf, start * u, gap, reach


#: Length (mm) of the bar that stands for the machine's compliance (:func:`rod_spring`): long, so that
#: a rod travel of a few mm is a strain of a few 1e-3 and the bar's law is linear to 0.1 %.
ROD_SPRING_LENGTH: float = 1000.0


def rod_spring(km, stiffness: float | None, *, density: float):
    """The tube's model, boundary conditions and lumped masses for the drag, with the rod rigid
    (``stiffness`` None: both caps held along x, as the rod holds the opening) or compliant: the two
    caps move together along x (the rod holds their distance, a :class:`~kiriskin.sim.bc.RigidTie`)
    and are held by a spring of ``stiffness`` N/mm to the fixed drive — one bar of
    :data:`ROD_SPRING_LENGTH` along the axis to a new, fully supported node (the last), its area chosen
    so that ``E A / L`` is the stiffness. The rod force is then the spring's, the reaction at that
    node. Returns ``(model, bcs, mass)``; ``mass`` the panels' lumped masses (the drive node gets the
    mean: it never moves)."""
    from kiriskin.sim import bc as B
    from kiriskin.sim.contact.dynamics import lumped_mass

    caps = km.ref_nodes
    m0 = km.model
    mass = lumped_mass(m0, density)
    if stiffness is None:
        return m0, tuple(km.bcs) + (B.Support(np.array([caps[1]]), "x"),), mass
    bcs = []
    for b in km.bcs:  # the caps' own supports: the first cap loses x, the second follows the first
        if isinstance(b, B.Support) and np.array_equal(np.atleast_1d(b.nodes), [caps[0]]):
            bcs.append(B.Support(np.array([caps[0]]), "".join(c for c in b.dofs if c != "x")))
        elif isinstance(b, B.Support) and np.array_equal(np.atleast_1d(b.nodes), [caps[1]]):
            continue
        else:
            bcs.append(b)
    drive = m0.n_nodes
    E = float(np.median(m0.bar_modulus))
    model = m0.with_(nodes=np.vstack([m0.nodes, m0.nodes[caps[0]] - (ROD_SPRING_LENGTH, 0.0, 0.0)]),
                     bars=np.vstack([m0.bars, [[drive, caps[0]]]]),
                     bar_area=np.r_[m0.bar_area, float(stiffness) * ROD_SPRING_LENGTH / E],
                     bar_modulus=np.r_[m0.bar_modulus, E], bar_group=np.r_[m0.bar_group, 0])
    bcs += [B.RigidTie(np.array([caps[1]]), caps[0]), B.Support(np.array([drive]))]
    return model, tuple(bcs), np.r_[mass, mass.mean()]


def tip_owner(n_nodes: int, tips: np.ndarray, tip_type: np.ndarray) -> np.ndarray:
    """Per node: the hinge type of the pop-up whose tip it is (1–4), 0 for every other node."""
    own = np.zeros(n_nodes, np.int64)
    own[tips] = tip_type
    return own


def foam_normal(cs, model, z, offset, surface, pressed=None) -> np.ndarray:
    """Per contact point of the resolved contact ``cs`` (a node, or a facet point): the foam's normal
    force ``A σ(δ/t)`` (N) at the displacement ``z`` of ``model`` with the foam ``surface`` at ``offset``
    (0 where a point is clear of it). ``pressed``: the points that may press (e.g. those with a recorded
    contact force), the others taken as clear of the foam without evaluating the surface."""
    x = cs.points(model.nodes + np.asarray(z[: 3 * model.n_nodes]).reshape(-1, 3))
    rows = np.arange(cs.n) if pressed is None else np.asarray(pressed)
    out = np.zeros(cs.n)
    out[rows] = _foam_forces(cs, x[rows], rows, offset, surface)
    return out


def _foam_forces(cs, x: np.ndarray, rows: np.ndarray, offset, surface) -> np.ndarray:
    """The foam's normal forces (N) at contact points ``rows`` of ``cs`` at positions ``x``: the per-point law,
    or a coupled foam's solve over those points (all the pressed points: the others do not touch)."""
    found = cs.contact.foundation
    if found.coupled:
        from kiriskin.sim.contact.law import coupled_forces

        return coupled_forces(cs, x, rows, offset, surface)
    return found.force(cs.area[rows], -surface.gap(x, offset, derivatives=False)[0])


def pressed_points(h, i: int) -> np.ndarray:
    """The contact points the foam pushes at record ``i`` of the drag's history ``h``: those with a
    recorded contact force (a point clear of the foam has none, and neither compression nor stick
    force), so that what is read of the foam after the run evaluates the surface at those alone."""
    return np.flatnonzero(np.any(np.asarray(h.node_force[i]) != 0.0, axis=1))


def point_owner(cs, own: np.ndarray, model) -> np.ndarray:
    """Per contact point of ``cs``: the hinge type (1–4) of the pop-up it belongs to — a tip node
    (``own``, :func:`tip_owner`), or a facet point on a pop-up's flap (a facet with a tip) — or 0."""
    ids = np.asarray(cs.nodes, np.int64)
    out = np.zeros(len(ids), np.int64)
    at = ids < model.n_nodes
    out[at] = own[ids[at]]
    if not at.all():
        facet_type = np.array([int(own[p].max()) for p in model.panels], np.int64)
        out[~at] = facet_type[cs.facet[~at]]
    return out


def owner_shares(own: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The shares (5,) of ``force`` (per node) carried by the panels (0) and the tips of each hinge
    type (1–4, :func:`tip_owner`); zeros when nothing presses."""
    acc = np.bincount(own, weights=force, minlength=5)[:5]
    return acc / acc.sum() if acc.sum() > 0 else np.zeros(5)


def predict_tube(design: Design, setup: DragSetup = DragSetup(), *, preset: Preset = SKIN_PRESET,
                 n_axial: int = 5, n_circ: int = 4, progress=None) -> TubePrediction:
    """The paper's drag test of ``design`` (see the module docstring).

    ``progress(fraction)`` is called as the run advances. The opening is followed by Newton on the
    cap displacement; where the model cannot open further (a limit of the bar-and-hinge tube), the
    drag starts from the last converged opening and ``opened`` is False, with the reason in
    ``message``.
    """
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.contact import CONTACT, Inertia, Step, run_steps, tributary_area

    # snap: an increment Newton cannot follow jumps to the next equilibrium (the 5 x 4 AN tube has
    # three such jumps on its way to 20 mm), as the displacement-controlled opening of a real tube does
    r = run_tube(design, Tube(n_axial=n_axial, n_circ=n_circ), preset=preset,
                 stepping=Stepping(increments=max(10, int(math.ceil(2 * setup.open_mm))), snap=True),
                 displacement=setup.open_mm)
    km = r.km
    opened = bool(r.path.completed)
    open_mm = float(r.path.lam[-1])
    message = "" if opened else f"the tube opened to {open_mm:.3g} mm only: {r.path.message}"
    if message:
        log.warning(message)
    if progress is not None:
        progress(0.2)
    n = km.model.n_nodes
    z_open = np.asarray(r.path.z[-1][: 3 * n], float)
    x_open = km.model.nodes + z_open.reshape(n, 3)
    surf, start, gap, reach = counter_surface(km, setup, x_open)
    area = tributary_area(km.model)
    nodes = np.flatnonzero(area > 0)
    contact = setup.contact(surf, nodes, area[nodes], kinetic_persists=setup.kinetic_persists)
    model, bcs, mass = rod_spring(km, setup.rod_stiffness, density=preset.material.density)
    z_open = np.r_[z_open, np.zeros(3 * (model.n_nodes - n))]
    n_stroke = setup.stroke_increments
    # the foam starts clear of the skin (offset ``start`` outward) and is pressed to its gap
    steps = [Step(surface_move=tuple(-start), increments=APPROACH_INCREMENTS)]
    first = 1 if setup.first == "up" else -1  # the tube moves up (+x) when the foam moves along -x
    for _ in range(setup.cycles):
        steps += [Step(surface_move=(-first * setup.stroke_mm, 0.0, 0.0), increments=n_stroke),
                  Step(surface_move=(first * setup.stroke_mm, 0.0, 0.0), increments=n_stroke)]
    total = APPROACH_INCREMENTS + 2 * setup.cycles * n_stroke

    def tick(h):
        # by the increments done (step, increment of the last record), not the records: a crossing's
        # sub-increments and the peaks before jumps add records
        if progress is not None and h.n:
            si, k = int(h.step[-1]), int(h.increment[-1])
            done = k if si == 0 else APPROACH_INCREMENTS + (si - 1) * n_stroke + k
            progress(0.2 + 0.8 * min(done / total, 1.0))

    contact_start = _shifted(contact, start)
    if setup.tip_subdivisions is not None:
        contact_start = replace(contact_start, corner=tip_refinement(setup, surf, gap, x_open, model))
    stepping = CONTACT.with_(max_iter=DRAG_MAX_ITER, max_move=DRAG_MAX_JUMP, damping=DRAG_DAMPING)
    h = run_steps(model, bcs, steps, contact=contact_start, z0=z_open, progress=tick, stepping=stepping,
                  inertia=Inertia(density=preset.material.density, mass=mass))
    if not h.completed:
        message = (message + "; " if message else "") + h.message
        log.warning(h.message)
    sel = np.flatnonzero(h.step >= 1)  # the drag: every increment after the approach
    if not len(sel):
        raise AnalysisError(f"predicted drag of {design.label()}: the foam's approach to its gap did not "
                            f"converge, so there is no drag to report ({h.message})")
    # the force on the rod: every supported x dof (the caps and the strips tied to them)
    rd = h.reaction_dofs
    rx = np.asarray(h.reactions, float)[:, rd[:, 1] == 0].sum(axis=1)
    friction_x = np.asarray(h.tangential_N, float)[:, 0]
    travel = -(h.surface_offset[:, 0] - h.surface_offset[0, 0])
    step = h.step[sel]
    direction = np.where(step % 2 == 1, first, -first)
    cycle = (step - 1) // 2
    # quasi-static: the clock of the trace is the travel at the paper's rate
    path_len = np.r_[0.0, np.cumsum(np.abs(np.diff(travel[sel])))]
    time_s = path_len / setup.rate_mm_s
    cs = contact_start.setup(model)
    own = point_owner(cs, tip_owner(model.n_nodes, km.hinge_nodes[:, 1], km.hinge_type), model)
    share = {}
    for label, dsgn in (("up", 1), ("down", -1)):
        rows = sel[(direction == dsgn)]
        if not len(rows):
            continue
        fn = sum(foam_normal(cs, model, h.z[i], h.surface_offset[i], contact_start.surface,
                             pressed=pressed_points(h, i)) for i in rows[len(rows) // 2:])
        share[label] = owner_shares(own, fn).tolist()
    events = {"up": [], "down": []}
    for (t, drop, nodes_) in h.slip_events:
        i = int(np.argmin(np.abs(h.time - t)))  # the increment the event was recorded at
        if h.step[i] < 1:
            continue
        j = int(np.searchsorted(sel, i))
        events["up" if (h.step[i] % 2 == 1) == (first == 1) else "down"].append(
            {"time_s": float(time_s[j]), "displacement_mm": float(travel[i]), "drop_N": float(drop),
             "nodes": [int(v) for v in np.asarray(nodes_).ravel()]})
    from kiriskin.sim.measure import tip_heights

    # snaps: drag increments in which some node moved more than JUMP_MM; pop-downs: hinges whose tip
    # is below its base at the end of the drag that were above it when the foam was in place
    moves = np.max(np.abs(np.diff(h.z[:, : 3 * n], axis=0)), axis=1)
    jumps = [int(i + 1) for i in np.flatnonzero(moves > JUMP_MM) if h.step[i + 1] >= 1]
    h_start = tip_heights(km, km.model.nodes + h.z[sel[0]][: 3 * n].reshape(n, 3))
    h_end = tip_heights(km, km.model.nodes + h.z[sel[-1]][: 3 * n].reshape(n, 3))
    popped = np.flatnonzero((h_start > 0) & (h_end < 0))
    snaps = {}
    for label, dsgn in (("up", 1), ("down", -1)):
        rows = sel[direction == dsgn]
        if len(rows) < 3:
            continue
        f = dsgn * rx[rows]
        i_stick = rows[int(np.argmax(f))]
        i_slip = rows[min(int(np.argmax(f)) + 1, len(rows) - 1)]
        snaps[label] = {"stick": km.model.nodes + h.z[i_stick][: 3 * n].reshape(n, 3),
                        "slip": km.model.nodes + h.z[i_slip][: 3 * n].reshape(n, 3)}
    compression = float(np.max(np.asarray(h.max_penetration, float)[sel]))  # the penetration: the compression
    ledger = energy_ledger(h, np.r_[sel[0] - 1, sel], model, contact_start)
    return TubePrediction(design, setup, float(gap), open_mm, opened, time_s, travel[sel], rx[sel],
                          h.normal_N[sel], direction, cycle, events, share, snaps, km, contact_start.surface, message,
                          friction_x[sel], tuple(jumps), popped, compression,
                          np.asarray(h.surface_force, float)[sel, 0], ledger, int(np.sum(h.latched)))


@dataclass(frozen=True)
class EnergyLedger:
    """The energy account of a drag (N·mm, cumulative from the end of the foam's approach, one entry per
    drag increment): ``work`` done on the skin by the moving foam (``∑ ½ (f_k + f_{k−1}) · Δo_k``, ``f``
    the foam's total force on the skin, ``o`` its offset; the rod and the caps are held and do no work),
    ``stored`` the skin's elastic energy plus the foam's (``A t ∫σ dε`` per node) and the stick
    springs' (the tangential penalty, ``|t|² / (2 κ_t)`` per node), ``friction`` the work of Coulomb
    friction on slip and ``kinetic`` the kinetic energy (zero at quasi-static states).

    What is left, ``released = work − Δstored − friction − Δkinetic``, is what the snaps gave away: the
    energy of a state left by a jump (Newton landing on another branch, or a dynamic crossing's damping)
    that no force recorded. The second law wants it never to fall: :meth:`per_increment` ≥ 0 up to the
    trapezoid's error, which shrinks with the increment (:attr:`created`).
    """

    work: np.ndarray
    stored: np.ndarray
    friction: np.ndarray
    kinetic: np.ndarray

    @property
    def released(self) -> np.ndarray:
        return self.work - (self.stored - self.stored[0]) - self.friction - (self.kinetic - self.kinetic[0])

    def per_increment(self) -> np.ndarray:
        """The energy released in each drag increment (N·mm; the first is the end of the approach: 0)."""
        return np.diff(self.released, prepend=self.released[0])

    @property
    def created(self) -> float:
        """The energy the increments created (the negative releases), as a fraction of the work's
        magnitude summed over the increments: the drag's discretisation error (0 for a converged drag)."""
        r = self.per_increment()
        scale = float(np.sum(np.abs(np.diff(self.work))))
        return float(-np.sum(r[r < 0]) / scale) if scale > 0 else 0.0


def energy_ledger(h, rows: np.ndarray, model, contact) -> EnergyLedger:
    """The :class:`EnergyLedger` of the history ``h`` over its records ``rows`` (the first one the
    reference state): the foam's energy from the nodes' penetrations at every record, and the stick
    springs' ``|t|² / (2 κ_t)`` from the tangential part of each contact node's force."""
    n = model.n_nodes
    cs = contact.setup(model)
    f = np.asarray(h.surface_force, float)[rows]
    o = np.asarray(h.surface_offset, float)[rows]
    work = np.r_[0.0, np.cumsum(0.5 * np.einsum("ki,ki->k", f[1:] + f[:-1], np.diff(o, axis=0)))]
    foam_e = np.empty(len(rows))
    for k, i in enumerate(rows):
        fc = np.asarray(h.node_force[i], float)
        on = pressed_points(h, i)  # the others hold no energy
        x = model.nodes + np.asarray(h.z[i][: 3 * n]).reshape(n, 3)
        xp = cs.points(x)[on]
        g, G, _ = contact.surface.gap(xp, h.surface_offset[i], hessian=False)
        if contact.foundation.coupled:  # ½ P·δ of the coupled solve over the pressed points
            foam_e[k] = 0.5 * float(np.dot(_foam_forces(cs, xp, on, h.surface_offset[i], contact.surface),
                                           np.maximum(-g, 0.0)))
        else:
            foam_e[k] = float(np.sum(contact.foundation.energy(cs.area[on], -g)))
        nu = G / np.linalg.norm(G, axis=1, keepdims=True)
        t = fc[on] - np.sum(fc[on] * nu, axis=1, keepdims=True) * nu
        foam_e[k] += float(np.sum(np.sum(t * t, axis=1) / (2.0 * cs.kt[on])))
    stored = np.asarray(h.energy, float)[rows] + foam_e
    friction = np.asarray(h.dissipation, float)[rows]
    return EnergyLedger(work, stored, friction - friction[0], np.asarray(h.kinetic, float)[rows])


def tip_refinement(setup: DragSetup, surface, gap: float, x_open: np.ndarray, model):
    """The tube's tips (``setup.tip_subdivisions``): the parts of its facets, in the opened tube
    ``x_open``, within :data:`~kiriskin.friction.params.TIP_MARGIN_MM` plus the rough foam's reach
    (:data:`~kiriskin.friction.params.TIP_ROUGHNESS_RMS` RMS heights, at most its largest height) of
    the foam's plane at ``gap`` (:class:`~kiriskin.sim.contact.quadrature.CornerRefinement` at those
    positions; the rest of the skin keeps its facet lattice). ``model`` is the drag's (it may have the
    rod's drive node after the tube's, which stays where it is)."""
    from kiriskin.friction.params import TIP_MARGIN_MM, TIP_ROUGHNESS_RMS
    from kiriskin.sim.contact.quadrature import CornerRefinement

    u = -np.asarray(surface.normal, float)  # outward, toward the foam (a rough plane's is its plane's)
    bound = min(surface.bound, TIP_ROUGHNESS_RMS * setup.roughness_rms)  # a plane: 0
    x = np.array(model.nodes, float)
    x[: len(x_open)] = x_open
    return CornerRefinement(level=gap - bound - TIP_MARGIN_MM, subdivisions=int(setup.tip_subdivisions),
                            normal=tuple(u), positions=x)


def _shifted(contact, start: np.ndarray):
    """The same contact with its surface moved out by ``start`` (the foam's starting place)."""
    from kiriskin.sim.contact import Plane, RoughPlane

    s = contact.surface
    if isinstance(s, RoughPlane):
        p = s.plane
        moved = RoughPlane(plane=Plane(point=tuple(np.asarray(p.point) + start), normal=p.normal), profile=s.profile)
    else:
        moved = Plane(point=tuple(np.asarray(s.point) + start), normal=s.normal)
    return replace(contact, surface=moved)
