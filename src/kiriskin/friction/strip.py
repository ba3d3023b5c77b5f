"""The fast friction predictor: a periodic strip of opened cells dragged on the foam, many designs at once.

The tube's skin, one cell along the drag direction and one around, with periodic images: the
bar-and-hinge periodic cell (:func:`kiriskin.sim.kirigami.build`) opened rigidly to the
tube's panel rotation θ and held there, pressed into the same foam as the tube (the same
:class:`~kiriskin.sim.contact.Contact`: the foam's law, ``DragSetup.foundation()``; Coulomb friction µs/µk)
and dragged up (+x) and back down. What the strip keeps and what it leaves out:

* **Held opening.** The reference shape is the rigidly folded state at θ (the shape of the
  mechanism) with the flat sheet's rest angles (the folds are as prestressed as in the opened
  tube); the macro strains are held (``u_image = u_master``), as the rod and the tube's hoop
  hold them: for either sign of ν, pressing the skin inward would need the axial length to
  change.
* **Backing.** The panels' centre nodes are held normal to the sheet (the tube's section
  carries the foam's pressure); one pivot is held in the plane (the rod) and carries the
  drag force. The panels can still tilt and the pop-ups deform.
* **Foam placement.** The foam plane sits ``indentation_mm`` below the cell's highest point
  (the tallest pop-up tip) — no tube bulge: the strip predicts the pop-ups' contribution, which
  is what makes a skin anisotropic.
* **Steady sliding, each direction from the pressed state.** The foam is pressed in, then slides
  along a path (increments of :data:`SLIDE_STEP_MM`), once up and, in a second run from the same
  pressed state, once down; the forces are those at the ends of the slides, and ``steady`` says
  that both were stationary over their final window with every contact point sliding. A design
  that is not steady after the short slide is run again with a longer one (:data:`SLIDES`). Because both directions start from one state, the mirror law holds
  (:mod:`kiriskin.friction.symmetry`: a design that is its own mirror image drags alike both
  ways; a design and its mirror trade up and down), and :func:`predict_strip` warns where a
  result breaks it. The reversal of a reciprocating stroke (the down stroke starting from the up
  stroke's state) is the tube's (:mod:`kiriskin.friction.tube`).

Every design of a batch is one block of a single block-diagonal model (all designs share the
cell's topology), so a batch is one Newton solve per increment, not one per design; the designs
all sit over the same patch of foam, so they are compared on the same roughness. Each block is
damped on its own residual, and the few designs still far from converged after
:data:`STRIP_DROP_AFTER` iterations are dropped from the batch (which then finishes without
them) and solved in a batch of their own, so that one slow design does not hold up 31.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from kiriskin import kinematics
from kiriskin.admissibility import flat_panel_edge
from kiriskin.design import Design
from kiriskin.errors import AnalysisError, bad_value
from kiriskin.friction.params import REACH_SUBDIVISIONS, SKIN_PRESET, DragSetup
from kiriskin.friction.symmetry import mirror_violations
from kiriskin.friction.tube import foam_normal, owner_shares, point_owner, tip_owner
from kiriskin.sim import bc as B
from kiriskin.sim.calibration import Preset
from kiriskin.sim.imperfection import Shape

log = logging.getLogger(__name__)


class _QuietDriver(logging.Filter):
    """Drops the contact driver's records below ERROR in a thread whose ``_QUIET.on`` is set (a strip
    batch; changing the logger's level instead would silence, or unsilence, every thread's)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.ERROR or not getattr(_QUIET, "on", False)


_QUIET = threading.local()
_DRIVER_LOG = logging.getLogger("kiriskin.sim.contact.driver")
if not any(isinstance(f, _QuietDriver) for f in _DRIVER_LOG.filters):
    _DRIVER_LOG.addFilter(_QuietDriver())

