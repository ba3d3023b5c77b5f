"""``kiriskin friction DESIGN``: the paper's drag test (Section 5.2), predicted from the design.

::

    kiriskin friction AN [--open 20] [--gap MM] [--facing corner|face] [--stroke 30] [--cycles 1]
                         [--first up|down] [--no-kinetic-persists] [--rod-stiffness N_PER_MM] [--check-mirror]
                         [--mu 0.4] [--mu-kinetic 0.3] [--foam-modulus 0.25] [--foam-thickness 6]
                         [--foam linear|crushable|CURVE.csv] [--foam-plateau 0.03] [--foam-shear G]
                         [--roughness 0.15] [--correlation 1.0] [--seed 0] [--increments-per-mm 8]
                         [--subdivisions S]
                         [--csv DIR] [--sample-mm MM] [--png F] [--json]
    kiriskin friction AP --seeds 0-3 [--workers K | --scheduler ADDR] [--json] [--csv DIR]   # four foams
    kiriskin friction AN --strip [--json]          # the fast periodic-strip predictor instead
    kiriskin friction AN AP [TABLE.csv ...] --strip --ensemble N [--unknowns FILE.toml] [--seed S]
                         [--workers K] [--scheduler ADDR] [--json] [--csv FILE] [--png FILE]

The tube run writes its force–displacement trace in the lab layout (one CSV per cycle) into
``--csv DIR``, so ``kiriskin lab friction DIR`` reduces the prediction as it reduces a test;
``--sample-mm MM`` records it at a test's data interval instead of at every increment.

``--strip --ensemble N`` runs the strip for ``N`` samples of the unmeasured contact parameters
(:mod:`kiriskin.friction.ensemble`: the ranges of ``--unknowns FILE.toml`` over the defaults) and
prints each design's anisotropy distribution; there ``--seed`` is the ensemble's seed, ``--csv`` a
file (one row per sample and design) and ``--png`` its figure. A contact parameter given on the
command line (``--mu``, ``--mu-kinetic`` with ``--mu``, ``--foam-modulus``, ``--foam-thickness``,
``--foam-plateau``, ``--indentation``, ``--open``) is fixed at that value in the ensemble, over the
unknowns file.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub) -> None:
    from kiriskin.friction import params as P

    p = sub.add_parser("friction", help="predict the paper's drag test of a tube (anisotropic friction)")
    p.add_argument("design", nargs="+", metavar="DESIGN",
                   help="catalogue name (SN, SP, AN, AP, ...) or design file (a .csv table: many designs); several "
                        "may be given")
    p.add_argument("--open", type=float, default=None, dest="open_mm",
                   help=f"opening of the tube held by the rod, mm (default {P.OPEN_MM:g})")
    p.add_argument("--gap", type=float, default=None, dest="gap_mm",
                   help="distance of the foam from the tube axis, mm (default: the end caps' largest "
                        f"half-diameter + {P.GAP_CLEARANCE:g} mm, as the paper intends)")
    p.add_argument("--facing", choices=("corner", "face"), default=None,
                   help="which side of the octagonal section looks at the foam (default corner)")
    p.add_argument("--stroke", type=float, default=None, dest="stroke_mm",
                   help=f"stroke up and down, mm (default {P.STROKE_MM:g})")
    p.add_argument("--cycles", type=int, default=None, help="up-and-down cycles (default 1)")
    p.add_argument("--kinetic-persists", action=argparse.BooleanOptionalAction, default=None,
                   help="tube: a point that slipped stays on kinetic friction at the next increment of its stroke "
                        "(the default: a continuous drive); --no-kinetic-persists: every increment starts at rest "
                        "(static friction re-applies at every increment; docs/friction.md)")
    p.add_argument("--first", choices=("up", "down"), default=None,
                   help="tube: the first stroke of each cycle (default up); the mirrored design dragged down first "
                        "is the design dragged up first, reflected")
    p.add_argument("--check-mirror", action="store_true", default=None,
                   help="tube: also drag the mirrored design the other way first and check the mirror law on the "
                        "traces (twice the time; a warning when it breaks; the strip always checks)")
    p.add_argument("--rod-stiffness", type=float, default=None, metavar="N_PER_MM",
                   help="tube: the machine's compliance along the drag, N/mm (rod, load cell, crosshead): the tube "
                        "sticks and slips as a spring-held tube does (default: a rigid rod)")
    p.add_argument("--mu", type=float, default=None, help=f"static friction coefficient (default {P.MU_STATIC:g})")
    p.add_argument("--mu-kinetic", type=float, default=None,
                   help=f"kinetic friction coefficient (default {P.MU_KINETIC:g})")
    p.add_argument("--foam-modulus", type=float, default=None,
                   help=f"foam modulus, MPa (default {P.FOAM_MODULUS:g})")
    p.add_argument("--foam-thickness", type=float, default=None,
                   help=f"foam thickness, mm (default {P.FOAM_THICKNESS:g})")
    p.add_argument("--foam", default=None, metavar="{linear,crushable,CURVE.csv}",
                   help="the foam's law — linear (Winkler, the default), crushable (elastic rise, plateau, "
                        "densification that never reaches the thickness) or a CSV stress-strain curve (strain, "
                        "stress in MPa; its own initial slope replaces --foam-modulus)")
    p.add_argument("--foam-shear", type=float, default=None, metavar="G",
                   help="tube, --foam linear: the foam's shear modulus, MPa: a Pasternak layer whose shear spreads "
                        "a tip's pressure to its neighbours (default: none, the Winkler layer of independent springs)")
    p.add_argument("--foam-plateau", type=float, default=None,
                   help=f"--foam crushable: the foam's plateau (collapse) stress, MPa (default "
                        f"{P.FOAM_PLATEAU:g})")
    p.add_argument("--roughness", type=float, default=None, dest="roughness_rms",
                   help=f"RMS height of the random foam profile, mm (default {P.ROUGHNESS_RMS:g}; 0: flat)")
    p.add_argument("--correlation", type=float, default=None,
                   dest="roughness_correlation",
                   help=f"correlation length of the profile, mm (default {P.ROUGHNESS_CORRELATION:g})")
    p.add_argument("--seed", type=int, default=None,
                   help="tube: seed of the random profile (default 0); --strip --ensemble: the ensemble's seed "
                        "(default 0)")
    p.add_argument("--seeds", default=None, metavar="LIST",
                   help="tube: drag on each of these realisations of the foam (0,1,2 or 0-3; --workers, --scheduler "
                        "run them at once) and report the anisotropy's spread over them (docs/friction.md)")
    p.add_argument("--increments-per-mm", type=float, default=None,
                   help="drag increments per mm (default: 8 per correlation length of the foam, at least 8)")
    p.add_argument("--subdivisions", type=int, default=None, metavar="S",
                   help="where the foam meets the skin: 1, at the nodes; S > 1, at a lattice of S subdivisions per "
                        "edge on every facet (faces and edges meet the foam between nodes; docs/contact.md) "
                        f"(default {P.DragSetup().subdivisions})")
    p.add_argument("--strip", action="store_true",
                   help="the fast periodic-strip predictor (one cell, flat foam, steady sliding) instead of the tube")
    p.add_argument("--indentation", type=float, default=None,
                   help="strip: indentation of the tallest pop-up into the foam, mm (default 1)")
    p.add_argument("--tip-subdivisions", type=int, default=None, metavar="S",
                   help="contact points per edge of the parts of the facets the foam can reach (the tips; "
                        "docs/friction.md): the strip's only contact points (default "
                        f"{P.REACH_SUBDIVISIONS}); the tube's, on top of its facet lattice (default none)")
    p.add_argument("--ensemble", type=int, default=None, metavar="N",
                   help="--strip: run N samples of the unmeasured contact parameters (mu, mu-kinetic, foam modulus, "
                        "indentation, opening; docs/friction.md, Uncertainty); a parameter given on the command line "
                        "is fixed at its value")
    p.add_argument("--unknowns", default=None, metavar="FILE.toml",
                   help="--ensemble: ranges of the unknowns (examples/friction_unknowns.toml; keys not given keep "
                        "the defaults)")
    p.add_argument("--workers", type=int, default=None, metavar="K",
                   help="--ensemble: samples run at once on local threads (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="--ensemble: a Dask scheduler address (tcp://host:port) to run the samples on, or 'local' "
                        "for a Dask LocalCluster of --workers processes (default: --workers threads)")
    p.add_argument("--csv", default=None, metavar="PATH",
                   help="tube: write the trace, one lab CSV per cycle, into this folder; --strip --ensemble: a CSV "
                        "file, one row per sample and design")
    p.add_argument("--sample-mm", type=float, default=None, metavar="MM",
                   help="tube: the test's data interval in drive travel, mm (speed / data rate: 0.1 at 1 mm/s and "
                        "10 Hz): the trace is recorded and reduced at it, so its peaks are those a test logging at "
                        "that rate counts (default: every drag increment; docs/friction.md)")
    p.add_argument("--png", default=None,
                   help="tube: figure of both strokes with the skin at a stick and a slip; --strip --ensemble: the "
                        "anisotropy's distribution per design")
    p.add_argument("--ridge-ratio", type=float, default=None,
                   help="ridge fold stiffness over the other folds' (default 1: every fold alike; 0: unsprung "
                        "ridges, the simulator's default with panels, docs/friction.md)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    _add_medium_options(p)
    from kiriskin.cli._specimen import add_preset_argument

    add_preset_argument(p)
    p.set_defaults(func=run)


def _progress(args, name: str = "design"):
    """A bar on a terminal, one line per 10 % off it (a log file), nothing with ``--quiet``."""
    if args.quiet:
        return None, lambda: None
    if not sys.stderr.isatty():
        from kiriskin.cli._common import line_progress

        return line_progress(f"kiriskin friction {name}"), lambda: None
    try:
        from tqdm import tqdm
    except ImportError:  # the maps extra is not installed: no bar
        return None, lambda: None
    bar = tqdm(total=100, desc="friction", unit="%", file=sys.stderr, leave=False)

    def tick(fraction):
        bar.n = int(round(100 * min(max(fraction, 0.0), 1.0)))
        bar.refresh()

    return tick, bar.close


#: Options of the tube's drag only (the strip is one cell on a flat foam in steady sliding): (flag, dest).
TUBE_ONLY = (("--gap", "gap_mm"), ("--facing", "facing"), ("--stroke", "stroke_mm"), ("--cycles", "cycles"),
             ("--first", "first"), ("--kinetic-persists", "kinetic_persists"), ("--rod-stiffness", "rod_stiffness"),
             ("--check-mirror", "check_mirror"),
             ("--roughness", "roughness_rms"), ("--correlation", "roughness_correlation"), ("--seed", "seed"),
             ("--increments-per-mm", "increments_per_mm"), ("--csv", "csv"), ("--png", "png"),
             ("--foam-shear", "foam_shear"), ("--sample-mm", "sample_mm"), ("--seeds", "seeds"))
#: Options of the strip only.
STRIP_ONLY = (("--indentation", "indentation"),)
#: Tube options that the strip's ensemble takes for its own (the ensemble's seed, CSV and figure).
ENSEMBLE_TAKES = ("--seed", "--csv", "--png")
#: Options of an ensemble only: (flag, dest).
ENSEMBLE_ONLY = (("--unknowns", "unknowns"), ("--workers", "workers"), ("--scheduler", "scheduler"))


def _refuse_ineffective(args) -> None:
    """An option that has no effect on the chosen predictor is refused by name (nothing is run)."""
    from kiriskin.errors import DesignError, bad_value

    if args.ensemble is not None and not args.strip:
        raise DesignError(f"--ensemble applies to --strip only (the fast predictor, run once per sample), not to the "
                          f"tube's drag: add --strip (got --ensemble {args.ensemble})")
    if args.seeds is not None:
        clash = [flag for flag, dest in (("--seed", "seed"), ("--png", "png"), ("--unknowns", "unknowns"))
                 if getattr(args, dest) is not None] + (["--check-mirror"] if args.check_mirror else [])
        if clash:
            raise DesignError(f"{', '.join(clash)} do not go with --seeds (a drag on each of several foams): drop them "
                              f"or drop --seeds")
        if args.roughness_rms is not None and args.roughness_rms == 0:
            raise DesignError("--seeds needs a rough foam: with --roughness 0 the foam is flat and every seed is the "
                              "same drag")
    if args.ensemble is None:
        given = [flag for flag, dest in ENSEMBLE_ONLY if getattr(args, dest) is not None
                 and not (args.seeds is not None and flag in ("--workers", "--scheduler"))]
        if given:
            raise DesignError(f"{', '.join(given)} belong to an ensemble: give --strip --ensemble N (or, for "
                              f"--workers and --scheduler, the tube's --seeds) with them")
    elif args.ensemble < 1:
        raise bad_value("--ensemble", "an integer >= 1 (samples)", args.ensemble)
    elif args.mu_kinetic is not None and args.mu is None:
        raise DesignError("--mu-kinetic fixes µk in an ensemble only with --mu (the ensemble samples µk as a fraction "
                          "of µs, so that µk <= µs): give --mu too, or drop --mu-kinetic")
    if args.strip:
        given = [flag for flag, dest in TUBE_ONLY if getattr(args, dest) is not None
                 and not (args.ensemble is not None and flag in ENSEMBLE_TAKES)]
        if given:
            raise DesignError(f"{', '.join(given)} apply to the tube's drag, not to --strip (one cell on a flat foam "
                              "in steady sliding): drop them or drop --strip")
        if args.subdivisions is not None and args.subdivisions != 1:
            raise DesignError(f"--strip takes --subdivisions 1 only (node contact): its contact points are its tips "
                              f"(--tip-subdivisions), where the flat foam meets the skin, so a facet lattice of "
                              f"{args.subdivisions} would change nothing (got --subdivisions {args.subdivisions})")
        if args.subdivisions == 1 and args.tip_subdivisions is not None:
            raise DesignError("--tip-subdivisions does not apply with --subdivisions 1 (node contact has no tips): "
                              "drop one of them")
    else:
        given = [flag for flag, dest in STRIP_ONLY if getattr(args, dest) is not None]
        if given:
            raise DesignError(f"{', '.join(given)} apply to --strip only")
    if args.check_mirror and (args.roughness_rms is None or args.roughness_rms > 0):
        raise DesignError("--check-mirror needs a flat foam (--roughness 0): on a rough foam the mirrored drag would "
                          "need the foam reflected too, so the two drags are not mirror images")
    if args.foam_shear is not None and args.foam not in (None, "linear"):
        raise DesignError(f"--foam-shear applies to --foam linear only, not to --foam {args.foam} (the shear layer is "
                          "built on the linear foam): drop one of them")
    if args.foam_plateau is not None and args.foam != "crushable":
        foam = "linear" if args.foam is None else args.foam
        raise DesignError(f"--foam-plateau applies to --foam crushable only, not to --foam {foam} (a linear foam has "
                          "no plateau, a CSV curve has its own): drop it or add --foam crushable")


def run(args) -> int:
    from kiriskin.designio import load
    from kiriskin.friction.params import DragSetup

    if _is_sand(args):
        return _run_sand(args)
    _refuse_ineffective(args)
    designs = tuple(d for spec in args.design for d in load(spec))
    # every option left at None takes DragSetup's default (the contact options' None also tells an
    # ensemble to sample them)
    given = {k: getattr(args, k) for k in ("open_mm", "mu", "mu_kinetic", "foam_modulus", "foam_thickness", "gap_mm",
                                           "facing", "stroke_mm", "cycles", "first", "kinetic_persists",
                                           "roughness_rms", "roughness_correlation", "seed", "increments_per_mm",
                                           "foam", "foam_plateau", "foam_shear", "rod_stiffness", "subdivisions",
                                           "sample_mm")}
    if args.ensemble is not None:
        given.pop("seed")  # the ensemble's
    if not args.strip and args.tip_subdivisions is not None:  # the strip's tips are StripSetup's
        given["tip_subdivisions"] = args.tip_subdivisions
    setup = DragSetup(**{k: v for k, v in given.items() if v is not None})
    if args.ensemble is not None:
        return _run_ensemble(args, designs, setup)
    if len(designs) == 1:  # one design at the admissibility limit: refused before any run (a table's get NaN)
        from kiriskin.admissibility import require_panel_edges

        require_panel_edges(designs[0])
    if args.strip:  # every design of a table in the strip's batches
        return _run_strip(args, designs, setup)
    from kiriskin.friction.trace import check_reducible

    check_reducible(setup)  # before any run: strokes long enough in increments for the reduction
    if args.seeds is not None:
        return _run_realisations(args, designs, setup)
    rc = 0
    for design in designs:
        rc = max(rc, _run_one(args, design, setup))
    return rc


def _preset(args):
    """The skin's preset: :data:`~kiriskin.friction.params.SKIN_PRESET` with ``--ridge-ratio`` put in;
    with ``--preset FILE`` the file's material, size and fold calibration (``fold_k``, ``crease_k``,
    ``length_scale``: a calibrated skin, or the first-principles crease) — the drag's own modelling
    choices (every fold sprung, N5B8 panels) stay."""
    from kiriskin.cli._specimen import preset_file_of
    from kiriskin.friction.params import SKIN_PRESET

    base, file = SKIN_PRESET, preset_file_of(args)
    if file is not None:
        base = base.with_(material=file.material, L=file.L, fold_k=file.model.fold_k, crease_k=file.model.crease_k,
                          length_scale=file.model.length_scale)
    return base.overridden(ridge_ratio=args.ridge_ratio)


def _tube_specimen(args, design):
    """The dragged tube: the skin's material and size (:func:`_preset`), no fabricated compliance."""
    from kiriskin.specimen import Specimen, Tube

    p = _preset(args)
    return Specimen(design, Tube(), material=p.material, size=p.L)


