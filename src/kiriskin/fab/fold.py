"""Crease patterns for origami software: FOLD 1.2 files and Origami Simulator's SVG.

The pattern is the flat ``n × m`` sheet (θ = 0) with the pieces of
:func:`kiriskin.fab.mesh.sheet_mesh`: every panel (an octagon) and every flap (a triangle)
is one face; vertices are shared by the pattern's combinatorics (a pivot belongs to its
panels and flaps), so every fold line is one edge between two faces.

Edges (``edges_assignment``, FOLD 1.2):

* ``"M"``/``"V"``: a fold line between two faces, mountain or valley at θ (seen from the
  +z side, the side the pop-ups rise to); ``edges_foldAngle`` in degrees, FOLD's sign
  convention (valley positive, mountain negative), measured on the folded sheet at θ;
* ``"C"``: a cut — an edge of one face that coincides with an edge of another face in the
  flat sheet (a slit: the two sides were one sheet before the laser);
* ``"B"``: every other edge of one face (the outer boundary, the edges of the openings and the
  free edges of the flaps).

A second frame (``file_frames[0]``, ``frame_classes = ["foldedForm"]``) holds the 3D
vertices at θ. The SVG flavour follows Origami Simulator's import: one ``<line>`` per edge,
stroke colour per element (``#ff0000`` mountain, ``#0000ff`` valley, ``#00ff00`` cut,
``#000000`` boundary) and stroke opacity ``|fold angle| / 180°``.

>>> from kiriskin import catalogue
>>> cp = crease_pattern(catalogue.get("SN"), 0.3)
>>> sorted(set(cp.assignment))
['B', 'C', 'M', 'V']
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import bad_value
from kiriskin.fileio import atomic_open

#: Origami Simulator's stroke colours per assignment
SVG_COLOURS = {"M": "#ff0000", "V": "#0000ff", "C": "#00ff00", "B": "#000000", "F": "#ffff00"}
FOLD_SPEC = 1.2


@dataclass(frozen=True, kw_only=True)
class CreasePattern:
    """Flat vertices (mm, (N, 2)), folded vertices at θ ((N, 3)), edges (E, 2), their
    assignments and fold angles (degrees), faces (counter-clockwise index lists)."""

    flat: np.ndarray
    folded: np.ndarray
    edges: np.ndarray
    assignment: tuple[str, ...]
    fold_angle: np.ndarray
    faces: tuple[tuple[int, ...], ...]
    theta: float
    name: str


def _pieces(mesh) -> tuple[list[list[int]], list[int]]:
    """Each piece's polygon (its fan rebuilt) and its kind (0 panel, 1 flap)."""
    order = np.argsort(mesh.piece, kind="stable")
    tri, piece, kind = mesh.triangles[order], mesh.piece[order], mesh.kind[order]
    starts = np.flatnonzero(np.r_[True, piece[1:] != piece[:-1]])
    ends = np.r_[starts[1:], len(piece)]
    polys = [[int(v) for v in tri[s]] + [int(r[2]) for r in tri[s + 1:e]] for s, e in zip(starts, ends)]
    return polys, [int(kind[s]) for s in starts]


def _split_panel_edges(faces: list[list[int]], kinds: list[int], flat: np.ndarray, tol: float) -> None:
    """Insert each flap's own fold corner ``Q`` (a vertex of that flap only) into the panel edge
    ``O R`` it lies on, so that the fold line ``O Q`` is an edge of both the flap and the panel."""
    uses: dict[int, list[int]] = {}
    for fi, f in enumerate(faces):
        for v in f:
            uses.setdefault(v, []).append(fi)
    for fi, f in enumerate(faces):
        if kinds[fi] != 1:
            continue
        own = [v for v in f if uses[v] == [fi]]
        shared = [v for v in f if v not in own]
        for q in own:
            for o in shared:
                for pi in uses[o]:
                    if kinds[pi] != 0:
                        continue
                    poly = faces[pi]
                    k = poly.index(o)
                    for nb in (poly[(k + 1) % len(poly)], poly[k - 1]):
                        a, b, x = flat[o], flat[nb], flat[q]
                        if np.linalg.norm(x - b) <= tol:  # Q is the panel's corner R: one vertex
                            f[f.index(q)] = nb
                            break
                        t = np.dot(x - a, b - a) / np.dot(b - a, b - a)
                        off = np.linalg.norm(a + t * (b - a) - x)
                        if tol < t * np.linalg.norm(b - a) and (1 - t) * np.linalg.norm(b - a) > tol and off <= tol:
                            j = poly.index(nb)
                            poly.insert(j if (k + 1) % len(poly) == j else k, q)
                            break
                    else:
                        continue
                    break


