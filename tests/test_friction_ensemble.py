"""Ensembles of the periodic-strip friction predictor: reproducible samples, the statistics, the
own-mirror design at 1, the unknowns file and the command line."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import KiriskinError
from kiriskin.friction import ensemble as E
from kiriskin.friction.params import DragSetup
from kiriskin.friction.strip import StripSetup, predict_strip

#: Round-off of the strip's Newton solves (relative force tolerance 1e-6) on a force ratio.
SOLVE_TOL = 1e-4
#: Two routes to the same strip solve whose inputs differ in their last bit.
ROUND_OFF = 1e-9
#: The ensemble docs/friction.md quotes (Uncertainty: ensembles): designs, samples, seed.
DOCS_DESIGNS, DOCS_N, DOCS_SEED = ("AP", "AN"), 16, 0
#: What docs/friction.md prints of it, to the printed digits: mean, median, 2.5 and 97.5 percentiles,
#: P(<1), samples that count and samples without a prediction.
DOCS_TABLE = {"AP": (0.9668, 0.97, 0.9462, 0.983, 1.00, 16, 0), "AN": (0.9197, 0.9252, 0.8662, 0.965, 1.00, 16, 0)}


@pytest.fixture(scope="module")
def docs_ensemble():
    return E.predict_ensemble([catalogue.get(n) for n in DOCS_DESIGNS], n=DOCS_N, seed=DOCS_SEED)


@pytest.fixture(scope="module")
def small():
    """AP and SN (its own mirror image), 4 samples."""
    return E.predict_ensemble([catalogue.get("AP"), catalogue.get("SN")], n=4, seed=7)


# ------------------------------------------------------------------ samples
def test_samples_are_reproducible_and_sample_i_does_not_depend_on_n():
    u = E.Unknowns()
    a, b = E.sample(u, 4, seed=3), E.sample(u, 4, seed=3)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.values, E.sample(u, 9, seed=3).values[:4])
    assert not np.allclose(a.values, E.sample(u, 4, seed=4).values)
    assert a.values.shape == (4, len(E.NAMES))


def test_samples_stay_in_their_ranges_and_mu_kinetic_never_exceeds_mu():
    u = E.Unknowns()
    s = E.sample(u, 200, seed=0)
    for name in E.NAMES:
        r, col = getattr(u, name), s.column(name)
        assert np.all((col >= r.low) & (col <= r.high)), name
    mk = np.array([s.params(i)["mu_kinetic"] for i in range(len(s))])
    assert np.all(mk <= s.column("mu"))
    # the modulus is log-uniform: its median is the geometric mean of the range, not the middle
    lo, hi = u.foam_modulus.low, u.foam_modulus.high
    assert np.median(np.log(s.column("foam_modulus"))) == pytest.approx(0.5 * (math.log(lo) + math.log(hi)), abs=0.1)


def test_fixing_one_unknown_leaves_the_others_draws_alone():
    a = E.sample(E.Unknowns(), 5, seed=2)
    b = E.sample(E.Unknowns().with_(mu=0.35), 5, seed=2)
    k = E.NAMES.index("mu")
    assert np.all(b.values[:, k] == 0.35)
    np.testing.assert_array_equal(np.delete(a.values, k, axis=1), np.delete(b.values, k, axis=1))


def test_the_plateau_reaches_a_crushable_strip_only():
    u = E.Unknowns()
    linear, crushable = StripSetup(), StripSetup(drag=DragSetup(foam="crushable"))
    assert "foam_plateau" not in E.effective(u, linear) and "foam_plateau" in E.effective(u, crushable)
    p = E.sample(u, 1, seed=0).params(0)
    assert E.setup_of(crushable, p).drag.foam_plateau == p["foam_plateau"]
    assert E.setup_of(linear, p).drag.foam_plateau == DragSetup().foam_plateau
    with pytest.raises(KiriskinError, match="open_mm"):  # a given theta leaves the opening no effect
        E.predict_ensemble([catalogue.get("AP")], u, 1, base=StripSetup(theta=0.2))


# ------------------------------------------------------------------ runs
def test_a_fixed_unknown_set_is_the_strip_at_those_values():
    """Every range fixed: each sample is predict_strip at those values, built here directly."""
    values = dict(mu=0.35, mu_kinetic_ratio=0.8, foam_modulus=0.3, foam_thickness=5.0, foam_plateau=0.03,
                  indentation_mm=1.2, open_mm=19.0)
    designs = [catalogue.get("AP"), catalogue.get("AN")]
    r = E.predict_ensemble(designs, E.Unknowns().with_(**values), n=2, seed=5)
    ref = predict_strip(designs, StripSetup(drag=DragSetup(mu=0.35, mu_kinetic=0.28, foam_modulus=0.3,
                                                           foam_thickness=5.0, open_mm=19.0), indentation_mm=1.2))
    for i in range(2):  # µk = 0.8 × 0.35 is 0.28 but for its last bit: the same solve to round-off
        np.testing.assert_allclose(r.anisotropy[i], ref.anisotropy, rtol=ROUND_OFF)
        np.testing.assert_allclose(r.up_N[i], ref.up_N, rtol=ROUND_OFF)
        np.testing.assert_array_equal(r.steady[i], ref.steady)


def test_workers_do_not_change_the_results(small):
    r2 = E.predict_ensemble([catalogue.get("AP"), catalogue.get("SN")], n=4, seed=7, workers=2)
    np.testing.assert_array_equal(r2.samples.values, small.samples.values)
    for k in E.ARRAYS:
        np.testing.assert_array_equal(getattr(r2, k), getattr(small, k))


def test_a_design_that_is_its_own_mirror_is_even_in_every_sample(small):
    """SN drags alike both ways whatever the parameters: every sample within the solver's round-off
    of 1, so P(< 1) is ill-posed; the ensemble counts those samples as even, neither below nor above."""
    a = small.anisotropy[small.valid[:, 1], 1]
    assert len(a) == 4 and np.all(np.abs(a - 1) <= SOLVE_TOL)
    sn = small.stats()[1]
    assert (sn.below, sn.even, sn.above) == (0.0, 1.0, 0.0)


def test_statistics_are_numpys_on_the_valid_samples():
    """Made-up arrays: a NaN (no prediction) and an unsteady sample are left out and counted."""
    designs = (catalogue.get("AP"), catalogue.get("SN"))
    a = np.array([[0.9, 1.0], [1.2, 1.00005], [np.nan, 0.99], [0.8, 1.0], [0.7, 1.0]])
    steady = np.array([[True, True], [True, True], [False, True], [True, True], [False, True]])
    up = np.arange(10.0).reshape(5, 2) + 1
    r = E.EnsembleResult(designs, E.Unknowns(), StripSetup(), E.sample(E.Unknowns(), 5, seed=0),
                         theta=np.ones((5, 2)), up_N=up, down_N=-a * up, normal_up_N=up, anisotropy=a, steady=steady)
    ap, sn = r.stats()
    ok = np.array([0, 1, 3])
    assert (ap.samples, ap.valid, ap.unsteady, ap.failed) == (5, 3, 1, 1)
    assert ap.mean == pytest.approx(np.mean(a[ok, 0])) and ap.median == pytest.approx(np.median(a[ok, 0]))
    assert (ap.low, ap.high) == pytest.approx(tuple(np.percentile(a[ok, 0], [2.5, 97.5])))
    assert (ap.below, ap.even, ap.above) == pytest.approx((2 / 3, 0.0, 1 / 3))
    assert ap.up_mean_N == pytest.approx(up[ok, 0].mean())
    assert (ap.down_low_N, ap.down_high_N) == pytest.approx(tuple(np.percentile(-a[ok, 0] * up[ok, 0], [2.5, 97.5])))
    assert sn.valid == 5 and (sn.below, sn.even, sn.above) == pytest.approx((0.2, 0.8, 0.0))
    d = r.to_dicts()[0]
    json.dumps(d, allow_nan=False)
    assert d["failed"] == 1 and d["anisotropy"]["median"] == pytest.approx(0.9)


def test_the_statistics_of_a_run_are_numpys(docs_ensemble):
    r = docs_ensemble
    for j, s in enumerate(r.stats()):
        a = r.anisotropy[:, j][r.steady[:, j] & np.isfinite(r.anisotropy[:, j])]
        assert s.valid == len(a) and s.mean == pytest.approx(a.mean())
        assert (s.low, s.high) == pytest.approx(tuple(np.percentile(a, [2.5, 97.5])))
        assert s.below == pytest.approx(np.mean(a < 1 - E.EVEN_TOL))


def test_the_ensemble_docs_friction_md_quotes(docs_ensemble):
    """docs/friction.md, Uncertainty: ensembles, prints this table (the same designs, n and seed)."""
    for s in docs_ensemble.stats():
        mean, median, low, high, below, valid, failed = DOCS_TABLE[s.design]
        assert (round(s.mean, 4), round(s.median, 4), round(s.low, 4), round(s.high, 4)) == (mean, median, low, high)
        assert round(s.below, 2) == below and s.valid == valid and s.failed == failed and s.samples == DOCS_N
    assert np.all(docs_ensemble.anisotropy[docs_ensemble.valid] < 1 - E.EVEN_TOL)  # "every sample ... below 1"
    from pathlib import Path

    docs = (Path(__file__).resolve().parents[1] / "docs" / "friction.md").read_text(encoding="utf-8")
    for line in E.table(docs_ensemble).splitlines():  # the page's table is what the command prints
        assert line.rstrip() + "\n" in docs, line


def test_csv_has_a_row_per_sample_and_design_and_the_figure_is_written(small, tmp_path):
    path = E.write_csv(small, tmp_path / "e.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 4 * 2 and tuple(rows[0]) == E.CSV_COLUMNS
    assert float(rows[2]["anisotropy"]) == small.anisotropy[1, 0] and rows[3]["design"] == "SN"
    assert float(rows[0]["mu_kinetic"]) == pytest.approx(small.samples.params(0)["mu_kinetic"])
    png = E.plot_ensemble(small, tmp_path / "e.png")
    assert png.stat().st_size > 1000


# ------------------------------------------------------------------ the unknowns file
def test_the_example_unknowns_file_reads():
    from pathlib import Path

    u = E.read_unknowns(Path(__file__).resolve().parents[1] / "examples" / "friction_unknowns.toml")
    assert u.mu == E.Range(0.3, 0.45) and u.open_mm.fixed and u.foam_modulus.scale == "log"
    assert u.foam_plateau == E.Unknowns().foam_plateau  # not in the file: the default


@pytest.mark.parametrize("text, words", [
    ("mu = [0.2, 0.5]\nfriction = 0.3\n", ["'friction'", "one of mu,"]),
    ("mu = [0.5, 0.2]\n", ["mu", "low <= high", "0.5"]),
    ("mu = 'high'\n", ["mu", "a number, [low, high]", "'high'"]),
    ("mu = [0.2]\n", ["mu", "[low, high], two numbers"]),
    ("foam_modulus = {low = 0.1, high = 0.5, scale = 'cubic'}\n", ["foam_modulus.scale", "'cubic'"]),
    ("foam_modulus = {low = 0.1, hi = 0.5}\n", ["foam_modulus", "low, high and scale only", "hi"]),
    ("mu_kinetic_ratio = [0.5, 1.2]\n", ["mu_kinetic_ratio", "<= 1", "1.2"]),
    ("indentation_mm = 0\n", ["indentation_mm", "low > 0"]),
    ("mu = [0.2, \n", ["not TOML"]),
])
def test_unknowns_file_errors_name_the_key_the_condition_and_the_value(tmp_path, text, words):
    f = tmp_path / "u.toml"
    f.write_text(text)
    with pytest.raises(KiriskinError) as exc:
        E.read_unknowns(f)
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


# ------------------------------------------------------------------ the command line
def test_cli_ensemble_json_is_the_library_s(small, capsys):
    from kiriskin.cli import main

    assert main(["friction", "AP", "SN", "--strip", "--ensemble", "4", "--seed", "7", "--json", "-q"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [d["design"] for d in lines] == ["AP", "SN"]
    for got, want in zip(lines, small.to_dicts()):
        assert got == json.loads(json.dumps(want))
    assert lines[1]["p_even"] == 1.0 and lines[0]["ensemble"]["seed"] == 7


def test_cli_a_parameter_given_is_fixed_and_files_are_written(tmp_path, capsys):
    from kiriskin.cli import main

    out, png = tmp_path / "e.csv", tmp_path / "e.png"
    assert main(["friction", "AP", "--strip", "--ensemble", "2", "--mu", "0.35", "--mu-kinetic", "0.28",
                 "--indentation", "1", "--csv", str(out), "--png", str(png), "-q"]) == 0
    text = capsys.readouterr().out
    assert "AP" in text and "95 % interval" in text and "P(<1)" in text and "fixed: mu 0.35" in text
    rows = list(csv.DictReader(out.open()))
    assert {r["mu"] for r in rows} == {"0.35"} and {float(r["indentation_mm"]) for r in rows} == {1.0}
    assert all(float(r["mu_kinetic"]) == pytest.approx(0.28) for r in rows)
    assert len({r["foam_modulus"] for r in rows}) == 2 and png.stat().st_size > 1000


@pytest.mark.parametrize("argv, words", [
    (["AP", "--ensemble", "4"], ["--ensemble applies to --strip only"]),
    (["AP", "--strip", "--unknowns", "u.toml"], ["--unknowns belong to an ensemble"]),
    (["AP", "--strip", "--workers", "2"], ["--workers belong to an ensemble"]),
    (["AP", "--strip", "--ensemble", "0"], ["--ensemble", ">= 1", "0"]),
    (["AP", "--strip", "--ensemble", "2", "--mu-kinetic", "0.2"], ["--mu-kinetic", "with --mu"]),
    (["AP", "--strip", "--ensemble", "2", "--mu", "0.2", "--mu-kinetic", "0.3"], ["mu_kinetic", "<= mu = 0.2", "0.3"]),
    (["AP", "--strip", "--ensemble", "2", "--stroke", "5"], ["--stroke", "not to --strip"]),
    (["AP", "--strip", "--ensemble", "2", "--png", "x.jpg"], ["--png", ".png"]),
    (["AP", "--strip", "--ensemble", "2", "--unknowns", "no-such.toml"], ["no-such.toml", "does not exist"]),
])
def test_cli_ensemble_refusals(argv, words, capsys):
    from kiriskin.cli import main

    assert main(["friction"] + argv) == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)


def test_a_local_dask_cluster_gives_the_threads_results(small):
    """``scheduler="local"``: the samples on a Dask LocalCluster of processes, sample for sample the same."""
    pytest.importorskip("dask.distributed")
    r = E.predict_ensemble([catalogue.get("AP"), catalogue.get("SN")], n=4, seed=7, workers=2, scheduler="local")
    for k in E.ARRAYS:
        np.testing.assert_array_equal(getattr(r, k), getattr(small, k))


def test_the_friction_ensemble_map_evaluator_is_the_ensemble():
    """The ``friction-ensemble`` map evaluator gives, at each admissible point, the ensemble's statistics
    of that design (same samples, seed 0), and NaN where the design is inadmissible."""
    from kiriskin.friction.ensemble import predict_ensemble
    from kiriskin.maps.evaluate import evaluate_points
    from kiriskin.maps.spec import base_values

    ap = catalogue.get("AP")
    p = {k: np.full(2, v) for k, v in base_values(ap).items()}
    p["lam2"] = np.array([0.85, 1.5])  # AP itself; past the admissibility bound
    out = evaluate_points("asymmetric", p, evaluator="friction-ensemble", options={"samples": "8"})
    assert out["admissible"].tolist() == [True, False]
    st = predict_ensemble([ap], n=8, seed=0).stats()[0]
    assert out["anisotropy_mean"][0] == pytest.approx(st.mean, rel=1e-12)
    assert (out["anisotropy_low"][0], out["anisotropy_high"][0]) == pytest.approx((st.low, st.high), rel=1e-12)
    assert out["p_below_1"][0] == st.below and out["valid"][0] == st.valid
    assert np.isnan(out["anisotropy_mean"][1])
