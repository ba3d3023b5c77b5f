"""``kiriskin optimum STUDY|FILE.toml --maximize EXPR [--subject-to EXPR ...] [--json]``.

Best point of a quantity over a study's parameter box (grid refinement around the
best cell, then SLSQP; :mod:`kiriskin.maps.optimum`). ``--json`` prints exactly
``{"params": {name: value, ...}, "value": number}`` with the study's dimension names.
"""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser("optimum", help="best point of a map quantity under constraints")
    p.add_argument("study", metavar="STUDY|FILE.toml", help="preset name or TOML study file")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--maximize", metavar="EXPR", help="expression to maximise, e.g. 'A2 - A4'")
    g.add_argument("--minimize", metavar="EXPR", help="expression to minimise")
    p.add_argument("--subject-to", metavar="EXPR", action="append", default=[],
                   help="condition, e.g. 'nu < 0' (repeatable)")
    p.add_argument("--resolution", type=int, default=None, metavar="N", help="starting grid points per axis")
    p.add_argument("--no-continuous", action="store_true", help="grid refinement only, no SLSQP polish")
    p.add_argument("--json", action="store_true", help='print {"params": {...}, "value": ...}')
    p.add_argument("--evaluate", metavar="EVALUATOR", default=None,
                   help="point evaluator instead of the study's own (kinematics, mechanism, friction, "
                        "friction-ensemble, crawl)")
    p.add_argument("--evaluator-option", metavar="NAME=VALUE", action="append", default=[],
                   help="option of the evaluator (repeatable), e.g. boundary=single-cell for mechanism, "
                        "medium=sand for crawl")
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.maps import presets
    from kiriskin.maps.optimum import optimum

    study = presets.resolve(args.study, resolution=args.resolution)
    from kiriskin.cli._common import study_with_evaluator

    study = study_with_evaluator(study, args)
    import math

    from kiriskin import limits

    limits.check("points", math.prod(study.shape), f"optimum {study.name}: the number of starting grid points")
    from kiriskin.cli._common import step_callback, ticking_progress
    from kiriskin.maps.optimum import optimum_steps

    with ticking_progress(args, desc=f"optimum {study.name}", unit=" stages",
                          total=optimum_steps(continuous=not args.no_continuous)) as bar:
        best = optimum(study, maximize=args.maximize, minimize=args.minimize, subject_to=tuple(args.subject_to),
                       continuous=not args.no_continuous, progress=step_callback(bar))
    if args.json:
        print(json.dumps(best.to_json_dict()))
        return 0
    what = f"{'max' if best.sense == 'max' else 'min'} {best.objective}"
    cons = f" subject to {', '.join(best.constraints)}" if best.constraints else ""
    print(f"{study.name}: {what}{cons} = {best.value:.6g} ({best.method}, {best.evaluations} evaluations)")
    for k, v in best.params.items():
        print(f"  {k:<6} = {v:.6g}")
    return 0
