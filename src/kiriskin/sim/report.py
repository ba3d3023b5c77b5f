"""Results out: CSV and NetCDF tables, plots, VTK series, and the main job's step.

CSV columns: :mod:`kiriskin.specimen.observations` (one writer for every backend).
"""

from __future__ import annotations

import csv
import logging
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.fileio import atomic_open, atomic_path
from kiriskin.figures import save_figure
from kiriskin.sim.analysis import Result, closed_form
from kiriskin.specimen import observations
from kiriskin.sim.calibration import PETG_PANELS
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube

log = logging.getLogger(__name__)

def table(result: Result) -> tuple[list[str], np.ndarray]:
    """Column names and rows (n, k) of a result (:func:`kiriskin.specimen.observations.table`)."""
    return observations.table(result.obs, result.km.layout)


def write_csv(path, result: Result) -> Path:
    """The result's CSV (:func:`kiriskin.specimen.observations.write_csv`)."""
    return observations.write_csv(path, result.obs, result.km.layout)


def to_dataset(result: Result):
    """The bar-and-hinge result as an ``xarray.Dataset`` (:func:`kiriskin.specimen.observations.to_dataset`,
    with each hinge's type, each spring's kind and the run's attributes; needs the ``maps`` extra)."""
    km = result.km
    attrs = {"title": f"kiriskin bar-and-hinge simulation: {km.design.label()} {km.layout}",
             "design": km.design.label(), "layout": km.layout, "preset": km.preset.name,
             "control": result.control, "completed": int(result.path.completed),
             "message": result.path.message, "thickness_mm": km.thickness}
    return observations.to_dataset(result.obs, km.layout, hinge_type=km.hinge_type,
                                   spring_kind=(km.model.hinge_group, tuple(km.model.hinge_groups)), attrs=attrs)


def write_netcdf(path, result: Result) -> Path:
    """Write :func:`to_dataset` as CF NetCDF (``Conventions``, zlib; see :func:`kiriskin.netcdf.netcdf_ready`)."""
    from kiriskin.netcdf import netcdf_ready

    ds, enc = netcdf_ready(to_dataset(result))
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, encoding=enc)
    return Path(path)


#: A cell run is on the closed-form branch while every strain stays within this fraction of the
#: closed-form strain range of Eq. (3) (at the measured θ) ...
STRAIN_DEPARTURE_TOL = 0.02
#: ... and every hinge type's height within this fraction of its closed-form maximum (Eq. (4));
#: the tolerances of the simulator's kinematics tests (tests/test_sim_kirigami.py).
HEIGHT_DEPARTURE_TOL = 0.05


@dataclass(frozen=True)
class Departure:
    """How far a cell run is from the closed-form kinematics, measured at its own θ.

    ``strain``: ``max |ε_sim − ε_closed(θ_sim)|`` over εx and εy and the increments, over the
    closed-form strain range ``ptp(εx, εy, 0)``; ``eps_y`` the same for εy alone; ``height``:
    the worst hinge type's ``max |h_sim − h_closed| / max h_closed``.
    """

    strain: float
    eps_y: float
    height: float

    @property
    def on_closed_form(self) -> bool:
        return self.strain <= STRAIN_DEPARTURE_TOL and self.height <= HEIGHT_DEPARTURE_TOL


def closed_form_departure(result: Result) -> Departure | None:
    """:class:`Departure` of a cell or sheet run from Eq. (3)/(4); ``None`` for a tube or a
    design without the global mechanism (no closed form to leave)."""
    km = result.km
    if km.layout == "tube" or not km.design.has_global_mechanism:
        return None
    o = result.obs
    cf = closed_form(km.design.with_(Lx=1.0, Ly=1.0, unit="1"), o.theta)
    span = max(float(np.ptp(np.r_[cf.eps_x, cf.eps_y, 0.0])), 1e-12)
    ex = float(np.max(np.abs(o.eps_x - cf.eps_x))) / span
    ey = float(np.max(np.abs(o.eps_y - cf.eps_y))) / span
    hmax = np.maximum(np.nanmax(cf.h, axis=0), 1e-12)
    height = float(np.nanmax(np.nanmax(np.abs(o.h - cf.h), axis=0) / hmax))
    return Departure(max(ex, ey), ey, height)


