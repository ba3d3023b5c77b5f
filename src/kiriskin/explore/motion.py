"""The explorer's friction and crawl endpoints: ``/api/friction`` and ``/api/crawl`` (``query -> dict``).

A query names a design as for every endpoint of :mod:`kiriskin.explore.api` (``design=NAME`` or
the design-file keys) and adds its own arguments:

* ``/api/friction``: ``medium`` = ``foam`` (default; the periodic strip,
  :func:`kiriskin.friction.strip.predict_strip`) or ``sand`` (the buried tube,
  :func:`kiriskin.friction.sand.predict_sand`); ``open`` the tube's opening (mm, default
  :data:`~kiriskin.friction.params.OPEN_MM`); in sand ``depth`` (mm) and ``zeta`` (N/cm³); on foam
  ``ensemble`` (samples of :func:`kiriskin.friction.ensemble.predict_ensemble`, at most
  :data:`MAX_ENSEMBLE`; 0, the default, none) and ``seed``.
* ``/api/crawl``: ``medium`` as above; ``basis`` = ``load`` | ``gap`` (foam only, the strip's
  ratio, :func:`kiriskin.locomotion.table.strip_table`), ``stroke`` (mm, default half the mechanism
  range), ``cycles`` (1 to :data:`MAX_CYCLES`), ``depth`` and ``zeta`` (sand only). On foam the
  answer is exactly the object ``kiriskin crawl DESIGN --json [--basis B] [--stroke S] [--cycles N]``
  prints (the same table, the same :func:`kiriskin.locomotion.crawl.crawl`, the same
  :meth:`~kiriskin.locomotion.crawl.CrawlResult.summary`), and in sand that of ``kiriskin crawl DESIGN
  --medium sand --json [--depth D] [--zeta Z] ...`` (:func:`kiriskin.locomotion.table.sand_table` up to
  the opening the stroke reaches).

An argument of the other medium is refused by name (``depth`` with the foam, ``basis`` or
``ensemble`` in sand), as the CLI refuses ``--depth`` without ``--medium sand``; so is an unknown
one. A design that cannot be dragged or crawl — inadmissible, without the global mechanism, or
whose cells do not lengthen as they open — is not an error (the page shows it, as ``/api/state``
shows such designs flat): the answer has every key with ``None`` values and ``reason`` says why.

Answers are cached per (design, medium, arguments) in small LRU caches (:data:`CACHE_SIZE`
entries), and the crawl's friction table per (design, medium, basis, sand) on its own, so that a
slider moved back and forth, or a new stroke or cycle count, does not rebuild the table. A cached
answer is the same object each time: callers must not change it.
"""

from __future__ import annotations

import functools
import math
import re
from typing import Mapping

from kiriskin.design import Design
from kiriskin.errors import AnalysisError, DesignError, bad_value
from kiriskin.explore.api import _choice, _design_from, _flat, _int, _number

#: The media of both endpoints (:mod:`kiriskin.friction.medium`).
MEDIA: tuple[str, ...] = ("foam", "sand")
DEFAULT_MEDIUM = "foam"
#: Arguments of ``/api/friction`` and ``/api/crawl`` besides the design's.
FRICTION_KEYS: tuple[str, ...] = ("medium", "open", "depth", "zeta", "ensemble", "seed")
CRAWL_KEYS: tuple[str, ...] = ("medium", "basis", "stroke", "cycles", "depth", "zeta")
#: Arguments of the sand only, of the foam's friction only, of the foam's crawl only.
SAND_KEYS: tuple[str, ...] = ("depth", "zeta")
FOAM_FRICTION_KEYS: tuple[str, ...] = ("ensemble", "seed")
FOAM_CRAWL_KEYS: tuple[str, ...] = ("basis",)
#: The sand's parameters (:class:`kiriskin.friction.sand.Sand`) under their query names.
SAND_ARGS: dict[str, str] = {"depth_mm": "depth", "zeta": "zeta"}
#: Most samples of an ensemble: each is one strip solve (about 65 ms for one design), so 16 keep the
#: answer near a second; more is the CLI's job (``kiriskin friction D --strip --ensemble N``).
MAX_ENSEMBLE: int = 16
#: Most crawl cycles (about 5 ms each once the table exists).
MAX_CYCLES: int = 100
#: Entries of each LRU cache.
CACHE_SIZE: int = 64

