"""The crawling part of the main job (``make demo``): which designs crawl best on foam and in sand.

Writes into ``out/locomotion/``:

* ``crawl.json`` / ``crawl.md`` — the reduced crawl (:func:`kiriskin.locomotion.crawl.crawl`,
  uniform strain, the default stroke: :data:`~kiriskin.locomotion.crawl.DEFAULT_STROKE_FRACTION`
  of each design's mechanism range) of the paper's designs :data:`DESIGNS` in three media
  (:data:`MEDIA`): the strip's flat foam under the skin's own weight (basis ``load``), the foam's
  fixed-gap anisotropy (basis ``gap``) and the default dry sand
  (:class:`~kiriskin.friction.sand.Sand`). Each run's record is ``kiriskin crawl --json``'s, with its
  assumptions. The JSON also holds the best design of each medium (the largest ``|efficiency|``,
  among those that move), whether foam (``gap``) and sand pick the same one, among the four
  designs and over the map, and a check that one cycle gives the stride of several;
* ``crawl_map_foam.{nc,png}`` and ``crawl_map_sand.{nc,png}`` — the ``crawl`` map evaluator over
  paper study (d)'s hinge angles at :data:`MAP_RESOLUTION` points per axis, foam with basis
  ``gap`` and sand, the efficiency drawn by the maps' :func:`~kiriskin.maps.plots.plot_map` (as
  ``kiriskin map --png`` draws a map).

One cycle (:data:`CYCLES`): the reduced model's friction depends on the opening only, so every
cycle repeats the first; the step checks it on every run against :data:`CHECK_CYCLES` cycles.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from kiriskin import catalogue
from kiriskin.fileio import atomic_open

log = logging.getLogger(__name__)

#: The paper's four designs (Table 1), crawled in every medium.
DESIGNS: tuple[str, ...] = ("SN", "SP", "AN", "AP")
#: The media: key -> (ground, foam basis or None, label in words).
MEDIA: dict[str, tuple[str, str | None, str]] = {
    "foam_load": ("foam", "load", "foam, own weight (basis load)"),
    "foam_gap": ("foam", "gap", "foam, fixed gap (basis gap)"),
    "sand": ("sand", None, "sand"),
}
#: The two media whose best designs are compared (the load basis moves no design on the flat foam).
COMPARE: tuple[str, str] = ("foam_gap", "sand")
#: Cycles of each crawl, and the cycles of the check that one gives the stride of any number.
CYCLES: int = 1
CHECK_CYCLES: int = 3
#: Study and points per axis of the demo's crawl maps (resolution 5: about half a minute on the foam).
MAP_STUDY: str = "study-d"
MAP_RESOLUTION: int = 5
#: What the maps' figures draw (one panel each, so the two media sit side by side; a colour scale
#: centred on zero, so the direction reads off the colour).
MAP_QUANTITIES: tuple[str, ...] = ("efficiency",)
#: Map files per medium key (stem in ``out/locomotion/``) and the evaluator's options.
MAPS: dict[str, tuple[str, dict[str, str]]] = {
    "foam_gap": ("crawl_map_foam", {"medium": "foam", "basis": "gap"}),
    "sand": ("crawl_map_sand", {"medium": "sand"}),
}


def crawl_runs() -> tuple[list[dict], float]:
    """Every design of :data:`DESIGNS` in every medium of :data:`MEDIA`: the run records
    (``kiriskin crawl --json``'s plus ``medium_key``) and the largest difference (mm) of the
    stride per cycle between :data:`CYCLES` and :data:`CHECK_CYCLES` cycles."""
    from kiriskin.friction.sand import Sand
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    designs = [catalogue.get(n) for n in DESIGNS]
    strokes = [C.default_stroke_mm(d) for d in designs]
    sand = Sand()
    runs, worst = [], 0.0
    for key, (medium, basis, _) in MEDIA.items():
        if medium == "foam":  # the four designs' strips in one batched solve
            tables = T.strip_tables(designs, basis=basis)
        else:
            tables = [T.sand_table(d, sand, theta_top=T.theta_of_stroke(d, s)) for d, s in zip(designs, strokes)]
        for d, stroke, table in zip(designs, strokes, tables):
            if isinstance(table, Exception):
                raise table
            r = C.crawl(d, table, stroke, cycles=CYCLES)
            again = C.crawl(d, table, stroke, cycles=CHECK_CYCLES)
            worst = max(worst, abs(r.displacement_per_cycle_mm - again.displacement_per_cycle_mm))
            rec = r.summary(d.name, table.medium)
            rec["medium_key"] = key
            if basis is not None:
                rec["basis"] = basis
            if medium == "sand":
                rec["depth_mm"], rec["zeta"] = float(sand.depth_mm), float(sand.zeta)
            runs.append(rec)
    return runs, worst


def best_of_runs(runs: list[dict], key: str) -> dict | None:
    """The run of medium ``key`` with the largest ``|efficiency|`` among those that move; None if none moves."""
    moving = [r for r in runs if r["medium_key"] == key and r["direction"] is not None]
    if not moving:
        return None
    r = max(moving, key=lambda r: abs(r["efficiency"]))
    return {"design": r["design"], "efficiency": r["efficiency"], "direction": r["direction"],
            "displacement_per_cycle_mm": r["displacement_per_cycle_mm"]}


def best_of_map(ds) -> dict | None:
    """The map point with the largest ``|efficiency|`` among those that move (its coordinates,
    efficiency and direction); None if no point moves."""
    from kiriskin.locomotion.crawl import ZERO_MOTION_TOL

    eff = ds["efficiency"]
    a = np.asarray(eff.values, float)
    moving = np.isfinite(a) & (np.abs(a) >= ZERO_MOTION_TOL)
    if not moving.any():
        return None
    i = np.unravel_index(int(np.argmax(np.where(moving, np.abs(a), -1.0))), a.shape)
    best = {dim: float(ds[dim].values[k]) for dim, k in zip(eff.dims, i)}
    best["efficiency"] = float(a[i])
    best["direction"] = "+x" if a[i] > 0 else "-x"
    return best


def comparison(best: dict, same_keys) -> dict:
    """Foam against sand (:data:`COMPARE`): ``same`` (the same design or map point; None when either
    medium moves nothing) and ``same_direction`` (None then too)."""
    a, b = (best.get(k) for k in COMPARE)
    if a is None or b is None:
        return {"media": list(COMPARE), "same": None, "same_direction": None}
    same = all(np.isclose(a[k], b[k], rtol=0, atol=1e-12) if isinstance(a[k], float) else a[k] == b[k]
               for k in same_keys)
    return {"media": list(COMPARE), "same": bool(same), "same_direction": a["direction"] == b["direction"]}


def crawl_maps(out: Path) -> tuple[list[Path], dict, tuple[str, ...]]:
    """The study's crawl maps (:data:`MAPS`): files written, per medium key the map's best point, and
    the map's dimensions (the coordinates of a point)."""
    from kiriskin.maps import presets, store
    from kiriskin.maps.plots import plot_map

    files, best, dims = [], {}, ()
    for key, (stem, options) in MAPS.items():
        study = presets.with_evaluator(presets.get(MAP_STUDY, MAP_RESOLUTION), "crawl", options)
        ds = store.run(study, workers=1, progress=False)
        nc, png = out / f"{stem}.nc", out / f"{stem}.png"
        files.append(store.save(ds, nc))
        plot_map(ds, MAP_QUANTITIES, path=[png], diverging=MAP_QUANTITIES,
                 title=f"{MAP_STUDY}, crawl: {MEDIA[key][2]}")
        files.append(png)
        best[key] = best_of_map(ds)
        dims = tuple(ds["efficiency"].dims)
    return files, best, dims


def key_assumptions() -> list[str]:
    """The key assumptions in plain words, for the report beside the table (each run carries its own full list)."""
    from kiriskin.friction.sand import DEPTH_MM
    from kiriskin.locomotion.crawl import DEFAULT_STROKE_FRACTION

    return [
        "The reduced crawl: the skin is a one-dimensional body that the actuator stretches uniformly and releases, "
        "slowly (no inertia); friction with the ground is the only outside force.",
        f"Stroke: {DEFAULT_STROKE_FRACTION:g} of each design's mechanism range; one cycle, which in this model is the "
        "stride of any number of cycles.",
        "Foam under the skin's own weight (basis load): on the strip's flat foam the friction is the same fraction of "
        "the load both ways, so no design is expected to crawl.",
        "Foam at a fixed gap (basis gap): the skin is assumed to ride at the drag test's indentation both ways, so the "
        "drag test's anisotropy becomes the skin's.",
        f"Sand: the tube buried with its axis {DEPTH_MM:g} mm deep in dry grains, dragged by granular resistive force "
        "theory; no weight enters.",
        "Best design: the largest net displacement per stroke in either direction (a design's mirror image crawls "
        "the other way).",
    ]


def crawl_markdown(runs: list[dict]) -> str:
    """The runs as a Markdown table: one row per design, one column per medium (efficiency, mm per cycle,
    direction)."""
    from kiriskin.locomotion.crawl import ZERO_MOTION_TOL

    head = ["design", "stroke (mm)"] + [MEDIA[k][2] for k in MEDIA]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in DESIGNS:
        mine = {r["medium_key"]: r for r in runs if r["design"] == name}
        cells = [name, f"{next(iter(mine.values()))['stroke_mm']:.4g}"]
        for k in MEDIA:
            r = mine[k]
            if r["direction"] is None:
                cells.append(f"no motion (efficiency below {ZERO_MOTION_TOL:g} either way)")  # no pipes in a cell
            else:
                cells.append(f"{r['efficiency']:.3g} ({r['displacement_per_cycle_mm']:.3g} mm/cycle, {r['direction']})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def demo_step(out_dir: Path) -> list[Path]:
    from kiriskin.locomotion.crawl import ZERO_MOTION_TOL

    out = Path(out_dir) / "locomotion"
    out.mkdir(parents=True, exist_ok=True)
    runs, worst = crawl_runs()
    map_files, map_best, dims = crawl_maps(out)
    best = {k: best_of_runs(runs, k) for k in MEDIA}
    doc = {
        "designs": list(DESIGNS),
        "media": {k: {"label": label, "ground": ground, "basis": basis} for k, (ground, basis, label) in MEDIA.items()},
        "cycles": CYCLES,
        "zero_motion_tol": ZERO_MOTION_TOL,
        "cycle_check": {"cycles": CHECK_CYCLES, "max_abs_difference_mm": worst},
        "runs": runs,
        "best": best,
        "same_best": comparison(best, ("design",)),
        "map": {"study": MAP_STUDY, "resolution": MAP_RESOLUTION,
                "figures": {k: f"{stem}.png" for k, (stem, _) in MAPS.items()},
                "options": {k: opts for k, (_, opts) in MAPS.items()},
                "dims": list(dims), "best": map_best, "same_best": comparison(map_best, dims)},
        "key_assumptions": key_assumptions(),
    }
    js, md = out / "crawl.json", out / "crawl.md"
    with atomic_open(js, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    with atomic_open(md, "w", encoding="utf-8") as fh:
        fh.write(f"Reduced crawl of the paper's designs: efficiency (net displacement per stroke), displacement per "
                 f"cycle and direction; default stroke, {CYCLES} cycle\n\n")
        fh.write(crawl_markdown(runs))
    log.info("crawl: best foam (gap) %s, sand %s", best["foam_gap"], best["sand"])
    return [js, md] + map_files
