"""Benchmark of the sand drag (not a test): prints times measured in this run.

* **Sand**: one design's buried tube dragged up and down (:func:`kiriskin.friction.sand.predict_sand`:
  the opened 5 × 4 tube mesh and RFT over its 800 facets, both directions), best of ``--repeats``;
  and the crawl model's law :func:`~kiriskin.friction.sand.sand_drag_per_mm` over ``--thetas`` openings.
* **Baseline, in the same run**: the foam's periodic-strip predictor for the same design
  (:func:`kiriskin.friction.strip.predict_strip`, one design), best of ``--repeats``; the ratio
  sand / strip.

The load average before and after is printed (the machine may be shared: run it more than once).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from kiriskin import catalogue


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="AP")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--thetas", type=int, default=8, help="openings of the drag-per-mm table")
    ap.add_argument("--skip-strip", action="store_true", help="no baseline (then no ratio)")
    args = ap.parse_args(argv)

    from kiriskin.friction.sand import Sand, predict_sand, sand_drag_per_mm
    from kiriskin.friction.strip import predict_strip, tube_theta
    from kiriskin.friction.params import DragSetup

    design = catalogue.get(args.design)
    print(f"load average before: {os.getloadavg()}")
    predict_sand(design, Sand())  # imports and first-call costs out of the timing
    t_sand = _best(lambda: predict_sand(design, Sand()), args.repeats)
    th_max = float(tube_theta([design], DragSetup().open_mm)[0])
    thetas = np.linspace(0.2, 1.0, args.thetas) * th_max
    t_table = _best(lambda: sand_drag_per_mm(design, Sand(), thetas), max(1, args.repeats // 2))
    print(f"sand drag of {args.design} (up and down, 800 facets): {1e3 * t_sand:.1f} ms (best of {args.repeats})")
    print(f"drag per mm over {args.thetas} openings: {1e3 * t_table:.1f} ms ({1e3 * t_table / args.thetas:.1f} ms each)")
    if not args.skip_strip:
        t_strip = _best(lambda: predict_strip([design]), args.repeats)
        print(f"baseline, strip predictor of {args.design} on foam: {1e3 * t_strip:.1f} ms (best of {args.repeats})")
        print(f"ratio sand / strip: {t_sand / t_strip:.3g}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
