"""Main-job step: cut files and an animation for every admissible catalogue design."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from kiriskin import catalogue
from kiriskin.admissibility import check
from kiriskin.fileio import atomic_open

log = logging.getLogger(__name__)

#: Resolution of the folding GIFs (3.5 in square): 262 px, the width the report shows them at.
GIF_DPI = 75


def demo_step(out_dir: Path) -> list[Path]:
    """Write ``out_dir/fab/``: per admissible design the cell substrate (SVG, DXF), the
    stiffening panels (SVG), the tube skin (SVG, DXF) and its end caps (SVG), a folded
    sheet (GLB) and, for designs with the global mechanism, a small GIF of the folding."""
    from kiriskin.fab import layout as lay
    from kiriskin.fab import mesh, pictures, writers
    from kiriskin.kinematics import design_max_state

    out = Path(out_dir) / "fab"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    index = {}
    for name in catalogue.names():
        d = catalogue.get(name)
        if name == "TANG" or not check(d).admissible:  # TANG has SN's numbers
            continue
        base = out / name.lower()
        cell = lay.cell_layout(d, L=25.0)
        tube = lay.tube_layout(d, L=25.0)
        files += [writers.write(cell, f"{base}_cell.svg"), writers.write(cell, f"{base}_cell.dxf"),
                  writers.write(lay.panels_layout(d, L=25.0, inset=0.3), f"{base}_panels.svg"),
                  writers.write(tube, f"{base}_tube.svg"), writers.write(tube, f"{base}_tube.dxf"),
                  writers.write(lay.caps_layout(d, L=25.0), f"{base}_caps.svg")]
        entry = {"cell": cell.summary(), "tube": tube.summary()}
        if d.has_global_mechanism:
            ts = float(design_max_state(d).theta_star)
            files.append(mesh.write_mesh(mesh.sheet_mesh(d, ts, 3, 3, L=25.0), f"{base}_sheet.glb"))
            files.append(pictures.animate(d, f"{base}_cell.gif", "cell", frames=10, fps=8, dpi=GIF_DPI, size=3.5,
                                           theta_max=ts, end_name="θ*"))  # to θ*, as the report's caption says
            entry["theta_star"] = ts
        index[name] = entry
    idx = out / "fab_summary.json"
    with atomic_open(idx, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(index, indent=1) + "\n")
    files.append(idx)
    return files
