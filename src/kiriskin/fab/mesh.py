"""Triangle meshes of the folded sheet and the folded tube at any θ, and their writers.

The sheet mesh is the rigid configuration of :func:`kiriskin.configuration.configure`
tiled ``n × m`` (in mm): every panel (an octagon, a fan of 6 triangles) and every
flap whose panel is in the sheet (one triangle ``(O, T, Q)``), the same pieces as the
cut layout (:func:`kiriskin.fab.layout.sheet_parts`). Without thickness, vertices are
shared by the pattern's combinatorics (a pivot is one vertex of its two panels and
four flaps, a tip one vertex of its two flaps), never by merging coincident
coordinates. Surface pieces are wound counter-clockwise seen from the material's top side: the
side that faced up (+z) in the flat sheet, which the fold's rigid motion carries along (panels
face +z, flaps the pop-up's outside; outward on a tube), so the winding is consistent across
shared edges at every θ — also where the folded state alone cannot tell, a flap standing
vertical on its partner at the fold's end (θ = min λ). With
``thickness`` the sheet (or tube) becomes **one closed, outward-oriented 2-manifold**: the
surface with coincident points merged and T-junctions split (a flap's fold line ends inside
its panel's edge) is offset by half the thickness to each side (least-squares offsets that keep
the thickness across folds) and closed along its boundary, so an STL reader that merges equal
coordinates finds it watertight, a volume, one body (:func:`_solid`). This needs one thickness
and a state where no two pieces lie on each other; at the end of the fold (a hinge folded
flat) or with a separate ``panel_thickness`` (or ``solid=False``) every piece is a closed prism
instead, and those touch along their fold lines (:func:`closed_pieces` counts them).
What a user's tool finds in the written file — equal coordinates merged, so touching pieces
join into bodies — is :func:`reader_view` (trimesh's numbers; ``kiriskin mesh`` reports it).

The tube mesh wraps ``n_axial × n_circ`` cells (the cell's x is the axis) onto the
regular ``2·n_circ``-gon prism whose faces are the panel rows: at θ the lattice stays
rectangular and the pivots of each horizontal hinge line stay collinear, so the
prism's corners run through them and every panel is placed rigidly on its face
(side ``|a2'|/2``). Flaps of hinges that straddle a corner keep their lengths: the tip
is found again by trilateration (``|OT| = ℓ``, ``|TQ±| = b``) on the outer side,
so it pops a little more than in the flat sheet; the other tips follow their face.

Writers (one consistent path, a registry like the cut files): STL, OBJ and PLY through
trimesh (normals included), VTU/VTK through meshio (kiriskin's one VTK writer); glTF binary
(``.glb``) written here with numpy (metres and +Y up, as glTF requires, one primitive per
part kind so viewers colour hinge types, vertex normals) — kept hand-written because
trimesh's glTF export cannot give each hinge type its own material on shared vertices;
:func:`write_series` writes a ParaView ``.pvd`` time series over θ.

>>> from kiriskin import catalogue
>>> msh = sheet_mesh(catalogue.get("SN"), 0.2, L=25.0)
>>> msh.points.shape[1], len(msh.triangles), sorted(set(msh.hinge_type.tolist()))
(3, 40, [0, 1, 2, 3, 4])
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kiriskin.colours import PART_RGBA
from kiriskin.configuration import Configuration, configure
from kiriskin.design import Design
from kiriskin.errors import DataFormatError, bad_value
from kiriskin.fab.layout import scaled_design, sheet_parts
from kiriskin.fileio import atomic_open, atomic_path, write_pvd
from kiriskin.geometry import CORNERS, HINGES

PANEL, FLAP = 0, 1


@dataclass(frozen=True)
class Mesh:
    """Triangles in mm.

    ``kind`` (per triangle): 0 panel, 1 flap; ``hinge_type``: 0 for panels, 1..4 for
    flaps; ``piece``: index of the panel or flap the triangle belongs to.
    """

    points: np.ndarray
    triangles: np.ndarray
    kind: np.ndarray
    hinge_type: np.ndarray
    piece: np.ndarray
    name: str = ""
    theta: float = 0.0
    meta: dict = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return int(len(self.points))

    def cell_data(self) -> dict[str, np.ndarray]:
        return {"kind": self.kind, "hinge_type": self.hinge_type, "piece": self.piece}


# ----------------------------------------------------------------- construction
class _Builder:
    """Collects pieces. With ``orient`` a surface piece is wound counter-clockwise seen from
    the side that faced up (+z) in the flat sheet, its position there (``ref``) given with
    each piece: the material's top side, carried by the fold's rigid motion (outward on a
    tube), so the winding is consistent across every fold, also where a flap stands
    vertical or lies on its partner (a hinge folded flat) and the folded state alone cannot tell."""

    def __init__(self, tol: float, orient: bool = True):
        self.orient = orient
        self.keys: dict = {}
        self.points: list[np.ndarray] = []
        self.tris: list[tuple[int, int, int]] = []
        self.kind: list[int] = []
        self.htype: list[int] = []
        self.piece: list[int] = []
        self.n_pieces = 0
        self.tol = tol

    def vertex(self, key, pos) -> int:
        if key is None or key not in self.keys:
            self.points.append(np.asarray(pos, float))
            idx = len(self.points) - 1
            if key is not None:
                self.keys[key] = idx
            return idx
        return self.keys[key]

    def add_piece(self, keys, pos, kind: int, htype: int, thickness: float | None, ref=None) -> None:
        pos = np.asarray(pos, float)
        flip = False
        if thickness is None and self.orient and ref is not None:  # the top side of the flat sheet
            ref = np.asarray(ref, float)
            flip = bool(np.cross(ref[1:-1] - ref[0], ref[2:] - ref[0]).sum(axis=0)[2] < 0)
        keep = [0]
        for i in range(1, len(pos)):  # drop zero-length edges (a design on its admissibility bound)
            if np.linalg.norm(pos[i] - pos[keep[-1]]) > self.tol:
                keep.append(i)
        if len(keep) > 2 and np.linalg.norm(pos[keep[-1]] - pos[keep[0]]) <= self.tol:
            keep.pop()
        pos = pos[keep]
        keys = [keys[i] for i in keep]
        k = len(pos)
        if flip and k >= 3:  # reverse, keeping the first vertex first
            order = [0] + list(range(k - 1, 0, -1))
            pos, keys = pos[order], [keys[i] for i in order]
        pid = self.n_pieces
        self.n_pieces += 1

        def tri(a, b, c):
            self.tris.append((a, b, c))
            self.kind.append(kind)
            self.htype.append(htype)
            self.piece.append(pid)

        if thickness is None:
            idx = [self.vertex(key, p) for key, p in zip(keys, pos)]
            for i in range(1, k - 1):
                tri(idx[0], idx[i], idx[i + 1])
            return
        nrm = np.zeros(3)
        for i in range(1, k - 1):
            nrm += np.cross(pos[i] - pos[0], pos[i + 1] - pos[0])
        nrm /= np.linalg.norm(nrm)
        top = [self.vertex(None, p + 0.5 * thickness * nrm) for p in pos]
        bot = [self.vertex(None, p - 0.5 * thickness * nrm) for p in pos]
        for i in range(1, k - 1):
            tri(top[0], top[i], top[i + 1])
            tri(bot[0], bot[i + 1], bot[i])
        for i in range(k):
            j = (i + 1) % k
            tri(bot[i], bot[j], top[j])
            tri(bot[i], top[j], top[i])

    def mesh(self, name: str, theta: float, meta: dict) -> Mesh:
        return Mesh(np.array(self.points), np.array(self.tris, dtype=np.int64), np.array(self.kind),
                    np.array(self.htype), np.array(self.piece), name, float(theta), meta)


def _panel_keys(p: int, cell) -> list:
    """Combinatorial keys of a panel's 8 vertices (pivots shared, corner points ``R`` own)."""
    keys = [None] * 8
    for i, c in enumerate(CORNERS[4 * p: 4 * p + 4]):
        j = i
        k = c.hinge
        incoming_vertical = j in (0, 2)
        pivot_on_incoming = (HINGES[k].e[0] == 0) == incoming_vertical
        hc = (cell[0] + c.offset[0], cell[1] + c.offset[1])
        o_key, r_key = ("O", k, hc), ("R", tuple(cell), p, j)
        keys[2 * j], keys[2 * j + 1] = (o_key, r_key) if pivot_on_incoming else (r_key, o_key)
    return keys


