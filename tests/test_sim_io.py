"""Peer formats, Miura generator, assembly pattern, dof maps and the CLI."""

import csv

import numpy as np
import pytest

from kiriskin.cli import main
from kiriskin.errors import AnalysisError, DataFormatError
from kiriskin.sim import bc as B
from kiriskin.sim.assembly import Assembler, evaluate
from kiriskin.sim.formats import PanelMesh, read_merlin, read_obj, write_merlin, write_obj
from kiriskin.sim.miura import miura, miura_geometry


def test_merlin_and_obj_round_trip(tmp_path):
    X, P = miura_geometry(3, 2, beta=0.4)
    mesh = PanelMesh(X, tuple(P), np.array([[0, 1, 1, 1.0]]), np.array([[5, 0.5, 0, -1.0]]))
    write_merlin(tmp_path / "m.m", mesh)
    back = read_merlin(tmp_path / "m.m")
    assert np.array_equal(back.nodes, X) and all(np.array_equal(a, b) for a, b in zip(back.panels, P))
    assert np.array_equal(back.supports, mesh.supports) and np.array_equal(back.loads, mesh.loads)
    write_obj(tmp_path / "m.obj", X, P)
    o = read_obj(tmp_path / "m.obj")
    assert np.array_equal(o.nodes, X) and len(o.panels) == len(P)


def test_bad_peer_files_name_the_problem(tmp_path):
    f = tmp_path / "bad.m"
    f.write_text("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 9]};\n")
    with pytest.raises(DataFormatError, match="Panel 1"):
        read_merlin(f)
    g = tmp_path / "bad.obj"
    g.write_text("v 0 0 0\nv 1 0 0\nf 1 2 x\n")
    with pytest.raises(DataFormatError, match="bad.obj:3"):
        read_obj(g)


def test_miura_panels_are_rigid_parallelograms_for_every_fold():
    for beta in (0.0, 0.3, 0.9):
        X, P = miura_geometry(2, 3, a=1.3, b=0.8, gamma=1.0, beta=beta)
        a = X[P[:, 1]] - X[P[:, 0]]
        b = X[P[:, 3]] - X[P[:, 0]]
        assert np.allclose(np.linalg.norm(a, axis=1), 1.3) and np.allclose(np.linalg.norm(b, axis=1), 0.8)
        assert np.allclose(np.sum(a * b, axis=1) / (1.3 * 0.8), np.cos(1.0) * np.sign(np.sum(a * b, axis=1)))
        assert np.allclose(X[P[:, 2]] - X[P[:, 1]], b)  # planar parallelograms


def test_fixed_pattern_assembly_equals_dense_sum():
    m = miura(2, 2, beta=0.5)
    asm = Assembler.from_model(m)
    u = np.random.default_rng(1).normal(scale=0.01, size=m.n_dof)
    s = evaluate(m, asm, u)
    dense = np.zeros((m.n_dof, m.n_dof))
    from kiriskin.sim.assembly import element_dofs
    from kiriskin.sim.bars import bar_response
    from kiriskin.sim.dihedral import dihedral

    x = m.nodes + u.reshape(-1, 3)
    br = bar_response(m.nodes[m.bars], x[m.bars], m.bar_area, m.bar_modulus, m.bar_law)
    for d, k in zip(element_dofs(m.bars), br.stiffness):
        dense[np.ix_(d, d)] += k
    th, g, H = dihedral(x[m.hinges])
    for d, gi, Hi, i in zip(element_dofs(m.hinges), g, H, range(len(th))):
        law = m.hinge_laws[m.hinge_law[i]]
        _, M, dM = law(th[i:i + 1], m.hinge_rest[i], m.hinge_k[i], m.hinge_length[i])
        dense[np.ix_(d, d)] += dM[0] * np.outer(gi, gi) + M[0] * Hi
    assert np.allclose(s.tangent.toarray(), dense, rtol=0, atol=1e-10 * np.abs(dense).max())
    assert s.tangent.nnz == asm.nnz  # the pattern is fixed, zeros included