def branch_label(name: str, result: Result, *, panels: str = "") -> str:
    """A figure label that says when a run has left the closed form: ``name`` itself while the
    run follows Eq. (3)/(4) (:data:`STRAIN_DEPARTURE_TOL`, :data:`HEIGHT_DEPARTURE_TOL`),
    else e.g. ``"AN (free panels, off the closed form: eps_y 98 %, heights 98 % off)"``.
    ``panels`` (e.g. ``"free panels"``) is said in the label only then."""
    dep = closed_form_departure(result)
    if dep is None or dep.on_closed_form:
        return name
    what = f"{panels}, " if panels else ""
    return (f"{name} ({what}off the closed form: eps_y {100 * dep.eps_y:.0f} %, heights "
            f"{100 * dep.height:.0f} % off)")


def symlog_ticks(top: float, linthresh: float = 1.0) -> list[float]:
    """Ticks of a symlog axis linear below ``linthresh``: 0, half of it, then 1, 2, 5, 10, 20, 50 …
    times it up to the first one at or above ``top`` (labelled as plain numbers by
    :func:`plain_symlog`, not as powers of ten).

    >>> symlog_ticks(30.0)
    [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
    >>> symlog_ticks(0.3, 0.1)
    [0.0, 0.05, 0.1, 0.2, 0.5]
    """
    ticks = [0.0, 0.5 * linthresh]
    k = 0
    while True:
        for m in (1.0, 2.0, 5.0):
            ticks.append(float(f"{m * linthresh * 10.0 ** k:.12g}"))
            if ticks[-1] >= top:
                return ticks
        k += 1


def plain_symlog(ax, values, linthresh: float = 1.0) -> None:
    """Put ``ax``'s y axis on a symlog scale linear below ``linthresh`` whose ticks read as plain
    numbers (0, 0.5, 1, 2, 5, 10 …: :func:`symlog_ticks`), spanning the finite ``values`` (and 0);
    negative values get the same ticks mirrored."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    top = max(linthresh, float(v.max()) if v.size else linthresh)
    bottom = min(0.0, float(v.min()) if v.size else 0.0)
    ticks = symlog_ticks(top, linthresh)
    if bottom < 0.0:
        ticks = [-t for t in reversed(symlog_ticks(-bottom, linthresh)) if t > 0.0] + ticks
    ax.set_yscale("symlog", linthresh=linthresh, linscale=0.5)
    ax.set_ylim(ticks[0], ticks[-1])
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda t, _pos: f"{t:g}"))
    ax.yaxis.set_minor_locator(NullLocator())


def stress_strain_figure(results: dict[str, Result], *, panels: str = ""):
    """The periodic cells' stress (kPa) against εx: a symlog axis, linear below 1 kPa, with ticks
    read as plain numbers (:func:`plain_symlog`); the legend below the axes, off the curves. Returns
    the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4), layout="constrained")
    for name, r in results.items():
        ax.plot(r.obs.eps_x, r.obs.stress * 1e3, label=textwrap.fill(branch_label(name, r, panels=panels), 44))
    ax.set_xlabel(r"$\varepsilon_x$")
    ax.set_ylabel("stress (kPa; linear below 1, logarithmic above)")
    plain_symlog(ax, np.concatenate([np.asarray(r.obs.stress, float) * 1e3 for r in results.values()]))
    ax.grid(True, which="major", color="0.9", lw=0.6)
    ax.set_title("periodic cells: stress–strain")
    fig.legend(loc="outside lower center", fontsize=7, ncol=2, frameon=False)
    return fig


