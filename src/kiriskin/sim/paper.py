"""The paper's eight tubes (Section 5.1, Fig. 8): SN, SP, AN, AP, each with and without panels.

:func:`run_paper_tubes` pulls each ``n_axial × n_circ`` tube (default the paper's 5 × 4) to
``displacement`` (default 2 cm) or to where the model stops (the reason is kept), writes per tube

* ``tube_<D>_<panels|no_panels>.csv`` — the increments (:mod:`kiriskin.sim.report` columns),
  streamed while the run goes on (``.partial.csv`` until it ends);
* ``tube_<D>_<...>.json`` — how the run ended (completed, message, increments, jumps, time);
* ``tube_<D>_<...>.npz`` — deformed node positions at a few displacements and the bars, for the
  snapshots;

then the table ``paper_tubes.csv`` / ``paper_tubes.json`` (reach, forces and the jaggedness of
each tube: force drops above a threshold per mm, :func:`kiriskin.sim.jaggedness.force_drops`) and
the figure ``paper_tubes_fig8.png`` (per design: force–displacement with and without panels,
mid-section radial displacement, deformed side views). A tube whose CSV and JSON exist (of the
same cells, target and increments) is not run again (resume): the figure and table are redrawn
from the files.

The increment-size criterion (``refine``): the drop counts of a thin tube depend on the increment
size (a finer stepping resolves snaps a coarse one crosses in one jump), so with ``refine`` the thin
tubes are run again at twice the increments into ``refined/`` and :func:`claim` reads the paper's
ordering at both sizes: it is ``robust_to_increment_size`` when both sizes give the same verdict and
the gap between the non-auxetic and the auxetic tubes is larger, at both, than the change halving
the increment makes to either group's mean.

``kiriskin simulate --paper-tubes --out DIR`` and ``make paper`` run it.
"""

from __future__ import annotations

import csv
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.errors import AnalysisError, bad_value, require_counts
from kiriskin.fileio import atomic_open, atomic_path
from kiriskin.sim.jaggedness import DROP_THRESHOLD, force_drops
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube

log = logging.getLogger(__name__)

#: The paper's four designs of Fig. 8 (auxetic SN, AN; non-auxetic SP, AP: the second letter is the
#: sign of the Poisson ratio, and the paper's Section 5.2 calls the tubes of Fig. 9(a), (c) auxetic).
PAPER_DESIGNS: tuple[str, ...] = ("SN", "SP", "AN", "AP")


def is_auxetic(design) -> bool:
    """Whether a design (or a catalogue name) is auxetic: its closed-form Poisson ratio at the
    maximum strain state is negative (:func:`kiriskin.kinematics.design_max_state`).

    >>> [is_auxetic(n) for n in PAPER_DESIGNS]
    [True, False, True, False]
    """
    from kiriskin import catalogue, kinematics

    d = catalogue.get(design) if isinstance(design, str) else design
    return bool(float(kinematics.design_max_state(d).nu) < 0)


#: How the thin tubes (no panels) find the end of a snap: the definite descent after 2 cuts
#: (:func:`~kiriskin.sim.analysis.run_tube`'s ``jump``, ``snap_after``), faster per mm than
#: ``run_tube``'s default on the thin tubes (measured: docs/notes/README.md). The tubes with panels do
#: not jump.
THIN_JUMP: str = "relax-definite"
THIN_SNAP_AFTER: int = 2

#: The subfolder of the thin tubes run at twice the increments (``refine``).
REFINED_DIR: str = "refined"

#: Displacements (fractions of the run's end) at which deformed snapshots are kept.
SNAPSHOTS: tuple[float, ...] = (0.0, 0.5, 1.0)


@dataclass(frozen=True)
class TubeRecord:
    """One tube of the set: its curve and how its run ended."""

    design: str
    panels: bool
    displacement: np.ndarray  # mm
    force: np.ndarray  # N
    radial_mid: np.ndarray  # mm
    meta: dict

    @property
    def name(self) -> str:
        return tube_name(self.design, self.panels)


