"""Figures of a predicted drag test: both strokes, the skin at a stick and a slip, what touches the foam."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from kiriskin.figures import save_figure
from kiriskin.friction.tube import TubePrediction, facing_direction


def plot_prediction(pred: TubePrediction, path: str | Path, *, dpi: int = 130) -> Path:
    """Save :func:`prediction_figure` to ``path`` (PNG unless the suffix says otherwise)."""
    import matplotlib.pyplot as plt

    fig = prediction_figure(pred)
    path = Path(path)
    save_figure(fig, path, dpi=dpi, format=None if path.suffix else "png")
    plt.close(fig)
    return path


def stopped_note(pred: TubePrediction, width: int) -> str:
    """A title's second line for a drag that did not run whole (its message, shortened to ``width``
    characters), or ``""``; titles carrying it are drawn in red."""
    return "" if not pred.message else "\n" + textwrap.shorten(pred.message, width)


def prediction_figure(pred: TubePrediction):
    """Force on the rod vs travel for both directions (slip events marked), side views of the skin
    next to the foam at a stick and at a slip of each direction (pop-up tips coloured by hinge
    type, with a legend; the foam's surface as a line), and the share of the normal force per hinge
    type. Returns the matplotlib figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kiriskin.plots import HINGE_COLOURS

    fig = plt.figure(figsize=(12, 7.5))
    gs = fig.add_gridspec(3, 4, height_ratios=[1.25, 1, 1])
    ax = fig.add_subplot(gs[0, :3])
    for dsgn, label, col in ((1, "up (+x)", "#1f77b4"), (-1, "down (−x)", "#d62728")):
        sel = pred.direction == dsgn
        ax.plot(pred.displacement_mm[sel], pred.force_N[sel], ".-", ms=2, lw=0.8, color=col, label=label)
        for ev in pred.slip_events["up" if dsgn == 1 else "down"]:
            ax.axvline(ev["displacement_mm"], color=col, lw=0.4, alpha=0.4)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("tube travel relative to the foam (mm)")
    ax.set_ylabel("force on the rod (N)")
    name = pred.design.name or pred.design.label()
    stopped = stopped_note(pred, 110)
    ax.set_title(f"{name}: predicted drag test (foam {pred.gap_mm:.1f} mm from the axis, opened "
                 f"{pred.open_mm:.1f} mm, µs {pred.setup.mu:g}, µk {pred.setup.mu_k:g}){stopped}", fontsize=9,
                 color="#b00020" if stopped else "black")
    ax.legend(fontsize=8)
    axb = fig.add_subplot(gs[0, 3])
    kinds = ["panels", "1", "2", "3", "4"]
    cols = ["0.6"] + [HINGE_COLOURS[k] for k in (1, 2, 3, 4)]
    w = 0.38
    for j, (lab, off) in enumerate((("up", -w / 2), ("down", w / 2))):
        share = pred.touch_share.get(lab)
        if share is None:
            continue
        axb.bar(np.arange(5) + off, share, width=w, color=cols, edgecolor="k", hatch=None if j == 0 else "//",
                label=lab)
    axb.set_xticks(np.arange(5), kinds)
    axb.set_ylabel("share of the normal force")
    axb.set_title("what touches the foam\n(plain: up, hatched: down)", fontsize=8)
    if pred.km is not None and pred.snapshots:
        km = pred.km
        u = facing_direction(km, pred.setup.facing)
        tips = km.hinge_nodes[:, 1]
        for r, lab in enumerate(("up", "down")):
            for c, moment in enumerate(("stick", "slip")):
                a = fig.add_subplot(gs[1 + r, 2 * c:2 * c + 2])
                snap = pred.snapshots.get(lab, {}).get(moment)
                if snap is None:
                    a.set_axis_off()
                    continue
                s = snap @ u
                near = s > pred.gap_mm - 8.0
                a.scatter(snap[near, 0], s[near], s=2, c="0.6", lw=0)
                tn = tips[near[tips]]
                a.scatter(snap[tn, 0], s[tn], s=10, lw=0,
                          c=[HINGE_COLOURS[int(t)] for t in km.hinge_type[near[tips]]])
                a.axhline(pred.gap_mm, color="k", lw=0.8)
                a.set_ylim(pred.gap_mm - 8.0, pred.gap_mm + 1.0)
                a.set_title(f"{lab}, at a {moment} (foam surface: black line; tips coloured by hinge type)",
                            fontsize=8)
                if r == 0 and c == 0:  # the tip colours, once
                    from matplotlib.lines import Line2D

                    a.legend([Line2D([], [], ls="", marker="o", ms=4, color=HINGE_COLOURS[k]) for k in (1, 2, 3, 4)]
                             + [Line2D([], [], ls="", marker="o", ms=3, color="0.6")],
                             [f"tip of type {k}" for k in (1, 2, 3, 4)] + ["other nodes"], fontsize=6, ncol=5,
                             loc="lower right", framealpha=0.8)
                a.set_xlabel("x (mm)", fontsize=8)
                a.set_ylabel("distance from the axis (mm)", fontsize=8)
    fig.tight_layout()
    return fig