#: Default indentation of the tallest tip into the foam (mm).
INDENTATION_MM: float = 1.0
#: Increments of the press (``StripSetup.approach_increments``): the pressed state is the same in 1, 2 or
#: 4 (to 3e-7 of the forces, measured on 37 designs), but with the tips' finer points a one-increment
#: press leaves a quarter of a 32-design batch unconverged after ``STRIP_DROP_AFTER`` iterations (run
#: again on their own: 22 designs/s against 27 with two, docs/notes).
APPROACH_INCREMENTS: int = 2
#: Start of the foam above the highest point before it is pressed in (mm).
APPROACH_CLEARANCE: float = 0.05
#: The parts of the facets within this multiple of the indentation below the highest point get the
#: finer lattice (:func:`reach_refinement`): the foam meets the skin within the indentation; the margin
#: covers a panel's tilt under the drag (a point pressed outside it is counted and warned:
#: :func:`reach_misses`).
REACH_FACTOR: float = 2.0
#: Bisection steps of :func:`tube_theta` (θ to 2⁻⁶⁰ of θ*).
BISECTIONS: int = 60


@dataclass(frozen=True)
class StripSetup:
    """The periodic-strip drag: ``theta`` the opened panel rotation (rad; ``None``: the tube's at
    ``drag.open_mm`` over ``n_axial`` cells, :func:`tube_theta`), ``indentation_mm`` of the tallest
    point into the foam and ``approach_increments`` to press it in;
    contact parameters (µ, foam) from ``drag`` (the strip's foam is flat: ``drag.roughness_rms`` is
    not used); ``reach_subdivisions`` the lattice of the parts of the facets the foam can reach, the
    strip's only contact points (:func:`reach_refinement`; ``None``: the facet lattice of
    ``drag.subdivisions`` on every facet). ``drag.subdivisions`` 1 is node contact (no tips); other
    values matter only with ``reach_subdivisions=None``."""

    drag: DragSetup = DragSetup()
    theta: float | None = None
    n_axial: int = 5
    indentation_mm: float = INDENTATION_MM
    approach_increments: int = APPROACH_INCREMENTS
    reach_subdivisions: int | None = REACH_SUBDIVISIONS

    def __post_init__(self) -> None:
        if self.theta is not None and not (np.isfinite(self.theta) and self.theta > 0):
            raise bad_value("theta", "> 0 (rad)", self.theta)
        for key in ("indentation_mm",):
            v = getattr(self, key)
            if not (np.isfinite(v) and v > 0):
                raise bad_value(key, "> 0 and finite", v)
        if int(self.approach_increments) != self.approach_increments or self.approach_increments < 1:
            raise bad_value("approach_increments", "an integer >= 1", self.approach_increments)
        from kiriskin.sim.contact.quadrature import check_subdivisions

        check_subdivisions("reach_subdivisions", self.reach_subdivisions, optional=True)
        if self.drag.foam_shear is not None:
            raise bad_value("drag.foam_shear", "None for the strip (its batch sets every design over one patch of "
                            "foam, which a shear layer would couple, and its periodic cell would need the foam's "
                            "images: tried, never steady and about 100 x slower, docs/notes; the tube's drag takes "
                            "it)", self.drag.foam_shear)

    def with_(self, **kw) -> "StripSetup":
        return replace(self, **kw)


def design_arrays(designs: Sequence[Design]):
    """Absolute ``(wx, wy, l (n, 4), lam (n, 4), Lx, Ly)`` of a list of designs."""
    rows = [kinematics.design_arrays(d) for d in designs]
    return tuple(np.array([r[k] for r in rows], float) for k in range(6))


def tube_theta(designs: Sequence[Design], open_mm: float, n_axial: int = 5, *,
               preset: Preset = SKIN_PRESET) -> np.ndarray:
    """Panel rotation θ (rad) at which a tube of ``n_axial`` cells opened by ``open_mm`` has its
    axial strain ``εx(θ) = open_mm / (2 n_axial Lx)`` (``Lx`` in mm, the simulator's size rule), from
    the closed form on ``[0, θ*]`` by bisection, all designs at once. A target past the design's
    largest εx gives θ*; NaN where there is no positive εx.

    >>> from kiriskin import catalogue
    >>> th = tube_theta([catalogue.get("SN")], 20.0)       # 8 % of a 250 mm tube: just past θ*'s 7.7 %
    >>> round(float(th[0]), 4)
    0.3805
    """
    from kiriskin.design import design_in_mm

    designs = list(designs)
    wx, wy, l, lam, Lx, Ly = design_arrays(designs)  # noqa: E741
    Lx_mm = np.array([design_in_mm(d, default_L=preset.L).Lx for d in designs])
    target = open_mm / (2.0 * n_axial * Lx_mm)
    star = kinematics.max_strain_state(wx, wy, l, lam, Lx, Ly)
    th_star = np.asarray(star.theta_star, float)
    ok = np.asarray(star.positive, bool) & np.isfinite(th_star)
    hi = np.where(ok, th_star, 0.0)
    lo = np.zeros_like(hi)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        below = kinematics.strains(mid, wx, wy, l, Lx, Ly)[0] < target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    th = np.where(np.asarray(star.eps_x, float) <= target, th_star, 0.5 * (lo + hi))
    return np.where(ok, th, np.nan)


