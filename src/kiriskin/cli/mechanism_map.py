"""``kiriskin mechanism-map a|b``: the nested mechanism maps of paper Fig. 11."""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser("mechanism-map", help="nested 4D mechanism maps of paper Fig. 11 (a) or (b)")
    p.add_argument("study", choices=("a", "b"), help="a: hinge lengths; b: hinge angles")
    p.add_argument("-n", type=int, default=7, help="grid points per parameter (default 7)")
    p.add_argument("-o", "--output", help="figure file (.png/.svg/.pdf)")
    p.add_argument("--json", action="store_true", help="print the verdict counts as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.errors import bad_value
    from kiriskin.mechanism import maps

    if args.n < 2:
        raise bad_value("-n", "an integer >= 2", args.n)
    from kiriskin.cli._common import ticking_progress

    # one batched classification: the bar counts its two steps and keeps its clock moving
    with ticking_progress(args, desc=f"Fig. 11({args.study}): {args.n ** 4} designs", unit=" steps",
                          total=2 if args.output else 1) as bar:
        nm = maps.fig11a(args.n) if args.study == "a" else maps.fig11b(args.n)
        bar.update(1)
        bar.set_postfix_str("classified", refresh=False)
        if args.output:
            maps.draw(nm, args.output)
            bar.update(1)
    counts = nm.counts()
    print(json.dumps({"study": args.study, "n": args.n, "counts": counts}) if args.json else
          f"Fig. 11({args.study}), {args.n}^4 designs: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0