def plot_cell(results: dict[str, Result], out: Path, *, panels: str = "") -> list[Path]:
    """Stress–strain (:func:`stress_strain_figure`), strains vs θ (against the closed form) and
    heights vs θ for cell results.

    Runs that leave the closed form are labelled so (:func:`branch_label`, ``panels`` e.g.
    ``"free panels"``), never by the design's name alone."""
    labels = {name: branch_label(name, r, panels=panels) for name, r in results.items()}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    fig = stress_strain_figure(results, panels=panels)
    f = out / "sim_cells_stress_strain.png"
    save_figure(fig, f, dpi=120, bbox_inches="tight")
    plt.close(fig)
    files.append(f)
    n = len(results)
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n, 6), squeeze=False)
    for j, (name, r) in enumerate(results.items()):
        o = r.obs
        d = r.km.design.with_(Lx=1.0, Ly=1.0, unit="1")
        t = np.linspace(0, max(o.theta.max(), 1e-6), 100)
        cf = closed_form(d, t)
        a = axes[0, j]
        a.plot(o.theta, o.eps_x, "o", ms=3, label=r"$\varepsilon_x$ sim")
        a.plot(o.theta, o.eps_y, "s", ms=3, label=r"$\varepsilon_y$ sim")
        if d.has_global_mechanism:
            a.plot(t, cf.eps_x, "k-", lw=1, label="closed form")
            a.plot(t, cf.eps_y, "k--", lw=1)
        a.set_title(textwrap.fill(labels[name], 30), fontsize=8 if labels[name] != name else 10)
        a.set_xlabel(r"$\theta$ (rad)")
        a = axes[1, j]
        for i in range(4):
            a.plot(o.theta, o.h[:, i], "o", ms=3, label=f"h{i + 1}")
            if d.has_global_mechanism:
                a.plot(t, cf.h[:, i], "k-", lw=0.8)
        a.set_xlabel(r"$\theta$ (rad)")
        if j == 0:
            axes[0, 0].set_ylabel("strain")
            a.set_ylabel(r"$\bar h_i$")
            axes[0, 0].legend(fontsize=7)
            a.legend(fontsize=7)
    f = out / "sim_cells_kinematics.png"
    save_figure(fig, f, dpi=110, bbox_inches="tight")
    plt.close(fig)
    files.append(f)
    return files


