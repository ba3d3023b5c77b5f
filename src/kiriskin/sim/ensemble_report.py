"""Outputs of tube ensembles (:mod:`kiriskin.sim.ensemble`): a CSV of the runs, a JSON of runs
and distributions, a text table and the histogram figure of the pop-down counts.

Every file is written through a temporary file renamed when complete
(:func:`kiriskin.fileio.atomic_open`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from kiriskin.fileio import atomic_open
from kiriskin.sim.ensemble import EnsembleRun, EnsembleSpec, EnsembleSummary

#: Columns of the runs CSV (one row per run; ``design`` first).
RUN_COLUMNS = ("run", "field_seed", "completed", "increments", "displacement_mm", "force_N", "down", "up", "flat",
               "wrong_way", "seconds", "message")


def spec_dict(spec: EnsembleSpec) -> dict:
    """The ensemble's parameters as plain values (what the JSON records to repeat it)."""
    return {"design": spec.design.label(), "runs": spec.n_runs, "seed": spec.seed,
            "imperfection_mm": spec.amplitude, "correlation_mm": spec.correlation,
            "tube": [spec.n_axial, spec.n_circ], "preset": spec.preset.name, "displacement_mm": spec.displacement,
            "increments": spec.n_increments, "pop_threshold": spec.threshold,
            "options": {k: v for k, v in spec.tube}}


def _plain(obj):
    """``obj`` with numpy values as Python ones and non-finite floats as ``None`` (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def run_row(run: EnsembleRun) -> dict:
    """One run as the CSV/JSON row."""
    return {k: getattr(run, k) for k in RUN_COLUMNS}


def write_csv(path: str | Path, results: Sequence[tuple[EnsembleSpec, tuple[EnsembleRun, ...]]]) -> Path:
    """One row per run of every design's ensemble."""
    with atomic_open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(("design",) + RUN_COLUMNS)
        for spec, runs in results:
            for r in runs:
                row = run_row(r)
                w.writerow([spec.design.label()] + [repr(v) if isinstance(v, float) else v for v in row.values()])
    return Path(path)


def write_json(path: str | Path, results: Sequence[tuple[EnsembleSpec, tuple[EnsembleRun, ...], EnsembleSummary]]
               ) -> Path:
    """``{"ensembles": [{"spec": …, "summary": …, "runs": [...]}, …]}`` (non-finite numbers as ``null``)."""
    doc = {"ensembles": [{"spec": spec_dict(spec), "summary": summary.as_dict(),
                          "runs": [run_row(r) for r in runs]} for spec, runs, summary in results]}
    with atomic_open(path, "w", encoding="utf-8") as f:
        json.dump(_plain(doc), f, indent=1, allow_nan=False, ensure_ascii=False)
        f.write("\n")
    return Path(path)


def table(spec: EnsembleSpec, runs: tuple[EnsembleRun, ...], summary: EnsembleSummary) -> str:
    """The runs and the distribution as text (what ``kiriskin simulate --ensemble`` prints)."""
    head = (f"{summary.design} tube {spec.n_axial} x {spec.n_circ} ({spec.preset.name}), {summary.runs} runs, seed "
            f"{spec.seed}, imperfection {spec.amplitude:g} mm rms, correlation {spec.correlation:g} mm, to "
            f"{spec.displacement:g} mm; {summary.completed} completed; {summary.hinges} hinges, pop threshold "
            f"{spec.threshold:g} l")
    lines = [head, f"{'run':>4} {'field_seed':>11} {'u_mm':>7} {'force_N':>10} {'down':>5} {'up':>5} "
                   f"{'flat':>5}  status"]
    for r in runs:
        lines.append(f"{r.run:>4} {r.field_seed:>11} {r.displacement_mm:>7.3g} {r.force_N:>10.4g} {r.down:>5} "
                     f"{r.up:>5} {r.flat:>5}  {'completed' if r.completed else 'stopped: ' + r.message}")
    hist = ", ".join(f"{k}: {v}" for k, v in enumerate(summary.down_histogram) if v)
    lines.append(f"hinges down per run: min {summary.down_min}, median {summary.down_median:g}, mean "
                 f"{summary.down_mean:.3g} +- {summary.down_std:.2g}, max {summary.down_max} "
                 f"(of {summary.hinges}); runs per count {{{hist}}}")
    lines.append(f"force at the end: {summary.force_mean_N:.4g} +- {summary.force_std_N:.2g} N")
    return "\n".join(lines)


def plot_histograms(results: Sequence[tuple[EnsembleSpec, tuple[EnsembleRun, ...], EnsembleSummary]],
                    path: str | Path | None = None):
    """One panel per design: runs per number of hinges popped down (bars), the end force per run
    against its count (points, right axis). Saved to ``path`` (any matplotlib format) if given."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False)
    for ax, (spec, runs, summary) in zip(axes[0], results):
        down = np.array([r.down for r in runs if r.increments > 0], int)
        if down.size:
            edges = np.arange(down.min(), down.max() + 2) - 0.5
            ax.hist(down, bins=edges, color="#4c72b0", edgecolor="white")
            ax2 = ax.twinx()
            ax2.plot(down, [r.force_N for r in runs if r.increments > 0], "o", color="#dd8452", ms=4)
            ax2.set_ylabel("force at the end (N)", color="#dd8452")
        ax.set_xlabel(f"hinges popped down (of {summary.hinges})")
        ax.set_ylabel("runs")
        ax.set_title(f"{summary.design}: {summary.runs} runs, {spec.amplitude:g} mm / {spec.correlation:g} mm\n"
                     f"mean {summary.down_mean:.3g}, median {summary.down_median:g} down; to "
                     f"{summary.displacement_min_mm:.3g} mm", fontsize=9)
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    fig.tight_layout()
    if path is not None:
        from kiriskin.figures import save_figure

        save_figure(fig, path, dpi=150)
        plt.close(fig)
    return fig
