"""``kiriskin fe`` and ``kiriskin compare`` in-process."""

import csv
import json

import pytest

from kiriskin.cli import main
from kiriskin.sim.report import CELL_COLUMNS


def test_fe_refuses_cell_options_for_a_tube_with_one_clear_line(capsys):
    assert main(["fe", "SN", "--tube", "--buckle"]) == 2
    err = capsys.readouterr().err
    assert "--buckle" in err and "cells only" in err and "Traceback" not in err
    assert main(["fe", "SN", "--tube", "--tube-cells", "2", "1"]) == 2
    assert "m >= 2" in capsys.readouterr().err
    assert main(["fe", "SN", "--tube", "--grow-iterations", "0"]) == 2
    assert "grow_iterations must satisfy an integer 1..16" in capsys.readouterr().err


def test_fe_sheet_writes_csv_and_json(ccx, tmp_path, capsys):
    out_csv = tmp_path / "sheet.csv"
    rc = main(["fe", "SN", "--sheet", "1", "1", "--planar", "--mesh", "8", "--crease", "1.6", "--displacement",
               "0.02", "--increments", "1", "--procedure", "static", "--csv", str(out_csv), "--json"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["layout"] == "sheet" and s["cells"] == [1, 1] and s["completed"]
    assert s["displacement_mm"] == pytest.approx(0.02, rel=1e-6) and s["force_N"] > 0
    rows = list(csv.reader(out_csv.open()))
    assert tuple(rows[0][: len(CELL_COLUMNS)]) == CELL_COLUMNS and len(rows) - 1 == s["increments"]


@pytest.mark.slow
def test_fe_cell_writes_csv_json_vtk_and_keeps_the_deck(ccx, tmp_path, capsys):
    pytest.importorskip("meshio")
    out_csv = tmp_path / "sn.csv"
    keep = tmp_path / "run"
    rc = main(["fe", "SN", "--cell", "--ideal-folds", "--planar", "--mesh", "4", "--increments", "2", "--strain", "0.02",
               "--procedure", "static", "--csv", str(out_csv), "--vtk", str(tmp_path / "vtk"), "--json",
               "--keep", str(keep)])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["completed"] and summary["eps_x"] == pytest.approx(0.02, rel=1e-6)
    assert summary["eps_y"] == pytest.approx(0.02, rel=0.02)  # SN: ν = -1
    rows = list(csv.reader(out_csv.open()))
    assert tuple(rows[0][: len(CELL_COLUMNS)]) == CELL_COLUMNS
    assert len(rows) - 1 == summary["increments"]
    assert (keep / "stretch_static.inp").exists() and (keep / "stretch_static.frd").exists()
    pvd = (tmp_path / "vtk" / "SN_fe_cell.pvd").read_text()
    assert pvd.count("<DataSet") == summary["increments"]
    import meshio

    m = meshio.read(tmp_path / "vtk" / "SN_fe_cell_0000.vtu")
    assert m.points.shape[0] == summary["nodes"]
