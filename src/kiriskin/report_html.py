"""The one-page report ``out/index.html``: the paper's results beside kiriskin's, figure by figure.

The last step of the main job (:func:`index_html_step`) reads what the other steps
wrote into ``out/`` (figures, JSON summaries, CSV tables) and computes the few
comparisons the paper gives numbers for with the library itself. Sections follow the
paper: Table 1, Fig. 4, Fig. 6 (a)–(d) with optima, Fig. 7 (unit cells), Fig. 8
(tubes), Fig. 9 (friction), crawling on foam and in sand (not in the paper; the locomotion
step's ``locomotion/crawl.json``), Fig. 11 (mechanisms), fabrication, errata.

Every number in a caption is either quoted from the paper (:data:`PAPER`, with its
place in the paper) or computed by kiriskin in this run; a difference is shown only
where both exist. A figure whose step did not run says so instead of showing anything.
The page is self-contained: inline style, figures next to it (relative links), no
network. :func:`build_fast` runs a reduced main job (by default the catalogue step only)
for tests.

Hook for a predicted friction figure: when a step writes
``out/friction/predicted_friction.png`` (and optionally ``predicted_friction.json``,
a list of ``{"set", "anisotropy"}`` records), the Fig. 9 section shows it beside the lab
data and adds the predicted anisotropy to its table (:data:`PREDICTED_FRICTION`).
"""

from __future__ import annotations

import csv
import html
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from kiriskin import __version__
from kiriskin.fileio import atomic_open

#: Width (px) of the page's column (the CSS's ``max-width`` of the body): the most a figure without a
#: width of its own is shown at.
PAGE_WIDTH = 1100
#: Width (px) of a design's card on the page (two side by side).
CARD_WIDTH = 520
#: Width (px) of a mechanism-mode figure on the page (kiriskin.mechanism.plots.FIGSIZE reads there).
MODES_WIDTH = 720

#: Files of the predicted-friction hook (relative to ``out/``), see the module docstring.
PREDICTED_FRICTION = ("friction/predicted_friction.png", "friction/predicted_friction.json")

#: Numbers and claims quoted from the paper (Tohidvand et al. 2025), with their place.
PAPER = {
    "table1": {  # Table 1 (t:rep): w̄x, w̄y, ℓ̄1..4, λ1..4 and the label's meaning
        "SN": ((0, 0, (0.3,) * 4, (math.pi / 4,) * 4), "nu < 0"),
        "SP": ((0.3, 0, (0.3,) * 4, (math.pi / 4,) * 4), "nu > 0"),
        "AN": ((0, 0, (0.3,) * 4, (0.39, 1.15, 0.39, 0.39)), "nu < 0"),
        "AP": ((0, 0, (0.2, 0.7, 0.2, 0.7), (0.45, 0.85, 0.45, 0.45)), "nu > 0"),
        "NM": ((0, 0, (0.2, 0.4, 0.2, 0.2), (math.pi / 6, math.pi / 4, math.pi / 6, math.pi / 6)), "no mechanism"),
    },
    "a_wy_no_positive": 0.17,  # Section 3.2, study (a): "patterns with w̄y > 0.17 do not produce any positive strain"
    "a_area_peak_wy": 0.1,  # study (a): "the opening area has a maximum for values of w̄y around 0.1"
    "b_area_peak": {"l1": 0.3, "l2": 0.7},  # study (b): "ℓ̄1 = ℓ̄3 ≈ 0.3 and ℓ̄2 = ℓ̄4 ≈ 0.7"
    "c_choice": {"lam2": 1.15, "lam1": 0.39},  # study (c): the representative AN (a choice, not the optimum)
    "d_asym_peak": {"lam2": 0.85, "lam1": 0.2},  # study (d): "maximum asymmetry ... λ2 = 0.85 and all other ≈ 0.2"
    "fig11": (  # Appendix A / Fig. 11 (c)-(f) examples, w = 0
        ((0.40, 0.25, 0.34, 0.10), (math.pi / 4,) * 4, "none"),
        ((0.18, 0.28, 0.22, 0.16), (math.pi / 4,) * 4, "infinitesimal"),
        ((0.40, 0.25, 0.40, 0.25), (math.pi / 4,) * 4, "finite"),
        ((0.3,) * 4, (math.pi / 4, math.pi / 8, math.pi / 16, math.pi / 32), "finite"),
    ),
    "L_mm": 25.0, "substrate_mm": 0.05, "panels_mm": 0.5, "dot_pitch_mm": 1.0,  # Appendix C
    "tube_cells": (4, 5),  # cells around, along (Section 4)
    "friction_d": "3.2 mm",  # Appendix D.3 (an erratum, see docs/friction.md)
}

