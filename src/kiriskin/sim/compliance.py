"""A tube as fabricated: the compliance of its end strips, tape layer and perforated creases.

:class:`~kiriskin.specimen.Compliance` holds the parameters; the functions here put
them into a tube's flat placement (before the elements are built) and into its model
(after), for :func:`kiriskin.sim.kirigami.build`:

* :func:`stretch_end_strips` — the strip panels beyond each end become the uncut substrate
  strip (thickness of the substrate, no stiffening panel) of the stated free length from
  the boundary hinges' pivot line; :func:`strip_edges` their outer edges, which follow the
  caps.
* :func:`add_tape_bands` — every skin panel shrinks by the band width (a mitred inward
  offset of its polygon), the ring between it and the panel's outline becomes quads of
  bare substrate: a compliant band at each panel edge.
* :func:`weaken_creases` — the fold springs of the kirigami fold lines and the bars along
  them scaled by the crease factor (the ligament fraction of the dotted cut).

Units: mm. Each compliance alone is checked against an analytic route in
``tests/test_sim_compliance.py`` (a strip's axial stiffness ``E A / L``, a band's ``E t ℓ / b``).
"""

from __future__ import annotations

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.sim.model import FOLD, Model
from kiriskin.specimen.topology import minimum_image

#: Relative tolerance (of the cell size) of "on the same line" in the flat placement.
LINE_TOL: float = 1e-9


def _strip_sides(pl):
    """The left and right strip polygons' indices (by the mean flat x of their nodes)."""
    left = [pi for pi in pl.strip_polys if np.mean(pl.flat[pl.polys[pi], 0]) < 0]
    right = [pi for pi in pl.strip_polys if np.mean(pl.flat[pl.polys[pi], 0]) > 0]
    return left, right


def _shared_nodes(pl) -> np.ndarray:
    """Nodes of the skin panels and the flaps (the strip nodes not among them are the strip's own)."""
    skin = [pl.polys[pi] for pi in pl.skin_polys] + pl.polys[pl.n_panel_polys:]
    return np.unique(np.concatenate([np.asarray(p, np.int64) for p in skin]))


def stretch_end_strips(pl, length: float, substrate: float) -> None:
    """Make the strip panels the uncut substrate strip reaching ``length`` mm beyond the pivot line.

    On each end the strip's own nodes farther out than its shared nodes (the boundary
    hinges' pivots and flap corners) are mapped affinely in x so the strip's outer edge
    lies ``length`` from the pivot line; the strip polygons get the substrate's thickness.
    Raises :class:`~kiriskin.errors.DesignError` if ``length`` does not reach past the
    boundary flaps' corners.
    """
    shared = _shared_nodes(pl)
    scale = float(np.ptp(pl.flat[:, 0]))
    for side, polys in zip((-1.0, 1.0), _strip_sides(pl)):
        nodes = np.unique(np.concatenate([np.asarray(pl.polys[pi], np.int64) for pi in polys]))
        own = np.setdiff1d(nodes, shared)
        common = np.intersect1d(nodes, shared)
        xs = side * pl.flat[:, 0]  # outward coordinate
        x0 = xs[common].min()  # the pivot line
        xq = xs[common].max()  # the boundary flaps' outermost corner
        x_out = xs[own].max()
        target = x0 + length
        if not target > xq + LINE_TOL * scale:
            raise bad_value("end_strip", f"end_strip > {xq - x0:.4g} mm (the boundary hinges' flaps reach that far "
                            "into the strip)", length)
        move = own[xs[own] > xq + LINE_TOL * scale]
        s = (target - xq) / (x_out - xq)
        for arr in (pl.X, pl.flat):
            arr[move, 0] = side * (xq + (side * arr[move, 0] - xq) * s)
        for pi in polys:
            pl.poly_t[pi] = substrate


def strip_edges(pl) -> tuple[np.ndarray, np.ndarray]:
    """The strip polygons' nodes on each end's outer edge (the line bonded to the cap)."""
    out = []
    scale = float(np.ptp(pl.flat[:, 0]))
    for side, polys in zip((-1.0, 1.0), _strip_sides(pl)):
        nodes = np.unique(np.concatenate([np.asarray(pl.polys[pi], np.int64) for pi in polys]))
        xs = side * pl.flat[nodes, 0]
        out.append(nodes[xs >= xs.max() - 1e-6 * scale])
    return out[0], out[1]


def _inward_offset(P: np.ndarray, width: float) -> np.ndarray:
    """The polygon ``P`` (k, 2) offset inward by ``width`` (mitred corners; either orientation)."""
    return P + width * _offset_directions(P)


def _offset_directions(P: np.ndarray) -> np.ndarray:
    """Per vertex of ``P`` (k, 2), the move of a unit inward mitred offset (either orientation)."""
    area2 = np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
    e = np.roll(P, -1, axis=0) - P  # edge j: P[j] -> P[j+1]
    t = e / np.linalg.norm(e, axis=1, keepdims=True)
    n = np.sign(area2) * np.column_stack([-t[:, 1], t[:, 0]])  # inward (left of a counter-clockwise edge)
    n_prev = np.roll(n, 1, axis=0)  # the edge ending at vertex j
    return (n + n_prev) / (1.0 + np.sum(n * n_prev, axis=1))[:, None]


