"""``kiriskin mechanism DESIGN|FILE.toml|TABLE.csv``: mechanism verdict of designs.

With ``--json`` prints one JSON object per design (one per line) with the keys
``name, verdict, local_mechanisms, m, s, m_full, s_full, boundary``: ``verdict`` is
``finite``, ``infinitesimal``, ``none`` (global mechanism of the pivots-only truss) or
``inadmissible``; ``m, s`` are the pivots-only truss's counts, ``m_full, s_full`` the
full truss's; ``boundary`` is ``periodic`` (default) or ``single-cell``. Without
``--json``: a readable report with the singular values. ``-o FILE.png`` draws the
mechanism and self-stress of the pivots-only truss (one design).

The trusses are planar (the pivots-only truss) or hold every node but the tips in the plane (the
full truss). ``--3d`` also counts the zero-energy modes of the bar-and-hinge periodic cell with
ideal folds in three dimensions (:mod:`kiriskin.sim.modes`), with the panels held planar and free
out of plane, at ``θ = 0.5 min λ``: key ``zero_energy_modes`` ``{"theta", "planar_panels",
"free_panels"}`` (``null`` for a design without a global mechanism or with ``--boundary
single-cell``).
"""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser("mechanism", help="global/local mechanisms of designs (finite / infinitesimal / none)")
    p.add_argument("design", help="catalogue name (SN, SP, AN, AP, NM, TANG, FIG4) or a .toml/.json/.csv file")
    p.add_argument("--json", action="store_true", help="one JSON object per design")
    p.add_argument("--boundary", choices=("periodic", "single-cell"), default="periodic",
                   help="the periodic cell (variable lattice) or a single cell with free edges (default periodic)")
    p.add_argument("--3d", dest="three_d", action="store_true",
                   help="also count the zero-energy modes of the ideal-fold bar-and-hinge cell in 3D, panels "
                        "held planar and free (periodic boundary)")
    p.add_argument("-o", "--output", help="mode-shape figure (first design), e.g. modes.png")
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.designio import load
    from kiriskin.mechanism.design import design_verdict

    designs = load(args.design)
    for k, d in enumerate(designs):
        v = design_verdict(d, boundary=args.boundary)
        modes = _modes_3d(d, v) if args.three_d else None
        if args.json:
            out = v.to_json()
            if args.three_d:
                out["zero_energy_modes"] = modes
            print(json.dumps(out))
        else:
            print(f"{v.name}: verdict {v.verdict} ({v.boundary} boundary)")
            if v.verdict != "inadmissible":
                la = v.pivots.linear
                print(f"  pivots-only truss: m = {v.m}, s = {v.s}, rank {la.rank.rank} of {la.n} dofs "
                      f"(relative tolerance {la.rank.rtol:g}, gap {la.rank.gap:.3g})")
                print(f"  full truss: m = {v.m_full}, s = {v.s_full}, local (pop-up) mechanisms {v.local_mechanisms}")
                print(f"  reason: {v.reason}")
                print("  smallest singular values: " + " ".join(f"{s:.3e}" for s in la.singular_values[-4:]))
            if modes is not None:
                print(f"  ideal-fold bar-and-hinge cell in 3D at theta = {modes['theta']:.4g} rad: "
                      f"{modes['planar_panels']} zero-energy mode(s) with the panels held planar, "
                      f"{modes['free_panels']} with them free out of plane")
            elif args.three_d:
                print("  ideal-fold cell in 3D: not counted (no global mechanism, or not the periodic boundary)")
        if args.output and k == 0 and v.verdict != "inadmissible":
            from kiriskin.mechanism.plots import draw_modes

            draw_modes(v.pivots.linear, args.output, title=f"{v.name}: {v.verdict}")
    return 0


def _modes_3d(design, verdict) -> dict | None:
    """The zero-energy mode counts of ``--3d`` beside the truss's ``verdict`` (None where they are not
    counted)."""
    from kiriskin.sim.modes import zero_energy_modes

    if verdict.boundary != "periodic" or verdict.verdict == "inadmissible" or not design.has_global_mechanism:
        return None
    planar = zero_energy_modes(design, planar=True)
    free = zero_energy_modes(design, planar=False)
    return {"theta": planar.theta, "planar_panels": planar.count, "free_panels": free.count}
