"""Regenerate the tables of docs/crease.md (between their markers) and its figure from the code: the
CalculiX virtual tests of kiriskin.fe.crease (tests/test_fe_crease.py checks the tables).

    .venv/bin/python scripts/crease_tables.py [--keep DIR]

One ccx at a time, one thread. Prints each run's wall time (for the dated notes).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "crease.md"
FIGURE = ROOT / "docs" / "img" / "crease_moment.png"
#: The default law's run: mesh, increments to MAX_ANGLE.
LAW_SIZE = 0.05
LAW_INCREMENTS = 30


def law_run(folder: Path, uncut: bool = False):
    """The default crease (or the uncut strip) folded to 150° (30 increments, 0.05 mm mesh)."""
    from kiriskin.fe.crease import Crease, CreaseMesh, virtual_test
    from kiriskin.fe.runner import Ccx

    c, name = (Crease(dash=0.0), "law-uncut") if uncut else (Crease(), "law-default")
    return virtual_test(c, Ccx(folder=folder / name), mesh=CreaseMesh(size=LAW_SIZE), increments=LAW_INCREMENTS)


def ends_runs(folder: Path):
    """The end conditions compared at the study's coarse mesh (small angle)."""
    from kiriskin.fe.crease import STUDY_SIZE, Crease, small_angle
    from kiriskin.fe.runner import Ccx

    ccx = Ccx(folder=folder)
    out = []
    for c in (Crease(dash=0.0), Crease()):
        for ends, n in (("mirror", 1), ("periodic", 1), ("periodic", 3)):
            out.append(small_angle(c, ccx, size=STUDY_SIZE, n_pitch=n, ends=ends,
                                   job=f"ends-{c.dash:g}-{ends}-{n}"))
    return out


#: Fold-line lengths (mm) whose MERLIN2 stiffness is compared: the range issue 27 quotes for the bar-and-hinge
#: folds at L = 25 mm (taken as given, not recomputed from the catalogue here).
FOLD_LENGTHS = (7.5, 10.6)


def comparison_markdown(k: float) -> str:
    """The first-principles k beside the two backends' current fold stiffnesses and the literature's
    length L* = D / k (Lechenault et al.'s B / κ)."""
    from kiriskin.fe.crease import Crease
    from kiriskin.fe.pieces import CREASE_MODULUS_RATIO, CREASE_WIDTH
    from kiriskin.sim.calibration import DEFAULT_LENGTH_SCALE, fold_stiffness
    from kiriskin.specimen.material import PETG, Compliance

    c = Crease(t=PETG.substrate, E=PETG.E, nu=PETG.nu)
    D = c.D
    kf = [float(fold_stiffness(PETG.E, PETG.nu, PETG.substrate, L, DEFAULT_LENGTH_SCALE)) for L in FOLD_LENGTHS]
    shell = CREASE_MODULUS_RATIO * D / CREASE_WIDTH
    rows = ["| model | k (N/rad per mm of crease) | L* = D / k (mm) | k / k (this page) |", "|---|---|---|---|"]
    rows.append(f"| this page: perforated crease, CalculiX (default) | {k:.4g} | {D / k:.3f} | 1 |")
    rows.append(f"| this page: uncut strip, D / w | {c.k_plate:.4g} | {c.width:.3f} | {c.k_plate / k:.3f} |")
    rows.append(f"| bar-and-hinge, MERLIN2 `fold_stiffness`, L_F = {FOLD_LENGTHS[1]:g} – {FOLD_LENGTHS[0]:g} mm "
                f"(`length_scale` = {DEFAULT_LENGTH_SCALE:g}) | {kf[1]:.4g} – {kf[0]:.4g} "
                f"| {D / kf[1]:.1f} – {D / kf[0]:.1f} | {kf[1] / k:.3f} – {kf[0] / k:.3f} |")
    cf = Compliance().crease_factor
    lo, hi = cf * kf[1], cf * kf[0]
    rows.append(f"| the same × the specimen's `crease_factor` {cf:g} (perforated folds) | {lo:.4g} – {hi:.4g} "
                f"| {D / lo:.1f} – {D / hi:.1f} | {lo / k:.3f} – {hi / k:.3f} |")
    rows.append(f"| shell backend's crease strip: E × {CREASE_MODULUS_RATIO:g}, w_c = {CREASE_WIDTH:g} mm "
                f"| {shell:.4g} | {D / shell:.3f} | {shell / k:.3f} |")
    return "\n".join(rows) + "\n"


KEYS = ("law", "uncut", "convergence", "study", "ends", "yield", "round")