#: A panel too small for the tape band gets a narrower one: this fraction of the width at which
#: its shortest edge would vanish (the offset edge ``e + w (D_{j+1} - D_j)`` shrinks linearly in w).
BAND_FILL = 0.5


def band_width(P: np.ndarray, width: float) -> float:
    """The band width a panel ``P`` (k, 2) gets: ``width``, or :data:`BAND_FILL` of the width at
    which an edge of its inward offset would vanish if that is smaller (short octagon edges)."""
    D = _offset_directions(P)
    e = np.roll(P, -1, axis=0) - P
    shrink = -np.sum(e * (np.roll(D, -1, axis=0) - D), axis=1)  # d|e|²/dw / 2 along the edge
    with np.errstate(divide="ignore"):
        limit = np.where(shrink > 0, np.sum(e * e, axis=1) / shrink, np.inf)
    return float(min(width, BAND_FILL * limit.min()))


def add_tape_bands(pl, width: float, substrate: float, period: float | None = None) -> list[int]:
    """Shrink every skin panel by ``width`` and put a ring of substrate quads around it.

    The shrunk panel keeps the panel's polygon index (and so its centre node and its place
    among the panels); the quads ``[v_j, v_j+1, v'_j+1, v'_j]`` are appended after the flaps,
    with the substrate's thickness and the panels' bar group. ``period``: a tube's
    circumference (mm), across which a panel's flat vertices may lie (they are unwrapped
    around its first vertex before the offset).
    A panel too small for the band gets a narrower one (:func:`band_width`; e.g. the short-edged
    panels of AP). Returns the quads' polygon indices. Raises :class:`~kiriskin.errors.DesignError`
    if a band still flips an edge (a check that cannot trigger after :func:`band_width`).
    """
    bands: list[int] = []
    new_X, new_flat = [], []
    n0 = len(pl.X)
    for pi in pl.skin_polys:
        poly = np.asarray(pl.polys[pi], np.int64)
        P = pl.flat[poly, :2].copy()
        if period:  # a tube closes on itself without image nodes: unwrap y around the first vertex
            P[:, 1] = P[0, 1] + minimum_image(P[:, 1] - P[0, 1], period)
        inner = _inward_offset(P, band_width(P, width))
        e0 = np.roll(P, -1, axis=0) - P
        e1 = np.roll(inner, -1, axis=0) - inner
        if np.any(np.sum(e0 * e1, axis=1) <= 0) or np.any(np.linalg.norm(e1, axis=1) < LINE_TOL):
            raise bad_value("tape_band", f"a width that leaves every panel some area (panel {pi}: its edges "
                            "flip)", width)
        ids = n0 + len(new_X) + np.arange(len(poly))
        shift = inner - pl.flat[poly, :2]  # to the node's own (possibly wrapped) position
        for j in range(len(poly)):
            new_X.append(pl.X[poly[j]] + np.append(shift[j], 0.0))
            new_flat.append(pl.flat[poly[j]] + np.append(shift[j], 0.0))
            pl.keys.append(("band", pi, j))
        pl.polys[pi] = ids.tolist()
        k = len(poly)
        for j in range(k):
            bands.append(len(pl.polys))
            pl.polys.append([int(poly[j]), int(poly[(j + 1) % k]), int(ids[(j + 1) % k]), int(ids[j])])
            pl.poly_t.append(substrate)
            pl.poly_group.append(0)
    pl.X = np.concatenate([pl.X, np.array(new_X)])
    pl.flat = np.concatenate([pl.flat, np.array(new_flat)])
    return bands


def fold_line_bars(model: Model, HN: np.ndarray) -> np.ndarray:
    """Mask of the bars along the kirigami fold lines (ridges ``O–P`` and flap folds ``O–Q±``)."""
    pairs = np.concatenate([HN[:, [0, 1]], HN[:, [0, 2]], HN[:, [0, 3]]])
    n = model.n_nodes
    key = lambda ab: np.minimum(ab[:, 0], ab[:, 1]) * n + np.maximum(ab[:, 0], ab[:, 1])  # noqa: E731
    return np.isin(key(model.bars), key(pairs))


def weaken_creases(model: Model, HN: np.ndarray, factor: float, crease_groups: tuple[int, ...], *,
                   springs: bool = True) -> Model:
    """The fold springs in ``crease_groups`` (unless ``springs`` is False: a crease law that includes the
    perforation) and the bars along the fold lines times ``factor``."""
    if factor == 1.0:
        return model
    k = model.hinge_k.copy()
    if springs:
        crease = (model.hinge_law == FOLD) & np.isin(model.hinge_group, crease_groups)
        k[crease] *= factor
    area = model.bar_area.copy()
    area[fold_line_bars(model, HN)] *= factor
    return model.with_(hinge_k=k, bar_area=area)
