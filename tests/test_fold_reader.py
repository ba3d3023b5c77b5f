"""The ``.fold`` files ``kiriskin export --fold`` writes, read by FOLD's own JavaScript library
(npm ``fold``, E. Demaine et al., the format's maintained reference code): counts, assignments
and fold angles survive a read and a re-write by it, and its own derivations from the faces
agree with kiriskin's edges (which edges are fold lines between two consistently oriented
faces, which are on one face only)."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest
from _npm import npm_prefix, run_node

from kiriskin.cli import main

_READ = r"""
const fs = require('fs');
const FOLD = require('fold');
const [input, rewritten] = process.argv.slice(2);
const fold = JSON.parse(fs.readFileSync(input, 'utf8'));
const f = FOLD.filter;
const out = {
  vertices: f.numVertices(fold), edges: f.numEdges(fold), faces: f.numFaces(fold),
  mountain: f.mountainEdges(fold).length, valley: f.valleyEdges(fold).length,
  boundary: f.boundaryEdges(fold).length, cut: f.cutEdges(fold).length,
  frames: (fold.file_frames || []).map(fr => fr.vertices_coords.length),
};
// FOLD's own derivation of the edges from the faces alone
const derived = FOLD.convert.faces_vertices_to_edges({faces_vertices: FOLD.convert.deepCopy(fold.faces_vertices)});
const key = e => Math.min(e[0], e[1]) + ',' + Math.max(e[0], e[1]);
const index = {};
derived.edges_vertices.forEach((e, i) => { index[key(e)] = i; });
out.derived_edges = derived.edges_vertices.length;
out.derived = fold.edges_vertices.map(e => {
  const i = index[key(e)];
  if (i === undefined) return 'missing';
  const both = derived.edges_faces[i][0] !== null && derived.edges_faces[i][1] !== null;
  return derived.edges_assignment[i] === 'B' ? 'one face' : (both ? 'two faces' : 'two faces, same direction');
});
// its sorted vertex neighbourhoods from the flat coordinates (the planar graph it builds)
const g = {vertices_coords: fold.vertices_coords.map(c => c.slice(0, 2)), edges_vertices: fold.edges_vertices};
FOLD.convert.edges_vertices_to_vertices_vertices_sorted(g);
out.degree_sum = g.vertices_vertices.reduce((s, vv) => s + vv.length, 0);
// a duplicated edge would be removed here
const copy = FOLD.convert.deepCopy(fold);
out.duplicates_removed = FOLD.filter.removeDuplicateEdges_vertices(copy) ? fold.edges_vertices.length - copy.edges_vertices.length : 0;
fs.writeFileSync(rewritten, FOLD.convert.toJSON(fold));
console.log(JSON.stringify(out));
"""


@pytest.fixture(scope="module")
def fold_lib(request):
    return npm_prefix(request.config, "fold")


@pytest.mark.parametrize("name,cells,theta", [("AN", (2, 2), "0.3"), ("SN", (1, 1), "star"), ("FIG4", (2, 1), "max")])
def test_fold_library_reads_what_kiriskin_exports(fold_lib, tmp_path, capsys, name, cells, theta):
    path = tmp_path / f"{name}.fold"
    assert main(["export", name, "--fold", str(path), "--theta", theta, "--n", str(cells[0]), "--m", str(cells[1]),
                 "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    ours = json.loads(path.read_text())
    again = tmp_path / f"{name}.again.fold"
    got = run_node(fold_lib, _READ, str(path), str(again))
    count = Counter(ours["edges_assignment"])
    assert (got["vertices"], got["edges"], got["faces"]) == (
        len(ours["vertices_coords"]), len(ours["edges_vertices"]), len(ours["faces_vertices"]))
    assert got["edges"] == row["edges"]
    assert (got["mountain"], got["valley"], got["boundary"], got["cut"]) == (count["M"], count["V"], count["B"],
                                                                          count["C"])
    assert count["M"] > 0 and count["V"] > 0 and (count["C"] > 0 or name == "FIG4")  # FIG4's diamond openings: no slit
    assert got["frames"] == [len(ours["vertices_coords"])] * len(ours.get("file_frames", []))
    # FOLD's derivation from the faces: every kiriskin edge is a face edge; fold lines join two faces
    # traversing them in opposite directions, boundaries and cuts belong to one face
    assert got["derived_edges"] == len(ours["edges_vertices"])
    expect = ["two faces" if a in "MV" else "one face" for a in ours["edges_assignment"]]
    assert got["derived"] == expect
    assert got["degree_sum"] == 2 * len(ours["edges_vertices"]) and got["duplicates_removed"] == 0
    # re-written by the library: the same data, key by key
    back = json.loads(again.read_text())
    assert set(back) == set(ours)
    assert back["edges_assignment"] == ours["edges_assignment"] and back["faces_vertices"] == ours["faces_vertices"]
    assert back["edges_vertices"] == ours["edges_vertices"]
    assert np.array_equal(np.asarray(back["edges_foldAngle"], float), np.asarray(ours["edges_foldAngle"], float))
    assert np.array_equal(np.asarray(back["vertices_coords"], float), np.asarray(ours["vertices_coords"], float))


def test_the_fold_check_can_fail(fold_lib, tmp_path):
    """A face wound the wrong way makes FOLD's derivation see a fold line traversed twice the same way."""
    path = tmp_path / "an.fold"
    assert main(["export", "AN", "--fold", str(path), "--theta", "0.3"]) == 0
    d = json.loads(path.read_text())
    i = next(k for k, f in enumerate(d["faces_vertices"]) if len(f) == 3)
    d["faces_vertices"][i] = d["faces_vertices"][i][::-1]
    path.write_text(json.dumps(d))
    got = run_node(fold_lib, _READ, str(path), str(tmp_path / "again.fold"))
    assert "two faces, same direction" in got["derived"]