def plot_tube(results: dict[str, Result], out: Path, *, zoom: float = 1.0, title: str | None = None) -> list[Path]:
    """Save :func:`tube_figure` as ``sim_tube_force_displacement.png`` in ``out``."""
    import matplotlib.pyplot as plt

    fig = tube_figure(results, zoom=zoom, title=title)
    f = out / "sim_tube_force_displacement.png"
    save_figure(fig, f, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return [f]


def tube_figure(results: dict[str, Result], *, zoom: float = 1.0, title: str | None = None):
    """Force and mid-section radial displacement against the end displacement; the middle panel
    shows the first ``zoom`` mm, where a buckling skin's jagged start is. One legend for the three
    panels, below them; ``title`` (e.g. which tubes these are) above. Returns the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, z, b) = plt.subplots(1, 3, figsize=(13, 4.2), layout="constrained")
    for k, (name, r) in enumerate(results.items()):
        o = r.obs
        style = dict(color=f"C{k}", label=name)
        a.plot(o.displacement, o.force, **style)
        first = o.displacement <= zoom * (1 + 1e-9)
        z.plot(o.displacement[first], o.force[first], ".-", ms=3, **style)
        b.plot(o.displacement, o.radial_mid, **style)
    a.set_xlabel("displacement (mm)")
    a.set_ylabel("force (N)")
    plain_symlog(a, np.concatenate([np.asarray(r.obs.force, float) for r in results.values()]), 0.1)
    a.set_title("force (linear below 0.1 N, logarithmic above)", fontsize=9)
    z.set_xlabel(f"displacement (mm), first {zoom:g} mm")
    z.set_ylabel("force (N)")
    z.set_title(f"force, the first {zoom:g} mm (linear)", fontsize=9)
    b.set_xlabel("displacement (mm)")
    b.set_ylabel("radial displacement (mm)")
    b.set_title("radial displacement at the mid-section", fontsize=9)
    fig.legend(*a.get_legend_handles_labels(), loc="outside lower center", ncol=max(1, len(results)), fontsize=9,
               frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


#: The demo's two SN tubes: (cells along, cells around, pulled mm), with panels and without. Small and
#: short to keep the demo quick; the paper's Fig. 8 tubes are 5 × 4 cells pulled 20 mm (``make paper``).
DEMO_TUBE: tuple[int, int, float] = (3, 4, 10.0)
DEMO_THIN_TUBE: tuple[int, int, float] = (2, 4, 1.0)


def demo_tube_title(tube=DEMO_TUBE, thin=DEMO_THIN_TUBE) -> str:
    """What the demo's tube figure shows, beside the paper's tubes and where those are run.

    >>> for line in demo_tube_title().splitlines():
    ...     print(line[:60].rstrip())
    the demo's SN tubes, small and short: 3 × 4 cells (along × a
    the paper's Fig. 8 tubes are 5 × 4 cells pulled 20 mm (make
    """
    return (f"the demo's SN tubes, small and short: {tube[0]} × {tube[1]} cells (along × around) with panels pulled "
            f"{tube[2]:g} mm, {thin[0]} × {thin[1]} without panels pulled {thin[2]:g} mm;\nthe paper's Fig. 8 tubes "
            "are 5 × 4 cells pulled 20 mm (make paper: kiriskin simulate --paper-tubes, "
            "out/paper/paper_tubes_fig8.png)")


def demo_step(out_dir: Path) -> list[Path]:
    """Main-job step: SN, SP, AN, AP, NM periodic cells and two tubes (with and without panels)."""
    from kiriskin import catalogue
    from kiriskin.sim.analysis import run_cell, run_tube
    from kiriskin.sim.calibration import PETG_NO_PANELS
    from kiriskin.sim.vtk import write_series

    out = Path(out_dir) / "sim"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    cells = {}
    # free panels for all, with the preset's unsprung ridges (the shell FE's kinematics, docs/fe.md);
    # AN and AP also with every fold line alike (ridge ratio 1), on which the bar-and-hinge panels
    # crinkle off the mechanism (docs/simulator.md, "Free-panel AN and AP"; labelled so)
    runs = [(n, n, None) for n in ("SN", "SP", "AN", "AP", "NM")]
    runs += [(f"{n} ridge 1", f"{n}_ridge1", 1.0) for n in ("AN", "AP")]
    for label, stem, ridge in runs:
        r = run_cell(catalogue.get(label.split()[0]), preset=PETG_PANELS.overridden(ridge_ratio=ridge), stepping=Stepping(increments=20))
        cells[label] = r
        files.append(write_csv(out / f"cell_{stem}.csv", r))
        log.info("cell %s: %d increments, completed=%s", label, r.path.n, r.path.completed)
    files += plot_cell(cells, out, panels="free panels")
    files += write_series(out / "vtk", "cell_SN", cells["SN"].km.model, cells["SN"].path, every=2)
    (na, nc, reach), (tna, tnc, treach) = DEMO_TUBE, DEMO_THIN_TUBE
    tube = run_tube(catalogue.get("SN"), Tube(n_axial=na, n_circ=nc), stepping=Stepping(increments=10),
                    displacement=reach)
    files.append(write_csv(out / "tube_SN.csv", tube))
    # without stiffening panels: a thin circular skin (plate mesh) that buckles, a jagged curve
    thin = run_tube(catalogue.get("SN"), Tube(n_axial=tna, n_circ=tnc, section="circle"),
                    preset=PETG_NO_PANELS.overridden(subdivide=2), stepping=Stepping(increments=20, snap=True),
                    displacement=treach)
    log.info("tube SN without panels: %d increments, %d jumps", thin.path.n, len(thin.obs.jumps))
    files.append(write_csv(out / "tube_SN_no_panels.csv", thin))
    files += plot_tube({f"SN {na} × {nc}, panels": tube, f"SN {tna} × {tnc}, no panels": thin}, out,
                       title=demo_tube_title())
    files.append(write_jaggedness(out / "tube_jaggedness.csv", {f"SN {na}x{nc} panels": tube,
                                                                 f"SN {tna}x{tnc} no panels": thin}))
    return files


def write_jaggedness(path, results: dict[str, Result]) -> Path:
    """A CSV of the force drops (:func:`kiriskin.sim.jaggedness.force_drops`, default threshold) of tube runs."""
    from kiriskin.sim.jaggedness import force_drops

    with atomic_open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["tube", "reached_mm", "drops", "drops_per_mm", "threshold", "jumps", "max_force_N"])
        for name, r in results.items():
            o = r.obs
            j = force_drops(o.displacement, o.force)
            w.writerow([name, f"{o.displacement[-1]:.6g}", j.count, f"{j.per_mm:.6g}", j.threshold, len(o.jumps),
                        f"{o.force.max():.6g}"])
    return Path(path)