def reaches_tube_theta(designs: Sequence[Design], theta, open_mm: float, n_axial: int = 5, *,
                       preset: Preset = SKIN_PRESET) -> np.ndarray:
    """Whether each design's strip, at the panel rotation ``theta`` (rad), is opened as its tube is
    (:func:`tube_theta`: to the tube's ``open_mm``, or to θ* for a skin that stops short of it). False
    where the strip was held short, its θ capped by the hinge angles (:data:`THETA_CAP` of ``min λ``:
    a skin with hinge angles near 0 cannot open), and where ``theta`` or the tube's θ is NaN.

    >>> from kiriskin import catalogue
    >>> sn = catalogue.get("SN")
    >>> reaches_tube_theta([sn, sn.with_(lam=(0.02,) * 4)], [0.3805064, 0.018], 20.0).tolist()
    [True, False]
    """
    theta = np.asarray(theta, float).reshape(-1)
    tube = tube_theta(designs, open_mm, n_axial, preset=preset)
    ok = np.isfinite(theta) & np.isfinite(tube)
    return ok & (np.where(ok, theta, 0.0) >= np.where(ok, tube, np.inf) * (1.0 - 1e-6))


@dataclass(frozen=True)
class OpenedCell:
    """One design's block of a strip: its model (reference = the rigidly opened cell at ``theta``,
    rest angles of the flat sheet), the image→master ties, the held pivot and the panel centres,
    and the tip node and hinge type of every pop-up."""

    design: Design
    theta: float
    model: object
    masters: np.ndarray
    slaves: np.ndarray
    pivot: int
    centres: np.ndarray
    tips: np.ndarray
    tip_type: np.ndarray


def opened_cell(design: Design, theta: float, *, preset: Preset = SKIN_PRESET, prestress: bool = False) -> OpenedCell:
    """The periodic cell of ``design`` opened rigidly to ``theta`` (see the module docstring).

    ``prestress``: rest angles of the flat sheet (the folds pull the pop-ups back; the cell first
    settles under that prestress) instead of a stress-free opened reference."""
    from kiriskin.sim.kirigami import build

    lam_min = min(design.lam)
    if not (np.isfinite(theta) and 0 < theta <= lam_min):
        raise bad_value("theta", f"0 < theta <= min lam = {lam_min:.6g}", theta)
    if not design.has_global_mechanism:
        raise AnalysisError(f"design {design.label()} has no global mechanism: it cannot be opened rigidly")
    opened = build(design, "cell", preset=preset, shape=Shape(imperfection=theta / lam_min, seed="mechanism"))
    model = opened.model
    if prestress:  # every dihedral of the flat sheet is flat
        model = model.with_(hinge_rest=np.full(len(model.hinges), np.pi))
    per = [b for b in opened.bcs if isinstance(b, B.Periodic)][0]
    sup = [b for b in opened.bcs if isinstance(b, B.Support)][0]
    return OpenedCell(design, float(theta), model, np.asarray(per.masters, np.int64),
                      np.asarray(per.slaves, np.int64), int(np.asarray(sup.nodes).ravel()[0]),
                      np.asarray(opened.panel_centres, np.int64), opened.hinge_nodes[:, 1].copy(),
                      opened.hinge_type.copy())


@dataclass(frozen=True)
class Strip:
    """Opened cells stacked into one block-diagonal model: ``offsets[b]`` the first node of block
    ``b``; ``bcs`` ties, held pivots and backed centres of every block; each block translated
    normal to the sheet so that its highest point is at ``z = 0``."""

    cells: tuple[OpenedCell, ...]
    model: object
    offsets: np.ndarray
    bcs: tuple
    pivots: np.ndarray


