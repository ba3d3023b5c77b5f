"""``kiriskin simulate DESIGN --cell|--sheet N M|--tube``: nonlinear bar-and-hinge simulation;
``kiriskin simulate --model FILE.json [--json] [--csv F]``: any bar-and-hinge model with contact
(:mod:`kiriskin.sim.modelfile`); ``kiriskin simulate --merlin FILE.m``: a MERLIN2 input.

``--merlin`` runs a MERLIN2 input (``Node``, ``Panel``, ``Supp``, ``Load``) as MERLIN2 does
(:mod:`kiriskin.sim.merlin`): the ``Load`` rows are prescribed displacements (``--force``: forces,
with the MGDCM arc-length method). ``--json`` prints one object per converged increment,
``{"step": 1, "increment": i, "load_factor": λ, "reactions": [[node, axis, N], ...], "negative_eigenvalues": n}``
(0-based node and axis; increment 0 is the unloaded state; ``n`` the state's count of negative eigenvalues of
the reduced tangent, :mod:`kiriskin.sim.stability`; the reactions at the prescribed dofs, or at the
supported dofs under ``--force``).
"""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate a periodic cell, a sheet or a tube (bar-and-hinge)")
    p.add_argument("design", nargs="?", default=None,
                   help="catalogue name (SN, SP, AN, AP, NM, ...) or design file (not with --model or --merlin)")
    p.add_argument("--model", default=None, metavar="FILE.json",
                   help="run a generic bar-and-hinge model file with contact (docs/contact.md) instead of a design")
    p.add_argument("--json", action="store_true",
                   help="JSON lines: one object per design run; with --model or --merlin one per converged increment")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--merlin", metavar="FILE.m", default=None,
                   help="run a MERLIN2 input (Node/Panel/Supp/Load); Load rows = prescribed displacements")
    g.add_argument("--cell", action="store_true", help="periodic unit cell pulled along x")
    g.add_argument("--sheet", nargs=2, type=int, metavar=("N", "M"), help="finite sheet of N x M cells")
    g.add_argument("--tube", action="store_true", help="tube of --axial x --circ cells between rigid caps")
    g.add_argument("--paper-tubes", action="store_true",
                   help="the paper's eight tubes (SN, SP, AN, AP with and without panels, --axial x --circ, to "
                        "--displacement) into --out: a CSV per tube (a tube whose files exist is not run again), "
                        "the jaggedness table paper_tubes.csv/.json and the figure paper_tubes_fig8.png (Fig. 8)")
    p.add_argument("--out", default="out/paper", help="--paper-tubes: output folder (default out/paper)")
    p.add_argument("--designs", default=None,
                   help="--paper-tubes: comma-separated designs (default SN,SP,AN,AP)")
    p.add_argument("--refine", action="store_true",
                   help="--paper-tubes: also run the tubes without panels at twice --increments into OUT/refined "
                        "and read the jaggedness claim at both sizes (the increment-size criterion)")
    p.add_argument("--axial", type=int, default=5, help="tube: cells along the axis (default 5)")
    p.add_argument("--circ", type=int, default=4, help="tube: cells around (default 4, octagonal section)")
    p.add_argument("--no-panels", action="store_true",
                   help="no stiffening panels (panels as thin as the folds): the preset petg-no-panels, whose tube "
                        "is a thin circular skin: plate mesh (--subdivide 2), --section circle and --snap unless given")
    p.add_argument("--subdivide", type=int, default=None,
                   help="sheet/tube: mesh panels and flaps as plates, R segments to an edge (default 1: N5B8 panels)")
    p.add_argument("--section", choices=("polygon", "circle"), default=None,
                   help="tube cross-section: flat panels on a polygon (default with panels) or a circle")
    p.add_argument("--snap", action="store_true", default=None,
                   help="tube: jump past limit points to the next equilibrium, as a displacement-controlled test does")
    p.add_argument("--fold-k", type=float, default=None,
                   help="the paper's connector stiffness k in N mm/rad (3 per fold line); default: calibrated")
    p.add_argument("--ridge-ratio", type=float, default=None,
                   help="ridge fold stiffness over the other folds' (default: the preset's: 0 with panels, the "
                        "paper's FE connectors between pop-ups and panels only, which the shell FE supports; "
                        "1 without panels; 1 = every fold line alike)")
    p.add_argument("--planar", action="store_true",
                   help="cell/sheet: hold the panels at z = 0 (taped to a surface)")
    p.add_argument("--arc-length", action="store_true",
                   help="cell: force control with the MGDCM arc-length method; tube: the end displacement "
                        "followed with MGDCM (passes snap-backs)")
    p.add_argument("--branch", choices=("primary", "stable"), default=None,
                   help="past a bifurcation (a state that loses its stability): follow the primary branch "
                        "(default) or move to the stable branch that meets it (docs/simulator.md, Stability)")
    p.add_argument("--ends", choices=("hinged", "clamped"), default="hinged",
                   help="tube: end panels hinged to rigid strips on the caps (default) or their edges clamped")
    sp = p.add_argument_group("tube as a specimen (with panels; docs/simulator.md, Tubes as specimens)")
    sp.add_argument("--rigid-specimen", action="store_true",
                    help="tube: no specimen compliance (rigid strips, panels bonded to their edges, uncut folds)")
    sp.add_argument("--end-strip", type=float, default=None, metavar="MM",
                    help="tube: free length of the elastic uncut end strips (default 10; 0: rigid strips)")
    sp.add_argument("--tape-band", type=float, default=None, metavar="MM",
                    help="tube: width of the bare-substrate band at each panel edge (default 1; 0: none)")
    sp.add_argument("--crease-factor", type=float, default=None, metavar="F",
                    help="tube: perforated creases' stiffness over the substrate's (default 0.5; 1: uncut)")
    p.add_argument("--strain", type=float, default=None, help="cell/sheet: final eps_x (default: closed form at 0.95 theta*)")
    p.add_argument("--displacement", type=float, default=None,
                   help="tube: end displacement in mm (default 20; --ensemble: 5)")
    p.add_argument("--increments", type=int, default=40, help="nominal number of increments (default 40)")
    p.add_argument("--csv", default=None,
                   help="write one row per converged increment here (streamed into NAME.partial.csv while the run "
                        "goes on, renamed when it ends; an interrupted run leaves only the .partial file)")
    m = p.add_argument_group("MERLIN2 input (--merlin); defaults are MERLIN2's")
    m.add_argument("--E", type=float, default=None, help="bar modulus (default 1e9)")
    m.add_argument("--nu", type=float, default=None, help="Poisson's ratio (default 0.33)")
    m.add_argument("--thickness", type=float, default=None, help="panel thickness (default 0.15e-2)")
    m.add_argument("--length-scale", type=float, default=None,
                   help="fold length scale L* (MERLIN2's LScaleFactor; default 2 x mean fold length)")
    m.add_argument("--force", action="store_true",
                   help="with --merlin: read the Load rows as forces (MGDCM arc-length); with a DESIGN: run an "
                        "inadmissible design, or a strain past the mechanism's reach, with a warning")
    p.add_argument("--netcdf", default=None, help="write every observable (NetCDF, needs the maps extra)")
    p.add_argument("--vtk", default=None, help="folder for a VTK series (.vtu + .pvd)")
    from kiriskin.cli import _ensemble as ensemble  # --ensemble N --seed S --imperfection MM --correlation MM ...

    ensemble.add_arguments(p)
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.errors import DesignError

    if args.model is not None:
        if args.design is not None or args.cell or args.sheet or args.tube or args.merlin:
            raise DesignError("--model runs a model file: give no DESIGN and no --cell/--sheet/--tube/--merlin with it")
        return _run_model(args)
    if args.merlin is not None:
        return _run_merlin(args)
    if args.paper_tubes:
        return _run_paper_tubes(args)
    if args.design is None or not (args.cell or args.sheet or args.tube):
        raise DesignError("simulate needs a DESIGN and one of --cell, --sheet N M, --tube "
                          "(or --model FILE.json, --merlin FILE.m)")
    return _run_design(args)


