"""Issue 28, item 15: the STL as a user's tool reads it. trimesh's default load (like slicers and
viewers) merges equal coordinates, so pieces that touch share vertices there; what kiriskin
says about the file must be what trimesh finds on it.

- At θ = min λ (the end of the fold, the default ``kiriskin mesh AP``) a hinge is folded flat:
  its two flaps stand vertical on each other. Winding a piece by the folded state's normal
  then picks either side of a vertical flap by rounding, and trimesh found the winding
  inconsistent; pieces are now wound by the sheet's top side in the flat state.
- With a thickness, the pieces (closed prisms) join where their corners coincide (panels at
  their pivots; at the fold's end flaps on each other, slits closed): kiriskin said "180 of
  180 pieces closed solids" where trimesh finds 100 bodies, 54 closed; it now reports the
  bodies as read.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.fab import mesh as fm

trimesh = pytest.importorskip("trimesh")
from scipy.sparse.csgraph import connected_components  # noqa: E402  (after the skip)

DESIGNS = ("SN", "SP", "AN", "AP")


def _run_json(capsys, argv) -> dict:
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _trimesh_finds(path) -> dict:
    """trimesh's default load of the file and its bodies (vertex groups), each judged alone."""
    tm = trimesh.load(path)  # process=True: equal coordinates merged, as a user's tool does
    n, label = connected_components(tm.edges_sparse, directed=False)
    face_body = label[tm.faces[:, 0]]
    closed = sum(bool(trimesh.Trimesh(tm.vertices, tm.faces[face_body == b], process=False).is_volume)
                 for b in range(n))
    _, use = np.unique(tm.edges_sorted, axis=0, return_counts=True)
    return {"bodies": tm.body_count, "closed_bodies": closed, "watertight": tm.is_watertight,
            "winding_consistent": tm.is_winding_consistent, "nonmanifold_edges": int(np.sum(use > 2)),
            "merged_points": len(tm.vertices)}


@pytest.mark.parametrize("name", DESIGNS)
def test_surface_at_min_lambda_is_consistently_wound_as_read(tmp_path, capsys, name):
    out = tmp_path / f"{name}.stl"
    info = _run_json(capsys, ["mesh", name, "--theta", "max", "-o", str(out)])
    assert info["theta"] == pytest.approx(min(catalogue.get(name).lam))
    tm = trimesh.load(out)
    assert tm.is_winding_consistent
    found = _trimesh_finds(out)
    assert {k: info[k] for k in found} == found  # kiriskin's summary is what trimesh finds
    # a hinge folded flat: its flaps on each other and the slit closed, four faces at its fold line
    assert found["nonmanifold_edges"] > 0 and found["bodies"] == 1
    # the material's top side: panels face +z, flaps never downward (the vertical ones are the folded-flat hinges)
    centre_z = tm.face_normals[:, 2]
    assert np.sum(centre_z > 1 - 1e-9) >= 6 * 4 * 9 and centre_z.min() > -1e-6


def test_default_mesh_command_and_tube_as_read(tmp_path, capsys):
    out = tmp_path / "ap.stl"
    assert main(["mesh", "AP", "-o", str(out)]) == 0  # the user's default: θ* = min λ for AP
    line = capsys.readouterr().out
    assert trimesh.load(out).is_winding_consistent and "consistently wound" in line
    for name in DESIGNS:
        d = catalogue.get(name)
        for th in (0.5 * min(d.lam), min(d.lam)):
            tube = fm.tube_mesh(d, th, 4, 2)
            path = fm.write_mesh(tube, tmp_path / "t.stl")
            assert trimesh.load(path).is_winding_consistent, (name, th)
            assert fm.reader_view(tube).winding_consistent


def test_flaps_past_vertical_keep_their_top_side():
    # NM (no global mechanism) tilts some flaps past vertical before the fold's end: the fold
    # moves each piece rigidly, so its top side stays the one that faced up in the flat sheet
    d = catalogue.get("NM")
    m = fm.sheet_mesh(d, 0.9 * min(d.lam), 2, 2)
    p = m.points[m.triangles]
    nz = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert np.any(nz[m.kind == fm.FLAP] < 0)  # some flaps face down now, as the material does
    assert fm.reader_view(m).winding_consistent


@pytest.mark.parametrize("name,frac", [("AP", 1.0), ("AN", 1.0), ("SN", 0.5)])
@pytest.mark.parametrize("extra", [["--panel-thickness", "0.5mm"], ["--pieces"], []])
def test_thick_mesh_counts_are_what_trimesh_finds(tmp_path, capsys, name, frac, extra):
    out = tmp_path / "b.stl"
    th = frac * min(catalogue.get(name).lam)
    info = _run_json(capsys, ["mesh", name, "--theta", repr(th), "--thickness", "0.05mm", "-o", str(out)] + extra)
    found = _trimesh_finds(out)
    assert {k: info[k] for k in found} == found
    assert info["solid"] is (found["bodies"] == found["closed_bodies"] == 1 and found["watertight"])
    assert main(["mesh", name, "--theta", repr(th), "--thickness", "0.05mm", "-o", str(out)] + extra) == 0
    line = capsys.readouterr().out
    if info["solid"]:
        assert "(one closed solid: watertight)" in line
    else:  # the line says what trimesh finds, not only how the pieces were built
        assert f"{found['bodies']} bodies, {found['closed_bodies']} of them closed solids" in line
        assert "not one watertight solid" in line


def test_thick_tube_counts_are_what_trimesh_finds(tmp_path, capsys):
    out = tmp_path / "t.stl"
    info = _run_json(capsys, ["mesh", "AN", "--what", "tube", "--n-axial", "2", "--theta", "max",
                              "--thickness", "0.05mm", "--panel-thickness", "0.5mm", "-o", str(out)])
    found = _trimesh_finds(out)
    assert {k: info[k] for k in found} == found and not info["watertight"]


def test_the_issue_numbers():
    # kiriskin mesh AP --thickness 0.05mm --panel-thickness 0.5mm: 180 pieces; read, 100 bodies, 54 closed
    d = catalogue.get("AP")
    m = fm.sheet_mesh(d, min(d.lam), 3, 3, thickness=0.05, panel_thickness=0.5)
    view = fm.reader_view(m)
    assert len(np.unique(m.piece)) == fm.closed_pieces(m) == 180
    assert (view.bodies, view.closed_bodies, view.watertight) == (100, 54, False)
