"""Admissibility: the conditions under which panels and flaps do not overlap (paper Appendix B.2; docs/geometry.md).

At every corner ``V`` of every panel, the hinge facing ``V`` cuts the corner along its
fold line, which meets the other edge through ``V`` at ``R``. The design is admissible
iff ``R`` never passes the next pivot along that edge::

    (w + ℓ) tan λ  <=  L_edge - w' - ℓ'          (corner condition)
    ℓ tan λ        <=  L_edge - w' - ℓ'          (flap condition, implied when w >= 0)

with ``w, ℓ, λ`` of the facing hinge and ``w', ℓ'`` of the hinge on the other edge.
Condition identifiers are ``PANEL-CORNER`` (``TR-SW`` …), flap ones end in ``-b``.
Identical conditions (the symmetric family repeats each four times) are evaluated
once and reported under every identifier that shares them.

The paper's Appendix B lists the top-right panel's conditions only
(:func:`paper_margins`, identifiers ``B1`` … ``B12``). It equals the complete set for
the symmetric family and for ``ℓ1 = ℓ3, ℓ2 = ℓ4``; for other asymmetric designs it
admits some overlapping ones.

All functions broadcast over arrays of designs (absolute lengths; hinge arrays have a
trailing axis of 4). The polygon-overlap route that checks this is
:mod:`kiriskin.overlap`.

>>> from kiriskin import catalogue
>>> check(catalogue.get("AP")).admissible
True
>>> check(catalogue.get("AP").with_(lam=(0.45, 0.9, 0.45, 0.45))).violated[0].id
'TR-NW'
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kiriskin.batch import first_true_last, flatten, for_blocks
from kiriskin.design import Design, design_args, is_design
from kiriskin.errors import InadmissibleDesignError
from kiriskin.geometry import CORNERS, HINGES, PANELS, hinge_types
from kiriskin.tolerances import ABS_LENGTH_TOL, PANEL_EDGE_RTOL

_EDGE_NAME = ("Lx", "Ly")


@dataclass(frozen=True, kw_only=True)
class ConditionSpec:
    """One (deduplicated) admissibility condition of a family."""

    ids: tuple[str, ...]  # every panel-corner identifier that has this condition
    kind: str  # "corner" or "flap"
    t: int  # type (1..4) of the facing hinge
    w: int  # 0: opening wx, 1: wy (of the facing hinge's vertex)
    t_next: int
    w_next: int
    edge: int  # 0: the other edge has length Lx, 1: Ly
    hinge: int  # index in HINGES of the facing hinge (first corner)
    corner: tuple[float, float]

    @property
    def id(self) -> str:
        return self.ids[0]

    def formula(self) -> str:
        w = ("wx", "wy")[self.w] + " + " if self.kind == "corner" else ""
        return (f"({w}l{self.t})·tan(lam{self.t}) <= {_EDGE_NAME[self.edge]} - "
                f"{('wx', 'wy')[self.w_next]} - l{self.t_next}")


@lru_cache(maxsize=None)
def conditions(family: str) -> tuple[ConditionSpec, ...]:
    """The complete, deduplicated condition list of a family (corner ones first)."""
    types = hinge_types(family)
    specs: dict[tuple, list[str]] = {}
    first: dict[tuple, tuple[int, tuple]] = {}
    for kind in ("corner", "flap"):
        for c in CORNERS:
            k, j = c.hinge, c.next_hinge
            key = (kind, int(types[k]), int(HINGES[k].opening == "wy"), int(types[j]),
                   int(HINGES[j].opening == "wy"), c.edge_axis)
            cid = f"{PANELS[c.panel]}-{c.label}" + ("-b" if kind == "flap" else "")
            specs.setdefault(key, []).append(cid)
            first.setdefault(key, (k, c.corner))
    return tuple(ConditionSpec(ids=tuple(ids), kind=key[0], t=key[1], w=key[2], t_next=key[3], w_next=key[4], edge=key[5],
                               hinge=first[key][0], corner=first[key][1])
                 for key, ids in specs.items())


@lru_cache(maxsize=None)
def _index_arrays(family: str):
    cs = conditions(family)
    as_arr = lambda attr: np.array([getattr(c, attr) for c in cs])  # noqa: E731
    return (as_arr("t") - 1, as_arr("w"), as_arr("t_next") - 1, as_arr("w_next"), as_arr("edge"),
            np.array([c.kind == "corner" for c in cs]))


def margins(family: str, wx=None, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0):  # noqa: E741
    """Margins ``rhs - lhs`` of every condition of :func:`conditions` (last axis).

    Positive or zero: satisfied. Absolute lengths; broadcasts over designs. ``family``
    may instead be a :class:`~kiriskin.design.Design` or :class:`~kiriskin.design.Designs`
    (then the other arguments are not given).
    """
    if is_design(family):
        family, wx, wy, l, lam, Lx, Ly = design_args(family, absolute=True)  # noqa: E741
    t, wk, tn, wn, edge, corner = _index_arrays(family)
    l = np.asarray(l, dtype=float)  # noqa: E741
    lam = np.asarray(lam, dtype=float)
    W = np.stack(np.broadcast_arrays(np.asarray(wx, float), np.asarray(wy, float)), axis=-1)
    E = np.stack(np.broadcast_arrays(np.asarray(Lx, float), np.asarray(Ly, float)), axis=-1)
    reach = l[..., t] + np.where(corner, W[..., wk], 0.0)
    lhs = reach * np.tan(lam)[..., t]  # one tangent per hinge type, not per condition
    rhs = E[..., edge] - W[..., wn] - l[..., tn]
    return rhs - lhs


def paper_margins(wx, wy, l, lam, Lx=1.0, Ly=1.0):  # noqa: E741
    """Margins of the paper's Appendix-B conditions B1..B12 (last axis, in that order)."""
    l = np.asarray(l, dtype=float)  # noqa: E741
    lam = np.asarray(lam, dtype=float)
    wx, wy, Lx, Ly = (np.asarray(v, dtype=float) for v in (wx, wy, Lx, Ly))
    l1, l2, l3, l4 = (l[..., i] for i in range(4))
    t1, t2, t3, t4 = (np.tan(lam[..., i]) for i in range(4))
    with np.errstate(divide="ignore"):
        out = [
            Lx - l4 - (l1 + wy) * t1 - wx,
            Lx - l2 - (l3 + wy) * t3 - wx,
            Ly - l1 - (l2 + wx) * t2 - wy,
            Ly - l3 - (l4 + wx) * t4 - wy,
            Ly - wy - (l2 + wx) * t2 - l1,
            Lx - wx - (l3 + wy) * t3 - l2,
            Ly - wy - (l4 + wx) * t4 - l3,
            Lx - wx - (l1 + wy) * t1 - l4,
            np.arctan2(Lx - l4 - wx, l1) - lam[..., 0],
            np.arctan2(Ly - l1 - wy, l2) - lam[..., 1],
            np.arctan2(Lx - l2 - wx, l3) - lam[..., 2],
            np.arctan2(Ly - l3 - wy, l4) - lam[..., 3],
        ]
    return np.stack(np.broadcast_arrays(*out), axis=-1)


