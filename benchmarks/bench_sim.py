"""Benchmark of the bar-and-hinge simulator (not a test): prints times measured in this run.

* periodic SN unit cell, 100 displacement-controlled increments (no step growth), and the
  force-controlled (MGDCM) path past θ* to 1.4 θ*;
* 4 × 5 SN tube (with panels, ends hinged to the cap strips) pulled to 2 cm, with the force
  where the mechanism ends and at 2 cm (the kinematic limit of 5 cells is 19.25 mm);
* time per Newton iteration of n × n Miura sheets, n = 5, 10, 20, 40, split into the element
  kernels, the assembly with the reduction ``Tᵀ K T``, the factorisation and the solve, for three
  routes measured in the same run (:data:`ROUTES`: the previous SuperLU route as the baseline, the
  LU as it is now, and the default — CHOLMOD for positive definite tangents when ``cvxopt`` is
  installed), with the fill, the growth exponent against the degrees of freedom, the ratio to
  the baseline, the cost of an indefinite tangent (which the Cholesky refuses) and the load
  average before and after (the machine may be shared: run it more than once).

* the n × n Miura fold (``kiriskin.sim.miura.fold_bcs``: 40 % squeeze of a β = 0.3 sheet, past
  its limit point) run to the end by displacement control for n = 40 (``--fold N`` for another
  size): time, increments, iterations per increment, jumps; and one Newton iteration on the
  tangent of its first increment (indefinite) for each route of :data:`ROUTES`.

* the same tube as a specimen (:data:`~kiriskin.sim.calibration.PETG_SPECIMEN`: elastic end strips,
  tape bands, perforated creases) to 2 cm against the rigid model in the same run: times, their
  ratio, force and mean substrate stress at 2 cm (``--specimen-only``: just this).
* the paper's 5 × 4 SN tube *without* panels (``PETG_NO_PANELS``: plate mesh, circular section,
  jumps past limit points) to 20 mm (``--full-mm``; target < 5 min) in ``--thin-increments``
  nominal increments (default 40, ``make paper``'s) by the present stepping (a jump after 2 cuts,
  found by the descent from positive definite matrices: ``jump="relax-definite"``,
  ``snap_after=2``) on the seam-corrected plate mesh, and, to ``--baseline-mm`` (default 2 mm) in
  the same run, it against the two earlier methods: the previous stepping (``run_tube``'s default:
  ``relax`` after 4 cuts) and the previous mesh (seam polygons spread around the tube), with the
  ratios of their time per mm (``--skip-baseline`` leaves the comparison out; ``--thin-designs
  SN,SP`` for more designs). Each
  prints its time, increments, jumps, evaluations and factorisations by kind (machine-independent),
  the drops above 2 % and 20 % (:func:`kiriskin.sim.jaggedness.force_drops`) and the force at a few
  displacements. ``--thin-only`` runs only this.

* ``--thin-vs-panels SN,SP,AN,AP``: per design, the paper's 5 × 4 tube with panels and without
  (:func:`kiriskin.sim.paper.run_one`, ``make paper``'s settings) back to back in this run, each
  to 20 mm: reach, time and the thin tube's time over the tube with panels (target ≤ 5).

``--sheets-only`` prints only that table, ``--fold-only`` only the fold; ``--reps N`` sets the
repetitions (median shown).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from kiriskin import catalogue
from kiriskin.sim import bc as B
from kiriskin.kinematics import design_max_state
from kiriskin.sim.analysis import closed_form, default_theta_end, run_cell, run_tube
from kiriskin.sim.kirigami import build
from kiriskin.sim.miura import fold_bcs, miura
from kiriskin.sim.model import Stiffness
from kiriskin.sim.newton import solve_newton
from kiriskin.sim.stepping import NEWTON
from kiriskin.sim.assembly import element_state
from kiriskin.sim.ordering import SymmetricLU, cvxopt_module
from kiriskin.sim.problem import Problem
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube


def _load() -> str:
    """The machine's load averages over 1, 5 and 15 minutes, as printed beside every timing."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _time(f, reps: int) -> tuple[float, float]:
    """Median and best wall time (s) of ``reps`` calls of ``f``."""
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), float(np.min(ts))