def stack(cells: Sequence[OpenedCell]) -> Strip:
    """One model of all ``cells`` (same topology, so one concatenation of arrays)."""
    cells = tuple(cells)
    if not cells:
        raise bad_value("cells", "at least one opened cell", cells)
    m0 = cells[0].model
    n = np.array([c.model.n_nodes for c in cells])
    off = np.concatenate([[0], np.cumsum(n)[:-1]])
    nodes = np.concatenate([c.model.nodes for c in cells])
    nodes[:, 2] -= np.repeat(np.maximum.reduceat(nodes[:, 2], off), n)  # each block's top at z = 0
    cat = lambda key: np.concatenate([getattr(c.model, key) for c in cells])  # noqa: E731
    model = m0.with_(nodes=nodes,
                     bars=np.concatenate([c.model.bars + o for c, o in zip(cells, off)]),
                     hinges=np.concatenate([c.model.hinges + o for c, o in zip(cells, off)]),
                     bar_area=cat("bar_area"), bar_modulus=cat("bar_modulus"), hinge_k=cat("hinge_k"),
                     hinge_rest=cat("hinge_rest"), hinge_length=cat("hinge_length"), hinge_law=cat("hinge_law"),
                     bar_group=cat("bar_group"), hinge_group=cat("hinge_group"),
                     panels=tuple(p + o for c, o in zip(cells, off) for p in c.model.panels), node_sets={})
    bcs: list = []
    pivots = np.array([c.pivot + o for c, o in zip(cells, off)], np.int64)
    masters = np.concatenate([c.masters + o for c, o in zip(cells, off)])
    slaves = np.concatenate([c.slaves + o for c, o in zip(cells, off)])
    order = np.argsort(masters, kind="stable")
    masters, slaves = masters[order], slaves[order]
    starts = np.flatnonzero(np.r_[True, masters[1:] != masters[:-1]])
    for s, e in zip(starts, np.r_[starts[1:], len(masters)]):
        bcs.append(B.RigidTie(slaves[s:e], int(masters[s])))
    bcs.append(B.Support(pivots, "xyz"))
    centres = np.concatenate([c.centres + o for c, o in zip(cells, off)])
    bcs.append(B.Support(centres, "z"))
    return Strip(cells, model, off, tuple(bcs), pivots)


#: The slides of the strip's foam (mm) and the final window (mm) over which a slide's force must be
#: stationary to be steady: every design first slides ``SLIDES[0]``; one that is not steady there is
#: run again from the pressed state with the next, longer slide. On a flat foam the position along x
#: does not matter, but the skin's state does: from the pressed state a near-flat pop-up can take
#: several millimetres of sliding to settle (the AP lengths with λ = 0.23 on all four hinges fall from
#: 0.276 to 0.126 N over the first 6 mm), and a state reached in one jump depends on the branch
#: Newton lands on (one 1 m jump per direction gave that mirror-symmetric cell 0.456, not 1).
SLIDES: tuple[tuple[float, float], ...] = ((2.0, 1.0), (12.0, 2.0))
#: Increment of the slides (mm): many times the elastic stick range (about µ δ / ratio = 0.04 mm at
#: the default 1 mm indentation), so that every contact node slips in every increment; halving it
#: changes the steady forces by less than ``STEADY_RTOL`` (tested).
SLIDE_STEP_MM: float = 0.5
#: A slide is steady when its force changed by at most ``STEADY_RTOL`` (relative) over its final
#: window (:data:`SLIDES`) and every contact node slides at its end: the steady forces are known to
#: about this relative accuracy.
STEADY_RTOL: float = 3e-4
#: Absolute floor (N) of the steady test, for a force that vanishes.
STEADY_ATOL: float = 1e-9


def _settled(force: np.ndarray, travel: np.ndarray, window_mm: float) -> bool:
    """Whether a slide's force (per increment) is stationary over its last ``window_mm``."""
    back = np.flatnonzero(np.abs(travel[-1] - travel) >= window_mm - 1e-9)
    if not len(back):
        return False
    ref = force[back[-1]:]
    return bool(np.ptp(ref) <= STEADY_RTOL * abs(force[-1]) + STEADY_ATOL)


