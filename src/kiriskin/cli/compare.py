"""``kiriskin compare DESIGN --cell|--tube``: bar-and-hinge vs shell finite elements on one figure."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("compare", help="bar-and-hinge model vs CalculiX shell model of the same design")
    p.add_argument("design", help="catalogue name (SN, SP, AN, AP, ...) or design file")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--cell", action="store_true", help="periodic unit cell pulled along x")
    g.add_argument("--tube", action="store_true",
                   help="tube with panels between rigid caps: force-displacement and mid-section radius")
    p.add_argument("--tube-cells", nargs=2, type=int, default=(5, 4), metavar=("N", "M"),
                   help="tube cells along the axis and around (default 5 4)")
    p.add_argument("--displacement", type=float, default=20.0, metavar="MM",
                   help="tube: cap displacement the shell model is asked for (default 20)")
    p.add_argument("--reuse", action="store_true",
                   help="tube: read a finished shell run of the very same deck from --keep DIR instead of rerunning")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="stop the shell run after S seconds and compare up to where it got")
    p.add_argument("--mesh", type=float, default=None, metavar="SIZE_MM", help="shell element size (mm)")
    p.add_argument("--crease", type=float, default=None, metavar="WIDTH_MM", help="crease strip width (mm)")
    p.add_argument("--ideal-folds", action="store_true", help="shell folds as perfect hinges")
    p.add_argument("--ridge-ratio", type=float, default=None,
                   help="bar-and-hinge ridge fold stiffness ratio (default: the preset's, 0 with panels)")
    p.add_argument("--strain", type=float, default=None, help="final eps_x (default: closed form at 0.95 theta*)")
    p.add_argument("--increments", type=int, default=20, help="increments of each model (default 20)")
    p.add_argument("--mass-scale", type=float, default=1.0,
                   help="cells, *DYNAMIC shell run: densities times this (quasi-static dynamics through a snap)")
    p.add_argument("--grow-iterations", type=int, default=None, metavar="I_G",
                   help="tubes: ccx grows an increment after two of at most I_G iterations (default ccx's 4; "
                        "a larger I_G lets a tube whose increments take 5-8 iterations grow them, docs/fe.md)")
    p.add_argument("--threads", type=int, default=1, help="ccx threads (default 1)")
    p.add_argument("--procedure", choices=("auto", "static", "dynamic"), default=None,
                   help="shell run: *STATIC, *DYNAMIC (implicit, damped: through a limit point) or static with "
                        "the dynamic fallback (default: cells auto, tubes static)")
    p.add_argument("--keep", default=None, metavar="DIR", help="leave the shell model's decks and results in DIR")
    p.add_argument("--out", default="out", help="folder for the figure and the JSON table (default out)")
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import json
    from pathlib import Path

    from kiriskin import designio
    from kiriskin.cli import _specimen
    from kiriskin.compare import compare_cell, plot_cell, table_rows
    from kiriskin.fileio import atomic_open

    from kiriskin.errors import bad_value

    # the options first: a refused run creates no folder
    if args.threads < 1:
        raise bad_value("--threads", ">= 1", args.threads)
    if args.tube and args.mass_scale != 1.0:
        raise bad_value("--mass-scale", "absent for --tube (cells only)", args.mass_scale)
    if args.cell and args.grow_iterations is not None:
        raise bad_value("--grow-iterations", "absent for --cell (tubes only)", args.grow_iterations)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.tube:
        return _tube(args, out)
    rows = []
    for d in designio.load(args.design):
        keep = None if args.keep is None else Path(args.keep) / d.label()
        spec = _specimen.specimen_of(args, d, fabricated=False)
        c = compare_cell(spec, eps_end=args.strain, model=_specimen.preset_of(args, spec).model,
                         n_increments=args.increments, ridge_ratio=args.ridge_ratio,
                         shell=_shell(args), ccx=_ccx(args, keep, "auto"))
        fig = plot_cell(c, out / f"compare_{d.label()}_cell.png")
        rows += table_rows(c)
        print(f"{d.label()}: figure {fig}; " + ", ".join(f"{k} {v:.4g}" for k, v in rows[-1].items()
                                                         if k != "design"))
    with atomic_open(out / "compare_cells.json", "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=2)
    return 0


def _tube(args, out) -> int:
    import json
    from pathlib import Path

    from kiriskin import designio
    from kiriskin.cli import _specimen
    from kiriskin.compare import compare_tube, plot_tube, tube_rows
    from kiriskin.fileio import atomic_open

    rows = []
    for d in designio.load(args.design):
        keep = None if args.keep is None else Path(args.keep) / d.label()
        spec = _specimen.specimen_of(args, d, fabricated=False)
        c = compare_tube(spec, displacement=args.displacement, model=_specimen.preset_of(args, spec).model,
                         n_increments=args.increments,
                         ridge_ratio=args.ridge_ratio, shell=_shell(args), ccx=_ccx(args, keep, "static"))
        fig = plot_tube(c, out / f"compare_{d.label()}_tube.png")
        rows += tube_rows(c)
        print(f"{d.label()}: figure {fig}; " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                                         for k, v in rows[-1].items() if k != "design"))
    with atomic_open(out / "compare_tubes.json", "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=2)
    return 0


def _shell(args):
    from kiriskin.fe.pieces import CREASE_WIDTH, MESH_SIZE, Shell

    return Shell(mesh_size=args.mesh or MESH_SIZE, crease_width=args.crease or CREASE_WIDTH,
                 ideal_folds=args.ideal_folds)


def _ccx(args, keep, procedure: str):
    """The shell run's ccx options (``procedure``: the layout's default)."""
    from kiriskin.fe.runner import Ccx

    return Ccx(procedure=args.procedure or procedure, folder=keep, threads=args.threads, timeout=args.timeout,
               reuse=args.reuse, grow_iterations=args.grow_iterations,
               mass_scale=args.mass_scale)
