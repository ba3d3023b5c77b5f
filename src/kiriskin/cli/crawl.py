"""``kiriskin crawl DESIGN``: how far a robot in this skin crawls per actuator stroke (the reduced model).

::

    kiriskin crawl AP [--stroke MM] [--cycles 10] [--frequency 1] [--preload 0] [--sections 50]
                      [--basis load|gap] [--friction forward=F,backward=F] [--strain uniform|tube]
                      [--medium foam|sand] [--depth MM] [--zeta Z]
                      [--json] [--csv FILE] [--png FILE] [--gif FILE]

A linear actuator inside the tube stretches the skin by ``--stroke`` and lets it return, ``--cycles``
times; the friction of each part of the skin, forward and backward, decides where it goes
(:mod:`kiriskin.locomotion.crawl`). The friction per mm comes from the periodic strip on the foam,
tabulated over the opening once (:func:`kiriskin.locomotion.table.strip_table`; ``--basis`` the
ratio it takes, ``--preload`` a normal force added to the skin's weight), or is given constant by
``--friction forward=F,backward=F`` (N per mm of skin; forward resists the skin moving +x). With
``--medium sand`` the tube is buried with its axis at ``--depth`` in dry grains and the friction
is granular RFT's drag of the buried tube, forward and backward
(:func:`kiriskin.locomotion.table.sand_table`; docs/sand.md): the burrowing stride.
"""


from __future__ import annotations

#: Options of the sand only, (flag, dest); and of the foam's strip only (refused with --medium sand).
SAND_ONLY = (("--depth", "depth_mm"), ("--zeta", "zeta"))
FOAM_ONLY = (("--preload", "preload"), ("--basis", "basis"), ("--friction", "friction"))


def register(sub) -> None:
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    p = sub.add_parser("crawl", help="crawl of a skin driven by an actuator inside it: displacement per stroke")
    p.add_argument("design", metavar="DESIGN", help="catalogue name (SN, SP, AN, AP, ...) or design file (one design)")
    p.add_argument("--stroke", type=float, default=None, dest="stroke_mm", metavar="MM",
                   help=f"actuator stroke, mm (default {C.DEFAULT_STROKE_FRACTION:g} of the design's mechanism range "
                        f"εx* L of the {T.N_AXIAL}-cell tube; refused past the range)")
    p.add_argument("--cycles", type=int, default=C.CYCLES, help=f"extension-contraction cycles (default {C.CYCLES})")
    p.add_argument("--frequency", type=float, default=C.FREQUENCY_HZ, metavar="HZ",
                   help=f"actuator cycles per second, for the speed (default {C.FREQUENCY_HZ:g})")
    p.add_argument("--preload", type=float, default=None, metavar="N",
                   help="normal force pressing the skin on the ground besides its own weight, N, spread over its "
                        "length (default 0)")
    p.add_argument("--friction", default=None, metavar="forward=F,backward=F",
                   help="constant friction per mm of skin (N/mm) resisting forward (+x) and backward (-x) motion, "
                        "instead of the strip predictor")
    p.add_argument("--basis", choices=T.BASES, default=None,
                   help="strip: the friction coefficient per direction — load: each direction's drag over its own "
                        "normal force (Coulomb under the skin's load; µk both ways on the flat foam), gap: over the "
                        "mean normal force at the strip's held indentation (the drag test's fixed-gap anisotropy); "
                        "default load (docs/locomotion.md)")
    from kiriskin.friction import sand as S

    p.add_argument("--medium", choices=("foam", "sand"), default="foam",
                   help="the ground: foam (the strip's flat foam, the default) or sand (the tube buried with its axis "
                        "at --depth in dry grains, granular resistive force theory; docs/sand.md)")
    p.add_argument("--depth", type=float, default=None, dest="depth_mm", metavar="MM",
                   help=f"--medium sand: depth of the tube's axis below the sand's surface, mm (default "
                        f"{S.DEPTH_MM:g}; more than the opened tube's outer radius)")
    p.add_argument("--zeta", type=float, default=None, metavar="Z",
                   help=f"--medium sand: the sand's RFT scale zeta, N/cm^3 (default {S.ZETA:g})")
    p.add_argument("--sections", type=int, default=C.SECTIONS, metavar="N",
                   help=f"sections of the skin along its axis (default {C.SECTIONS})")
    p.add_argument("--strain", choices=C.STRAINS, default="uniform",
                   help="strain along the skin: uniform (every section at the tube's mean strain, the default) or "
                        "tube (from the bar-and-hinge run of the 5 x 4 tube to the stroke: seconds more)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--csv", default=None, metavar="FILE", help="rear cap, middle and front cap positions over time")
    p.add_argument("--png", default=None, metavar="FILE", help="figure of those positions (.png, .svg, .pdf)")
    p.add_argument("--gif", default=None, metavar="FILE", help="animation of the skin crawling (side view)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress")
    p.set_defaults(func=run)


