"""Ready analyses of kirigami skins: periodic cells, finite sheets and tubes.

Each returns a :class:`Result`: the model, the solver :class:`~kiriskin.sim.path.SolutionPath`
and the observables per converged increment (:class:`~kiriskin.specimen.Observations`).

* :func:`run_cell` — periodic unit cell pulled along x: ``εx`` prescribed
  (``control="displacement"``, Newton), or a force across the cell followed with the
  arc-length method (``control="arc-length"``, MGDCM), which can pass the maximum
  of εx and follow the curl back.
* :func:`run_sheet` — ``n × m`` cells with free edges, gripped at the pivots of the
  missing boundary hinges (left held, right pulled in x).
* :func:`run_tube` — ``n_axial × n_circ`` tube, one end cap fixed, the other pulled
  (Newton, optionally with jumps past limit points, or MGDCM).
* :func:`compare_branches` — the free-panel path against the closed-form branch at the
  same εx (energies, stability).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from kiriskin import kinematics
from kiriskin.design import Design
from kiriskin.errors import bad_value
from kiriskin.sim import bc as B
from kiriskin.sim import measure
from kiriskin.sim.arclength import solve_mgdcm
from kiriskin.sim.calibration import PETG_PANELS, Preset
from kiriskin.sim.imperfection import Shape
from kiriskin.sim.kirigami import KirigamiModel, build
from kiriskin.sim.newton import solve_newton
from kiriskin.sim.path import SolutionPath
from kiriskin.sim.problem import Problem
from kiriskin.sim.stepping import ANALYSIS, MGDCM, NEWTON, Stepping
from kiriskin.specimen.core import Sheet, Tube
from kiriskin.specimen.loading import DEFAULT_THETA_FRACTION, default_theta_end, stretch_strain
from kiriskin.specimen.observations import Observations

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Result:
    km: KirigamiModel
    problem: Problem
    path: SolutionPath
    obs: Observations
    control: str


def observe(km: KirigamiModel, problem: Problem, path: SolutionPath, *, force: np.ndarray,
            displacement: np.ndarray) -> Observations:
    """Measure every observable on every increment of ``path``."""
    m = km.model
    n = path.n
    th = np.empty(n)
    spread = np.empty(n)
    h = np.empty((n, 4))
    tips = np.empty((n, len(km.hinge_nodes)))
    ex = np.empty(n)
    ey = np.empty(n)
    radial = np.full(n, np.nan)
    distortion = np.empty(n)
    dm = problem.dofs
    mid_nodes = _mid_section(km) if km.layout == "tube" else None
    for i in range(n):
        x = m.nodes + path.u(i, m.n_nodes)
        rot, dist = measure.panel_motion(km, x)
        th[i] = rot.mean()
        spread[i] = rot.max() - rot.min()
        tips[i] = measure.tip_heights(km, x)
        distortion[i] = float(np.median(dist))
        h[i] = measure.type_means(km, tips[i]) / np.array([km.Ly, km.Lx, km.Ly, km.Lx])
        if km.layout == "cell":
            ex[i] = path.z[i, dm.macro_index("xx")] + km.seed_strain[0]
            ey[i] = path.z[i, dm.macro_index("yy")] + km.seed_strain[1]
        else:
            ex[i], ey[i] = measure.pivot_strains(km, x)
            if km.layout == "sheet":
                ex[i] = measure.grip_strain(km, x)
        if mid_nodes is not None:
            r0 = np.linalg.norm(m.nodes[mid_nodes, 1:], axis=1)
            r1 = np.linalg.norm(x[mid_nodes, 1:], axis=1)
            radial[i] = float(np.mean(r1 - r0))
    stress = force / (2.0 * km.Lx * km.thickness)
    return Observations(step=np.arange(n), lam=path.lam, displacement=displacement, force=force, stress=stress,
                        eps_x=ex, eps_y=ey, theta=th, theta_spread=spread, h=h, distortion=distortion,
                        radial_mid=radial, tip_heights=tips, fold_angles=path.theta, energy=path.energy,
                        jumps=np.asarray(path.jumps, np.int64),
                        negative=path.negative if len(path.negative) == n else None)


def _streamer(km: KirigamiModel, problem: Problem, sink, force_of, displacement_of):
    """A solver callback that measures each converged increment and hands it to ``sink``.

    ``sink(obs)`` gets one-increment :class:`Observations` (``step`` = the increment's index);
    ``force_of(path)``/``displacement_of(path)`` turn a one-increment path into the observed
    force and displacement exactly as the run does for the whole path."""
    if sink is None:
        return None

    def on_add(rec) -> None:
        one = rec.last()
        obs = observe(km, problem, one, force=force_of(one), displacement=displacement_of(one))
        sink(replace(obs, step=np.array([len(rec.lam) - 1])))

    return on_add


def _mid_section(km: KirigamiModel) -> np.ndarray:
    """Panel-centre nodes of the two panel columns next to the tube's mid-plane."""
    m = km.model
    centres = km.panel_centres
    x = m.nodes[centres, 0]
    xmid = 0.5 * (x.min() + x.max())
    d = np.abs(x - xmid)
    return centres[d <= d.min() + 1e-9 * km.Lx + 0.5 * km.Lx]


def closed_form(design: Design, theta) -> kinematics.KinematicState:
    """Closed-form kinematics (normalised) at θ from :mod:`kiriskin.kinematics`."""
    return kinematics.design_state(design, np.asarray(theta, dtype=float))


def run_cell(design: Design, *, preset: Preset = PETG_PANELS, stepping: Stepping = ANALYSIS,
             eps_end: float | None = None, theta_end: float | None = None, shape: Shape = Shape(),
             planar: bool = False, on_increment=None) -> Result:
    """Periodic unit cell under uniaxial tension along x (εy free, shear off).

    ``stepping`` (:class:`~kiriskin.sim.stepping.Stepping`): displacement control
    (``control="displacement"``, Newton with this stepping) runs to ``eps_end`` (default: the
    closed-form εx at ``theta_end``, itself by default 0.95 θ*; 0.05 for designs without a
    mechanism). Arc-length control applies a force across the cell and runs
    ``stepping.increments`` increments (MGDCM, 5 fast iterations) or until the measured θ reaches
    ``theta_end``. ``shape``: the imperfect reference (:class:`~kiriskin.sim.imperfection.Shape`).

    ``planar`` holds every octagon vertex at ``z = 0`` (the panels taped to a flat
    surface, as in the paper's kinematics experiments). Without it the panels are free
    out of plane, as in the paper's FE model; a hinge then acts like a ball joint at its
    pivot, and designs with small hinge angles (AN, AP) can trade pop-up folding for an
    out-of-plane tilt of the panels (see ``docs/simulator.md``).

    ``on_increment(obs)``: called with the one-increment :class:`Observations` of every
    converged increment as the path is followed (streaming CSV, progress).
    """
    control, n_increments = stepping.control, stepping.increments
    km = build(design, "cell", preset=preset, shape=shape)
    s_max = kinematics.design_max_state(design)  # the closed form's maximum, once
    reach = design.has_global_mechanism and bool(s_max.positive)
    if theta_end is None and reach:
        theta_end = DEFAULT_THETA_FRACTION * float(s_max.theta_star)
    eps_end = stretch_strain(design, eps_end, theta_end)
    a1 = float(np.linalg.norm(km.lattice[0]))
    base = km.bcs + ((planar_cell_support(km),) if planar else ())
    if control == "displacement":
        problem = Problem.build(km.model, base + (B.MacroStrain("xx", 1.0),))
        cb = _streamer(km, problem, on_increment, lambda p: p.reaction / a1,
                       lambda p: p.z[:, problem.dofs.macro_index("xx")] * a1)
        # the macro strain is measured from the (seeded) reference: subtract the seed's strain
        path = solve_newton(problem, eps_end - km.seed_strain[0], stepping, on_increment=cb)
        force = path.reaction / a1
    else:
        problem = Problem.build(km.model, base + (B.MacroLoad("xx", 1.0),))
        # first increment: the load whose linear response is a strain increment eps_end / n_increments
        # (MGDCM then keeps the arc length of that increment); 1e-3 N if the tangent is singular
        # (of the largest strain on the way: the closed-form maximum if the path passes θ*)
        eps_size = max(eps_end, float(s_max.eps_x)) if reach else eps_end
        deps = _initial_compliance(problem)
        lam_bar = (eps_size - km.seed_strain[0]) / n_increments / deps if deps > 0 else 1e-3
        stop = None
        if theta_end is not None:
            def stop(z, lam):
                x = km.model.nodes + z[: km.model.n_dof].reshape(-1, 3)
                return float(measure.panel_rotations(km, x).mean()) >= theta_end
        cb = _streamer(km, problem, on_increment, lambda p: p.lam.copy(),
                       lambda p: p.z[:, problem.dofs.macro_index("xx")] * a1)
        path = solve_mgdcm(problem, lam_bar=lam_bar, stepping=MGDCM.with_(increments=n_increments, fast_iter=5),
                           stop=stop, on_increment=cb)
        force = path.lam.copy()
    disp = path.z[:, problem.dofs.macro_index("xx")] * a1
    return Result(km, problem, path, observe(km, problem, path, force=force, displacement=disp), control)


def planar_cell_support(km: KirigamiModel) -> B.Support:
    """The support that holds a periodic cell's octagon vertices at ``z = 0`` (its panels taped flat):
    the masters only (the periodic images follow them), the first pivot left out (its support
    already fixes its z)."""
    slaves = np.concatenate([b.slaves for b in km.bcs if isinstance(b, B.Periodic)] + [[]])
    return B.Support(np.setdiff1d(np.unique(km.octagons), np.append(slaves, km.hinge_nodes[0, 0])), "z")


def _initial_response(problem: Problem):
    """``(dR/dλ, K⁻¹ dR/dλ)`` of the linear response at the start, ``None`` if ``K`` is singular."""
    from kiriskin.sim.problem import SolverError

    ev = problem.evaluate(np.zeros(problem.n_free), 0.0)
    try:
        return ev.dR_dlam, problem.factorize(ev.tangent).solve(ev.dR_dlam)
    except SolverError:
        return None


def _initial_compliance(problem: Problem) -> float:
    """``dεx/dλ`` of the linear response at the start (0 if the tangent is singular)."""
    r = _initial_response(problem)
    if r is None:
        return 0.0
    return float((problem.dofs.T @ r[1])[problem.dofs.macro_index("xx")])


def _initial_stiffness(problem: Problem) -> float:
    """Generalised stiffness ``1 / (Fᵀ K⁻¹ F)`` of the load pattern at the start (0 if singular)."""
    r = _initial_response(problem)
    if r is None:
        return 0.0
    flex = float(r[0] @ r[1])
    return 1.0 / flex if flex > 0 else 0.0


#: Newton iterations an increment of a tube *as a specimen* may take and still let the next one
#: grow (the stepping's ``fast_iter``; 4 elsewhere). Its tape bands' soft substrate quads make every
#: increment past the first cut take 5 iterations, so with 4 the step would never grow back.
SPECIMEN_FAST_ITER = 6


def tube_stepping(preset: Preset, stepping: Stepping = ANALYSIS) -> Stepping:
    """``stepping`` with the choices it leaves open made for a tube of ``preset``: ``snap`` (and
    ``give_up``) the preset's model's ``snap`` — with jumps, an increment that diverges is given up at
    once, not after ``max_iter`` — and ``fast_iter`` :data:`SPECIMEN_FAST_ITER` for a tube with
    compliance, else 4.

    >>> from kiriskin.sim.calibration import PETG_NO_PANELS, PETG_SPECIMEN
    >>> s = tube_stepping(PETG_NO_PANELS)
    >>> s.snap, s.give_up, s.fast_iter, tube_stepping(PETG_SPECIMEN).fast_iter
    (True, True, 4, 6)
    """
    spec = preset.compliance
    fast = SPECIMEN_FAST_ITER if spec is not None and not spec.is_rigid else 4
    return stepping.resolved(snap=preset.model.snap, fast_iter=fast)


def run_tube(design: Design, tube: Tube = Tube(), *, preset: Preset = PETG_PANELS, stepping: Stepping = ANALYSIS,
             displacement: float = 20.0, shape: Shape = Shape(), on_increment=None) -> Result:
    """Tube pulled by ``displacement`` (mm) between its rigid end caps.

    ``tube`` (:class:`~kiriskin.specimen.Tube`): its cells, ends and section (``None``: the
    preset's ``tube_section``). ``ends`` (see :func:`kiriskin.sim.kirigami.build`): ``"hinged"``
    joins the end panels to rigid strips through the boundary hinges, ``"clamped"`` bonds the end
    panels' outer edges to the caps. ``stepping`` (:class:`~kiriskin.sim.stepping.Stepping`):
    ``control="displacement"`` is Newton on the cap displacement; ``"arc-length"`` follows the same
    prescribed displacement with MGDCM, which passes snap-backs (the displacement reverses), and
    stops once ``displacement`` is reached or after ``8 · increments`` increments. The choices a
    stepping leaves open are the tube's (:func:`tube_stepping`): ``snap`` (Newton only) the
    preset's model's ``snap`` — an increment that cannot be followed continuously jumps to the
    equilibrium found past the snap (``jump``, ``snap_after``), as a displacement-controlled test
    does past a limit point, and an increment whose Newton iterations diverge is then given up at
    once (``give_up``) — and ``fast_iter`` :data:`SPECIMEN_FAST_ITER` for a tube with compliance.
    ``run_tube(d, preset=PETG_NO_PANELS)`` is the thin circular plate-mesh skin that ``kiriskin
    simulate --tube --no-panels`` builds. ``shape``: the imperfect reference
    (:class:`~kiriskin.sim.imperfection.Shape`: tips raised, random noise, a random field).
    ``on_increment``: as in :func:`run_cell`.
    """
    if tube.section is not None:
        preset = preset.with_(tube_section=tube.section)
    km = build(design, "tube", tube.n_axial, tube.n_circ, preset=preset, shape=shape, ends=tube.ends)
    stepping = tube_stepping(km.preset, stepping)
    cap = km.ref_nodes[1]
    problem = Problem.build(km.model, km.bcs + (B.Prescribed(np.array([cap]), "x", 1.0),))
    cb = _streamer(km, problem, on_increment, lambda p: p.reaction, lambda p: p.lam)
    n_increments = stepping.increments
    if stepping.control == "displacement":
        path = solve_newton(problem, displacement, stepping, on_increment=cb)
    else:
        path = solve_mgdcm(problem, lam_bar=displacement / n_increments, stepping=MGDCM.with_(increments=8 * n_increments),
                           stop=lambda z, lam: lam >= displacement, on_increment=cb)
        if path.completed and path.lam[-1] < displacement:
            path = replace(path, completed=False,
                           message=f"arc-length: {path.n - 1} increments ended at {path.lam[-1]:.4g} mm")
    return Result(km, problem, path, observe(km, problem, path, force=path.reaction, displacement=path.lam),
                  "displacement")


def run_sheet(design: Design, sheet: Sheet, *, preset: Preset = PETG_PANELS, stepping: Stepping = ANALYSIS,
              eps_end: float | None = None, shape: Shape = Shape(), planar: bool = False,
              on_increment=None) -> Result:
    """``n × m`` sheet with free edges, gripped at the pivots of its end edges.

    The pivots where the left and right boundary hinges would be (one per end panel)
    are held in x (left) and pulled in x (right), free in y, so the end panels can
    rotate as in the mechanism; one left pivot is pinned, two more hold z. ``eps_end`` is
    the grip strain: the change of the pivot-to-pivot distance over its flat value
    ``2 n Lx`` (the observed ``eps_x``); ``force`` is the total pull (N). ``planar``
    holds every octagon vertex at z = 0 as in :func:`run_cell` (without it the edge
    panels of a free sheet, held by two hinges only, flop out of plane almost freely).
    The preset's ``subdivide`` meshes panels and flaps as plates (:func:`kiriskin.sim.kirigami.build`).
    ``sheet``: a :class:`~kiriskin.specimen.Sheet`; ``stepping``, ``shape``, ``on_increment``: as in
    :func:`run_cell`.
    """
    km = build(design, "sheet", sheet.n, sheet.m, preset=preset, shape=shape)
    sets = km.model.node_sets
    left, right = sets["left_pivots"], sets["right_pivots"]
    width = float(km.model.nodes[right, 0].mean() - km.model.nodes[left, 0].mean())
    flat_width = float(km.flat_nodes[right, 0].mean() - km.flat_nodes[left, 0].mean())
    if eps_end is None:
        eps_end = stretch_strain(design)
    y = km.model.nodes[:, 1]
    pin = left[np.argmin(np.abs(y[left] - y[left].mean()))]
    far = left[np.argmax(np.abs(y[left] - y[pin]))]  # with the pin: no rotation about x
    bcs = (B.Prescribed(left, "x", 0.0), B.Prescribed(right, "x", width), B.Support(np.array([pin]), "yz"),
           B.Support(np.array([right[np.argmin(np.abs(y[right] - y[pin]))]]), "z"),
           B.Support(np.array([far]), "z"))
    if planar:
        held = np.concatenate([b.nodes for b in bcs[2:]])
        bcs = bcs + (B.Support(np.setdiff1d(np.unique(km.octagons), held), "z"),)
    problem = Problem.build(km.model, bcs)
    # λ is the pull over the (seeded) reference width; the target is a grip strain from the flat sheet
    cb = _streamer(km, problem, on_increment, lambda p: p.reaction / width, lambda p: p.lam * width)
    path = solve_newton(problem, (1.0 + eps_end) * flat_width / width - 1.0, stepping, on_increment=cb)
    return Result(km, problem, path, observe(km, problem, path, force=path.reaction / width,
                                             displacement=path.lam * width), "displacement")


@dataclass(frozen=True)
class BranchComparison:
    """Two equilibria of the same free-panel periodic cell at the same prescribed ``εx``.

    ``free_*``: the state the displacement-controlled path reaches (panels free out of
    plane); ``kin_*``: the closed-form (mechanism) branch, reached by solving with the
    panels held flat and then releasing them (``kin_converged`` False if the release
    did not converge). Energies in N·mm; ``kin_min_eig`` the smallest eigenvalue of the
    released tangent (negative: an unstable equilibrium); ``kin_panel_z`` the
    out-of-plane spread of the released panels (mm).
    """

    eps_x: float
    closed_eps_y: float
    free_eps_y: float
    free_energy: float
    kin_eps_y: float
    kin_energy: float
    kin_min_eig: float
    kin_panel_z: float
    kin_converged: bool


def compare_branches(design: Design, fraction: float = 0.6, *, preset: Preset = PETG_PANELS,
                     stepping: Stepping = NEWTON, shape: Shape = Shape()) -> BranchComparison:
    """Energy of the free-panel path against the closed-form branch at ``εx(fraction · θ*)``."""
    import scipy.sparse.linalg as spla

    from kiriskin.sim.equilibrium import Tolerances, correct, solver_floors
    from kiriskin.sim.problem import SolverError

    te = default_theta_end(design, fraction)
    if te is None:
        raise bad_value("design", "a design with a mechanism and positive eps_x", design.label())
    cf = closed_form(design, te)
    eps = float(cf.eps_x)
    kw = dict(eps_end=eps, preset=preset, stepping=stepping, shape=shape)
    free = run_cell(design, **kw)
    flat = run_cell(design, **kw, planar=True)
    p, km = free.problem, free.km
    lam = float(free.path.lam[-1])
    # the planar end state in the free problem's unknowns (the free dofs are a superset)
    z = flat.path.z[-1]
    q0 = spla.lsqr(p.dofs.T, z - lam * p.dofs.g, atol=1e-14, btol=1e-14)[0]
    tol = Tolerances()
    try:
        q, ev, _ = correct(p, q0, lam, q0, max_iter=60, tol=tol, floors=solver_floors(p, tol))
        ok = True
    except SolverError:
        q, ev, ok = q0, p.evaluate(q0, lam), False
    x = km.model.nodes + ev.z[: km.model.n_dof].reshape(-1, 3)
    min_eig = float(spla.eigsh(ev.tangent, k=4, sigma=-1e-9, which="LM")[0].min())
    return BranchComparison(eps, float(cf.eps_y), float(free.obs.eps_y[-1]),
                            float(sum(v[-1] for v in free.obs.energy.values())),
                            float(ev.z[p.dofs.macro_index("yy")] + km.seed_strain[1]), float(ev.elements.energy),
                            min_eig, float(np.ptp(x[km.octagons][..., 2])), ok)