def _mirror_check(args, design, setup, pred) -> dict:
    """The mirrored design dragged the other way first, against ``pred`` (friction.symmetry)."""
    import numpy as np

    from kiriskin.friction import predict
    from kiriskin.friction.symmetry import TUBE_MIRROR_TOL, tube_mirror_deviation, tube_mirror_violation
    from kiriskin.specimen import Drag

    other = setup.with_(first="down" if setup.first == "up" else "up")
    tick, close = _progress(args, design.mirrored().label() + " (mirror)")
    try:
        mirrored = predict(_tube_specimen(args, design.mirrored()), Drag(other), model=_preset(args).model,
                           progress=tick)
    finally:
        close()
    dev = tube_mirror_deviation(pred, mirrored)
    return {"deviation": dev if np.isfinite(dev) else None, "tolerance": TUBE_MIRROR_TOL,
            "holds": bool(dev <= TUBE_MIRROR_TOL), "warning": tube_mirror_violation(pred, mirrored)}


def _run_one(args, design, setup) -> int:
    from kiriskin.friction import predict
    from kiriskin.friction.trace import reduce_prediction, summary
    from kiriskin.specimen import Drag

    tick, close = _progress(args, design.label())
    try:
        pred = predict(_tube_specimen(args, design), Drag(setup), model=_preset(args).model, progress=tick)
    finally:
        close()
    reduced = reduce_prediction(pred, args.csv)
    out = summary(pred, reduced)
    if args.check_mirror:
        out["mirror_check"] = _mirror_check(args, design, setup, pred)
        if out["mirror_check"]["warning"]:
            out["warnings"].append(out["mirror_check"]["warning"])
    for w in out["warnings"]:
        print(f"kiriskin friction: warning: {out['design']}: {w}", file=sys.stderr)
    if args.png:
        from kiriskin.friction.plots import plot_prediction

        plot_prediction(pred, args.png)
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"{out['design']}: foam at {out['gap_mm']:.2f} mm from the axis, tube opened {out['open_mm']:.2f} mm"
          + ("" if pred.opened else " (could not open further)"))
    print(f"  up   mean {out['up_mean_N']:.4g} N, slip events {out['slip_events_up']}")
    print(f"  down mean {out['down_mean_N']:.4g} N, slip events {out['slip_events_down']}")
    print(f"  anisotropy |down|/|up| = {out['anisotropy']:.4g}; mean normal force {out['normal_N_mean']:.4g} N")
    if setup.sample_mm is not None:
        print(f"  trace sampled every {setup.sample_mm:g} mm of travel: peaks up {out['peaks_up']}, "
              f"down {out['peaks_down']}")
    for k, v in out["touch_share"].items():
        print(f"  {k}: normal force on " + ", ".join(f"{n} {s:.0%}" for n, s in v.items()))
    if args.check_mirror:
        m = out["mirror_check"]
        print(f"  mirror law: {'holds' if m['holds'] else 'BROKEN'} (rod forces of the mirrored drag differ by "
              f"{m['deviation'] if m['deviation'] is not None else 'inf'} of the largest; tolerance {m['tolerance']:g})")
    if out["latched"]:
        print(f"  {out['latched']} contact point(s) had no quasi-static state and were latched onto kinetic "
              "friction (docs/contact.md: the latch)")
    if pred.message:
        print(f"  note: {pred.message}")
    if args.csv:
        print(f"  traces (lab layout) in {args.csv}: kiriskin lab friction {args.csv}")
    return 0


