"""The pieces of a shell model of a kirigami skin, shared by the periodic cell and by sheets and tubes.

Every panel and flap is a convex polygon of keyed vertices. With crease strips (the default)
a flap is split into its ridge half-strip and the rest (:func:`flap_pieces`), a panel into the
strips along its fold edges and its stiffened rest (:func:`panel_pieces`); the vertices that
splits create inside other pieces' edges are inserted there (:func:`fix_t_junctions`), so the
mesh is conforming; :func:`shell_sections` gives the four sections' thickness and modulus
from the :class:`~kiriskin.specimen.Material`.
:class:`Shell` holds the options of the discretisation (mesh size, crease strip, ideal folds);
:func:`kiriskin.fe.build.build` lays the pieces out over a specimen's topology, and
:mod:`kiriskin.fe.cell` / :mod:`kiriskin.fe.layout` tie or merge their copies.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from kiriskin.errors import bad_value, is_positive_number
from kiriskin.fe import deck as D
from kiriskin.specimen.material import Material

#: Default crease strip: width (mm), thickness (None: the substrate's), modulus over E.
CREASE_WIDTH = 0.4
CREASE_MODULUS_RATIO = 0.5
#: Default element size (mm) for a 25 mm cell.
MESH_SIZE = 2.0
SECTION_NAMES = ("panel", "flap", "crease", "margin")
#: Element size in a strip over the strip's width.
STRIP_ELEMENT_RATIO = 2.0
#: Element size in a flap (crease model) over the crease width.
FLAP_ELEMENT_RATIO = 4.0

#: Relative distance (of the element size) below which a vertex lies on an edge (T-junctions).
ON_EDGE_TOL = 1e-9


@dataclass(frozen=True)
class Shell:
    """How the shell backend discretises a specimen (the backend's options, not the specimen's).

    ``mesh_size``: target element size (mm). ``crease_width``, ``crease_thickness`` (``None``: the
    substrate's), ``crease_modulus_ratio`` (the crease's modulus over ``E``): the fold strips
    (see :mod:`kiriskin.fe.build`), ignored with ``ideal_folds`` (every panel and flap its own body,
    the coincident nodes of a fold line tied in translation: perfect hinges).

    >>> Shell().mesh_size, Shell(ideal_folds=True).ideal_folds
    (2.0, True)
    >>> Shell(mesh_size=0.0)
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignError: mesh_size must satisfy mesh_size > 0 (mm), got 0.0
    """

    mesh_size: float = MESH_SIZE
    crease_width: float = CREASE_WIDTH
    crease_thickness: float | None = None
    crease_modulus_ratio: float = CREASE_MODULUS_RATIO
    ideal_folds: bool = False

    def __post_init__(self) -> None:
        if not is_positive_number(self.mesh_size):
            raise bad_value("mesh_size", "mesh_size > 0 (mm)", self.mesh_size)
        if not isinstance(self.ideal_folds, (bool, np.bool_)):
            raise bad_value("ideal_folds", "True or False", self.ideal_folds)
        if not self.ideal_folds and not is_positive_number(self.crease_width):
            raise bad_value("crease_width", "crease_width > 0 (mm)", self.crease_width)
        if not is_positive_number(self.crease_modulus_ratio):
            raise bad_value("crease_modulus_ratio", "crease_modulus_ratio > 0", self.crease_modulus_ratio)
        if self.crease_thickness is not None and not is_positive_number(self.crease_thickness):
            raise bad_value("crease_thickness", "None or crease_thickness > 0 (mm)", self.crease_thickness)

    def t_crease(self, material: Material) -> float:
        """The crease strip's thickness: ``crease_thickness``, else the substrate's."""
        return material.substrate if self.crease_thickness is None else float(self.crease_thickness)

    def strip_stiffness(self, material: Material) -> float:
        """The fold stiffness per unit length (N·mm/rad per mm) of the crease strip bent between rigid panels:
        its plate modulus over its width, ``(r E) t_c³ / (12 (1 − ν²)) / w_c`` (cylindrical bending)."""
        t = self.t_crease(material)
        return self.crease_modulus_ratio * material.E * t**3 / (12.0 * (1.0 - material.nu**2)) / self.crease_width

    def reproducing(self, crease_k: float, material: Material) -> "Shell":
        """This shell with the crease strip's modulus chosen so that the strip reproduces a crease law of
        ``crease_k`` per unit length (:meth:`strip_stiffness`; the bar-and-hinge model's ``crease_k``: one
        fold stiffness for both backends). Ideal folds have no strip to choose.

        >>> from kiriskin.specimen.material import PETG, PETG_CREASE_K
        >>> s = Shell().reproducing(PETG_CREASE_K, PETG)
        >>> round(s.strip_stiffness(PETG) / PETG_CREASE_K, 12), round(s.crease_modulus_ratio, 4)
        (1.0, 0.2863)
        """
        if self.ideal_folds:
            raise bad_value("ideal_folds", "False to reproduce a crease law with the strip", self.ideal_folds)
        if not is_positive_number(crease_k):
            raise bad_value("crease_k", "crease_k > 0 (N mm / rad per mm)", crease_k)
        return replace(self, crease_modulus_ratio=self.crease_modulus_ratio * crease_k / self.strip_stiffness(material))

    def matching(self, crease_k: float | None, material: Material) -> "Shell":
        """This shell with its strip reproducing ``crease_k`` (:meth:`reproducing`), or as it is when there is
        no crease law (``None``) or no strip (ideal folds): one fold stiffness for both backends, the rule of
        ``kiriskin compare`` and ``kiriskin fe --preset``."""
        return self if crease_k is None or self.ideal_folds else self.reproducing(crease_k, material)


def split(poly: list, X: dict, point, normal, make_key) -> tuple[list, list]:
    """Split convex polygon ``poly`` (keys) by the line through ``point`` ⟂ ``normal``.

    Returns (part with ``(x - point)·normal >= 0``, the other part); new vertices (keys
    from ``make_key(i)`` for the i-th crossing) are added to ``X``.
    """
    P = np.array([X[k] for k in poly])
    d = (P - point) @ normal
    scale = np.max(np.abs(P - P.mean(axis=0)))
    eps = 1e-9 * scale
    pos, neg = [], []
    crossing = 0
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        if d[i] >= -eps:
            pos.append(poly[i])
        if d[i] <= eps:
            neg.append(poly[i])
        if (d[i] > eps and d[j] < -eps) or (d[i] < -eps and d[j] > eps):
            t = d[i] / (d[i] - d[j])
            key = make_key(crossing)
            crossing += 1
            X[key] = P[i] + t * (P[j] - P[i])
            pos.append(key)
            neg.append(key)
    return pos, neg


def fix_t_junctions(polys, family, X, fam_of_vertex, scale) -> list[list]:
    """Insert into every polygon edge the split vertices lying inside it (vectorised over vertices).

    Within a family (a panel with its strips, a flap) always; across families unless the edge
    lies on a lattice line (where two panels face each other across a slit). ``scale``: the
    lattice's half periods ``(Lx, Ly)``, whose multiples are the lattice lines.
    """
    cand = list(fam_of_vertex)
    if not cand:
        return polys
    C = np.array([X[k] for k in cand], float)
    fam_ids = {f: i for i, f in enumerate(dict.fromkeys(fam_of_vertex.values()))}
    cf = np.array([fam_ids[fam_of_vertex[k]] for k in cand])
    cpos = {k: i for i, k in enumerate(cand)}
    out = []
    for poly, fam in zip(polys, family):
        fid = fam_ids.get(fam, -1)
        in_poly = np.zeros(len(cand), bool)
        in_poly[[cpos[v] for v in poly if v in cpos]] = True
        new = []
        for i, a in enumerate(poly):
            b = poly[(i + 1) % len(poly)]
            new.append(a)
            A, B = np.asarray(X[a], float), np.asarray(X[b], float)
            AB = B - A
            L2 = float(AB @ AB)
            ga, gb = A / scale, B / scale
            on_line = np.any((np.abs(ga - np.round(ga)) < 1e-9) & (np.abs(gb - np.round(gb)) < 1e-9)
                             & (np.round(ga) == np.round(gb)))
            ok = ~in_poly & ((cf == fid) | (not on_line))
            lo, hi = np.minimum(A, B) - 1e-9, np.maximum(A, B) + 1e-9
            box = ok & np.all((C >= lo) & (C <= hi), axis=1)
            if not np.any(box):
                continue
            idx = np.flatnonzero(box)
            t = (C[idx] - A) @ AB / L2
            dist = np.linalg.norm(A + t[:, None] * AB - C[idx], axis=1)
            hit = (t > 1e-9) & (t < 1 - 1e-9) & (dist < ON_EDGE_TOL * np.sqrt(L2))
            new += [cand[j] for _, j in sorted(zip(t[hit], idx[hit]))]
        out.append(new)
    return out


def flap_pieces(tri, X: dict, crease_width: float | None, make_key) -> list[tuple[list, int]]:
    """A flap ``(O, P, Q)`` (keys of ``X``) counter-clockwise, as ``(polygon, section)`` pieces: the whole
    triangle (``crease_width=None``: ideal folds), or its ridge half-strip within ``crease_width / 2``
    of ``O–P`` (section 2, the crease) and the rest (section 1); ``make_key(i)`` keys the i-th new vertex."""
    O, P, Q = tri
    Pv = np.array([X[v] for v in tri])
    c = (Pv[1, 0] - Pv[0, 0]) * (Pv[2, 1] - Pv[0, 1]) - (Pv[1, 1] - Pv[0, 1]) * (Pv[2, 0] - Pv[0, 0])
    poly = [O, Q, P] if c < 0 else [O, P, Q]
    if crease_width is None:
        return [(poly, 1)]
    e = X[P] - X[O]
    nrm = np.array([-e[1], e[0]]) / np.linalg.norm(e)
    if np.dot(X[Q] - X[O], nrm) < 0:
        nrm = -nrm
    far, near = split(poly, X, X[O] + 0.5 * crease_width * nrm, nrm, make_key)
    return [(near, 2), (far, 1)]


def add_pieces(pieces, fam, polys, section, family, fam_of_vertex, tags) -> None:
    """Append ``(polygon, section)`` pieces of one family; the new vertices (tagged ``tags``) belong to it."""
    for poly, sec in pieces:
        for v in poly:
            if v[0] == "v" and v[3][0] in tags:
                fam_of_vertex[v] = fam
        polys.append(poly)
        section.append(sec)
        family.append(fam)


def shell_sections(material: Material, t_crease: float, ratio: float) -> tuple[D.Section, ...]:
    """The four shell sections, in :data:`SECTION_NAMES` order: panel (``material.panel_t``), flap
    (the substrate), crease (``t_crease``, ``ratio · E``) and margin (the substrate)."""
    E, nu, t = material.E, material.nu, material.substrate
    return (D.Section("panel", material.panel_t, E, nu), D.Section("flap", t, E, nu),
            D.Section("crease", t_crease, ratio * E, nu), D.Section("margin", t, E, nu))


def check_flaps(g, crease_width: float, ideal_folds: bool) -> None:
    """The crease strip must fit in the smallest flap."""
    if not ideal_folds and crease_width / 2 >= float(np.min(g.half_base)):
        raise bad_value("crease_width", f"crease_width / 2 < the smallest flap half-base "
                                        f"{float(np.min(g.half_base)):.4g} mm", crease_width)


def panel_pieces(poly: list, folds, X: dict, crease_width: float, strip_key, margin_key) -> list[tuple[list, int]]:
    """A panel's polygon (keys of ``X``) as ``(polygon, section)`` pieces: along every corner edge
    ``O → Q → R`` of ``folds`` a strip ``crease_width`` wide inside the panel (its part along the fold
    ``O → Q`` the crease, section 2; along the cut ``Q → R`` plain substrate, section 3), and the
    stiffened rest (section 0). ``strip_key(j, i)``, ``margin_key(j, i)`` key the i-th new vertex of
    corner ``j``'s strip and margin."""
    out = []
    rest = poly
    for j, (O, Q, R) in enumerate(folds):
        e = X[R] - X[O]
        c = np.mean([X[v] for v in poly], axis=0)
        nrm = np.array([-e[1], e[0]]) / np.linalg.norm(e)
        if np.dot(c - X[O], nrm) < 0:
            nrm = -nrm
        rest, strip = split(rest, X, X[O] + crease_width * nrm, nrm, lambda i, j=j: strip_key(j, i))
        if R != Q:  # the strip's part along the cut Q -> R is plain substrate
            t = (X[R] - X[O]) / np.linalg.norm(X[R] - X[O])
            crease, margin = split(strip, X, X[Q], -t, lambda i, j=j: margin_key(j, i))
            out += [(crease, 2), (margin, 3)]
        else:
            out.append((strip, 2))
    out.append((rest, 0))
    return out


def piece_sizes(piece_section, family, mesh_size: float, crease_width: float, ideal_folds: bool) -> list[float]:
    """Target element size of every piece: narrow strips get elements about twice their width (no
    slivers across a fold), the flaps (small triangles next to the fine ridge strips) a few crease
    widths; with ideal folds every piece ``mesh_size``."""
    if ideal_folds:
        return [mesh_size] * len(piece_section)
    width_of = {0: mesh_size, 1: FLAP_ELEMENT_RATIO * crease_width / STRIP_ELEMENT_RATIO, 2: crease_width,
                3: crease_width}
    out = []
    for sec, fam in zip(piece_section, family):
        width = 0.5 * crease_width if fam[0] == "flap" and sec == 2 else width_of[sec]
        out.append(min(mesh_size, STRIP_ELEMENT_RATIO * width))
    return out


