"""The explorer's /api/friction and /api/crawl: equal to the library and to ``kiriskin crawl --json``,
4xx naming the bad argument, null values with a reason for a design that cannot crawl, cached."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
from urllib.parse import urlencode

import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.explore import api, motion
from kiriskin.friction import ensemble as E
from kiriskin.friction.params import DragSetup
from kiriskin.friction.sand import Sand, predict_sand
from kiriskin.friction.strip import StripSetup, predict_strip

#: A cache hit is a dictionary look-up; a miss is a strip solve (tens of ms at least).
CACHE_HIT_MS = 20.0




def get(srv, path, query):
    try:
        with urllib.request.urlopen(srv.url.rstrip("/") + path + "?" + urlencode(query), timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_friction_on_foam_equals_the_strip(srv):
    ap = catalogue.get("AP")
    r = predict_strip([ap], StripSetup(drag=DragSetup(open_mm=18.0)))
    rec = r.to_dicts()[0]
    status, out = get(srv, "/api/friction", {"design": "AP", "open": "18"})
    assert status == 200
    assert out == motion.friction({"design": "AP", "open": "18"})
    assert set(out) == set(motion.FRICTION_RECORD_KEYS["foam"]) | {"reason"}
    assert out["medium"] == "foam" and out["design"] == "AP" and out["reason"] is None
    for k in ("theta", "up_N", "down_N", "anisotropy", "steady"):
        assert out[k] == rec[k], k
    assert out["anisotropy"] == pytest.approx(abs(out["down_N"]) / abs(out["up_N"]), rel=1e-12)
    assert out["shares"] == {"up": rec["share_up"], "down": rec["share_down"]}
    assert out["normal_N"] == {"up": float(r.normal_up_N[0]), "down": float(r.normal_down_N[0])}
    assert out["interval"] is None
    assert out["assumptions"] and all(isinstance(a, str) for a in out["assumptions"])


def test_friction_in_sand_equals_predict_sand(srv):
    ap = catalogue.get("AP")
    r = predict_sand(ap, Sand(zeta=0.4, depth_mm=70.0), open_mm=16.0)
    status, out = get(srv, "/api/friction", {"design": "AP", "medium": "sand", "depth": "70", "zeta": "0.4",
                                             "open": "16"})
    assert status == 200 and out["reason"] is None
    assert set(out) == set(motion.FRICTION_RECORD_KEYS["sand"]) | {"reason"}
    assert (out["up_N"], out["down_N"], out["anisotropy"], out["theta"]) == (r.up_N, r.down_N, r.anisotropy, r.theta)
    assert out["shares"] == {"up": r.share_up, "down": r.share_down}
    assert out["lift_N"] == {"up": r.vertical_up_N, "down": r.vertical_down_N}
    assert (out["depth_mm"], out["zeta"], out["open_mm"]) == (70.0, 0.4, 16.0)
    assert out["assumptions"] == list(r.assumptions)


def test_ensemble_interval_equals_the_ensemble_module():
    ap = catalogue.get("AP")
    out = motion.friction({"design": "AP", "ensemble": "3", "seed": "5"})
    # open 20 mm: the default range (with node contact sample 1 of seed 5 did not converge; on the
    # facet points all three do)
    res = E.predict_ensemble([ap], E.Unknowns(), n=3, seed=5, base=StripSetup())
    s = res.stats()[0]
    iv = out["interval"]
    assert (iv["mean"], iv["lo95"], iv["hi95"], iv["p_below_1"]) == (s.mean, s.low, s.high, s.below)
    assert iv["samples"] == 3 and iv["valid"] == s.valid == 3 and iv["seed"] == 5
    assert iv["lo95"] <= iv["mean"] <= iv["hi95"]
    # another opening scales the sampled opening's range with it
    k = 24.0 / 20.0
    wide = motion.friction({"design": "AP", "ensemble": "1", "seed": "5", "open": "24"})["interval"]
    ref = E.predict_ensemble([ap], E.Unknowns().with_(open_mm=E.Range(18.0 * k, 22.0 * k)), n=1, seed=5,
                             base=StripSetup(drag=DragSetup(open_mm=24.0))).stats()[0]
    assert wide["mean"] == ref.mean


def _cli_json(capsys, *argv) -> dict:
    rc = main(["crawl", *argv, "--json", "-q"])
    out, _ = capsys.readouterr()
    assert rc == 0
    return json.loads(out)


def test_crawl_equals_kiriskin_crawl_json(capsys, srv):
    cli = _cli_json(capsys, "AP", "--basis", "gap", "--stroke", "15", "--cycles", "3")
    status, out = get(srv, "/api/crawl", {"design": "AP", "basis": "gap", "stroke": "15", "cycles": "3"})
    assert status == 200
    assert out == cli
    assert tuple(out) == motion.CRAWL_RECORD_KEYS
    assert out["direction"] in ("+x", "-x")  # the gap basis carries the strip's fixed-gap anisotropy


def test_crawl_in_sand_is_the_clis(capsys):
    """``/api/crawl`` in sand is ``kiriskin crawl --medium sand --json``'s object (the same table, up to
    the opening the stroke reaches, and the same crawl)."""
    import json

    out = motion.crawl({"design": "AP", "medium": "sand", "depth": "80", "cycles": "2"})
    assert out["medium"] == "sand" and tuple(out) == motion.CRAWL_RECORD_KEYS
    assert main(["crawl", "AP", "--medium", "sand", "--depth", "80", "--cycles", "2", "--json", "--quiet"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert out == cli
    assert any("grains" in a for a in out["assumptions"])


BAD = [
    ("/api/friction", {"medium": "mud"}, "medium"),
    ("/api/friction", {"depth": "70"}, "depth"),
    ("/api/friction", {"medium": "sand", "depth": "-3"}, "depth"),
    ("/api/friction", {"medium": "sand", "depth": "10"}, "depth"),  # inside the tube's radius
    ("/api/friction", {"medium": "sand", "zeta": "NaN"}, "zeta"),
    ("/api/friction", {"medium": "sand", "ensemble": "2"}, "ensemble"),
    ("/api/friction", {"ensemble": str(motion.MAX_ENSEMBLE + 1)}, "ensemble"),
    ("/api/friction", {"ensemble": "two"}, "ensemble"),
    ("/api/friction", {"seed": "3"}, "seed"),
    ("/api/friction", {"open": "0"}, "open"),
    ("/api/friction", {"stroke": "10"}, "stroke"),
    ("/api/crawl", {"stroke": "500"}, "stroke"),
    ("/api/crawl", {"stroke": "-1"}, "stroke"),
    ("/api/crawl", {"cycles": "0"}, "cycles"),
    ("/api/crawl", {"cycles": str(motion.MAX_CYCLES + 1)}, "cycles"),
    ("/api/crawl", {"basis": "weight"}, "basis"),
    ("/api/crawl", {"medium": "sand", "basis": "gap"}, "basis"),
    ("/api/crawl", {"zeta": "0.3"}, "zeta"),
    ("/api/crawl", {"ensemble": "2"}, "ensemble"),
]


@pytest.mark.parametrize("path,extra,name", BAD, ids=[f"{p[5:]}-{n}-{i}" for i, (p, _, n) in enumerate(BAD)])
def test_bad_arguments_get_400_naming_them(srv, path, extra, name):
    status, body = get(srv, path, dict({"design": "AP"}, **extra))
    assert status == 400, body
    assert body["error"].startswith(name) or f"'{name}'" in body["error"], body["error"]


def test_bad_design_gets_the_apis_message(srv):
    q = {"family": "asymmetric", "wx": "0", "wy": "0", "l": "0.2,0.7,0.2,0.7", "lam": "0.45,NaN,0.45,0.45"}
    for path in ("/api/friction", "/api/crawl"):
        status, body = get(srv, path, q)
        assert status == 400 and body["error"] == "query: lam[2] must satisfy a finite number, got nan"


@pytest.mark.parametrize("medium", motion.MEDIA)
def test_designs_that_cannot_crawl_get_nulls_and_a_reason(medium):
    nm = motion.friction({"design": "NM", "medium": medium})
    assert set(nm) == set(motion.FRICTION_RECORD_KEYS[medium]) | {"reason"}
    assert nm["up_N"] is None and nm["anisotropy"] is None and "global mechanism" in nm["reason"]
    cr = motion.crawl({"design": "NM", "medium": medium})
    assert set(cr) == set(motion.CRAWL_RECORD_KEYS) | {"reason"}
    assert cr["displacement_per_cycle_mm"] is None and "global mechanism" in cr["reason"]
    bad = dict(api.design_query(catalogue.get("AP")), lam="0.45,0.9,0.45,0.45", name="")
    inad = motion.friction(dict(bad, medium=medium))
    assert inad["anisotropy"] is None and "TR-NW" in inad["reason"]


def test_the_cache_answers_the_same_object_at_once():
    motion.cache_clear()
    ap = catalogue.get("AP")
    other = api.design_query(ap.with_(lam=(0.45, 0.84, 0.45, 0.45), name=""))
    first = motion.friction({"design": "AP", "medium": "sand"})
    motion.friction(dict(other, medium="sand"))  # the slider moved, then back
    t = time.perf_counter()
    again = motion.friction({"design": "AP", "medium": "sand"})
    assert (time.perf_counter() - t) * 1e3 < CACHE_HIT_MS
    assert again is first
    assert motion.cache_info()["friction_sand"]["hits"] == 1
    c1 = motion.crawl({"design": "AP", "cycles": "2"})
    c2 = motion.crawl({"design": "AP", "cycles": "3"})  # the table is cached on its own
    info = motion.cache_info()
    assert info["table"]["misses"] == 1 and info["table"]["hits"] == 1
    assert motion.crawl({"design": "AP", "cycles": "2"}) is c1 and c2["cycles"] == 3
