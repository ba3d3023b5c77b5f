"""The nested 4D mechanism maps of paper Fig. 11 (a) and (b).

A nested map over four parameters ``(p1, p2, p3, p4)``: the outer grid is ``p1``
(columns) × ``p2`` (rows); inside each box an inner grid ``p3`` (columns) × ``p4``
(rows). Colours: dark red finite, pink infinitesimal, white none, black inadmissible
(grey undetermined, which the maps have not shown so far).

* Fig. 11(a): ``w = 0``, ``λ = π/4``, ``ℓ̄1..ℓ̄4`` each over 0.1–0.4;
* Fig. 11(b): ``w = 0``, ``ℓ̄ = 0.3``, ``λ1..λ4`` each over ``[π/32, π/4]``.

Either boundary condition of :mod:`kiriskin.mechanism.kirigami` (``boundary="periodic"``
or ``"single-cell"``), batched over the grid (:func:`kiriskin.mechanism.batch.classify_arrays`).
:func:`draw_side_by_side` draws maps of both boundaries next to each other with the
paper's four example designs (:data:`PAPER_EXAMPLES`, Fig. 11(c)-(f)) marked.

>>> nm = fig11a(2, boundary="single-cell")
>>> nm.boundary, nm.counts()["finite"]
('single-cell', 4)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.figures import save_figure
from kiriskin.mechanism.batch import CODES, classify_arrays
from kiriskin.mechanism.kirigami import Boundary

COLOURS = {"none": "#ffffff", "infinitesimal": "#f4a6b7", "finite": "#8b0000", "undetermined": "#9e9e9e",
           "inadmissible": "#000000"}


#: The paper's four example designs of Fig. 11(c)-(f): label -> (map, the four swept values,
#: the paper's verdict). (c)-(e) lie in map (a) (``ℓ̄1..ℓ̄4``, λ = π/4), (f) in map (b)
#: (``λ1..λ4``, ℓ̄ = 0.3); all have w = 0.
PAPER_EXAMPLES: dict[str, tuple[str, tuple[float, float, float, float], str]] = {
    "c": ("a", (0.40, 0.25, 0.34, 0.10), "none"),
    "d": ("a", (0.18, 0.28, 0.22, 0.16), "infinitesimal"),
    "e": ("a", (0.40, 0.25, 0.40, 0.25), "finite"),
    "f": ("b", (np.pi / 4, np.pi / 8, np.pi / 16, np.pi / 32), "finite"),
}


@dataclass(frozen=True)
class NestedMap:
    study: str
    axes: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    labels: tuple[str, str, str, str]
    verdict: np.ndarray  # (n1, n2, n3, n4) codes into CODES
    boundary: str = "periodic"

    def counts(self) -> dict[str, int]:
        return {c: int((self.verdict == i).sum()) for i, c in enumerate(CODES)}

    def points(self, verdict: str) -> np.ndarray:
        """The swept values ``(k, 4)`` (in :attr:`labels` order) of every grid point with
        ``verdict``, in C order of the grid."""
        idx = np.argwhere(self.verdict == CODES.index(verdict))
        return np.stack([self.axes[a][idx[:, a]] for a in range(4)], axis=1) if idx.size else np.zeros((0, 4))


def _grid(v: np.ndarray) -> np.ndarray:
    return np.stack(np.meshgrid(v, v, v, v, indexing="ij"), axis=-1).reshape(-1, 4)


def fig11a(n: int = 7, *, continuation: bool = True, boundary: Boundary = "periodic") -> NestedMap:
    """Fig. 11(a): ``ℓ̄1..ℓ̄4`` over 0.1–0.4 (``n`` values each), λ = π/4, w = 0."""
    v = np.linspace(0.1, 0.4, n)
    r = classify_arrays("asymmetric", 0.0, 0.0, _grid(v), np.full(4, np.pi / 4), continuation=continuation,
                        boundary=boundary)
    return NestedMap("a", (v, v, v, v), ("l1", "l2", "l3", "l4"), r.verdict.reshape(n, n, n, n), boundary)


def fig11b(n: int = 7, lo: float = np.pi / 32, hi: float = np.pi / 4, *, continuation: bool = True,
           boundary: Boundary = "periodic") -> NestedMap:
    """Fig. 11(b): ``λ1..λ4`` over ``[lo, hi]`` (``n`` values each), ℓ̄ = 0.3, w = 0."""
    v = np.linspace(lo, hi, n)
    r = classify_arrays("asymmetric", 0.0, 0.0, np.full(4, 0.3), _grid(v), continuation=continuation,
                        boundary=boundary)
    return NestedMap("b", (v, v, v, v), ("lam1", "lam2", "lam3", "lam4"), r.verdict.reshape(n, n, n, n), boundary)


def example_verdicts(boundary: Boundary = "periodic") -> dict[str, str]:
    """Our verdict of each design of :data:`PAPER_EXAMPLES` under ``boundary`` (one batched call)."""
    lab = list(PAPER_EXAMPLES)
    vals = np.array([PAPER_EXAMPLES[k][1] for k in lab])
    in_a = np.array([PAPER_EXAMPLES[k][0] == "a" for k in lab])
    l = np.where(in_a[:, None], vals, 0.3)  # noqa: E741
    lam = np.where(in_a[:, None], np.pi / 4, vals)
    r = classify_arrays("asymmetric", 0.0, 0.0, l, lam, boundary=boundary)
    return {k: CODES[int(c)] for k, c in zip(lab, r.verdict)}


def _image_position(values, ax_values: tuple[np.ndarray, ...], shape: tuple[int, int, int, int]):
    """Image coordinates (x, y) of a design in a nested map: its outer box is the nearest grid
    value of ``p1, p2``; inside the box ``p3, p4`` are placed by linear interpolation of the
    grid (a design off the grid sits between the cells of its neighbours)."""
    n1, n2, n3, n4 = shape
    a = int(np.argmin(np.abs(ax_values[0] - values[0])))
    b = int(np.argmin(np.abs(ax_values[1] - values[1])))
    fx = float(np.interp(values[2], ax_values[2], np.arange(n3)))
    fy = float(np.interp(values[3], ax_values[3], np.arange(n4)))
    return a * (n3 + 1) + fx, b * (n4 + 1) + fy


def _image(nm: NestedMap) -> np.ndarray:
    n1, n2, n3, n4 = nm.verdict.shape
    img = np.full((n2 * (n4 + 1) - 1, n1 * (n3 + 1) - 1), np.nan)
    for a in range(n1):
        for b in range(n2):
            box = nm.verdict[a, b].T  # rows p4, columns p3
            img[b * (n4 + 1): b * (n4 + 1) + n4, a * (n3 + 1): a * (n3 + 1) + n3] = box
    return img


_BOUNDARY_TITLE = {"periodic": "periodic cell", "single-cell": "isolated 2 x 2 cell on rollers"}


def _draw_on(ax, nm: NestedMap, markers: dict[str, str] | None = None) -> None:
    """One nested map on ``ax``; ``markers``: label -> our verdict of the paper example
    (only the examples that belong to this map are drawn)."""
    from matplotlib.colors import ListedColormap

    n1, n2, n3, n4 = nm.verdict.shape
    cmap = ListedColormap([COLOURS[c] for c in CODES]).with_extremes(bad="#d0d0d0")
    ax.imshow(np.ma.masked_invalid(_image(nm)), cmap=cmap, vmin=-0.5, vmax=len(CODES) - 0.5, origin="lower",
              interpolation="nearest")
    ax.set_xticks([a * (n3 + 1) + (n3 - 1) / 2 for a in range(n1)], [f"{v:.2f}" for v in nm.axes[0]])
    ax.set_yticks([b * (n4 + 1) + (n4 - 1) / 2 for b in range(n2)], [f"{v:.2f}" for v in nm.axes[1]])
    ax.set_xlabel(f"outer: {nm.labels[0]} (inner columns: {nm.labels[2]})")
    ax.set_ylabel(f"outer: {nm.labels[1]} (inner rows: {nm.labels[3]})")
    counts = nm.counts()
    ax.set_title(f"{_BOUNDARY_TITLE.get(nm.boundary, nm.boundary)}: finite {counts['finite']}, "
                 f"infinitesimal {counts['infinitesimal']}, none {counts['none']}", fontsize=9)
    lines = []
    for label, ours in (markers or {}).items():
        study, values, paper = PAPER_EXAMPLES[label]
        if study != nm.study:
            continue
        x, y = _image_position(values, nm.axes, nm.verdict.shape)
        ax.plot(x, y, marker="o", ms=9, mfc="none", mec="tab:blue", mew=1.8)
        ax.annotate(f"({label})", (x, y), xytext=(-4, 7), textcoords="offset points", fontsize=8, color="tab:blue",
                    ha="right")
        lines.append(f"({label}) {nm.labels[0][:-1]} = ({', '.join(f'{v:.3g}' for v in values)}): "
                     f"paper {paper}, ours {ours}")
    if lines:
        ax.text(0.0, -0.11, "\n".join(lines), transform=ax.transAxes, va="top", ha="left", fontsize=8,
                color="tab:blue")


def _legend(fig_or_ax, **kw):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(facecolor=COLOURS[c], edgecolor="k", label=c) for c in CODES]
    handles.append(Line2D([], [], marker="o", ls="none", mfc="none", mec="tab:blue", mew=1.8,
                          label="paper example (c)-(f)"))
    fig_or_ax.legend(handles=handles, fontsize=8, **kw)


def draw(nm: NestedMap, path: str | Path, *, markers: bool = False) -> Path:
    """Draw a nested map (PNG/SVG/PDF by suffix); ``markers``: circle the paper's example
    designs of this map (:data:`PAPER_EXAMPLES`) with our verdict under ``nm.boundary``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 6.8))
    _draw_on(ax, nm, example_verdicts(nm.boundary) if markers else None)
    ax.set_title(f"Fig. 11({nm.study}) nested mechanism map, pivots-only truss, "
                 f"{_BOUNDARY_TITLE.get(nm.boundary, nm.boundary)}\n{ax.get_title()}", fontsize=9)
    _legend(ax, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    save_figure(fig, path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def draw_side_by_side(maps: "list[NestedMap] | tuple[NestedMap, ...]", path: str | Path, *,
                      markers: bool = True) -> Path:
    """The same nested map under several boundary conditions, one panel each (PNG/SVG/PDF by
    suffix), with the paper's example designs of the map circled and labelled with the
    paper's verdict and ours under each panel's boundary.

    Parameters
    ----------
    maps : sequence of NestedMap
        Maps of one study (same axes), e.g. ``[fig11a(7), fig11a(7, boundary="single-cell")]``.
    path : path
        The figure file (written through a temporary file).
    markers : bool
        Circle the examples of :data:`PAPER_EXAMPLES` that belong to the study.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = list(maps)
    if not maps or len({m.study for m in maps}) != 1:
        from kiriskin.errors import bad_value

        raise bad_value("maps", "one or more maps of one study", [m.study for m in maps])
    fig, axes = plt.subplots(1, len(maps), figsize=(6.2 * len(maps) + 1.6, 7.0), squeeze=False)
    for ax, nm in zip(axes[0], maps):
        _draw_on(ax, nm, example_verdicts(nm.boundary) if markers else None)
    fig.suptitle(f"Fig. 11({maps[0].study}) nested mechanism maps, pivots-only truss: "
                 + " vs ".join(m.boundary for m in maps), fontsize=10)
    _legend(fig, loc="center right")
    fig.tight_layout(rect=(0, 0, 1 - 1.5 / (6.2 * len(maps) + 1.6), 1))
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return Path(path)
