"""``kiriskin fe DESIGN --cell|--sheet N M|--tube``: shell finite elements in CalculiX."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("fe", help="shell finite elements in CalculiX (ccx): a periodic cell, sheet or tube stretched along x")
    p.add_argument("design", help="catalogue name (SN, SP, AN, AP, ...) or design file")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--cell", action="store_true", help="periodic unit cell pulled along x")
    g.add_argument("--sheet", nargs=2, type=int, metavar=("N", "M"),
                   help="N x M sheet with free edges, pulled at its end pivots")
    g.add_argument("--tube", action="store_true", help="tube (5 x 4 cells, see --tube-cells) pulled between rigid caps")
    p.add_argument("--tube-cells", nargs=2, type=int, default=(5, 4), metavar=("N", "M"),
                   help="cells along the tube's axis and around it (default 5 4)")
    p.add_argument("--displacement", type=float, default=None, metavar="MM",
                   help="sheet/tube: pull of the right grip in mm (default: tube 20, sheet --strain's)")
    p.add_argument("--no-panels", action="store_true", help="no stiffening panels (panels as thin as the substrate)")
    p.add_argument("--mesh", type=float, default=None, metavar="SIZE_MM", help="element size in mm (default 2)")
    p.add_argument("--crease", type=float, default=None, metavar="WIDTH_MM",
                   help="width of the crease strips in mm (default 0.4)")
    p.add_argument("--crease-modulus", type=float, default=None,
                   help="crease modulus over the substrate's (default 0.5: dotted cuts take half the line)")
    p.add_argument("--ideal-folds", action="store_true",
                   help="folds as coincident nodes tied in translation (perfect hinges), the paper's idealisation")
    p.add_argument("--planar", action="store_true", help="hold the panels at z = 0 (taped to a surface)")
    p.add_argument("--buckle", action="store_true",
                   help="imperfection from the first *BUCKLE mode (two passes) instead of the mechanism seed")
    p.add_argument("--imperfection", type=float, default=0.02,
                   help="seed: folded state at this fraction of min lambda; --buckle: mode amplitude over min l")
    p.add_argument("--strain", type=float, default=None, help="final eps_x (default: closed form at 0.95 theta*)")
    p.add_argument("--increments", type=int, default=20, help="nominal number of increments (default 20)")
    p.add_argument("--procedure", choices=("auto", "static", "dynamic"), default="auto",
                   help="*STATIC, *DYNAMIC (implicit, damped) or static with the dynamic fallback (default)")
    p.add_argument("--mass-scale", type=float, default=1.0,
                   help="--cell, *DYNAMIC: densities times this (quasi-static dynamics through a snap; default 1)")
    p.add_argument("--threads", type=int, default=1, help="ccx threads (default 1)")
    p.add_argument("--grow-iterations", type=int, default=None,
                   help="--sheet/--tube, *STATIC: ccx grows an increment after two of at most this many iterations "
                        "(its I_G, default 4; larger values let a tube whose increments take more iterations grow "
                        "them, docs/fe.md)")
    p.add_argument("--csv", default=None, help="write one row per increment here (kiriskin simulate's columns)")
    p.add_argument("--vtk", default=None, help="folder for a VTU series (.vtu + .pvd) for ParaView")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of the text line")
    p.add_argument("--keep", default=None, metavar="DIR", help="leave the .inp decks and ccx results in DIR")
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)
    p.set_defaults(func=run)


def _reproducing(args, shell, spec):
    """With ``--preset FILE`` whose model has a crease law (``crease_k``) and no ``--crease-modulus``, the
    shell whose crease strip reproduces it (:meth:`kiriskin.fe.Shell.reproducing`)."""
    from kiriskin.cli import _specimen as S

    file = S.preset_file_of(args)
    if file is None or args.crease_modulus is not None:
        return shell
    return shell.matching(file.model.crease_k, spec.material)


def run(args) -> int:
    import json

    from kiriskin import designio
    from kiriskin.errors import bad_value
    from kiriskin.fe.backend import run as fe_run
    from kiriskin.fe.pieces import CREASE_MODULUS_RATIO, CREASE_WIDTH, MESH_SIZE, Shell
    from kiriskin.fe.runner import Ccx
    from kiriskin.cli import _specimen as S

    if not args.cell:  # the cell options, refused by name before any run
        if args.buckle:
            raise bad_value("--buckle", "absent for --sheet and --tube (cells only)", True)
        if args.mass_scale != 1.0:
            raise bad_value("--mass-scale", "absent for --sheet and --tube (cells only)", args.mass_scale)
        if args.planar and args.tube:
            raise bad_value("--planar", "absent for --tube (cells and sheets only)", True)
    lay = S.layout_of(args)
    layout = lay.kind
    shell = Shell(mesh_size=args.mesh or MESH_SIZE, crease_width=args.crease or CREASE_WIDTH,
                  crease_modulus_ratio=args.crease_modulus or CREASE_MODULUS_RATIO, ideal_folds=args.ideal_folds)
    ccx = Ccx(procedure=args.procedure, folder=args.keep, threads=args.threads, mass_scale=args.mass_scale,
              grow_iterations=args.grow_iterations)
    if args.displacement is not None and args.cell:
        raise bad_value("--displacement", "absent for --cell (sheets and tubes only)", args.displacement)
    loading = S.loading_of(args, lay)
    designs = designio.load(args.design)
    out = []
    for d in designs:
        spec = S.specimen_of(args, d, fabricated=False, imperfection=args.imperfection)
        r = fe_run(spec, loading, shell=_reproducing(args, shell, spec), ccx=ccx, n_increments=args.increments,
                   buckle=args.buckle,
                   planar=args.planar)
        suffix = "" if len(designs) == 1 else f"_{d.label()}"
        if args.csv:
            from kiriskin.specimen.observations import write_csv

            write_csv(_suffixed(args.csv, suffix), r.obs, layout)
        if args.vtk:
            from pathlib import Path

            from kiriskin.fe.vtk import write_series

            write_series(Path(args.vtk), f"{d.label()}_fe_{layout}", r)
        o = r.obs
        summary = {"design": d.label(), "increments": int(len(o.step)), "completed": r.completed,
                   "procedure": r.procedure, "message": r.message, "nodes": int(r.cell.model.n_nodes),
                   "elements": int(len(r.cell.model.elements)), "eps_x": float(o.eps_x[-1]),
                   "eps_y": float(o.eps_y[-1]), "theta": float(o.theta[-1]), "force_N": float(o.force[-1]),
                   "stress_MPa": float(o.stress[-1]), "h": [float(v) for v in o.h[-1]],
                   "buckling_factors": [float(v) for v in r.buckling_factors], "layout": layout}
        if layout != "cell":
            summary.update(displacement_mm=float(o.displacement[-1]), radial_mm=float(o.radial_mid[-1]),
                           cells=[r.cell.n, r.cell.m])
        out.append(summary)
        if not args.json:
            status = "completed" if r.completed else f"stopped early: {r.message}"
            print(f"{d.label()}: {len(o.step)} increments ({status}, {r.procedure}); {summary['nodes']} nodes; "
                  f"eps_x {o.eps_x[-1]:.4g}, eps_y {o.eps_y[-1]:.4g}, theta {o.theta[-1]:.4g} rad, "
                  f"force {o.force[-1]:.4g} N, stress {o.stress[-1]:.4g} MPa")
    if args.json:
        print(json.dumps(out if len(out) > 1 else out[0], indent=2))
    return 0


def _suffixed(path: str, suffix: str):
    from pathlib import Path

    p = Path(path)
    return p.with_name(p.stem + suffix + p.suffix) if suffix else p
