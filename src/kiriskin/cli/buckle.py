"""``kiriskin buckle DESIGN``: linear buckling of a periodic cell (or tube) under tension along x."""

from __future__ import annotations

from kiriskin.validate import safe_stem


def register(sub) -> None:
    p = sub.add_parser("buckle", help="linear buckling loads and modes of a cell or tube (bar-and-hinge)")
    p.add_argument("design", help="catalogue name or design file")
    p.add_argument("--tube", action="store_true", help="a tube of --axial x --circ cells instead of a cell")
    p.add_argument("--axial", type=int, default=5, help="tube: cells along the axis (default 5)")
    p.add_argument("--circ", type=int, default=4, help="tube: cells around (default 4)")
    p.add_argument("--no-panels", action="store_true",
                   help="no stiffening panels: the thin skin (plate mesh; its tube a circle)")
    p.add_argument("--fold-k", type=float, default=None, help="connector stiffness k in N mm/rad (3 per fold)")
    p.add_argument("--ridge-ratio", type=float, default=None,
                   help="ridge fold stiffness over the other folds' (default: the preset's, 0 with panels)")
    p.add_argument("--modes", type=int, default=4, help="number of modes (default 4)")
    p.add_argument("--vtk", default=None, help="folder for the mode shapes (.vtu)")
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.cli._common import designs_of, ticking_progress

    designs = designs_of(args)
    with ticking_progress(args, desc="buckle", unit=" steps", total=len(designs) * (3 if args.vtk else 2)) as bar:
        for d in designs:
            _buckle_one(args, d, bar)
    return 0


def _buckle_one(args, d, bar) -> None:
    """Build, solve and report (and write the modes of) one design; one bar step after each."""
    import numpy as np

    from kiriskin.cli import _specimen as S
    from kiriskin.sim import bc as B
    from kiriskin.sim.buckling import linear_buckling
    from kiriskin.sim.imperfection import Shape
    from kiriskin.sim.kirigami import build
    from kiriskin.sim.problem import Problem

    bar.set_postfix_str(f"{d.label()}: model", refresh=False)
    spec = S.specimen_of(args, d, fabricated=False, imperfection=0.0)  # the perfect cell or tube
    preset = S.preset_of(args, spec)
    n, m = spec.layout.counts
    km = build(d, spec.layout.kind, n, m, preset=preset, shape=Shape(spec.imperfection))
    if args.tube:
        prob = Problem.build(km.model, km.bcs + (B.NodalLoad(np.array([km.ref_nodes[1]]), "x", 1.0),))
        unit = "N (end force)"
    else:
        prob = Problem.build(km.model, km.bcs + (B.MacroLoad("xx", 1.0),))
        unit = "N (force across the cell)"
    bar.update(1)
    bar.set_postfix_str(f"{d.label()}: eigenvalues", refresh=False)
    r = linear_buckling(prob, n_modes=args.modes)
    bar.update(1)
    print(f"{d.label()}: critical loads [{unit}]:", " ".join(f"{v:.5g}" for v in r.factors))
    if args.vtk:
        from pathlib import Path

        from kiriskin.sim.vtk import write_vtu

        bar.set_postfix_str(f"{d.label()}: modes", refresh=False)
        for i, mode in enumerate(r.modes):
            u = mode[: km.model.n_dof].reshape(-1, 3)
            write_vtu(Path(args.vtk) / f"{safe_stem(d.label())}_mode{i + 1}.vtu", km.model.nodes + u * km.Lx * 0.1,
                      km.model.panels, km.model.bars, {"mode": u})
        bar.update(1)