def _run_paper_tubes(args) -> int:
    from kiriskin.errors import DesignError
    from kiriskin.sim.paper import PAPER_DESIGNS, claim, run_paper_tubes

    if args.design is not None:
        raise DesignError(f"--paper-tubes runs the paper's designs: give no DESIGN, got {args.design!r}")
    designs = PAPER_DESIGNS if args.designs is None else tuple(x.strip() for x in args.designs.split(",") if x.strip())

    def on_tube(rec, reused):
        m = rec.meta
        how = "completed" if m["completed"] else f"stopped: {m['message']}"
        print(f"{rec.name}: {m['reached_mm']:.2f} mm of {m['target_mm']:g} ({how}); {m['increments']} increments, "
              f"{m['jumps']} jumps, {m['seconds']:.1f} s{' (files reused)' if reused else ''}", flush=True)

    # --displacement unset: run_paper_tubes's own default (the paper's 2 cm)
    reach = {} if args.displacement is None else dict(displacement=args.displacement)
    from kiriskin.specimen import Tube

    files = run_paper_tubes(args.out, designs=designs, tube=Tube(args.axial, args.circ),
                            n_increments=args.increments, refine=args.refine, on_tube=on_tube, **reach)
    import json

    table = json.loads(next(f for f in files if f.name == "paper_tubes.json").read_text(encoding="utf-8"))
    for r in table["tubes"] + table.get("refined", []):
        inc = f", {r['n_increments']} increments" if "refined" in table else ""
        print(f"  {r['tube']:20s} drops {r['drops']:3d} ({r['drops_per_mm']:.3g} per mm, > {r['threshold']:.0%} of "
              f"the running max force{inc}), max force {r['max_force_N']:.4g} N")
    c = claim(table["tubes"], table.get("refined"))
    for pre, what in (("", ""), ("refined_", " at twice the increments")):
        if c.get(pre + "non_auxetic_more_jagged") is not None:
            print(f"non-auxetic tubes without panels{what}: {c[pre + 'non_auxetic_no_panels_drops_per_mm']:.3g} drops "
                  f"per mm; auxetic: {c[pre + 'auxetic_no_panels_drops_per_mm']:.3g} -> non-auxetic more jagged: "
                  f"{c[pre + 'non_auxetic_more_jagged']}")
    if c.get("robust_to_increment_size") is not None:
        print(f"halving the increment moves a group's mean by up to {c['increment_change_drops_per_mm']:.3g} drops "
              f"per mm -> the ordering is robust to the increment size: {c['robust_to_increment_size']}")
    print(f"wrote {len(files)} files into {args.out}/")
    return 0


