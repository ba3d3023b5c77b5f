"""What a crawl writes: the caps' and middle's positions (CSV), their figure (PNG/SVG/PDF) and a
side-view animation of the skin crawling (GIF). matplotlib is imported inside the functions."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.fileio import atomic_open, atomic_path
from kiriskin.locomotion.crawl import CrawlResult

#: Columns of :func:`write_csv`.
CSV_COLUMNS: tuple[str, ...] = ("time_s", "rear_mm", "mid_mm", "front_mm")
#: At most this many frames in an animation (the increments are subsampled evenly).
GIF_FRAMES: int = 60


def write_csv(res: CrawlResult, path) -> Path:
    """The rear cap, middle and front cap positions (mm) at every increment, one header row."""
    import csv

    with atomic_open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for row in zip(res.time_s, res.x_mm[:, 0], res.mid_mm, res.x_mm[:, -1]):
            w.writerow([f"{v:.10g}" for v in row])
    return Path(path)


def plot_crawl(res: CrawlResult, path, *, title: str = "") -> list[Path]:
    """Figure of the rear cap, middle and front cap positions against time (top), and of each one's
    displacement from where it started (bottom), where a net stride far smaller than the stroke shows."""
    from matplotlib.figure import Figure

    from kiriskin.figures import save_figure

    fig = Figure(figsize=(6.0, 5.2))
    ax, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    x0 = res.x_mm[0, 0]
    for y, label in ((res.x_mm[:, -1], "front cap"), (res.mid_mm, "middle"), (res.x_mm[:, 0], "rear cap")):
        ax.plot(res.time_s, y - x0, label=label, lw=1.2)
        ax2.plot(res.time_s, y - y[0], lw=1.0)
    ax2.set_xlabel("time (s)")
    ax.set_ylabel("position (mm, from the\nrear cap at rest)")
    ax2.set_ylabel("displacement (mm)")
    d = res.displacement_per_cycle_mm
    ax.set_title((title + ": " if title else "") + f"{d:+.4g} mm per cycle, stroke {res.stroke_mm:.4g} mm",
                 fontsize=9)
    ax.legend(fontsize=8, loc="center right")
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def animate_crawl(res: CrawlResult, path, *, title: str = "", fps: int = 12, dpi: int = 80,
                  frames: int = GIF_FRAMES) -> Path:
    """A side view of the skin crawling (GIF): the body as a bar with a tick at every section, each
    section shaded by its opening (θ over the run's largest), a dotted line where the rear cap started."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise bad_value("--gif", "a file name ending in .gif", str(path))
    n_states = len(res.time_s)
    pick = np.unique(np.linspace(0, n_states - 1, min(int(frames), n_states)).round().astype(int))
    shade = res.theta if res.theta is not None else res.strain
    top = float(np.nanmax(shade)) if np.nanmax(shade) > 0 else 1.0
    x = res.x_mm - res.x_mm[0, 0]
    lo, hi = float(x.min()), float(x.max())
    pad = 0.05 * (hi - lo)
    fig = Figure(figsize=(6.0, 1.8))
    ax = fig.add_subplot()
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(-1.5, 2.0)
    ax.set_yticks([])
    ax.set_xlabel("x (mm)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.axhline(-0.05, color="0.4", lw=1.0)  # the ground
    h = 1.0

    def quads(k):
        xs = x[k]
        return [[(xs[i], 0), (xs[i + 1], 0), (xs[i + 1], h), (xs[i], h)] for i in range(len(xs) - 1)]

    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    coll = PolyCollection(quads(0), facecolors=cmap(shade[0] / top), edgecolors="k", linewidths=0.3)
    ax.add_collection(coll)
    ax.axvline(x[0, 0], color="tab:red", lw=0.8, ls=":")  # where the rear cap started
    text = ax.set_title("", fontsize=8)

    def update(j):
        k = pick[j]
        coll.set_verts(quads(k))
        coll.set_facecolor(cmap(shade[k] / top))
        text.set_text(f"{title}  t = {res.time_s[k]:.2f} s, rear cap at {x[k, 0]:+.3g} mm"
                      " (shade: opening)")
        return coll, text

    update(0)
    fig.tight_layout()
    anim = FuncAnimation(fig, update, frames=len(pick), blit=False)
    with atomic_path(path) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=dpi)
    return path