def crease_pattern(design: Design, theta: float, n: int = 1, m: int = 1, *, L: float | None = None) -> CreasePattern:
    """The crease pattern of an ``n × m`` sheet with its fold angles at ``theta`` (rad)."""
    from kiriskin.fab.mesh import sheet_mesh

    if not (0.0 <= float(theta) <= min(design.lam)):
        raise bad_value("theta", f"0 <= theta <= min(lam) = {min(design.lam):.6g}", theta)
    # orient=False: the same vertex numbering at every theta (faces are oriented here, in the flat pattern)
    flat_mesh = sheet_mesh(design, 0.0, n, m, L=L, orient=False)
    folded_mesh = sheet_mesh(design, float(theta), n, m, L=L, orient=False)
    # mountain or valley is the pattern's, not the state's: read it halfway (a fold that closes
    # completely at theta = min lam reaches +-180 degrees, where the sign is not defined)
    sign_mesh = sheet_mesh(design, 0.5 * (float(theta) if theta > 0 else min(design.lam)), n, m, L=L, orient=False)
    faces, kinds = _pieces(flat_mesh)
    for other in (folded_mesh, sign_mesh):
        if faces != _pieces(other)[0] or len(flat_mesh.points) != len(other.points):
            raise bad_value("theta", "a state with the same pieces as the flat sheet", theta)
    flat = flat_mesh.points[:, :2].copy()
    folded = folded_mesh.points.copy()
    halfway = sign_mesh.points.copy()
    scale = float(np.ptp(flat, axis=0).max()) or 1.0
    _split_panel_edges(faces, kinds, flat, 1e-9 * scale)
    used = np.unique(np.concatenate([np.asarray(f) for f in faces]))
    renum = np.full(len(flat), -1)
    renum[used] = np.arange(len(used))
    faces = [[int(renum[v]) for v in f] for f in faces]
    flat, folded, halfway = flat[used], folded[used], halfway[used]
    # counter-clockwise faces in the flat pattern
    out_faces = []
    for f in faces:
        p = flat[f]
        area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        out_faces.append(tuple(f if area > 0 else f[::-1]))
    # edges and the faces on their left (as the face runs) / right
    left: dict[tuple[int, int], int] = {}
    for fi, f in enumerate(out_faces):
        for a, b in zip(f, f[1:] + f[:1]):
            left[(a, b)] = fi
    keys = sorted({(min(a, b), max(a, b)) for a, b in left})
    edges = np.array(keys, dtype=np.int64).reshape(-1, 2)
    normals = np.array([_normal(folded[list(f)]) for f in out_faces])
    normals_half = np.array([_normal(halfway[list(f)]) for f in out_faces])
    tol = 1e-9 * scale
    single = [(a, b) for a, b in keys if ((a, b) in left) != ((b, a) in left)]
    seg_key = {}
    for a, b in single:
        k = tuple(sorted((tuple(np.round(flat[a] / tol).astype(np.int64)), tuple(np.round(flat[b] / tol).astype(np.int64)))))
        seg_key.setdefault(k, []).append((a, b))
    cut = {e for group in seg_key.values() if len(group) > 1 for e in group}
    assignment, angle = [], np.zeros(len(keys))
    for i, (a, b) in enumerate(keys):
        if (a, b) in left and (b, a) in left:
            f1, f2 = left[(a, b)], left[(b, a)]
            valley = _fold_angle(normals_half[f1], normals_half[f2], halfway[b] - halfway[a]) > 0
            angle[i] = (1.0 if valley else -1.0) * abs(_fold_angle(normals[f1], normals[f2], folded[b] - folded[a]))
            assignment.append("V" if valley else "M")
        else:
            assignment.append("C" if (a, b) in cut else "B")
    return CreasePattern(flat=flat, folded=folded, edges=edges, assignment=tuple(assignment), fold_angle=angle,
                         faces=tuple(out_faces), theta=float(theta), name=f"{design.label()} sheet {n}x{m}")