def _compressed_tangent(p: Problem, eps: float = 1e-3):
    """An indefinite tangent of the sheet: shrunk by ``eps`` about its first node (compressed bars)."""
    X = p.model.nodes - p.model.nodes[p.model.node_sets["left"][0]]
    return p.evaluate(p.dofs.Tu.T @ (-eps * X).ravel(), 0.0).tangent


#: The factorisations compared: the route before this benchmark's last change (the order's LU,
#: ``K`` permuted by slicing: the fixed-pattern gather was never taken), the LU with the gather,
#: and the default (CHOLMOD's LLᵀ for a positive definite tangent when cvxopt is installed).
ROUTES = ("baseline", "lu", "auto")


def _factor(p: Problem, route: str):
    if route == "baseline":
        return lambda K: SymmetricLU(K, p._order["perm"])
    return lambda K: p.factorize(K, solver=route)


def per_iteration(n: int, reps: int = 7) -> dict:
    """Times (s, median and best of ``reps``) of the parts of one Newton iteration of an n × n
    Miura sheet for each of :data:`ROUTES`, and its sizes."""
    m = miura(n, n, beta=0.5)
    s = m.node_sets
    bcs = (B.Support(s["left"], "x"), B.Support(s["left"][:1], "yz"), B.Support(s["left"][-1:], "z"),
           B.NodalLoad(s["right"], "x", 1e-3))
    p = Problem.build(m, bcs)
    q = np.zeros(p.n_free)
    nu = 3 * m.n_nodes
    u = p.z(q, 1.0)[:nu]
    ev = p.evaluate(q, 1.0)
    p.factorize(ev.tangent)  # the first call orders the pattern (once per problem)
    _, kb, kh = element_state(m, p.assembler, u)
    Kc = _compressed_tangent(p)
    out = dict(dofs=p.n_free, nnz=p.reduced.nnz)
    out["kernels"] = _time(lambda: element_state(m, p.assembler, u), reps)  # elements, force
    out["assembly"] = _time(lambda: p.reduced.matrix(kb, kh), reps)  # T^T K T in one scatter
    out["evaluate"] = _time(lambda: p.evaluate(q, 1.0), reps)  # kernels + assembly + residual
    for route in ROUTES:
        fac = _factor(p, route)
        f = fac(ev.tangent)
        out[f"{route}_kind"] = type(f).__name__
        out[f"{route}_fill"] = f.nnz
        out[f"{route}_factor"] = _time(lambda: fac(ev.tangent), reps)
        out[f"{route}_solve"] = _time(lambda: f.solve(ev.residual), reps)
        out[f"{route}_iteration"] = _time(lambda: fac(p.evaluate(q, 1.0).tangent).solve(ev.residual), reps)
        out[f"{route}_indefinite"] = _time(lambda: fac(Kc), reps)  # a tangent the Cholesky refuses
    return out


def _expo(a: float, b: float, ratio: float) -> float:
    return float(np.log(b / a) / np.log(ratio))