#: Errata kiriskin corrects (docs/geometry.md, maps.md, friction.md, lab.md; Table 1: this report's own reading).
ERRATA = (
    ("Eq. (B.2)", "has sqrt(ℓ² + h²)", "sqrt(ℓ² − h²), the tip's in-plane distance from the pivot (the paper's own "
     "closed form, Eq. 4, needs it)"),
    ("Appendix B", "lists the admissibility conditions of the top-right panel only",
     "the complete set (every corner of every panel); equal to the paper's for the symmetric family and for "
     "ℓ1 = ℓ3, ℓ2 = ℓ4, otherwise the paper's set admits some overlapping asymmetric designs"),
    ("Section 3.2, study (a)", "no positive εx for w̄y > 0.17 (read off the map)",
     "αx = 0 at w̄y = (1 − ℓ̄1 − ℓ̄3)/2 = 0.2 for ℓ̄ = 0.3 (closed form)"),
    ("Section 3.2, studies (c), (d)", "independent parameters λ2 and λ1 = λ2 = λ3", "λ1 = λ3 = λ4"),
    ("Appendix D, friction setup", "d = 3.2 mm, 'slightly larger than the maximum half diameter'",
     "d ≈ 3.2 cm: with L = 25 mm the octagon's apothem is 30.2 mm and its circumradius 32.7 mm"),
    ("Section 4 / appendices", "experimental setups referred to as Appendix B", "Appendix D"),
    ("Table 1", "AP listed under Fig. 6(c-2)", "Fig. 6(d-1) (the caption of Fig. 6 and the text of study (d))"),
)

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:0 auto;padding:0 16px 40px;color:#222;line-height:1.45}
h1{margin-bottom:0}h2{border-bottom:1px solid #ccc;padding-bottom:2px;margin-top:34px}
.sub{color:#666}nav a{margin-right:10px}
table{border-collapse:collapse;margin:8px 0;font-size:13px}th,td{border:1px solid #ddd;padding:3px 7px;text-align:left}
th{background:#f3f3f3}td.num{font-variant-numeric:tabular-nums;text-align:right}
figure{display:inline-block;margin:8px 8px 8px 0;vertical-align:top;max-width:100%}
figure img{max-width:100%;border:1px solid #eee}figcaption{font-size:12px;color:#444;max-width:520px}
.missing{color:#8a5300;background:#fff4e0;padding:4px 8px;border-radius:4px;font-size:13px}
.synthetic{color:#b3261e;font-weight:600}.ok{color:#1b6e33}.bad{color:#b3261e}.hook{border:1px dashed #999;padding:6px 10px}
code{background:#f5f5f5;padding:0 3px}
"""


def _e(s) -> str:
    return html.escape(str(s))


def _f(v, d: int = 4) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return "—" if not math.isfinite(v) else f"{v:.{d}f}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_f(x, d) for x in v)
    return _e(v)


@dataclass(frozen=True)
class Row:
    """One line of a comparison table: paper value, kiriskin value, their difference."""

    quantity: str
    paper: object
    kiriskin: object
    note: str = ""

    @property
    def difference(self):
        if isinstance(self.paper, (int, float)) and isinstance(self.kiriskin, (int, float)) \
                and not isinstance(self.paper, bool) and not isinstance(self.kiriskin, bool):
            return float(self.kiriskin) - float(self.paper)
        return None


def comparison_table(rows: Sequence[Row]) -> str:
    body = "".join(
        f"<tr><td>{_e(r.quantity)}</td><td class=num>{_f(r.paper)}</td><td class=num>{_f(r.kiriskin)}</td>"
        f"<td class=num>{_f(r.difference)}</td><td>{_e(r.note)}</td></tr>" for r in rows)
    return ("<table class=comparison><tr><th>quantity</th><th>paper</th><th>kiriskin</th>"
            f"<th>difference</th><th>note</th></tr>{body}</table>")


def _table(head: Sequence[str], rows: Sequence[Sequence]) -> str:
    h = "".join(f"<th>{_e(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td class=num>{_f(c)}</td>" if not isinstance(c, str) else f"<td>{c}</td>"
                                 for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


class _Page:
    """Collects sections; knows ``out`` to link figures relative to the page."""

    def __init__(self, out: Path):
        self.out = out
        self.parts: list[str] = []
        self.toc: list[tuple[str, str]] = []
        self.links: list[str] = []

    def section(self, anchor: str, title: str) -> None:
        self.toc.append((anchor, title))
        self.parts.append(f'<h2 id="{anchor}">{_e(title)}</h2>')

    def add(self, fragment: str) -> None:
        self.parts.append(fragment)

    def p(self, text: str) -> None:
        self.parts.append(f"<p>{text}</p>")

    def missing(self, what: str) -> None:
        self.parts.append(f'<p class="missing">{_e(what)}</p>')

    def figure(self, rel: str, caption: str, *, width: int | None = None) -> bool:
        """A figure next to the page; its PDF (same stem) is linked when the step wrote one."""
        path = self.out / rel
        if not path.is_file():
            self.missing(f"figure {rel} was not produced in this run (its demo step did not run)")
            return False
        pdf = path.with_suffix(".pdf")
        extra = f' <a href="{_e(pdf.relative_to(self.out).as_posix())}">PDF</a>' if pdf.is_file() else ""
        w = f' width="{width}"' if width else ""
        self.links.append(rel)
        self.parts.append(f'<figure><a href="{_e(rel)}"><img src="{_e(rel)}" alt="{_e(rel)}"{w}></a>'
                          f"<figcaption>{caption}{extra}</figcaption></figure>")
        return True

    def link(self, rel: str, text: str | None = None) -> str:
        if not (self.out / rel).exists():
            return f"<span class=missing>{_e(rel)} (not produced in this run)</span>"
        self.links.append(rel)
        return f'<a href="{_e(rel)}">{_e(text or rel)}</a>'

    def html(self) -> str:
        nav = "".join(f'<a href="#{a}">{_e(t.split(":")[0])}</a>' for a, t in self.toc)
        return ("<!doctype html>\n<html lang=en><head><meta charset=utf-8>"
                "<meta name=viewport content='width=device-width, initial-scale=1'>"
                "<title>kiriskin: the paper, reproduced</title><link rel=icon href='data:,'>"
                f"<style>{_CSS}</style></head><body>"
                "<h1>kiriskin: the paper, reproduced</h1>"
                "<p class=sub>Tohidvand, White, Khosravi, Celli, “Tailoring asymmetry for anisotropic friction in "
                "kirigami metamaterial skins with pop-up folding hinges”, Int. J. Mech. Sci. 296, 110258 (2025) — "
                f"beside kiriskin {_e(__version__)}. Written by <code>make demo</code>; every kiriskin number was "
                "computed in this run. Interactive: <code>kiriskin explore</code>.</p>"
                f"<nav>{nav}</nav>" + "\n".join(self.parts) + "</body></html>\n")


def _json(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _jsonl(path: Path) -> list[dict] | None:
    if not path.is_file():
        return None
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def _csv(path: Path) -> list[dict] | None:
    if not path.is_file():
        return None
    with path.open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


# ------------------------------------------------------------------ sections
def _table1(pg: _Page) -> None:
    from kiriskin import catalogue
    from kiriskin.report import design_record

    pg.section("table1", "Table 1: representative designs")
    pg.p("The paper's Table 1 gives the parameters of its five representative designs and labels them by the "
         "sign of ν and the presence of a global mechanism. kiriskin's catalogue holds the same parameters; its "
         "state of maximum positive εx (normalised, θ in rad) is computed here and checked against each label.")
    rows = []
    for name, ((wx, wy, l, lam), expect) in PAPER["table1"].items():
        d = catalogue.get(name)
        same = np.allclose([d.wx, d.wy, *d.l, *d.lam], [wx, wy, *l, *lam], rtol=0, atol=1e-12)
        r = design_record(d)
        got = ("no mechanism" if not r["mechanism"] else "nu < 0" if (r["nu"] or 0) < 0 else "nu > 0")
        ok = got == expect
        rows.append([name, d.family, _f((d.wx, d.wy), 2), _f(d.l, 2), _f(d.lam, 4),
                     f"<span class={'ok' if same else 'bad'}>{'equal' if same else 'DIFFERENT'}</span>",
                     r["theta_star"], r["eps_x"], r["eps_y"], r["nu"], _f(r["h"], 3), _f(r["A"], 3),
                     _e(expect), f"<span class={'ok' if ok else 'bad'}>{_e(got)}</span>"])
    pg.add(_table(["label", "family", "w̄x, w̄y", "ℓ̄1..4", "λ1..4", "parameters vs paper", "θ*", "εx", "εy",
                   "ν", "h̄1..4", "Ā1..4", "paper label", "kiriskin"], rows))
    pg.p("NM has no global mechanism (ℓ̄2 ≠ ℓ̄4): its closed-form values describe no real motion, as the paper "
         "says. Full catalogue: " + pg.link("catalogue.md") + ", " + pg.link("catalogue.csv") + ".")


def _fig4(pg: _Page) -> None:
    from kiriskin import catalogue
    from kiriskin.kinematics import design_state

    pg.section("fig4", "Fig. 4: kinematics of one cell")
    d = catalogue.get("FIG4")
    th = np.linspace(0.0, min(d.lam), 401)
    s = design_state(d, th)
    inc_x = bool(np.all(np.diff(s.eps_x) > 0))
    dec_y = bool(np.all(np.diff(s.eps_y) < 0))
    nu_pos = bool(np.all(s.nu[1:] > 0))
    rows = [Row("θ range ends at the smallest λ (λ4)", "λ4 = π/16 = 0.1963", float(min(d.lam))),
            Row("εx increases monotonically over the range", "yes", inc_x),
            Row("εy decreases monotonically over the range", "yes", dec_y),
            Row("ν > 0 throughout", "yes", nu_pos)]
    pg.add(comparison_table(rows))
    pg.figure("designs/FIG4.png", "Paper Fig. 4 design (diamond cuts, all hinge angles different): flat cell, "
              "3D snapshots, εx, εy, h̄, Ā vs θ. The paper shows the same curves (Fig. 4(d)) without numbers.")


def _wy_threshold() -> tuple[float, float]:
    """Study (a) at w̄x = 0: the w̄y where positive εx ends (root of αx, Eq. 2) and the w̄y of the largest Ā.

    The root comes from the pivot diagonal's angle (brentq), not from a map; the area peak from a fine
    1-D sweep of the closed-form state of maximum εx over the admissible designs.
    """
    from scipy.optimize import brentq

    from kiriskin.admissibility import admissible
    from kiriskin.kinematics import diagonals, max_strain_state

    l = np.full(4, 0.3)  # noqa: E741
    root = brentq(lambda wy: float(diagonals(0.0, wy, l)[2]), 0.0, 0.5, xtol=1e-14)
    wy = np.linspace(0.0, 0.5, 5001)
    L4 = np.broadcast_to(l, (wy.size, 4))
    lam = np.full((wy.size, 4), math.pi / 4)
    m = max_strain_state(0.0, wy, L4, lam)
    pos = m.positive & admissible("symmetric", 0.0, wy, L4, lam)
    A = np.where(pos, m.A[:, 0], -np.inf)
    return float(root), float(wy[int(np.argmax(A))])


def _wx_spread(path: Path) -> float | None:
    """Largest (max − min) of εx along w̄x over the admissible, positive points of each w̄y row."""
    if not path.is_file():
        return None
    from kiriskin.maps.store import open_map

    ds = open_map(path)
    ok = (ds["admissible"] & ds["positive"]).transpose("wy", "wx").values
    ex = ds["eps_x"].transpose("wy", "wx").values
    rows = [ex[j][ok[j]] for j in range(ex.shape[0]) if ok[j].sum() > 1]
    return float(max(r.max() - r.min() for r in rows)) if rows else None


def _fig6(pg: _Page) -> None:
    pg.section("fig6", "Fig. 6: design maps (a)–(d) and their optima")
    pg.p("Each map is read at the θ of maximum positive εx; black points are inadmissible, grey ones undefined "
         "(as in the paper). The optima are computed by kiriskin (grid refinement + SLSQP, admissible designs "
         "with the global mechanism and positive εx).")
    opt = {r["study"]: r for r in (_json(pg.out / "maps" / "optima.json") or [])}
    wy_max, wy_area = _wy_threshold()
    for key, title in (("a", "slit openings w̄x, w̄y (ℓ̄ = 0.3, λ = π/4)"),
                       ("b", "hinge lengths ℓ̄1 = ℓ̄3, ℓ̄2 = ℓ̄4 (w = 0, λ = π/4)"),
                       ("c", "hinge angles λ2, λ1 = λ3 = λ4 (w = 0, ℓ̄ = 0.3)"),
                       ("d", "hinge angles λ2, λ1 = λ3 = λ4 (w = 0, ℓ̄ = (0.2, 0.7, 0.2, 0.7))")):
        name = f"study-{key}"
        o = opt.get(name)
        pg.add(f"<h3>({key}) {_e(title)}</h3>")
        rows = []
        if key == "a":
            spread = _wx_spread(pg.out / "maps" / f"{name}.nc")
            if spread is not None:
                rows.append(Row("spread of max εx along w̄x at fixed w̄y (admissible points of the map)", 0.0,
                                spread, "paper: 'w̄x does not affect the maximum strain along x'"))
            rows += [Row("w̄y where positive εx ends (w̄x = 0)", PAPER["a_wy_no_positive"], wy_max,
                         "erratum: the closed form gives αx = 0 at w̄y = 0.2; the paper read 0.17 off its map"),
                     Row("w̄y of the largest opening area Ā (w̄x = 0)", PAPER["a_area_peak_wy"], wy_area,
                         "paper: 'around 0.1'")]
        if o is not None:
            p = o["params"]
            at = ", ".join(f"{k} = {v:.4f}" for k, v in p.items())
            if key == "b":
                rows += [Row("ℓ̄1 = ℓ̄3 at the largest Ā2", PAPER["b_area_peak"]["l1"], p.get("l1")),
                         Row("ℓ̄2 = ℓ̄4 at the largest Ā2", PAPER["b_area_peak"]["l2"], p.get("l2"), "paper: '≈'")]
            if key == "c":
                rows += [Row("λ2 (paper: its chosen AN; kiriskin: max Ā2 − Ā4 with ν < 0)", PAPER["c_choice"]["lam2"],
                             p.get("lam2"), "the paper picks AN, not the optimum (λ1 kept larger for extensibility)"),
                         Row("λ1 = λ3 = λ4", PAPER["c_choice"]["lam1"], p.get("lam1"), "as above")]
            if key == "d":
                rows += [Row("λ2 at the largest Ā2 − Ā4 (ν > 0)", PAPER["d_asym_peak"]["lam2"], p.get("lam2")),
                         Row("λ1 = λ3 = λ4 there", PAPER["d_asym_peak"]["lam1"], p.get("lam1"), "paper: '≈ 0.2'")]
            rows.append(Row(f"optimum: max {o['maximize']}" + (f" s.t. {', '.join(o['subject_to'])}"
                                                               if o["subject_to"] else ""), None, o["value"],
                            f"at {at}; ν = {_f(o['nu'], 3)}, εx = {_f(o['eps_x'])} ({o['method']})"))
        else:
            pg.missing(f"optimum of {name} not computed in this run (maps step did not run)")
        if rows:
            pg.add(comparison_table(rows))
        pg.figure(f"maps/{name}.png", f"kiriskin's maps of study ({key}): max εx, εy, ν, h̄1..4, Ā1..4 and the "
                  "asymmetries at θ*. Paper: Fig. 6(" + key + "). " + _nu_rule())
    reps = (("a-1", "SN"), ("a-2", "SP"), ("c-1", "AN"), ("d-1", "AP"))
    pg.add("<h3>Representative cells (Fig. 6 a-1, a-2, c-1, d-1)</h3>")
    for panel, name in reps:
        pg.figure(f"designs/{name}_card.png", f"Fig. 6({panel}): {name} (Table 1), flat and folded at θ*; "
                  f"the whole figure: {pg.link(f'designs/{name}.png', f'designs/{name}.png')}.", width=CARD_WIDTH)
    pg.p("Tables: " + pg.link("maps/optima.md") + "; labelled data: " +
         ", ".join(pg.link(f"maps/study-{k}.nc") for k in "abcd") + " (open them in the explorer's map view).")


def _nu_rule() -> str:
    """How the maps colour ν (:data:`kiriskin.maps.plots.NU_RANGE_PERCENTILE`), said under each map."""
    from kiriskin.maps.plots import NU_RANGE_PERCENTILE

    return (f"ν is coloured on ± the {NU_RANGE_PERCENTILE:g}th percentile of |ν| over the panel's defined points, "
            "symmetric about 0: ν diverges where εx → 0, and the larger |ν| take the end colours (the colour bar's "
            "arrows).")


def _closed_form_error(rows: list[dict], name: str) -> float | None:
    """Largest |εx − Eq. 3 at the measured θ| along a simulated cell path."""
    from kiriskin import catalogue
    from kiriskin.kinematics import design_state

    if not rows:
        return None
    th = np.array([float(r.get("theta_rad", r.get("theta"))) for r in rows])  # theta_rad since units in names
    ex = np.array([float(r["eps_x"]) for r in rows])
    s = design_state(catalogue.get(name), th)
    err = np.abs(ex - s.eps_x)
    return float(np.nanmax(err)) if np.isfinite(err).any() else None


def _fig7(pg: _Page) -> None:
    pg.section("fig7", "Fig. 7: representative unit cells")
    pg.p("The paper compares analytical, FE and experimental strains and pop-up heights vs θ for SN, SP, AN, AP "
         "and simulates NM (no mechanism) with FE only; it gives no numbers. kiriskin shows its closed form, its "
         "bar-and-hinge simulator (periodic cell) and the caliper reduction of the shipped lab data.")
    lab = _json(pg.out / "lab" / "lab_summary.json")
    rows = []
    for name in ("SN", "SP", "AN", "AP", "NM"):
        sim = _csv(pg.out / "sim" / f"cell_{name}.csv")
        err = _closed_form_error(sim, name) if name != "NM" else None
        nu_end = None
        if sim:
            ex, ey = float(sim[-1]["eps_x"]), float(sim[-1]["eps_y"])
            nu_end = -ey / ex if ex else None
        cell = (lab or {}).get("cell", {}).get(name)
        rms = cell["rms_residual"].get("eps_x") if cell else None
        rows.append([name, err, nu_end, rms])
    pg.add(_table(["design", "simulator: max |εx − Eq. 3| along the path", "simulator: ν at the last step",
                   "lab (SYNTHETIC): rms(mean − model) of εx"], rows))
    pg.p("Paper, NM: 'mild auxeticity, but less than the similar pattern with mechanism' (AN); compare the ν "
         "column. Lab columns are <span class=synthetic>SYNTHETIC example data</span> shipped with kiriskin, not "
         "measurements.")
    for name in ("SN", "SP", "AN", "AP"):
        pg.figure(f"lab/cell_{name}.png", f"Fig. 7 ({name}) -3/-4: caliper means ± SD "
                  "(<span class=synthetic>SYNTHETIC</span>) beside the closed-form kinematics.", width=420)
    pg.figure("designs/NM_card.png", "Fig. 7(e-1): NM (ℓ̄2 ≠ ℓ̄4). Its closed-form values describe no real motion "
              "(no global mechanism); the simulator's NM column above is the physical answer. The whole figure: "
              f"{pg.link('designs/NM.png')}.", width=CARD_WIDTH)
    pg.figure("sim/sim_cells_stress_strain.png", "Fig. 7 (-5): simulated stress–strain of the periodic cells.")
    pg.figure("sim/sim_cells_kinematics.png", "Fig. 7 (-3, -4): simulated strains and pop-up heights vs θ beside "
              "the closed form.")


def _fig8(pg: _Page) -> None:
    pg.section("fig8", "Fig. 8: tubes")
    pg.p("The paper: tubes with stiffening panels follow the mechanism (regular force curves); tubes without "
         "panels buckle locally (jagged curves); cross sections bulge out for auxetic designs. No numbers.")
    tube = _csv(pg.out / "sim" / "tube_SN.csv")
    thin = _csv(pg.out / "sim" / "tube_SN_no_panels.csv")
    if tube:
        rad = float(tube[-1]["radial_mid_mm"])
        rows = [Row("SN tube with panels: mid-section radial displacement at the end (mm)", "bulges out (> 0)", rad),
                Row("SN tube with panels: force at the end (N)", None, float(tube[-1]["force_N"]),
                    f"at {float(tube[-1]['displacement_mm']):.2f} mm")]
        if thin:
            f = np.array([float(r["force_N"]) for r in thin])
            drops = int(np.sum(np.diff(f) < 0))
            rows.append(Row("SN thin skin without panels: force drops along the path", "jagged", drops,
                            f"{len(f)} steps to {float(thin[-1]['displacement_mm']):.2f} mm"))
        pg.add(comparison_table(rows))
    else:
        pg.missing("tube simulations not run in this build (simulator step)")
    from kiriskin.sim.report import DEMO_THIN_TUBE, DEMO_TUBE

    (na, nc, reach), (tna, tnc, treach) = DEMO_TUBE, DEMO_THIN_TUBE
    pg.figure("sim/sim_tube_force_displacement.png", "kiriskin's tube force–displacement, the demo's small, short "
              f"SN tubes: {na} × {nc} cells (along × around) with panels pulled {reach:g} mm (mechanism-like) and "
              f"{tna} × {tnc} cells of thin skin without panels pulled {treach:g} mm. The paper's Fig. 8(a) tubes "
              "are 5 × 4 cells pulled 20 mm; <code>make paper</code> (<code>kiriskin simulate --paper-tubes</code>) "
              "runs those into <code>out/paper/</code>, too long for the demo.")
    pg.figure("lab/tension_all.png", "Tension tests (<span class=synthetic>SYNTHETIC</span> example data): "
              "mean ± SD over trials beside the generating curve.")


def _fig9(pg: _Page) -> None:
    pg.section("fig9", "Fig. 9: friction")
    pg.p("The paper drags the opened tubes up and down a rough foam strip: stick-slip peaks, more frequent and "
         "larger mean force for the auxetic designs; the asymmetric designs differ between up and down. "
         "The lab data here are <span class=synthetic>SYNTHETIC examples</span> (kiriskin/data/lab), reduced by "
         "kiriskin's friction analysis; they stand in for the measurements until real data are loaded.")
    summary = _csv(pg.out / "lab" / "friction_summary.csv")
    predicted = _json(pg.out / PREDICTED_FRICTION[1]) or []
    pred = {r.get("set"): r.get("anisotropy") for r in predicted if isinstance(r, dict)}
    if summary:
        rows = [[r["set"], _num(r["up_mean_N"]), _num(r["down_mean_N"]), _num(r["anisotropy"]),
                 _num(r["anisotropy_ci95"]), _mean_count(r["peaks_up"]), _mean_count(r["peaks_down"]),
                 pred.get(r["set"])] for r in summary]
        pg.add(_table(["set", "up mean (N)", "down mean (N)", "anisotropy |down|/|up| (lab, SYNTHETIC)",
                       "± 95% CI", "peaks per stroke up (mean)", "peaks per stroke down (mean)",
                       "predicted anisotropy"], rows))
        if predicted:
            pg.p(_predicted_words(predicted))
    else:
        pg.missing("friction data not reduced in this run (lab step)")
    _findings(pg)
    pg.figure("lab/friction_all.png", "Force vs displacement of every trial (<span class=synthetic>SYNTHETIC"
              "</span>). Paper: Fig. 9(a)–(d).")
    pg.figure("lab/friction_anisotropy.png", "Anisotropy mean |down| / mean |up| with its uncertainty "
              "(<span class=synthetic>SYNTHETIC</span>).")
    if (pg.out / PREDICTED_FRICTION[0]).is_file():
        pg.figure(PREDICTED_FRICTION[0], "Predicted friction (kiriskin's friction model) beside the lab data.")
        for rel in _present(pg, "friction", "tube_*.png"):  # each predicted tube's own trace
            name = Path(rel).stem.removeprefix("tube_")
            pg.figure(rel, f"{_e(name)}: the predicted drag of the tube, force on the rod vs travel, both strokes "
                      "(kiriskin friction, the demo's stroke).", width=900)
        for rel in _present(pg, "friction", "map_*.png"):
            pg.figure(rel, "A friction map: the periodic strip's predicted friction over the grid of paper study (d) "
                      "(anisotropy, up, down and normal force); not a figure of the paper. Hatched: the skin cannot "
                      "open there (its hinge angles, near 0, stop it short of the tube's opening), so no friction of "
                      "an opened skin is shown.", width=1000)
    else:
        pg.add(f'<p class="hook">Predicted friction: <b>not available in this build</b>. The friction model is '
               f'separate work; when its demo step writes <code>{PREDICTED_FRICTION[0]}</code> (and '
               f'<code>{PREDICTED_FRICTION[1]}</code>), this section shows the prediction beside the lab data and '
               f'fills the "predicted anisotropy" column.</p>')


def _findings(pg: _Page) -> None:
    """The paper's six friction findings as the demo's friction step scored them (``friction/findings.json``)."""
    doc = _json(pg.out / "friction" / "findings.json")
    if not isinstance(doc, dict) or not isinstance(doc.get("findings"), list):
        return
    pg.p(f"<b>The paper's findings, scored.</b> {_e(str(doc.get('caption', '')))} Orientation: "
         f"{_e(str(doc.get('orientation', '')))}. Each verdict is kiriskin's model against the paper's words "
         "(docs/friction.md, kiriskin.friction.findings).")
    rows = [[_e(str(r.get("number"))), _e(str(r.get("finding"))),
             _e(str(r.get("evidence") or "") + (f" ({r['source']})" if r.get("source") else "")),
             f"<b>{_e(str(r.get('verdict')))}</b>"] for r in doc["findings"] if isinstance(r, dict)]
    pg.add(_table(["#", "the paper found", "kiriskin", "verdict"], rows))


def _present(pg: _Page, folder: str, pattern: str) -> list[str]:
    """The files of ``out/folder`` matching ``pattern`` that a step wrote, as page-relative paths, in order."""
    return [p.relative_to(pg.out).as_posix() for p in sorted((pg.out / folder).glob(pattern)) if p.is_file()]


def _predicted_words(predicted: Sequence[dict]) -> str:
    """What the predicted column is and is not: its models and strokes, and that the lab rows beside it
    are generated, so a prediction on the other side of 1 from them is no verdict on the model."""
    models = sorted({str(r.get("model")) for r in predicted if isinstance(r, dict) and r.get("model")})
    strokes = sorted({float(r["stroke_mm"]) for r in predicted if isinstance(r, dict) and _num(r.get("stroke_mm"))})
    text = "The predicted column comes from kiriskin's friction model"
    if models:
        text += " (" + ", ".join(_e(m) for m in models) + ")"
    if strokes:
        text += (", its tubes dragged " + " and ".join(f"{v:g}" for v in strokes) + " mm per stroke: the demo's short "
                 "drag. The paper's strokes, and the README's example, are 30 mm, and the predicted anisotropy depends "
                 "on the stroke, so those runs give other values for the same design (docs/friction.md)")
    return (text + ". The lab rows are <span class=synthetic>SYNTHETIC</span> examples, not measurements: where a "
            "prediction and a lab row sit on opposite sides of 1, the model and the generated data disagree, and no "
            "test decides between them.")


def _mean_count(s):
    """A mean count over trials as a count reads: ``6`` when whole, ``6.5`` otherwise (not ``6.0000``)."""
    v = _num(s)
    if v is None:
        return None
    return int(round(v)) if abs(v - round(v)) < 1e-9 else f"{v:.1f}"


def _num(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


#: The locomotion step's summary (relative to ``out/``); its figures are named in it, beside it.
CRAWL_JSON = "locomotion/crawl.json"
#: Width (px) of each crawl map on the page: the two media side by side.
CRAWL_MAP_WIDTH = 520


def _crawling(pg: _Page) -> None:
    """Crawling on foam and in sand: the locomotion step's table of the paper's designs, its two study
    maps side by side, which designs crawl best in each medium and the key assumptions
    (``locomotion/crawl.json``)."""
    pg.section("crawl", "Crawling: foam and sand")
    doc = _json(pg.out / CRAWL_JSON)
    if not isinstance(doc, dict) or not isinstance(doc.get("runs"), list) or not isinstance(doc.get("media"), dict):
        pg.missing(f"{CRAWL_JSON} was not produced in this run (the locomotion step did not run)")
        return
    media, tol = doc["media"], _num(doc.get("zero_motion_tol"))
    pg.p("Not a result of the paper: kiriskin's reduced crawl (<code>kiriskin crawl</code>, docs/locomotion.md) turns "
         "each skin's predicted friction into the net displacement of a crawling robot per actuator stroke "
         "(efficiency: displacement over stroke, + towards +x), for the paper's designs on the friction model's foam "
         "and buried in sand. Files: " + pg.link("locomotion/crawl.md") + ", " + pg.link(CRAWL_JSON) + ".")
    rows = []
    for name in doc.get("designs", []):
        mine = {r.get("medium_key"): r for r in doc["runs"] if isinstance(r, dict) and r.get("design") == name}
        if not mine:
            continue
        row = [_e(name), _f(next(iter(mine.values())).get("stroke_mm"), 2)]
        for key in media:
            r = mine.get(key)
            if r is None:
                row.append("—")
            elif r.get("direction") is None:
                row.append("no motion" + (f" (|efficiency| &lt; {tol:g})" if tol is not None else ""))
            else:
                row.append(f"{_g(r.get('efficiency'))} ({_g(r.get('displacement_per_cycle_mm'))} mm per cycle, "
                           f"{_e(r['direction'])})")
        rows.append(row)
    pg.add(_table(["design", "stroke (mm)"] + [str(m.get("label", k)) for k, m in media.items()], rows))
    pg.p(_crawl_words(doc))
    m = doc.get("map") if isinstance(doc.get("map"), dict) else {}
    for key, rel in (m.get("figures") or {}).items():
        label = media.get(key, {}).get("label", key)
        pg.figure(f"locomotion/{rel}", f"The crawl's efficiency over the grid of paper {_e(m.get('study'))} at "
                  f"{_e(m.get('resolution'))} points per axis: {_e(label)} (blue towards −x, red towards +x; black: "
                  "inadmissible; grey: no crawl, the design has no mechanism).", width=CRAWL_MAP_WIDTH)
    notes = [a for a in doc.get("key_assumptions", []) if isinstance(a, str)]
    if notes:
        pg.add("<p><b>Assumptions.</b></p><ul>" + "".join(f"<li>{_e(a)}</li>" for a in notes) + "</ul>")


def _g(v) -> str:
    """A small signed number as it reads: three significant digits (``−0.00821``), or — when not a number."""
    x = _num(v)
    return "—" if x is None else f"{x:.3g}".replace("-", "−")


def _crawl_words(doc: dict) -> str:
    """One sentence: the best design of each compared medium, among the paper's designs and over the map, and
    whether they are the same (``best``, ``same_best`` and ``map`` of ``crawl.json``)."""
    media = doc.get("media", {})
    m = doc.get("map") if isinstance(doc.get("map"), dict) else {}
    parts, compared = [], []
    for where, best, same, coords in (("among the paper's designs", doc.get("best"), doc.get("same_best"), ()),
                                      (f"over {_e(m.get('study'))}'s grid", m.get("best"), m.get("same_best"),
                                       tuple(m.get("dims", ())))):
        if not (isinstance(best, dict) and isinstance(same, dict) and len(same.get("media", ())) == 2):
            continue
        compared = compared or list(same["media"])
        found = [_crawl_best(best.get(k), coords) for k in same["media"]]
        parts.append(f"{where}, {found[0]} and {found[1]}: {_crawl_same(same)}")
    if not parts:
        return "The best designs of the media were not recorded in this run."
    names = " and ".join(_e(media.get(k, {}).get("label", k)) for k in compared)
    return f"<b>Best on {names}</b>, by the largest |efficiency|: " + "; ".join(parts) + "."


def _crawl_best(best, coords: Sequence[str]) -> str:
    """A medium's best design (its name, or its coordinates on the map) with its efficiency and direction."""
    if not isinstance(best, dict):
        return "no design that moves"
    where = ", ".join(f"{_e(c)} = {_g(best.get(c))}" for c in coords) if coords else _e(best.get("design"))
    return f"{where} ({_g(best.get('efficiency'))} per stroke, {_e(best.get('direction'))})"


def _crawl_same(same: dict) -> str:
    if same.get("same") is None:
        return "nothing to compare, as one medium moves no design"
    if not same["same"]:
        return "not the same designs"
    return "the same design, " + ("going the same way" if same.get("same_direction") else "but going the other way")


def _fig11(pg: _Page, *, verdicts: bool = True) -> None:
    pg.section("fig11", "Fig. 11: mechanisms")
    pg.p("Paper: the pivots-only truss has a finite global mechanism iff ℓ̄1 = ℓ̄3 and ℓ̄2 = ℓ̄4 (any λi); "
         "kiriskin classifies by SVD of the compatibility matrix, prestress stability and continuation "
         "(docs/mechanism.md).")
    if verdicts:
        from kiriskin.design import Design
        from kiriskin.mechanism.design import design_verdict

        rows = []
        for l, lam, paper in PAPER["fig11"]:  # noqa: E741
            v = design_verdict(Design("asymmetric", 0.0, 0.0, l, lam))
            note = "" if v.verdict == paper else (
                "differs: m = 0, the smallest kept singular value is ~1e-3 of the largest, 13 orders above "
                "round-off; a rank decision at a loose tolerance gives the paper's verdict (docs/mechanism.md)")
            rows.append(Row(f"ℓ̄ = {_f(l, 2)}, λ = {_f(lam, 4)}", paper, v.verdict, note))
        pg.add(comparison_table(rows))
    maps = _json(pg.out / "mechanism" / "maps.json")
    if maps:
        n = maps["n"]
        na, nb = maps.get("n_of", {}).get("a", n), maps.get("n_of", {}).get("b", n)
        c = maps["counts"]
        rows = [Row(f"(a) lengths 0.1–0.4, {na}⁴ designs: finite mechanisms", na * na, c["a"].get("finite"),
                    "paper's rule: exactly the ℓ̄1 = ℓ̄3, ℓ̄2 = ℓ̄4 points"),
                Row(f"(b) angles π/32–π/4, ℓ̄ = 0.3, {nb}⁴ designs: finite mechanisms", nb ** 4, c["b"].get("finite"),
                    "paper: 'hinge angles can all be chosen independently'")]
        one = maps.get("counts_single_cell")
        if one:
            rows.append(Row(f"(a) {na}⁴ designs: infinitesimal, periodic cell / isolated single cell",
                            "pink points (count not given)",
                            f"{c['a'].get('infinitesimal')} / {one['a'].get('infinitesimal')}",
                            "single cell on rollers: non-parallelogram designs where the periodic cell has no "
                            "mechanism (docs/mechanism.md)"))
        pg.add(comparison_table(rows))
    else:
        pg.missing("nested mechanism maps not computed in this run (mechanism step)")
    pg.figure("mechanism/fig11a.png", "Fig. 11(a): nested map over ℓ̄1..4 (finite / infinitesimal / none), "
              "periodic cell and isolated single cell side by side; the paper's examples (c)-(e) circled.")
    pg.figure("mechanism/fig11b.png", "Fig. 11(b): nested map over λ1..4 at ℓ̄ = 0.3, both boundary conditions; "
              "example (f) circled.")
    ver = _json(pg.out / "mechanism" / "verdicts.json")
    if ver:
        pg.add(_table(["design", "verdict", "local mechanisms", "m", "s", "reason"],
                      [[_e(r["name"]), _e(r["verdict"]), r["local_mechanisms"], r["m"], r["s"], _e(r["reason"])]
                       for r in ver]))
        pg.p("Paper Fig. 10: one local mechanism per pop-up (12 for its truss), the global one only without the "
             "pop-ups (a hierarchy).")
    pg.figure("mechanism/modes_SN.png", "Paper Fig. 10(e): SN's pivots-only truss, its mechanism mode and a "
              "self-stress.", width=MODES_WIDTH)
    others = [rel for rel in _present(pg, "mechanism", "modes_*.png") if rel != "mechanism/modes_SN.png"]
    if others:
        pg.add("<details><summary>The other designs' pivots-only trusses (mechanism mode, self-stress)</summary>")
        for rel in others:
            pg.figure(rel, f"{_e(Path(rel).stem.removeprefix('modes_'))}: pivots-only truss, its first mechanism "
                      "mode and first self-stress.", width=MODES_WIDTH)
        pg.add("</details>")
    pg.figure("mechanism/path_AP.png", "The finite mechanism followed by continuation (AP): εx, εy along the "
              "path over Eq. (3) — a second route to the closed form.", width=420)


def _fabrication(pg: _Page) -> None:
    from kiriskin.fab.layout import tube_section

    pg.section("fab", "Fabrication (Appendix C)")
    sec = tube_section(PAPER["L_mm"], PAPER["tube_cells"][0])
    rows = [Row("panel size L (mm)", PAPER["L_mm"], PAPER["L_mm"], "kiriskin's default for cut files"),
            Row("perforation pitch (mm)", PAPER["dot_pitch_mm"], 1.0, "kiriskin default --pitch"),
            Row("tube: cells around × along", "4 × 5", "4 × 5"),
            Row("octagon apothem at L = 25 mm (mm)", None, sec["apothem"], "see the erratum on d"),
            Row("octagon circumradius at L = 25 mm (mm)", None, sec["circumradius"])]
    pg.add(comparison_table(rows))
    fab = _json(pg.out / "fab" / "fab_summary.json")
    if fab:
        pg.add(_table(["design", "cell: size (mm)", "cut (mm)", "perforated (mm)", "tube skin: size (mm)",
                       "cut (mm)", "parts"],
                      [[name, f"{e['cell']['width_mm']:.1f} × {e['cell']['height_mm']:.1f}",
                        e["cell"]["cut_length_mm"], e["cell"]["perforation_length_mm"],
                        f"{e['tube']['width_mm']:.1f} × {e['tube']['height_mm']:.1f}", e["tube"]["cut_length_mm"],
                        e["tube"]["pieces"]] for name, e in fab.items()]))
    pg.figure("fab/an_cell.gif", "AN cell folding from flat to θ* (rigid panels, pop-ups up). 3D meshes of a "
              f"3 × 3 sheet at θ*: {pg.link('fab/an_sheet.glb', 'AN')}, {pg.link('fab/ap_sheet.glb', 'AP')} (glTF).",
              width=260)
    gifs = [rel for rel in _present(pg, "fab", "*.gif") if rel != "fab/an_cell.gif"]
    if gifs:
        pg.add("<details><summary>The other animations</summary>")
        for rel in gifs:
            pg.figure(rel, f"{_e(Path(rel).stem)}: folding from flat to θ* (rigid panels).", width=260)
        pg.add("</details>")
    for name in ("sn", "ap"):
        if not (pg.out / "fab" / f"{name}_cell.svg").is_file():
            pg.missing(f"cut files of {name.upper()} were not produced in this run (fabrication step)")
            continue
        for what, width, title in (("cell", 320, "cell substrate (paper Fig. C(a))"),
                                   ("tube", 560, "tube skin with end strips and tabs (paper Fig. C(d))")):
            rel = _cut_preview(pg.out, name, what)
            pg.figure(rel, f"{name.upper()} {title}: cuts red, perforated fold lines blue (a screen preview); "
                      f"laser files {pg.link(f'fab/{name}_{what}.svg', 'SVG')}, "
                      f"{pg.link(f'fab/{name}_{what}.dxf', 'DXF')} (mm).", width=width)


def _cut_preview(out: Path, name: str, what: str) -> str:
    """A screen preview of a cut layout (hairline strokes at any zoom) in ``out/report/``; its path."""
    from kiriskin import catalogue
    from kiriskin.fab import layout as lay

    d = catalogue.get(name)
    layout = lay.cell_layout(d, L=PAPER["L_mm"]) if what == "cell" else lay.tube_layout(d, L=PAPER["L_mm"])
    w, h = layout.width_mm, layout.height_mm
    colour = {"CUT": "#d00000", "PERFORATE": "#0030d0", "PANELS": "#008000", "ENGRAVE": "#000000"}
    items = []
    for layer, lines in layout.layers.items():
        for pl in lines:
            pts = " ".join(f"{x:.3f},{h - y:.3f}" for x, y in pl.points)
            tag = "polygon" if pl.closed else "polyline"
            items.append(f'<{tag} points="{pts}" fill="none" stroke="{colour.get(layer, "#444")}" '
                         'stroke-width="1" vector-effect="non-scaling-stroke"/>')
    svg = (f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:.3f} {h:.3f}" width="{w:.3f}mm" '
           f'height="{h:.3f}mm"><rect width="100%" height="100%" fill="white"/>{"".join(items)}</svg>\n')
    rel = f"report/{name}_{what}_preview.svg"
    (out / "report").mkdir(parents=True, exist_ok=True)
    with atomic_open(out / rel, encoding="utf-8") as fh:
        fh.write(svg)
    from kiriskin.fab import writers

    writers.write(layout, out / Path(rel).with_suffix(".pdf"))  # the preview's PDF: the cut file's
    return rel


def _errata(pg: _Page) -> None:
    pg.section("errata", "Errata kiriskin corrects")
    pg.add(_table(["where", "the paper", "kiriskin (checked)"], [[_e(a), _e(b), _e(c)] for a, b, c in ERRATA]))
    pg.p("Sources: the project's docs/geometry.md, maps.md, friction.md and lab.md; the Table 1 entry from the "
         "paper's own Fig. 6 caption.")


def _files(pg: _Page) -> None:
    pg.section("files", "All files")
    pg.p("Every file of this run is listed in " + pg.link("index.md") + " (by step).")


SECTIONS = (_table1, _fig4, _fig6, _fig7, _fig8, _fig9, _crawling, _fig11, _fabrication, _errata, _files)


def write_index_html(out_dir: str | Path, *, mechanism_verdicts: bool = True) -> Path:
    """Write ``out_dir/index.html`` from what the main job's steps wrote (atomic)."""
    out = Path(out_dir)
    pg = _Page(out)
    for section in SECTIONS:
        if section is _fig11:
            section(pg, verdicts=mechanism_verdicts)
        else:
            section(pg)
    path = out / "index.html"
    with atomic_open(path, encoding="utf-8") as fh:
        fh.write(pg.html())
    return path


def index_html_step(out_dir: Path) -> list[Path]:
    """Main-job step (last): the one-page report ``index.html``."""
    return [write_index_html(out_dir)]


#: The reduced main job of :func:`build_fast`: the catalogue (Table 1, Fig. 4, the cells' figures).
FAST_STEPS: tuple[str, ...] = ("kiriskin.report:catalogue_step", "kiriskin.report:index_step")


def build_fast(out_dir: str | Path, steps: tuple[str, ...] = FAST_STEPS) -> Path:
    """A reduced report for tests: the given main-job steps only, then ``index.html``.

    Sections whose steps did not run say so; the Fig. 11 verdicts (a few seconds) are skipped.
    """
    import importlib

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    from kiriskin.figures import pdf_beside

    for dotted in steps:  # each a main-job step ``module:function(out_dir) -> files``
        module_name, func_name = dotted.split(":")
        with pdf_beside():  # as the demo runs its steps
            getattr(importlib.import_module(module_name), func_name)(out)
    return write_index_html(out_dir, mechanism_verdicts=False)
