"""Per-design summary records and the catalogue step of the main job.

:func:`design_record` is the one place that turns a design into the documented JSON
object of ``kiriskin show --json`` (and the rows of the demo's summary table).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from kiriskin.admissibility import check
from kiriskin.design import Design
from kiriskin.fileio import atomic_open
from kiriskin.kinematics import design_max_state
from kiriskin.validate import safe_stem

RECORD_KEYS = ("name", "family", "admissible", "violations", "mechanism", "theta_max", "theta_star",
               "eps_x", "eps_y", "nu", "h", "A")


def _num(v):
    v = float(v)
    return None if not math.isfinite(v) else v


def design_record(design: Design) -> dict:
    """The state of maximum positive εx as a JSON-ready mapping (keys :data:`RECORD_KEYS`).

    ``theta_star`` and the state values are ``None`` when the design has no positive εx
    or is inadmissible (the geometry overlaps, so no state exists); ``nu`` is ``None``
    where undefined. ``h`` and ``A`` are normalised (``h/L``, ``A/(Lx Ly)``).
    """
    rep = check(design)
    m = design_max_state(design)
    ok = rep.admissible and bool(m.positive)
    state = lambda v: _num(v) if ok else None  # noqa: E731
    return {
        "name": design.name,
        "family": design.family,
        "admissible": rep.admissible,
        "violations": [i for r in rep.violated for i in r.ids],
        "mechanism": design.has_global_mechanism,
        "theta_max": _num(m.theta_max),
        "theta_star": state(m.theta_star),
        "eps_x": state(m.eps_x),
        "eps_y": state(m.eps_y),
        "nu": state(m.nu),
        "h": [state(v) for v in m.h],
        "A": [state(v) for v in m.A],
    }


def format_value(v, digits=4):
    """A value as the reports print it (``—`` for None, yes/no for booleans, floats to ``digits`` decimals)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    if isinstance(v, list):
        return ", ".join(format_value(x, digits) for x in v)
    return str(v)


TABLE_COLUMNS = ("name", "family", "admissible", "mechanism", "theta_max", "theta_star", "eps_x", "eps_y",
                 "nu", "h", "A")


def markdown_table(records: list[dict]) -> str:
    head = "| " + " | ".join(TABLE_COLUMNS) + " |\n|" + "---|" * len(TABLE_COLUMNS) + "\n"
    rows = "".join("| " + " | ".join(format_value(r[c]) for c in TABLE_COLUMNS) + " |\n" for r in records)
    notes = "".join(f"\n> {r['name']}: no global mechanism — the closed-form values do not describe a real "
                    "motion.\n" for r in records if not r["mechanism"])
    return head + rows + notes


#: Design columns appended to the summary CSV so that ``kiriskin show out/catalogue.csv`` reads it back.
DESIGN_COLUMNS = ("wx", "wy", "l1", "l2", "l3", "l4", "lam1", "lam2", "lam3", "lam4", "Lx", "Ly", "unit")


def write_summary(records: list[dict], csv_path: Path, md_path: Path,
                  designs: list[Design] | None = None) -> list[Path]:
    """Summary table (CSV, Markdown); with ``designs`` the CSV is also a design table."""
    with atomic_open(csv_path, newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["name", "family", "admissible", "mechanism", "theta_max", "theta_star", "eps_x", "eps_y",
                    "nu", *[f"h{i}" for i in range(1, 5)], *[f"A{i}" for i in range(1, 5)], "violations"]
                   + (list(DESIGN_COLUMNS) if designs is not None else []))
        for k, r in enumerate(records):
            row = [r["name"], r["family"], r["admissible"], r["mechanism"],
                   *["" if r[k] is None else repr(r[k]) for k in ("theta_max", "theta_star", "eps_x",
                                                                  "eps_y", "nu")],
                   *["" if v is None else repr(v) for v in r["h"] + r["A"]], " ".join(r["violations"])]
            if designs is not None:
                d = designs[k]
                row += [repr(d.wx), repr(d.wy), *map(repr, d.l), *map(repr, d.lam), repr(d.Lx), repr(d.Ly), d.unit]
            w.writerow(row)
    with atomic_open(md_path, encoding="utf-8") as fh:
        fh.write("# kiriskin catalogue: state of maximum positive εx\n\n"
                 "Normalised values (h̄ = h/L, Ā = A/(Lx·Ly)); θ in radians.\n\n")
        fh.write(markdown_table(records))
    return [csv_path, md_path]


def catalogue_step(out_dir: Path) -> list[Path]:
    """Main-job step: the catalogue's summary table (CSV, Markdown), one figure per design and its card
    (``designs/<name>.png``, ``designs/<name>_card.png``)."""
    from kiriskin import catalogue
    from kiriskin.plots import design_card, design_figure

    designs = catalogue.all_designs()
    records = [design_record(d) for d in designs]
    out = Path(out_dir)
    files = write_summary(records, out / "catalogue.csv", out / "catalogue.md", designs=list(designs))
    with atomic_open(out / "catalogue.jsonl", encoding="utf-8") as fh:
        for r in records:
            fh.write(json.dumps(r) + "\n")
    files.append(out / "catalogue.jsonl")
    fig_dir = out / "designs"
    for d in designs:
        path = fig_dir / f"{safe_stem(d.name)}.png"
        design_figure(d, path)
        card = fig_dir / f"{safe_stem(d.name)}_card.png"  # the small figure the report's Fig. 6 shows
        design_card(d, card)
        files += [path, card]
    return files


_SECTIONS = (
    ("catalogue.md", "Catalogue: state of maximum positive εx"),
    ("designs", "Design figures (flat cell, 3D snapshots, evolution with θ)"),
    ("maps", "Design maps of the paper's studies (a)–(d) and their optima"),
    ("mechanism", "Mechanism analysis: verdicts, mode shapes, Fig. 11 maps"),
    ("fab", "Fabrication: laser-cut files, meshes, animations"),
    ("sim", "Simulator: periodic-cell stress–strain curves, tube force–displacement"),
    ("lab", "Lab data (synthetic examples): tension, friction, unit-cell comparisons"),
)


def index_step(out_dir: Path) -> list[Path]:
    """Last main-job step: ``index.md`` listing what the other steps wrote."""
    out = Path(out_dir)
    lines = ["# kiriskin report", "", "Written by `make demo` (`kiriskin demo`).", ""]
    for name, title in _SECTIONS:
        target = out / name
        if not target.exists():
            continue
        lines += [f"## {title}", ""]
        files = [target] if target.is_file() else sorted(p for p in target.rglob("*") if p.is_file())
        lines += [f"- [{p.relative_to(out)}]({p.relative_to(out)})" for p in files]
        lines.append("")
    path = out / "index.md"
    with atomic_open(path, encoding="utf-8") as fh:
        fh.write("\n".join(lines))
    return [path]