def report_sheets(sizes=(5, 10, 20, 40), reps: int = 7) -> list[dict]:
    """Print the per-iteration table of the Miura sheets (median of ``reps``, ms) and return it."""
    cvx = cvxopt_module()
    print(f"Miura n x n sheets, one Newton iteration, median of {reps} (ms); load average before "
          f"{_load()} ({os.cpu_count()} cores); "
          f"cvxopt {cvx.__version__ if cvx is not None else 'not installed (auto = lu)'}")
    print("  split: kernels | assembly (T^T K T) | evaluate (all); then per route: factor | solve |"
          " iteration (best) [factor of an indefinite tangent]; fill = entries of the factors")
    rows = []
    for n in sizes:
        r = per_iteration(n, reps)
        rows.append(r)
        ms = lambda k: 1e3 * r[k][0]  # noqa: E731
        print(f"  {n:2d} x {n:2d}: {r['dofs']:5d} dofs, K nnz {r['nnz']:7d}: "
              + " | ".join(f"{ms(k):6.1f}" for k in ("kernels", "assembly", "evaluate")))
        for route in ROUTES:
            print(f"      {route:8s} ({r[route + '_kind']:14s} fill {r[route + '_fill']:8d}): "
                  f"{ms(route + '_factor'):6.1f} | {ms(route + '_solve'):5.2f} | {ms(route + '_iteration'):6.1f}"
                  f" ({1e3 * r[route + '_iteration'][1]:6.1f}) [{ms(route + '_indefinite'):6.1f}]")
        print(f"      iteration baseline / auto: x{r['baseline_iteration'][0] / r['auto_iteration'][0]:.2f}")
    for r, prev in zip(rows[1:], rows[:-1]):
        ratio = r["dofs"] / prev["dofs"]
        e = {k: _expo(prev[k][0], r[k][0], ratio) for k in
             ("evaluate", "baseline_factor", "baseline_iteration", "auto_factor", "auto_iteration")}
        print(f"  {prev['dofs']:5d} -> {r['dofs']:5d} dofs (x{ratio:4.2f}): exponent of dofs: evaluate "
              f"{e['evaluate']:.2f}; baseline factor {e['baseline_factor']:.2f}, iteration "
              f"{e['baseline_iteration']:.2f}; auto factor {e['auto_factor']:.2f}, iteration "
              f"{e['auto_iteration']:.2f}; fill (auto) {_expo(prev['auto_fill'], r['auto_fill'], ratio):.2f}")
    b, last = rows[0], rows[-1]
    for route in ("baseline", "auto"):
        it = last[route + "_iteration"][0] / b[route + "_iteration"][0]
        print(f"  {route}: {b['dofs']} -> {last['dofs']} dofs (x{last['dofs'] / b['dofs']:.1f}): iteration "
              f"x{it:.1f} (exponent {_expo(b[route + '_iteration'][0], last[route + '_iteration'][0], last['dofs'] / b['dofs']):.2f}); "
              f"at the largest the factorisation is "
              f"{100 * last[route + '_factor'][0] / last[route + '_iteration'][0]:.0f} % of an iteration")
    print(f"  load average after {_load()}")
    return rows


#: The fold of the benchmark: sector angle, fold, squeeze and material of the Miura sheet.
FOLD = dict(beta=0.3, thickness=0.01, stiffness=Stiffness(E=1e3, nu=0.3))
FOLD_SQUEEZE = 0.4


def fold_first_iteration(n: int, reps: int = 3) -> dict:
    """One Newton iteration (evaluate, factor, solve) at the first increment of the n × n fold
    (``λ = 1/80`` of the squeeze), for every route: on the tangent at the predictor's state
    (``"pd"``: positive definite there) and on the first indefinite tangent of the Newton
    iterations that follow (``"indefinite"``, the iteration it appears in), as the solver meets them."""
    m = miura(n, n, **FOLD)
    p = Problem.build(m, fold_bcs(m, FOLD_SQUEEZE))
    q0 = np.zeros(p.n_free)
    ev0 = p.evaluate(q0, 0.0)
    lam = 1.0 / 80
    q = q0 + p.factorize(ev0.tangent).solve(ev0.dR_dlam * lam)
    states = {"pd": q}
    for k in range(1, 16):
        ev = p.evaluate(q, lam)
        f = p.factorize(ev.tangent)
        if isinstance(f, SymmetricLU):
            states["indefinite"] = q
            break
        q = q + f.solve(ev.residual)
    out = dict(dofs=p.n_free, indefinite_at=k if "indefinite" in states else None)
    for name, qs in states.items():
        ev = p.evaluate(qs, lam)
        for route in ROUTES:
            fac = _factor(p, route)
            out[(name, route)] = _time(lambda: fac(p.evaluate(qs, lam).tangent).solve(ev.residual), reps)
    return out


