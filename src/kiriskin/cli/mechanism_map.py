"""``kiriskin mechanism-map a|b``: the nested mechanism maps of paper Fig. 11.

``--boundary periodic`` (default) or ``single-cell`` chooses the truss's boundary
condition (:mod:`kiriskin.mechanism.kirigami`); ``both`` computes the two and draws them
side by side. ``--json`` prints one line
``{"study", "n", "boundary", "counts": {verdict: count}, "points": {verdict: [[p1, p2, p3, p4], ...]}}``
where ``points`` lists the grid designs of the rare verdicts (``infinitesimal``,
``undetermined``); with ``both``, ``counts`` and ``points`` are keyed by boundary.
"""

from __future__ import annotations

import json

#: verdicts whose grid points ``--json`` lists (the others are counted only)
LISTED = ("infinitesimal", "undetermined")


def register(sub) -> None:
    p = sub.add_parser("mechanism-map", help="nested 4D mechanism maps of paper Fig. 11 (a) or (b)")
    p.add_argument("study", choices=("a", "b"), help="a: hinge lengths; b: hinge angles")
    p.add_argument("-n", type=int, default=7, help="grid points per parameter (default 7)")
    p.add_argument("--boundary", choices=("periodic", "single-cell", "both"), default="periodic",
                   help="periodic cell (default), the isolated 2 x 2 cell on rollers, or both side by side")
    p.add_argument("-o", "--output", help="figure file (.png/.svg/.pdf)")
    p.add_argument("--json", action="store_true", help="print the verdict counts as JSON")
    p.set_defaults(func=run)


def _record(nm) -> tuple[dict, dict]:
    return nm.counts(), {v: nm.points(v).round(12).tolist() for v in LISTED}


def run(args) -> int:
    from kiriskin.errors import bad_value
    from kiriskin.mechanism import maps

    if args.n < 2:
        raise bad_value("-n", "an integer >= 2", args.n)
    from kiriskin.cli._common import ticking_progress

    build = maps.fig11a if args.study == "a" else maps.fig11b
    boundaries = ("periodic", "single-cell") if args.boundary == "both" else (args.boundary,)
    # batched classifications: the bar counts them (and the figure) and keeps its clock moving
    with ticking_progress(args, desc=f"Fig. 11({args.study}): {args.n ** 4} designs", unit=" steps",
                          total=len(boundaries) + (1 if args.output else 0)) as bar:
        nms = []
        for b in boundaries:
            nms.append(build(args.n, boundary=b))
            bar.update(1)
            bar.set_postfix_str(f"{b} classified", refresh=False)
        if args.output:
            if len(nms) > 1:
                maps.draw_side_by_side(nms, args.output)
            else:
                maps.draw(nms[0], args.output, markers=True)
            bar.update(1)
    if args.json:
        rec = {b: _record(nm) for b, nm in zip(boundaries, nms)}
        if len(nms) == 1:
            counts, points = rec[boundaries[0]]
        else:
            counts = {b: r[0] for b, r in rec.items()}
            points = {b: r[1] for b, r in rec.items()}
        print(json.dumps({"study": args.study, "n": args.n, "boundary": args.boundary, "counts": counts,
                          "points": points}))
        return 0
    for b, nm in zip(boundaries, nms):
        print(f"Fig. 11({args.study}), {args.n}^4 designs, {b} boundary: "
              + ", ".join(f"{k} {v}" for k, v in nm.counts().items()))
    return 0
