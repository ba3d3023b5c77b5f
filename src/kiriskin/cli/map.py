"""``kiriskin map STUDY|FILE.toml --out FILE.nc``: run a design-map study.

``STUDY`` is a preset (``study-a`` … ``study-d``, ``lengths-4d``; see
:mod:`kiriskin.maps.presets`) or a TOML study file (:mod:`kiriskin.maps.spec`).
``--out`` ending in ``.nc`` writes NetCDF (computed through a resumable
``FILE.nc.partial.zarr`` store, removed when done); ``.zarr`` keeps the chunked store
(large sweeps; resumes if run again). ``--scheduler ADDRESS`` runs the blocks on a
Dask cluster; ``--png``/``--pdf`` draw the paper-style map.
"""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser("map", help="run a design-map study (paper Section 3.2) into NetCDF/Zarr")
    p.add_argument("study", metavar="STUDY|FILE.toml", help="preset name (study-a..study-d, lengths-4d) or TOML file")
    p.add_argument("--out", required=True, help="output FILE.nc (NetCDF) or DIR.zarr (chunked, resumable store)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://host:port)")
    p.add_argument("--workers", type=int, default=None, help="local threads without a scheduler (default: CPUs)")
    p.add_argument("--resolution", type=int, default=None, metavar="N",
                   help="points per linspace axis (or samples) instead of the study's own")
    p.add_argument("--block-points", type=int, default=None, help="points per block (memory per worker)")
    p.add_argument("--png", metavar="FILE", help="also draw the map as PNG")
    p.add_argument("--pdf", metavar="FILE", help="also draw the map as PDF")
    p.add_argument("--progress", action="store_true", help="show a progress bar even when not on a terminal")
    p.add_argument("--evaluate", metavar="EVALUATOR", default=None,
                   help="point evaluator instead of the study's own (kinematics, mechanism, friction, "
                        "friction-ensemble, crawl)")
    p.add_argument("--evaluator-option", metavar="NAME=VALUE", action="append", default=[],
                   help="option of the evaluator (repeatable), e.g. boundary=single-cell for mechanism, "
                        "medium=sand for crawl")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON line")
    p.add_argument("--wait", action="store_true", default=argparse.SUPPRESS,
                   help="if another run is writing the same --out, wait for it (default: refuse at once; "
                        "the global kiriskin --wait too)")
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.maps import presets, store

    study = presets.resolve(args.study, resolution=args.resolution)
    from kiriskin.cli._common import study_with_evaluator

    study = study_with_evaluator(study, args)
    from kiriskin.cli._common import progress_enabled

    show = True if args.progress else (False if args.quiet else (progress_enabled(args) or None))
    kw = {"scheduler": args.scheduler, "workers": args.workers, "progress": show,
          "wait": bool(getattr(args, "wait", False))}
    if args.block_points:
        kw["block_points"] = args.block_points
    out = store.run_to_file(study, args.out, **kw)
    paths = [p for p in (args.png, args.pdf) if p]
    if paths:
        from kiriskin.maps.plots import plot_map

        plot_map(store.open_map(out), path=paths)
    if args.json:
        from kiriskin.cli._common import print_json_line

        print_json_line({"study": study.name, "file": str(out), "points": study.size,
                         "dims": dict(zip(study.dims, study.shape)), "figures": paths})
        return 0
    print(f"wrote {out} ({study.size} points, dims {dict(zip(study.dims, study.shape))})")
    if paths:
        print("wrote " + ", ".join(paths))
    return 0