def fold_run(n: int) -> dict:
    """The n × n fold to the end by displacement control (Newton, jumps past the bow's onset)."""
    m = miura(n, n, **FOLD)
    p = Problem.build(m, fold_bcs(m, FOLD_SQUEEZE))
    t = time.perf_counter()
    path = solve_newton(p, 1.0, NEWTON.with_(increments=20, snap=True, fast_iter=10))
    dt = time.perf_counter() - t
    return dict(dofs=p.n_free, time=dt, path=path)


def report_fold(n: int = 40, reps: int = 3) -> None:
    print(f"Miura fold {n} x {n} (squeeze {FOLD_SQUEEZE}, beta {FOLD['beta']}); load average "
          f"{_load()} ({os.cpu_count()} cores)")
    it = fold_first_iteration(n, reps)
    for name in ("pd", "indefinite"):
        if (name, "lu") not in it:
            continue
        where = "at the predictor" if name == "pd" else f"at Newton iteration {it['indefinite_at']}"
        print(f"  one Newton iteration at the first increment, {name} tangent {where} ({it['dofs']} dofs), "
              f"median of {reps}: " + ", ".join(f"{r} {it[(name, r)][0]:.3f} s" for r in ROUTES))
    r = fold_run(n)
    path = r["path"]
    its = path.iterations[1:]
    print(f"  to the end: completed={path.completed} ({path.message or 'ok'}), lambda {path.lam[-1]:.4f}, "
          f"{path.n - 1} increments, {int(its.sum())} iterations ({its.mean():.1f} per increment, max "
          f"{int(its.max())}), {len(path.jumps)} jumps {list(path.jumps)}, {r['time']:.1f} s; "
          f"max force {path.reaction.max():.5g}, at the end {path.reaction[-1]:.5g}")
    print(f"  iterations per increment: {its.tolist()}")
    print(f"  load average after {_load()}")


def report_specimen(design: str = "SN") -> None:
    """The 5 × 4 tube with panels to 20 mm as a specimen and rigid, in this run; their time ratio."""
    from kiriskin.sim.calibration import PETG_PANELS, PETG_SPECIMEN

    print(f"tube 5 x 4 {design} with panels to 20 mm, specimen defaults vs rigid; load average "
          f"{_load()}")
    times = {}
    for name, preset in (("specimen", PETG_SPECIMEN), ("rigid", PETG_PANELS)):
        t = time.perf_counter()
        r = run_tube(catalogue.get(design), Tube(n_axial=5, n_circ=4), preset=preset, stepping=Stepping(increments=40), displacement=20.0)
        times[name] = time.perf_counter() - t
        section = 2 * r.km.m * r.km.Ly * r.km.preset.material.substrate
        print(f"  {name:8s}: reached {r.obs.displacement[-1]:.2f} mm, completed={r.path.completed}, {r.path.n} "
              f"increments, {int(r.path.iterations.sum())} iterations, {times[name]:.1f} s"
              f"{' (target < 60 s)' if name == 'specimen' else ''}; force {r.obs.force[-1]:.3g} N, mean substrate "
              f"stress {r.obs.force[-1] / section:.3g} MPa")
    print(f"  specimen / rigid time: x{times['specimen'] / times['rigid']:.2f}")


#: The thin tube's steppings compared: label → (``jump``, ``snap_after``) of
#: :func:`~kiriskin.sim.newton.solve_newton` (both with ``give_up``). "previous" is ``run_tube``'s default.
THIN_STEPPINGS = {"previous (relax)": ("relax", 4), "definite, 2 cuts": ("relax-definite", 2)}


#: The thin tube's nominal increments to 20 mm (``make paper``'s, :func:`kiriskin.sim.paper.run_one`).
THIN_INCREMENTS = 40


