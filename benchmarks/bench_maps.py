"""Benchmark of the design maps, end to end (evaluation + admissibility + Zarr store).

Runs study (a)'s kinematic map on an N×N grid into a Zarr store:

1. serial (``workers=1``),
2. local threads (``workers=2``, the default on this machine),
3. a ``dask.distributed.LocalCluster`` of 2 single-thread worker processes
   (:func:`kiriskin.maps.store.local_cluster`: no ``MALLOC_TRIM_THRESHOLD_`` in the workers),

and reports points/s and the ratios. Then, on the same cluster, the ``"mechanism"``
evaluator (:mod:`kiriskin.maps.mechanism_eval`) on the paper's Fig. 11(a) sweep
(``w = 0``, ``λ = π/4``, ``ℓ̄1..ℓ̄4`` each over 0.1–0.4, M⁴ points, blocks of at most
``--mech-block`` points) serial, with 2 threads and on the 2 Dask workers, repeated
``--mech-repeat`` times interleaved (the machine is shared: best of the runs and every
run are printed, with the load average), with the ratios to serial. Last a ``--big`` kinematic sweep (default 10⁸ points, 10000×10000)
in a fresh subprocess to measure its peak resident memory
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``) and throughput.

    python benchmarks/bench_maps.py [--n 3000] [--mech-n 9] [--mech-block 256] [--mech-repeat 3]
                                    [--big 100000000] [--dir /tmp/kiriskin-bench]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 2e6


def _mechanism_study(num: int):
    """Paper Fig. 11(a) as a map study: l1, l2, l3, l4 each over 0.1-0.4, w = 0, lam = pi/4."""
    import math

    from kiriskin.design import Design
    from kiriskin.maps.spec import Axis, Study

    base = Design("asymmetric", 0.0, 0.0, (0.3,) * 4, (math.pi / 4,) * 4)
    return Study("fig11a-mechanism", base, tuple(Axis.linspace(f"l{i}", 0.1, 0.4, num) for i in range(1, 5)),
                 evaluator="mechanism")


def _timed(study, path, **kw):
    from kiriskin.maps import store

    shutil.rmtree(path, ignore_errors=True)
    t = time.perf_counter()
    store.run(study, path, progress=False, **kw)
    return time.perf_counter() - t


def _big(num: int, path: str, workers: int) -> None:
    import resource

    from kiriskin.maps import presets, store

    study = presets.get("study-a", num=num)
    t = time.perf_counter()
    store.run(study, path, workers=workers, progress=False)
    dt = time.perf_counter() - t
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    disk = sum(p.stat().st_size for p in Path(path).rglob("*") if p.is_file())
    print(json.dumps({"points": study.size, "seconds": dt, "points_per_s": study.size / dt,
                      "peak_rss_bytes": rss, "store_bytes": disk}))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3000, help="grid points per axis for the comparison (N×N)")
    ap.add_argument("--mech-n", type=int, default=9, help="points per axis of the 4D mechanism map (0: skip)")
    ap.add_argument("--mech-block", type=int, default=256, help="block points of the mechanism map")
    ap.add_argument("--mech-repeat", type=int, default=3, help="interleaved repeats of the mechanism timings")
    ap.add_argument("--big", type=int, default=100_000_000, help="points of the memory sweep (0: skip)")
    ap.add_argument("--dir", default=None, help="scratch directory for the stores")
    ap.add_argument("--_big_child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._big_child:
        _big(int(args._big_child[0]), args._big_child[1], int(args._big_child[2]))
        return 0

    from dask.distributed import Client

    from kiriskin.maps import presets
    from kiriskin.maps.store import local_cluster

    scratch = Path(args.dir or tempfile.mkdtemp(prefix="kiriskin-bench-"))
    scratch.mkdir(parents=True, exist_ok=True)
    study = presets.get("study-a", num=args.n)
    n = study.size
    _timed(presets.get("study-a", num=50), scratch / "warm.zarr", workers=1)  # imports, caches
    rows = {}
    rows["serial (workers=1)"] = n / _timed(study, scratch / "s.zarr", workers=1)
    rows["threads (workers=2)"] = n / _timed(study, scratch / "t.zarr", workers=2)
    mech = _mechanism_study(args.mech_n) if args.mech_n else None
    mrows: dict[str, list[float]] = {"serial (workers=1)": [], "threads (workers=2)": [],
                                     "dask LocalCluster (2 workers)": []}
    mkw = {"block_points": args.mech_block}
    with local_cluster(2, dashboard_address=None) as cluster, Client(cluster) as client:
        _timed(presets.get("study-a", num=50), scratch / "warm2.zarr", scheduler=client)
        rows["dask LocalCluster (2 workers)"] = n / _timed(study, scratch / "d.zarr", scheduler=client)
        if mech is not None:
            # warm-up here and on both workers (imports of the mechanism package, truss templates)
            _timed(_mechanism_study(3), scratch / "mwarm.zarr", workers=1, **mkw)
            _timed(_mechanism_study(3), scratch / "mwarm2.zarr", scheduler=client, block_points=9)
            load0 = os.getloadavg()[0]
            # interleaved repeats: a job that starts on the shared machine mid-run hits every mode
            for _ in range(args.mech_repeat):
                mrows["serial (workers=1)"].append(
                    mech.size / _timed(mech, scratch / "ms.zarr", workers=1, **mkw))
                mrows["threads (workers=2)"].append(
                    mech.size / _timed(mech, scratch / "mt.zarr", workers=2, **mkw))
                mrows["dask LocalCluster (2 workers)"].append(
                    mech.size / _timed(mech, scratch / "md.zarr", scheduler=client, **mkw))
            load1 = os.getloadavg()[0]
    base = rows["serial (workers=1)"]
    print(f"kinematic map, study (a) {args.n}x{args.n} = {n:.3g} points, end to end into Zarr "
          f"(target {TARGET:.0e} points/s)")
    for k, v in rows.items():
        print(f"  {k:<32} {v / 1e6:6.2f} M points/s   x{v / base:4.2f} vs serial   "
              f"{'meets' if v >= TARGET else 'below'} target")
    if mech is not None:
        best = {k: max(v) for k, v in mrows.items()}
        mbase = best["serial (workers=1)"]
        nblocks = len(mech.blocks(args.mech_block))
        print(f"mechanism map, Fig. 11(a) {args.mech_n}^4 = {mech.size} points, {nblocks} blocks of <= "
              f"{args.mech_block} points, end to end into Zarr; best of {args.mech_repeat} interleaved runs "
              f"(1-min load average {load0:.2f} -> {load1:.2f})")
        for k, v in best.items():
            runs = ", ".join(f"{x:.0f}" for x in mrows[k])
            print(f"  {k:<32} {v:8.0f} points/s   x{v / mbase:4.2f} vs serial   (runs: {runs})")
        print(f"  ratio dask (2 workers) / serial: {best['dask LocalCluster (2 workers)'] / mbase:.2f} (best), "
              + ", ".join(f"{d / s:.2f}" for s, d in zip(mrows["serial (workers=1)"],
                                                           mrows["dask LocalCluster (2 workers)"]))
              + " (run by run)")
    if args.big:
        num = int(round(math.sqrt(args.big)))
        path = scratch / "big.zarr"
        shutil.rmtree(path, ignore_errors=True)
        out = subprocess.run([sys.executable, __file__, "--_big_child", str(num), str(path), "2"],
                             check=True, capture_output=True, text=True).stdout
        r = json.loads(out.strip().splitlines()[-1])
        print(f"big sweep {num}x{num} = {r['points']:.3g} points, workers=2: {r['seconds']:.1f} s, "
              f"{r['points_per_s'] / 1e6:.2f} M points/s, peak RSS {r['peak_rss_bytes'] / 2**30:.2f} GiB, "
              f"store {r['store_bytes'] / 2**30:.2f} GiB on disk")
        shutil.rmtree(path, ignore_errors=True)
    if not args.dir:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
