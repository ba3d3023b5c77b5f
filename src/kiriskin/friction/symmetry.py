"""Mirror symmetry as a law of a friction prediction.

The mirror image of a skin about the plane normal to the drag (``x → −x``: hinge types 2 ↔ 4,
:meth:`kiriskin.design.Design.mirrored`) dragged up is the skin dragged down. A prediction that
treats both directions alike must therefore give

* a design that is its own mirror image (:attr:`~kiriskin.design.Design.own_mirror`) an anisotropy
  of exactly 1, and
* a design and its mirror image reciprocal anisotropies (their product is 1),

up to the solver's round-off. :func:`mirror_violations` checks both on a set of results and returns
one sentence per violation; the predictors log them as warnings and keep them with the result.
For the tube, whose strokes reverse (the down stroke starts from the up stroke's state), the law
is on the whole trace: the mirrored design dragged down first is the design dragged up first,
reflected (its rod force the negative, increment by increment); :func:`tube_mirror_deviation`
measures it (``kiriskin friction --check-mirror`` runs the mirrored drag and warns).

>>> from kiriskin import catalogue
>>> ap = catalogue.get("AP")
>>> mirror_violations([ap, ap.mirrored(), catalogue.get("SN")], [0.9, 1 / 0.9, 1.0])
[]
>>> mirror_violations([catalogue.get("SN")], [0.98])[0][:60]
'SN is its own mirror image but its anisotropy is 0.98, not 1'
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from kiriskin.design import Design

#: Relative tolerance of the mirror law on an anisotropy (the strip's Newton solves to 1e-6 in force).
MIRROR_TOL: float = 1e-4


def _key(d: Design) -> tuple:
    return (d.family, d.wx, d.wy, d.l, d.lam, d.Lx, d.Ly, d.unit, d.popup)


def mirror_violations(designs: Sequence[Design], anisotropy, tol: float = MIRROR_TOL) -> list[str]:
    """Sentences naming every result that breaks the mirror law beyond ``tol`` (see the module
    docstring); NaN results and designs with mixed pop-ups are not judged."""
    a = np.asarray(anisotropy, float).reshape(-1)
    out: list[str] = []
    where: dict[tuple, int] = {}
    for i, d in enumerate(designs):
        if not np.isfinite(a[i]) or len(set(d.popup)) != 1:
            continue
        where.setdefault(_key(d), i)
        if d.own_mirror and abs(a[i] - 1.0) > tol:
            out.append(f"{d.label()} is its own mirror image but its anisotropy is {a[i]:.6g}, not 1 "
                       f"(tolerance {tol:g})")
    for i, d in enumerate(designs):
        if not np.isfinite(a[i]) or len(set(d.popup)) != 1 or d.own_mirror:
            continue
        j = where.get(_key(d.mirrored()))
        if j is not None and i < j and abs(a[i] * a[j] - 1.0) > tol:
            out.append(f"{d.label()} and its mirror image {designs[j].label()} have anisotropies {a[i]:.6g} and "
                       f"{a[j]:.6g}, whose product is {a[i] * a[j]:.6g}, not 1 (tolerance {tol:g})")
    return out


#: Tolerance of the tube's mirror law: the largest difference of the two traces' rod forces (one
#: negated) over the largest rod force (two Newton paths to 1e-9; the tests measure 1e-10).
TUBE_MIRROR_TOL: float = 1e-5


def tube_mirror_deviation(pred, mirrored) -> float:
    """The largest ``|F_mirrored + F|`` over the largest ``|F|`` of two tube drags: ``pred`` of a design
    and ``mirrored`` of its mirror image dragged the other way first (the same setup otherwise); 0
    when the law holds exactly, ``inf`` when the traces have different lengths (one stopped)."""
    a, b = np.asarray(pred.force_N, float), np.asarray(mirrored.force_N, float)
    if a.shape != b.shape or not len(a):
        return float("inf")
    scale = float(np.max(np.abs(a)))
    return float(np.max(np.abs(a + b)) / scale) if scale > 0 else float(np.max(np.abs(b)))


def tube_mirror_violation(pred, mirrored, tol: float = TUBE_MIRROR_TOL) -> str | None:
    """A sentence when two tube drags (see :func:`tube_mirror_deviation`) break the mirror law beyond
    ``tol``, else ``None``."""
    dev = tube_mirror_deviation(pred, mirrored)
    if dev <= tol:
        return None
    what = ("the two drags stopped at different increments" if not np.isfinite(dev)
            else f"their rod forces differ by {dev:.3g} of the largest")
    return (f"{pred.design.label()} dragged {pred.setup.first} first and its mirror image dragged "
            f"{mirrored.setup.first} first are not mirror images: {what} (tolerance {tol:g})")
