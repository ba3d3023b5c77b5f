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

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from kiriskin.errors import bad_value

#: The most subdivisions per facet edge (``s²`` sub-triangles per triangle; a uniform lattice past 16
#: is slow, a corner's (:class:`CornerRefinement`) covers a small part of a facet).
MAX_SUBDIVISIONS: int = 64


def check_subdivisions(key: str, value, *, optional: bool = False, note: str = "") -> None:
    """Refuse ``value`` unless it is an integer in ``[1, MAX_SUBDIVISIONS]`` (or ``None`` with
    ``optional``), naming ``key``; ``note`` is added to the condition."""
    if optional and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= MAX_SUBDIVISIONS:
        raise bad_value(key, f"an integer in [1, {MAX_SUBDIVISIONS}]{note}{' or None' if optional else ''}", value)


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


@dataclass(frozen=True)
class CornerRefinement:
    """Finer contact points where a foam can reach: on every facet triangle, the part at heights
    ``h = x · normal >= level`` (mm, at the reference positions or ``positions``; ``normal`` need not be
    a unit vector, it is normalised) gets a lattice of ``subdivisions`` per edge of its own.

    A triangle with one vertex above the level is cut along the level line: the corner above it is
    one piece (its two edges are the triangle's, cut where they cross the level), the rest a
    trapezoid split in two, each piece with the facet lattice's subdivisions; a triangle with two or
    three vertices above the level is refined whole. The pieces do not share points along their cuts
    (a point there is two points at one position, each with its own piece's area), nor with the
    neighbouring facets' lattices along an edge: the quadrature is the sum of the pieces', each the
    lumped rule of its lattice.

    ``only``: the parts above the level are the only contact points (the rest of the skin, where the
    foam cannot reach, carries none): the caller checks that the foam did not press below the level
    (on a flat surface a part presses only if one of its vertices does: the nodes below the level and
    the points on the cuts, which are contact points).

    ``positions``: the nodes' positions (N, 3) at which the heights are taken and the pieces cut (a
    deformed state of the model, e.g. a tube opened before it meets the foam; ``None``: the
    reference). The pieces are material (barycentric) parts of the facets; their areas are the
    reference's.
    """

    level: float
    subdivisions: int
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    only: bool = False
    positions: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, float).reshape(-1)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not np.linalg.norm(n) > 0:
            raise bad_value("normal", "a finite, nonzero 3-vector", self.normal)
        object.__setattr__(self, "normal", tuple(float(v) for v in n))
        lv = self.level
        if isinstance(lv, bool) or not isinstance(lv, (int, float, np.integer, np.floating)) or not np.isfinite(lv):
            raise bad_value("level", "a finite height (mm)", self.level)
        check_subdivisions("subdivisions", self.subdivisions)
        if not isinstance(self.only, (bool, np.bool_)):
            raise bad_value("only", "True or False", self.only)
        if self.positions is not None:
            x = np.array(self.positions, dtype=float)
            if x.ndim != 2 or x.shape[1] != 3 or not np.all(np.isfinite(x)):
                raise bad_value("positions", "finite node positions of shape (N, 3) or None", np.shape(x))
            x.flags.writeable = False
            object.__setattr__(self, "positions", x)


@functools.lru_cache(maxsize=None)
def _lattice(s: int) -> tuple[np.ndarray, np.ndarray]:
    """``(lat (L, 3), subs (s², 3))``: the barycentric lattice ``(i, j, k)``, ``i + j + k = s``, of one
    triangle and its sub-triangles as lattice indices."""
    lat = np.array([(i, j, s - i - j) for i in range(s + 1) for j in range(s + 1 - i)], np.int64)
    index = {tuple(v): n for n, v in enumerate(lat)}
    subs = []
    for i in range(s):
        for j in range(s - i):
            k = s - i - j
            subs.append((index[(i + 1, j, k - 1)], index[(i, j + 1, k - 1)], index[(i, j, k)]))
            if k >= 2:
                subs.append((index[(i + 1, j, k - 1)], index[(i, j + 1, k - 1)], index[(i + 1, j + 1, k - 2)]))
    subs = np.array(subs, np.int64)
    lat.flags.writeable = False
    subs.flags.writeable = False
    return lat, subs


#: The two vertices other than each one, in order: ``_OTHERS[c] = (a, b)``.
_OTHERS = np.array([[1, 2], [0, 2], [0, 1]], np.int64)