def _check_thickness(name: str, t):
    if t is None:
        return None
    if not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
        raise bad_value(name, f"{name} > 0 mm (or None for a surface)", t)
    return float(t)


#: a solid's vertex offset is at most thickness / (2 MITER_COS_MIN) long (sharp folds)
MITER_COS_MIN = 0.3


def merge_coincident(points: np.ndarray, triangles: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Points closer than ``tol`` made one vertex (what an STL reader does); returns
    ``(points, triangles)`` with the first point of each group kept."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(points)
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(label.max() + 1, n)
    np.minimum.at(first, label, np.arange(n))
    order = np.argsort(first)  # new vertex ids in the order of their first point
    new_id = np.empty_like(order)
    new_id[order] = np.arange(len(order))
    return points[first[order]], new_id[label][triangles]


def split_t_junctions(points: np.ndarray, triangles: np.ndarray, tol: float, *,
                      passes: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Triangles with every T-junction removed: a vertex lying inside a boundary edge of
    another triangle (a flap's fold-line end on a panel's edge) splits that triangle in two,
    so the two pieces share the edge. Returns the new triangles (same points) and, for each,
    the index of the triangle it came from."""
    from scipy.spatial import cKDTree

    T = np.asarray(triangles)
    P = np.asarray(points, float)
    src = np.arange(len(T))
    for _ in range(passes):
        directed = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
        _, inv, cnt = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True, return_counts=True)
        bnd = np.flatnonzero(cnt[inv.ravel()] == 1)
        if bnd.size == 0:
            return T, src
        a, b = directed[bnd, 0], directed[bnd, 1]
        bverts = np.unique(directed[bnd])
        ab = P[b] - P[a]
        length = np.linalg.norm(ab, axis=1)
        near = cKDTree(P[bverts]).query_ball_point(0.5 * (P[a] + P[b]), 0.5 * length + tol)
        sizes = np.fromiter((len(c) for c in near), np.int64, len(near))
        if sizes.sum() == 0:
            return T, src
        e = np.repeat(np.arange(len(bnd)), sizes)
        c = bverts[np.concatenate([np.asarray(x, np.int64) for x in near if len(x)])]
        s = np.einsum("ij,ij->i", P[c] - P[a[e]], ab[e]) / length[e] ** 2
        dist = np.linalg.norm(P[c] - P[a[e]] - s[:, None] * ab[e], axis=1)
        ok = (c != a[e]) & (c != b[e]) & (dist <= tol) & (s * length[e] > tol) & ((1 - s) * length[e] > tol)
        if not ok.any():
            return T, src
        e, c, s = e[ok], c[ok], s[ok]
        first = np.lexsort((s, e))  # per edge the junction nearest its start
        e, c = e[first], c[first]
        keep_e = np.r_[True, e[1:] != e[:-1]]
        e, c = e[keep_e], c[keep_e]
        face, slot = bnd[e] % len(T), bnd[e] // len(T)
        _, one = np.unique(face, return_index=True)  # one split per triangle and pass
        face, slot, c = face[one], slot[one], c[one]
        x, y, z = T[face, slot], T[face, (slot + 1) % 3], T[face, (slot + 2) % 3]
        keep = np.ones(len(T), bool)
        keep[face] = False
        T = np.concatenate([T[keep], np.stack([x, c, z], axis=1), np.stack([c, y, z], axis=1)])
        src = np.concatenate([src[keep], src[face], src[face]])
    raise bad_value("mesh", f"no T-junction left after {passes} passes", "a mesh with more", cls=DataFormatError)


def _solid(surf: Mesh, thickness: float, tol: float) -> Mesh | None:
    """One closed, outward-oriented 2-manifold of ``thickness`` about the surface ``surf``.

    The surface (its coincident points merged, its T-junctions split) is offset by ``±o`` at each vertex, ``o`` the
    least-squares point at distance ``thickness/2`` from the planes of its faces (the face
    normal on a flat part, the miter point on a fold: the skin keeps its thickness across
    folds; at most ``thickness / (2 MITER_COS_MIN)`` long), and its boundary edges are closed
    by walls. ``None``
    when the merged surface is not an oriented 2-manifold with boundary (a state where pieces
    lie on each other, e.g. a hinge folded flat at the end of the fold).
    """
    P, T = merge_coincident(surf.points, surf.triangles, tol)
    if np.any((T[:, 0] == T[:, 1]) | (T[:, 1] == T[:, 2]) | (T[:, 2] == T[:, 0])):
        return None
    T, origin = split_t_junctions(P, T, tol)
    directed = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    face_of = np.tile(np.arange(len(T)), 3)
    _, dcount = np.unique(directed, axis=0, return_counts=True)
    und, inverse, ucount = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True, return_counts=True)
    if dcount.max() > 1 or ucount.max() > 2:
        return None
    if not _vertices_manifold(T, len(P)):
        return None
    v = P[T]
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    twice_area = np.linalg.norm(fn, axis=1, keepdims=True)
    if not np.all(np.isfinite(fn)) or np.any(twice_area <= (tol * tol)):  # a sliver has no normal
        return None
    fn /= twice_area
    # offset of each vertex: o with o . n_f = thickness/2 for its faces (least squares, angle-weighted;
    # the minimum-norm solution where the faces span fewer than 3 directions: the face normal on a
    # flat part, the miter point on a fold), at most thickness / (2 MITER_COS_MIN) long
    A = np.zeros((len(P), 3, 3))
    rhs = np.zeros((len(P), 3))
    for i in range(3):
        a, b = v[:, (i + 1) % 3] - v[:, i], v[:, (i + 2) % 3] - v[:, i]
        ang = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))
        np.add.at(A, T[:, i], ang[:, None, None] * fn[:, :, None] * fn[:, None, :])
        np.add.at(rhs, T[:, i], ang[:, None] * fn)
    offset = np.einsum("vij,vj->vi", np.linalg.pinv(A, rcond=1e-8, hermitian=True), 0.5 * thickness * rhs)
    length = np.linalg.norm(offset, axis=1, keepdims=True)
    offset *= np.minimum(1.0, 0.5 * thickness / MITER_COS_MIN / length)
    n = len(P)
    points = np.concatenate([P + offset, P - offset])
    boundary = ucount[inverse.ravel()] == 1
    a, b = directed[boundary, 0], directed[boundary, 1]
    walls = np.concatenate([np.stack([b, a, a + n], axis=1), np.stack([b, a + n, b + n], axis=1)])
    tris = np.concatenate([T, T[:, ::-1] + n, walls])
    src = origin[np.concatenate([np.arange(len(T)), np.arange(len(T)), face_of[boundary], face_of[boundary]])]
    meta = dict(surf.meta, solid=True)
    return Mesh(points, tris.astype(np.int64), surf.kind[src], surf.hinge_type[src], surf.piece[src], surf.name,
                surf.theta, meta)


def _vertices_manifold(T: np.ndarray, n: int) -> bool:
    """Every vertex's triangles form one fan joined through its edges (no pinched vertex).

    Corners ``3 t + k`` (vertex ``T[t, k]`` of triangle ``t``) of one vertex are joined when
    their triangles share an edge at that vertex; a vertex is manifold if its corners are one
    connected component. ``T`` must have every edge in at most two triangles.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    edges = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    tri = np.tile(np.arange(len(T)), 3)
    key = np.sort(edges, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    ks, ts = key[order], tri[order]
    same = np.all(ks[1:] == ks[:-1], axis=1)
    t1, t2, shared = ts[:-1][same], ts[1:][same], ks[:-1][same]

    def corner(t, v):
        return 3 * t + np.argmax(T[t] == v[:, None], axis=1)

    rows = np.concatenate([corner(t1, shared[:, 0]), corner(t1, shared[:, 1])])
    cols = np.concatenate([corner(t2, shared[:, 0]), corner(t2, shared[:, 1])])
    m = 3 * len(T)
    _, comp = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m)), directed=False)
    fans = np.unique(np.stack([T.ravel(), comp], axis=1), axis=0)
    return bool(len(fans) == len(np.unique(T.ravel())))


