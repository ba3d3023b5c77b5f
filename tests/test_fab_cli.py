"""``kiriskin cut``, ``kiriskin mesh``, ``kiriskin animate`` run in-process; pictures; the demo step."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.fab import layout as lay
from kiriskin.fab import mesh as fm
from kiriskin.fab import pictures, writers


@pytest.mark.parametrize("what,ext", [("cell", "svg"), ("sheet", "dxf"), ("tube", "pdf"), ("caps", "svg"),
                                      ("panels", "dxf")])
def test_cut_writes_file_and_json_summary(tmp_path, capsys, what, ext):
    out = tmp_path / f"x.{ext}"
    assert main(["cut", "AN", "--what", what, "--L", "2.5cm", "--n", "2", "--m", "1", "-o", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert {"width_mm", "height_mm", "cut_length_mm", "perforation_length_mm", "pieces"} <= set(info)
    assert out.exists() and out.stat().st_size > 0
    if ext != "pdf":
        back = writers.read(out)
        cut = sum(np.sum(np.linalg.norm(np.diff(np.vstack([p, p[:1]]) if c else p, axis=0), axis=1))
                  for layer in ("CUT", "PANELS") for p, c in back.layers.get(layer, []))
        assert cut == pytest.approx(info["cut_length_mm"], abs=1e-4)  # the summary describes the file


def test_cut_options_reach_the_layout(tmp_path, capsys):
    out = tmp_path / "t.svg"
    main(["cut", "SN", "--what", "cell", "--L", "25mm", "--pitch", "2mm", "--dash", "1mm", "--bridge", "1mm",
          "-o", str(out), "--json"])
    a = json.loads(capsys.readouterr().out)
    ref = lay.cell_layout(catalogue.get("SN"), L=25.0, perforation=lay.Perforation(2.0, 1.0, 1.0))
    assert a["perforation_length_mm"] == pytest.approx(ref.summary()["perforation_length_mm"])
    assert main(["cut", "SN", "--L", "25qq", "-o", str(out)]) == 2
    assert main(["cut", "SN", "-o", str(tmp_path / "x.png")]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(dict(catalogue.get("AP").to_dict(), lam=[0.45, 0.9, 0.45, 0.45])))
    assert main(["cut", str(bad), "-o", str(out)]) == 2
    assert "inadmissible" in capsys.readouterr().err


@pytest.mark.parametrize("ext", [".stl", ".obj", ".glb", ".vtu"])
@pytest.mark.parametrize("pieces", [True, False])
def test_mesh_command(tmp_path, capsys, ext, pieces):
    out = tmp_path / f"m{ext}"
    assert main(["mesh", "SP", "--theta", "20deg", "--what", "cell", "--thickness", "0.5mm", "-o", str(out),
                 "--json"] + (["--pieces"] if pieces else [])) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["theta"] == pytest.approx(np.radians(20))
    if pieces:  # every piece is a closed solid; they touch along the folds, so the whole is not one watertight solid
        assert info["closed_pieces"] == info["pieces"] > 1 and info["solid"] is False
    else:  # one closed solid
        assert info["closed_pieces"] == 0 and info["solid"] is True and info["watertight"] is True
    pts, tris = fm.read_mesh(out)
    assert len(tris) == info["triangles"]
    if ext == ".stl":
        import trimesh

        tm = trimesh.load(out, force="mesh")  # merges equal coordinates, as slicers do
        assert tm.is_watertight == info["watertight"] is (not pieces)
        assert tm.is_volume is (not pieces)


def test_mesh_tube_and_series(tmp_path, capsys):
    assert main(["mesh", "AN", "--what", "tube", "--n-axial", "2", "--theta", "star", "-o", str(tmp_path / "t.vtu")]) == 0
    assert main(["mesh", "SN", "--frames", "3", "-o", str(tmp_path / "s.pvd")]) == 0
    assert len(list((tmp_path / "s").glob("*.vtu"))) == 3
    assert main(["mesh", "NM", "--what", "tube", "--theta", "0.2", "-o", str(tmp_path / "x.stl")]) == 2


def test_animate_gif_frames_and_png(tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "a.gif"
    assert main(["animate", "SN", "-o", str(gif), "--frames", "4", "--dpi", "40"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 4 + 2  # 0 → θmax and back
    png = tmp_path / "a.png"
    assert main(["animate", "AP", "--what", "tube", "--n-axial", "2", "--theta", "0.3", "-o", str(png)]) == 0
    assert png.stat().st_size > 1000
    with pytest.raises(Exception):
        pictures.animate(catalogue.get("SN"), tmp_path / "a.avi")


def test_picture_colours_follow_hinge_types():
    msh = fm.sheet_mesh(catalogue.get("AN"), 0.2, 1, 1, L=25.0)
    polys, colours = pictures.piece_polygons(msh)
    assert len(polys) == 4 + 16
    assert sorted(len(p) for p in polys)[-4:] == [8, 8, 8, 8] and all(len(p) == 3 for p in sorted(polys, key=len)[:16])
    assert {c for c in colours} == {fm.PART_COLOURS[k] for k in range(5)}


@pytest.mark.slow
def test_demo_step_writes_cut_files_and_animations(tmp_path):
    from kiriskin.fab.report import demo_step

    files = demo_step(tmp_path)
    names = {f.name for f in files}
    for design in ("sn", "sp", "an", "ap", "fig4"):
        assert {f"{design}_cell.svg", f"{design}_cell.dxf", f"{design}_tube.svg", f"{design}_caps.svg",
                f"{design}_cell.gif"} <= names
    assert "nm_cell.svg" in names and "nm_cell.gif" not in names  # no mechanism: nothing to animate
    assert all(f.exists() and f.stat().st_size > 0 for f in files)
