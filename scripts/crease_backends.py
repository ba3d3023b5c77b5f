"""The two backends with one crease law: the periodic cells (and optionally a tube) of the shell model, whose
crease strips reproduce the first-principles law (``Shell.reproducing(PETG_CREASE_K)``), against the
bar-and-hinge model with the same law (``crease_k``), unsprung ridges (the default with panels) and every fold
sprung; and, for reference, the two backends' own defaults. Prints a Markdown table of the force ratios
shell / bar-and-hinge at common strains (the dated measurements go to docs/notes/).

    .venv/bin/python scripts/crease_backends.py [--designs SN,AP] [--mesh 2] [--crease 0.4] [--increments 20]
        [--tube N M --displacement MM]

One ccx at a time. Prints each run's wall time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _ratios(shell_obs, bar_obs, x_of):
    """Shell over bar-and-hinge force at 5 common abscissae (the shared range's 20 … 100 %), and its range."""
    xs, xb = x_of(shell_obs), x_of(bar_obs)
    hi = min(float(np.max(xs)), float(np.max(xb)))
    lo = max(float(np.min(xs)), float(np.min(xb)))
    pts = lo + (hi - lo) * np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    fs = np.interp(pts, xs, shell_obs.force)
    fb = np.interp(pts, xb, bar_obs.force)
    return pts, fs / fb, hi


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default="SN,AP")
    ap.add_argument("--mesh", type=float, default=2.0)
    ap.add_argument("--crease", type=float, default=0.4)
    ap.add_argument("--increments", type=int, default=20)
    ap.add_argument("--tube", nargs=2, type=int, default=None)
    ap.add_argument("--displacement", type=float, default=4.0)
    args = ap.parse_args()

    from kiriskin import catalogue, fe, sim
    from kiriskin.fe.pieces import Shell
    from kiriskin.sim.calibration import PANELS
    from kiriskin.specimen import Cell, Pull, Specimen, Stretch, Tube
    from kiriskin.specimen.material import PETG, PETG_CREASE_K

    base = Shell(mesh_size=args.mesh, crease_width=args.crease)
    law = base.reproducing(PETG_CREASE_K, PETG)
    print(f"shell strip {args.crease} mm: default modulus ratio {base.crease_modulus_ratio:g} "
          f"(k = {base.strip_stiffness(PETG):.4g} N/rad), reproducing ratio {law.crease_modulus_ratio:.4g} "
          f"(k = {law.strip_stiffness(PETG):.4g})", flush=True)
    rows = ["| specimen | shell strip | bar-and-hinge folds | ridges | reach "
            "| shell / bar-and-hinge force at 20, 40, 60, 80, 100 % of it |",
            "|---|---|---|---|---|---|"]
    cases = [(d, Specimen(catalogue.get(d), Cell()), None) for d in args.designs.split(",")]
    if args.tube:
        n, m = args.tube
        cases += [(f"{d} tube {n} x {m}", Specimen(catalogue.get(d), Tube(n, m)), args.displacement)
                  for d in args.designs.split(",")[:1]]
    for name, spec, disp in cases:
        loading = Pull(disp) if disp is not None else Stretch(eps_end=None)
        x_of = (lambda o: o.displacement) if disp is not None else (lambda o: o.eps_x)
        shells = {}
        for label, sh in (("crease law", law), ("default", base)):
            t = time.perf_counter()
            r = fe.run(spec, loading, shell=sh, n_increments=args.increments)
            shells[label] = r.obs
            print(f"{name}: shell ({label}) {time.perf_counter() - t:.0f} s, {len(r.obs.step)} increments, "
                  f"{'completed' if r.completed else 'stopped: ' + r.message}", flush=True)
        reach = float(np.max(x_of(shells["crease law"])))
        for folds, ridge, model in (("crease law", "unsprung", PANELS.with_(crease_k=PETG_CREASE_K)),
                                    ("crease law", "sprung", PANELS.with_(crease_k=PETG_CREASE_K, ridge_ratio=1.0)),
                                    ("MERLIN2", "unsprung", PANELS)):
            bl = Pull(reach) if disp is not None else Stretch(eps_end=reach)
            t = time.perf_counter()
            b = sim.run(spec, bl, model=model, stepping=sim.Stepping(increments=args.increments)).obs
            sh_label = "crease law" if folds == "crease law" else "default"
            pts, ratio, hi = _ratios(shells[sh_label], b, x_of)
            print(f"{name}: bar-and-hinge ({folds}, {ridge} ridges) {time.perf_counter() - t:.1f} s", flush=True)
            unit = "mm" if disp is not None else "εx"
            rows.append(f"| {name} | {sh_label} | {folds} | {ridge} | {hi:.4g} {unit} | "
                        + ", ".join(f"{v:.3g}" for v in ratio) + " |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
