"""Benchmark of the friction prediction (not a test): prints times measured in this run.

* **Baseline — the full tube**: the paper's drag test of the 5 × 4 tube with panels
  (:func:`kiriskin.friction.tube.predict_tube`, default setup: opened to 20 mm, foam at the
  caps' half-diameter + 0.5 mm, random roughness, 30 mm up and back down at the default increments,
  ``DragSetup().per_mm``),
  split into the opening and the up-and-down cycle (target: the cycle < 5 min on the 2-core box).
* **The periodic-strip predictor** (:func:`kiriskin.friction.strip.predict_strip`): designs per
  second over a batch of random admissible designs of study (d)'s family (target ≥ 20 designs/s),
  one worker and ``--workers`` processes, and the ratio of its time per design to the tube's.

* **The strip ensemble** (``--ensemble N``, :func:`kiriskin.friction.ensemble.predict_ensemble`):
  ``N`` samples of the default unknowns over the admissible designs of a 7 × 7 grid of study (d),
  timed with 1 worker, 2 threads and a Dask ``LocalCluster`` of 2 processes (its start-up
  included); samples/s of each. Only the ensemble is run then.

The load average before and after is printed (the machine may be shared: run it more than once).
``--design`` picks the tube's design (default AP), ``--designs N`` the strip batch size,
``--skip-tube`` runs the strip only (then there is no baseline ratio). ``--against REV`` times the
strip of the code at git revision ``REV`` too, in the same run (``git archive`` into a temporary
folder; each code in its own subprocesses, alternately, ``--repeats`` times): designs/s and CPU
time of both, 1 worker and ``--workers`` processes.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from kiriskin import catalogue


def _random_designs(n: int, seed: int = 0):
    """``n`` admissible designs with a global mechanism around AP (study (d)'s family: λ2, λ1 = λ3 = λ4)."""
    from kiriskin.admissibility import check

    rng = np.random.default_rng(seed)
    base = catalogue.get("AP")
    out = []
    while len(out) < n:
        l2 = float(rng.uniform(0.3, 0.85))
        l1 = float(rng.uniform(0.2, 0.6))
        d = base.with_(lam=(l1, l2, l1, l1), name="")
        if check(d).admissible:
            out.append(d)
    return out


def _strip_chunk(designs):
    from kiriskin.friction.strip import predict_strip

    return predict_strip(designs).anisotropy


_RATE = """
import sys, time, os
sys.path.insert(0, {bench!r})
from concurrent.futures import ProcessPoolExecutor
from bench_friction import _random_designs, _strip_chunk
from kiriskin.friction.strip import predict_strip
designs = _random_designs({n})
predict_strip(designs[:2])
t, c = time.perf_counter(), time.process_time()
if {workers} == 1:
    predict_strip(designs)
else:
    with ProcessPoolExecutor({workers}) as ex:
        list(ex.map(_strip_chunk, [designs[i::{workers}] for i in range({workers})]))
print(time.perf_counter() - t, time.process_time() - c)
"""


def _rate(src: str, n: int, workers: int) -> tuple[float, float]:
    """Wall and (parent) CPU seconds of the strip over ``n`` designs with the package in ``src``."""
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, PYTHONPATH=src, OMP_NUM_THREADS="1")
    code = _RATE.format(bench=str(Path(__file__).resolve().parent), n=n, workers=workers)
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    wall, cpu = map(float, out.stdout.split()[-2:])
    return wall, cpu


def _against(rev: str, n: int, workers: int, repeats: int) -> None:
    """The strip's designs/s of the code at ``rev`` and of this checkout, alternately, same run."""
    import subprocess
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "-C", str(root), "archive", rev, "src"], check=True, capture_output=True)
        subprocess.run(["tar", "-x", "-C", tmp], input=arch.stdout, check=True)
        codes = {rev: str(Path(tmp) / "src"), "this checkout": str(root / "src")}
        for w in sorted({1, workers}):
            runs = {k: [] for k in codes}
            for _ in range(repeats):
                for k, src in codes.items():
                    runs[k].append(_rate(src, n, w))
            for k, r in runs.items():
                wall = np.median([a for a, _ in r])
                who = "1 worker" if w == 1 else f"{w} processes"
                line = f"strip, {k}, {who}: {n / wall:.1f} designs/s (median wall of {repeats})"
                if w == 1:
                    line += f", CPU {n / np.median([b for _, b in r]):.1f} designs/s"
                print(line, flush=True)


def _grid_designs(study: str = "study-d", num: int = 7):
    """The admissible designs of a ``num`` × ``num`` grid of ``study`` (as the friction map evaluates it)."""
    import itertools

    from kiriskin.admissibility import check
    from kiriskin.maps import presets

    st = presets.get(study, num)
    out = []
    for values in itertools.product(*(ax.grid for ax in st.axes)):
        d = st.design_at(dict(zip((ax.name for ax in st.axes), values)))
        if check(d).admissible:
            out.append(d)
    return out, st.size