def _strip_options(args, *, ensemble: bool = False) -> dict:
    """The ``StripSetup`` keywords of the strip's own options (the ensemble samples the indentation)."""
    kw = {} if args.tip_subdivisions is None else {"reach_subdivisions": args.tip_subdivisions}
    if args.indentation is not None and not ensemble:
        kw["indentation_mm"] = args.indentation
    return kw


def _run_realisations(args, designs, setup) -> int:
    """``--seeds``: each design's drag on each realisation of the foam (friction.realisations)."""
    from kiriskin.friction.realisations import parse_seeds, predict_realisations, table

    seeds = parse_seeds(args.seeds)
    for design in designs:
        tick, close = _progress(args, f"{design.label()} ({len(seeds)} foams)")
        try:
            r = predict_realisations(_tube_specimen(args, design), setup, seeds, model=_preset(args).model,
                                     workers=args.workers or 1, scheduler=args.scheduler, csv=args.csv,
                                     progress=None if tick is None else (lambda k: tick(k / len(seeds))))
        finally:
            close()
        for s, why in r.stopped.items():
            print(f"kiriskin friction: warning: {r.design}: the drag on foam {s} did not complete: {why}",
                  file=sys.stderr)
        print(json.dumps(r.to_dict()) if args.json else table(r))
    return 0


