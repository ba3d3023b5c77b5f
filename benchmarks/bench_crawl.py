"""Benchmark of the reduced crawl (not a test): prints times measured in this run.

* **Baseline — one strip solve**: :func:`kiriskin.friction.strip.predict_strip` of the design at
  one opening (the tube's 20 mm), the unit of work of a friction table.
* **The friction table** (:func:`kiriskin.locomotion.table.strip_table`): the strip over
  :data:`~kiriskin.locomotion.table.TABLE_OPENINGS` openings in one batched call (target: under
  30 s), and its ratio to the baseline.
* **The crawl** (:func:`kiriskin.locomotion.crawl.crawl`): 10 cycles of the reduced model on that
  table (target: under 5 s once the table exists), and the closed form's time for the same
  constant friction (the ratio says what the increments and the root finds cost).
* **The tube's strain** (``--strain tube``, :func:`kiriskin.locomotion.strain.tube_strain`): the
  bar-and-hinge run of the 5 × 4 tube to the default stroke, and the crawl on it (unless
  ``--skip-tube``).

Each time is the best of ``--repeats`` runs; the load average before and after is printed (the
machine may be shared: run it more than once). ``--design`` picks the design (default AP).
"""

from __future__ import annotations

import argparse
import os
import time


def _best(fn, repeats: int):
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None) -> None:
    from kiriskin import catalogue
    from kiriskin.friction.strip import predict_strip
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--design", default="AP")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--skip-tube", action="store_true", help="do not time --strain tube")
    args = p.parse_args(argv)
    print(f"load average before: {os.getloadavg()}")
    d = catalogue.get(args.design)
    t_strip, _ = _best(lambda: predict_strip([d]), args.repeats)
    t_table, table = _best(lambda: T.strip_table(d), args.repeats)
    t_crawl, res = _best(lambda: C.crawl(d, table, cycles=10), args.repeats)
    const = T.ConstantFriction(1e-3, 2e-3)
    t_const, res_c = _best(lambda: C.crawl(d, const, cycles=10), args.repeats)
    t_closed, ref = _best(lambda: C.closed_form(1e-3, 2e-3, res_c.stroke_mm), max(args.repeats, 1000))
    ref_eff = ref["displacement_per_cycle_mm"] / res_c.stroke_mm
    n = len(table.theta)
    print(f"design {d.label()}, stroke {res.stroke_mm:.4g} mm, {C.SECTIONS} sections, {C.INCREMENTS} increments "
          "per half-cycle")
    row = "{:<38}{:8.3f} s  {}".format
    print(row("baseline, one strip solve:", t_strip, ""))
    print(row(f"friction table, {n} openings:", t_table, f"({t_table / t_strip:.2f} x one strip solve; target < 30 s)"))
    print(row("crawl, 10 cycles on the table:", t_crawl, f"(target < 5 s); efficiency {res.efficiency:.3g}"))
    print(row("crawl, 10 cycles, constant friction:", t_const, f"({t_const / t_closed:.3g} x the closed form's "
                                                                  f"{t_closed * 1e6:.2f} µs); error against it "
                                                                  f"{abs(res_c.efficiency / ref_eff - 1):.2e}"))
    if not args.skip_tube:
        from kiriskin.locomotion.strain import tube_strain

        t_tube, ts = _best(lambda: tube_strain(d, res.stroke_mm), 1)
        t_tcrawl, rt = _best(lambda: C.crawl(d, table, res.stroke_mm, strain=ts, cycles=10), args.repeats)
        print(row("tube run for --strain tube:", t_tube, f"({t_tube / t_strip:.1f} x one strip solve)"))
        print(row("crawl, 10 cycles on the tube's strain:", t_tcrawl, f"efficiency {rt.efficiency:.3g}"))
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