@dataclass(frozen=True)
class StripResult:
    """Per design (arrays of one length): ``theta`` (rad), ``up_N``/``down_N`` machine force per
    cell (signed: up > 0), ``normal_up_N``/``normal_down_N`` foam force on the cell,
    ``anisotropy = |down|/|up|``, ``steady`` (both slides' forces stationary over their final
    windows, :data:`SLIDES`, and every contact point sliding at their ends), and
    ``touch`` (n, 5): share of the normal force (up slide) on panels (0) and pop-ups of type 1–4, and
    ``touch_down`` the same for the down slide. In steady sliding every contact point carries µk times
    its normal force along the slide, so these are also the shares of the friction.

    Each direction slides from the same pressed state (:func:`predict_strip`), so a design and its
    mirror image (hinge types 2 ↔ 4) trade their up and down forces, and a design that is its own
    mirror image drags alike both ways."""

    designs: tuple[Design, ...]
    theta: np.ndarray
    up_N: np.ndarray
    down_N: np.ndarray
    normal_up_N: np.ndarray
    normal_down_N: np.ndarray
    anisotropy: np.ndarray
    steady: np.ndarray
    touch: np.ndarray
    touch_down: np.ndarray
    warnings: tuple[str, ...] = ()

    def to_dicts(self) -> list[dict]:
        """One JSON-ready mapping per design; ``share_up``/``share_down``: the normal-force (= friction)
        shares of the panels and the pop-ups of each hinge type, per direction."""
        f = lambda v: None if not np.isfinite(v) else float(v)  # noqa: E731
        share = lambda row: dict(zip(SHARE_KEYS, (f(round(v, 4)) for v in row)))  # noqa: E731
        return [{"design": d.label(), "theta": f(self.theta[i]), "up_N": f(self.up_N[i]), "down_N": f(self.down_N[i]),
                 "normal_N": f(self.normal_up_N[i]), "anisotropy": f(self.anisotropy[i]),
                 "steady": bool(self.steady[i]), "share_up": share(self.touch[i]),
                 "share_down": share(self.touch_down[i])} for i, d in enumerate(self.designs)]


#: Keys of the shares of :class:`StripResult`: the panels, then the pop-ups of hinge types 1-4.
SHARE_KEYS: tuple[str, ...] = ("panels", "1", "2", "3", "4")

#: The strip's limits, in plain words (the module docstring; for outputs that carry their model's
#: assumptions, as :data:`kiriskin.friction.sand.ASSUMPTIONS` does for the sand).
ASSUMPTIONS: tuple[str, ...] = (
    "periodic strip: one cell along the drag and one around with periodic images; forces per cell, no tube "
    "bulge, no end caps",
    "held opening: the cell rigidly opened to the tube's panel rotation at its opening (at most 0.9 min lam), "
    "macro strains held, panel centres backed normal to the sheet, one pivot held by the rod",
    "flat foam (its roughness not used) pressed into the tallest pop-up tip by the indentation; Coulomb "
    "friction mu_s / mu_k",
    "steady sliding: each direction slides from the same pressed state; forces at the slides' ends",
    "the anisotropy is that of a held indentation: under a fixed load a flat Coulomb foam gives mu_k both ways "
    "(docs/locomotion.md)",
)


def _contact(setup: StripSetup, strip: Strip):
    from kiriskin.sim.contact import Plane, tributary_area

    area = tributary_area(strip.model)
    nodes = np.flatnonzero(area > 0)  # the N5B8 centres carry no area (and are backed)
    surf = Plane(point=(0.0, 0.0, APPROACH_CLEARANCE), normal=(0.0, 0.0, -1.0))
    contact = setup.drag.contact(surf, nodes, area[nodes])
    corner = reach_refinement(setup)
    if corner is not None:
        contact = replace(contact, corner=corner)
    return contact, contact.setup(strip.model)


def reach_refinement(setup: StripSetup):
    """Where the strip's contact points are: the parts of the facets within :data:`REACH_FACTOR` × the
    indentation of the highest point (every block's top is at ``z = 0``), at ``setup.reach_subdivisions``
    per edge, the only parts of the skin the flat foam can meet
    (:class:`~kiriskin.sim.contact.quadrature.CornerRefinement` with ``only``; :func:`reach_misses`
    checks it); ``None`` (the facet lattice on every facet) when the drag's contact is at the nodes or
    no refinement is asked for."""
    from kiriskin.sim.contact.quadrature import CornerRefinement

    if setup.drag.subdivisions == 1 or setup.reach_subdivisions is None:
        return None
    return CornerRefinement(level=-REACH_FACTOR * setup.indentation_mm, subdivisions=int(setup.reach_subdivisions),
                            only=True)