def _run_strip(args, designs, setup) -> int:
    from kiriskin.friction.strip import StripSetup, predict_strip

    kw = _strip_options(args)
    r = predict_strip(designs, StripSetup(drag=setup, **kw), preset=_preset(args))
    for w in r.warnings:
        print(f"kiriskin friction: warning: the mirror law is broken: {w}", file=sys.stderr)
    for d in r.to_dicts():
        if d["anisotropy"] is not None and not d["steady"]:
            print(f"kiriskin friction: warning: {d['design']}: the strip did not reach steady sliding (its force "
                  "still changed at the end of a slide, or a contact node stuck)", file=sys.stderr)
        if args.json:
            print(json.dumps(d))
        elif d["anisotropy"] is None:
            print(f"{d['design']}: no prediction (no global mechanism, no opening, or at the admissibility limit)")
        else:
            print(f"{d['design']} (periodic strip, θ = {d['theta']:.4f} rad): up {d['up_N']:.4g} N, down "
                  f"{d['down_N']:.4g} N per cell, anisotropy {d['anisotropy']:.4g}, normal {d['normal_N']:.4g} N")
            for way in ("up", "down"):
                sh = d[f"share_{way}"]
                print(f"  {way:<4} friction carried by " + ", ".join(
                    f"{'panels' if k == 'panels' else 'type ' + k} {v:.0%}" for k, v in sh.items() if v))
    return 0