def _lat3(c: Configuration, cell) -> np.ndarray:
    v = np.asarray(cell, float) @ c.lattice
    return np.array([v[0], v[1], 0.0])


def _one_solid(build, t: float | None, tp: float | None, solid: bool | None, size: float) -> Mesh | None:
    """The thick mesh as one solid (:func:`_solid`) when asked for and possible, else ``None``
    (the caller then builds closed pieces); ``solid=True`` raises when it is not possible."""
    if solid is not None and not isinstance(solid, bool):
        raise bad_value("solid", "True, False or None", solid)
    if t is None:
        if solid:
            raise bad_value("solid", "a thickness given (a surface has no volume)", solid)
        return None
    if solid is False:
        return None
    if tp != t:
        if solid:
            raise bad_value("solid", "panel_thickness equal to thickness (one skin thickness)", (t, tp))
        return None
    surf = build()
    out = _solid(surf, t, SOLID_MERGE_REL * size)
    if out is None and solid:
        raise bad_value("solid", "a state where no two pieces lie on each other (here a hinge is folded flat)",
                        surf.theta)
    if out is not None:
        out.meta.update(thickness=t, panel_thickness=tp)
    return out


#: points of the surface closer than this times the cell size are one vertex of the solid
SOLID_MERGE_REL = 1e-6