def parse_friction(text: str, option: str = "--friction"):
    """``forward=F,backward=F`` (N per mm, both given, >= 0, not both 0) as a constant table; an
    error naming ``option`` otherwise.

    >>> parse_friction("forward=0.001,backward=0.003").backward
    0.003
    >>> parse_friction("forward=1")
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignError: --friction must satisfy forward=F,backward=F (N per mm of skin, both given, F >= 0, not both 0), got 'forward=1'
    """
    import math

    from kiriskin.errors import bad_value
    from kiriskin.locomotion.table import ConstantFriction

    cond = "forward=F,backward=F (N per mm of skin, both given, F >= 0, not both 0)"
    vals: dict[str, float] = {}
    for item in str(text).split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in ("forward", "backward") or key in vals:
            raise bad_value(option, cond, text)
        try:
            vals[key] = float(value)
        except ValueError:
            raise bad_value(option, cond, text) from None
        if not (math.isfinite(vals[key]) and vals[key] >= 0):
            raise bad_value(option, cond, text)
    if set(vals) != {"forward", "backward"} or vals["forward"] + vals["backward"] <= 0:
        raise bad_value(option, cond, text)
    return ConstantFriction(vals["forward"], vals["backward"],
                            assumptions=(f"friction per mm of skin given (--friction {text}), the same at every "
                                         "opening and along the skin",))


def _progress(args, label: str):
    """One line per step off a terminal, nothing with ``--quiet`` (the steps take seconds)."""
    if args.quiet:
        return lambda fraction: None
    from kiriskin.cli._common import line_progress

    return line_progress(f"kiriskin crawl {label}", step=0.5)


def _check_outputs(args) -> None:
    from pathlib import Path

    from kiriskin.cli._common import require_folder
    from kiriskin.errors import bad_value
    from kiriskin.figures import FORMATS

    for opt, value in (("--csv", args.csv), ("--png", args.png), ("--gif", args.gif)):
        if value:
            require_folder(value, opt)
    if args.png and Path(args.png).suffix.lower().lstrip(".") not in FORMATS:
        raise bad_value("--png", f"a file name ending in one of {', '.join('.' + f for f in FORMATS)}", args.png)
    if args.gif and Path(args.gif).suffix.lower() != ".gif":
        raise bad_value("--gif", "a file name ending in .gif", args.gif)


def _sand(args):
    """``--medium sand``: the bed of ``--depth``, ``--zeta`` (the foam's options refused by name);
    None for the foam (the sand's options refused by name)."""
    from kiriskin.errors import DesignError

    if args.medium != "sand":
        given = [flag for flag, dest in SAND_ONLY if getattr(args, dest) is not None]
        if given:
            raise DesignError(f"{', '.join(given)} apply to --medium sand only: add --medium sand or drop them")
        return None
    given = [flag for flag, dest in FOAM_ONLY if getattr(args, dest) is not None]
    if given:
        raise DesignError(f"{', '.join(given)} apply to the foam, not to --medium sand (the tube buried in grains): "
                          "drop them or drop --medium sand")
    from kiriskin.friction.medium import medium_from_name

    with _as_options():
        return medium_from_name("sand", **{k: getattr(args, k) for k in ("depth_mm", "zeta")
                                           if getattr(args, k) is not None})