def _unknowns(args):
    """The ensemble's ranges: the defaults, then ``--unknowns FILE.toml``, then every contact
    parameter given on the command line, fixed at its value."""
    from kiriskin.friction import ensemble as E

    unknowns = E.Unknowns() if args.unknowns is None else E.read_unknowns(args.unknowns)
    fixed = {k: getattr(args, k) for k in ("mu", "foam_modulus", "foam_thickness", "foam_plateau", "open_mm")
             if getattr(args, k) is not None}
    if args.indentation is not None:
        fixed["indentation_mm"] = args.indentation
    if args.mu_kinetic is not None:  # with --mu (refused without it; µk <= µs checked by DragSetup)
        fixed["mu_kinetic_ratio"] = args.mu_kinetic / args.mu if args.mu > 0 else 1.0
    return unknowns.with_(**fixed)


def _run_ensemble(args, designs, setup) -> int:
    """``--strip --ensemble N``: the anisotropy's distribution per design (a table or JSON lines;
    ``--csv``/``--png`` files)."""
    from kiriskin.cli._common import print_json_line, require_folder
    from kiriskin.friction import ensemble as E
    from kiriskin.friction.strip import StripSetup

    from kiriskin.figures import FORMATS

    for opt, value in (("--csv", args.csv), ("--png", args.png)):
        if value:
            require_folder(value, opt)
    if args.png and Path(args.png).suffix.lower().lstrip(".") not in FORMATS:  # before the run, not after it
        from kiriskin.errors import bad_value

        raise bad_value("--png", f"a file name ending in one of {', '.join('.' + f for f in FORMATS)}", args.png)
    unknowns = _unknowns(args)
    n = int(args.ensemble)
    tick, close = _progress(args, f"ensemble of {n}")
    try:
        base = StripSetup(drag=setup, **_strip_options(args, ensemble=True))
        r = E.predict_ensemble(designs, unknowns, n, 0 if args.seed is None else args.seed, base=base,
                               preset=_preset(args), workers=1 if args.workers is None else args.workers,
                               scheduler=args.scheduler, progress=None if tick is None else (lambda k: tick(k / n)))
    finally:
        close()
    for w in r.warnings:
        print(f"kiriskin friction: warning: the mirror law is broken: {w}", file=sys.stderr)
    stats = r.stats()
    for s in stats:
        if s.valid < s.samples:
            print(f"kiriskin friction: warning: {s.design}: {s.samples - s.valid} of {s.samples} samples left out "
                  f"({s.unsteady} not steady, {s.failed} without a prediction)", file=sys.stderr)
    written = []
    if args.csv:
        written.append(E.write_csv(r, args.csv))
    if args.png:
        written.append(E.plot_ensemble(r, args.png))
    if args.json:
        for d in r.to_dicts():
            print_json_line(d)
        return 0
    print(E.table(r))
    if written:
        print("wrote " + ", ".join(str(w) for w in written))
    return 0


