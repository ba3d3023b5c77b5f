"""Issue 17: the thick (extruded) mesh is one closed 2-manifold — trimesh, reading the STL as a
slicer does (equal coordinates merged), finds it watertight, consistently wound, a volume, one
body — whenever no two pieces lie on each other; its volume is the skin's area times the
thickness (an independent route: the thin surface's triangle areas)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.errors import KiriskinError
from kiriskin.fab import mesh as fm

trimesh = pytest.importorskip("trimesh")

L = 25.0
T = 0.2  # mm
#: relative agreement of the solid's volume with area x thickness while the folds are moderate
VOLUME_RTOL = 1e-3


def _area(surf) -> float:
    p = surf.points[surf.triangles]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())


def _check_stl_solid(mesh, path):
    tm = trimesh.load(fm.write_mesh(mesh, path), force="mesh")  # merges equal coordinates (float32)
    assert tm.is_watertight and tm.is_winding_consistent and tm.is_volume
    assert len(tm.split(only_watertight=False)) == 1  # one body
    chi = len(tm.vertices) - len(tm.edges_unique) + len(tm.faces)  # closed orientable: chi = 2 - 2 genus
    assert chi % 2 == 0 and chi <= 2
    return tm


@pytest.mark.parametrize("name", ["SN", "SP", "AN", "AP", "FIG4"])
@pytest.mark.parametrize("frac", [0.0, 0.3, 0.9])
def test_thick_sheet_and_tube_are_one_watertight_solid(tmp_path, name, frac):
    d = catalogue.get(name)
    th = frac * min(d.lam)
    for what, build in (("sheet", lambda **kw: fm.sheet_mesh(d, th, 2, 2, L=L, **kw)),
                        ("tube", lambda **kw: fm.tube_mesh(d, th, 4, 2, L=L, **kw))):
        solid = build(thickness=T)
        assert solid.meta["solid"] is True and fm.is_watertight(solid), (name, frac, what)
        tm = _check_stl_solid(solid, tmp_path / f"{what}.stl")
        assert tm.volume == pytest.approx(fm.volume(solid), rel=1e-4)
        if frac == 0.0 or (frac <= 0.3 and what == "sheet"):  # no fold closer than the thickness: the skin's volume
            assert fm.volume(solid) == pytest.approx(_area(build()) * T, rel=VOLUME_RTOL)
        # every solid triangle keeps the part it came from (glTF colours): panels and all four hinge types
        assert set(solid.hinge_type.tolist()) == {0, 1, 2, 3, 4}


def test_pieces_are_not_one_solid_and_the_check_can_fail(tmp_path):
    d = catalogue.get("AN")
    pieces = fm.sheet_mesh(d, 0.3, 2, 2, L=L, thickness=T, solid=False)
    tm = trimesh.load(fm.write_mesh(pieces, tmp_path / "p.stl"), force="mesh")
    assert not tm.is_watertight  # pieces touching along the folds: edges of four triangles
    surf = fm.sheet_mesh(d, 0.3, 2, 2, L=L)
    assert not trimesh.load(fm.write_mesh(surf, tmp_path / "s.stl"), force="mesh").is_watertight


def test_where_no_single_solid_exists(tmp_path):
    d = catalogue.get("SN")
    end = min(d.lam)  # the fold's end: a hinge folded flat, its flaps on each other
    m = fm.sheet_mesh(d, end, 2, 2, L=L, thickness=T)
    assert not m.meta.get("solid") and fm.closed_pieces(m) == len(np.unique(m.piece))  # pieces, each closed
    with pytest.raises(KiriskinError, match="solid must satisfy"):
        fm.sheet_mesh(d, end, 2, 2, L=L, thickness=T, solid=True)
    with pytest.raises(KiriskinError, match="panel_thickness equal to thickness"):
        fm.sheet_mesh(d, 0.2, 1, 1, L=L, thickness=T, panel_thickness=0.5, solid=True)
    with pytest.raises(KiriskinError, match="a thickness given"):
        fm.sheet_mesh(d, 0.2, 1, 1, L=L, solid=True)


def test_t_junctions_are_split_and_coincident_points_merged():
    P = np.array([[0, 0, 0], [2, 0, 0], [1, 1, 0], [1, 0, 0], [1, -1, 0], [1, 1e-9, 0]], float)
    tris = np.array([[0, 1, 2], [0, 4, 3], [3, 4, 1]])  # vertex 3 lies inside edge 0-1 of triangle 0
    P2, T2 = fm.merge_coincident(P, tris, 1e-6)
    assert len(P2) == 5  # point 5 is within 1e-6 of point 3: one vertex
    T3, origin = fm.split_t_junctions(P2, T2, 1e-6)
    assert len(T3) == 4 and sorted(origin.tolist()) == [0, 0, 1, 2]
    edges = np.sort(np.concatenate([T3[:, [0, 1]], T3[:, [1, 2]], T3[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert counts.max() == 2 and (counts == 2).sum() == 4  # 0-3, 3-1 (now shared), 3-4 and the new 3-2


def test_cli_says_one_watertight_solid(tmp_path, capsys):
    out = tmp_path / "an_tube.stl"
    assert main(["mesh", "AN", "--what", "tube", "--n-axial", "2", "--theta", "0.3", "--thickness", "0.2mm",
                 "-o", str(out)]) == 0
    assert "(one closed solid: watertight)" in capsys.readouterr().out
    assert main(["mesh", "AN", "--what", "tube", "--n-axial", "2", "--theta", "0.3", "--thickness", "0.2mm",
                 "-o", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["solid"] is True and info["watertight"] is True and info["closed_pieces"] == 0
    assert trimesh.load(out, force="mesh").is_volume