def _as_options():
    """Errors of the sand's parameters under their options' names (``depth_mm must`` -> ``--depth must``)."""
    import contextlib
    import re

    from kiriskin.errors import DesignError

    flag = {dest: f for f, dest in SAND_ONLY}

    @contextlib.contextmanager
    def renamed():
        try:
            yield
        except DesignError as exc:
            raise type(exc)(re.sub(r"^(depth_mm|zeta) must", lambda m: flag[m[1]] + " must", str(exc))) from None

    return renamed()


def run(args) -> int:
    from kiriskin.designio import load_one
    from kiriskin.errors import DesignError, bad_value
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    _check_outputs(args)
    for opt, v in (("--cycles", args.cycles), ("--sections", args.sections)):
        if v < 1:
            raise bad_value(opt, "an integer >= 1", v)
    if not (args.frequency > 0 and args.frequency < float("inf")):
        raise bad_value("--frequency", "> 0 and finite (Hz)", args.frequency)
    if args.preload is not None and not (0 <= args.preload < float("inf")):
        raise bad_value("--preload", ">= 0 and finite (N)", args.preload)
    sand = _sand(args)
    table = None
    if args.friction is not None:
        table = parse_friction(args.friction)
        given = [flag for flag, v in (("--preload", args.preload), ("--basis", args.basis)) if v is not None]
        if given:
            raise DesignError(f"{', '.join(given)} apply to the strip's friction, not to --friction (given per mm): "
                              "drop them or drop --friction")
    design = load_one(args.design)
    T.require_mechanism(design)
    stroke = None if args.stroke_mm is None else C.check_stroke(design, args.stroke_mm, name="--stroke")
    tick = _progress(args, design.label())
    if sand is not None:
        # uniform strain: the openings the stroke reaches; the tube's strain may open a section further
        top = (T.theta_of_stroke(design, C.default_stroke_mm(design) if stroke is None else stroke)
               if args.strain == "uniform" else None)
        with _as_options():
            table = T.sand_table(design, sand, theta_top=top)
        import sys

        from kiriskin.friction.sand import predict_sand

        for w in predict_sand(design, sand, theta=float(table.theta[-1])).warnings:  # the most open: least cover
            print(f"kiriskin crawl: warning: {design.label()}: {w}", file=sys.stderr)
    elif table is None:
        table = T.strip_table(design, preload_N=args.preload or 0.0, basis=args.basis or "load")
    tick(0.5 if args.strain == "tube" else 0.9)
    strain = args.strain
    if strain == "tube":
        from kiriskin.locomotion.strain import tube_strain

        strain = tube_strain(design, C.default_stroke_mm(design) if stroke is None else stroke)
        tick(0.9)
    res = C.crawl(design, table, stroke, strain=strain, cycles=args.cycles, frequency_hz=args.frequency,
                  sections=args.sections)
    tick(1.0)
    out = res.summary(design.label(), table.medium)
    written = []
    if args.csv or args.png or args.gif:
        from kiriskin.locomotion import output as O

        if args.csv:
            written.append(O.write_csv(res, args.csv))
        if args.png:
            written.extend(O.plot_crawl(res, args.png, title=f"{design.label()} {'in' if table.medium == 'sand' else 'on'} {table.medium}"))
        if args.gif:
            written.append(O.animate_crawl(res, args.gif, title=design.label()))
    if args.json:
        from kiriskin.cli._common import print_json_line

        print_json_line(out)
        return 0
    way = "no net motion" if out["direction"] is None else f"towards {out['direction']}"
    print(f"{out['design']}, medium {out['medium']}: stroke {out['stroke_mm']:.4g} mm, {out['cycles']} cycles")
    print(f"  {out['displacement_per_cycle_mm']:.4g} mm per cycle ({way}), efficiency {out['efficiency']:.4g}, "
          f"{out['speed_mm_s']:.4g} mm/s at {args.frequency:g} Hz")
    print(f"  anchor at {out['anchor_fraction_extend']:.3f} L from the rear in extension, "
          f"{out['anchor_fraction_contract']:.3f} L in contraction")
    if args.strain == "tube":
        print(f"  strain from the tube run ({strain.seconds:.3g} s)")
    print("  assumptions:")
    for a in out["assumptions"]:
        print(f"    - {a}")
    if written:
        print("wrote " + ", ".join(str(w) for w in written))
    return 0