def sheet_mesh(design: Design, theta: float, n: int = 1, m: int = 1, *, L: float | None = None,
               Lx: float | None = None, Ly: float | None = None, thickness: float | None = None,
               panel_thickness: float | None = None, orient: bool = True, solid: bool | None = None) -> Mesh:
    """Mesh of an ``n × m`` sheet folded to θ (mm); see the module docstring.

    ``thickness`` (mm) gives the skin a thickness: by default (``solid=None``) the whole sheet
    is one closed 2-manifold (:func:`_solid`) when that is possible — one thickness, no two
    pieces lying on each other — else every piece is a closed prism; ``solid=False`` always
    gives the prisms, ``solid=True`` insists on one solid. ``panel_thickness`` (mm, default
    ``thickness``) gives the panels their own (e.g. 0.5 mm stiffening panels; prisms).
    ``orient=False`` keeps every piece in the pattern's vertex order (the same vertex
    numbering at every θ) instead of winding it to face +z.
    """
    d = scaled_design(design, L, Lx, Ly)
    t = _check_thickness("thickness", thickness)
    tp = _check_thickness("panel_thickness", panel_thickness) if panel_thickness is not None else t
    if tp is not None and t is None:
        raise bad_value("thickness", "given whenever panel_thickness is", thickness)
    one = _one_solid(lambda: sheet_mesh(d, theta, n, m), t, tp, solid, max(d.Lx, d.Ly))
    if one is not None:
        return one
    c, flat = configure(d, theta), configure(d, 0.0)
    parts = sheet_parts(n, m)
    b = _Builder(tol=1e-9 * max(d.Lx, d.Ly), orient=orient)
    for cell, p in parts.panels:
        b.add_piece(_panel_keys(p, cell), c.panels[p] + _lat3(c, cell), PANEL, 0, tp, ref=flat.panels[p])
    types = c.geometry.hinge_type
    for (k, hc), sides in parts.hinges.items():
        for s in sides:
            keys = [("O", k, hc), ("T", k, hc), ("Q", k, s, hc)]
            b.add_piece(keys, c.flaps[k, s] + _lat3(c, hc), FLAP, int(types[k]), t, ref=flat.flaps[k, s])
    meta = {"design": d.label(), "what": f"sheet {n}x{m}", "L_mm": d.Lx, "thickness": t,
            "panel_thickness": tp, "lattice": c.lattice.tolist()}
    return b.mesh(f"{d.label()} sheet {n}x{m}", c.theta, meta)