_CHUNK = 16_384

PAPER_IDS = tuple(f"B{i}" for i in range(1, 13))


def _tol(Lx, Ly, atol):
    return atol * np.maximum(np.asarray(Lx, float), np.asarray(Ly, float))


def classify(family: str, wx=None, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0, *,  # noqa: E741
             atol: float = ABS_LENGTH_TOL):
    """``(admissible, first_violation)`` from one evaluation of the margins.

    A condition holds when its margin is ``>= -atol · max(Lx, Ly)``; ``first_violation``
    indexes :func:`conditions` (``-1`` when admissible). ``family`` may be a design or
    a :class:`~kiriskin.design.Designs` instead (no other positional arguments then).
    """
    if is_design(family):
        family, wx, wy, l, lam, Lx, Ly = design_args(family, absolute=True)  # noqa: E741
    f = flatten(wx, wy, l, lam, Lx, Ly)
    ok = np.empty(f.n, dtype=bool)
    code = np.empty(f.n, dtype=np.int64)

    def run(s, e):
        m = margins(family, *f.block(s, e))
        bad = m < -_tol(f.Lx[s:e], f.Ly[s:e], atol)[:, None]
        c = first_true_last(bad)
        code[s:e] = c
        ok[s:e] = c < 0

    for_blocks(f.n, _CHUNK, run)  # cache-sized blocks: several times faster than one call on 10^6
    shape = f.shape
    return ok.reshape(shape), code.reshape(shape)


def admissible(family: str, wx=None, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0, *,  # noqa: E741
               atol: float = ABS_LENGTH_TOL):
    """Boolean array: every condition holds (margins ``>= -atol · max(Lx, Ly)``)."""
    return classify(family, wx, wy, l, lam, Lx, Ly, atol=atol)[0]


def first_violation(family: str, wx=None, wy=None, l=None, lam=None, Lx=1.0, Ly=1.0, *,  # noqa: E741
                    atol: float = ABS_LENGTH_TOL):
    """Index into :func:`conditions` of the first violated condition, ``-1`` when admissible."""
    return classify(family, wx, wy, l, lam, Lx, Ly, atol=atol)[1]


@dataclass(frozen=True, kw_only=True)
class ConditionResult:
    id: str
    ids: tuple[str, ...]
    kind: str
    formula: str
    hinge_type: int
    hinge: str
    corner: tuple[float, float]
    lhs: float
    rhs: float
    margin: float
    satisfied: bool

    def describe(self) -> str:
        state = "holds" if self.satisfied else f"VIOLATED by {-self.margin:.6g}"
        where = ", ".join(self.ids)
        return (f"{where}: hinge type {self.hinge_type} ({self.hinge}) facing corner {self.corner}: "
                f"{self.formula}: {self.lhs:.6g} <= {self.rhs:.6g} {state}")