def _run_model(args) -> int:
    import json

    from kiriskin.sim import modelfile

    mf = modelfile.load(args.model)
    hist = modelfile.run(mf)
    if args.csv:
        modelfile.write_csv(args.csv, mf, hist)
    if args.json:
        for rec in modelfile.increments(mf, hist):
            print(json.dumps(rec))
        if not hist.completed:
            import sys

            print(f"kiriskin simulate: stopped early: {hist.message}", file=sys.stderr)
    else:
        last = hist.n - 1
        msg = "completed" if hist.completed else f"stopped early: {hist.message}"
        line = f"{mf.name}: {hist.n - 1} increments ({msg})"
        if mf.contact is not None:
            line += (f"; normal force {hist.normal_N[last]:.4g} N, friction "
                     f"[{', '.join(f'{v:.4g}' for v in hist.tangential_N[last])}] N, "
                     f"{len(hist.sliding[last])} nodes sliding, {len(hist.slip_events)} slip events")
        print(line)
    return 0 if hist.completed else 1


def _run_design(args) -> int:
    import contextlib
    import sys

    from kiriskin.cli._common import designs_of, print_json_line, progress, require_folder
    from kiriskin.validate import safe_stem
    from kiriskin.sim import analysis, report
    from kiriskin.specimen.observations import CsvStream
    for opt, value in (("--csv", args.csv), ("--netcdf", args.netcdf)):
        if value:
            require_folder(value, opt)
    from kiriskin.cli import _ensemble as ensemble

    ensemble.check(args)
    designs = designs_of(args)
    if args.ensemble is not None:
        from kiriskin.cli import _specimen

        return ensemble.run(args, designs, _specimen.preset_of(args, _specimen.specimen_of(args, designs[0])))
    for d in designs:
        suffix = "" if len(designs) == 1 else f"_{safe_stem(d.label())}"
        layout = "cell" if args.cell else ("sheet" if args.sheet else "tube")
        with contextlib.ExitStack() as stack:
            bar = stack.enter_context(progress(args, desc=f"{d.label()} {layout}", unit=" increments"))
            if args.csv:  # the whole streamed run holds the CSV's lock: a second run cannot interleave rows
                from kiriskin.fileio import target_lock

                stack.enter_context(target_lock(_suffixed(args.csv, suffix)))
            stream = stack.enter_context(CsvStream(_suffixed(args.csv, suffix), layout)) if args.csv else None

            def on_increment(obs, bar=bar, stream=stream):
                if stream is not None:
                    stream.write(obs)
                bar.update(1)
                bar.set_postfix_str(f"lambda {float(obs.lam[0]):.4g}", refresh=False)

            r, spec = _simulate(args, d, analysis, on_increment)
        if args.netcdf:
            report.write_netcdf(_suffixed(args.netcdf, suffix), r)
        if args.vtk:
            from pathlib import Path

            from kiriskin.sim.vtk import write_series

            write_series(Path(args.vtk), f"{safe_stem(d.label())}_{r.km.layout}", r.km.model, r.path)
        o = r.obs
        warnings = r.obs.plausibility(spec) + _branch_warnings(r)
        for w in warnings:
            print(f"warning: {d.label()}: {w}", file=sys.stderr)
        status = "completed" if r.path.completed else f"stopped early: {r.path.message}"
        if args.json:
            rec = {"design": d.label(), "layout": r.km.layout, "increments": r.path.n,
                   "completed": bool(r.path.completed), "message": r.path.message,
                   "displacement_mm": o.displacement[-1], "force_N": o.force[-1], "theta_rad": o.theta[-1],
                   "warnings": warnings}
            if r.km.layout == "tube":
                rec["radial_mid_mm"] = o.radial_mid[-1]
                rec["substrate_stress_MPa"] = o.force[-1] / spec.substrate_section
                sp = r.km.preset.compliance
                rec["specimen"] = None if sp is None else {"end_strip_mm": sp.end_strip, "tape_band_mm": sp.tape_band,
                                                           "crease_factor": sp.crease_factor}
            else:
                rec.update(eps_x=o.eps_x[-1], eps_y=o.eps_y[-1], stress_MPa=o.stress[-1])
            rec["stability"] = stability_record(r.path)
            print_json_line(rec)
        elif r.km.layout == "tube":
            print(f"{d.label()}: {r.path.n} increments ({status}); displacement {o.displacement[-1]:.3g} mm, "
                  f"force {o.force[-1]:.4g} N (mean substrate stress {o.force[-1] / spec.substrate_section:.3g} MPa), "
                  f"mid-section radial displacement {o.radial_mid[-1]:.4g} mm")
        else:
            print(f"{d.label()}: {r.path.n} increments ({status}); eps_x {o.eps_x[-1]:.4g}, "
                  f"eps_y {o.eps_y[-1]:.4g}, theta {o.theta[-1]:.4g} rad, stress {o.stress[-1]:.4g} MPa")
        if not args.json and len(r.path.negative):
            from kiriskin.sim.stability import summary_line

            print(f"  stability: {summary_line(r.path.critical, r.path.negative)}")
    return 0


