"""Benchmark of the ``crawl`` map evaluator (not a test): prints times measured in this run.

A small crawl map, study-d at ``--resolution`` points per axis (default 9: 81 = 3⁴ points), run
through the maps' executor (:func:`kiriskin.maps.store.run`, ``--workers`` local threads):

* **Baseline, in the same run**: the ``friction`` evaluator on the same points (the periodic strip
  at the tube's one opening per design, one batched solve per block);
* the ``crawl`` evaluator on the **foam** (``basis = gap``; the load basis costs the same: the
  same strip solves, another ratio) — ten openings per design in one batched strip solve per block;
* the ``crawl`` evaluator in **sand** (default bed) — ten RFT drags of the buried tube per design.

For each: the wall time, the admissible points (the only ones that cost), the time per point, the
ratio to the baseline, and the time of the issue's 7⁴-point map (2401 points: study-d at
resolution 49) extrapolated by the time per point at the same share of admissible points on the
same number of workers. The load average before and after is printed (the machine may be shared:
run it more than once, and read the ratios rather than the seconds).
"""

from __future__ import annotations

import argparse
import os
import time

#: The issue's crawl map: 7⁴ study-d points, under 15 min on 2 workers.
ISSUE_POINTS: int = 7 ** 4
ISSUE_MINUTES: float = 15.0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=9, help="points per axis of study-d (default 9: 81 points)")
    ap.add_argument("--workers", type=int, default=2, help="local threads of the executor (default 2)")
    ap.add_argument("--skip-foam", action="store_true", help="no foam crawl map")
    ap.add_argument("--skip-sand", action="store_true", help="no sand crawl map")
    args = ap.parse_args(argv)

    import numpy as np

    from kiriskin.maps import presets, store

    base = presets.get("study-d", args.resolution)
    runs = [("friction (baseline)", "friction", {})]
    if not args.skip_foam:
        runs.append(("crawl, foam (gap)", "crawl", {"basis": "gap"}))
    if not args.skip_sand:
        runs.append(("crawl, sand", "crawl", {"medium": "sand"}))
    # imports and first-call costs out of the timing: one point of each
    tiny = presets.get("study-d", 1)
    for _, ev, opts in runs:
        store.run(presets.with_evaluator(tiny, ev, opts), workers=1, progress=False)
    print(f"study-d at resolution {args.resolution}: {base.size} points, {args.workers} worker(s)")
    print(f"load average before: {os.getloadavg()}")
    baseline = None
    for label, ev, opts in runs:
        study = presets.with_evaluator(base, ev, opts)
        t = time.perf_counter()
        ds = store.run(study, workers=args.workers, progress=False)
        wall = time.perf_counter() - t
        adm = int(np.asarray(ds["admissible"]).sum())
        var = "anisotropy" if ev == "friction" else "efficiency"
        finite = int(np.isfinite(np.asarray(ds[var])).sum())  # points with a result
        per_point = wall / base.size
        baseline = wall if baseline is None else baseline
        ratio = "" if ev == "friction" else f", {wall / baseline:.3g} x the baseline"
        print(f"{label}: {wall:.2f} s ({adm} admissible, {finite} with a finite {var}; "
              f"{1e3 * per_point:.0f} ms per point{ratio}); the {ISSUE_POINTS}-point map extrapolated: {per_point * ISSUE_POINTS / 60:.1f} min on "
              f"{args.workers} worker(s) (issue: under {ISSUE_MINUTES:g} min on 2)")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