@dataclass(frozen=True)
class Prism:
    """The regular ``K``-gon prism a tube is wrapped on (axis along x, mm)."""

    sides: int
    side: float
    y_bottom: float  # sheet y of the corner below face 0

    @property
    def apothem(self) -> float:
        return self.side / (2.0 * math.tan(math.pi / self.sides))

    def frame(self, r: int):
        phi = -math.pi / 2 - 2.0 * math.pi * r / self.sides
        nrm = np.array([0.0, math.cos(phi), math.sin(phi)])
        tan = np.array([0.0, math.sin(phi), -math.cos(phi)])
        start = self.apothem * nrm - 0.5 * self.side * tan
        return start, tan, nrm

    def place(self, pts, r: int) -> np.ndarray:
        """Map sheet points ``(x, y, z)`` of panel row ``r`` onto face ``r`` (rigid)."""
        pts = np.asarray(pts, float)
        start, tan, nrm = self.frame(r)
        y0 = self.y_bottom + r * self.side
        out = start + (pts[..., 1:2] - y0) * tan + pts[..., 2:3] * nrm
        out[..., 0] += pts[..., 0]
        return out


def _tip(O, Qa, Qb, ridge: float, half_base: float, out) -> np.ndarray:
    """The point ``T`` with ``|OT| = ridge``, ``|TQa| = |TQb| = half_base`` farthest along ``out``.

    ``O`` and ``T`` lie in the bisector plane of ``Qa Qb`` (``|OQa| = |OQb|``); in it, with
    ``M`` the midpoint, ``m = |OM|``, ``q = |Qa - Qb| / 2``:
    ``x = (m² + q² + ridge² - half_base²) / (2m)`` along ``OM`` and ``sqrt(ridge² - x²)``
    across. A hinge folded flat (``Qa = Qb``) leaves ``T`` on a circle about ``OM``; it is
    then taken in the plane of ``OM`` and ``out``.
    """
    M = 0.5 * (Qa + Qb)
    ex = M - O
    m = float(np.linalg.norm(ex))
    ex = ex / m
    u = Qa - Qb
    q = 0.5 * float(np.linalg.norm(u))
    if q > 1e-12 * m:
        u = u / (2.0 * q)
        ez = np.cross(u, ex)
        ez = ez if np.dot(ez, out) >= 0 else -ez
    else:
        ez = out - np.dot(out, ex) * ex
        ez = ez / np.linalg.norm(ez)
    x = (m * m + q * q + ridge * ridge - half_base * half_base) / (2.0 * m)
    z2 = ridge * ridge - x * x
    z = math.sqrt(z2) if z2 > 0 else (0.0 if z2 > -1e-9 * ridge * ridge else math.nan)
    return O + x * ex + z * ez


def _row(cell, p: int) -> int:
    return 2 * cell[1] + (1 if p in (0, 1) else 0)  # TR, TL on top of each cell


def tube_mesh(design: Design, theta: float, n_circ: int = 4, n_axial: int = 5, *, L: float | None = None,
              Lx: float | None = None, Ly: float | None = None, thickness: float | None = None,
              panel_thickness: float | None = None, solid: bool | None = None) -> Mesh:
    """Mesh of the folded tube (``n_axial`` cells along x, ``n_circ`` around), mm; ``thickness``,
    ``panel_thickness`` and ``solid`` as for :func:`sheet_mesh` (the solid's outside faces
    away from the axis)."""
    d = scaled_design(design, L, Lx, Ly)
    t = _check_thickness("thickness", thickness)
    tp = _check_thickness("panel_thickness", panel_thickness) if panel_thickness is not None else t
    one = _one_solid(lambda: tube_mesh(d, theta, n_circ, n_axial), t, tp, solid, max(d.Lx, d.Ly))
    if one is not None:
        return one
    c = configure(d, theta)
    if not d.has_global_mechanism and theta > 0:
        raise bad_value("design", "a design with the global mechanism to fold a closed tube at theta > 0",
                        d.label())
    g = c.geometry
    # hinge 4 (y = 0, right) has its pivot on the corner between the rows of cell row 0
    o4 = c.panel_map(HINGES[4].cw[0], HINGES[4].cw[1])(g.pivots[4])
    side = float(np.linalg.norm(c.lattice[1])) / 2.0
    prism = Prism(2 * int(n_circ), side, float(o4[1]) - side)
    parts = sheet_parts(n_axial, n_circ, wrap_y=True)
    flat = configure(d, 0.0)  # the prism's map keeps the orientation: the sheet's top side faces outward
    b = _Builder(tol=1e-9 * max(d.Lx, d.Ly))
    for cell, p in parts.panels:
        b.add_piece(_panel_keys(p, cell), prism.place(c.panels[p] + _lat3(c, cell), _row(cell, p)), PANEL, 0, tp,
                    ref=flat.panels[p])
    types = g.hinge_type
    for (k, hc), sides in parts.hinges.items():
        h = HINGES[k]
        shift = _lat3(c, hc)
        rows = [_row((hc[0] + side_[1][0], hc[1] + side_[1][1]), side_[0]) for side_ in (h.cw, h.ccw)]
        O = prism.place(c.flaps[k, 0, 0] + shift, rows[0])
        Q = [prism.place(c.flaps[k, s, 2] + shift, rows[s]) for s in (0, 1)]
        if rows[0] == rows[1]:
            T = prism.place(c.flaps[k, 0, 1] + shift, rows[0])
        else:  # the hinge straddles a corner of the prism: keep the flaps rigid
            out = (prism.frame(rows[0])[2] + prism.frame(rows[1])[2]) * d.popup[k]
            T = _tip(O, Q[0], Q[1], float(g.length[k]), float(g.half_base[k]), out)
            if not np.all(np.isfinite(T)):
                raise bad_value("theta", "a state where the tube's corner hinges close", theta)
        for s in sides:
            keys = [("O", k, hc), ("T", k, hc), ("Q", k, s, hc)]
            b.add_piece(keys, np.array([O, T, Q[s]]), FLAP, int(types[k]), t, ref=flat.flaps[k, s])
    meta = {"design": d.label(), "what": f"tube {n_circ}x{n_axial}", "L_mm": d.Lx, "thickness": t,
            "panel_thickness": tp, "sides": prism.sides, "side": prism.side, "apothem": prism.apothem}
    return b.mesh(f"{d.label()} tube {n_circ}x{n_axial}", c.theta, meta)


