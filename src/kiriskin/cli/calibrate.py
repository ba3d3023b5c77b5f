"""``kiriskin calibrate DESIGN --cell|--tube [--tube-cells N M] DATA ...``: fit the bar-and-hinge model to a
tension test.

    kiriskin calibrate SN --tube trials/SN/ --fit fold_k --png fit.png --preset-out my.toml
    kiriskin calibrate SN --cell cell_trials/*.csv --json

DATA is what ``kiriskin lab tension`` reads: one folder of trials (Bluehill files, plain CSV with
displacement and force columns, ``kiriskin fe --csv`` output) or the trial files themselves. The
trials are reduced as ``lab tension`` reduces them (their loading branches on one grid, ``--step``)
and the model of the same specimen is fitted to their mean (:mod:`kiriskin.calibrate.fit`). The
line printed (or ``--json``) gives each fitted parameter with its 95 % interval from the
trial-to-trial scatter, the RMS residual (N), the model runs and the time; ``--png`` draws the data
band against the fitted curve; ``--preset-out`` writes the calibrated preset, which ``simulate``,
``buckle``, ``fe``, ``compare`` and ``friction`` take as ``--preset FILE``.
"""

from __future__ import annotations


#: Default grid steps (mm): a tube's, as ``kiriskin lab tension``; a cell's, a tenth of it (a cell's pull
#: is a few mm).
TUBE_STEP_MM: float = 0.5
CELL_STEP_MM: float = 0.05


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="fit the bar-and-hinge model (fold stiffness, a tube's compliance) to "
                                         "measured tension trials")
    p.add_argument("design", metavar="DESIGN", help="catalogue name or design file (.toml, .json)")
    p.add_argument("data", nargs="+", metavar="DATA",
                   help="a folder of tension trials or the trial files (what `kiriskin lab tension` reads)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--cell", action="store_true", help="the data are a periodic unit cell's stretch (its εx · 2Lx)")
    g.add_argument("--tube", action="store_true", help="the data are a tube's pull (cells: --tube-cells)")
    p.add_argument("--tube-cells", nargs=2, type=int, default=(5, 4), metavar=("N", "M"),
                   help="--tube: cells along the axis and around (default 5 4)")
    p.add_argument("--fit", default="fold_k", metavar="P[,P...]",
                   help="parameters to fit: fold_k (N mm/rad, three connectors per fold line, the unit of "
                        "simulate --fold-k) and, for a tube with panels, end_strip, tape_band (mm), crease_factor")
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)  # the fit's start
    p.add_argument("--preset-out", default=None, metavar="FILE.toml", help="write the calibrated preset here")
    p.add_argument("--png", default=None, metavar="FILE.png", help="figure of the data band against the fitted model")
    p.add_argument("--json", action="store_true", help="print the result as one JSON line")
    p.add_argument("--step", type=float, default=None, metavar="MM",
                   help="grid step of the trials (mm; default 0.5 for a tube, as lab tension, 0.05 for a cell)")
    p.add_argument("--increments", type=int, default=None,
                   help="nominal increments of each model run (default the simulator's 40)")
    p.add_argument("--max-runs", type=int, default=None,
                   help="cap on the model runs of the fit's iterations (default 40; the interval's and the "
                        "uncalibrated preset's runs come on top)")
    p.add_argument("--no-default", action="store_true",
                   help="do not run the uncalibrated preset for comparison (one model run fewer)")
    p.add_argument("--no-panels", action="store_true", help="a skin without stiffening panels (petg-no-panels)")
    sp = p.add_argument_group("a tube as a specimen (the fit's start; see kiriskin simulate)")
    sp.add_argument("--rigid-specimen", action="store_true", help="no specimen compliance")
    sp.add_argument("--end-strip", type=float, default=None, metavar="MM", help="elastic end strips (default 10)")
    sp.add_argument("--tape-band", type=float, default=None, metavar="MM", help="bare band at panel edges (default 1)")
    sp.add_argument("--crease-factor", type=float, default=None, metavar="F", help="perforated creases (default 0.5)")
    p.set_defaults(func=run)


