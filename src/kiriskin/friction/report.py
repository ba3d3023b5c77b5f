"""The friction part of the main job (``make demo``): predictions of the paper's drag test.

Writes into ``out/friction/``:

* ``strip.csv`` / ``strip.md`` — the periodic-strip predictor for the catalogue designs (up and
  down force per cell, normal force, anisotropy, which pop-ups carry the foam);
* ``map_study-d.png`` and ``map_study-d.nc`` — the strip's anisotropy over paper study (d)'s
  hinge angles (λ2 against λ1 = λ3 = λ4) at a coarse resolution (the points where the skin cannot
  open hatched), with the most anisotropic admissible point of the grid that opens;
* ``findings.json`` / ``findings.md`` — the paper's six friction findings, each reproduced,
  contradicted or not testable on these predictions (:mod:`kiriskin.friction.findings`);
* ``tube_<D>.png``, ``tube_<D>/Predicted_1.csv`` (lab layout) and ``tube_<D>.json`` — the 5 × 4
  tube's predicted drag test for the asymmetric designs :data:`DEMO_TUBES` (shorter strokes than
  the paper's 3 cm, :data:`DEMO_STROKE_MM`, so the demo stays within its time).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from kiriskin import catalogue
from kiriskin.fileio import atomic_open

log = logging.getLogger(__name__)

#: Catalogue designs of the strip table.
STRIP_DESIGNS: tuple[str, ...] = ("SN", "SP", "AN", "AP", "FIG4")
#: Tubes the demo drags: AP, whose pop-ups are the most asymmetric of Table 1 (paper Section 3.2);
#: AN opens only with jumps and takes several times longer (run it with `kiriskin friction AN`).
DEMO_TUBES: tuple[str, ...] = ("AP",)
#: Stroke of the demo's tube runs (mm; the paper's is 30): enough for a steady part, and short
#: enough to keep the demo near its 10 minutes: the 5 × 4 AP drag's cost grows faster than its
#: stroke (a longer one retries increments that full Newton steps cannot follow; measured:
#: docs/notes/README.md).
DEMO_STROKE_MM: float = 5.0
#: Points per axis of the demo's friction map of study (d).
DEMO_MAP_RESOLUTION: int = 7


def strip_table(out: Path):
    """``strip.csv``/``strip.md``; returns the files, the rows as dicts and the
    :class:`~kiriskin.friction.strip.StripResult`."""
    from kiriskin.friction.strip import SHARE_KEYS, predict_strip

    designs = [catalogue.get(n) for n in STRIP_DESIGNS]
    r = predict_strip(designs)
    head = ["design", "theta_rad", "up_N", "down_N", "normal_N", "anisotropy"] + [
        f"share_{way}_{k}" for way in ("up", "down") for k in SHARE_KEYS]
    rows = [[d.name, r.theta[i], r.up_N[i], r.down_N[i], r.normal_up_N[i], r.anisotropy[i], *r.touch[i],
             *r.touch_down[i]] for i, d in enumerate(designs)]
    csv_path, md_path = out / "strip.csv", out / "strip.md"
    with atomic_open(csv_path, "w", newline="") as fh:
        fh.write(",".join(head) + "\n")
        for row in rows:
            fh.write(",".join([row[0]] + [f"{v:.6g}" for v in row[1:]]) + "\n")
    with atomic_open(md_path, "w") as fh:
        fh.write("Periodic-strip friction predictor (flat foam, steady sliding, the tube's 2 cm opening; "
                 "forces per cell)\n\n")
        fh.write(strip_markdown(r))
    return [csv_path, md_path], r.to_dicts(), r


def strip_markdown(r) -> str:
    """A :class:`~kiriskin.friction.strip.StripResult` as a Markdown table: θ, the forces per cell, the
    anisotropy, and the friction's shares (panels, pop-ups of types 1-4) in each direction."""
    lines = ["| design | θ (rad) | up (N) | down (N) | normal (N) | anisotropy down/up | "
             "friction share up: panels, 1, 2, 3, 4 | down |", "|---|---|---|---|---|---|---|---|"]
    for i, d in enumerate(r.designs):
        up, down = (", ".join(f"{v:.2f}" for v in part) for part in (r.touch[i], r.touch_down[i]))
        lines.append(f"| {d.name} | {r.theta[i]:.4f} | {r.up_N[i]:.4f} | {r.down_N[i]:.4f} | {r.normal_up_N[i]:.4f} | "
                     f"{r.anisotropy[i]:.4f} | {up} | {down} |")
    return "\n".join(lines) + "\n"


