"""FOLD and Origami Simulator SVG export, checked against the FOLD specification's keys and
rules and against an independent fold-angle route (no maintained FOLD reader is published on
PyPI; FOLD's own JavaScript library, npm ``fold``, reads the files in ``test_fold_reader.py``)."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.fab import fold

#: agreement of the fold angle from face normals with the one from distances (degrees)
ANGLE_TOL_DEG = 1e-6
ASSIGNMENTS = {"B", "M", "V", "F", "U", "C", "J"}  # FOLD 1.2 edges_assignment values


def _check_fold_spec(d: dict) -> None:
    assert isinstance(d["file_spec"], (int, float)) and 1 <= d["file_spec"] < 2
    for key in ("file_creator", "frame_classes", "vertices_coords", "edges_vertices", "edges_assignment",
                "edges_foldAngle", "faces_vertices"):
        assert key in d, key
    V = np.asarray(d["vertices_coords"], float)
    E = np.asarray(d["edges_vertices"], int)
    assert V.ndim == 2 and V.shape[1] in (2, 3) and E.shape[1] == 2
    assert E.min() >= 0 and E.max() < len(V) and (E[:, 0] != E[:, 1]).all()
    assert len({tuple(sorted(e)) for e in E.tolist()}) == len(E)  # no duplicated edge
    assign, ang = d["edges_assignment"], np.asarray(d["edges_foldAngle"], float)
    assert len(assign) == len(E) == len(ang) and set(assign) <= ASSIGNMENTS
    assert (np.abs(ang) <= 180).all()
    a = np.array(assign)
    assert (ang[a == "M"] <= 0).all() and (ang[a == "V"] >= 0).all() and (ang[np.isin(a, ["B", "C"])] == 0).all()
    edge_faces = {tuple(sorted(e)): 0 for e in E.tolist()}
    for f in d["faces_vertices"]:
        p = V[f, :2]
        assert 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]) > 0  # CCW
        for u, w in zip(f, f[1:] + f[:1]):
            edge_faces[tuple(sorted((u, w)))] += 1  # KeyError: a face edge missing from edges_vertices
    counts = np.array([edge_faces[tuple(sorted(e))] for e in E.tolist()])
    assert (counts[np.isin(a, ["M", "V"])] == 2).all() and (counts[np.isin(a, ["B", "C"])] == 1).all()
    assert set(np.unique(E)) == set(range(len(V)))  # no unused vertex
    for fr in d.get("file_frames", []):
        assert fr["frame_inherit"] is True and len(fr["vertices_coords"]) == len(V)


@pytest.mark.parametrize("name", ["SN", "AN", "AP"])
def test_fold_file_follows_the_spec(tmp_path, name):
    cp = fold.crease_pattern(catalogue.get(name), 0.3, 2, 2)
    d = json.loads(fold.write_fold(cp, tmp_path / "x.fold").read_text())
    _check_fold_spec(d)
    assert {"M", "V", "B"} <= set(d["edges_assignment"])


def test_flat_state_has_no_fold_angle_and_full_fold_keeps_the_pattern():
    d = catalogue.get("AP")
    flat = fold.crease_pattern(d, 0.0)
    assert np.abs(flat.fold_angle).max() < 1e-9
    assert fold.crease_pattern(d, min(d.lam)).assignment == fold.crease_pattern(d, 0.2).assignment == flat.assignment


def test_panel_flap_fold_angles_match_the_flap_lift_from_distances():
    """Independent route: a flap lifted by psi about its fold line has its free vertex at height
    d sin(psi) above the panel's plane, d its distance from the fold line."""
    cp = fold.crease_pattern(catalogue.get("AN"), 0.3)
    X = cp.folded
    faces = [list(f) for f in cp.faces]
    checked = 0
    for (a, b), s, ang in zip(cp.edges, cp.assignment, cp.fold_angle):
        if s not in "MV":
            continue
        fs = [f for f in faces if a in f and b in f]
        panel = [f for f in fs if len(f) > 3]
        flap = [f for f in fs if len(f) == 3]
        if len(panel) != 1 or len(flap) != 1:
            continue  # the ridge between two flaps
        (c,) = [v for v in flap[0] if v not in (a, b)]
        p = X[panel[0]]
        n = np.cross(p[1] - p[0], p[2] - p[0])
        n /= np.linalg.norm(n)
        e = (X[b] - X[a]) / np.linalg.norm(X[b] - X[a])
        r = X[c] - X[a]
        dist = np.linalg.norm(r - np.dot(r, e) * e)
        psi = np.degrees(np.arcsin(min(abs(np.dot(r, n)) / dist, 1.0)))
        # a flap rising to the panel's front (+z) side is a valley seen from there (FOLD: angle > 0)
        assert (s == "V") == (np.dot(r, n) > 0)
        if abs(ang) < 85:
            assert abs(abs(ang) - psi) < ANGLE_TOL_DEG
            checked += 1
    assert checked >= 8


def test_origami_simulator_svg_strokes_per_line(tmp_path):
    cp = fold.crease_pattern(catalogue.get("SN"), 0.3, 2, 1)
    root = ET.parse(fold.write_origami_svg(cp, tmp_path / "x.svg")).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    lines = root.findall(f"{ns}line")
    assert len(lines) == len(cp.edges) and not root.findall(f"{ns}g")
    colours = [ln.get("stroke") for ln in lines]
    expected = [fold.SVG_COLOURS[s] for s in cp.assignment]
    assert colours == expected and {"#ff0000", "#0000ff", "#00ff00"} <= set(colours)
    op = np.array([float(ln.get("stroke-opacity")) for ln in lines])
    mv = np.isin(cp.assignment, ["M", "V"])
    assert np.allclose(op[mv], np.abs(cp.fold_angle[mv]) / 180, atol=1e-6)


def test_cli_export(tmp_path, capsys):
    f, s = tmp_path / "an.fold", tmp_path / "an.svg"
    assert main(["export", "AN", "--fold", str(f), "--svg", str(s), "--theta", "0.3", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    _check_fold_spec(json.loads(f.read_text()))
    assert row["edges"] == len(json.loads(f.read_text())["edges_vertices"]) and s.exists()
    assert main(["export", "AN"]) == 2