def _normal(p: np.ndarray) -> np.ndarray:
    c = p.mean(axis=0)
    n = np.sum(np.cross(p - c, np.roll(p, -1, axis=0) - c), axis=0)
    return n / np.linalg.norm(n)


def _fold_angle(n1: np.ndarray, n2: np.ndarray, edge: np.ndarray) -> float:
    """Signed fold angle (degrees) across ``edge``, run counter-clockwise by face 1 (normal
    ``n1``): positive (valley) when face 2 turns towards face 1's front (+z) side."""
    e = edge / np.linalg.norm(edge)
    return float(np.degrees(np.arctan2(np.dot(np.cross(n2, n1), e), np.dot(n1, n2))))


def to_fold(cp: CreasePattern) -> dict:
    """The FOLD 1.2 object (``json.dump`` it)."""
    from kiriskin import __version__

    angles = [round(float(a), 9) if s in "MV" else 0 for a, s in zip(cp.fold_angle, cp.assignment)]
    return {
        "file_spec": FOLD_SPEC,
        "file_creator": f"kiriskin {__version__}",
        "file_title": cp.name,
        "file_classes": ["singleModel"],
        "frame_title": f"{cp.name}: crease pattern, fold angles at theta = {cp.theta:.6g} rad",
        "frame_classes": ["creasePattern"],
        "frame_attributes": ["2D"],
        "frame_unit": "mm",
        "vertices_coords": np.round(cp.flat, 9).tolist(),
        "edges_vertices": cp.edges.tolist(),
        "edges_assignment": list(cp.assignment),
        "edges_foldAngle": angles,
        "faces_vertices": [list(f) for f in cp.faces],
        "file_frames": [{
            "frame_title": f"{cp.name} folded to theta = {cp.theta:.6g} rad",
            "frame_classes": ["foldedForm"],
            "frame_attributes": ["3D"],
            "frame_inherit": True,
            "frame_parent": 0,
            "vertices_coords": np.round(cp.folded, 9).tolist(),
        }],
    }


def write_fold(cp: CreasePattern, path) -> Path:
    with atomic_open(path, "w", encoding="utf-8") as fh:
        json.dump(to_fold(cp), fh, indent=1)
        fh.write("\n")
    return Path(path)


def write_origami_svg(cp: CreasePattern, path, *, stroke_width: float = 0.2) -> Path:
    """SVG crease pattern for Origami Simulator (mm; per-line stroke colour and opacity)."""
    lo = cp.flat.min(axis=0) - 1.0
    hi = cp.flat.max(axis=0) + 1.0
    w, h = hi - lo
    lines = []
    for (a, b), s, ang in zip(cp.edges, cp.assignment, cp.fold_angle):
        (x1, y1), (x2, y2) = cp.flat[a] - lo, cp.flat[b] - lo
        y1, y2 = h - y1, h - y2  # SVG's y runs down
        op = min(abs(float(ang)) / 180.0, 1.0) if s in "MV" else 1.0
        lines.append(f'<line x1="{x1:.6f}" y1="{y1:.6f}" x2="{x2:.6f}" y2="{y2:.6f}" stroke="{SVG_COLOURS[s]}" '
                     f'stroke-opacity="{op:.6f}" stroke-width="{stroke_width:g}" fill="none"/>')
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="http://www.w3.org/2000/svg" version="1.1" '
            f'width="{w:.6f}mm" height="{h:.6f}mm" viewBox="0 0 {w:.6f} {h:.6f}">\n'
            f'<title>{cp.name}: crease pattern (Origami Simulator colours)</title>\n' + "\n".join(lines) + "\n</svg>\n")
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)
