"""Meshes of the folded sheet and tube: configuration, watertightness, every format re-read."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from kiriskin import catalogue
from kiriskin.configuration import configure, sheet_configuration
from kiriskin.fab import mesh as fm

L = 25.0
MECH = ("SN", "SP", "AN", "AP", "FIG4")


def _theta(name, frac=0.5):
    return frac * min(catalogue.get(name).lam)


@pytest.mark.parametrize("name", MECH + ("NM",))
def test_sheet_vertices_equal_the_3d_configuration(name):
    d = catalogue.get(name)
    th = _theta(name) if name != "NM" else 0.0
    n, m = 2, 3
    msh = fm.sheet_mesh(d, th, n, m, L=L)
    dm = d.scaled_to(L)
    panels, _, c = sheet_configuration(dm, th, n, m)
    pan = panels.reshape(-1, 3)
    flaps = np.concatenate([(c.flaps + np.r_[np.array([i, j]) @ c.lattice, 0.0]).reshape(-1, 3)
                            for i in range(-1, n + 1) for j in range(-1, m + 1)])
    ref = cKDTree(np.vstack([pan, flaps]))
    dist, _ = ref.query(msh.points)
    assert dist.max() < 1e-9  # every mesh vertex is a point of the configuration
    dist, _ = cKDTree(msh.points).query(pan)
    assert dist.max() < 1e-9  # every panel vertex of the configuration is in the mesh
    assert int(np.sum(msh.kind == fm.PANEL)) == 6 * 4 * n * m  # octagon fans
    assert int(np.sum(msh.kind == fm.FLAP)) == 16 * n * m
    tips = msh.points[msh.triangles[msh.kind == fm.FLAP][:, 1]]
    assert np.all(tips[:, 2] >= -1e-12) and (th == 0 or tips[:, 2].max() > 0.1)


@pytest.mark.parametrize("name", MECH)
@pytest.mark.parametrize("frac", [0.0, 0.6, 1.0])
def test_watertight_with_thickness(name, frac):
    d = catalogue.get(name)
    th = _theta(name, frac)
    sheet = fm.sheet_mesh(d, th, 2, 2, L=L, thickness=0.05, panel_thickness=0.5)  # two thicknesses: prisms
    assert fm.is_watertight(sheet) and not sheet.meta.get("solid")
    surf = fm.sheet_mesh(d, th, 2, 2, L=L)
    p = surf.points[surf.triangles]
    areas = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    expected = 0.5 * areas[surf.kind == fm.PANEL].sum() + 0.05 * areas[surf.kind == fm.FLAP].sum()
    assert fm.volume(sheet) == pytest.approx(expected, rel=1e-9)
    assert not fm.is_watertight(surf)
    tube = fm.tube_mesh(d, th, 4, 2, L=L, thickness=0.05)
    assert fm.is_watertight(tube) and fm.volume(tube) > 0
    tube = fm.tube_mesh(d, th, 4, 2, L=L, thickness=0.05, solid=False)
    assert fm.is_watertight(tube) and fm.volume(tube) > 0


@pytest.mark.parametrize("name", MECH)
def test_tube_pieces_rigid_and_closed(name):
    d = catalogue.get(name)
    th = _theta(name, 0.7)
    tube = fm.tube_mesh(d, th, 4, 3, L=L)
    c = configure(d.scaled_to(L), th)
    g = c.geometry
    flap = tube.triangles[tube.kind == fm.FLAP]
    types = tube.hinge_type[tube.kind == fm.FLAP]
    ell = np.array(d.scaled_to(L).l_abs)[types - 1]
    # a flap is (O, T, Q) or, wound the other way to face outward, (O, Q, T): T is the corner at
    # distance ell from O (|OQ| = ell / cos(lam) > ell); all three sides are then checked
    rows = np.arange(len(flap))
    d1 = np.linalg.norm(tube.points[flap[:, 1]] - tube.points[flap[:, 0]], axis=1)
    d2 = np.linalg.norm(tube.points[flap[:, 2]] - tube.points[flap[:, 0]], axis=1)
    t_col = np.where(np.abs(d1 - ell) <= np.abs(d2 - ell), 1, 2)
    O, T, Q = tube.points[flap[:, 0]], tube.points[flap[rows, t_col]], tube.points[flap[rows, 3 - t_col]]
    lam = np.array(d.lam)[types - 1]
    assert np.allclose(np.linalg.norm(T - O, axis=1), ell, atol=1e-9)
    assert np.allclose(np.linalg.norm(T - Q, axis=1), ell * np.tan(lam), atol=1e-9)
    assert np.allclose(np.linalg.norm(Q - O, axis=1), ell / np.cos(lam), atol=1e-9)
    # panels are placed rigidly: same pairwise distances as in the configuration
    panel_tris = tube.triangles[tube.kind == fm.PANEL].reshape(-1, 6, 3)
    ref = c.panels[:, :, :]
    for k, fan in enumerate(panel_tris[:4]):
        idx = [fan[0, 0], fan[0, 1]] + [t[2] for t in fan]
        P = tube.points[idx]
        R = ref[k]
        dp = np.linalg.norm(P[:, None] - P[None], axis=-1)
        dr = np.linalg.norm(R[:, None] - R[None], axis=-1)
        back = [0] + list(range(len(R) - 1, 0, -1))  # the same octagon wound the other way
        assert np.allclose(dp, dr, atol=1e-9) or np.allclose(dp, dr[np.ix_(back, back)], atol=1e-9)
    # closed: with 4 cells around, every pivot is shared (no seam left open), and the section is an octagon
    assert tube.meta["sides"] == 8
    assert tube.meta["side"] == pytest.approx(float(np.linalg.norm(c.lattice[1])) / 2)
    radial = np.hypot(tube.points[:, 1], tube.points[:, 2])
    assert radial.min() > 0.5 * tube.meta["apothem"]
    open_sheet = fm.sheet_mesh(d, th, 3, 4, L=L)
    assert tube.n_points < open_sheet.n_points  # the seam hinges became whole


@pytest.mark.parametrize("ext", [".stl", ".obj", ".vtu", ".vtk", ".glb"])
@pytest.mark.parametrize("thick", [None, 0.2])
def test_every_format_rereads_same_vertices(tmp_path, ext, thick):
    msh = fm.sheet_mesh(catalogue.get("AN"), 0.3, 2, 2, L=L, thickness=thick)
    path = fm.write_mesh(msh, tmp_path / f"m{ext}")
    pts, tris = fm.read_mesh(path)
    assert len(tris) == len(msh.triangles)
    if ext == ".stl":  # STL stores triangles only; readers merge equal coordinates (float32)
        assert len(pts) == len(np.unique(msh.points.astype(np.float32), axis=0))
        assert np.allclose(np.sort(pts[tris].reshape(-1, 3), axis=0),
                           np.sort(msh.points[msh.triangles].reshape(-1, 3), axis=0), atol=1e-4)
        return
    assert len(pts) == msh.n_points
    tol = 1e-4 if ext == ".glb" else 1e-9  # glTF: float32 metres
    if ext == ".glb":  # primitives are grouped by part kind
        order = np.argsort(msh.hinge_type, kind="stable")
        assert np.array_equal(tris, msh.triangles[order])
    else:
        assert np.array_equal(tris, msh.triangles)
    assert np.abs(pts - msh.points).max() < tol


def test_glb_structure_and_units(tmp_path):
    import json
    import struct

    msh = fm.sheet_mesh(catalogue.get("SN"), 0.3, 1, 1, L=L)
    data = fm.write_mesh(msh, tmp_path / "s.glb").read_bytes()
    magic, version, length = struct.unpack_from("<III", data)
    assert (magic, version, length) == (0x46546C67, 2, len(data)) and length % 4 == 0
    jlen = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + jlen])
    acc = doc["accessors"][0]
    assert acc["type"] == "VEC3" and acc["count"] == msh.n_points
    # metres, +Y up: glTF max Y is the sheet's max z (tip height) in metres
    assert acc["max"][1] == pytest.approx(msh.points[:, 2].max() / 1000, rel=1e-6)
    assert len(doc["meshes"][0]["primitives"]) == 5 and len(doc["materials"]) == 5


def test_pvd_series(tmp_path):
    import meshio
    import xml.etree.ElementTree as ET

    thetas = np.linspace(0, 0.3, 4)
    meshes = [fm.sheet_mesh(catalogue.get("SP"), t, 1, 1, L=L) for t in thetas]
    pvd = fm.write_series(meshes, tmp_path / "sp.pvd")
    sets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    assert [float(s.get("timestep")) for s in sets] == pytest.approx(thetas)
    for s, msh in zip(sets, meshes):
        back = meshio.read(tmp_path / s.get("file"))
        assert np.abs(back.points - msh.points).max() < 1e-9
        assert np.array_equal(back.cell_data["hinge_type"][0], msh.hinge_type)