def stability_record(path) -> dict:
    """The ``stability`` of ``simulate --json``: the critical points crossed (their mode as the node that moves
    most) and the last state's count of negative eigenvalues (:mod:`kiriskin.sim.stability`)."""
    keys = ("increment", "kind", "load_factor", "estimate", "negative_before", "negative_after", "stable_after",
            "eigenvalue", "eigenvalue_before", "mode_node")
    last = int(path.negative[-1]) if len(path.negative) else -1
    return {"critical_points": [{k: c[k] for k in keys if k in c} for c in path.critical],
            "negative_eigenvalues_end": last, "stable_end": None if last < 0 else last == 0}


def _simulate(args, d, analysis, on_increment):
    """One design's run: the flags translated once (:mod:`kiriskin.cli._specimen`), then
    :func:`kiriskin.sim.run`."""
    from kiriskin.cli import _specimen as S
    from kiriskin.cli._ensemble import field_of
    from kiriskin.errors import bad_value
    from kiriskin.sim.backend import run
    from kiriskin.sim.imperfection import Shape
    from kiriskin.specimen import Pull, Stretch

    spec = S.specimen_of(args, d)
    if spec.layout.kind == "tube":
        if args.strain is not None:
            raise bad_value("--strain", "absent for --tube (its pull is --displacement)", args.strain)
        loading = Pull(S.DEFAULT_PULL_MM if args.displacement is None else args.displacement)
    else:
        loading = Stretch(eps_end=args.strain)
    shape = Shape(imperfection=spec.imperfection, field=field_of(args))  # --imperfection --correlation --seed
    return run(spec, loading, model=S.model_of(args, spec), stepping=S.stepping_of(args), shape=shape,
               planar=args.planar, on_increment=on_increment), spec


