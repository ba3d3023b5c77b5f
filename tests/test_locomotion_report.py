"""The demo's crawling step (``kiriskin.locomotion.report``): the paper's designs on foam and in sand,
the study's crawl maps, the best design of each medium."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin.locomotion import report as R

#: The step's map at a reduced resolution (four admissible points with a mechanism on study d).
TEST_RESOLUTION = 3
#: One cycle's stride equals the stride per cycle of several to round-off (mm).
CYCLE_TOL_MM = 1e-9
#: The step solves the four designs' strips together, kiriskin crawl one design's alone: the batched
#: Newton solve stops at its force tolerance (1e-6) elsewhere (measured: 3e-8 relative for the AP).
BATCH_REL_TOL = 1e-6
RUN_KEYS = {"design", "medium", "medium_key", "stroke_mm", "cycles", "displacement_per_cycle_mm", "efficiency",
            "direction", "anchor_fraction_extend", "anchor_fraction_contract", "speed_mm_s", "assumptions"}


@pytest.fixture(scope="module")
def step(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(R, "MAP_RESOLUTION", TEST_RESOLUTION)
        files = R.demo_step(out)
    return out / "locomotion", files, json.loads((out / "locomotion" / "crawl.json").read_text(encoding="utf-8"))


@pytest.mark.slow
def test_the_step_writes_its_files(step):
    from PIL import Image

    folder, files, doc = step
    names = {p.name for p in files}
    maps = {f"{stem}.{ext}" for stem, _ in R.MAPS.values() for ext in ("nc", "png")}
    assert names == {"crawl.json", "crawl.md"} | maps
    assert all(p.is_file() and p.parent == folder for p in files)
    for rel in doc["map"]["figures"].values():
        assert Image.open(folder / rel).size[0] > 0
    assert not list(folder.glob(".*tmp*"))  # atomic writers leave no temporaries
    md = (folder / "crawl.md").read_text(encoding="utf-8")
    assert [line.split("|")[1].strip() for line in md.splitlines()[-len(R.DESIGNS):]] == list(R.DESIGNS)
    rows = [line for line in md.splitlines() if line.startswith("|")]
    assert len(rows) == 2 + len(R.DESIGNS) and {row.count("|") for row in rows} == {len(R.MEDIA) + 3}


@pytest.mark.slow
def test_the_json_records_every_run_with_its_assumptions(step):
    from kiriskin import catalogue
    from kiriskin.locomotion.crawl import ZERO_MOTION_TOL, default_stroke_mm

    _, _, doc = step
    assert {"designs", "media", "cycles", "zero_motion_tol", "cycle_check", "runs", "best", "same_best", "map",
            "key_assumptions"} <= set(doc)
    assert doc["designs"] == list(R.DESIGNS) and list(doc["media"]) == list(R.MEDIA)
    assert doc["cycles"] == R.CYCLES == 1 and doc["zero_motion_tol"] == ZERO_MOTION_TOL
    assert doc["cycle_check"]["cycles"] == R.CHECK_CYCLES > 1
    assert doc["cycle_check"]["max_abs_difference_mm"] < CYCLE_TOL_MM
    assert len(doc["runs"]) == len(R.DESIGNS) * len(R.MEDIA)
    for r in doc["runs"]:
        assert RUN_KEYS <= set(r), r["design"]
        assert r["medium"] == R.MEDIA[r["medium_key"]][0] and r["cycles"] == R.CYCLES
        assert r["stroke_mm"] == pytest.approx(default_stroke_mm(catalogue.get(r["design"])), rel=1e-12)
        assert len(r["assumptions"]) >= 5 and all(isinstance(a, str) and a for a in r["assumptions"])
    sand = [r for r in doc["runs"] if r["medium"] == "sand"]
    assert all(r["depth_mm"] > 0 and any("sand" in a for a in r["assumptions"]) for r in sand)
    m = doc["map"]
    assert m["study"] == R.MAP_STUDY and m["resolution"] == TEST_RESOLUTION and m["dims"] == ["lam2", "lam1"]
    assert set(m["figures"]) == set(m["best"]) == set(R.MAPS) and len(doc["key_assumptions"]) >= 4


@pytest.mark.slow
def test_own_mirror_images_and_the_load_basis_do_not_crawl(step):
    _, _, doc = step
    tol = doc["zero_motion_tol"]
    for r in doc["runs"]:
        if r["design"] in ("SN", "SP") or r["medium_key"] == "foam_load":
            assert r["direction"] is None and abs(r["efficiency"]) < tol, (r["design"], r["medium_key"])
    assert doc["best"]["foam_load"] is None
    # the asymmetric designs do move on the foam's fixed gap and in sand
    moving = {(r["design"], r["medium_key"]) for r in doc["runs"] if r["direction"] is not None}
    assert moving == {(d, k) for d in ("AN", "AP") for k in ("foam_gap", "sand")}


@pytest.mark.slow
def test_the_best_designs_follow_from_the_runs_and_the_maps(step):
    from kiriskin.maps.store import open_map

    folder, _, doc = step
    for key in R.MEDIA:
        moving = [r for r in doc["runs"] if r["medium_key"] == key and r["direction"] is not None]
        want = max(moving, key=lambda r: abs(r["efficiency"]))["design"] if moving else None
        got = doc["best"][key]
        assert (got and got["design"]) == want, key
    a, b = (doc["best"][k] for k in R.COMPARE)
    assert doc["same_best"] == {"media": list(R.COMPARE), "same": a["design"] == b["design"],
                                "same_direction": a["direction"] == b["direction"]}
    best = doc["map"]["best"]
    for key, (stem, _) in R.MAPS.items():
        ds = open_map(folder / f"{stem}.nc")
        e = ds["efficiency"].values
        assert np.isfinite(e).sum() >= 1
        k = np.unravel_index(int(np.nanargmax(np.abs(e))), e.shape)
        assert best[key]["efficiency"] == pytest.approx(float(e[k]), rel=1e-12)
        assert [best[key][d] for d in doc["map"]["dims"]] == [float(ds[d].values[i]) for d, i in
                                                              zip(ds["efficiency"].dims, k)]
    same = all(best[R.COMPARE[0]][d] == best[R.COMPARE[1]][d] for d in doc["map"]["dims"])
    assert doc["map"]["same_best"]["same"] is same


@pytest.mark.slow
def test_a_run_is_the_crawl_of_kiriskin_crawl(step):
    """The AP on the foam's fixed gap: the record is a direct crawl of its strip table, over any number of cycles."""
    from kiriskin import catalogue
    from kiriskin.locomotion import crawl as C
    from kiriskin.locomotion import table as T

    _, _, doc = step
    rec = next(r for r in doc["runs"] if r["design"] == "AP" and r["medium_key"] == "foam_gap")
    ap = catalogue.get("AP")
    r = C.crawl(ap, T.strip_table(ap, basis="gap"), cycles=C.CYCLES)
    assert rec["displacement_per_cycle_mm"] == pytest.approx(r.displacement_per_cycle_mm, rel=BATCH_REL_TOL)
    assert rec["direction"] == r.direction is not None


def test_the_demo_runs_the_step_after_friction():
    from kiriskin.cli.demo import STEPS

    names = [n for n, _ in STEPS]
    assert names[names.index("friction") + 1] == "locomotion"
    assert dict(STEPS)["locomotion"]() is R.demo_step