@dataclass(frozen=True)
class AdmissibilityReport:
    design: Design
    results: tuple[ConditionResult, ...]
    paper: tuple[tuple[str, float], ...]  # (B-id, margin)
    atol: float

    @property
    def admissible(self) -> bool:
        return all(r.satisfied for r in self.results)

    @property
    def violated(self) -> tuple[ConditionResult, ...]:
        return tuple(r for r in self.results if not r.satisfied)

    @property
    def min_margin(self) -> float:
        return min(r.margin for r in self.results)

    @property
    def paper_admissible(self) -> bool:
        return all(m >= -self.atol for _, m in self.paper)


def check(design: Design, *, atol: float = ABS_LENGTH_TOL) -> AdmissibilityReport:
    """Every condition with both sides and its margin (absolute units of the design)."""
    from kiriskin.kinematics import design_arrays

    wx, wy, l, lam, Lx, Ly = design_arrays(design)  # noqa: E741
    m = margins(design.family, wx, wy, l, lam, Lx, Ly)
    t, wk, tn, wn, edge, corner = _index_arrays(design.family)
    W = np.array([wx, wy])
    E = np.array([Lx, Ly])
    tol = atol * max(Lx, Ly)
    results = []
    for i, c in enumerate(conditions(design.family)):
        rhs = float(E[edge[i]] - W[wn[i]] - l[tn[i]])
        lhs = float((l[t[i]] + (W[wk[i]] if corner[i] else 0.0)) * np.tan(lam[t[i]]))
        corner_xy = (c.corner[0] * Lx, c.corner[1] * Ly)
        results.append(ConditionResult(id=c.id, ids=c.ids, kind=c.kind, formula=c.formula(), hinge_type=c.t,
                                       hinge=HINGES[c.hinge].key, corner=corner_xy, lhs=lhs, rhs=rhs,
                                       margin=float(m[i]), satisfied=bool(m[i] >= -tol)))
    pm = paper_margins(wx, wy, l, lam, Lx, Ly)
    return AdmissibilityReport(design, tuple(results), tuple(zip(PAPER_IDS, map(float, pm))), tol)


def require_admissible(design: Design, *, atol: float = ABS_LENGTH_TOL) -> AdmissibilityReport:
    """Raise :class:`~kiriskin.errors.InadmissibleDesignError` naming every violated condition."""
    rep = check(design, atol=atol)
    if not rep.admissible:
        lines = "; ".join(r.describe() for r in rep.violated)  # one line: messages are one line
        raise InadmissibleDesignError(
            f"design {design.label()!r} is inadmissible (panels and hinges overlap); "
            f"{len(rep.violated)} violated condition(s): {lines}",
            violations=tuple(r.id for r in rep.violated))
    return rep


def require_panel_edges(design: Design, *, rtol: float = PANEL_EDGE_RTOL) -> None:
    """Refuse, for the structural models (simulator, shell FE, mechanism truss), a design whose
    panel edge between a corner's fold line and the next pivot has no length: that edge's length
    is the margin of the corner's condition, so a design at the admissibility limit (margin of
    round-off size, either side) has a bar of no length. Designs clearly inside or clearly outside
    the set pass (the simulator runs inadmissible designs when asked).

    >>> from kiriskin.design import Design
    >>> require_panel_edges(Design("symmetric", 0.0, 0.0, (0.3,) * 4, (0.5,) * 4))
    >>> import math
    >>> lam = math.atan(0.7 / 0.3)           # (l)·tan(lam) = Lx - l: the tip reaches the next pivot
    >>> require_panel_edges(Design("symmetric", 0.0, 0.0, (0.3,) * 4, (lam, 0.5, 0.5, 0.5)))
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignError: design must satisfy panel edges longer than 1e-09 x L for the structural models (it is at the admissibility limit: move it inside the admissible set, e.g. a smaller lam or l), got 'TR-SW, TL-SE, BL-NE, BR-NW: margin 1.11e-16 (the edge from the fold line to the next pivot has no length)'
    """
    from kiriskin.errors import bad_value

    r = flat_panel_edge(design, rtol=rtol)
    if r is not None:
        unit = "" if design.unit == "1" else f" {design.unit}"
        raise bad_value("design", f"panel edges longer than {rtol:g} x L for the structural models (it is at the "
                        "admissibility limit: move it inside the admissible set, e.g. a smaller lam or l)",
                        f"{', '.join(r.ids)}: margin {r.margin:.4g}{unit} (the edge from the fold line to the next "
                        "pivot has no length)")


def flat_panel_edge(design: Design, *, rtol: float = PANEL_EDGE_RTOL) -> ConditionResult | None:
    """The corner condition whose margin (a panel edge's length) is nearest zero within
    ``rtol · max(Lx, Ly)``, or ``None`` when every panel edge has a length
    (:func:`require_panel_edges` raises instead)."""
    tol = rtol * max(design.Lx, design.Ly)
    flat = [r for r in check(design).results if r.kind == "corner" and abs(r.margin) <= tol]
    return min(flat, key=lambda r: abs(r.margin)) if flat else None
