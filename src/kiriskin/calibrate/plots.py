"""The figure of a calibration: the data band against the fitted model (and the uncalibrated one).

Left: force against displacement — every trial, the trials' mean ± SD band, the model at its
start, the uncalibrated preset (when run) and the fitted model, with the fitted values and
their 95 % intervals in the legend. Right: the residual of the fitted model against the mean,
inside the band of the trials' SD. Synthetic data say so in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kiriskin.calibrate.fit import PARAMETERS, Calibration
from kiriskin.figures import save_figure

_DATA, _FIT, _START, _DEFAULT = "#1b6ca8", "#d1495b", "#7a4ea3", "0.35"


def _value_line(c: Calibration) -> str:
    parts = []
    for k in c.fit:
        unit = PARAMETERS[k].unit
        v = f"{k} = {c.parameters[k]:.4g}{' ' + unit if unit else ''}"
        if c.ci95 is not None:
            lo, hi = c.ci95[k]
            v += f" [{lo:.4g}, {hi:.4g}]"
        parts.append(v)
    return "; ".join(parts)


def plot_calibration(c: Calibration, path: str | Path, *, synthetic: bool = False) -> Path:
    """Write the calibration figure to ``path`` (.png, .svg or .pdf)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax, ar = fig.subplots(1, 2, gridspec_kw={"width_ratios": (3, 2)})
    g = np.concatenate([[0.0], c.grid_mm])
    zero = lambda f: np.concatenate([[0.0], f])  # noqa: E731 (every curve starts unloaded)
    for i, f in enumerate(c.data_N if c.data_N.shape[0] > 1 else ()):
        ax.plot(g, zero(f), color="0.65", lw=0.7, label="trials" if i == 0 else None, zorder=1)
    n = c.data_N.shape[0]
    if n > 1:
        ax.fill_between(g, zero(c.mean_N - c.sd_N), zero(c.mean_N + c.sd_N), color=_DATA, alpha=0.22, lw=0,
                        label="mean ± SD of the trials", zorder=2)
    ax.plot(g, zero(c.mean_N), color=_DATA, lw=1.8, label=f"mean of {n} trials" if n > 1 else "the trial",
            zorder=3)
    if c.default_N is not None:
        ax.plot(g, zero(c.default_N), ":", color=_DEFAULT, lw=1.5, label="model, uncalibrated preset", zorder=4)
    ax.plot(g, zero(c.start_N), "--", color=_START, lw=1.1, label="model at the fit's start", zorder=4)
    ax.plot(g, zero(c.model_N), color=_FIT, lw=2.0, label="model, fitted", zorder=5)
    top = max(float(np.max(c.mean_N + c.sd_N)), float(np.max(c.model_N)))
    ax.set_ylim(min(0.0, float(np.min(c.mean_N - c.sd_N))), 1.35 * top)  # a wild start stays off the data's scale
    ax.set(xlabel="displacement (mm)", ylabel="force (N)", title=f"{c.design}, {c.layout}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    if n > 1:
        ar.fill_between(c.grid_mm, -c.sd_N, c.sd_N, color=_DATA, alpha=0.22, lw=0, label="± SD of the trials")
    ar.plot(c.grid_mm, c.model_N - c.mean_N, color=_FIT, lw=1.6,
            label=f"fitted − {'mean' if n > 1 else 'trial'} (RMS {c.rms_N:.3g} N)")
    ar.axhline(0.0, color="k", lw=0.6)
    ar.set(xlabel="displacement (mm)", ylabel="residual (N)", title="residual")
    ar.grid(alpha=0.3)
    ar.legend(fontsize=8, loc="best")
    head = f"Calibration: {_value_line(c)}; {c.runs} model runs, {c.seconds:.0f} s"
    if synthetic:
        fig.suptitle(f"{head}\nSYNTHETIC DATA, not a measurement", color="#b00020", fontsize=10)
    elif c.at_bound:
        fig.suptitle(f"{head}\n{', '.join(c.at_bound)} at a bound of its range: the fit does not reach the data",
                     color="#b00020", fontsize=10)
    else:
        fig.suptitle(head, fontsize=10)
    p = Path(path)
    save_figure(fig, p, dpi=130)
    return p
