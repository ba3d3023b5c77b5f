"""Refinement study of the predicted drag (not a test): the same drag at several increment densities.

For each design and each density (increments per mm of travel) it prints the mean rod force of the
second half of each stroke, the anisotropy, the slip events per mm of travel, the snaps, the energy
the increments created (:attr:`kiriskin.friction.tube.EnergyLedger.created`, 0 for a converged drag),
the wall time and the ratio of that time to the first density's (measured in the same run). With
``--sample-mm`` it adds the lab reduction's peaks up / down of the trace recorded at every increment
and at each of those data intervals (``DragSetup.sample_mm``; "-" where the interval is finer than
the density's increment).

    python benchmarks/bench_friction_refinement.py                   # 3 x 4 tubes, AP and SN, 2/4/8 per mm
    python benchmarks/bench_friction_refinement.py --n-axial 5 --designs AP --stroke 10
    python benchmarks/bench_friction_refinement.py --designs AP --densities 8,16,32 --sample-mm 0.1,0.25

The tube is opened to the paper's 8 % axial strain (2 cm over 5 cells), on the default rough foam.
The load average before and after is printed (the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def second_half_mean(p, direction: int) -> float:
    f = p.force_N[p.direction == direction]
    return float(np.mean(f[len(f) // 2:])) if len(f) else float("nan")


def peaks(p, sample_mm) -> str:
    """The reduction's peaks up / down of ``p`` recorded every ``sample_mm`` (``None``: every increment)."""
    import dataclasses

    from kiriskin.errors import KiriskinError
    from kiriskin.friction.trace import reduce_prediction

    try:
        r = reduce_prediction(dataclasses.replace(p, setup=p.setup.with_(sample_mm=sample_mm))).to_dict()
    except KiriskinError:
        return "-"
    return f"{r['peaks_up']:g} / {r['peaks_down']:g}"


def main(argv=None) -> int:
    from kiriskin import catalogue
    from kiriskin.friction.params import DragSetup
    from kiriskin.friction.tube import predict_tube

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default="AP,SN")
    ap.add_argument("--densities", default="2,4,8", help="increments per mm, comma-separated")
    ap.add_argument("--n-axial", type=int, default=3)
    ap.add_argument("--stroke", type=float, default=3.0, help="stroke, mm")
    ap.add_argument("--mu", type=float, default=None)
    ap.add_argument("--roughness", type=float, default=None)
    ap.add_argument("--sample-mm", default="", help="data intervals (mm, comma-separated) at which to count the "
                    "reduction's peaks too")
    args = ap.parse_args(argv)
    samples = [None] + [float(v) for v in args.sample_mm.split(",") if v] if args.sample_mm else []
    print(f"load average before: {os.getloadavg()}")
    kw = {k: v for k, v in (("mu", args.mu), ("roughness_rms", args.roughness)) if v is not None}
    if "mu" in kw:
        kw["mu_kinetic"] = 0.75 * kw["mu"]
    open_mm = 20.0 * args.n_axial / 5
    extra = "".join(f" peaks every {'increment' if v is None else f'{v:g} mm'} |" for v in samples)
    print("| design | per mm | up (N) | down (N) | anisotropy | slip events / mm | snaps | energy created | time (s) "
          "| time ratio |" + extra)
    print("|---|---|---|---|---|---|---|---|---|---|" + "---|" * len(samples))
    for name in args.designs.split(","):
        t0 = None
        for dens in (float(v) for v in args.densities.split(",")):
            setup = DragSetup(open_mm=open_mm, stroke_mm=args.stroke, increments_per_mm=dens, **kw)
            t = time.perf_counter()
            p = predict_tube(catalogue.get(name), setup, n_axial=args.n_axial)
            dt = time.perf_counter() - t
            t0 = dt if t0 is None else t0
            up, down = second_half_mean(p, 1), second_half_mean(p, -1)
            events = sum(len(v) for v in p.slip_events.values()) / (2 * args.stroke)
            note = "" if not p.message else f" (stopped: {p.message[:60]})"
            print(f"| {name} | {dens:g} | {up:.4g} | {down:.4g} | {abs(down) / abs(up):.4g} | {events:.3g} | "
                  f"{len(p.jumps)} | {p.energy.created:.3g} | {dt:.1f} | {dt / t0:.2f} |"
                  + "".join(f" {peaks(p, v)} |" for v in samples) + note, flush=True)
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