def tables(folder: Path, which=KEYS) -> dict:
    """``{marker: markdown}`` of the tables asked for, each from its own runs in ``folder``."""
    from kiriskin.fe import crease as C
    from kiriskin.fe.runner import Ccx

    out = {}
    if "law" in which:
        test = law_run(folder)
        out["law"] = C.law_markdown(test) + "\n" + comparison_markdown(test.k)
        out["_law"] = test
    if "uncut" in which:
        uncut = law_run(folder, uncut=True)
        out["uncut"] = C.law_markdown(uncut)
        out["_uncut"] = uncut
    if "convergence" in which:
        conv = C.convergence(C.Crease(), Ccx(folder=folder))
        out["convergence"] = C.convergence_markdown(conv)
        out["_convergence_runs"] = conv
    if "study" in which:
        study = C.parameter_study(Ccx(folder=folder))
        out["study"] = C.study_markdown(study)
        out["_study_runs"] = study
    if "ends" in which:
        ends = ends_runs(folder)
        out["ends"] = C.ends_markdown(ends)
        out["_ends_runs"] = ends
    if "yield" in which:
        runs = C.stress_runs(C.Crease(), Ccx(folder=folder))
        runs += C.stress_runs(C.Crease(dash=0.0), Ccx(folder=folder / "uncut"), sizes=C.CONVERGENCE_SIZES[1:2])
        out["yield"] = C.yield_markdown(runs)
        out["_yield_runs"] = runs
    if "round" in which:
        pairs = C.round_runs(C.Crease(), Ccx(folder=folder))
        out["round"] = C.round_markdown(pairs)
        out["_round_runs"] = [t for pair in pairs for t in pair if t is not None]
    return out


def figure(test, uncut, path: Path = FIGURE) -> None:
    """Moment per length against the fold: the perforated crease and the uncut strip (FE), the uncut
    strip's exact ``D φ / w``, the perforated crease's linear fit and its bracket."""
    import numpy as np
    from matplotlib.figure import Figure

    from kiriskin.figures import save_figure

    c = test.crease
    lo, hi = c.bounds()
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    a = np.degrees(test.angle)
    phi = np.linspace(0, test.angle[-1], 50)
    ax.plot(np.degrees(phi), uncut.crease.k_plate * phi, "k-", lw=1, label="uncut, exact D φ / w")
    ax.plot(np.degrees(uncut.angle), uncut.moment, "ko", ms=3, label="uncut, CalculiX")
    ax.plot(a, test.moment, "C0o-", ms=3, label=f"perforated (dash {c.dash:g} / pitch {c.pitch:g} mm), CalculiX")
    ax.plot(np.degrees(phi), test.k * phi, "C0--", lw=1, label=f"linear fit k = {test.k:.4f} N/rad")
    ax.fill_between(np.degrees(phi), lo * phi, hi * phi, color="C0", alpha=0.12, label="plate-theory bracket")
    ax.set_xlabel("fold angle φ (°)")
    ax.set_ylabel("moment per length m (N·mm/mm)")
    ax.set_title(f"crease t = {c.t:g} mm, w = {c.width:g} mm, kerf {c.kerf:g} mm, PETG")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def replace_blocks(text: str, blocks: dict) -> str:
    for key, table in blocks.items():
        if key.startswith("_"):
            continue
        begin, end = f"<!-- crease-{key}:begin -->\n", f"<!-- crease-{key}:end -->"
        text = text[:text.index(begin) + len(begin)] + table + text[text.index(end):]
    return text


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--keep", type=Path, default=None, help="keep the ccx runs in this folder")
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT / "src"))
    from kiriskin.fileio import atomic_open

    folder = args.keep or Path(tempfile.mkdtemp(prefix="kiriskin-crease-"))
    t0 = time.perf_counter()
    blocks = tables(folder)
    figure(blocks["_law"], blocks["_uncut"])
    text = replace_blocks(DOC.read_text(encoding="utf-8"), blocks)
    with atomic_open(DOC, "w", encoding="utf-8") as fh:
        fh.write(text)
    for key in KEYS:
        print(blocks[key])
    print("run times (s, ccx wall):")
    runs = [blocks["_law"], blocks["_uncut"],
            *[t for pair in blocks["_convergence_runs"] for t in pair if t is not None],
            *[t for v in blocks["_study_runs"].values() for t in v],
            *blocks["_ends_runs"], *blocks["_yield_runs"], *blocks["_round_runs"]]
    for t in runs:
        print(f"  size {t.size:g} pitches {t.n_pitch} ends {t.ends} nodes {t.n_nodes} "
              f"to {max(t.angle) * 57.29578:.0f} deg: "
              f"{t.seconds:.1f} s {'(completed)' if t.completed else '(stopped: ' + t.message + ')'}")
    print(f"total {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