def _branch_warnings(r) -> list[str]:
    """A warning when a cell or sheet run has left the closed-form kinematics (its branch)."""
    from kiriskin.sim.report import closed_form_departure

    dep = closed_form_departure(r)
    if dep is None or dep.on_closed_form:
        return []
    return [f"the path left the closed form (eps_y off by {100 * dep.eps_y:.0f} % of the strain range, "
            f"tip heights by {100 * dep.height:.0f} % of their maxima): another branch than the mechanism "
            "of Eq. (3)/(4), e.g. free panels tilting out of plane (docs/simulator.md, 'Free-panel AN "
            "and AP'); --ridge-ratio 0 (the paper's connectors, the default with panels) or --planar "
            "follow the closed form"]


def _suffixed(path: str, suffix: str):
    from pathlib import Path

    p = Path(path)
    return p.with_name(p.stem + suffix + p.suffix) if suffix else p


def _run_merlin(args) -> int:
    import json

    import numpy as np

    from kiriskin.errors import AnalysisError
    from kiriskin.fileio import atomic_open
    from kiriskin.sim import merlin as M
    from kiriskin.sim.arclength import solve_mgdcm
    from kiriskin.sim.formats import read_merlin
    from kiriskin.sim.newton import solve_newton
    from kiriskin.sim.stepping import MGDCM, NEWTON

    if args.design is not None:
        raise AnalysisError(f"--merlin takes no DESIGN, got {args.design!r}")
    if args.increments < 1:
        raise AnalysisError(f"--increments must be >= 1, got {args.increments}")
    from kiriskin.sim.stability import summary_line

    mesh = read_merlin(args.merlin)
    opts = {k: v for k, v in (("E", args.E), ("nu", args.nu), ("thickness", args.thickness)) if v is not None}
    run = M.merlin_problem(mesh, length_scale=args.length_scale, force=args.force, **opts)
    if args.force:
        path = solve_mgdcm(run.problem, lam_bar=M.MERLIN2_INITIAL_LOAD_FACTOR,
                           stepping=MGDCM.with_(increments=args.increments))
    else:
        path = solve_newton(run.problem, 1.0, NEWTON.with_(increments=args.increments))
    R = run.reactions(path)
    dofs = run.reaction_dofs
    if args.csv:
        names = [f"reaction_{n}_{'xyz'[a]}" for n, a in dofs]
        with atomic_open(args.csv, "w", encoding="utf-8") as f:
            f.write(",".join(["increment", "load_factor", *names, "negative_eigenvalues"]) + "\n")
            for i in range(path.n):
                f.write(",".join([str(i), repr(float(path.lam[i]))] + [repr(float(v)) for v in R[i]]
                                 + [str(int(path.negative[i]))]) + "\n")
    if args.json:
        for i in range(path.n):
            print(json.dumps({"step": 1, "increment": i, "load_factor": float(path.lam[i]),
                              "reactions": [[int(n), int(a), float(v)] for (n, a), v in zip(dofs, R[i])],
                              "negative_eigenvalues": int(path.negative[i])}))
    status = "completed" if path.completed else f"stopped early: {path.message}"
    total = R[-1].sum() if R.size else 0.0
    msg = (f"{args.merlin}: {run.model.n_nodes} nodes, {len(run.model.bars)} bars, {len(run.model.hinges)} hinges; "
           f"{path.n - 1} increments ({status}); load factor {path.lam[-1]:.6g}, "
           f"sum of reactions {total:.6g}, max |reaction sum| {np.abs(R.sum(axis=1)).max():.6g}; "
           f"stability: {summary_line(path.critical, path.negative)}")
    print(msg, file=__import__("sys").stderr if args.json else __import__("sys").stdout)
    return 0 if path.completed else 1