# ------------------------------------------------------------------ topology
def edge_use(mesh: Mesh) -> dict:
    """How often each undirected edge is used, and directed-edge multiplicities."""
    tri = mesh.triangles
    directed = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    und = np.sort(directed, axis=1)
    _, counts = np.unique(und, axis=0, return_counts=True)
    _, dcounts = np.unique(directed, axis=0, return_counts=True)
    return {"undirected": counts, "directed": dcounts}


def is_watertight(mesh: Mesh) -> bool:
    """Every edge in exactly two triangles, used once in each direction (closed, oriented)."""
    use = edge_use(mesh)
    return bool(np.all(use["undirected"] == 2) and np.all(use["directed"] == 1))


def closed_pieces(mesh: Mesh) -> int:
    """Number of pieces that are each closed and outward-oriented (a thick mesh: all of them)."""
    if not len(mesh.triangles):
        return 0
    _, group = np.unique(mesh.piece, return_inverse=True)
    group = group.ravel()
    return int(np.sum(_closed_groups(mesh.points, mesh.triangles, group, int(group.max()) + 1)))


def _edge_uses(directed: np.ndarray, group: np.ndarray | None = None):
    """For the directed edges (m, 2) of a triangle list (its three edges per triangle, stacked), each
    edge counted within its ``group`` (per directed edge; ``None``: one group): ``inv`` (m,) the edge
    each belongs to, ``cnt`` the triangles of each edge, and ``reversed_ok`` per edge — True unless it
    is in exactly two triangles that use it in the same direction (an edge's two uses are adjacent once
    sorted by edge)."""
    und = np.sort(directed, axis=1)
    key = und if group is None else np.column_stack([group, und])
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    two = np.flatnonzero(cnt[inv] == 2)
    two = two[np.argsort(inv[two], kind="stable")]
    ok = np.ones(len(cnt), bool)
    ok[inv[two[0::2]]] = np.all(directed[two[0::2]] == directed[two[1::2]][:, ::-1], axis=1)
    return inv, cnt, ok


def _closed_groups(points: np.ndarray, triangles: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """Per group of triangles (``group`` per triangle, in ``[0, n_groups)``): closed and outward-oriented —
    every edge of the group in exactly two of its triangles, used once in each direction, and a
    positive enclosed volume."""
    T = np.asarray(triangles)
    directed = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    g = np.tile(group, 3)
    inv, cnt, ok = _edge_uses(directed, g)
    bad = np.zeros(n_groups, bool)
    np.logical_or.at(bad, g, (cnt[inv] != 2) | ~ok[inv])
    v = np.asarray(points, float)[T]
    vol = np.zeros(n_groups)
    np.add.at(vol, group, np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])) / 6.0)
    return ~bad & (vol > 0)


def volume(mesh: Mesh) -> float:
    """Signed enclosed volume (mm³): positive for outward-oriented closed meshes."""
    p = mesh.points[mesh.triangles]
    return float(np.sum(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))) / 6.0)


#: decimals to which an STL reader rounds coordinates (mm) before merging equal ones
#: (trimesh: ``tol.merge = 1e-8``; slicers merge equal float32 coordinates)
READER_MERGE_DIGITS = 8


@dataclass(frozen=True)
class ReaderView:
    """What a reader of the written STL finds: its triangles (float32 coordinates) with equal
    coordinates merged into one vertex, as trimesh's default load, slicers and viewers do.

    ``bodies``: groups of vertices joined by edges (trimesh's ``body_count``; pieces touching at
    a point or along an edge are one body); ``closed_bodies``: bodies each a closed, consistently
    wound volume (trimesh's ``is_volume`` on the body); ``watertight``: every edge in exactly two
    triangles; ``winding_consistent``: every edge in exactly two triangles is used once in each
    direction (edges in more are not judged, as in trimesh); ``boundary_edges`` (in one
    triangle) and ``nonmanifold_edges`` (in three or more: sheets meeting at a fold line).
    """

    points: int
    triangles: int
    bodies: int
    closed_bodies: int
    watertight: bool
    winding_consistent: bool
    boundary_edges: int
    nonmanifold_edges: int

    def as_dict(self) -> dict:
        return {"points": self.points, "triangles": self.triangles, "bodies": self.bodies,
                "closed_bodies": self.closed_bodies, "watertight": self.watertight,
                "winding_consistent": self.winding_consistent, "boundary_edges": self.boundary_edges,
                "nonmanifold_edges": self.nonmanifold_edges}