#: The refinement study of the contact points (docs/friction.md): subdivisions per facet edge (the
#: strip with its facets' lattice alone, and the coarse tube), then the subdivisions of the strip's tips
#: (``StripSetup.reach_subdivisions``), its only contact points.
REFINEMENT_SUBDIVISIONS: tuple[int, ...] = (1, 2, 4, 8, 16)
TIPS_STUDY: tuple[int, ...] = (4, 8, 16, 32)


def refinement_markdown(strips: dict, tubes: dict) -> str:
    """The contact-point refinement study as a Markdown table: per row label (``strips``' keys), the
    strip's anisotropy and normal force of each design (``strips[label]``, a StripResult) and the coarse
    tube's anisotropy and mean normal force (``tubes[label]``: ``{design: TubePrediction}``)."""
    from kiriskin.friction.findings import tube_numbers

    names = [d.name for d in next(iter(strips.values())).designs]
    tnames = list(next(iter(tubes.values())))
    head = (["contact points per facet edge"] + [f"strip {n}: anisotropy, normal (N)" for n in names]
            + [f"tube {n}: anisotropy, normal (N)" for n in tnames])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in strips:
        r = strips[s]
        cells = [str(s)] + [f"{r.anisotropy[i]:.4f}, {r.normal_up_N[i]:.3f}" for i in range(len(names))]
        for n in tnames:
            t = tube_numbers(tubes[s][n])
            cells.append(f"{t['anisotropy']:.4f}, {float(np.mean(tubes[s][n].normal_N)):.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: Increment densities (per mm) of the drag's increment study (docs/friction.md).
INCREMENT_STUDY: tuple[float, ...] = (4.0, 8.0, 16.0)


def increments_markdown(tubes: dict) -> str:
    """The drag's increment study as a Markdown table: per increment density (``tubes[ipm]``, a
    TubePrediction), the means of the second half of each stroke, the anisotropy, the slip events up
    and down with their drops (in % of the drag's largest force, largest first), the snaps and the
    energy the increments created."""
    from kiriskin.friction.findings import tube_numbers

    head = ["increments per mm", "up (N)", "down (N)", "anisotropy down/up", "slip events up / down",
            "their drops (% of the largest force)", "snaps", "energy created"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for ipm, p in tubes.items():
        t = tube_numbers(p)
        scale = float(np.max(np.abs(p.force_N)))
        drops = sorted((e["drop_N"] for v in p.slip_events.values() for e in v), reverse=True)
        drop_text = ", ".join(f"{100 * d / scale:.1f}" for d in drops) or "none"
        created = "n/a" if p.energy is None else f"{p.energy.created:.3f}"
        lines.append(f"| {ipm:g} | {t['up']:.4g} | {-t['down']:.4g} | {t['anisotropy']:.4f} | "
                     f"{len(p.slip_events.get('up', []))} / {len(p.slip_events.get('down', []))} | {drop_text} | "
                     f"{len(p.jumps)} | {created} |")
    return "\n".join(lines) + "\n"


#: The title of the demo's friction map: what it is (not one of the paper's maps).
MAP_TITLE = ("friction map: kiriskin's periodic-strip prediction over the parameters\n"
             "of study (d), the grid of paper Fig. 6(d) (this map is not in the paper):\n"
             "hinge angles λ2 and λ1 = λ3 = λ4; w = 0, ℓ = (0.2, 0.7, 0.2, 0.7)")


def friction_map_figure(ds, path=None):
    """The friction map's figure (:func:`kiriskin.maps.plots.plot_map`): anisotropy, up, down and normal
    force in two columns, AP marked, titled :data:`MAP_TITLE`; the points where the skin cannot open
    hatched (the evaluator's ``opened``). Saved to ``path`` when given; returns the figure."""
    from kiriskin.maps.plots import plot_map

    return plot_map(ds, ["anisotropy", "up_N", "down_N", "normal_N"], path=path, markers=("AP",), title=MAP_TITLE,
                    ncols=2)


def friction_map(out: Path, resolution: int = DEMO_MAP_RESOLUTION) -> list[Path]:
    from kiriskin.maps import presets, store

    study = presets.with_evaluator(presets.get("study-d", resolution), "friction")
    nc = out / "map_study-d.nc"
    store.run_to_file(study, nc, workers=1)
    ds = store.open_map(nc)
    png = out / "map_study-d.png"
    friction_map_figure(ds, [png])
    a = np.asarray(ds["anisotropy"].values, float)
    if "opened" in ds:  # the best of the skins that open: a closed skin's numbers are no skin's friction
        a = np.where(np.asarray(ds["opened"].transpose(*ds["anisotropy"].dims).values, bool), a, np.nan)
    best = {}
    if np.isfinite(a).any():
        dev = np.abs(a - 1.0)
        i = np.unravel_index(int(np.nanargmax(dev)), a.shape)
        best = {dim: float(ds[dim].values[k]) for dim, k in zip(ds["anisotropy"].dims, i)}
        best["anisotropy"] = float(a[i])
    path = out / "map_study-d_best.json"
    with atomic_open(path, "w") as fh:
        json.dump(best, fh, indent=1)
    return [nc, png, path]


def tube_runs(out: Path) -> tuple[list[Path], dict]:
    from kiriskin.friction.params import DragSetup
    from kiriskin.friction.plots import plot_prediction
    from kiriskin.friction.trace import reduce_prediction, summary
    from kiriskin.friction.tube import predict_tube

    files, preds = [], {}
    for name in DEMO_TUBES:
        pred = predict_tube(catalogue.get(name), DragSetup(stroke_mm=DEMO_STROKE_MM))
        s = summary(pred, reduce_prediction(pred, out / f"tube_{name}"))
        files += sorted((out / f"tube_{name}").glob("*.csv")) + sorted((out / f"tube_{name}").glob("*.meta.json"))
        files.append(plot_prediction(pred, out / f"tube_{name}.png"))
        path = out / f"tube_{name}.json"
        with atomic_open(path, "w") as fh:
            json.dump(s, fh, indent=1)
        files.append(path)
        preds[name] = (pred, s)
    return files, preds


def predicted_figure(out: Path, preds: dict, strip_rows: list[dict]) -> list[Path]:
    """``predicted_friction.png`` (the tubes' predicted traces, like paper Fig. 9) and
    ``predicted_friction.json`` (``{"set", "anisotropy", "model"}`` per design, and the tubes'
    ``stroke_mm``) for the report."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kiriskin.figures import save_figure
    from kiriskin.friction.plots import stopped_note

    fig, axes = plt.subplots(1, len(preds), figsize=(5.2 * len(preds), 3.4), squeeze=False)
    for ax, (name, (pred, s)) in zip(axes[0], preds.items()):
        for dsgn, col, lab in ((1, "#1f77b4", "up (F > 0)"), (-1, "#d62728", "down (F < 0)")):
            sel = pred.direction == dsgn
            ax.plot(pred.displacement_mm[sel], pred.force_N[sel], ".-", ms=2, lw=0.8, color=col, label=lab)
        ax.axhline(0, color="k", lw=0.5)
        stopped = stopped_note(pred, 70)
        ax.set_title(f"{name}: predicted, |down|/|up| = {s['anisotropy']:.3g}{stopped}", fontsize=9,
                     color="#b00020" if stopped else "black")
        ax.set_xlabel("tube travel (mm)")
        ax.set_ylabel("force on the rod (N)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    png = out / "predicted_friction.png"
    save_figure(fig, png, dpi=120)
    plt.close(fig)
    records = [{"set": name, "anisotropy": s["anisotropy"], "model": "5 x 4 tube", "stroke_mm": pred.setup.stroke_mm}
               for name, (pred, s) in preds.items()]
    records += [{"set": r["design"], "anisotropy": r["anisotropy"], "model": "periodic strip"}
                for r in strip_rows if r["design"] not in preds]
    path = out / "predicted_friction.json"
    with atomic_open(path, "w") as fh:
        json.dump(records, fh, indent=1)
    return [png, path]


def findings_table(out: Path, strip, preds: dict) -> list[Path]:
    """``findings.json`` and ``findings.md``: the paper's six friction findings scored on the strip and
    the tubes the demo dragged (:mod:`kiriskin.friction.findings`)."""
    from kiriskin.friction.findings import ORIENTATION, markdown, score, tube_numbers

    tubes = {name: tube_numbers(pred, s) for name, (pred, s) in preds.items()}
    rows = score(strip, tubes)
    strokes = sorted({pred.setup.stroke_mm for pred, _ in preds.values()})
    caption = ("The paper's friction findings (Section 5.2) scored on the demo's predictions: the periodic strip of "
               "SN, SP, AN, AP" + (f" and the 5 x 4 tube of {', '.join(preds)} ({', '.join(f'{v:g}' for v in strokes)}"
                                   " mm strokes)" if preds else "") + ".")
    js, md = out / "findings.json", out / "findings.md"
    with atomic_open(js, "w") as fh:
        json.dump({"caption": caption, "orientation": ORIENTATION, "findings": [r.to_dict() for r in rows]}, fh,
                  indent=1)
    with atomic_open(md, "w") as fh:
        fh.write(markdown(rows, caption))
    return [js, md]


def demo_step(out_dir: Path) -> list[Path]:
    out = Path(out_dir) / "friction"
    out.mkdir(parents=True, exist_ok=True)
    files, rows, strip = strip_table(out)
    files += friction_map(out)
    tube_files, preds = tube_runs(out)
    return files + tube_files + predicted_figure(out, preds, rows) + findings_table(out, strip, preds)

