"""Comparison figures of lab data (paper Figs. 7-3/7-4, 8 and 9).

matplotlib is imported inside the functions and drawn with the Agg canvas on a bare
:class:`matplotlib.figure.Figure` (no pyplot state, no display needed). Files are
written atomically. Figures of SYNTHETIC data say so in the title and across the plot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from kiriskin.figures import save_figure

_COLORS = ("#1b6ca8", "#d1495b", "#2e8b57", "#edae49", "#7a4ea3", "#00798c")
_H_COLORS = ("#1b6ca8", "#d1495b", "#2e8b57", "#edae49")


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _title(fig, text: str, synthetic: bool) -> None:
    if synthetic:
        fig.suptitle(f"{text} — SYNTHETIC DATA, not a measurement", color="#b00020", fontsize=11)
        fig.text(0.5, 0.5, "SYNTHETIC", fontsize=60, color="#b00020", alpha=0.07, ha="center", va="center",
                 rotation=25, zorder=0)
    else:
        fig.suptitle(text, fontsize=11)


def _save(fig, path: str | Path, dpi: int = 130) -> Path:
    p = Path(path)
    save_figure(fig, p, dpi=dpi, format=None if p.suffix else "png")
    return p


def _grid_axes(fig, n: int, ncols_max: int = 4):
    ncols = min(n, ncols_max)
    nrows = -(-n // ncols)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return list(axes.flat[:n])


def plot_tension(results: Sequence, path: str | Path,
                 models: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None, model_label: str = "model") -> Path:
    """Force–displacement of tube tension trials: each trial, mean ± SD band, model curve (Fig. 8)."""
    models = dict(models or {})
    cols = min(len(results), 2)
    fig = _figure(5.0 * cols, 3.8 * -(-len(results) // cols))
    for ax, r in zip(_grid_axes(fig, len(results), ncols_max=2), results):
        for k, t in enumerate(r.traces):
            ax.plot(t.displacement * 1e3, t.force, lw=0.7, color="0.6", alpha=0.8,
                    label="trials" if k == 0 else None, zorder=1)
        g = r.grid * 1e3
        ax.fill_between(g, r.mean - r.sd, r.mean + r.sd, color=_COLORS[0], alpha=0.25, lw=0,
                        label="mean ± SD (n − 1)", zorder=2)
        ax.plot(g, r.mean, color=_COLORS[0], lw=1.8, label=f"mean of {r.n} trials", zorder=3)
        if r.name in models:
            mx, mf = models[r.name]
            ax.plot(np.asarray(mx) * 1e3, mf, "--", color=_COLORS[1], lw=1.6, label=model_label, zorder=4)
        ax.set(xlabel="displacement (mm)", ylabel="force (N)", title=r.name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    _title(fig, "Tube tension tests", any(r.synthetic for r in results))
    return _save(fig, path)


def plot_friction(results: Sequence, path: str | Path) -> Path:
    """Friction force vs displacement, every trial up (F > 0) and down (F < 0), peaks marked (Fig. 9)."""
    cols = min(len(results), 2)
    fig = _figure(6.0 * cols, 4.2 * -(-len(results) // cols))
    for ax, r in zip(_grid_axes(fig, len(results), ncols_max=2), results):
        for k, tr in enumerate(r.trials):
            c = _COLORS[k % len(_COLORS)]
            x, f = tr.trace.displacement * 1e3, tr.trace.force
            for s in tr.strokes:
                sl = slice(s.start, s.stop + 1)
                ax.plot(x[sl], f[sl], lw=0.8, color=c, ls="-" if s.direction > 0 else "--",
                        label=f"trial {k + 1} ({tr.trace.name})" if s is tr.strokes[0] else None)
                ax.plot(s.peak_position * 1e3, s.peak_force, "v" if s.direction > 0 else "^", ms=3.5, color=c,
                        mec="k", mew=0.3, ls="none")
                ax.hlines(s.mean_force, s.steady_from * 1e3, s.steady_to * 1e3, colors=c, lw=1.6, alpha=0.6)
        ax.axhline(0.0, color="k", lw=0.6)
        a = r.anisotropy
        txt = (f"up  {r.up['mean']:.3g} ± {r.up['sd']:.2g} N, {r.up['peaks']:.3g} peaks\n"
               f"down {r.down['mean']:.3g} ± {r.down['sd']:.2g} N, {r.down['peaks']:.3g} peaks\n"
               f"|down|/|up| = {a.value:.3f} ± {a.sd:.3f} (SD)")
        lo, hi = ax.get_ylim()
        ax.text(0.02, (0.0 - lo) / (hi - lo), txt, transform=ax.transAxes, fontsize=7, va="center",
                family="monospace", bbox=dict(fc="white", ec="0.7", alpha=0.9))
        ax.set(xlabel="displacement (mm)", ylabel="force (N)", title=f"{r.name}: up solid (F > 0), down dashed (F < 0)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="center right")
    _title(fig, "Tube friction tests (markers: stick-slip peaks; bars: steady means)",
           any(r.synthetic for r in results))
    return _save(fig, path)


def plot_anisotropy(results: Sequence, path: str | Path) -> Path:
    """Bar charts across designs: mean |force| up and down, and the anisotropy ratios (95 % CI)."""
    fig = _figure(max(6.0, 1.6 * len(results) + 4.0), 3.6)
    ax1, ax2 = fig.subplots(1, 2)
    names = [r.name for r in results]
    i = np.arange(len(results))
    w = 0.38
    up = np.array([abs(r.up["mean"]) for r in results])
    dn = np.array([abs(r.down["mean"]) for r in results])
    ax1.bar(i - w / 2, up, w, yerr=[r.up["sd"] for r in results], capsize=3, color=_COLORS[0], label="up (F > 0)")
    ax1.bar(i + w / 2, dn, w, yerr=[r.down["sd"] for r in results], capsize=3, color=_COLORS[1],
            label="down (F < 0)")
    ax1.set(xticks=i, xticklabels=names, ylabel="mean |force| (N), ± SD", title="steady friction force")
    ax1.legend(fontsize=8)
    metrics = (("force", "anisotropy"), ("peaks per m", "peak_anisotropy"), ("peak force", "peak_force_anisotropy"))
    w3 = 0.8 / len(metrics)
    for k, (label, attr) in enumerate(metrics):
        vals = np.array([getattr(r, attr).value for r in results], dtype=float)
        err = np.array([getattr(r, attr).ci95 for r in results], dtype=float)
        ax2.bar(i + (k - 1) * w3, np.nan_to_num(vals), w3, yerr=np.nan_to_num(err), capsize=3,
                color=_COLORS[2 + k], label=label)
    ax2.axhline(1.0, color="k", lw=0.8, ls=":")
    ax2.set(xticks=i, xticklabels=names, ylabel="down / up, ± 95 % CI", title="anisotropy = mean |down| / mean |up|")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, axis="y")
    _title(fig, "Friction anisotropy across designs", any(r.synthetic for r in results))
    return _save(fig, path)


def plot_cell(result, path: str | Path) -> Path:
    """Measured strains and normalised pop-up heights vs θ (mean ± SD) over the closed forms (Fig. 7-3, 7-4)."""
    fig = _figure(9.0, 3.8)
    ax1, ax2 = fig.subplots(1, 2)
    r, m = result, result.model
    for k, (lab, c) in enumerate((("ε_x", _COLORS[0]), ("ε_y", _COLORS[1]))):
        ok = r.n[:, k] > 0
        if ok.any():
            ax1.errorbar(r.theta[ok], r.mean[ok, k], yerr=np.nan_to_num(r.sd[ok, k]), fmt="o", ms=4, capsize=3,
                         color=c, label=f"{lab} measured")
        if m is not None:
            ax1.plot(m.theta, m.values[:, k], color=c, lw=1.4, label=f"{lab} kinematics")
    for k in range(4):
        q, c = 2 + k, _H_COLORS[k]
        ok = r.n[:, q] > 0
        if ok.any():
            ax2.errorbar(r.theta[ok], r.mean[ok, q], yerr=np.nan_to_num(r.sd[ok, q]), fmt="os^D"[k], ms=4,
                         capsize=3, color=c, label=f"h̄{k + 1} measured")
        if m is not None:
            ax2.plot(m.theta, m.values[:, q], color=c, lw=1.2, ls=("-", "--", "-.", ":")[k],
                     label=f"h̄{k + 1} kinematics")
    ax1.set(xlabel="θ (rad)", ylabel="strain", title="strains (mean ± SD)")
    ax2.set(xlabel="θ (rad)", ylabel="h̄ = h / L", title="pop-up heights (mean ± SD)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    if r.note:
        ax1.text(0.02, 0.98, r.note, transform=ax1.transAxes, fontsize=7, va="top", wrap=True)
    _title(fig, f"Unit cell {r.name}: caliper vs closed-form kinematics", r.synthetic)
    return _save(fig, path)
