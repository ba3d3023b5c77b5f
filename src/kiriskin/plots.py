"""Figures of a design (outputs layer; matplotlib imported inside the functions).

Hinge types are colour-coded the same way everywhere in kiriskin
(:mod:`kiriskin.colours`): 1 yellow, 2 green, 3 ochre, 4 dark green; panels grey.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kiriskin.design import Design

from kiriskin.colours import CUT_COLOUR, HINGE_COLOURS, PANEL_COLOUR  # noqa: F401 (re-exported)


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _luminance(colour) -> float:
    """Relative luminance (WCAG 2) of a matplotlib colour."""
    from matplotlib.colors import to_rgb

    c = np.asarray(to_rgb(colour), float)
    c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])


def contrast(a, b) -> float:
    """The WCAG 2 contrast ratio of two colours (1 to 21; 4.5 and more reads as text).

    >>> round(contrast("white", "black"), 1)
    21.0
    """
    la, lb = sorted((_luminance(a), _luminance(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def text_colour(face) -> str:
    """Black or white, whichever reads better on ``face`` (the larger contrast ratio).

    >>> [text_colour(HINGE_COLOURS[k]) for k in (1, 2, 3, 4)]
    ['black', 'black', 'white', 'white']
    """
    return "black" if contrast("black", face) >= contrast("white", face) else "white"


def hinge_label_points(g) -> list[tuple[int, float, float]]:
    """Where a flat cell's figure numbers each hinge: ``(hinge, x, y)`` at the centroid of the hinge's
    flaps that meet at its tip (on the flaps' own colour, so two hinges whose tips coincide, e.g. types
    1 and 3 at the centre of AP, are numbered on their own flaps, not on top of each other)."""
    from kiriskin.geometry import panel_flaps

    out = []
    flaps = list(panel_flaps(g))
    for k, tip in enumerate(g.tips):
        tris = [tri for kk, _s, tri in flaps if kk == k and np.allclose(tri[1], tip, atol=1e-9)]
        tris = tris or [tri for kk, _s, tri in flaps if kk == k]
        if tris:
            c = np.mean([np.mean(t, axis=0) for t in tris], axis=0)
            out.append((k, float(c[0]), float(c[1])))
    return out


def draw_flat(ax, design: Design, *, labels: bool = True, fontsize: float = 8) -> None:
    """Flat cell on a 2D axes: panels, flaps coloured by hinge type (and numbered with it, in black or
    white by the flap's luminance, :func:`text_colour`), cuts, pivots."""
    from matplotlib import patheffects
    from matplotlib.patches import Polygon

    from kiriskin.geometry import cell_geometry, panel_flaps

    g = cell_geometry(design)
    for p in g.panels:
        ax.add_patch(Polygon(p, closed=True, fc=PANEL_COLOUR, ec="k", lw=0.6))
    for k, s, tri in panel_flaps(g):
        ax.add_patch(Polygon(tri, closed=True, fc=HINGE_COLOURS[int(g.hinge_type[k])], ec="k", lw=0.4, alpha=0.9))
    for a, b in g.cuts:
        ax.plot([a[0], b[0]], [a[1], b[1]], color=CUT_COLOUR, lw=1.2, solid_capstyle="round")
    if labels:
        for k, x, y in hinge_label_points(g):
            t = int(g.hinge_type[k])
            ink = text_colour(HINGE_COLOURS[t])
            halo = "white" if ink == "black" else "black"
            ax.text(x, y, str(t), fontsize=fontsize, ha="center", va="center", color=ink, fontweight="bold",
                    gid=f"hinge-number-{k}",
                    path_effects=[patheffects.withStroke(linewidth=1.5, foreground=halo, alpha=0.6)])
        ax.plot(*g.pivots.T, "ko", ms=2.5)
    ax.set_xlim(-g.Lx * 1.02, g.Lx * 1.02)
    ax.set_ylim(-g.Ly * 1.02, g.Ly * 1.02)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(f"{design.label()} ({design.family}), flat", fontsize=10)


def draw_3d(ax, design: Design, theta: float, *, title: str | None = None) -> None:
    """Rigidly folded cell at θ on a 3D axes (titled with θ unless ``title`` says otherwise)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from kiriskin.configuration import configure

    c = configure(design, theta)
    g = c.geometry
    polys = [p for p in c.panels]
    colours = [PANEL_COLOUR] * 4
    for k in range(8):
        for s in range(2):
            tri = c.flaps[k, s]
            # show each flap next to its own panel of this cell
            shift = -g.flap_offset[k, s] @ c.lattice
            tri = tri + np.append(shift, 0.0)
            if np.all(np.isfinite(tri)):
                polys.append(tri)
                colours.append(HINGE_COLOURS[int(g.hinge_type[k])])
    # autolim=False: limits are set below; mplot3d's autoscale reads the padding of ragged
    # polygon arrays (octagons and triangles), which is uninitialised memory
    ax.add_collection3d(Poly3DCollection(polys, facecolors=colours, edgecolors="k", linewidths=0.3, alpha=0.95),
                        autolim=False)
    pts = np.concatenate([p.reshape(-1, 3) for p in polys])
    lo, hi = np.nanmin(pts, axis=0), np.nanmax(pts, axis=0)
    span = float(np.max(hi - lo)) / 2
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(-0.2 * span, 0.8 * span)
    ax.set_box_aspect((1, 1, 0.5))
    ax.view_init(elev=35, azim=-60)
    ax.set_axis_off()
    ax.set_title(f"θ = {theta:.3f} rad" if title is None else title, fontsize=10, y=1.0)  # a fixed y: in line


#: Font sizes (pt) of the design figure: legible where the report shows it (tests/test_figure_legibility.py).
FONT, SMALL = 10.0, 9.0


def draw_evolution(axes, design: Design, n: int = 200) -> None:
    """Strains, normalised heights and opening areas vs θ on three axes (paper Fig. 4d)."""
    from kiriskin.kinematics import design_max_state, design_state

    th = np.linspace(0, min(design.lam), n)
    s = design_state(design, th)
    m = design_max_state(design)
    a0, a1, a2 = axes
    a0.plot(th, s.eps_x, label="εx", color="k")
    a0.plot(th, s.eps_y, label="εy", color="k", ls="--")
    a0.axhline(0, color="0.7", lw=0.5)
    if bool(m.positive):
        a0.axvline(float(m.theta_star), color="0.5", ls=":", lw=0.8, label="θ*")
    a0.set_ylabel("strain", fontsize=FONT)
    a0.legend(fontsize=SMALL, frameon=False)
    for i in range(4):
        a1.plot(th, s.h[:, i], color=HINGE_COLOURS[i + 1], label=f"h̄{i + 1}")
        a2.plot(th, s.A[:, i], color=HINGE_COLOURS[i + 1], label=f"Ā{i + 1}")
    a1.set_ylabel("pop-up height h̄", fontsize=FONT)
    a2.set_ylabel("opening area Ā", fontsize=FONT)
    a1.legend(fontsize=SMALL, frameon=False, ncol=2)
    a2.legend(fontsize=SMALL, frameon=False, ncol=2)
    for a in axes:
        a.set_xlim(0, th[-1])
        a.tick_params(labelsize=SMALL)
    if not design.has_global_mechanism:
        a0.set_title("no global mechanism:\nclosed forms describe no real motion", fontsize=SMALL, color="C3")


def summary_text(design: Design) -> str:
    """A few lines of the design's parameters and its state of maximum εx."""
    from kiriskin.admissibility import check
    from kiriskin.kinematics import design_max_state

    m = design_max_state(design)
    rep = check(design)
    f = lambda v: ", ".join(f"{x:.3f}" for x in v)  # noqa: E731
    lines = [f"{design.label()}  ({design.family})",
             f"wx, wy = {design.wx:.3f}, {design.wy:.3f}",
             f"l = {f(design.l)}", f"λ = {f(design.lam)}",
             f"admissible: {rep.admissible} (min margin {rep.min_margin:.4f})",
             f"global mechanism: {design.has_global_mechanism}",
             f"θ range: [0, {float(m.theta_max):.4f}]"]
    if bool(m.positive):
        lines += [f"θ* = {float(m.theta_star):.4f}", f"max εx = {float(m.eps_x):.4f}",
                  f"εy = {float(m.eps_y):.4f}, ν = {float(m.nu):.3f}",
                  f"h̄ = {f(m.h)}", f"Ā = {f(m.A)}"]
    else:
        lines.append("no positive εx")
    return "\n".join(lines)


def design_figure(design: Design, path: str | Path | None = None, *, dpi: int = 120):
    """One figure: flat cell, three 3D snapshots (0, θ*/2, θ*), evolution of strains, heights, areas,
    and the design's numbers (:func:`summary_text`), in type sizes legible at a page's width.

    For designs without the global mechanism the 3D snapshots are omitted (no rigid
    folding exists) and the curves are labelled as such. Returns the figure, and writes
    it atomically when ``path`` is given.
    """
    from kiriskin.kinematics import design_max_state

    plt = _mpl()
    fig = plt.figure(figsize=(12, 7))
    gs = fig.add_gridspec(2, 4, height_ratios=[1.2, 1], width_ratios=[1, 1, 1, 1.15])
    draw_flat(fig.add_subplot(gs[0, 0]), design)
    m = design_max_state(design)
    t_end = float(m.theta_star) if bool(m.positive) else min(design.lam)
    if design.has_global_mechanism:
        for i, th in enumerate((0.0, 0.5 * t_end, t_end)):
            draw_3d(fig.add_subplot(gs[0, 1 + i], projection="3d"), design, th)
    else:
        ax = fig.add_subplot(gs[0, 1:])
        ax.text(0.5, 0.5, "no global mechanism (ℓ1 ≠ ℓ3 or ℓ2 ≠ ℓ4): no rigid folded state",
                ha="center", va="center", fontsize=11)
        ax.set_axis_off()
    axes = [fig.add_subplot(gs[1, i]) for i in range(3)]
    draw_evolution(axes, design)
    for a in axes:
        a.set_xlabel("θ (rad)", fontsize=FONT)
    ax = fig.add_subplot(gs[1, 3])
    ax.set_axis_off()
    ax.text(0.0, 1.0, summary_text(design), va="top", ha="left", family="monospace", fontsize=SMALL,
            transform=ax.transAxes, linespacing=1.3)
    fig.suptitle(design.description or design.label(), fontsize=11)
    fig.tight_layout()
    snaps = [a for a in fig.axes if a.name == "3d"]
    if snaps:  # tight_layout sizes each 3D box by its own drawing: give the snapshots one row's box
        y0 = max(a.get_position().y0 for a in snaps)
        y1 = min(a.get_position().y1 for a in snaps)
        for a in snaps:
            p = a.get_position()
            a.set_position([p.x0, y0, p.width, y1 - y0])
    if path is not None:
        from kiriskin.figures import save_figure

        save_figure(fig, path, dpi=dpi)
        plt.close(fig)
    return fig


def card_text(design: Design) -> str:
    """The few numbers of a design's card (:func:`design_card`): θ*, εx, εy and ν there, h̄ and Ā."""
    from kiriskin.kinematics import design_max_state

    m = design_max_state(design)
    f = lambda v: ", ".join(f"{x:.2f}" for x in v)  # noqa: E731
    lines = [f"{design.label()} ({design.family})", f"ℓ̄ = {f(design.l)}", f"λ = {f(design.lam)}"]
    if not design.has_global_mechanism:
        lines.append("no global mechanism: the closed\nforms below describe no motion")
    if bool(m.positive):
        lines += [f"θ* = {float(m.theta_star):.3f} rad", f"εx = {float(m.eps_x):.3f}",
                  f"εy = {float(m.eps_y):.3f}", f"ν = {float(m.nu):.2f}", f"h̄ = {f(m.h)}", f"Ā = {f(m.A)}"]
    else:
        lines.append("no positive εx")
    return "\n".join(lines)


def design_card(design: Design, path: str | Path | None = None, *, dpi: int = 120):
    """A small figure of a design, legible at half a page's width: the flat cell with its hinge
    numbers, the cell folded at θ* (flat and noted, without a global mechanism) and its numbers
    (:func:`card_text`). Returns the figure, and writes it atomically when ``path`` is given."""
    from kiriskin.kinematics import design_max_state

    plt = _mpl()
    fig = plt.figure(figsize=(6.4, 3.0), layout="constrained")
    gs = fig.add_gridspec(1, 3, width_ratios=[1, 1.1, 1.05])
    draw_flat(fig.add_subplot(gs[0, 0]), design, fontsize=9)
    fig.axes[0].set_title("flat", fontsize=FONT)
    m = design_max_state(design)
    if design.has_global_mechanism and bool(m.positive):
        draw_3d(fig.add_subplot(gs[0, 1], projection="3d"), design, float(m.theta_star), title="folded at θ*")
    else:
        ax = fig.add_subplot(gs[0, 1])
        ax.text(0.5, 0.5, "no global mechanism:\nno rigid folded state", ha="center", va="center", fontsize=SMALL)
        ax.set_axis_off()
    ax = fig.add_subplot(gs[0, 2])
    ax.set_axis_off()
    ax.text(0.0, 0.5, card_text(design), va="center", ha="left", fontsize=SMALL, transform=ax.transAxes,
            linespacing=1.35)
    if path is not None:
        from kiriskin.figures import save_figure

        save_figure(fig, path, dpi=dpi)
        plt.close(fig)
    return fig