def thin_tube_run(displacement: float, *, give_up: bool = True, n_increments: int = THIN_INCREMENTS,
                  design: str = "SN", jump: str = "relax", snap_after: int = 4, seam: bool = True) -> dict:
    """The 5 × 4 tube without panels to ``displacement`` (mm): time, counts and jaggedness.
    ``jump``, ``snap_after``: the stepping (:func:`~kiriskin.sim.newton.solve_newton`); ``n_increments``
    nominal increments to 20 mm (proportionally fewer to less). ``seam=False``: the plate mesh as it
    was before seam polygons were meshed across the tube's seam (``subdivide`` without ``period``:
    their nodes spread around the tube, 380 bars crossing it), the baseline of the fix."""
    from kiriskin.sim import kirigami
    from kiriskin.sim.calibration import PETG_NO_PANELS
    from kiriskin.sim.jaggedness import force_drops

    from kiriskin.sim import equilibrium as newton  # where lu_pivots_positive is looked up
    from kiriskin.sim.ordering import CholeskyPattern

    # evaluations; factorisations by kind: Cholesky attempts (refused ones too), LU (SuperLU in the
    # problem's order), unpivoted LU of the inertia test (equilibrium.lu_pivots_positive)
    counts = {"evaluate": 0, "cholesky": 0, "lu": 0, "inertia": 0}
    ev0, ch0, lu0, in0 = Problem.evaluate, CholeskyPattern.factor, SymmetricLU.__init__, newton.lu_pivots_positive

    def counted(key, f):
        def g(*a, **k):
            counts[key] += 1
            return f(*a, **k)
        return g

    mesh0 = kirigami.subdivide_polygons
    if not seam:
        kirigami.subdivide_polygons = lambda X, polys, r, **kw: mesh0(X, polys, r)
    Problem.evaluate, CholeskyPattern.factor = counted("evaluate", ev0), counted("cholesky", ch0)
    SymmetricLU.__init__, newton.lu_pivots_positive = counted("lu", lu0), counted("inertia", in0)
    try:
        t = time.perf_counter()
        r = run_tube(catalogue.get(design), Tube(n_axial=5, n_circ=4), preset=PETG_NO_PANELS, stepping=Stepping(increments=max(1, round(n_increments * min(displacement, 20.0) / 20.0)), jump=jump,
                                                                   snap_after=snap_after, give_up=give_up),
                     displacement=displacement)
        dt = time.perf_counter() - t
    finally:
        Problem.evaluate, CholeskyPattern.factor, SymmetricLU.__init__, newton.lu_pivots_positive = ev0, ch0, lu0, in0
        kirigami.subdivide_polygons = mesh0
    o = r.obs
    return dict(time=dt, reached=float(o.displacement[-1]), completed=r.path.completed, message=r.path.message,
                increments=r.path.n - 1, jumps=len(o.jumps), drops=force_drops(o.displacement, o.force),
                major=force_drops(o.displacement, o.force, threshold=0.2),
                force={mm: float(np.interp(mm, o.displacement, o.force)) for mm in (0.5, 1, 2, 5, 10, 20)
                       if mm <= o.displacement[-1]}, **counts)


