"""Benchmark: CalculiX shell models against the bar-and-hinge model of the same design, same run.

Periodic cell (default): SN with crease strips at the default 2 mm mesh, 20 increments, and
the bar-and-hinge ``run_cell`` of the same design (target: the shell cell under 5 minutes on
a 2-core machine). ``--tube N M``: the N x M tube with panels pulled between its caps by
``--displacement`` mm, and ``run_tube`` of the same design to the displacement the shell
tube reached (target for 5 x 4: under 30 minutes). ``--timeout`` stops a ccx run that
takes longer (what converged is kept and reported). Needs ``ccx``
(``apt-get install -y calculix-ccx``). Prints mesh sizes, node and element counts, both wall
times and their ratio.

    python benchmarks/bench_fe.py [DESIGN] [--mesh SIZE] [--crease WIDTH] [--ideal-folds]
                                  [--tube N M] [--displacement MM] [--timeout S] [--threads T]
                                  [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main(argv=None) -> int:
    from kiriskin import catalogue, fe, sim
    from kiriskin.fe.pieces import CREASE_WIDTH, MESH_SIZE
    from kiriskin.sim.stepping import ANALYSIS
    from kiriskin.specimen import Cell, Pull, Specimen, Stretch, Tube

    p = argparse.ArgumentParser()
    p.add_argument("design", nargs="?", default="SN")
    p.add_argument("--mesh", type=float, default=MESH_SIZE)
    p.add_argument("--crease", type=float, default=CREASE_WIDTH)
    p.add_argument("--increments", type=int, default=20)
    p.add_argument("--ideal-folds", action="store_true")
    p.add_argument("--tube", nargs=2, type=int, default=None, metavar=("N", "M"))
    p.add_argument("--displacement", type=float, default=20.0)
    p.add_argument("--timeout", type=float, default=None, help="seconds before a ccx run is stopped")
    p.add_argument("--threads", type=int, default=1, help="ccx threads (OMP_NUM_THREADS, CCX_NPROC_*)")
    p.add_argument("--keep", default=None, metavar="DIR", help="keep the deck and ccx's .sta/.cvg/.dat in DIR")
    p.add_argument("--grow-iterations", type=int, default=None,
                   help="tubes: ccx grows an increment after two of at most this many iterations (its I_G, default 4)")
    a = p.parse_args(argv)
    d = catalogue.get(a.design)
    shell = fe.Shell(mesh_size=a.mesh, crease_width=a.crease, ideal_folds=a.ideal_folds)
    ccx = fe.Ccx(procedure="static", folder=a.keep, threads=a.threads, timeout=a.timeout,
                 grow_iterations=a.grow_iterations if a.tube else None)
    folds = "ideal folds" if a.ideal_folds else f"crease strips {a.crease} mm"
    t0 = time.perf_counter()
    if a.tube:
        n, m = a.tube
        spec = Specimen(d, Tube(n, m))
        shell = fe.run(spec, Pull(a.displacement), shell=shell, ccx=ccx, n_increments=a.increments)
    else:
        spec = Specimen(d, Cell())
        shell = fe.run(spec, Stretch(), shell=shell, ccx=ccx, n_increments=a.increments)
    t_fe = time.perf_counter() - t0
    t0 = time.perf_counter()
    if a.tube:
        reach = float(shell.obs.displacement[-1])
        bar = sim.run(spec, Pull(reach), stepping=ANALYSIS.with_(increments=a.increments))
    else:
        reach = float(shell.obs.eps_x[-1])
        bar = sim.run(spec, Stretch(eps_end=reach), stepping=ANALYSIS.with_(increments=a.increments))
    t_bar = time.perf_counter() - t0
    mdl = shell.cell.model
    what = f"{n} x {m} tube" if a.tube else "cell"
    print(f"{a.design} {what}, {folds}, mesh {a.mesh} mm: {mdl.n_nodes} nodes, {len(mdl.elements)} S6 elements, "
          f"{len(mdl.equations)} equations")
    o = shell.obs
    reached = f"displacement {o.displacement[-1]:.4g} mm, force {o.force[-1]:.4g} N" if a.tube else \
        f"eps_x {o.eps_x[-1]:.4g}, eps_y {o.eps_y[-1]:.4g}"
    print(f"  shell (CalculiX): {t_fe:.1f} s, {len(o.step)} increments, {shell.message}; {reached}")
    b = bar.obs
    reached = f"displacement {b.displacement[-1]:.4g} mm, force {b.force[-1]:.4g} N" if a.tube else \
        f"eps_x {b.eps_x[-1]:.4g}, eps_y {b.eps_y[-1]:.4g}"
    print(f"  bar-and-hinge   : {t_bar:.2f} s, {bar.path.n} increments (to what the shell reached); {reached}")
    print(f"  ratio shell / bar-and-hinge: {t_fe / t_bar:.0f}x (same run)")
    if a.keep:
        from pathlib import Path

        for sta in sorted(Path(a.keep).glob("*.sta")):  # ccx's job summary: one row per increment attempt
            rows = [r.split() for r in sta.read_text().splitlines()[2:] if r.split()]
            its = sum(int(r[3]) for r in rows)
            failed = sum(r[2].endswith("U") for r in rows)  # an attempt that did not converge (cut back)
            print(f"  {sta.name}: {len(rows) - failed} increments, {failed} cutbacks, {its} "
                  f"iterations, {t_fe / max(its, 1):.2f} s per iteration (wall)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
