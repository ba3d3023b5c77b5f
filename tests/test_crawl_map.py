"""The ``"crawl"`` map evaluator (kiriskin.locomotion.map_eval): options, maps on the foam and in sand
against a direct crawl of the same design, the executor, the optimum."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.errors import KiriskinError
from kiriskin.friction.sand import Sand
from kiriskin.locomotion import crawl as C
from kiriskin.locomotion import table as T
from kiriskin.maps import presets, store
from kiriskin.maps.evaluate import evaluate_points, get
from kiriskin.maps.spec import base_values

#: A sand point of the map and the direct crawl of its design: the same table and crawl, so
#: round-off only.
SAND_MAP_RTOL = 1e-12
#: A foam point: the map solves its designs' strips in one batch, the direct crawl alone; the
#: block-diagonal Newton solve stops at its force tolerance (1e-6) either way, which moves the
#: efficiency (a difference of two frictions) by far less than this (measured: 5e-12 at resolution 3).
FOAM_BATCH_ATOL = 1e-9
#: Cycles of the reduced crawl repeat the first to round-off (relative to the stroke).
CYCLE_ROUND_OFF = 1e-12

AP = catalogue.get("AP")


def point_of(design):
    return {k: np.array([v]) for k, v in base_values(design).items()}


def test_options_are_checked_by_name():
    ev = get("crawl")
    assert ev.resolve_options() == {"medium": "foam", "basis": "load", "depth_mm": "60", "zeta": "0.33",
                                    "stroke_fraction": "0.5", "cycles": "1"}
    assert ev.resolve_options({"medium": "sand", "depth_mm": "80.0"})["depth_mm"] == "80"
    with pytest.raises(KiriskinError, match=r"\['basis'\] of 'crawl' apply to medium=foam only"):
        ev.resolve_options({"medium": "sand", "basis": "gap"})
    with pytest.raises(KiriskinError, match=r"\['depth_mm', 'zeta'\] of 'crawl' apply to medium=sand only"):
        ev.resolve_options({"depth_mm": "80", "zeta": "0.3"})
    for name, bad in (("depth_mm", "-1"), ("depth_mm", "deep"), ("zeta", "0"), ("stroke_fraction", "1.5"),
                      ("stroke_fraction", "nan")):
        opts = {name: bad, **({"medium": "sand"} if name in ("depth_mm", "zeta") else {})}
        with pytest.raises(KiriskinError, match=f"evaluator option '{name}' of 'crawl' must be a number"):
            ev.resolve_options(opts)
    with pytest.raises(KiriskinError, match="'cycles' of 'crawl' must be one of"):
        ev.resolve_options({"cycles": "7"})
    with pytest.raises(KiriskinError, match="options of evaluator 'crawl'"):
        ev.resolve_options({"depth": "60"})


def test_one_cycle_is_the_stride_of_any_number():
    """The table depends on the opening only: every cycle repeats the first, so the map's one cycle
    is exact."""
    table = T.sand_table(AP, theta_top=T.theta_of_stroke(AP, C.default_stroke_mm(AP)))
    one, many = C.crawl(AP, table, cycles=1), C.crawl(AP, table, cycles=5)
    assert abs(one.displacement_per_cycle_mm - many.displacement_per_cycle_mm) <= CYCLE_ROUND_OFF * one.stroke_mm
    a, b = (evaluate_points("asymmetric", point_of(AP), evaluator="crawl",
                            options={"medium": "sand", "cycles": c}) for c in ("1", "3"))
    assert abs(a["efficiency"][0] - b["efficiency"][0]) <= CYCLE_ROUND_OFF


def test_a_sand_map_point_is_the_direct_crawl_of_its_design(tmp_path, capsys):
    out, png = tmp_path / "c.nc", tmp_path / "c.png"
    assert main(["map", "study-d", "--evaluate", "crawl", "--evaluator-option", "medium=sand",
                 "--evaluator-option", "depth_mm=70", "--evaluator-option", "stroke_fraction=0.8",
                 "--resolution", "3", "--out", str(out), "--png", str(png), "--workers", "1"]) == 0, \
        capsys.readouterr().err
    assert png.stat().st_size > 0
    study = presets.with_evaluator(presets.get("study-d", 3), "crawl",
                                   {"medium": "sand", "depth_mm": "70", "stroke_fraction": "0.8"})
    with xr.open_dataset(out) as ds:
        assert ds.attrs["evaluator"] == "crawl" and "medium = sand" in ds.attrs["evaluator_options"]
        eff = ds["efficiency"].values
        finite = np.argwhere(np.isfinite(eff))
        assert len(finite) >= 3 and not np.isfinite(eff[~ds["admissible"].values]).any()
        i, j = finite[np.argmax(np.abs(eff[tuple(finite.T)]))]  # the point that burrows most
        params = {"lam2": float(ds["lam2"][i]), "lam1": float(ds["lam1"][j])}
        design = study.design_at(params)
        stroke = 0.8 * C.stroke_range_mm(design)
        ref = C.crawl(design, T.sand_table(design, Sand(depth_mm=70.0), theta_top=T.theta_of_stroke(design, stroke)),
                      stroke)
        assert ref.efficiency != 0
        assert eff[i, j] == pytest.approx(ref.efficiency, rel=SAND_MAP_RTOL)
        assert float(ds["stroke_mm"][i, j]) == pytest.approx(stroke, rel=SAND_MAP_RTOL)
        assert float(ds["displacement_per_cycle_mm"][i, j]) == pytest.approx(ref.displacement_per_cycle_mm,
                                                                             rel=SAND_MAP_RTOL)
        assert float(ds["anchor_fraction_extend"][i, j]) == pytest.approx(ref.anchor_fraction_extend,
                                                                          rel=SAND_MAP_RTOL)


def test_a_depth_above_the_tube_leaves_its_points_out():
    r = evaluate_points("asymmetric", point_of(AP), evaluator="crawl", options={"medium": "sand", "depth_mm": "30"})
    assert bool(r["admissible"][0]) and np.isnan(r["efficiency"][0])
    r = evaluate_points("asymmetric", point_of(AP), evaluator="crawl", options={"medium": "sand", "depth_mm": "40"})
    assert np.isfinite(r["efficiency"][0])


def test_foam_maps_gap_and_load_against_direct_crawls():
    """The foam: every admissible design's table in one batched strip solve; the gap basis against a
    direct crawl at one point, and the load basis, which does not crawl on the flat foam."""
    study = presets.with_evaluator(presets.get("study-d", 3), "crawl", {"basis": "gap"})
    ds = store.run(study, workers=1, progress=False)
    eff = ds["efficiency"].values
    finite = np.argwhere(np.isfinite(eff))
    i, j = finite[np.argmax(np.abs(eff[tuple(finite.T)]))]
    design = study.design_at({"lam2": float(ds["lam2"][i]), "lam1": float(ds["lam1"][j])})
    ref = C.crawl(design, T.strip_table(design, basis="gap"))
    assert abs(ref.efficiency) > 100 * FOAM_BATCH_ATOL
    assert float(eff[i, j]) == pytest.approx(ref.efficiency, abs=FOAM_BATCH_ATOL)
    # the load basis at every point with a stride: no crawl on the flat foam
    designs = [study.design_at({"lam2": float(ds["lam2"][a]), "lam1": float(ds["lam1"][b])}) for a, b in finite]
    pts = {k: np.array([base_values(d)[k] for d in designs]) for k in base_values(designs[0])}
    load = evaluate_points("asymmetric", pts, evaluator="crawl")
    assert np.all(np.isfinite(load["efficiency"])) and np.all(np.abs(load["efficiency"]) < C.ZERO_MOTION_TOL)
    # docs/locomotion.md quotes these (study-d at resolution 3), to the printed digits
    assert len(finite) == 4
    assert round(float(eff[0, 1]), 4) == -0.0094 and round(float(eff[1, 0]), 4) == 0.0105
    assert abs(eff[0, 0]) < C.ZERO_MOTION_TOL and abs(eff[1, 1]) < C.ZERO_MOTION_TOL


def test_the_optimum_of_the_sand_stride():
    from kiriskin.maps.optimum import optimum

    study = presets.with_evaluator(presets.get("study-d", 3), "crawl", {"medium": "sand"})
    best = optimum(study, maximize="efficiency", refinements=1, num=3, continuous=False)
    grid = store.run(study, workers=1, progress=False)["efficiency"].values
    assert best.value >= np.nanmax(grid) > 0
    # docs/locomotion.md quotes these (study-d at resolution 3), to the printed digits: the two designs
    # that crawl on the foam burrow the other way, 30 times less
    assert round(float(grid[0, 1]), 5) == 0.00053 and round(float(grid[1, 0]), 5) == -0.00053
    assert abs(grid[0, 0]) < C.ZERO_MOTION_TOL and abs(grid[1, 1]) < C.ZERO_MOTION_TOL
    assert int(np.isfinite(grid).sum()) == 4
    direct = evaluate_points("asymmetric", point_of(best.design), evaluator="crawl", options={"medium": "sand"})
    assert best.value == pytest.approx(float(direct["efficiency"][0]), rel=SAND_MAP_RTOL)


@pytest.mark.slow
def test_a_dask_cluster_maps_the_crawl_as_the_threads_do():
    from dask.distributed import Client, LocalCluster

    study = presets.with_evaluator(presets.get("study-d", 2), "crawl", {"medium": "sand"})
    serial = store.run(study, workers=1, block_points=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        dist = store.run(study, scheduler=client, block_points=2, progress=False)
    xr.testing.assert_identical(dist, serial)