#: A contact point is on the level's cut when its reference height is within this of the level (mm).
CUT_TOL: float = 1e-9


def reach_misses(cs, strip: Strip, runs) -> int:
    """Where the foam pressed the skin outside the parts that carry contact points, at the end of each
    slide of ``runs``: the nodes below the refinement's level that are inside the foam, plus the contact
    points on the level's cuts that are in contact (on the flat foam the gap is linear over a facet, so
    a part below the level presses only if one of its vertices does); 0 without a refinement."""
    contact = cs.contact
    corner = contact.corner
    if corner is None or cs.W is None:
        return 0
    n = np.asarray(corner.normal) / np.linalg.norm(corner.normal)
    below = np.flatnonzero(strip.model.nodes @ n < corner.level)
    cut = np.asarray(cs.nodes)[np.abs((cs.W @ strip.model.nodes) @ n - corner.level) <= CUT_TOL]
    out = 0
    for h in runs:
        last = np.flatnonzero(h.step == 1)[-1]
        x = strip.model.nodes[below] + np.asarray(h.z[last][: 3 * strip.model.n_nodes]).reshape(-1, 3)[below]
        out += int((contact.surface.gap(x, h.surface_offset[last], derivatives=False)[0] < 0).sum())
        out += int(np.isin(h.in_contact[last], cut).sum())
    return out


def _check_reach(cs, strip: Strip, runs) -> None:
    n = reach_misses(cs, strip, runs)
    if n:
        log.warning("strip drag: the foam pressed the skin at %d points below the refined tips (more than "
                    "REACH_FACTOR = %g indentations below the top), where it has no contact points", n, REACH_FACTOR)


def _batch(cells: Sequence[OpenedCell], setup: StripSetup, *, careful: bool = False,
           slide: tuple[float, float] = SLIDES[0]) -> dict:
    """The up and down drag of ``cells`` as the blocks of one model (:func:`stack`): the result
    arrays of :class:`StripResult` per cell, and which cells the batch dropped."""
    from kiriskin.sim.contact import CONTACT, Batch, Inertia, Step, run_branches
    from kiriskin.sim.equilibrium import Tolerances

    strip = stack(cells)
    contact, cs = _contact(setup, strip)
    # each direction is its own run from the same pressed state: the foam is pressed in, then slides
    # along -x (the skin moves up) or +x (down), along a path (a jump lands on whichever branch Newton
    # finds: module constants); the mirror image of a design's up slide is then its mirror's down slide
    slide_mm, window_mm = slide
    n_slide = max(1, int(round(slide_mm / SLIDE_STEP_MM)))
    press = Step(surface_move=(0.0, 0.0, -(setup.indentation_mm + APPROACH_CLEARANCE)),
                 increments=max(setup.approach_increments, CAREFUL_APPROACH) if careful else setup.approach_increments)
    blocks = np.repeat(np.arange(len(cells)), [c.model.n_nodes for c in cells])
    stepping = CONTACT.with_(max_iter=CAREFUL_MAX_ITER if careful else STRIP_MAX_ITER,
                             max_cuts=CAREFUL_MAX_CUTS if careful else STRIP_MAX_CUTS,
                             damping="off" if careful else "cycles", tol=Tolerances(force=STRIP_TOL, disp=STRIP_TOL),
                             max_move=np.inf)  # the steady state is judged at the slide's end
    batch = Batch(blocks, drop_after=None if careful or len(cells) == 1 else STRIP_DROP_AFTER)
    # a batch that stops is halved by the caller (predict_strip): the driver's warning is not news
    # (silenced for this thread only: strips run on the maps' and the explorer's threads at once)
    _QUIET.on = True
    try:
        # Newton starts each increment from the last state: the stick predictor would drag the sliding
        # nodes along with the foam (the same answer, measured, at four times the iterations); the press
        # is solved once, both slides run from its end (the same histories as two runs of press + slide)
        runs = run_branches(strip.model, strip.bcs, [press],
                            [[Step(surface_move=(-sign * slide_mm, 0.0, 0.0), increments=n_slide, predictor=False)]
                             for sign in (1.0, -1.0)],
                            contact=contact, stepping=stepping, inertia=Inertia(crossing=None), batch=batch)
    finally:
        _QUIET.on = False
    for h in runs:
        if not h.completed:
            raise AnalysisError(f"strip drag did not converge: {h.message}")
    out = {k: np.empty(len(cells)) for k in ("up_N", "down_N", "normal_up_N", "normal_down_N")}
    steady = np.ones(len(cells), bool)
    touch = np.zeros((2, len(cells), 5))
    tips = np.zeros(strip.model.n_nodes, np.int64)
    for cell, o in zip(cells, strip.offsets):
        tips[o:o + cell.model.n_nodes] = tip_owner(cell.model.n_nodes, cell.tips, cell.tip_type)
    owner = point_owner(cs, tips, strip.model)
    point_block = blocks[cs.anchor_nodes]  # the design (block) of every contact point
    ids = np.asarray(cs.nodes)
    for d, (h, key) in enumerate(zip(runs, ("up", "down"))):
        rec = np.flatnonzero(h.step == 1)
        last = rec[-1]
        travel = np.array([h.surface_offset[i][0] for i in rec])
        # per-node normal force of the foam at the end of the slide, A_i σ(-g_i/t)
        fn = foam_normal(cs, strip.model, h.z[last], h.surface_offset[last], contact.surface)
        # reactions of every supported dof (with the image nodes tied to supported masters), per block
        rd = h.reaction_dofs
        R = np.asarray(h.reactions, float)
        for b, (cell, o) in enumerate(zip(cells, strip.offsets)):
            inb = (rd[:, 0] >= o) & (rd[:, 0] < o + cell.model.n_nodes)
            rx, rz = inb & (rd[:, 1] == 0), inb & (rd[:, 1] == 2)
            out[f"{key}_N"][b] = R[last, rx].sum()
            out[f"normal_{key}_N"][b] = R[last, rz].sum()
            mine = point_block == b
            touching = np.intersect1d(h.in_contact[last], ids[mine])
            steady[b] &= bool(np.all(np.isin(touching, h.sliding[last])))
            steady[b] &= _settled(R[rec][:, rx].sum(axis=1), travel, window_mm)
            touch[d, b] = owner_shares(owner[mine], fn[mine])
    _check_reach(cs, strip, runs)
    dropped = np.zeros(len(cells), bool)
    for h in runs:
        dropped[h.dropped_blocks] = True
    for key in out:
        out[key][dropped] = np.nan
    touch[:, dropped] = np.nan
    steady[dropped] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        aniso = np.abs(out["down_N"]) / np.abs(out["up_N"])
    return dict(out, anisotropy=aniso, steady=steady, touch=touch[0], touch_down=touch[1]), dropped


