"""The nested 4D mechanism maps of paper Fig. 11 (a) and (b).

A nested map over four parameters ``(p1, p2, p3, p4)``: the outer grid is ``p1``
(columns) × ``p2`` (rows); inside each box an inner grid ``p3`` (columns) × ``p4``
(rows). Colours: dark red finite, pink infinitesimal, white none, black inadmissible
(grey undetermined, which the maps have not shown so far).

* Fig. 11(a): ``w = 0``, ``λ = π/4``, ``ℓ̄1..ℓ̄4`` each over 0.1–0.4;
* Fig. 11(b): ``w = 0``, ``ℓ̄ = 0.3``, ``λ1..λ4`` each over ``[π/32, π/4]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.figures import save_figure
from kiriskin.mechanism.batch import CODES, classify_arrays

COLOURS = {"none": "#ffffff", "infinitesimal": "#f4a6b7", "finite": "#8b0000", "undetermined": "#9e9e9e",
           "inadmissible": "#000000"}


@dataclass(frozen=True)
class NestedMap:
    study: str
    axes: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    labels: tuple[str, str, str, str]
    verdict: np.ndarray  # (n1, n2, n3, n4) codes into CODES

    def counts(self) -> dict[str, int]:
        return {c: int((self.verdict == i).sum()) for i, c in enumerate(CODES)}


def fig11a(n: int = 7, *, continuation: bool = True) -> NestedMap:
    v = np.linspace(0.1, 0.4, n)
    L = np.stack(np.meshgrid(v, v, v, v, indexing="ij"), axis=-1).reshape(-1, 4)
    r = classify_arrays("asymmetric", 0.0, 0.0, L, np.full(4, np.pi / 4), continuation=continuation)
    return NestedMap("a", (v, v, v, v), ("l1", "l2", "l3", "l4"), r.verdict.reshape(n, n, n, n))


def fig11b(n: int = 7, lo: float = np.pi / 32, hi: float = np.pi / 4, *, continuation: bool = True) -> NestedMap:
    v = np.linspace(lo, hi, n)
    lam = np.stack(np.meshgrid(v, v, v, v, indexing="ij"), axis=-1).reshape(-1, 4)
    r = classify_arrays("asymmetric", 0.0, 0.0, np.full(4, 0.3), lam, continuation=continuation)
    return NestedMap("b", (v, v, v, v), ("lam1", "lam2", "lam3", "lam4"), r.verdict.reshape(n, n, n, n))


def draw(nm: NestedMap, path: str | Path) -> Path:
    """Draw a nested map (PNG/SVG/PDF by suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    n1, n2, n3, n4 = nm.verdict.shape
    img = np.full((n2 * (n4 + 1) - 1, n1 * (n3 + 1) - 1), np.nan)
    for a in range(n1):
        for b in range(n2):
            box = nm.verdict[a, b].T  # rows p4, columns p3
            img[b * (n4 + 1): b * (n4 + 1) + n4, a * (n3 + 1): a * (n3 + 1) + n3] = box
    cmap = ListedColormap([COLOURS[c] for c in CODES])
    cmap.set_bad("#d0d0d0")
    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.imshow(np.ma.masked_invalid(img), cmap=cmap, vmin=-0.5, vmax=len(CODES) - 0.5, origin="lower",
              interpolation="nearest")
    ax.set_xticks([a * (n3 + 1) + (n3 - 1) / 2 for a in range(n1)], [f"{v:.2f}" for v in nm.axes[0]])
    ax.set_yticks([b * (n4 + 1) + (n4 - 1) / 2 for b in range(n2)], [f"{v:.2f}" for v in nm.axes[1]])
    ax.set_xlabel(f"outer: {nm.labels[0]} (inner columns: {nm.labels[2]})")
    ax.set_ylabel(f"outer: {nm.labels[1]} (inner rows: {nm.labels[3]})")
    ax.set_title(f"Fig. 11({nm.study}) nested mechanism map, pivots-only truss, periodic cell")
    ax.legend(handles=[Patch(facecolor=COLOURS[c], edgecolor="k", label=c) for c in CODES],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    plt.close(fig)
    return Path(path)