#: The keys of a crawl's record (:meth:`kiriskin.locomotion.crawl.CrawlResult.summary`), for the answer
#: of a design that cannot crawl (tested against the record).
CRAWL_RECORD_KEYS: tuple[str, ...] = ("design", "medium", "stroke_mm", "cycles", "displacement_per_cycle_mm",
                                      "efficiency", "direction", "anchor_fraction_extend",
                                      "anchor_fraction_contract", "speed_mm_s", "assumptions")
#: The keys of a friction answer per medium (besides ``reason``).
FRICTION_RECORD_KEYS: dict[str, tuple[str, ...]] = {
    "foam": ("design", "medium", "theta", "open_mm", "up_N", "down_N", "anisotropy", "steady", "shares",
             "normal_N", "interval", "assumptions", "warnings"),
    "sand": ("design", "medium", "theta", "open_mm", "depth_mm", "zeta", "up_N", "down_N", "anisotropy",
             "shares", "lift_N", "interval", "assumptions", "warnings"),
}


# ------------------------------------------------------------------ arguments
def _positive(q: Mapping[str, str], key: str, default: float, unit: str) -> float:
    if key not in q:
        return float(default)
    v = _number(q[key])
    if not (isinstance(v, float) and math.isfinite(v) and v > 0):
        raise bad_value(key, f"a number > 0 and finite ({unit})", q[key])
    return v


def _count(q: Mapping[str, str], key: str, default: int, low: int, high: int, what: str) -> int:
    if key not in q:
        return int(default)
    v = _int(q[key])
    if not (isinstance(v, int) and low <= v <= high):
        raise bad_value(key, f"an integer {low} <= {key} <= {high} ({what})", q[key])
    return v


def _refuse(q: Mapping[str, str], keys, medium: str, owner: str) -> None:
    given = [k for k in keys if k in q]
    if given:
        verb, them = ("applies", "it") if len(given) == 1 else ("apply", "them")
        raise DesignError(f"{', '.join(given)} {verb} to medium={owner} only, not to medium={medium}: drop {them} or "
                          f"ask for medium={owner}")


def _as_query(exc: DesignError) -> DesignError:
    """The sand's parameter named as the query names it (``depth_mm`` → ``depth``)."""
    return DesignError(re.sub(r"^(depth_mm|zeta) must", lambda m: SAND_ARGS[m[1]] + " must", str(exc)))


def _sand(q: Mapping[str, str]):
    from kiriskin.friction.sand import DEPTH_MM, ZETA, Sand

    depth = _positive(q, "depth", DEPTH_MM, "mm, the tube's axis below the surface")
    zeta = _positive(q, "zeta", ZETA, "N/cm^3, the sand's RFT scale")
    try:
        return Sand(zeta=zeta, depth_mm=depth)
    except DesignError as exc:
        raise _as_query(exc) from None


def _medium(q: Mapping[str, str], foam_only) -> str:
    medium = _choice(q, "medium", MEDIA, DEFAULT_MEDIUM)
    if medium == "foam":
        _refuse(q, SAND_KEYS, "foam", "sand")
    else:
        _refuse(q, foam_only, "sand", "foam")
    return medium


def unusable(design: Design) -> str | None:
    """Why ``design`` has no opened skin to drag or crawl (``None``: it has one)."""
    from kiriskin.admissibility import check
    from kiriskin.kinematics import design_max_state

    rep = check(design)
    if not rep.admissible:
        return ("inadmissible design (panels and hinges overlap): violated "
                + ", ".join(r.id for r in rep.violated))
    if not design.has_global_mechanism:
        return ("no global mechanism (l1 = l3 and l2 = l4 do not both hold): the skin cannot open rigidly, so "
                "there is no opened skin to drag or to crawl with")
    if not bool(design_max_state(design).positive):
        return "no positive εx: the cells do not lengthen as they open, so the tube has no opening"
    return None


def _json(v):
    from kiriskin.cli._common import jsonable

    return jsonable(v)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