#: The strip opens at most to this fraction of min λ: at θ = λ a hinge is folded flat and its ridge
#: meets the fold law's limit angle (:data:`kiriskin.sim.calibration.KIRIGAMI_FOLD_LIMITS`).
THETA_CAP: float = 0.9
#: Newton tolerance of the strip (relative; the reported forces need 1e-4, not 1e-9).
STRIP_TOL: float = 1e-6
#: Newton iterations of a strip increment (the reversal of the friction re-seats the pop-ups) and
#: cuts before a batch gives up: a batch that stops is halved, so a design that cannot be followed
#: must fail fast rather than hold up the others.
STRIP_MAX_ITER: int = 40
STRIP_MAX_CUTS: int = 1
#: From this Newton iteration on, a batch drops its stragglers (the few designs still far from
#: converged: ``drop_after`` of :func:`kiriskin.sim.contact.run_steps`), which are then run alone,
#: instead of holding up the batch (most designs converge in 8-13 iterations).
STRIP_DROP_AFTER: int = 14
#: A design that fails alone is run once more carefully: the foam pressed in this many increments,
#: with these iterations and cuts and full Newton steps (FIG4 converges only so).
CAREFUL_APPROACH: int = 4
CAREFUL_MAX_ITER: int = 80
CAREFUL_MAX_CUTS: int = 6
#: Designs per block-diagonal batch (a batch that stops is halved; the contact driver's Newton damps
#: the active-set cycles that used to stop large batches).
STRIP_BATCH: int = 32