def test_periodic_dof_map_relates_images_by_the_macro_strain():
    lat = np.diag([2.0, 3.0])
    dm = B.dof_map(3, (B.Periodic([0], [1], [[1, 0]], lat), B.Support([0]), B.MacroStrain("xx", 0.5)))
    z = dm.expand(np.zeros(dm.n_free), 1.0)
    assert z[3] == pytest.approx(0.5 * 2.0) and z[4] == 0.0  # u1 = u0 + εx a1
    with pytest.raises(AnalysisError, match="constrained twice"):
        B.dof_map(2, (B.Support([1]), B.RigidTie([1], 0)))


def test_cli_simulate_cell_csv_has_the_documented_columns(tmp_path, capsys):
    out = tmp_path / "sn.csv"
    assert main(["simulate", "SN", "--cell", "--increments", "8", "--csv", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][:10] == ["step", "force_N", "stress_MPa", "eps_x", "eps_y", "theta_rad",
                          "h1_over_L", "h2_over_L", "h3_over_L", "h4_over_L"]
    assert len(rows) > 5 and float(rows[-1][3]) > 0.05
    assert "SN:" in capsys.readouterr().out


@pytest.mark.slow
def test_cli_simulate_tube_and_buckle(tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert main(["simulate", "SN", "--tube", "--axial", "2", "--displacement", "1", "--increments", "4",
                 "--csv", str(out), "--netcdf", str(tmp_path / "t.nc"), "--vtk", str(tmp_path / "vtk")]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][:4] == ["step", "displacement_mm", "force_N", "radial_mid_mm"]
    assert (tmp_path / "t.nc").exists() and (tmp_path / "vtk" / "SN_tube.pvd").exists()
    assert main(["buckle", "SN", "--modes", "2"]) == 0
    assert "critical loads" in capsys.readouterr().out


def test_cli_simulate_planar_sheet_and_clamped_tube(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["simulate", "SN", "--sheet", "2", "2", "--planar", "--strain", "0.04", "--increments", "6",
                 "--csv", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][:10] == ["step", "force_N", "stress_MPa", "eps_x", "eps_y", "theta_rad",
                          "h1_over_L", "h2_over_L", "h3_over_L", "h4_over_L"]
    assert float(rows[-1][3]) == pytest.approx(0.04) and float(rows[-1][4]) == pytest.approx(0.04, rel=1e-3)
    assert main(["simulate", "SN", "--tube", "--axial", "2", "--ends", "clamped", "--displacement", "0.5",
                 "--increments", "2"]) == 0
    assert "completed" in capsys.readouterr().out


def test_cli_simulate_free_an_cell_with_the_papers_connectors(tmp_path):
    """The default (unsprung ridges, ``--ridge-ratio 0``): the free-panel AN cell keeps εy = εx (the
    closed form); ``--ridge-ratio 1`` (every fold alike) takes the tilt branch."""
    for ratio, on_closed_form in ((None, True), ("0", True), ("1", False)):
        out = tmp_path / f"an{ratio}.csv"
        extra = [] if ratio is None else ["--ridge-ratio", ratio]
        assert main(["simulate", "AN", "--cell", "--increments", "10", "--csv", str(out)] + extra) == 0
        last = list(csv.reader(out.open()))[-1]
        assert float(last[3]) > 0.05
        assert (float(last[4]) == pytest.approx(float(last[3]), rel=0.02)) is on_closed_form


def test_cli_tube_without_panels_is_a_circular_plate_mesh(tmp_path, capsys):
    """``--no-panels --tube``: plate mesh (--subdivide 2), circular section, jumps past limit points."""
    out = tmp_path / "thin.csv"
    assert main(["simulate", "SN", "--tube", "--no-panels", "--axial", "1", "--displacement", "0.1",
                 "--increments", "2", "--csv", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][:6] == ["step", "displacement_mm", "force_N", "radial_mid_mm", "theta_rad", "distortion_mm"]
    assert float(rows[-1][1]) == pytest.approx(0.1)
    assert "completed" in capsys.readouterr().out


def test_cli_reports_bad_input(capsys):
    assert main(["simulate", "NOPE", "--cell"]) == 2
    assert "error" in capsys.readouterr().err
    assert main(["simulate", "AN", "--cell", "--ridge-ratio", "-1"]) == 2
    assert "ridge_ratio" in capsys.readouterr().err
