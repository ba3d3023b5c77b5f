"""Benchmark of the foam with shear (not a test): prints times measured in this run.

* **Baseline — the Winkler layer**: a tube drag (:func:`kiriskin.friction.tube.predict_tube`) on the
  default linear foam.
* **The Pasternak layer** (``DragSetup(foam_shear=G)``): the same drag with the shear layer, whose
  points' forces are one complementarity problem per evaluation; its time as a ratio of the
  baseline's, with the mean normal force, the anisotropy and the hinge types' shares of the foam's
  normal force of both.

Defaults: the suite's short drag (the 3 × 4 AN tube opened 12 mm, flat foam, 3 mm strokes at 2
increments per mm; ``--design``, ``--n-axial``, ``--stroke``, ``--per-mm``, ``--roughness``), ``G`` 0.094
MPa (``--shear``: Gibson & Ashby's ``3E/8`` of an open-cell foam). Each drag is run ``--repeats``
times, alternately; the best time of each is quoted. The load average before and after is printed.
"""

from __future__ import annotations

import argparse
import os
import time


from kiriskin import catalogue


def _run(design, setup, n_axial):
    from kiriskin.friction.tube import predict_tube

    t = time.perf_counter()
    p = predict_tube(design, setup, n_axial=n_axial)
    return time.perf_counter() - t, p


def _describe(p) -> str:
    from kiriskin.friction.trace import reduce_prediction, summary

    s = summary(p, reduce_prediction(p))
    share = {k: " ".join(f"{x:.3f}" for x in v) for k, v in p.touch_share.items()}
    return (f"normal {s['normal_N_mean']:.3f} N, up {s['up_mean_N']:.3f} N, down {s['down_mean_N']:.3f} N, "
            f"anisotropy {s['anisotropy']:.3f}; shares panels/1/2/3/4 up {share.get('up')}, "
            f"down {share.get('down')}; message {p.message!r}")


def main(argv=None) -> int:
    from kiriskin.friction.params import DragSetup

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="AN")
    ap.add_argument("--n-axial", type=int, default=3)
    ap.add_argument("--open", type=float, default=12.0)
    ap.add_argument("--stroke", type=float, default=3.0)
    ap.add_argument("--per-mm", type=float, default=2.0)
    ap.add_argument("--roughness", type=float, default=0.0)
    ap.add_argument("--shear", type=float, default=0.094)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    design = catalogue.get(args.design)
    base = DragSetup(open_mm=args.open, stroke_mm=args.stroke, increments_per_mm=args.per_mm,
                     roughness_rms=args.roughness)
    setups = {"winkler": base, "pasternak": base.with_(foam_shear=args.shear)}
    print(f"load before: {os.getloadavg()[0]:.2f}")
    times = {k: [] for k in setups}
    last = {}
    for _ in range(args.repeats):
        for k, s in setups.items():
            dt, last[k] = _run(design, s, args.n_axial)
            times[k].append(dt)
    for k in setups:
        print(f"{k:10s} best {min(times[k]):7.2f} s of {args.repeats}: {_describe(last[k])}")
    print(f"pasternak / winkler time: {min(times['pasternak']) / min(times['winkler']):.2f}")
    print(f"foam spread ℓ = {setups['pasternak'].foundation().spread:.3f} mm")
    print(f"load after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
