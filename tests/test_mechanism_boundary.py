"""Boundary conditions of the mechanism maps (issue 14, part 5): the batched single-cell
classification equals the per-design analysis; ``mechanism-map --boundary``; the map
evaluator's ``boundary`` option; the Fig. 11 maps side by side with the paper's examples."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.design import Design, Designs
from kiriskin.errors import KiriskinError
from kiriskin.geometry import cell_geometry
from kiriskin.maps import evaluate as ev
from kiriskin.maps import presets, store
from kiriskin.maps.spec import Axis, Study, read_study, study_from_toml, study_to_toml
from kiriskin.mechanism import maps
from kiriskin.mechanism.assembly import trivial_motions
from kiriskin.mechanism.batch import CODES, INFINITESIMAL, classify_arrays, classify_designs
from kiriskin.mechanism.design import design_verdict
from kiriskin.mechanism.kirigami import truss

PI = math.pi
#: |O_a + O_b - O_c - O_d| / L below which a pivot quadrilateral is a parallelogram
#: (the grid's lengths are exact to ~1e-16; non-parallelograms of the 7^4 grid are off by >= 0.05)
PARALLELOGRAM_TOL = 1e-9
#: the issue's examples: non-parallelogram designs that the single cell calls infinitesimal
ISSUE_EXAMPLES = [(0.15, 0.20, 0.10, 0.30), (0.20, 0.40, 0.30, 0.20)]


def parallelogram(designs: Designs) -> np.ndarray:
    """Do the pivots around each void form a parallelogram (the paper's dashed lines of Fig.
    11(c)-(f))? From the flat geometry alone (:func:`kiriskin.geometry.cell_geometry`).

    The four panels meet around two voids per cell: around the centre, the pivots of the
    hinges on the lattice lines through it (hinges 0, 1 on x = 0; 4, 5 on y = 0); around the
    corner (Lx, Ly), hinges 2 and 6, and the copies of 3 (shifted by (0, 2Ly)) and 7 (by
    (2Lx, 0)). A quadrilateral is a parallelogram iff its diagonals bisect each other.
    """
    g = cell_geometry(designs)
    O = g.pivots  # noqa: E741  (..., 8, 2)
    Lx = np.asarray(designs.Lx, float)[..., None]
    Ly = np.asarray(designs.Ly, float)[..., None]
    centre = O[..., 0, :] + O[..., 1, :] - O[..., 4, :] - O[..., 5, :]
    o3 = O[..., 3, :] + np.concatenate([0 * Ly, 2 * Ly], axis=-1)
    o7 = O[..., 7, :] + np.concatenate([2 * Lx, 0 * Lx], axis=-1)
    corner = O[..., 2, :] + o3 - O[..., 6, :] - o7
    scale = np.minimum(Lx, Ly)
    return (np.linalg.norm(centre, axis=-1) < PARALLELOGRAM_TOL * scale[..., 0]) & \
        (np.linalg.norm(corner, axis=-1) < PARALLELOGRAM_TOL * scale[..., 0])


def _designs(l_rows, lam=(PI / 4,) * 4):
    L = np.asarray(l_rows, float)
    return Designs("asymmetric", np.zeros(len(L)), np.zeros(len(L)), L, np.broadcast_to(np.asarray(lam, float),
                                                                                          L.shape))


def test_parallelogram_definition_matches_the_paper_examples():
    """(c), (d) are not parallelograms, (e), (f) are (paper Appendix A text)."""
    rows = [maps.PAPER_EXAMPLES[k][1] for k in "cde"]
    assert parallelogram(_designs(rows)).tolist() == [False, False, True]
    f = maps.PAPER_EXAMPLES["f"][1]
    assert parallelogram(_designs([(0.3,) * 4], lam=f)).tolist() == [True]


def test_batched_single_cell_equals_per_design_analysis():
    """m, s and the verdict of the batched single-cell path against design_verdict, which
    builds each truss with its supports and runs the single-design analyse."""
    rng = np.random.default_rng(5)
    designs = [Design("asymmetric", 0.0, 0.0, tuple(rng.uniform(0.1, 0.4, 4)), tuple(rng.uniform(0.2, 1.0, 4)))
               for _ in range(8)]
    designs += [d.with_(l=(d.l[0], d.l[1], d.l[0], d.l[1])) for d in designs[:4]]
    designs += [catalogue.get(n) for n in catalogue.names()]
    designs += [Design("asymmetric", 0.0, 0.0, lv, (PI / 4,) * 4) for lv in ISSUE_EXAMPLES]
    r = classify_designs(designs, boundary="single-cell", check_admissible=False)
    seen = set()
    for k, d in enumerate(designs):
        v = design_verdict(d, boundary="single-cell")
        if v.verdict == "inadmissible":
            continue
        seen.add(v.verdict)
        assert (CODES[r.verdict[k]], int(r.m[k]), int(r.s[k])) == (v.verdict, v.m, v.s), (k, d)
        assert trivial_motions(truss(d, boundary="single-cell")).shape[1] == 0  # rollers leave no rigid motion
    assert {"finite", "none", "infinitesimal"} <= seen


def test_issue_examples_single_cell_infinitesimal_periodic_none():
    d = _designs(ISSUE_EXAMPLES)
    per = classify_arrays(d)
    one = classify_arrays(d, boundary="single-cell")
    assert [CODES[c] for c in per.verdict] == ["none", "none"] and per.m.tolist() == [0, 0]
    assert [CODES[c] for c in one.verdict] == ["infinitesimal"] * 2
    assert one.m.tolist() == [1, 1] and one.s.tolist() == [5, 5]


def test_bad_boundary_is_refused_with_its_value():
    with pytest.raises(KiriskinError, match="boundary.*'free'"):
        classify_arrays(_designs([(0.3,) * 4]), boundary="free")


def test_mechanism_map_single_cell_json_counts_infinitesimal_non_parallelograms(capsys):
    """The issue's test: on the paper's 7^4 grid of Fig. 11(a) the single cell counts
    infinitesimal points (> 0) where the periodic map counts none, each a non-parallelogram."""
    assert main(["mechanism-map", "a", "--boundary", "single-cell", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert main(["mechanism-map", "a", "--json"]) == 0
    per = json.loads(capsys.readouterr().out)
    assert one["boundary"] == "single-cell" and per["boundary"] == "periodic" and one["n"] == 7
    assert sum(one["counts"].values()) == sum(per["counts"].values()) == 7 ** 4
    assert per["counts"]["infinitesimal"] == 0 and per["points"]["infinitesimal"] == []
    pts = np.array(one["points"]["infinitesimal"])
    assert one["counts"]["infinitesimal"] == len(pts) > 0
    assert not parallelogram(_designs(pts)).any()
    # the finite points are the same under both boundaries: exactly the parallelograms of the grid
    assert one["counts"]["finite"] == per["counts"]["finite"] == 49
    # the issue's examples are among them
    assert {tuple(p) for p in ISSUE_EXAMPLES} <= {tuple(np.round(p, 12)) for p in pts}


def test_mechanism_map_both_draws_side_by_side(tmp_path, capsys):
    png = tmp_path / "a.png"
    assert main(["mechanism-map", "a", "-n", "3", "--boundary", "both", "--json", "-o", str(png)]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert set(rec["counts"]) == {"periodic", "single-cell"} and png.stat().st_size > 10_000
    assert rec["counts"]["periodic"]["finite"] == rec["counts"]["single-cell"]["finite"] == 9


def test_paper_examples_are_marked_where_they_lie():
    v = np.linspace(0.1, 0.4, 7)
    nm = maps.NestedMap("a", (v, v, v, v), ("l1", "l2", "l3", "l4"), np.zeros((7,) * 4, int))
    # (e) l = (0.40, 0.25, 0.40, 0.25): outer box (6, 3), inner (6, 3) exactly on the grid
    x, y = maps._image_position(maps.PAPER_EXAMPLES["e"][1], nm.axes, nm.verdict.shape)
    assert (x, y) == (6 * 8 + 6, 3 * 8 + 3)
    # (d) inner l3 = 0.22 lies between the grid values 0.20 and 0.25 (indices 2 and 3)
    x, _ = maps._image_position(maps.PAPER_EXAMPLES["d"][1], nm.axes, nm.verdict.shape)
    assert 2 * 8 + 2 < x < 2 * 8 + 3
    assert maps.example_verdicts("periodic") == {"c": "none", "d": "none", "e": "finite", "f": "finite"}
    assert maps.example_verdicts("single-cell") == {"c": "none", "d": "none", "e": "finite", "f": "finite"}


# ------------------------------------------------------------------ the map evaluator's option
def _study(**kw):
    base = Design("asymmetric", 0.0, 0.0, (0.3,) * 4, (PI / 4,) * 4)
    axes = (Axis.values("l1", [0.15, 0.2, 0.3]), Axis.values("l2", [0.2, 0.4]), Axis.values("l3", [0.1, 0.3]),
            Axis.values("l4", [0.2, 0.3]))
    return Study("boundaries", base, axes, evaluator="mechanism", **kw)


def test_evaluator_boundary_option_equals_the_batch_and_is_recorded(tmp_path):
    one = _study(evaluator_options={"boundary": "single-cell"})
    ds_one = store.run(one, workers=1, block_points=8, progress=False)
    ds_per = store.run(_study(), workers=1, block_points=8, progress=False)
    assert ds_one.attrs["evaluator_options"] == "boundary = single-cell"
    assert ds_per.attrs["evaluator_options"] == "boundary = periodic"
    grid = np.stack(np.meshgrid(*[ds_one[c].values for c in ("l1", "l2", "l3", "l4")], indexing="ij"), -1)
    for ds, b in ((ds_one, "single-cell"), (ds_per, "periodic")):
        direct = classify_arrays("asymmetric", 0.0, 0.0, grid.reshape(-1, 4), np.full(4, PI / 4), boundary=b)
        assert np.array_equal(ds.verdict.values.ravel(), direct.verdict)
        assert np.array_equal(ds.s.values.ravel(), direct.s)
    # (0.15, 0.2, 0.1, 0.3) and (0.2, 0.4, 0.3, 0.2) are grid points here: the option changes their verdict
    assert int(ds_one.verdict.sel(l1=0.15, l2=0.2, l3=0.1, l4=0.3)) == INFINITESIMAL
    assert int(ds_one.verdict.sel(l1=0.2, l2=0.4, l3=0.3, l4=0.2)) == INFINITESIMAL
    assert int(ds_per.verdict.sel(l1=0.2, l2=0.4, l3=0.3, l4=0.2)) == CODES.index("none")
    # a store of one boundary is not resumed by the other (the option is part of the study)
    z = tmp_path / "m.zarr"
    store.run(one, z, workers=1, block_points=8, progress=False)
    with pytest.raises(KiriskinError):
        store.run(_study(), z, workers=1, block_points=8, progress=False)


def test_evaluator_options_round_trip_and_bad_values():
    s = _study(evaluator_options={"boundary": "single-cell"})
    assert study_from_toml(study_to_toml(s)) == s
    assert Study.from_json(s.to_json()) == s
    assert "evaluator_options" not in _study().to_dict()  # studies without options keep their JSON
    with pytest.raises(KiriskinError, match="boundary.*'free'"):
        ev.evaluate_study_points(_study(evaluator_options={"boundary": "free"}), {})
    with pytest.raises(KiriskinError, match="'colour'"):
        presets.with_evaluator(_study(), "mechanism", {"colour": "red"})
    with pytest.raises(KiriskinError, match="'boundary'"):
        presets.with_evaluator(_study(), "kinematics", {"boundary": "single-cell"})
    # switching evaluator drops the options the new one does not declare
    assert presets.with_evaluator(s, "kinematics").evaluator_options == ()


def test_map_cli_evaluator_option(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(study_to_toml(_study()), encoding="utf-8")
    out = tmp_path / "m.nc"
    assert main(["map", str(f), "--out", str(out), "--workers", "1", "--evaluator-option", "boundary=single-cell",
                 "--json"]) == 0
    capsys.readouterr()
    ds = store.open_map(out)
    assert store.study_of(ds).evaluator_options == (("boundary", "single-cell"),)
    assert int((ds.verdict.values == INFINITESIMAL).sum()) == 2
    assert read_study(f).evaluator_options == ()
    assert main(["map", str(f), "--out", str(tmp_path / "x.nc"), "--evaluator-option", "boundary"]) != 0
    assert "--evaluator-option must satisfy NAME=VALUE, got 'boundary'" in capsys.readouterr().err
    assert not (tmp_path / "x.nc").exists()


def test_report_page_shows_both_boundaries_from_maps_json(tmp_path):
    from kiriskin.report_html import write_index_html

    (tmp_path / "mechanism").mkdir()
    c = {v: 0 for v in CODES}
    rec = {"n": 7, "n_of": {"a": 7, "b": 5}, "counts": {"a": {**c, "finite": 49, "none": 2352},
                                                        "b": {**c, "finite": 625}},
           "counts_single_cell": {"a": {**c, "finite": 49, "infinitesimal": 4, "none": 2348},
                                  "b": {**c, "finite": 625}}}
    (tmp_path / "mechanism" / "maps.json").write_text(json.dumps(rec), encoding="utf-8")
    page = write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    fig11 = page[page.index('id="fig11"'):page.index('id="fab"')]
    assert "7⁴ designs: finite mechanisms" in fig11 and "5⁴ designs: finite mechanisms" in fig11
    assert "<td class=num>0 / 4</td>" in fig11
    # a maps.json of the periodic-only layout (one n, no single-cell counts) still reads
    old = {"n": 5, "counts": rec["counts"]}
    (tmp_path / "mechanism" / "maps.json").write_text(json.dumps(old), encoding="utf-8")
    page = write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    assert "5⁴ designs: finite mechanisms" in page and "0 / 4" not in page


@pytest.mark.parametrize("keep", [4, 2, 1, 0])
def test_batched_rigid_body_modes_equal_the_framework_routine(keep):
    """The batched trivial motions (used by the single cell) against
    assembly.trivial_motions, also for weaker supports than the four rollers (rbm > 0)."""
    from dataclasses import replace

    from kiriskin.mechanism.assembly import dof_map
    from kiriskin.mechanism.batch import _free_dofs, _trivial_motions
    from kiriskin.mechanism.framework import Framework
    from kiriskin.mechanism.kirigami import positions, template
    from kiriskin.geometry import per_hinge

    ds = [Design("asymmetric", 0.0, 0.0, lv, (PI / 4,) * 4) for lv in ISSUE_EXAMPLES + [(0.3,) * 4]]
    tpl = template("pivots", "single-cell")
    tpl = replace(tpl, fixed=tpl.fixed[:keep])
    free = _free_dofs(tpl)
    X = np.concatenate([positions(tpl, *per_hinge(d)) for d in ds])
    rbm, T = _trivial_motions(tpl, X, free, 1e-9)
    for k in range(len(ds)):
        fw = Framework(nodes=X[k], bars=tpl.bars, fixed=tpl.fixed)
        R = trivial_motions(fw, dof_map(fw))
        assert rbm[k] == R.shape[1] == {4: 0, 2: 1, 1: 2, 0: 3}[keep]
        Tk = T[k, :, : rbm[k]]
        # the same subspace: orthonormal bases whose projectors agree
        np.testing.assert_allclose(Tk @ Tk.T, R @ R.T, atol=1e-12)
        assert np.abs(T[k, :, rbm[k]:]).max(initial=0.0) == 0.0