def _ensemble(n: int, workers: int) -> None:
    """Time ``n`` samples of the ensemble over study (d)'s 7 × 7 grid: 1 worker, threads, processes."""
    from kiriskin.friction.ensemble import predict_ensemble

    designs, points = _grid_designs()
    print(f"ensemble: study-d 7 x 7 grid, {len(designs)} admissible designs of {points}, {n} samples", flush=True)
    runs = [("1 worker", dict(workers=1))]
    if workers > 1:
        runs += [(f"{workers} threads", dict(workers=workers)),
                 (f"{workers} processes (Dask LocalCluster, start-up included)", dict(workers=workers,
                                                                                      scheduler="local"))]
    ref = None
    for label, kw in runs:
        t = time.perf_counter()
        r = predict_ensemble(designs, n=n, seed=0, **kw)
        wall = time.perf_counter() - t
        same = "" if ref is None else (", same samples as 1 worker" if np.array_equal(
            r.anisotropy, ref.anisotropy, equal_nan=True) else ", DIFFERENT from 1 worker")
        ref = r if ref is None else ref
        valid = int(r.valid.sum())
        print(f"ensemble, {label}: {n} samples in {wall:.1f} s = {n / wall:.2f} samples/s "
              f"({n * len(designs) / wall:.1f} design-samples/s; {valid} of {r.valid.size} valid{same}); "
              f"load average {os.getloadavg()[0]:.2f}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="AP")
    ap.add_argument("--designs", type=int, default=128)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-tube", action="store_true")
    ap.add_argument("--against", metavar="REV", help="also time the strip of the code at this git revision")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--ensemble", type=int, metavar="N", help="time N samples of the strip ensemble (only)")
    args = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()}")
    if args.ensemble:
        _ensemble(args.ensemble, args.workers)
        print(f"load average after: {os.getloadavg()}")
        return 0
    if args.against:
        _against(args.against, args.designs, args.workers, args.repeats)
        print(f"load average after: {os.getloadavg()}")
        return 0
    tube_total = None
    if not args.skip_tube:
        from kiriskin.friction.params import DragSetup
        from kiriskin.friction.trace import reduce_prediction, summary
        from kiriskin.friction.tube import predict_tube

        marks = {}

        def tick(f):
            if f >= 0.2 and "open" not in marks:
                marks["open"] = time.perf_counter()

        t0 = time.perf_counter()
        pred = predict_tube(catalogue.get(args.design), DragSetup(), progress=tick)
        t1 = time.perf_counter()
        s = summary(pred, reduce_prediction(pred))
        t_open = marks.get("open", t0) - t0
        tube_total = t1 - t0
        print(f"tube {args.design} 5 x 4 with panels: opening {t_open:.1f} s, up-and-down cycle "
              f"{t1 - marks.get('open', t0):.1f} s (target < 300 s), total {tube_total:.1f} s; "
              f"{len(pred.force_N)} drag increments, {pred.km.model.n_nodes} nodes")
        print(f"  up {s['up_mean_N']:.4g} N, down {s['down_mean_N']:.4g} N, anisotropy {s['anisotropy']:.4g}, "
              f"normal {s['normal_N_mean']:.4g} N, slip events up/down {s['slip_events_up']}/{s['slip_events_down']}")
    designs = _random_designs(args.designs)
    from kiriskin.friction.strip import predict_strip

    predict_strip(designs[:2])  # imports and first-call set-up outside the timing
    t = time.perf_counter()
    r = predict_strip(designs)
    one = time.perf_counter() - t
    ok = int(np.isfinite(r.anisotropy).sum())
    print(f"strip, 1 worker: {len(designs)} designs in {one:.1f} s = {len(designs) / one:.1f} designs/s "
          f"({ok} predicted; anisotropy {np.nanmin(r.anisotropy):.3f}..{np.nanmax(r.anisotropy):.3f})")
    if args.workers > 1:
        chunks = [designs[i::args.workers] for i in range(args.workers)]
        t = time.perf_counter()
        with ProcessPoolExecutor(args.workers) as ex:
            list(ex.map(_strip_chunk, chunks))
        many = time.perf_counter() - t
        print(f"strip, {args.workers} processes: {len(designs) / many:.1f} designs/s (target >= 20; "
              f"includes the workers' start-up)")
    if tube_total is not None:
        print(f"strip time per design / tube time per design = {one / len(designs) / tube_total:.2e} "
              f"(the tube is {tube_total / (one / len(designs)):.0f} x slower)")
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