def reader_view(mesh: Mesh) -> ReaderView:
    """The mesh as an STL reader finds it (:class:`ReaderView`): coordinates stored as float32,
    rounded to :data:`READER_MERGE_DIGITS` decimals, equal ones one vertex."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    stored = mesh.points.astype(np.float32).astype(np.float64)[mesh.triangles.ravel()]
    key = np.round(stored * 10.0 ** READER_MERGE_DIGITS).astype(np.int64)
    uniq, label = np.unique(key, axis=0, return_inverse=True)
    n = len(uniq)
    T = label.reshape(-1, 3)
    first = np.full(n, len(stored))
    np.minimum.at(first, label.ravel(), np.arange(len(stored)))
    P = stored[first]
    directed = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    _, cnt, reversed_ok = _edge_uses(directed)
    graph = coo_matrix((np.ones(len(directed)), (directed[:, 0], directed[:, 1])), shape=(n, n))
    bodies, vbody = connected_components(graph, directed=False)
    # a body is closed when its every edge is in two triangles, reversed, and it encloses a positive volume
    closed = _closed_groups(P, T, vbody[T[:, 0]], bodies)
    return ReaderView(points=int(n), triangles=int(len(T)), bodies=int(bodies),
                      closed_bodies=int(np.sum(closed)), watertight=bool(np.all(cnt == 2)),
                      winding_consistent=bool(np.all(reversed_ok)), boundary_edges=int(np.sum(cnt == 1)),
                      nonmanifold_edges=int(np.sum(cnt > 2)))


# ------------------------------------------------------------------ writers
_MESH_FORMATS: dict[str, str] = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".vtu": "vtu", ".vtk": "vtk",
                                  ".glb": "glb"}


def mesh_formats() -> tuple[str, ...]:
    return tuple(sorted(_MESH_FORMATS))


def _format(path) -> str:
    ext = Path(path).suffix.lower()
    if ext not in _MESH_FORMATS:
        raise bad_value("mesh file", f"an extension among {mesh_formats()}", str(path))
    return _MESH_FORMATS[ext]


def _meshio(mesh: Mesh, with_data: bool):
    import meshio

    cell_data = {k: [np.asarray(v)] for k, v in mesh.cell_data().items()} if with_data else {}
    return meshio.Mesh(mesh.points, [("triangle", mesh.triangles)], cell_data=cell_data)


def _trimesh(mesh: Mesh):
    import trimesh

    return trimesh.Trimesh(mesh.points, mesh.triangles, process=False, validate=False)


def vertex_normals(mesh: Mesh) -> np.ndarray:
    """Unit normal per vertex: the area-weighted mean of its triangles' normals (z where they cancel)."""
    p = mesh.points[mesh.triangles]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # length = 2 area
    vn = np.zeros_like(mesh.points)
    for i in range(3):
        np.add.at(vn, mesh.triangles[:, i], fn)
    length = np.linalg.norm(vn, axis=1)
    zero = length <= 1e-300
    vn[zero], length[zero] = (0.0, 0.0, 1.0), 1.0
    return vn / length[:, None]


def write_mesh(mesh: Mesh, path) -> Path:
    """Write by extension: ``.stl`` (binary, facet normals), ``.obj`` and ``.ply`` (vertex normals)
    through trimesh; ``.vtu``/``.vtk`` (with cell data) through meshio; ``.glb`` here."""
    fmt = _format(path)
    path = Path(path)
    if fmt == "glb":
        with atomic_open(path, "wb") as fh:
            fh.write(glb_bytes(mesh))
        return path
    with atomic_path(path) as tmp:
        if fmt in ("stl", "obj", "ply"):
            tm = _trimesh(mesh)
            if fmt == "stl":
                data = tm.export(file_type="stl")
            elif fmt == "obj":
                data = tm.export(file_type="obj", include_normals=True, include_texture=False, write_texture=False,
                                 digits=15)
            else:
                data = tm.export(file_type="ply", encoding="binary", vertex_normal=True)
            Path(tmp).write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
        else:
            _meshio(mesh, True).write(tmp, file_format="vtu" if fmt == "vtu" else "vtk")
    return path


def read_mesh(path) -> tuple[np.ndarray, np.ndarray]:
    """Points (mm, z up) and triangles of a written mesh file (any format above). STL stores
    triangles only: equal coordinates are merged into one vertex."""
    fmt = _format(path)
    if fmt == "glb":
        return read_glb(path)
    if fmt in ("vtu", "vtk"):
        import meshio

        m = meshio.read(path, file_format=fmt)
        tris = np.concatenate([cb.data for cb in m.cells if cb.type == "triangle"])
        return np.asarray(m.points, float), tris
    import trimesh

    tm = trimesh.load(path, file_type=fmt, process=False, maintain_order=True, force="mesh")
    pts, tris = np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64)
    if fmt == "stl":
        pts, inverse = np.unique(pts, axis=0, return_inverse=True)
        tris = inverse.reshape(-1)[tris]
    return pts, tris