# ------------------------------------------------------------------ /api/friction
def _foam_assumptions(setup) -> list[str]:
    from kiriskin.friction.strip import ASSUMPTIONS

    drag = setup.drag
    return list(ASSUMPTIONS) + [
        f"contact at the drag test's defaults: mu_s {drag.mu:g}, mu_k {drag.mu_kinetic:g}, {drag.foam} foam of "
        f"{drag.foam_modulus:g} MPa over {drag.foam_thickness:g} mm, indentation {setup.indentation_mm:g} mm "
        "(docs/friction.md)"]


def _interval(design: Design, setup, n: int, seed: int) -> dict:
    """The anisotropy's distribution over ``n`` samples of the unknowns (:mod:`kiriskin.friction.ensemble`),
    the opening's range scaled to the asked opening (the default ±10 % of the rod's 20 mm)."""
    from kiriskin.friction import ensemble as E
    from kiriskin.friction.params import OPEN_MM

    unknowns = E.Unknowns()
    k = setup.drag.open_mm / OPEN_MM
    unknowns = unknowns.with_(open_mm=E.Range(unknowns.open_mm.low * k, unknowns.open_mm.high * k))
    res = E.predict_ensemble([design], unknowns, n=n, seed=seed, base=setup)
    s = res.stats()[0]
    return {"mean": _finite(s.mean), "lo95": _finite(s.low), "hi95": _finite(s.high), "p_below_1": _finite(s.below),
            "p_even": _finite(s.even), "samples": s.samples, "valid": s.valid, "seed": seed,
            "varied": list(res.spec_dict()["varied"])}


def _empty(keys, **known) -> dict:
    return {k: known.get(k) for k in keys}


@functools.lru_cache(maxsize=CACHE_SIZE)
def _friction_foam(design: Design, open_mm: float, ensemble: int, seed: int) -> dict:
    from kiriskin.admissibility import flat_panel_edge
    from kiriskin.friction.params import DragSetup
    from kiriskin.friction.strip import StripSetup, predict_strip

    keys = FRICTION_RECORD_KEYS["foam"]
    setup = StripSetup(drag=DragSetup(open_mm=open_mm))
    why = unusable(design)
    if why is None:
        flat = flat_panel_edge(design)
        if flat is not None:
            why = (f"at the admissibility limit ({', '.join(flat.ids)}: margin {flat.margin:.3g}): a panel edge of "
                   "no length, no strip model")
    if why is not None:
        return dict(_empty(keys, design=design.label(), medium="foam", open_mm=open_mm), reason=why)
    r = predict_strip([design], setup)
    rec = r.to_dicts()[0]
    out = {"design": rec["design"], "medium": "foam", "theta": rec["theta"], "open_mm": open_mm,
           "up_N": rec["up_N"], "down_N": rec["down_N"], "anisotropy": rec["anisotropy"], "steady": rec["steady"],
           "shares": {"up": rec["share_up"], "down": rec["share_down"]},
           "normal_N": {"up": _finite(r.normal_up_N[0]), "down": _finite(r.normal_down_N[0])},
           "interval": _interval(design, setup, ensemble, seed) if ensemble else None,
           "assumptions": _foam_assumptions(setup), "warnings": list(r.warnings), "reason": None}
    if out["anisotropy"] is None:
        out["reason"] = "the strip's solve did not converge for this design (no prediction)"
    return _json(out)


@functools.lru_cache(maxsize=CACHE_SIZE)
def _friction_sand(design: Design, open_mm: float, sand) -> dict:
    from kiriskin.friction.sand import predict_sand

    why = unusable(design)
    if why is not None:
        return dict(_empty(FRICTION_RECORD_KEYS["sand"], design=design.label(), medium="sand", open_mm=open_mm,
                           depth_mm=sand.depth_mm, zeta=sand.zeta), reason=why)
    try:
        r = predict_sand(design, sand, open_mm=open_mm)
    except DesignError as exc:
        raise _as_query(exc) from None
    out = {"design": design.label(), "medium": "sand", "theta": r.theta, "open_mm": open_mm,
           "depth_mm": sand.depth_mm, "zeta": sand.zeta, "up_N": r.up_N, "down_N": r.down_N,
           "anisotropy": _finite(r.anisotropy), "shares": {"up": dict(r.share_up), "down": dict(r.share_down)},
           "lift_N": {"up": r.vertical_up_N, "down": r.vertical_down_N}, "interval": None,
           "assumptions": list(r.assumptions), "warnings": list(r.warnings), "reason": None}
    return _json(out)