# ---------------------------------------------------------------- medium: foam | sand (docs/sand.md)
#: Options of the sand medium only: (flag, dest).
SAND_ONLY = (("--depth", "depth_mm"), ("--zeta", "zeta"), ("--pop-ups-only", "pop_ups_only"))
#: Options that keep their meaning with ``--medium sand``: the opening, the output, the progress.
SAND_TAKES = ("design", "open_mm", "json", "quiet", "medium", "depth_mm", "zeta", "pop_ups_only")
#: The sand's parameters under their options' names (in error messages).
SAND_FLAG = {dest: flag for flag, dest in SAND_ONLY}


def _add_medium_options(p) -> None:
    from kiriskin.friction import sand as S

    p.add_argument("--medium", choices=("foam", "sand"), default="foam",
                   help="what the skin is dragged through: foam (the paper's drag test, the default) or sand (the "
                        "tube buried with its axis at --depth, granular resistive force theory; docs/sand.md)")
    p.add_argument("--depth", type=float, default=None, dest="depth_mm",
                   help=f"--medium sand: depth of the tube's axis below the sand's surface, mm (default "
                        f"{S.DEPTH_MM:g}; more than the opened tube's outer radius)")
    p.add_argument("--zeta", type=float, default=None,
                   help=f"--medium sand: the sand's RFT scale zeta, N/cm^3 (default {S.ZETA:g})")
    p.add_argument("--pop-ups-only", action="store_true", default=None,
                   help="--medium sand: leave the panels' in-plane drag out (the least certain part of the model): "
                        "the pop-ups alone")


