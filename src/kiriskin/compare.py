"""The cross-check: the bar-and-hinge model (:mod:`kiriskin.sim`) and the shell model (:mod:`kiriskin.fe`)
on one figure. Above both backends: neither imports it.

:func:`compare_cell` and :func:`compare_tube` run both backends on one
:class:`~kiriskin.specimen.Specimen` (:func:`kiriskin.sim.run`, :func:`kiriskin.fe.run`) and return
the two results and a table of differences at common εx (a cell's ``eps_y``, ``theta``, tip
heights, against the closed form too, and the stress) or at common cap displacements (a tube's
force, mid-section radius, ``eps_y``, ``theta``). :func:`plot_cell` draws εy vs εx, heights vs θ and stress–strain for both.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.figures import save_figure


@dataclass(frozen=True)
class CellComparison:
    design: str
    bar: object  # kiriskin.sim.analysis.Result
    shell: object  # kiriskin.fe.analysis.FEResult
    eps_x: np.ndarray  # common εx samples
    diff: dict  # name -> (bar, shell, closed form) arrays at eps_x


def _interp(x, xp, fp):
    o = np.argsort(xp)
    return np.interp(x, np.asarray(xp)[o], np.asarray(fp)[o], left=np.nan, right=np.nan)


def _specimen(design_or_specimen, layout):
    from kiriskin.specimen import Specimen

    if isinstance(design_or_specimen, Specimen):
        if design_or_specimen.layout.kind != layout.kind:
            from kiriskin.errors import bad_value

            raise bad_value("specimen", f"a {layout.kind} specimen", design_or_specimen.layout)
        return design_or_specimen
    return Specimen(design_or_specimen, layout)


def _matched(shell, model, spec):
    """The shell whose crease strip reproduces the bar-and-hinge model's crease law, when the model has one
    (``crease_k``: one fold stiffness for both backends, :meth:`kiriskin.fe.Shell.reproducing`)."""
    return shell.matching(None if model is None else model.crease_k, spec.material)


def compare_cell(specimen, *, eps_end: float | None = None, n_increments: int = 20,
                 ridge_ratio: float | None = None, shell=None, ccx=None, model=None) -> CellComparison:
    """Two runs and one table: the shell cell (:func:`kiriskin.fe.run`) of ``specimen`` (a
    :class:`~kiriskin.specimen.Specimen` of a cell, or a design: its PETG cell) stretched to ``eps_end``
    (default the closed form at 0.95 θ*), then the bar-and-hinge cell (:func:`kiriskin.sim.run`, its
    ``ridge_ratio``) to the εx the shell reached (or ``eps_end``); ``shell``, ``ccx``: the shell
    backend's options (:class:`~kiriskin.fe.Shell`, :class:`~kiriskin.fe.Ccx`); ``model``: the
    bar-and-hinge model (:class:`~kiriskin.sim.calibration.BarHinge`; ``None``: the specimen's; with a
    ``crease_k`` the shell's crease strip is chosen to reproduce it, :func:`_matched`)."""
    from kiriskin import fe, sim
    from kiriskin.sim.analysis import closed_form
    from kiriskin.specimen import Cell, Stretch

    spec = _specimen(specimen, Cell())
    design = spec.design
    options = dict(shell=_matched(shell or fe.Shell(), model, spec), ccx=ccx or fe.Ccx(), n_increments=n_increments)
    shell = fe.run(spec, Stretch(eps_end=eps_end), **options)
    reach = float(shell.obs.eps_x[-1])  # compare up to where the shell model got
    bar = sim.run(spec, Stretch(eps_end=reach if eps_end is None else eps_end),
                  model=sim.preset_for(spec, model).overridden(ridge_ratio=ridge_ratio).model,
                  stepping=sim.Stepping(increments=n_increments))
    lo = max(float(np.min(shell.obs.eps_x)), float(np.min(bar.obs.eps_x)))
    hi = min(reach, float(np.max(bar.obs.eps_x)))
    ex = np.linspace(lo, hi, 9)
    diff = {}
    for name in ("eps_y", "theta", "stress"):
        diff[name] = (_interp(ex, bar.obs.eps_x, getattr(bar.obs, name)),
                      _interp(ex, shell.obs.eps_x, getattr(shell.obs, name)))
    for i in range(4):
        diff[f"h{i + 1}"] = (_interp(ex, bar.obs.eps_x, bar.obs.h[:, i]),
                             _interp(ex, shell.obs.eps_x, shell.obs.h[:, i]))
    if design.has_global_mechanism:
        th = diff["theta"][1]
        cf = closed_form(design, np.nan_to_num(th))
        diff["closed_eps_y"] = cf.eps_y
    return CellComparison(design.label(), bar, shell, ex, diff)


def plot_cell(c: CellComparison, out: Path) -> Path:
    """εy vs εx, heights vs θ and stress–strain of both models (and the closed form) on one figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kiriskin.sim.analysis import closed_form

    b, s = c.bar.obs, c.shell.obs
    d = c.bar.km.design.with_(Lx=1.0, Ly=1.0, unit="1")
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 3.8))
    a1.plot(b.eps_x, b.eps_y, "o-", ms=3, label="bar-and-hinge")
    a1.plot(s.eps_x, s.eps_y, "s-", ms=3, label="shell (CalculiX)")
    if d.has_global_mechanism:
        t = np.linspace(0, max(float(np.max(s.theta)), float(np.max(b.theta)), 1e-6), 100)
        cf = closed_form(d, t)
        a1.plot(cf.eps_x, cf.eps_y, "k--", lw=1, label="closed form")
        for i in range(4):
            a2.plot(t, cf.h[:, i], "k--", lw=0.8)
    for i in range(4):
        a2.plot(b.theta, b.h[:, i], "o", ms=3, color=f"C{i}", label=f"h{i + 1} bar" if i == 0 else None)
        a2.plot(s.theta, s.h[:, i], "s", ms=3, mfc="none", color=f"C{i}", label=f"h{i + 1} shell" if i == 0 else None)
    a1.set_xlabel(r"$\varepsilon_x$")
    a1.set_ylabel(r"$\varepsilon_y$")
    a1.legend(fontsize=7)
    a2.set_xlabel(r"$\theta$ (rad)")
    a2.set_ylabel(r"$\bar h_i$ (filled: bar-and-hinge, open: shell)")
    a3.plot(b.eps_x, b.stress * 1e3, "o-", ms=3, label="bar-and-hinge")
    a3.plot(s.eps_x, s.stress * 1e3, "s-", ms=3, label="shell")
    a3.set_xlabel(r"$\varepsilon_x$")
    a3.set_ylabel("stress (kPa)")
    a3.legend(fontsize=7)
    fig.suptitle(f"{c.design}: periodic cell, bar-and-hinge vs shell")
    f = Path(out)
    save_figure(fig, f, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f


def table_rows(c: CellComparison) -> list[dict]:
    """Largest differences shell − bar over the common εx range (and shell − closed form for εy)."""
    row = {"design": c.design, "eps_x_max": float(np.nanmax(c.eps_x))}
    for k in ("eps_y", "theta", "h1", "h2", "h3", "h4", "stress"):
        bar, shell = c.diff[k]
        row[f"d_{k}"] = float(np.nanmax(np.abs(shell - bar))) if np.any(np.isfinite(shell - bar)) else float("nan")
    if "closed_eps_y" in c.diff:
        row["d_eps_y_closed"] = float(np.nanmax(np.abs(c.diff["eps_y"][1] - c.diff["closed_eps_y"])))
    return [row]


@dataclass(frozen=True)
class TubeComparison:
    design: str
    bar: object  # kiriskin.sim.analysis.Result of run_tube
    shell: object  # kiriskin.fe.analysis.FEResult
    displacement: np.ndarray  # common cap displacements (mm)
    diff: dict  # name -> (bar, shell) arrays at ``displacement``


def compare_tube(specimen, *, displacement: float = 20.0, n_increments: int = 20, ridge_ratio: float | None = None,
                 shell=None, ccx=None, model=None) -> TubeComparison:
    """Two runs and one table: the shell tube (:func:`kiriskin.fe.run`) of ``specimen`` (a
    :class:`~kiriskin.specimen.Specimen` of a tube with hinged ends, or a design: its 5 × 4 PETG tube)
    pulled by ``displacement`` mm, then the bar-and-hinge tube (:func:`kiriskin.sim.run`, its
    ``ridge_ratio``) to the cap displacement the shell model reached; ``shell``, ``ccx``: the shell
    backend's options; ``model``: the bar-and-hinge model (``None``: the specimen's; with a ``crease_k``
    the shell's crease strip reproduces it)."""
    from kiriskin import fe, sim
    from kiriskin.specimen import Pull, Tube

    spec = _specimen(specimen, Tube())
    options = dict(shell=_matched(shell or fe.Shell(), model, spec), ccx=ccx or fe.Ccx(), n_increments=n_increments)
    shell = fe.run(spec, Pull(displacement), **options)
    reach = float(shell.obs.displacement[-1])
    if not reach > 0:
        from kiriskin.fe.runner import CalculixError

        raise CalculixError(f"the shell tube of {spec.design.label()} converged no increment ({shell.message})")
    bar = sim.run(spec, Pull(reach), model=sim.preset_for(spec, model).overridden(ridge_ratio=ridge_ratio).model,
                  stepping=sim.Stepping(increments=max(n_increments, 10)))
    design = spec.design
    hi = min(reach, float(np.max(bar.obs.displacement)))
    u = np.linspace(0.0, hi, 9)
    diff = {}
    for name in ("force", "radial_mid", "eps_y", "theta"):
        b = np.concatenate([[0.0], bar.obs.displacement]), np.concatenate([[getattr(bar.obs, name)[0]],
                                                                          getattr(bar.obs, name)])
        s = np.concatenate([[0.0], shell.obs.displacement]), np.concatenate([[getattr(shell.obs, name)[0]],
                                                                            getattr(shell.obs, name)])
        if name == "force":  # the unloaded state carries no force in either model
            b[1][0] = s[1][0] = 0.0
        diff[name] = (_interp(u, *b), _interp(u, *s))
    return TubeComparison(design.label(), bar, shell, u, diff)


def plot_tube(c: TubeComparison, out: Path) -> Path:
    """Force–displacement and mid-section radial displacement of both models on one figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b, s = c.bar.obs, c.shell.obs
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 3.8))
    a1.plot(np.r_[0, b.displacement], np.r_[0, b.force], "o-", ms=3, label="bar-and-hinge")
    a1.plot(np.r_[0, s.displacement], np.r_[0, s.force], "s-", ms=3, label="shell (CalculiX)")
    a1.set_xlabel("cap displacement (mm)")
    a1.set_ylabel("force (N)")
    a1.legend(fontsize=7)
    a2.plot(b.displacement, b.radial_mid, "o-", ms=3, label="bar-and-hinge")
    a2.plot(s.displacement, s.radial_mid, "s-", ms=3, label="shell")
    a2.set_xlabel("cap displacement (mm)")
    a2.set_ylabel("mid-section radial displacement (mm)")
    a2.legend(fontsize=7)
    lay = c.shell.cell
    fig.suptitle(f"{c.design}: {lay.n} x {lay.m} tube, bar-and-hinge vs shell")
    f = Path(out)
    save_figure(fig, f, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f


def tube_rows(c: TubeComparison) -> list[dict]:
    """At the largest common displacement: force and radial displacement of both models and their ratio."""
    b_f, s_f = c.diff["force"]
    b_r, s_r = c.diff["radial_mid"]
    lay = c.shell.cell
    return [{"design": c.design, "cells": [lay.n, lay.m], "nodes": int(lay.model.n_nodes),
             "displacement_mm": float(c.displacement[-1]), "shell_completed": bool(c.shell.completed),
             "force_bar_N": float(b_f[-1]), "force_shell_N": float(s_f[-1]),
             "force_ratio": float(s_f[-1] / b_f[-1]) if b_f[-1] else float("nan"),
             "radial_bar_mm": float(b_r[-1]), "radial_shell_mm": float(s_r[-1])}]