def report_thin_tube(baseline_mm: float = 2.0, skip_baseline: bool = False, full_mm: float = 20.0,
                     designs: tuple[str, ...] = ("SN",), n_increments: int = THIN_INCREMENTS) -> None:
    """Per design: the present model and stepping (seam-corrected mesh, ``definite, 2 cuts``) to
    ``full_mm`` and, unless ``skip_baseline``, to ``baseline_mm`` in the same run against the two
    earlier methods: the previous stepping (``relax`` after 4 cuts) and the previous mesh (seam
    polygons spread around the tube), with the ratios of their time per mm."""
    print(f"5 x 4 tubes without panels (petg-no-panels), {n_increments} nominal increments to 20 mm, load average "
          f"{_load()} ({os.cpu_count()} cores)")
    new, old, old_mesh = "present", "previous stepping", "previous mesh"
    settings = {new: (THIN_STEPPINGS["definite, 2 cuts"], True),
                old: (THIN_STEPPINGS["previous (relax)"], True),
                old_mesh: (THIN_STEPPINGS["definite, 2 cuts"], False)}
    for design in designs:
        # the comparison first: it prints even if the long run is interrupted
        runs = [] if skip_baseline else [(new, baseline_mm), (old, baseline_mm), (old_mesh, baseline_mm)]
        runs.append((new, full_mm))
        per_mm = {}
        for k, (label, mm) in enumerate(runs):
            (jump, after), seam = settings[label]
            r = thin_tube_run(mm, design=design, jump=jump, snap_after=after, seam=seam, n_increments=n_increments)
            j, big = r["drops"], r["major"]
            if k < len(runs) - 1:
                per_mm[label] = r["time"] / max(r["reached"], 1e-9)
            target = "; target to 20 mm < 300 s" if mm >= 20 else ""
            print(f"  {design} {label:18s} to {mm:g} mm: reached {r['reached']:.3f} mm "
                  f"({'completed' if r['completed'] else r['message']}), {r['time']:.1f} s "
                  f"({r['time'] / max(r['reached'], 1e-9):.1f} s/mm{target}), {r['increments']} increments, "
                  f"{r['jumps']} jumps, {r['evaluate']} evaluations, factorisations {r['cholesky']} Cholesky "
                  f"(refused ones too) + {r['lu']} LU + {r['inertia']} inertia LU; "
                  f"{j.count} drops > {j.threshold:.0%} ({j.per_mm:.2f} per mm), {big.count} > {big.threshold:.0%}; "
                  f"force " + ", ".join(f"{v:.3g} N at {k:g} mm" for k, v in r["force"].items()))
            if len(per_mm) == 3 and k == 2:
                for base in (old, old_mesh):
                    print(f"  {design} time per mm to {baseline_mm:g} mm, {base} / present: "
                          f"x{per_mm[base] / per_mm[new]:.2f}")
    print(f"  load average after {_load()}")


