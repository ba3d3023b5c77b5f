"""Mode-shape figures: mechanism as arrows on the flat truss, a self-stress as bar colours."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kiriskin.figures import save_figure


#: Size (in) of the mode figure: its 9-10 pt type reads at about 11 px where the report shows it
#: (``kiriskin.report_html.MODES_WIDTH``, 720 px).
FIGSIZE = (8.0, 4.4)


def draw_modes(la, path: str | Path, *, mode: int = 0, stress: int = 0, title: str = "",
               unit: str = "L") -> Path:
    """Two panels: mechanism ``mode`` (in-plane arrows; out-of-plane as circle sizes) and
    self-stress ``stress`` (bar colour = force, blue compression, red tension). ``unit``: of the
    node coordinates (``"L"``: a normalised design, lengths over the panel size; or ``"mm"`` …)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    fw = la.framework
    X = fw.nodes[:, :2]
    r = fw.bar_vectors()[:, :2]
    segs = np.stack([X[fw.bars[:, 0]], X[fw.bars[:, 0]] + r], axis=1)
    fig, axes = plt.subplots(1, 2, figsize=FIGSIZE)  # legible at the report's MODES_WIDTH
    for ax in axes:
        ax.set_aspect("equal")
        ax.add_collection(LineCollection(segs, colors="0.75", linewidths=0.8))
        ax.plot(X[:, 0], X[:, 1], ".", color="0.3", ms=3)
        ax.autoscale()
        ax.set_xlabel("x / L" if unit == "L" else f"x ({unit})", fontsize=9)
        ax.set_ylabel("y / L" if unit == "L" else f"y ({unit})", fontsize=9)
    ax = axes[0]
    if la.m:
        u, eps = la.mode_displacements(la.mechanisms[:, mode % la.m])
        u = u[:, :, 0]
        amp = np.abs(u).max() or 1.0
        scale = 0.15 * np.ptp(X, axis=0).max() / amp
        ax.quiver(X[:, 0], X[:, 1], u[:, 0] * scale, u[:, 1] * scale, angles="xy", scale_units="xy", scale=1,
                  color="tab:red", width=0.004)
        if fw.dim == 3:
            big = np.abs(u[:, 2]) > 1e-6 * amp
            ax.scatter(X[big, 0], X[big, 1], s=200 * np.abs(u[big, 2]) / amp, facecolors="none",
                       edgecolors="tab:purple", label="out-of-plane motion")
            if big.any():
                ax.legend(loc="lower right", fontsize=8)
        strain = ", ".join(f"{v:.3g}" for v in np.ravel(eps)) if eps.size else "none"
        ax.set_title(f"mechanism {mode % la.m + 1} of {la.m}\n(cell strains: {strain})", fontsize=9)
    else:
        ax.set_title("no internal mechanism", fontsize=9)
    ax = axes[1]
    if la.s:
        t = la.self_stress[:, stress % la.s]
        lim = np.abs(t).max() or 1.0
        lc = LineCollection(segs, array=t, cmap="coolwarm", linewidths=2.0)
        lc.set_clim(-lim, lim)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="bar force (unit self-stress)")
        ax.set_title(f"self-stress {stress % la.s + 1} of {la.s}", fontsize=9)
    else:
        ax.set_title("no self-stress", fontsize=9)
    fig.suptitle(title or fw.name, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def draw_path_vs_closed_form(theta, eps_path, eps_closed, path: str | Path, title: str = "") -> Path:
    """Continuation path εx, εy vs θ over the closed form (paper Eq. 3)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for k, lab in enumerate(("eps_x", "eps_y")):
        ax.plot(theta, eps_closed[:, k], "-", label=f"{lab} Eq. (3)")
        ax.plot(theta, eps_path[:, k], "o", ms=4, label=f"{lab} continuation")
    ax.set_xlabel("theta (rad)")
    ax.set_ylabel("cell strain")
    err = float(np.abs(eps_path - eps_closed).max())
    ax.set_title(f"{title}  max |difference| = {err:.1e}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)