def _pieces(X3: np.ndarray, h: np.ndarray, level: float, only: bool):
    """The pieces of triangles of vertices ``X3`` (R, 3, 3) and heights ``h`` (R, 3) that reach ``level``
    (:class:`CornerRefinement`), all at once: ``(owner (M,) the triangle of each piece, V (M, 3, 3) its
    barycentric vertices in its triangle, fine (M,))``, in the order of the triangles and, within one,
    the corner before the trapezoid's two halves (dropped with ``only``)."""
    R = len(h)
    above = h >= level
    corner = above.sum(axis=1) == 1  # one vertex above the level: cut along the level line
    e = np.eye(3)
    owner = [np.arange(R)]
    V = [np.broadcast_to(e, (R, 3, 3)).copy()]  # a whole triangle: the triangle itself
    order = [np.zeros(R, np.int64)]
    fine = [np.ones(R, bool)]
    k = np.flatnonzero(corner)
    if len(k):
        c = np.argmax(above[k], axis=1)
        a, b = _OTHERS[c, 0], _OTHERS[c, 1]
        hk = h[k]
        r = np.arange(len(k))
        hc = hk[r, c]
        ec, ea, eb = e[c], e[a], e[b]
        pb = ec + ((hc - level) / (hc - hk[r, b]))[:, None] * (eb - ec)
        pa = ec + ((hc - level) / (hc - hk[r, a]))[:, None] * (ea - ec)
        V[0][k] = np.stack([ec, pb, pa], axis=1)  # the corner above the level
        if not only:
            # the trapezoid pb, b, a, pa split along its shorter diagonal (a rule a mirror image keeps)
            Xk = X3[k]
            first = (np.linalg.norm(np.einsum("rk,rkj->rj", pb - ea, Xk), axis=1)
                     <= np.linalg.norm(np.einsum("rk,rkj->rj", pa - eb, Xk), axis=1))
            f = first[:, None, None]
            V += [np.where(f, np.stack([pb, eb, ea], axis=1), np.stack([pa, eb, ea], axis=1)),
                  np.where(f, np.stack([pb, ea, pa], axis=1), np.stack([pa, pb, eb], axis=1))]
            owner += [k, k]
            order += [np.ones(len(k), np.int64), np.full(len(k), 2)]
            fine += [np.zeros(len(k), bool), np.zeros(len(k), bool)]
    owner, V, order, fine = (np.concatenate(x) for x in (owner, V, order, fine))
    srt = np.lexsort((order, owner))
    return owner[srt], V[srt], fine[srt]


