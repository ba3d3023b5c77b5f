"""PDF cut files through matplotlib: page = drawing size in mm, 1:1 scale.

Layers cannot be named in a matplotlib PDF; operations are told apart by colour
(pure red cut, blue perforate, black engrave, green panels) at hairline width.
Print or import at 100 % (no "fit to page"). The page has no background rectangle (laser
software would import it as an object to cut), every closed cut is one closed subpath
(``h`` operator), and labels are an embedded TrueType font (``pdf.fonttype = 42``), not
Type 3 glyph procedures. No creation date is written: the same layout gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kiriskin.fab.layout import HAIRLINE_MM, LAYER_COLOURS, Layout
from kiriskin.fileio import atomic_path

EXTENSIONS = ("pdf",)
PT_PER_MM = 72.0 / 25.4


def write(layout: Layout, path: Path, *, stroke_width: float = HAIRLINE_MM, labels: bool = True) -> Path:
    import matplotlib
    from matplotlib.collections import PathCollection
    from matplotlib.figure import Figure
    from matplotlib.path import Path as MPath

    W, H = layout.width_mm, layout.height_mm
    with matplotlib.rc_context({"pdf.fonttype": 42, "svg.fonttype": "none"}):
        fig = Figure(figsize=(W / 25.4, H / 25.4))
        fig.patch.set_visible(False)  # no page-size white rectangle
        ax = fig.add_axes((0, 0, 1, 1))
        ax.patch.set_visible(False)
        ax.set_xlim(0, W)
        ax.set_ylim(0, H)
        ax.set_axis_off()
        lw = stroke_width * PT_PER_MM
        if labels:
            for lb in layout.labels:
                ax.text(lb.position[0], lb.position[1], lb.text, ha="center", va="center",
                        fontsize=lb.height / 0.7 * PT_PER_MM, family="DejaVu Sans Mono",
                        color=LAYER_COLOURS["ENGRAVE"], clip_on=False)
        for name, lines in layout.layers.items():
            paths = []
            for p in lines:
                if p.closed:  # MOVETO, LINETO..., CLOSEPOLY: a closed subpath
                    verts = np.vstack([p.points, p.points[:1]])
                    codes = [MPath.MOVETO] + [MPath.LINETO] * (len(p.points) - 1) + [MPath.CLOSEPOLY]
                    paths.append(MPath(verts, codes))
                else:
                    paths.append(MPath(p.points))
            ax.add_collection(PathCollection(paths, facecolors="none", edgecolors=LAYER_COLOURS[name],
                                             linewidths=lw, capstyle="butt", clip_on=False))
        with atomic_path(path) as tmp:
            # no CreationDate: the same layout writes the same bytes (cut files are diffed and versioned)
            fig.savefig(tmp, format="pdf",
                        metadata={"Title": layout.name, "Creator": "kiriskin", "CreationDate": None},
                        facecolor="none", edgecolor="none", transparent=True)
    return Path(path)