def _data(paths, step_mm: float):
    from pathlib import Path

    from kiriskin.errors import DataFormatError
    from kiriskin.lab.readers import read_trace, read_trial_set
    from kiriskin.lab.tension import reduce_tension

    ps = [Path(p) for p in paths]
    if len(ps) == 1 and ps[0].is_dir():
        return reduce_tension(read_trial_set(ps[0]), step=step_mm * 1e-3)
    for p in ps:
        if p.is_dir():
            raise DataFormatError(f"{p}: give one folder of trials, or trial files only")
        if not p.is_file():
            raise DataFormatError(f"{p}: no such file")
    return reduce_tension([read_trace(p) for p in ps], step=step_mm * 1e-3)


def _specimen(args, design):
    """The specimen of the flags (``--preset FILE``: its material, size and compliance are the start)."""
    from kiriskin.cli import _specimen as S
    from kiriskin.errors import DesignError

    if not args.tube and tuple(args.tube_cells) != (5, 4):
        raise DesignError("--tube-cells applies to --tube only")
    return S.specimen_of(args, design)


def run(args) -> int:
    import math
    import sys

    from kiriskin.calibrate.fit import calibrate
    from kiriskin.cli._common import design_of, print_json_line, require_folder, step_callback, ticking_progress
    from kiriskin.errors import AnalysisError

    for opt in ("png", "preset_out"):
        if getattr(args, opt):
            require_folder(getattr(args, opt), "--" + opt.replace("_", "-"))
    if args.step is None:
        args.step = TUBE_STEP_MM if args.tube else CELL_STEP_MM
    if not (math.isfinite(args.step) and args.step > 0):
        raise AnalysisError(f"--step must satisfy step > 0 (mm), got {args.step!r}")
    from kiriskin.cli import _specimen as S

    names = tuple(x.strip() for x in args.fit.split(",") if x.strip())
    design = design_of(args)
    specimen = _specimen(args, design)
    data = _data(args.data, args.step)
    preset = S.preset_of(args, specimen)
    stepping = None
    if args.increments is not None:
        from kiriskin.sim.stepping import ANALYSIS

        stepping = ANALYSIS.with_(increments=args.increments)
    kw = {} if args.max_runs is None else {"max_runs": args.max_runs}
    with ticking_progress(args, desc=f"calibrate {design.label()}", unit=" model runs") as bar:
        tick = step_callback(bar)
        c = calibrate(specimen, data, fit=names, preset=preset, stepping=stepping, with_default=not args.no_default,
                      progress=lambda n: tick(f"{n} runs"), **kw)
    files = []
    if args.png:
        from kiriskin.calibrate.plots import plot_calibration

        files.append(plot_calibration(c, args.png, synthetic=data.synthetic))
    if args.preset_out:
        from kiriskin.sim.presetio import write_preset

        record = {"design": c.design, "layout": c.layout, "data": list(c.sources), "fit": list(c.fit),
                  "parameters": c.parameters, "rms_N": c.rms_N, "trials": int(c.data_N.shape[0])}
        if c.ci95 is not None:
            record["ci95"] = {k: list(v) for k, v in c.ci95.items()}
        files.append(write_preset(c.preset, args.preset_out, record))
    if args.json:
        d = c.to_dict()
        d["synthetic"] = bool(data.synthetic)
        d["files"] = [str(f) for f in files]
        print_json_line(d)
        return 0
    from kiriskin.calibrate.fit import PARAMETERS

    vals = []
    for k in c.fit:
        unit = PARAMETERS[k].unit
        s = f"{k} = {c.parameters[k]:.4g}{' ' + unit if unit else ''}"
        s += (f" (95 % interval {c.ci95[k][0]:.4g} – {c.ci95[k][1]:.4g}" if c.ci95 is not None else " (no interval")
        s += f"; start {c.start[k]:.4g})"
        vals.append(s)
    syn = " [SYNTHETIC data]" if data.synthetic else ""
    print(f"{c.design}, {c.layout}{syn}: {'; '.join(vals)}; RMS residual {c.rms_N:.4g} N over {len(c.grid_mm)} "
          f"points of {c.data_N.shape[0]} trial{'s' if c.data_N.shape[0] != 1 else ''}; {c.runs} model runs, "
          f"{c.seconds:.1f} s")
    for f in files:
        print(f"  wrote {f}")
    if c.at_bound:
        print(f"warning: {', '.join(c.at_bound)} at a bound of the fit: see the warnings above", file=sys.stderr)
    return 0