def facet_points(model, subdivisions: int, corner: CornerRefinement | None = None) -> FacetPoints:
    """The contact points of every facet of ``model`` at ``subdivisions`` per edge (module docstring),
    with the finer points of ``corner`` (:class:`CornerRefinement`) on the triangles that reach its
    level.

    >>> import numpy as np
    >>> from kiriskin.sim.model import from_panels, Stiffness
    >>> m = from_panels(np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0.]]), [[0, 1, 2]], stiffness=Stiffness(E=1.0))
    >>> fp = facet_points(m, 2)
    >>> fp.n, float(fp.area.sum()), fp.node.tolist()
    (6, 2.0, [0, 1, 2, -1, -1, -1])
    >>> m2 = from_panels(np.array([[0, 0, 1], [2, 0, 0], [0, 2, 0.]]), [[0, 1, 2]], stiffness=Stiffness(E=1.0))
    >>> fc = facet_points(m2, 2, CornerRefinement(level=0.5, subdivisions=4))   # the corner above z = 0.5
    >>> round(float(fc.area.sum()), 12) == round(float(facet_points(m2, 2).area.sum()), 12)
    True
    """
    check_subdivisions("subdivisions", subdivisions)
    s = int(subdivisions)
    if corner is not None and not isinstance(corner, CornerRefinement):
        raise bad_value("corner", "a CornerRefinement or None", corner)
    if not model.panels:
        raise bad_value("model", "a model with facets (panels) for facet contact points", "no panels")
    tri, owner = _triangles(model)
    X = model.nodes
    P = X[tri]  # (T, 3, 3)
    A = 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    T = len(tri)
    refined = np.zeros(T, bool)
    if corner is not None:
        Pc = P
        if corner.positions is not None:
            if corner.positions.shape != X.shape:
                raise bad_value("corner.positions", f"one position per node of the model ({X.shape})",
                                corner.positions.shape)
            Pc = corner.positions[tri]
        n = np.asarray(corner.normal) / np.linalg.norm(corner.normal)
        h = Pc @ n  # (T, 3)
        refined = (h >= corner.level).any(axis=1)
    if corner is not None and corner.only and not refined.any():
        raise bad_value("corner", f"a level that some facet reaches (only its parts above carry points; the highest "
                        f"vertex is at {float(h.max()):.6g})", corner.level)
    plain = np.flatnonzero(~refined) if corner is None or not corner.only else np.zeros(0, np.int64)
    lat, subs = _lattice(s)
    L = len(lat)
    # the plain triangles: one key per (triangle, lattice point), equal for the same point of two facets:
    # a vertex is its node; an edge point its two nodes (sorted) and the weight of the first; else the
    # facet's own
    Tp = len(plain)
    nodes = np.broadcast_to(tri[plain][:, None, :], (Tp, L, 3))
    w = np.broadcast_to(lat[None, :, :], (Tp, L, 3))
    order3 = np.argsort(np.where(w > 0, nodes, np.iinfo(np.int64).max), axis=2, kind="stable")
    ns = np.take_along_axis(nodes, order3, axis=2)  # nonzero-weight nodes first, by node index
    ws = np.take_along_axis(w, order3, axis=2)
    count = (lat > 0).sum(axis=1)  # (L,) 1 vertex, 2 edge, 3 interior
    kind = np.broadcast_to(count[None, :], (Tp, L))
    tt = np.broadcast_to(plain[:, None], (Tp, L))
    ll = np.broadcast_to(np.arange(L)[None, :], (Tp, L))
    keys = [np.stack([kind,
                      np.where(kind == 3, tt, ns[..., 0]),
                      np.where(kind == 3, ll, np.where(kind == 2, ns[..., 1], 0)),
                      np.where(kind == 2, ws[..., 0], 0)], axis=-1).reshape(-1, 4)]
    pnodes, pw = [ns.reshape(-1, 3)], [ws.reshape(-1, 3) / s]
    powner = [np.repeat(owner[plain], L)]
    # each point's share of its sub-triangles' areas: (candidate rows, weights), in that order
    sub_rows = [(np.arange(Tp)[:, None] * L + subs.ravel()[None, :]).ravel()]
    sub_w = [np.repeat(A[plain] / (3.0 * len(subs)), 3 * len(subs))]
    # the refined triangles' pieces: a vertex is its node, every other point its piece's own
    own = 0
    rt = np.flatnonzero(refined)
    if len(rt):
        pt, V, fine = _pieces(Pc[rt], h[rt], corner.level, corner.only)
        pt = rt[pt]  # each piece's triangle
        sp_ = np.where(fine, corner.subdivisions, s)
        Lp = (sp_ + 1) * (sp_ + 2) // 2
        start = np.concatenate([[0], np.cumsum(Lp)[:-1]])  # each piece's first candidate row (after the plain)
        own = int(Lp.sum())
        kk = np.empty((own, 4), np.int64)
        nn = np.empty((own, 3), np.int64)
        bb = np.empty((own, 3))
        oo = np.empty(own, np.int64)
        rows_g, w_g, at_g = [], [], []
        for sg in np.unique(sp_):  # one group per lattice: all its pieces at once
            g = np.flatnonzero(sp_ == sg)
            lp, sbp = _lattice(int(sg))
            bary = np.matmul((lp / sg)[None], V[g])  # (G, Lp, 3) in the triangle's vertices
            vert = (bary == 1.0).any(axis=2)
            vnode = np.take_along_axis(tri[pt[g]], np.argmax(bary, axis=2), axis=1)
            rows = start[g][:, None] + np.arange(len(lp))[None, :]
            kk[rows] = np.stack([np.where(vert, 1, 4), np.where(vert, vnode, rows), np.zeros_like(rows),
                                 np.zeros_like(rows)], axis=-1)
            nn[rows] = tri[pt[g]][:, None, :]
            bb[rows] = bary
            oo[rows] = owner[pt[g]][:, None]
            area = A[pt[g]] * np.abs(np.linalg.det(V[g]))
            rows_g.append((Tp * L + start[g][:, None] + sbp.ravel()[None, :]).ravel())
            w_g.append(np.repeat(area / (3.0 * len(sbp)), 3 * len(sbp)))
            at_g.append(np.repeat(g, 3 * len(sbp)))
        srt = np.argsort(np.concatenate(at_g), kind="stable")  # the pieces' order, as one loop would
        keys.append(kk)
        pnodes.append(nn)
        pw.append(bb)
        powner.append(oo)
        sub_rows.append(np.concatenate(rows_g)[srt])
        sub_w.append(np.concatenate(w_g)[srt])
    keys = np.concatenate(keys)
    uniq, first, inv = _unique_rows(keys, (5, max(T, model.n_nodes, own), max(L, model.n_nodes), s + 1))
    n_pts = len(uniq)
    # rows of W from each point's first occurrence: its nonzero weights
    fn, fw = np.concatenate(pnodes)[first], np.concatenate(pw)[first]
    mask = fw != 0
    rows = np.repeat(np.arange(n_pts), mask.sum(axis=1))
    W = sp.csr_matrix((fw[mask], (rows, fn[mask])), shape=(n_pts, model.n_nodes))
    area = np.bincount(inv[np.concatenate(sub_rows)], weights=np.concatenate(sub_w), minlength=n_pts)
    node = np.where(uniq[:, 0] == 1, uniq[:, 1], -1)
    facet = np.concatenate(powner)[first]
    # the nodes first, in node order (np.unique sorts the vertices' keys first, by node), then the rest
    return FacetPoints(W, area, node.astype(np.int64), facet.astype(np.int64))
