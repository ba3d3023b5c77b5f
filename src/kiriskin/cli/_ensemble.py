"""``kiriskin simulate DESIGN --tube --ensemble N --seed S [--scheduler ADDR] [--workers K]
[--imperfection MM --correlation MM]``: an ensemble of randomly imperfect tubes
(:mod:`kiriskin.sim.ensemble`), run on the design maps' executor.

Per run the hinges popped down (towards the tube's centre), up and neither, and the force at
the end; per design the distribution (a table, ``--json`` one line per design,
``--csv`` one row per run, ``--summary FILE.json``, ``--histogram FILE.png``). Without
``--ensemble``, ``--imperfection``/``--correlation`` put one field (seed ``--seed``) on a
single run (:func:`field_of`).
"""

from __future__ import annotations


def add_arguments(p) -> None:
    """The ensemble's flags of ``kiriskin simulate``."""
    from kiriskin.sim.ensemble import DEFAULT_AMPLITUDE, DEFAULT_CORRELATION
    from kiriskin.sim.measure import POP_THRESHOLD

    e = p.add_argument_group("random imperfections and ensembles (tubes; docs/simulator.md, Ensembles)")
    e.add_argument("--ensemble", type=int, default=None, metavar="N",
                   help="tube: run N tubes, each with its own random imperfection (seeded by --seed)")
    e.add_argument("--seed", type=int, default=None, metavar="S",
                   help="seed of the ensemble (default 0), or of the one field of a single run")
    e.add_argument("--imperfection", type=float, default=None, metavar="MM",
                   help=f"rms normal displacement of the random imperfection, mm (ensembles: default "
                        f"{DEFAULT_AMPLITUDE:g}; single runs: none unless given)")
    e.add_argument("--correlation", type=float, default=None, metavar="MM",
                   help=f"correlation length of the random imperfection, mm (default {DEFAULT_CORRELATION:g})")
    e.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="ensemble: a Dask scheduler address (tcp://host:port), or 'local' for a Dask LocalCluster "
                        "of --workers processes (default: --workers threads)")
    e.add_argument("--workers", type=int, default=None, metavar="K",
                   help="ensemble: local threads (or LocalCluster processes); default the CPU count")
    e.add_argument("--pop-threshold", type=float, default=POP_THRESHOLD, metavar="FRACTION",
                   help=f"a hinge is up or down once its tip is this fraction of its length off its base "
                        f"(default {POP_THRESHOLD:g})")
    e.add_argument("--summary", default=None, metavar="FILE.json", help="ensemble: write runs and distributions")
    e.add_argument("--histogram", default=None, metavar="FILE",
                   help="ensemble: draw the pop-down histogram per design (.png, .pdf, .svg)")


def field_of(args):
    """The random field of a single (non-ensemble) run, ``None`` without ``--imperfection``."""
    from kiriskin.errors import DesignError
    from kiriskin.sim.ensemble import DEFAULT_CORRELATION
    from kiriskin.sim.imperfection import RandomField

    if args.imperfection is None:
        for flag, value in (("--correlation", args.correlation), ("--seed", args.seed)):
            if value is not None:
                raise DesignError(f"{flag} belongs to a random imperfection: give --imperfection MM "
                                  "(or --ensemble N) with it")
        return None
    if not args.tube and not args.sheet:
        raise DesignError("--imperfection (a random field) applies to --tube and --sheet runs")
    corr = DEFAULT_CORRELATION if args.correlation is None else args.correlation
    return RandomField(amplitude=args.imperfection, correlation=corr, seed=0 if args.seed is None else args.seed)


def check(args) -> None:
    """Refuse the ensemble flags where they mean nothing."""
    from kiriskin.errors import DesignError

    if args.ensemble is None:
        for flag, value in (("--scheduler", args.scheduler), ("--workers", args.workers),
                            ("--summary", args.summary), ("--histogram", args.histogram)):
            if value is not None:
                raise DesignError(f"{flag} belongs to an ensemble: give --ensemble N with it")
        return
    if not args.tube:
        raise DesignError(f"--ensemble runs tubes: give --tube with it (got --ensemble {args.ensemble})")
    if args.netcdf or args.vtk or args.arc_length:
        raise DesignError("--ensemble writes --csv/--summary/--histogram; --netcdf, --vtk and --arc-length "
                          "belong to single runs")


def run(args, designs, preset) -> int:
    """Run the ensemble of every design; print the table (or JSON lines); write the files."""
    import sys

    from kiriskin.cli._common import print_json_line, progress, require_folder
    from kiriskin.sim import ensemble as E
    from kiriskin.sim import ensemble_report as R

    for opt, value in (("--csv", args.csv), ("--summary", args.summary), ("--histogram", args.histogram)):
        if value:
            require_folder(value, opt)
    results = []
    for d in designs:
        spec = E.EnsembleSpec(
            d, args.ensemble, seed=0 if args.seed is None else args.seed,
            amplitude=E.DEFAULT_AMPLITUDE if args.imperfection is None else args.imperfection,
            correlation=E.DEFAULT_CORRELATION if args.correlation is None else args.correlation,
            n_axial=args.axial, n_circ=args.circ, preset=preset,
            displacement=E.DEFAULT_DISPLACEMENT if args.displacement is None else args.displacement,
            n_increments=args.increments, threshold=args.pop_threshold)
        spec = E.with_options(spec, fold_k=args.fold_k, ridge_ratio=args.ridge_ratio, ends=args.ends,
                              subdivide=args.subdivide, section=args.section,
                              snap=None if args.snap is None else bool(args.snap))
        with progress(args, desc=f"{d.label()} ensemble", unit=" runs", total=spec.n_runs) as bar:
            def on_run(r, bar=bar):
                bar.update(1)
                bar.set_postfix_str(f"run {r.run}: {r.down} down", refresh=False)

            runs = E.run_ensemble(spec, scheduler=args.scheduler, workers=args.workers, on_run=on_run)
        summary = E.summarise(spec, runs)
        results.append((spec, runs, summary))
        if args.json:
            print_json_line({"design": d.label(), "ensemble": R.spec_dict(spec), "summary": summary.as_dict(),
                             "runs": [R.run_row(r) for r in runs]})
        else:
            print(R.table(spec, runs, summary))
        stopped = sum(not r.completed for r in runs)
        if stopped:
            print(f"warning: {d.label()}: {stopped} of {len(runs)} runs stopped before {spec.displacement:g} mm; "
                  "their counts are at the displacement they reached", file=sys.stderr)
    written = []
    if args.csv:
        written.append(R.write_csv(args.csv, [(s, r) for s, r, _ in results]))
    if args.summary:
        written.append(R.write_json(args.summary, results))
    if args.histogram:
        R.plot_histograms(results, args.histogram)
        written.append(args.histogram)
    if written and not args.json:
        print("wrote " + ", ".join(str(w) for w in written))
    return 0
