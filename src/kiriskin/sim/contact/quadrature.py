r"""Contact points on the skin's facets: the foam's pressure integrated over faces and edges, not only at nodes.

With node contact (``Contact(subdivisions=1)``) a foundation's pressure is sampled at the nodes, each
with its tributary area: a facet touches the foam only where a node does, and a triangle whose tip
alone is pressed in carries ``k δ A/3`` — the trapezoid rule of a pressure that is really only on the
small corner of the facet below the surface, ``k δ A_pen / 3`` with
``A_pen = A · δ/(δ + g₁) · δ/(δ + g₂)`` for the other vertices' clearances ``g₁, g₂``. An edge that
crosses an asperity between its end nodes is not seen at all.

:func:`facet_points` puts a triangular lattice of ``s`` subdivisions per edge on every facet
(``model.panels``: the flaps' triangles and the panels' polygons, fanned from their centre node —
the node joined by bars to all their vertices — or from their first vertex): ``(s + 1)(s + 2)/2``
points per triangle, each point interpolating the facet's nodes linearly, each sub-triangle's area
shared equally by its three points (the lumped rule: exact for a pressure linear over a facet, the
foam's on a flat facet until it leaves the surface, and converging as ``1/s²`` beyond). Points on a
shared edge or vertex are one point (a vertex is its node). The contact law is unchanged: it sees
points whose positions are ``W x`` and whose forces return to the nodes by ``Wᵀ``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from kiriskin.errors import bad_value

#: The most subdivisions per facet edge (``s² `` sub-triangles per triangle).
MAX_SUBDIVISIONS: int = 16


@dataclass(frozen=True)
class FacetPoints:
    """Contact points of a model's facets: ``W`` (P, N) the linear interpolation of each point from the
    nodes (rows sum to 1), ``area`` (P,) its quadrature area (mm²), ``node`` (P,) the node a point is
    (−1 for a point between nodes), ``facet`` (P,) one facet (index into ``model.panels``) it lies on."""

    W: sp.csr_matrix
    area: np.ndarray
    node: np.ndarray
    facet: np.ndarray

    @property
    def n(self) -> int:
        return len(self.area)

    def ids(self, n_nodes: int) -> np.ndarray:
        """An id per point: its node, or ``n_nodes + k`` for the k-th point between nodes."""
        out = self.node.copy()
        between = out < 0
        out[between] = n_nodes + np.arange(int(between.sum()))
        return out


def _centres(model) -> dict[int, int]:
    """Per polygon of more than three vertices: the node joined by bars to all of them (its centre), if any."""
    nb = {}
    for a, b in np.asarray(model.bars, np.int64):
        nb.setdefault(int(a), set()).add(int(b))
        nb.setdefault(int(b), set()).add(int(a))
    out = {}
    for i, p in enumerate(model.panels):
        if len(p) <= 3:
            continue
        common = set.intersection(*(nb.get(int(v), set()) for v in p)) - {int(v) for v in p}
        if len(common) == 1:
            out[i] = common.pop()
    return out


def _triangles(model):
    """``(tri (T, 3) nodes, facet (T,))``: the flaps as they are, polygons fanned from their centre or first vertex."""
    centres = _centres(model)
    tris, owner = [], []
    for i, p in enumerate(model.panels):
        p = [int(v) for v in p]
        if len(p) == 3:
            tris.append(p)
            owner.append(i)
        elif i in centres:
            c = centres[i]
            for a, b in zip(p, p[1:] + p[:1]):
                tris.append([c, a, b])
                owner.append(i)
        else:
            for a, b in zip(p[1:-1], p[2:]):
                tris.append([p[0], a, b])
                owner.append(i)
    return np.array(tris, np.int64).reshape(-1, 3), np.array(owner, np.int64)


def facet_points(model, subdivisions: int) -> FacetPoints:
    """The contact points of every facet of ``model`` at ``subdivisions`` per edge (module docstring).

    >>> import numpy as np
    >>> from kiriskin.sim.model import from_panels, Stiffness
    >>> m = from_panels(np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0.]]), [[0, 1, 2]], stiffness=Stiffness(E=1.0))
    >>> fp = facet_points(m, 2)
    >>> fp.n, float(fp.area.sum()), fp.node.tolist()
    (6, 2.0, [0, 1, 2, -1, -1, -1])
    """
    s = subdivisions
    if isinstance(s, bool) or int(s) != s or not 1 <= s <= MAX_SUBDIVISIONS:
        raise bad_value("subdivisions", f"an integer in [1, {MAX_SUBDIVISIONS}]", s)
    s = int(s)
    if not model.panels:
        raise bad_value("model", "a model with facets (panels) for facet contact points", "no panels")
    tri, owner = _triangles(model)
    X = model.nodes
    # the lattice of one triangle: barycentric (i, j, k), i + j + k = s
    lat = np.array([(i, j, s - i - j) for i in range(s + 1) for j in range(s + 1 - i)], np.int64)
    index = {tuple(v): n for n, v in enumerate(lat)}
    subs = []  # sub-triangles of the lattice, as lattice indices
    for i in range(s):
        for j in range(s - i):
            k = s - i - j
            subs.append((index[(i + 1, j, k - 1)], index[(i, j + 1, k - 1)], index[(i, j, k)]))
            if k >= 2:
                subs.append((index[(i + 1, j, k - 1)], index[(i, j + 1, k - 1)], index[(i + 1, j + 1, k - 2)]))
    subs = np.array(subs, np.int64)
    P = X[tri]  # (T, 3, 3)
    A = 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    keys: dict[tuple, int] = {}
    rows, cols, vals, area, node, facet = [], [], [], [], [], []

    def point(key, nodes, weights, f) -> int:
        k = keys.get(key)
        if k is None:
            k = keys[key] = len(area)
            area.append(0.0)
            node.append(nodes[0] if len(nodes) == 1 else -1)
            facet.append(f)
            rows.extend([k] * len(nodes))
            cols.extend(nodes)
            vals.extend(weights)
        return k

    for t in range(len(tri)):
        ids = []
        for (i, j, k) in lat:
            b = [(int(tri[t, 0]), i), (int(tri[t, 1]), j), (int(tri[t, 2]), k)]
            b = sorted((n, w) for n, w in b if w > 0)
            if len(b) == 1:
                key = ("n", b[0][0])
            elif len(b) == 2:
                key = ("e", b[0][0], b[0][1], b[1][0], b[1][1])
            else:
                key = ("f", t, i, j)
            ids.append(point(key, [n for n, _ in b], [w / s for _, w in b], int(owner[t])))
        ids = np.array(ids)
        for a in ids[subs].ravel():
            area[a] += A[t] / (3.0 * len(subs))
    W = sp.csr_matrix((vals, (rows, cols)), shape=(len(area), model.n_nodes))
    node, area, facet = np.array(node, np.int64), np.array(area), np.array(facet, np.int64)
    # the nodes first, in node order (the points of node contact), then the points between nodes
    at = np.flatnonzero(node >= 0)
    order = np.r_[at[np.argsort(node[at])], np.flatnonzero(node < 0)]
    return FacetPoints(W[order], area[order], node[order], facet[order])