def tube_name(design: str, panels: bool) -> str:
    """File stem of a tube: ``tube_SN_panels``, ``tube_SN_no_panels``."""
    return f"tube_{design}_{'panels' if panels else 'no_panels'}"


def _read_curve(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise AnalysisError(f"{path}: no increments")
    head, data = rows[0], np.array(rows[1:], dtype=float)
    return {k: data[:, i] for i, k in enumerate(head)}


def _snapshot_indices(disp: np.ndarray) -> list[int]:
    end = float(disp[-1])
    return sorted({int(np.argmin(np.abs(disp - f * end))) for f in SNAPSHOTS})


def run_one(design: str, panels: bool, out: Path, *, n_axial: int = 5, n_circ: int = 4,
            displacement: float = 20.0, n_increments: int = 40) -> TubeRecord:
    """Run one tube into ``out`` (CSV streamed, then its NPZ snapshots and JSON; see the module)."""
    from kiriskin import catalogue
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.calibration import PETG_NO_PANELS, PETG_SPECIMEN
    from kiriskin.specimen.observations import CsvStream

    name = tube_name(design, panels)
    stepping = Stepping(increments=n_increments)
    if not panels:
        stepping = stepping.with_(jump=THIN_JUMP, snap_after=THIN_SNAP_AFTER)
    start = time.perf_counter()
    with CsvStream(out / f"{name}.csv", "tube") as stream:
        r = run_tube(catalogue.get(design), Tube(n_axial=n_axial, n_circ=n_circ),
                     preset=PETG_SPECIMEN if panels else PETG_NO_PANELS, stepping=stepping, displacement=displacement,
                     on_increment=stream.write)
    seconds = time.perf_counter() - start
    o = r.obs
    m = r.km.model
    idx = _snapshot_indices(o.displacement)
    with atomic_path(out / f"{name}.npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, displacement=o.displacement[idx], bars=m.bars,
                                nodes=np.stack([m.nodes + r.path.u(i, m.n_nodes) for i in idx]))
    meta = dict(design=design, panels=panels, n_axial=n_axial, n_circ=n_circ, target_mm=displacement,
                n_increments=n_increments, reached_mm=float(o.displacement[-1]), completed=bool(r.path.completed),
                message=r.path.message or "", increments=int(r.path.n - 1), jumps=int(len(o.jumps)),
                iterations=int(r.path.iterations.sum()), seconds=round(seconds, 2), preset=r.km.preset.name,
                **({} if panels else dict(jump=THIN_JUMP, snap_after=THIN_SNAP_AFTER)))
    with atomic_open(out / f"{name}.json", "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=1)
    return TubeRecord(design, panels, o.displacement, o.force, o.radial_mid, meta)


def load_one(design: str, panels: bool, out: Path) -> TubeRecord | None:
    """A tube's record from its complete files in ``out``, ``None`` if they are not all there."""
    name = tube_name(design, panels)
    csv_path, meta_path = out / f"{name}.csv", out / f"{name}.json"
    if not (csv_path.exists() and meta_path.exists()):
        return None
    c = _read_curve(csv_path)
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    return TubeRecord(design, panels, c["displacement_mm"], c["force_N"], c["radial_mid_mm"], meta)


def jaggedness_table(records: list[TubeRecord], *, threshold: float = DROP_THRESHOLD) -> list[dict]:
    """One row per tube: reach, forces, drops above ``threshold`` × the running maximum, per mm."""
    rows = []
    for rec in records:
        j = force_drops(rec.displacement, rec.force, threshold=threshold)
        m = rec.meta
        rows.append(dict(tube=rec.name, design=rec.design, panels=rec.panels,
                         auxetic=is_auxetic(rec.design), reached_mm=round(m["reached_mm"], 4),
                         completed=m["completed"], stop_reason=m["message"] or "reached the target",
                         increments=m["increments"], jumps=m["jumps"], max_force_N=float(np.max(rec.force)),
                         end_force_N=float(rec.force[-1]), drops=j.count, drops_per_mm=round(j.per_mm, 4),
                         threshold=threshold, n_increments=m.get("n_increments"), seconds=m["seconds"]))
    return rows


def _group_means(rows: list[dict]) -> tuple[float | None, float | None]:
    """Mean drops per mm of the thin (no-panel) non-auxetic and auxetic tubes of ``rows``."""
    thin = [r for r in rows if not r["panels"]]
    na = [r["drops_per_mm"] for r in thin if not r["auxetic"]]
    au = [r["drops_per_mm"] for r in thin if r["auxetic"]]
    return (float(np.mean(na)) if na else None), (float(np.mean(au)) if au else None)


def claim(rows: list[dict], refined: list[dict] | None = None) -> dict:
    """The paper's "non-auxetic tubes without panels are more jagged than auxetic ones", as measured:
    mean drops per mm of the thin (no-panel) non-auxetic and auxetic tubes present. With ``refined``
    (the thin tubes at twice the increments) also the same at that size, the largest change of a
    group's mean between the sizes (``increment_change_drops_per_mm``) and
    ``robust_to_increment_size``: both verdicts agree and both gaps exceed that change.

    >>> rows = [dict(panels=False, auxetic=a, drops_per_mm=x) for a, x in ((False, 0.8), (True, 0.5))]
    >>> fine = [dict(panels=False, auxetic=a, drops_per_mm=x) for a, x in ((False, 0.9), (True, 0.5))]
    >>> c = claim(rows, fine)
    >>> c["non_auxetic_more_jagged"], round(c["increment_change_drops_per_mm"], 3), c["robust_to_increment_size"]
    (True, 0.1, True)
    """
    na, au = _group_means(rows)
    out = dict(non_auxetic_no_panels_drops_per_mm=na, auxetic_no_panels_drops_per_mm=au,
               non_auxetic_more_jagged=bool(na > au) if na is not None and au is not None else None)
    if refined is None:
        return out
    na2, au2 = _group_means(refined)
    out.update(refined_non_auxetic_no_panels_drops_per_mm=na2, refined_auxetic_no_panels_drops_per_mm=au2,
               refined_non_auxetic_more_jagged=bool(na2 > au2) if na2 is not None and au2 is not None else None)
    if out["non_auxetic_more_jagged"] is None or out["refined_non_auxetic_more_jagged"] is None:
        out.update(increment_change_drops_per_mm=None, robust_to_increment_size=None)
        return out
    change = max(abs(na2 - na), abs(au2 - au))
    out["increment_change_drops_per_mm"] = change
    out["robust_to_increment_size"] = bool(out["non_auxetic_more_jagged"] == out["refined_non_auxetic_more_jagged"]
                                           and min(abs(na - au), abs(na2 - au2)) > change)
    return out


def write_table(rows: list[dict], out: Path, refined: list[dict] | None = None) -> list[Path]:
    """``paper_tubes.csv`` (the tubes, then any ``refined`` ones: the ``n_increments`` column tells
    them apart) and ``paper_tubes.json`` (``tubes``, ``refined``, and :func:`claim`)."""
    p_csv, p_json = out / "paper_tubes.csv", out / "paper_tubes.json"
    with atomic_open(p_csv, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows + (refined or []))
    with atomic_open(p_json, "w", encoding="utf-8") as f:
        json.dump(dict(tubes=rows, **({} if refined is None else dict(refined=refined)),
                       claim=claim(rows, refined)), f, indent=1)
    return [p_csv, p_json]


def plot_fig8(records: list[TubeRecord], out: Path) -> Path:
    """Fig. 8 of the paper, redrawn: per design (columns) the force with and without panels, the
    mid-section radial displacement, and side views (x–z) of the deformed tubes at the end."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    designs = list(dict.fromkeys(r.design for r in records))
    fig, axes = plt.subplots(4, len(designs), figsize=(3.6 * len(designs), 12), squeeze=False)
    style = {True: dict(color="C0", label="panels"), False: dict(color="C3", label="no panels")}
    for j, d in enumerate(designs):
        af, ar, a_thin, a_pan = axes[:, j]
        for rec in (r for r in records if r.design == d):
            kw = style[rec.panels]
            af.plot(rec.displacement, rec.force, lw=1, **kw)
            ar.plot(rec.displacement, rec.radial_mid, lw=1, **kw)
            snap = out / f"{rec.name}.npz"
            ax = a_pan if rec.panels else a_thin
            if snap.exists():
                with np.load(snap) as z:
                    x, bars, dd = z["nodes"][-1], z["bars"], z["displacement"][-1]
                ax.add_collection(LineCollection(x[bars][..., [0, 2]], lw=0.3, color=kw["color"]))
                ax.autoscale()
                ax.set_aspect("equal")
                ax.set_title(f"{d} {kw['label']} at {dd:.1f} mm", fontsize=9)
            if not rec.meta["completed"]:
                af.plot(rec.displacement[-1], rec.force[-1], "x", color=kw["color"])
        af.set_title(d)
        af.set_yscale("symlog", linthresh=0.1)
        af.set_xlabel("displacement (mm)")
        ar.set_xlabel("displacement (mm)")
        a_pan.set_xlabel("x (mm)")
        if j == 0:
            af.set_ylabel("force (N)")
            ar.set_ylabel("mid-section radial displacement (mm)")
            a_thin.set_ylabel("z (mm)")
            a_pan.set_ylabel("z (mm)")
            af.legend(fontsize=8)
    f = out / "paper_tubes_fig8.png"
    from kiriskin.figures import save_figure

    save_figure(fig, f, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f


def _run_or_reuse(design: str, panels: bool, out: Path, *, resume: bool, **run) -> tuple[TubeRecord, bool]:
    """A tube's record from its files in ``out`` when ``resume`` and they are of the same run
    settings (cells, target, increments); else run it."""
    rec = load_one(design, panels, out) if resume else None
    keys = (("n_axial", run["n_axial"]), ("n_circ", run["n_circ"]), ("target_mm", run["displacement"]),
            ("n_increments", run["n_increments"]))
    if rec is not None and all(rec.meta.get(k) == v for k, v in keys):
        return rec, True
    return run_one(design, panels, out, **run), False  # none, or the files are of another set


def run_paper_tubes(out_dir, *, designs=PAPER_DESIGNS, panels=(True, False), tube: Tube = Tube(5, 4),
                    displacement: float = 20.0, n_increments: int = 40, resume: bool = True,
                    threshold: float = DROP_THRESHOLD, refine: bool = False, on_tube=None) -> list[Path]:
    """Run (or, with ``resume``, reuse) the tubes of ``designs`` × ``panels`` into ``out_dir``; write
    the table and the figure; return the files. ``tube``: the cells of each (its ends and section are
    the paper's: hinged, the panels' or the thin skin's). ``refine``: the thin tubes again at
    ``2 n_increments`` into ``out_dir/refined`` (the module's increment-size criterion).
    ``on_tube(record, reused)`` is called per tube."""
    from kiriskin import catalogue

    n_axial, n_circ = tube.counts
    require_counts(n_increments=n_increments)
    if not (np.isfinite(displacement) and displacement > 0):
        raise bad_value("displacement", "displacement > 0 (mm)", displacement, AnalysisError)
    for d in designs:
        catalogue.get(d)  # an unknown name fails before any run
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = [(d, p, out, n_increments) for d in designs for p in panels]
    if refine and False in panels:
        (out / REFINED_DIR).mkdir(exist_ok=True)
        runs += [(d, False, out / REFINED_DIR, 2 * n_increments) for d in designs]
    records, refined, files = [], [], []
    for d, p, where, n_inc in runs:
        rec, reused = _run_or_reuse(d, p, where, resume=resume, n_axial=n_axial, n_circ=n_circ,
                                    displacement=displacement, n_increments=n_inc)
        log.info("%s (%d increments): %.2f mm (%s)", rec.name, n_inc, rec.meta["reached_mm"],
                 "completed" if rec.meta["completed"] else rec.meta["message"])
        if on_tube is not None:
            on_tube(rec, reused)
        (records if where == out else refined).append(rec)
        files += [where / f"{rec.name}.{ext}" for ext in ("csv", "json", "npz")]
    rows = jaggedness_table(records, threshold=threshold)
    files += write_table(rows, out, jaggedness_table(refined, threshold=threshold) if refine else None)
    files.append(plot_fig8(records, out))
    return files
