"""Conforming triangle meshes of polygonal panels: thin sheets as plates, not N5B8 panels.

:func:`subdivide` splits every polygon into its fan triangles (centre, vᵢ, vᵢ₊₁) — triangles
stay as they are — and each of those into ``r²`` similar triangles (the barycentric grid of
``r`` segments a side). The nodes on an edge are keyed by the edge's end nodes, so two
polygons that share an edge (a fold line) share its ``r − 1`` inner nodes: the mesh is
conforming across folds, and a fold line becomes ``r`` fold hinges, like the paper's
connectors spread along each fold line. Unshared edges (cuts) are free boundaries.

**Needles.** A fan triangle over a polygon edge much shorter than the polygon (the AP design's
panels have a 0.079 mm cut edge 17 mm from their centre: a 0.26° apex) inverts in its plane at a
differential strain of its two long sides of the edge's length over theirs, and the plate hinges on it
lose their dihedral angle. :func:`needle_edges` finds the free (cut) edges whose fan triangle's apex is
below :data:`MIN_FAN_ANGLE_DEG`; :func:`merge_nodes` welds their ends into one node at the midpoint
(a cut edge that short is below a laser's kerf: it is not cut as an edge), so no such needle is meshed.

Node order: the input nodes, then one centre per polygon of more than three vertices (in
polygon order, as :func:`kiriskin.sim.model.from_panels` places them), then the edge nodes,
then the interior nodes. Positions are barycentric interpolations of the input nodes, so a
mesh of a rigidly folded state lies on its (planar) panels and flaps.

``period``: the flat pattern of a tube is periodic around it, and a polygon at the seam has
vertices on both sides of the period (a node is stored once, at one end). With ``period =
(axis, length)`` every difference of positions along ``axis`` is taken as its minimum image, so
a seam polygon's centre, edge and interior nodes are placed on the polygon itself (the tube's
map, periodic in that coordinate, then wraps them), not spread across the whole pattern.

>>> import numpy as np
>>> X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float)
>>> m = subdivide(X, [[0, 1, 2, 3], [1, 4, 2]], 2)
>>> m.triangles.shape, int(m.parent.max()), m.nodes.shape[0]   # 4·4 + 4 triangles
((20, 3), 1, 16)
>>> bool(np.isclose(m.area().sum(), 1.0 + 0.5 * 1 * 1))
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.specimen.topology import minimum_image


#: Smallest apex angle (degrees) of a polygon's fan triangle over a free edge before
#: :func:`needle_edges` lists the edge for merging: the paper's SN, SP and AN panels have 43.6°, 10.5°
#: and 2.9° at their sharpest, AP 0.26°.
MIN_FAN_ANGLE_DEG: float = 1.0


def needle_edges(nodes, polygons, *, period: tuple[int, float] | None = None,
                 min_angle_deg: float = MIN_FAN_ANGLE_DEG) -> np.ndarray:
    """The free edges ``(k, 2)`` (node pairs, each edge of one polygon only) whose fan triangle from
    their polygon's area centroid has an apex below ``min_angle_deg``: the needles :func:`subdivide`
    would mesh. Edges shared by two polygons (fold lines) are never listed.

    >>> X = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0.05, 10, 0], [0, 10, 0]], float)
    >>> needle_edges(X, [[0, 1, 2, 3, 4]]).tolist()    # the 0.05 mm edge 7 mm from the centre
    [[3, 4]]
    """
    X = np.asarray(nodes, dtype=float)
    if not (np.isfinite(min_angle_deg) and 0 <= min_angle_deg < 60):
        raise bad_value("min_angle_deg", "0 <= min_angle_deg < 60 (degrees)", min_angle_deg)
    wrap = _minimum_image(_check_period(period))
    polys = [np.asarray(p, dtype=np.int64) for p in polygons]
    count: dict[tuple[int, int], int] = {}
    for p in polys:
        for u, v in zip(p, np.roll(p, -1)):
            key = (min(int(u), int(v)), max(int(u), int(v)))
            count[key] = count.get(key, 0) + 1
    cos_min = np.cos(np.radians(min_angle_deg))
    out = []
    for p in polys:
        if len(p) <= 3:
            continue
        P = X[p[0]] + wrap(X[p] - X[p[0]])  # a seam polygon unwrapped
        c = _fan_centre(P)
        a, b = P - c, np.roll(P, -1, axis=0) - c
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        for k in np.flatnonzero(cos > cos_min):
            u, v = int(p[k]), int(p[(k + 1) % len(p)])
            if count[(min(u, v), max(u, v))] == 1:
                out.append((u, v))
    return np.array(out, np.int64).reshape(-1, 2)


def merge_nodes(n_nodes: int, pairs) -> np.ndarray:
    """The map ``old → new`` (N,) of node indices that welds every pair of ``pairs`` (chains
    included) into its lowest index and renumbers the others in order, without gaps.

    >>> merge_nodes(5, [[3, 1]]).tolist()
    [0, 1, 2, 1, 3]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = np.asarray(pairs, np.int64).reshape(-1, 2)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n_nodes, n_nodes))
    # components are labelled in the order of their lowest node: the lowest index keeps the first label
    return connected_components(graph, directed=False)[1].astype(np.int64)


def _fan_centre(P: np.ndarray) -> np.ndarray:
    """The centre of a polygon's fan (its vertices ``P``, unwrapped): its area centroid."""
    from kiriskin.sim.model import _polygon_area_centroid

    return _polygon_area_centroid(P)[1]


