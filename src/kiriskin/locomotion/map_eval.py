"""The ``"crawl"`` map evaluator: the reduced crawl's stride at every point, on the foam or in sand.

A thin adapter from the map machinery (flat arrays of the ten normalised parameters) to
:func:`kiriskin.locomotion.crawl.crawl` on each point's friction table, the same table and crawl
``kiriskin crawl DESIGN`` runs (uniform strain, :data:`~kiriskin.locomotion.crawl.SECTIONS`
sections), at a stroke of ``stroke_fraction`` of each design's mechanism range:

* ``medium = "foam"``: the periodic strip's table (:func:`~kiriskin.locomotion.table.strip_tables`),
  every admissible design of a block at its ten openings in **one** batched strip solve; ``basis``
  its ratio (``load``, the default: a skin under its own weight on the flat Coulomb foam, which
  does not crawl — efficiency ~0; ``gap``: the strip's fixed-gap anisotropy);
* ``medium = "sand"``: RFT's drag of the tube buried with its axis at ``depth_mm`` in a bed of
  scale ``zeta`` (:func:`~kiriskin.locomotion.table.sand_table` over the openings the stroke
  reaches), a few tenths of a second per design (building the opened tube's mesh).

``basis`` applies to the foam only, ``depth_mm`` and ``zeta`` to the sand only: given with the
other medium they are refused by name. ``zeta`` scales both directions' drag alike, so it changes
no stride (kept for the record of the map). ``cycles``: the reduced model's table depends on the
opening only, so every cycle repeats the first exactly (tested): the default 1 cycle gives the
stride of any number.

=========================  =======  ==============================================================
variable                   units    meaning
=========================  =======  ==============================================================
admissible                 1        no panel/flap overlap (complete condition set)
efficiency                 1        net displacement per cycle over the stroke (+: towards +x)
displacement_per_cycle_mm  mm       net displacement per cycle (+x forward)
anchor_fraction_extend     1        anchor from the rear (fraction of L) in extension, stroke mean
anchor_fraction_contract   1        the same in contraction
stroke_mm                  mm       the stroke: ``stroke_fraction`` of the range ``εx* L``
=========================  =======  ==============================================================

NaN where the design is inadmissible, has no global mechanism or no positive εx, where the strip
gives no table, or (sand) where ``depth_mm`` is not beyond the opened tube's outer radius (the
skin would stick out of the sand); such points are logged.
"""

from __future__ import annotations

import logging
from functools import partial
from typing import Mapping

import numpy as np

from kiriskin.errors import AnalysisError, DesignError, KiriskinError
from kiriskin.friction import sand as S
from kiriskin.locomotion import crawl as C
from kiriskin.locomotion import table as T
from kiriskin.maps.registry import Evaluator, Option, Variable, admissible_points, register

log = logging.getLogger(__name__)

#: Points per block: one batched strip solve of ten openings per design (about half a second of
#: solve per design on the foam), or a few seconds of meshes in sand.
BLOCK_POINTS: int = 16
#: The stroke fraction's range: (0, 1] of the mechanism range.
STROKE_FRACTION_MAX: float = 1.0

CRAWL_VARIABLES: dict[str, Variable] = {
    "admissible": Variable("bool", "1", "admissible: no panel or flap overlap (complete condition set)"),
    "efficiency": Variable("float64", "1", "net displacement per cycle over the stroke (reduced crawl, + towards +x)",
                           "Δ/δ"),
    "displacement_per_cycle_mm": Variable("float64", "mm", "net displacement per cycle of the reduced crawl (+x)",
                                          "Δ"),
    "anchor_fraction_extend": Variable("float64", "1", "anchor's place from the rear in extension (fraction of L, "
                                       "mean over the stroke)", "s*/L"),
    "anchor_fraction_contract": Variable("float64", "1", "anchor's place from the rear in contraction (fraction of "
                                         "L, mean over the stroke)", "s'/L"),
    "stroke_mm": Variable("float64", "mm", "actuator stroke: stroke_fraction of the mechanism range eps_x* L", "δ"),
}


def _number(name: str, low: float, high: float | None, value: str) -> str:
    """``value`` as a number in ``(low, high]`` (``high`` None: no bound), canonical; else an error naming ``name``."""
    cond = f"a number > {low:g}" + ("" if high is None else f" and <= {high:g}")
    try:
        v = float(value)
    except ValueError:
        raise KiriskinError(f"evaluator option {name!r} of 'crawl' must be {cond}, got {value!r}") from None
    if not (np.isfinite(v) and v > low and (high is None or v <= high)):
        raise KiriskinError(f"evaluator option {name!r} of 'crawl' must be {cond}, got {value!r}")
    return format(v, ".15g")