def report_thin_vs_panels(designs: tuple[str, ...]) -> None:
    """Per design: the 5 × 4 tube with panels, then without, as ``make paper`` runs them, in this run;
    the time ratio thin / panels (the target: at most 5)."""
    import tempfile
    from pathlib import Path

    from kiriskin.sim.paper import run_one

    print(f"5 x 4 tubes to 20 mm with and without panels (make paper's settings), load average "
          f"{_load()} ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as tmp:
        for design in designs:
            sec = {}
            for panels in (True, False):
                rec = run_one(design, panels, Path(tmp))
                m = rec.meta
                sec[panels] = m["seconds"]
                print(f"  {design} {'with panels   ' if panels else 'without panels'}: reached {m['reached_mm']:.2f} mm "
                      f"({'completed' if m['completed'] else m['message']}), {m['increments']} increments, "
                      f"{m['jumps']} jumps, {m['seconds']:.1f} s")
            print(f"  {design} without / with panels: x{sec[False] / sec[True]:.2f} (target <= 5)")
    print(f"  load average after {_load()}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sheets-only", action="store_true", help="only the per-iteration table of the sheets")
    ap.add_argument("--fold-only", action="store_true", help="only the Miura fold")
    ap.add_argument("--fold", type=int, default=40, help="size n of the n x n Miura fold (default 40)")
    ap.add_argument("--specimen-only", action="store_true", help="only the 5 x 4 tube as a specimen vs rigid")
    ap.add_argument("--reps", type=int, default=7, help="repetitions of each timing (the median is shown)")
    ap.add_argument("--thin-only", action="store_true", help="only the 5 x 4 tube without panels")
    ap.add_argument("--skip-baseline", action="store_true",
                    help="thin tube: leave out the previous stepping (it takes ~40 min to 20 mm)")
    ap.add_argument("--baseline-mm", type=float, default=2.0,
                    help="thin tube: displacement (mm) to which both steppings are compared (default 2)")
    ap.add_argument("--full-mm", type=float, default=20.0,
                    help="thin tube: displacement (mm) of the new stepping's run (default 20)")
    ap.add_argument("--thin-designs", default="SN", help="thin tube: designs, comma-separated (default SN)")
    ap.add_argument("--thin-increments", type=int, default=THIN_INCREMENTS,
                    help=f"thin tube: nominal increments to 20 mm (default {THIN_INCREMENTS}, make paper's)")
    ap.add_argument("--thin-vs-panels", metavar="DESIGNS",
                    help="only the 5 x 4 tubes with and without panels of DESIGNS (comma-separated), timed")
    args = ap.parse_args(argv)
    if args.thin_vs_panels:
        report_thin_vs_panels(tuple(args.thin_vs_panels.split(",")))
        return
    if args.thin_increments < 1:
        ap.error(f"--thin-increments must be >= 1, got {args.thin_increments}")
    thin = dict(full_mm=args.full_mm, designs=tuple(args.thin_designs.split(",")), n_increments=args.thin_increments)
    if args.thin_only:
        report_thin_tube(args.baseline_mm, args.skip_baseline, **thin)
        return
    if args.reps < 1:
        ap.error(f"--reps must be >= 1, got {args.reps}")
    if args.fold_only:
        report_fold(args.fold, reps=min(args.reps, 3))
        return
    if args.sheets_only:
        report_sheets(reps=args.reps)
        return
    if args.specimen_only:
        report_specimen()
        return
    t = time.perf_counter()
    km = build(catalogue.get("SN"), "cell")
    p = Problem.build(km.model, km.bcs + (B.MacroStrain("xx", 1.0),))
    eps_end = float(closed_form(catalogue.get("SN"), default_theta_end(catalogue.get("SN"))).eps_x)
    path = solve_newton(p, eps_end - km.seed_strain[0], NEWTON.with_(increments=100, grow=1.0))
    t_cell = time.perf_counter() - t
    print(f"unit cell SN, displacement control: {path.n - 1} increments, {int(path.iterations.sum())} "
          f"iterations, {t_cell:.2f} s (target < 5 s)")
    t = time.perf_counter()
    ts = float(design_max_state(catalogue.get("SN")).theta_star)
    arc = run_cell(catalogue.get("SN"), stepping=Stepping(increments=80, control="arc-length"), theta_end=1.4 * ts)
    print(f"unit cell SN, force control (MGDCM) to 1.4 theta*: {arc.path.n - 1} increments, "
          f"{int(arc.path.iterations.sum())} iterations, {time.perf_counter() - t:.2f} s, "
          f"max eps_x {arc.obs.eps_x.max():.4f}, final eps_x {arc.obs.eps_x[-1]:.4f}")
    t = time.perf_counter()
    r = run_tube(catalogue.get("SN"), Tube(n_axial=5, n_circ=4), stepping=Stepping(increments=40), displacement=20.0)
    t_tube = time.perf_counter() - t
    print(f"tube 4 x 5 SN to 20 mm: reached {r.obs.displacement[-1]:.2f} mm, completed={r.path.completed}, "
          f"{r.path.n} increments, {int(r.path.iterations.sum())} iterations, {t_tube:.1f} s (target < 60 s)")
    o = r.obs
    limit = 5 * 2 * r.km.Lx * float(design_max_state(catalogue.get("SN")).eps_x)
    soft = o.displacement <= 0.8 * limit
    print(f"  kinematic limit {limit:.2f} mm; up to 80 % of it: max force {o.force[soft].max():.3f} N, "
          f"max mid-section bulge {o.radial_mid[soft].max():.2f} mm; force at 20 mm {o.force[-1]:.1f} N")
    report_specimen()
    report_sheets(reps=args.reps)
    report_fold(args.fold, reps=min(args.reps, 3))
    report_thin_tube(args.baseline_mm, args.skip_baseline, **thin)


if __name__ == "__main__":
    main()
