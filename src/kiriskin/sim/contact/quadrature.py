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


def _unique_rows(keys: np.ndarray, radix: tuple[int, ...]):
    """``np.unique(keys, axis=0, return_index=True, return_inverse=True)`` of rows of integers with
    ``0 <= keys[:, j] < radix[j]``, by one integer per row (its mixed-radix number: the same order,
    the rows' lexicographic one) where that fits in 63 bits."""
    if int(np.prod(np.array(radix, dtype=object))) >= 2 ** 63:
        return np.unique(keys, axis=0, return_index=True, return_inverse=True)
    code = np.zeros(len(keys), np.int64)
    for j, r in enumerate(radix):
        code = code * r + keys[:, j]
    _, first, inv = np.unique(code, return_index=True, return_inverse=True)
    return keys[first], first, inv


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
    T, L = len(tri), len(lat)
    # one key per (triangle, lattice point), equal for the same point of two facets: a vertex is its
    # node; an edge point its two nodes (sorted) and the weight of the first; else the facet's own
    nodes = np.broadcast_to(tri[:, None, :], (T, L, 3))
    w = np.broadcast_to(lat[None, :, :], (T, L, 3))
    order3 = np.argsort(np.where(w > 0, nodes, np.iinfo(np.int64).max), axis=2, kind="stable")
    ns = np.take_along_axis(nodes, order3, axis=2)  # nonzero-weight nodes first, by node index
    ws = np.take_along_axis(w, order3, axis=2)
    count = (lat > 0).sum(axis=1)  # (L,) 1 vertex, 2 edge, 3 interior
    kind = np.broadcast_to(count[None, :], (T, L))
    tt = np.broadcast_to(np.arange(T)[:, None], (T, L))
    ll = np.broadcast_to(np.arange(L)[None, :], (T, L))
    keys = np.stack([kind,
                     np.where(kind == 3, tt, ns[..., 0]),
                     np.where(kind == 3, ll, np.where(kind == 2, ns[..., 1], 0)),
                     np.where(kind == 2, ws[..., 0], 0)], axis=-1).reshape(-1, 4)
    uniq, first, inv = _unique_rows(keys, (4, max(T, model.n_nodes), max(L, model.n_nodes), s + 1))
    inv = inv.reshape(T, L)
    n_pts = len(uniq)
    # rows of W from each point's first occurrence: its nonzero weights over s
    fn, fw = ns.reshape(-1, 3)[first], ws.reshape(-1, 3)[first]
    k = uniq[:, 0]
    mask = np.arange(3)[None, :] < k[:, None]
    rows = np.repeat(np.arange(n_pts), k)
    W = sp.csr_matrix((fw[mask] / s, (rows, fn[mask])), shape=(n_pts, model.n_nodes))
    # each point's share of its sub-triangles' areas, summed in the order np.add.at would
    area = np.bincount(inv[:, subs].ravel(), weights=np.repeat(A / (3.0 * len(subs)), 3 * len(subs)),
                       minlength=n_pts)
    node = np.where(k == 1, uniq[:, 1], -1)
    facet = owner[first // L]
    # the nodes first, in node order (np.unique sorts the vertices' keys first, by node), then the rest
    return FacetPoints(W, area, node.astype(np.int64), facet.astype(np.int64))