#: Options of one medium only.
FOAM_OPTIONS: tuple[str, ...] = ("basis",)
SAND_OPTIONS: tuple[str, ...] = ("depth_mm", "zeta")

CRAWL_OPTIONS: dict[str, Option] = {
    "medium": Option(("foam", "sand"), "the ground: the strip's flat foam, or dry sand (the tube buried, RFT)"),
    "basis": Option(T.BASES, "foam only: the strip's friction ratio, load (the skin's weight; ~0 on flat foam) or "
                             "gap (the fixed-gap anisotropy)"),
    "depth_mm": Option((format(S.DEPTH_MM, "g"),), "sand only: depth of the tube's axis below the surface, mm",
                       parse=partial(_number, "depth_mm", 0.0, None)),
    "zeta": Option((format(S.ZETA, "g"),), "sand only: the sand's RFT scale, N/cm^3 (scales the drag, not the stride)",
                   parse=partial(_number, "zeta", 0.0, None)),
    "stroke_fraction": Option((format(C.DEFAULT_STROKE_FRACTION, "g"),),
                              "the stroke as a fraction (0, 1] of each design's mechanism range",
                              parse=partial(_number, "stroke_fraction", 0.0, STROKE_FRACTION_MAX)),
    "cycles": Option(("1", "2", "3", "5", "10"), "cycles of the crawl (every cycle repeats the first exactly)"),
}


def check_options(given: Mapping[str, str]) -> None:
    """The options of one medium are refused with the other, by name."""
    medium = given.get("medium", CRAWL_OPTIONS["medium"].default)
    other = FOAM_OPTIONS if medium == "sand" else SAND_OPTIONS
    wrong = [k for k in other if k in given]
    if wrong:
        own = "foam" if medium == "sand" else "sand"
        raise KiriskinError(f"evaluator option(s) {wrong} of 'crawl' apply to medium={own} only, not to "
                            f"medium={medium}: drop them or set medium={own}")


def crawl_points(family: str, p: Mapping[str, np.ndarray], Lx: float = 1.0, Ly: float = 1.0, *,
                 medium: str = "foam", basis: str = "load", depth_mm: str = CRAWL_OPTIONS["depth_mm"].default,
                 zeta: str = CRAWL_OPTIONS["zeta"].default,
                 stroke_fraction: str = CRAWL_OPTIONS["stroke_fraction"].default,
                 cycles: str = CRAWL_OPTIONS["cycles"].default) -> dict[str, np.ndarray]:
    """The ``"crawl"`` evaluator (see the module docstring)."""
    out, adm, adm_designs = admissible_points(family, p, Lx, Ly, CRAWL_VARIABLES)
    frac, n_cycles = float(stroke_fraction), int(cycles)
    idx, designs, strokes = [], [], []
    for i, design in zip(adm, adm_designs):
        try:
            T.require_mechanism(design)
        except AnalysisError:
            continue
        idx.append(int(i))
        designs.append(design)
        strokes.append(frac * C.stroke_range_mm(design))
    if not idx:
        return out
    if medium == "foam":
        tables = T.strip_tables(designs, basis=basis)
    else:
        bed = S.Sand(zeta=float(zeta), depth_mm=float(depth_mm))
        tables = []
        for design, stroke in zip(designs, strokes):
            try:
                tables.append(T.sand_table(design, bed, theta_top=T.theta_of_stroke(design, stroke)))
            except (DesignError, AnalysisError) as exc:  # the depth check, a tube that cannot be meshed
                tables.append(exc)
    for i, design, stroke, table in zip(idx, designs, strokes, tables):
        if isinstance(table, KiriskinError):
            log.warning("crawl of %s at this map point skipped: %s", design.label(), table)
            continue
        r = C.crawl(design, table, stroke, cycles=n_cycles)
        out["efficiency"][i] = r.efficiency
        out["displacement_per_cycle_mm"][i] = r.displacement_per_cycle_mm
        out["anchor_fraction_extend"][i] = r.anchor_fraction_extend
        out["anchor_fraction_contract"][i] = r.anchor_fraction_contract
        out["stroke_mm"][i] = r.stroke_mm
    return out


CRAWL = register(Evaluator(
    "crawl", crawl_points, CRAWL_VARIABLES,
    "reduced crawl of the 5 x 4 tube: net displacement per actuator stroke, on the strip's foam or buried in sand",
    block_points=BLOCK_POINTS,
    read_at="uniform strain from rest to stroke_fraction of the mechanism range (kiriskin.locomotion.crawl)",
    options=CRAWL_OPTIONS, check=check_options,
    plot=("efficiency", "displacement_per_cycle_mm", "anchor_fraction_extend")))
