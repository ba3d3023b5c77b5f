"""3D snapshots and animations of folded cells, sheets and tubes (matplotlib).

Panels are drawn light grey, flaps coloured by hinge type (1 yellow, 2 green, 3 ochre,
4 dark green: :mod:`kiriskin.colours`, the scheme of every figure, mesh and page, with the
paper's yellow small AN and green large AP pop-ups). Geometry comes
from :func:`kiriskin.fab.mesh.sheet_mesh` / :func:`kiriskin.fab.mesh.tube_mesh`, so a
picture shows exactly what the mesh files contain.

Animations run θ from 0 to the end of the valid range ``min λ`` or to a given θ (the report's to
θ*), and back with ``bounce``, every frame whole inside the picture, written as GIF (Pillow, which
comes with matplotlib) or as MP4 when ``ffmpeg`` is on the PATH.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Literal

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import bad_value
from kiriskin.fab.mesh import PART_COLOURS, Mesh, sheet_mesh, tube_mesh
from kiriskin.fileio import atomic_path

What = Literal["cell", "sheet", "tube"]
WHATS = ("cell", "sheet", "tube")


def build_mesh(design: Design, theta: float, what: What = "cell", *, n: int = 3, m: int = 3,
               n_circ: int = 4, n_axial: int = 5, L: float = 25.0) -> Mesh:
    if what == "cell":
        return sheet_mesh(design, theta, 1, 1, L=L)
    if what == "sheet":
        return sheet_mesh(design, theta, n, m, L=L)
    if what == "tube":
        return tube_mesh(design, theta, n_circ, n_axial, L=L)
    raise bad_value("what", f"one of {WHATS}", what)


def piece_polygons(mesh: Mesh) -> tuple[list[np.ndarray], list[tuple]]:
    """Each piece of a surface mesh as one polygon (its fan rebuilt) and its RGBA colour."""
    polys, colours = [], []
    order = np.argsort(mesh.piece, kind="stable")
    tri, piece, htype = mesh.triangles[order], mesh.piece[order], mesh.hinge_type[order]
    starts = np.flatnonzero(np.r_[True, piece[1:] != piece[:-1]])
    ends = np.r_[starts[1:], len(piece)]
    for s, e in zip(starts, ends):
        t = tri[s:e]
        idx = list(t[0]) + [row[2] for row in t[1:]]
        polys.append(mesh.points[idx])
        colours.append(PART_COLOURS[int(htype[s])])
    return polys, colours


#: The largest zoom of a picture's 3D box, and the share of the axes its drawing may fill (:func:`_fit`).
MAX_ZOOM, FILL = 1.3, 0.94


def _setup_axes(ax, lo, hi, elev: float, azim: float, points=None) -> None:
    """Limits, box aspect and view of a picture of the box ``lo``–``hi``, zoomed as far as every one of
    ``points`` (default: the box's corners) stays inside the axes (:func:`_fit`)."""
    ctr, span = 0.5 * (lo + hi), np.asarray(hi - lo, float)
    span = np.maximum(span, 0.02 * span.max())  # a flat state still gets a visible z range
    ax.set_xlim(ctr[0] - span[0] / 2, ctr[0] + span[0] / 2)
    ax.set_ylim(ctr[1] - span[1] / 2, ctr[1] + span[1] / 2)
    ax.set_zlim(ctr[2] - span[2] / 2, ctr[2] + span[2] / 2)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    if points is None:
        points = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    _fit(ax, tuple(span), np.asarray(points, float))


def _fit(ax, aspect, points: np.ndarray) -> None:
    """Set the box aspect's zoom so that ``points`` (n, 3) are drawn inside the axes, filling at most
    :data:`FILL` of its width or height, and no more than :data:`MAX_ZOOM` (the drawing scales with the
    zoom about the axes' centre). A fixed zoom of 1.3 cropped the AN cell at its right edge."""
    from mpl_toolkits.mplot3d import proj3d

    ax.set_box_aspect(aspect, zoom=1.0)
    ax.apply_aspect()
    x, y, _ = proj3d.proj_transform(points[:, 0], points[:, 1], points[:, 2], ax.get_proj())
    xy = ax.transData.transform(np.c_[x, y])
    box = ax.get_window_extent()
    cx, cy = 0.5 * (box.x0 + box.x1), 0.5 * (box.y0 + box.y1)
    reach = max(float(np.max(np.abs(xy[:, 0] - cx))) / (0.5 * box.width),
                float(np.max(np.abs(xy[:, 1] - cy))) / (0.5 * box.height), 1e-9)
    ax.set_box_aspect(aspect, zoom=min(MAX_ZOOM, FILL / reach))


def _views(what: str) -> tuple[float, float]:
    return (25.0, -60.0) if what != "tube" else (20.0, -35.0)


def snapshot(design: Design, theta: float, what: What = "cell", *, ax=None, elev: float | None = None,
             azim: float | None = None, size: float = 5.0, **kw):
    """A 3D picture of the folded ``what`` at θ; returns the matplotlib Figure."""
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    mesh = build_mesh(design, theta, what, **kw)
    e0, a0 = _views(what)
    if ax is None:
        fig = Figure(figsize=(size, size))
        ax = fig.add_subplot(projection="3d")
    polys, colours = piece_polygons(mesh)
    # autolim=False: the limits are set below from the mesh; mplot3d's autoscale reads the
    # padding of ragged polygon arrays, which is uninitialised memory (sporadic inf limits)
    ax.add_collection3d(Poly3DCollection(polys, facecolors=colours, edgecolors=(0.2, 0.2, 0.2, 1.0),
                                         linewidths=0.3), autolim=False)
    _setup_axes(ax, mesh.points.min(axis=0), mesh.points.max(axis=0), elev if elev is not None else e0,
                azim if azim is not None else a0, points=mesh.points)
    ax.set_title(f"{design.label()} {what}  θ = {theta:.3f} rad", fontsize=9)
    return ax.figure


def save_snapshot(design: Design, theta: float, path, what: What = "cell", *, dpi: int = 120, **kw) -> Path:
    from kiriskin.figures import save_figure

    fig = snapshot(design, theta, what, **kw)
    save_figure(fig, path, dpi=dpi)
    return Path(path)


def animate(design: Design, path, what: What = "cell", *, frames: int = 24, fps: int = 12, dpi: int = 80,
            size: float = 4.0, bounce: bool = True, theta_max: float | None = None, end_name: str | None = None,
            progress=None, **kw) -> Path:
    """Animate the kinematic evolution θ: 0 → ``theta_max`` (default ``min λ``), GIF or MP4, zoomed so
    that every frame stays whole inside the picture. ``end_name`` (e.g. ``"θ*"``) names ``theta_max``
    in the title of the frames that reach it.

    ``progress(i, n)`` is called as frame ``i`` of ``n`` is written (a progress bar)."""
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise bad_value("animation file", "a .gif or .mp4 path", str(path))
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        raise bad_value("animation file", "a .gif (ffmpeg, needed for .mp4, is not on the PATH)", str(path))
    if int(frames) < 2:
        raise bad_value("frames", "frames >= 2", frames)
    tmax = min(design.lam) if theta_max is None else float(theta_max)
    thetas = np.linspace(0.0, tmax, int(frames))
    if bounce:
        thetas = np.concatenate([thetas, thetas[-2:0:-1]])
    meshes = [build_mesh(design, float(t), what, **kw) for t in thetas]
    every = np.concatenate([m.points for m in meshes])
    lo, hi = every.min(axis=0), every.max(axis=0)
    fig = Figure(figsize=(size, size))
    ax = fig.add_subplot(projection="3d")
    polys, colours = piece_polygons(meshes[0])
    coll = Poly3DCollection(polys, facecolors=colours, edgecolors=(0.2, 0.2, 0.2, 1.0), linewidths=0.3)
    ax.add_collection3d(coll, autolim=False)  # see snapshot(): limits come from the meshes
    _setup_axes(ax, lo, hi, *_views(what), points=every)  # every frame inside the picture
    title = ax.set_title("", fontsize=11)  # about 11 px in the report's 262 px GIFs

    def update(i):
        coll.set_verts(piece_polygons(meshes[i])[0])
        at_end = end_name is not None and abs(thetas[i] - tmax) <= 1e-12
        title.set_text(f"{design.label()} {what}  θ = {end_name + ' = ' if at_end else ''}{thetas[i]:.3f} rad")
        return coll, title

    anim = FuncAnimation(fig, update, frames=len(thetas), blit=False)
    writer = PillowWriter(fps=fps) if ext == ".gif" else FFMpegWriter(fps=fps)
    with atomic_path(path) as tmp:
        anim.save(str(tmp), writer=writer, dpi=dpi, progress_callback=progress)
    from kiriskin.figures import pdf_beside_enabled, save_figure

    if pdf_beside_enabled():  # a report's PDF of an animation: its farthest-folded frame, as vectors
        update(len(thetas) // 2 if bounce else len(thetas) - 1)
        save_figure(fig, path.with_suffix(".pdf"))
    return path