def friction(query: Mapping) -> dict:
    """``GET /api/friction``: the design's up/down drag, anisotropy and shares on foam or in sand
    (module docstring); ``interval`` the anisotropy's distribution when ``ensemble`` > 0 (foam)."""
    from kiriskin.friction.params import OPEN_MM

    q = _flat(query)
    d = _design_from(q, FRICTION_KEYS)
    medium = _medium(q, FOAM_FRICTION_KEYS)
    open_mm = _positive(q, "open", OPEN_MM, "mm, the tube's opening")
    if medium == "sand":
        return _friction_sand(d, open_mm, _sand(q))
    n = _count(q, "ensemble", 0, 0, MAX_ENSEMBLE, "samples of the strip's unknowns; 0: none")
    if "seed" in q and not n:
        raise bad_value("seed", "given with ensemble >= 1 (the ensemble's seed)", q["seed"])
    seed = _count(q, "seed", 0, 0, 2**32 - 1, "the ensemble's seed")
    return _friction_foam(d, open_mm, n, seed)


# ------------------------------------------------------------------ /api/crawl
@functools.lru_cache(maxsize=CACHE_SIZE)
def _table(design: Design, medium: str, basis: str, sand, theta_top: float | None):
    """The crawl's friction table, as ``kiriskin crawl`` builds it: the strip's on foam, in sand the
    buried tube's drag up to the opening the stroke reaches (``theta_top``)."""
    from kiriskin.locomotion import table as T

    if medium == "sand":
        try:
            return T.sand_table(design, sand, theta_top=theta_top)
        except DesignError as exc:  # a depth not below the opened tube's outer radius
            raise _as_query(exc) from None
    return T.strip_table(design, basis=basis)


@functools.lru_cache(maxsize=CACHE_SIZE)
def _crawl(design: Design, medium: str, basis: str, stroke_mm: float | None, cycles: int, sand) -> dict:
    from kiriskin.locomotion import crawl as C

    why = unusable(design)
    if why is not None:
        return dict(_empty(CRAWL_RECORD_KEYS, design=design.label(), medium=medium, cycles=cycles), reason=why)
    stroke = None if stroke_mm is None else C.check_stroke(design, stroke_mm, name="stroke")
    from kiriskin.locomotion import table as T

    top = (T.theta_of_stroke(design, C.default_stroke_mm(design) if stroke is None else stroke)
           if medium == "sand" else None)
    try:
        table = _table(design, medium, basis, sand, top)
    except AnalysisError as exc:  # the strip gave too few openings: no table
        return dict(_empty(CRAWL_RECORD_KEYS, design=design.label(), medium=medium, cycles=cycles),
                    reason=str(exc).splitlines()[0])
    res = C.crawl(design, table, stroke, cycles=cycles)
    return _json(res.summary(design.label(), table.medium))


def crawl(query: Mapping) -> dict:
    """``GET /api/crawl``: the reduced crawl's record (``kiriskin crawl --json``) on foam or in sand."""
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    q = _flat(query)
    d = _design_from(q, CRAWL_KEYS)
    medium = _medium(q, FOAM_CRAWL_KEYS)
    basis = _choice(q, "basis", T.BASES, "load")
    stroke = _positive(q, "stroke", math.nan, "mm, the actuator's stroke") if "stroke" in q else None
    cycles = _count(q, "cycles", C.CYCLES, 1, MAX_CYCLES, "extension-contraction cycles")
    sand = _sand(q) if medium == "sand" else None
    return _crawl(d, medium, basis if medium == "foam" else "", stroke, cycles, sand)


# ------------------------------------------------------------------ caches
_CACHES = (_friction_foam, _friction_sand, _table, _crawl)


def cache_info() -> dict:
    """Hits, misses and sizes of the caches (name -> ``functools`` cache info)."""
    return {f.__name__.lstrip("_"): f.cache_info()._asdict() for f in _CACHES}


def cache_clear() -> None:
    """Empty every cache (benchmarks time cold calls so)."""
    for f in _CACHES:
        f.cache_clear()
