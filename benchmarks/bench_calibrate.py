"""Benchmark of ``kiriskin calibrate`` (not a test): prints times measured in this run.

Data made by the model itself (:func:`trials`: the specimen at ``1.5 ×`` its default fold
stiffness, three trials with a 3 % scale factor each and 3 % white noise), so the fit has a known
answer. For each case the **baseline** is one model run of the same specimen to the same pull,
timed in the same run; the fit's time is printed as a ratio of it (the cost in model runs).

* the SN periodic cell stretched 1.5 mm (target: the fit under 1 minute);
* the SN 5 × 4 tube with panels (the fabricated specimen) pulled ``--tube-mm`` (default 15 mm, short
  of the mechanism's lock-up near 17 mm; target: under 10 minutes), unless ``--skip-tube``.

The load average before and after is printed (the machine may be shared: run it more than once).

    .venv/bin/python benchmarks/bench_calibrate.py [--skip-tube] [--tube-mm 15]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

#: The known answer: the default fold stiffness times this.
TRUTH_FACTOR = 1.5


def trials(spec, preset, k_true: float, u_max: float, *, n: int = 3, seed: int = 7):
    from kiriskin.calibrate.fit import model_curve
    from kiriskin.lab.readers import Trace

    u, f, done, msg = model_curve(spec, preset.with_(fold_k=k_true), u_max)
    if not done:
        raise SystemExit(f"the data's model run stopped: {msg}")
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        x = np.linspace(0.0, u[-1], 300)
        F = (1 + 0.03 * rng.standard_normal()) * np.interp(x, u, f) + 0.03 * f[-1] * rng.standard_normal(x.size)
        out.append(Trace(Path(f"trial{i + 1}.csv"), "plain", x * 1e-3, F, None, {}))
    return out


def case(name: str, spec, u_max: float, step_mm: float) -> None:
    from kiriskin.calibrate.fit import calibrate, default_fold_k, model_curve
    from kiriskin.lab.tension import reduce_tension
    from kiriskin.sim.backend import preset_for

    preset = preset_for(spec)
    k0 = default_fold_k(spec, preset)
    t = time.perf_counter()
    model_curve(spec, preset, u_max)
    one = time.perf_counter() - t
    data = reduce_tension(trials(spec, preset, TRUTH_FACTOR * k0, u_max), step=step_mm * 1e-3)
    t = time.perf_counter()
    c = calibrate(spec, data)
    fit = time.perf_counter() - t
    k = c.parameters["fold_k"]
    lo, hi = c.ci95["fold_k"]
    print(f"{name}: one model run {one:.2f} s (baseline); fit {fit:.1f} s = {fit / one:.1f} x the baseline, "
          f"{c.runs} model runs; fold_k {k:.5g} (truth {TRUTH_FACTOR * k0:.5g}, {100 * (k / (TRUTH_FACTOR * k0) - 1):+.2f} %), "
          f"95 % interval [{lo:.5g}, {hi:.5g}], RMS {c.rms_N:.3g} N", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-tube", action="store_true")
    ap.add_argument("--tube-mm", type=float, default=15.0)
    args = ap.parse_args()
    from kiriskin import catalogue
    from kiriskin.specimen import Cell, Compliance, Specimen, Tube

    print(f"load average before: {os.getloadavg()}")
    case("SN cell, 1.5 mm", Specimen(catalogue.get("SN"), Cell()), 1.5, 0.05)
    if not args.skip_tube:
        case(f"SN 5 x 4 tube with panels, {args.tube_mm:g} mm",
             Specimen(catalogue.get("SN"), Tube(5, 4), compliance=Compliance()), args.tube_mm, 0.5)
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