def predict_strip(designs: Sequence[Design], setup: StripSetup = StripSetup(), *, preset: Preset = SKIN_PRESET,
                  batch: int = STRIP_BATCH, progress=None, thetas=None) -> StripResult:
    """Up and down friction of the periodic strip for every design (see the module docstring).

    ``thetas``: one panel rotation (rad, > 0) per design, replacing ``setup.theta`` and the tube's
    opening; so the same design repeated at several openings is one batched solve (a friction table
    over the opening, :mod:`kiriskin.locomotion.table`). ``None``: ``setup.theta`` for all.

    Designs without a global mechanism or without positive εx (no opening), and designs at the
    admissibility limit (a panel edge of no length, :func:`~kiriskin.admissibility.flat_panel_edge`)
    get NaN. ``progress``
    is called with the number of designs done after every batch.

    >>> from kiriskin import catalogue
    >>> r = predict_strip([catalogue.get("SN"), catalogue.get("SP")])
    >>> [round(float(a), 3) for a in r.anisotropy]   # mirror-symmetric cells: 1
    [1.0, 1.0]
    """
    designs = tuple(designs)
    n = len(designs)
    if thetas is not None:
        theta = np.array(thetas, float).reshape(-1)
        if len(theta) != n:
            raise bad_value("thetas", f"one panel rotation per design ({n})", len(theta))
        bad = ~(np.isfinite(theta) & (theta > 0))
        if bad.any():
            raise bad_value("thetas", "> 0 (rad) for every design", float(theta[np.flatnonzero(bad)[0]]))
    elif setup.theta is not None:
        theta = np.full(n, float(setup.theta))
    else:
        theta = tube_theta(designs, setup.drag.open_mm, setup.n_axial, preset=preset)
    theta = np.minimum(theta, THETA_CAP * np.array([min(d.lam) for d in designs]))
    ok = np.isfinite(theta) & (theta > 0) & np.array([d.has_global_mechanism for d in designs], bool)
    for i in np.flatnonzero(ok):  # at the admissibility limit a panel edge has no length: no model
        flat = flat_panel_edge(designs[i])
        if flat is not None:
            ok[i] = False
            log.warning("strip drag of %s skipped: at the admissibility limit (%s: margin %.3g, a panel edge of "
                        "no length)", designs[i].label(), ", ".join(flat.ids), flat.margin)
    res = {k: np.full(n, np.nan) for k in ("up_N", "down_N", "normal_up_N", "normal_down_N", "anisotropy")}
    res["steady"] = np.zeros(n, bool)
    res["touch"] = np.full((n, 5), np.nan)
    res["touch_down"] = np.full((n, 5), np.nan)
    idx = np.flatnonzero(ok)
    done = 0
    cells = {}  # the opened cell of each design, built once (a design may run in several batches)

    def cells_of(sel: np.ndarray) -> list:
        for i in sel:
            if i not in cells:
                cells[i] = opened_cell(designs[i], theta[i], preset=preset)
        return [cells[i] for i in sel]

    def run(sel: np.ndarray, level: int = 0) -> None:
        # a batch is one Newton solve: if one design cannot follow, halve the batch (a design that
        # fails alone gets NaN and a warning); designs not steady on this slide take the next one
        slide = SLIDES[level]
        try:
            r, dropped = _batch(cells_of(sel), setup, slide=slide)
        except (AnalysisError, ArithmeticError):
            if len(sel) == 1:  # alone, once more with the careful settings, then give up
                try:
                    r, dropped = _batch(cells_of(sel), setup, careful=True, slide=slide)
                except (AnalysisError, ArithmeticError) as exc2:
                    log.warning("strip drag of %s failed: %s", designs[sel[0]].label(), exc2)
                    return
            else:
                half = len(sel) // 2
                run(sel[:half], level)
                run(sel[half:], level)
                return
        for k, v in r.items():
            res[k][sel] = v
        if dropped.any():  # the stragglers the batch dropped, in a batch of their own
            run(sel[dropped], level)
        longer = ~dropped & np.isfinite(r["anisotropy"]) & ~r["steady"]
        if longer.any() and level + 1 < len(SLIDES):
            run(sel[longer], level + 1)

    for s in range(0, len(idx), batch):
        run(idx[s:s + batch])
        done = min(s + batch, len(idx))
        if progress is not None:
            progress(done)
    warnings = tuple(mirror_violations(designs, res["anisotropy"]))
    for w in warnings:
        log.warning("strip drag breaks the mirror law: %s", w)
    return StripResult(designs, theta, **res, warnings=warnings)