# glTF 2.0 binary: https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html (metres, +Y up)
_GLB_MAGIC, _JSON, _BIN = 0x46546C67, 0x4E4F534A, 0x004E4942
#: RGBA of panels and hinge types 1..4 (:data:`kiriskin.colours.PART_RGBA`, shared with every figure).
PART_COLOURS: dict[int, tuple[float, float, float, float]] = dict(PART_RGBA)
_Z_UP_TO_Y_UP = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


def glb_bytes(mesh: Mesh) -> bytes:
    """Binary glTF: one node, one mesh, one primitive per part kind (panels, hinge types 1..4)."""
    pos = (mesh.points * 1e-3) @ _Z_UP_TO_Y_UP.T
    pos32 = pos.astype("<f4")
    nrm32 = (vertex_normals(mesh) @ _Z_UP_TO_Y_UP.T).astype("<f4")
    nrm32 /= np.linalg.norm(nrm32, axis=1, keepdims=True)  # unit length in float32 too (glTF)
    blobs = [pos32.tobytes(), nrm32.tobytes()]
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(blobs[0]), "target": 34962},
             {"buffer": 0, "byteOffset": len(blobs[0]), "byteLength": len(blobs[1]), "target": 34962}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(pos32), "type": "VEC3",
                  "min": pos32.min(axis=0).tolist(), "max": pos32.max(axis=0).tolist()},
                 {"bufferView": 1, "componentType": 5126, "count": len(nrm32), "type": "VEC3"}]
    materials, primitives = [], []
    offset = len(blobs[0]) + len(blobs[1])
    for part in sorted(set(mesh.hinge_type.tolist())):
        idx = mesh.triangles[mesh.hinge_type == part].astype("<u4").ravel()
        data = idx.tobytes()
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), "target": 34963})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": int(idx.size),
                          "type": "SCALAR", "min": [int(idx.min())], "max": [int(idx.max())]})
        materials.append({"name": "panel" if part == 0 else f"hinge type {part}", "doubleSided": True,
                          "pbrMetallicRoughness": {"baseColorFactor": list(PART_COLOURS[part]),
                                                   "metallicFactor": 0.0, "roughnessFactor": 0.8}})
        primitives.append({"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": len(accessors) - 1,
                           "material": len(materials) - 1, "mode": 4})
        blobs.append(data)
        offset += len(data)
    binary = b"".join(blobs)
    binary += b"\0" * (-len(binary) % 4)
    doc = {"asset": {"version": "2.0", "generator": "kiriskin"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0, "name": mesh.name}], "meshes": [{"name": mesh.name, "primitives": primitives}],
           "materials": materials, "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(binary)}],
           "extras": {"units": "m", "source_units": "mm", "theta": mesh.theta}}
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(binary)
    return (struct.pack("<III", _GLB_MAGIC, 2, total) + struct.pack("<II", len(js), _JSON) + js
            + struct.pack("<II", len(binary), _BIN) + binary)


def read_glb(path) -> tuple[np.ndarray, np.ndarray]:
    """Points (mm, z up) and triangles of a ``.glb`` written by :func:`glb_bytes`."""
    data = Path(path).read_bytes()
    if len(data) < 28:
        raise DataFormatError(f"{path}: not a glTF 2.0 binary ({len(data)} bytes, shorter than its headers)")
    magic, version, total = struct.unpack_from("<III", data, 0)
    if magic != _GLB_MAGIC or version != 2 or total != len(data):
        raise DataFormatError(f"{path}: not a glTF 2.0 binary (magic {magic:#x}, version {version}, "
                         f"length {total} vs {len(data)})")
    jlen, jtype = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack_from("<II", data, 20 + jlen)
    if jtype != _JSON or btype != _BIN:
        raise DataFormatError(f"{path}: chunk types {jtype:#x}, {btype:#x}")
    binary = data[28 + jlen: 28 + jlen + blen]

    def accessor(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        dtype = {5126: "<f4", 5125: "<u4"}[a["componentType"]]
        width = {"VEC3": 3, "SCALAR": 1}[a["type"]]
        arr = np.frombuffer(binary, dtype=dtype, count=a["count"] * width,
                            offset=v["byteOffset"] + a.get("byteOffset", 0))
        return arr.reshape(-1, width) if width > 1 else arr

    prims = doc["meshes"][0]["primitives"]
    pts = accessor(prims[0]["attributes"]["POSITION"]).astype(float) @ _Z_UP_TO_Y_UP * 1e3
    tris = np.concatenate([accessor(p["indices"]).reshape(-1, 3) for p in prims]).astype(np.int64)
    return pts, tris


def write_series(meshes: list[Mesh], path) -> Path:
    """A ParaView time series: one ``.vtu`` per mesh beside ``path`` and the ``.pvd`` index (time = θ)."""
    path = Path(path)
    if path.suffix.lower() != ".pvd":
        raise bad_value("series file", "a .pvd path", str(path))
    folder = path.with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for i, msh in enumerate(meshes):
        f = folder / f"{path.stem}_{i:04d}.vtu"
        write_mesh(msh, f)
        entries.append((msh.theta, f"{folder.name}/{f.name}"))
    return write_pvd(path, entries)