def _is_sand(args) -> bool:
    """``--medium sand``; the sand's own options are refused with the foam."""
    from kiriskin.errors import DesignError

    if args.medium == "sand":
        return True
    given = [flag for flag, dest in SAND_ONLY if getattr(args, dest) is not None]
    if given:
        raise DesignError(f"{', '.join(given)} apply to --medium sand only: add --medium sand or drop them")
    return False


def _run_sand(args) -> int:
    """``--medium sand``: each design's buried tube dragged up and down (:func:`~kiriskin.friction.sand.predict_sand`)."""
    import re

    from kiriskin.designio import load
    from kiriskin.errors import DesignError
    from kiriskin.friction.medium import medium_from_name
    from kiriskin.friction.params import OPEN_MM
    from kiriskin.friction.sand import predict_sand

    given = [flag for dest, (flag, default) in _options().items()
             if dest not in SAND_TAKES and getattr(args, dest, default) != default]
    if given:
        raise DesignError(f"{', '.join(given)} apply to the foam, not to --medium sand (the tube buried in grains): "
                          "drop them or drop --medium sand")
    def as_option(exc):  # the API's parameter under its option's name
        return DesignError(re.sub(r"^(depth_mm|zeta) must", lambda m: SAND_FLAG[m[1]] + " must", str(exc)))

    try:
        sand = medium_from_name("sand", **{k: getattr(args, k) for k in ("depth_mm", "zeta")
                                           if getattr(args, k) is not None})
    except DesignError as exc:
        raise as_option(exc) from None
    open_mm = OPEN_MM if args.open_mm is None else args.open_mm
    for design in (d for spec in args.design for d in load(spec)):
        try:
            r = predict_sand(design, sand, open_mm=open_mm, panels=not args.pop_ups_only)
        except DesignError as exc:
            raise as_option(exc) from None
        for w in r.warnings:
            print(f"kiriskin friction: warning: {design.label()}: {w}", file=sys.stderr)
        if args.json:
            print(json.dumps(r.to_dict()))
            continue
        print(f"{design.label()} in sand (zeta {sand.zeta:g} N/cm^3, axis {sand.depth_mm:g} mm deep, theta = "
              f"{r.theta:.4f} rad): up {r.up_N:.4g} N, down {r.down_N:.4g} N, anisotropy {r.anisotropy:.4g}")
        print(f"  vertical force (lift > 0): up {r.vertical_up_N:.4g} N, down {r.vertical_down_N:.4g} N")
        for way, sh in (("up", r.share_up), ("down", r.share_down)):
            print(f"  {way:<4} drag carried by " + ", ".join(
                f"{'panels' if k == 'panels' else 'type ' + k} {v:.0%}" for k, v in sh.items() if v))
        print("  assumptions:")
        for a in r.assumptions:
            print(f"    - {a}")
    return 0


def _options() -> dict:
    """Every ``kiriskin friction`` option: dest -> (its long flag, its default), from the parser itself
    (a ``--x/--no-x`` pair by its ``--x``)."""
    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    parser = next(iter(sub.choices.values()))
    return {a.dest: (max((o for o in a.option_strings if not o.startswith("--no-")), key=len)
                     if a.option_strings else a.dest, a.default)
            for a in parser._actions if a.dest != "help"}


# ---------------------------------------------------------------- end of medium