@dataclass(frozen=True)
class TriMesh:
    """``nodes`` (N, 3); ``triangles`` (T, 3) node indices; ``parent`` (T,) source polygon;
    ``n_input`` input nodes; ``centres`` (P,) the centre node of each polygon (−1 for triangles)."""

    nodes: np.ndarray
    triangles: np.ndarray
    parent: np.ndarray
    n_input: int
    centres: np.ndarray

    def area(self) -> np.ndarray:
        """Area of every triangle."""
        P = self.nodes[self.triangles]
        return 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)


def _grid(r: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric grid of a triangle with ``r`` segments a side.

    Returns the integer coordinates ``(i, j)`` of its points (weight of corner 0 is
    ``r − i − j``, of corner 1 ``i``, of corner 2 ``j``) and its ``r²`` triangles as
    indices into them, all oriented like the parent triangle.
    """
    ij = np.array([(i, j) for j in range(r + 1) for i in range(r + 1 - j)], np.int64)
    at = {(int(i), int(j)): k for k, (i, j) in enumerate(ij)}
    tris = []
    for j in range(r):
        for i in range(r - j):
            tris.append((at[i, j], at[i + 1, j], at[i, j + 1]))
            if i + j + 1 < r:
                tris.append((at[i + 1, j], at[i + 1, j + 1], at[i, j + 1]))
    return ij, np.array(tris, np.int64)


def _minimum_image(period):
    """``d -> d`` with the ``period = (axis, length)`` component taken as its :func:`minimum_image`."""
    if period is None:
        return lambda d: d
    axis, length = period

    def f(d: np.ndarray) -> np.ndarray:
        d = np.array(d, dtype=float)
        d[..., axis] = minimum_image(d[..., axis], length)
        return d

    return f


def _check_period(period):
    if period is None:
        return None
    try:
        axis, length = period
        length = float(length)
    except (TypeError, ValueError):
        raise bad_value("period", "None or (axis, length)", period) from None
    if isinstance(axis, bool) or axis not in (0, 1, 2) or not (np.isfinite(length) and length > 0):
        raise bad_value("period", "(axis in 0, 1, 2, length > 0)", period)
    return int(axis), float(length)


def subdivide(nodes, polygons, r: int, *, period: tuple[int, float] | None = None) -> TriMesh:
    """Conforming mesh of ``polygons`` (convex, vertex index lists) with ``r`` segments per edge.

    ``r = 1`` gives the fan triangles themselves. Fan centres sit at the polygons' area
    centroids. ``period``: ``(axis, length)`` of a pattern periodic along ``axis`` (a tube's
    circumference): positions are interpolated across the seam by minimum image (the module).
    """
    X = np.asarray(nodes, dtype=float)
    if X.ndim != 2 or X.shape[1] != 3:
        raise bad_value("nodes", "an (N, 3) array", X.shape)
    if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 1:
        raise bad_value("r", "an integer >= 1 (segments per edge)", r)
    r = int(r)
    wrap = _minimum_image(_check_period(period))
    polys = [np.asarray(p, dtype=np.int64) for p in polygons]
    for i, p in enumerate(polys):
        if len(p) < 3 or len(set(p.tolist())) != len(p):
            raise bad_value(f"polygons[{i}]", "at least 3 distinct vertices", p.tolist())
    centres = np.full(len(polys), -1, np.int64)
    cpos, fans = [], []  # fans: (a, b, c, polygon)
    for pi, p in enumerate(polys):
        if len(p) == 3:
            fans.append((int(p[0]), int(p[1]), int(p[2]), pi))
            continue
        centres[pi] = len(X) + len(cpos)
        cpos.append(_fan_centre(X[p[0]] + wrap(X[p] - X[p[0]])))  # seam polygons unwrapped
        fans += [(int(centres[pi]), int(p[k]), int(p[(k + 1) % len(p)]), pi) for k in range(len(p))]
    Y = np.concatenate([X, np.array(cpos).reshape(-1, 3)])
    n = len(Y)
    edge_nodes: dict[tuple[int, int], np.ndarray] = {}
    t = np.arange(1, r) / r
    extra = []
    for a, b, c, _ in fans:  # pass 1: the inner nodes of every edge, once per edge
        for u, v in ((a, b), (a, c), (b, c)):
            key = (min(u, v), max(u, v))
            if key not in edge_nodes:
                edge_nodes[key] = np.r_[key[0], n + np.arange(r - 1), key[1]]
                extra.append(Y[key[0]] + t[:, None] * wrap(Y[key[1]] - Y[key[0]]))
                n += r - 1

    def edge(u: int, v: int) -> np.ndarray:
        e = edge_nodes[(min(u, v), max(u, v))]
        return e if u < v else e[::-1]

    ij, sub = _grid(r)
    i, j = ij[:, 0], ij[:, 1]
    w0 = r - i - j
    on01, on02, on12 = j == 0, i == 0, w0 == 0
    inside = ~(on01 | on02 | on12)
    n_in = int(inside.sum())
    tris, interior = [], []
    for a, b, c, _ in fans:  # pass 2: interior nodes and the small triangles
        ids = np.empty(len(ij), np.int64)
        ids[on01] = edge(a, b)[i[on01]]
        ids[on02] = edge(a, c)[j[on02]]
        ids[on12] = edge(b, c)[j[on12]]
        ids[inside] = n + np.arange(n_in)
        n += n_in
        Yb, Yc = Y[a] + wrap(Y[b] - Y[a]), Y[a] + wrap(Y[c] - Y[a])  # the triangle unwrapped at its corner a
        interior.append((w0[inside, None] * Y[a] + i[inside, None] * Yb + j[inside, None] * Yc) / r)
        tris.append(ids[sub])
    allX = np.concatenate([Y, *extra, *interior]) if fans else Y
    parent = np.repeat(np.array([f[3] for f in fans], np.int64), len(sub))
    return TriMesh(allX, np.concatenate(tris), parent, len(X), centres)
