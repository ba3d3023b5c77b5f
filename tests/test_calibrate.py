"""kiriskin calibrate: the bar-and-hinge model fitted to tension trials (kiriskin.calibrate.fit), the
preset files it writes (kiriskin.sim.presetio) and the commands that read them."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.calibrate.fit import calibrate, default_fold_k, model_curve
from kiriskin.cli import main
from kiriskin.errors import AnalysisError, DesignFileError
from kiriskin.lab.readers import Trace
from kiriskin.lab.tension import reduce_tension
from kiriskin.lab.writers import write_trace
from kiriskin.sim.backend import preset_for
from kiriskin.sim.calibration import PETG_SPECIMEN
from kiriskin.sim.presetio import preset_from_toml, preset_to_toml, read_preset, write_preset
from kiriskin.specimen import Cell, Specimen

#: The issue's recovery criterion: the fitted fold_k within this of the truth.
RECOVERY_TOL = 0.05
#: Trial-to-trial scatter of the model-made data (a factor per trial) and the noise per sample, both
#: as fractions of the force.
TRIAL_SCATTER = 0.03
SAMPLE_NOISE = 0.03
#: The linearised per-trial estimates against separate fits of each trial (the cell's force is close
#: to linear in fold_k, so first order is nearly exact).
PER_TRIAL_TOL = 0.01
#: The cell's pull (mm): well inside SN's mechanism.
U_MAX = 1.5
TRUTH_FACTOR = 1.7

SN_CELL = Specimen(catalogue.get("SN"), Cell())


def _trials(spec, preset, k_true, *, n=3, seed=1, u_max=U_MAX, factor=None):
    """``n`` trials made by the model at ``fold_k = k_true``: a scale factor per trial (1 + 3 % z) and 3 %
    white noise per sample (of the last force), 200 samples each, in SI units as the readers give them."""
    u, f, done, _ = model_curve(spec, preset.with_(fold_k=k_true), u_max)
    assert done
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        x = np.linspace(0.0, u[-1], 200)
        s = (1 + TRIAL_SCATTER * rng.standard_normal()) if factor is None else factor[i]
        F = s * np.interp(x, u, f) + SAMPLE_NOISE * f[-1] * rng.standard_normal(x.size)
        out.append(Trace(Path(f"trial{i + 1}.csv"), "plain", x * 1e-3, F, None, {}))
    return out


@pytest.fixture(scope="module")
def sn_fit():
    preset = preset_for(SN_CELL)
    k0 = default_fold_k(SN_CELL, preset)
    k_true = TRUTH_FACTOR * k0
    traces = _trials(SN_CELL, preset, k_true)
    data = reduce_tension(traces, step=0.05e-3)
    return k0, k_true, traces, data, calibrate(SN_CELL, data)


def test_the_default_folds_are_the_start(sn_fit):
    """The start value is the connector stiffness equivalent to the preset's calibrated folds: on a cell
    the model with fold_k = start gives the uncalibrated model's force (every fold line of SN alike)."""
    k0, _, _, _, c = sn_fit
    assert c.start["fold_k"] == pytest.approx(k0)
    np.testing.assert_allclose(c.start_N, c.default_N, rtol=1e-6)


def test_a_known_fold_k_is_recovered_with_its_interval(sn_fit):
    """Model-made data, 3 % scatter between three trials and 3 % noise: the fit is within 5 % of the
    truth and its 95 % interval contains it."""
    _, k_true, _, _, c = sn_fit
    assert c.parameters["fold_k"] == pytest.approx(k_true, rel=RECOVERY_TOL)
    lo, hi = c.ci95["fold_k"]
    assert lo < k_true < hi
    assert lo < c.parameters["fold_k"] < hi
    assert c.rms_N < 0.02 * float(np.max(c.mean_N))
    assert c.runs >= 3 and c.seconds > 0
    assert not c.warnings and not c.at_bound


def test_per_trial_estimates_are_separate_fits(sn_fit):
    """The interval's per-trial estimates (one Gauss-Newton step from the mean's fit) against fitting
    every trial on its own: the independent route."""
    _, _, traces, data, c = sn_fit
    for i, tr in enumerate(traces):
        one = reduce_tension([tr], step=0.05e-3)
        # the same grid as the mean's: the common range of the three trials
        one_fit = calibrate(SN_CELL, one, with_default=False)
        assert one_fit.parameters["fold_k"] == pytest.approx(c.per_trial["fold_k"][i], rel=PER_TRIAL_TOL)
        assert one_fit.ci95 is None  # one trial: no scatter, no interval


def test_the_interval_widens_with_the_scatter():
    preset = preset_for(SN_CELL)
    k = 1.3 * default_fold_k(SN_CELL, preset)
    tight = calibrate(SN_CELL, reduce_tension(_trials(SN_CELL, preset, k, factor=(0.99, 1.0, 1.01)), step=0.1e-3),
                      with_default=False)
    wide = calibrate(SN_CELL, reduce_tension(_trials(SN_CELL, preset, k, factor=(0.9, 1.0, 1.1)), step=0.1e-3),
                     with_default=False)
    w = lambda c: c.ci95["fold_k"][1] - c.ci95["fold_k"][0]  # noqa: E731
    assert w(wide) > 5 * w(tight)


def test_one_trial_warns_and_gives_no_interval(caplog):
    preset = preset_for(SN_CELL)
    tr = _trials(SN_CELL, preset, default_fold_k(SN_CELL, preset), n=1)
    with caplog.at_level(logging.WARNING, logger="kiriskin.calibrate.fit"):
        c = calibrate(SN_CELL, reduce_tension(tr, step=0.1e-3), with_default=False)
    assert c.ci95 is None
    assert any("one trial" in r.getMessage() for r in caplog.records)


def test_a_fit_that_hits_its_bound_says_so(caplog):
    """Data 10⁴ times the model's force: fold_k cannot follow past its bound (1000 × the start)."""
    preset = preset_for(SN_CELL)
    tr = _trials(SN_CELL, preset, default_fold_k(SN_CELL, preset))
    big = [Trace(t.source, "plain", t.displacement, 1e4 * t.force, None, {}) for t in tr]
    with caplog.at_level(logging.WARNING, logger="kiriskin.calibrate.fit"):
        c = calibrate(SN_CELL, reduce_tension(big, step=0.1e-3), with_default=False)
    assert c.at_bound == ("fold_k",)
    assert any("ended at a bound" in r.getMessage() for r in caplog.records)


def test_data_that_never_rise_are_refused():
    x = np.linspace(0, 1e-3, 50)
    tr = [Trace(Path(f"t{i}.csv"), "plain", x, -x * 10 * (1 + 0.01 * i), None, {}) for i in range(3)]
    with pytest.raises(AnalysisError, match="never rises"):
        calibrate(SN_CELL, reduce_tension(tr, step=0.1e-3))


@pytest.mark.parametrize("fit, match", [(("stiffness",), "^fit must satisfy names among fold_k"),
                                        (("end_strip",), "compliance parameter of a fabricated tube"),
                                        ((), "^fit must satisfy at least one")])
def test_bad_fit_names_are_named(fit, match):
    x = np.linspace(0, 1e-3, 20)
    tr = [Trace(Path(f"t{i}.csv"), "plain", x, x * (1 + 0.01 * i), None, {}) for i in range(2)]
    with pytest.raises(AnalysisError, match=match):
        calibrate(SN_CELL, reduce_tension(tr, step=0.1e-3), fit=fit)


# --- preset files -------------------------------------------------------------------------------------------


def test_preset_files_round_trip_and_name_bad_keys(tmp_path):
    p = PETG_SPECIMEN.with_(fold_k=0.0123, ridge_ratio=0.5)
    f = write_preset(p, tmp_path / "p.toml", record={"rms_N": 0.01, "ci95": {"fold_k": [0.01, 0.02]}})
    back = read_preset(f)
    assert back == p
    assert "[calibration]" in f.read_text()
    with pytest.raises(DesignFileError, match="has no key 'fold_kk'"):
        preset_from_toml(preset_to_toml(p).replace("fold_k =", "fold_kk ="))
    with pytest.raises(DesignFileError, match="no key 'colour'"):
        preset_from_toml('colour = "red"\n[model]\n')
    with pytest.raises(DesignFileError, match="needs a \\[model\\] table"):
        preset_from_toml('name = "x"\n')
    with pytest.raises(DesignFileError, match="fold_k must satisfy"):
        preset_from_toml('[model]\nfold_k = -1.0\n')
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe[model]")
    with pytest.raises(DesignFileError, match="bad.toml: not UTF-8 text at byte 0"):
        read_preset(bad)
    with pytest.raises(DesignFileError, match="cannot read the preset file"):
        read_preset(tmp_path)


def _cli(args, capsys):
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def _write_trials(folder: Path, traces) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for t in traces:
        write_trace(folder / t.source.name, t.displacement, t.force, None, metadata={})
    return folder


def test_cli_json_figure_and_preset(tmp_path, capsys, sn_fit):
    """`kiriskin calibrate SN --cell DIR --json --png --preset-out` on files, then `simulate --preset` uses
    the calibrated folds (its force is the fitted model's)."""
    _, k_true, traces, _, _ = sn_fit
    d = _write_trials(tmp_path / "trials", traces)
    png, toml = tmp_path / "fit.png", tmp_path / "my.toml"
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(d), "--step", "0.05", "--json",
                         "--png", str(png), "--preset-out", str(toml)], capsys)
    assert rc == 0, err
    r = json.loads(out)
    assert set(r) >= {"design", "parameters", "ci95", "rms_N", "evaluations", "seconds"}
    assert r["parameters"]["fold_k"] == pytest.approx(k_true, rel=RECOVERY_TOL)
    assert r["units"]["fold_k"] == "N·mm/rad"
    assert png.stat().st_size > 10_000
    assert read_preset(toml).model.fold_k == pytest.approx(r["parameters"]["fold_k"])
    rc, out, err = _cli(["-q", "simulate", "SN", "--cell", "--preset", str(toml), "--strain", "0.02", "--json"], capsys)
    assert rc == 0, err
    with_file = json.loads(out.splitlines()[-1])
    rc, out, err = _cli(["-q", "simulate", "SN", "--cell", "--fold-k", repr(r["parameters"]["fold_k"]),
                         "--strain", "0.02", "--json"], capsys)
    with_flag = json.loads(out.splitlines()[-1])
    assert with_file == with_flag


def test_cli_bad_data_is_one_line(tmp_path, capsys):
    bad = tmp_path / "t1.csv"
    bad.write_text("displacement_mm,time_s\n0,0\n1,1\n2,2\n")
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(bad)], capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", "--tube-cells", "3", "4", str(bad)], capsys)
    assert rc == 2 and "--tube-cells applies to --tube only" in err
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(tmp_path / "none.csv")], capsys)
    assert rc == 2 and "no such file" in err


# --- the docs' worked example ---------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "calibrate" / "SN_cell"


def _example_script():
    import sys

    sys.path.insert(0, str(ROOT / "scripts"))
    import make_calibration_example

    return make_calibration_example


def test_the_example_files_are_the_scripts(tmp_path):
    files = _example_script().write(tmp_path)
    assert [f.name for f in files] == sorted(p.name for p in EXAMPLE.glob("*.csv"))
    for f in files:
        assert f.read_bytes() == (EXAMPLE / f.name).read_bytes(), f.name


def test_the_docs_example_is_what_the_command_prints(tmp_path, capsys, monkeypatch):
    text = (ROOT / "docs" / "calibrate.md").read_text(encoding="utf-8")
    begin, end = "<!-- calibrate-example:begin -->\n", "<!-- calibrate-example:end -->"
    block = text[text.index(begin) + len(begin):text.index(end)].strip().strip("`").strip().splitlines()
    assert block[0] == "$ kiriskin calibrate SN --cell examples/calibrate/SN_cell --png fit.png --preset-out my.toml"
    monkeypatch.chdir(tmp_path)
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(EXAMPLE), "--png", "fit.png",
                         "--preset-out", "my.toml"], capsys)
    assert rc == 0, err
    lines = out.splitlines()
    head, _, seconds = lines[0].rpartition(", ")
    assert seconds.endswith(" s")  # the time, left out of the docs
    assert [head] + lines[1:] == block[1:]
    truth = _example_script().truth()
    assert f"{truth:.4g}" in text
    assert read_preset(tmp_path / "my.toml").model.fold_k == pytest.approx(truth, rel=RECOVERY_TOL)


def test_friction_strip_reads_the_preset_file(tmp_path, capsys):
    """`friction --strip --preset FILE` drags the skin with the file's folds: the library's strip with the
    same fold_k in the drag's own preset, and not the default's."""
    from kiriskin.friction.params import SKIN_PRESET
    from kiriskin.friction.strip import predict_strip

    k = 0.03
    f = write_preset(PETG_SPECIMEN.with_(fold_k=k), tmp_path / "stiff.toml")
    rc, out, err = _cli(["-q", "friction", "AN", "--strip", "--json", "--preset", str(f)], capsys)
    assert rc == 0, err
    got = json.loads(out.splitlines()[-1])
    want = predict_strip([catalogue.get("AN")], preset=SKIN_PRESET.with_(fold_k=k)).to_dicts()[0]
    default = predict_strip([catalogue.get("AN")]).to_dicts()[0]
    assert got["anisotropy"] == want["anisotropy"]
    assert got["anisotropy"] != default["anisotropy"]


def test_a_simulated_curve_is_data_and_gives_back_its_fold_k(tmp_path, capsys):
    """`simulate --csv` output is a trial calibrate reads (its displacement_mm and force_N columns): the fit
    gives back the fold_k it was run with."""
    csv = tmp_path / "sn.csv"
    rc, out, err = _cli(["-q", "simulate", "SN", "--cell", "--strain", "0.05", "--fold-k", "0.011", "--csv", str(csv)],
                        capsys)
    assert rc == 0, err
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(csv), "--no-default", "--json"], capsys)
    assert rc == 0, err
    r = json.loads(out)
    assert r["parameters"]["fold_k"] == pytest.approx(0.011, rel=1e-3)
    assert r["ci95"] is None and r["trials"] == 1


@pytest.mark.slow
def test_a_shell_curve_is_data(ccx, tmp_path, capsys):
    """`kiriskin fe --csv` output (the shell model as a measurement) is a trial calibrate reads."""
    csv = tmp_path / "fe.csv"
    rc, out, err = _cli(["-q", "fe", "SN", "--cell", "--mesh", "8", "--crease", "1.6", "--strain", "0.03",
                         "--increments", "4", "--procedure", "static", "--csv", str(csv)], capsys)
    assert rc == 0, err
    rc, out, err = _cli(["-q", "calibrate", "SN", "--cell", str(csv), "--no-default", "--json"], capsys)
    assert rc == 0, err
    r = json.loads(out)
    assert r["parameters"]["fold_k"] > 0 and r["rms_N"] >= 0 and r["evaluations"] >= 2


def test_friction_reads_a_crease_law_preset(tmp_path, capsys):
    """A preset file with the first-principles crease (`[model] crease_k`) drags the skin with it, as
    docs/friction.md says."""
    from kiriskin.friction.params import SKIN_PRESET
    from kiriskin.friction.strip import predict_strip
    from kiriskin.specimen.material import PETG_CREASE_K

    f = tmp_path / "crease.toml"
    f.write_text(f"[model]\ncrease_k = {PETG_CREASE_K}\n")
    rc, out, err = _cli(["-q", "friction", "AN", "--strip", "--json", "--preset", str(f)], capsys)
    assert rc == 0, err
    got = json.loads(out.splitlines()[-1])
    want = predict_strip([catalogue.get("AN")], preset=SKIN_PRESET.with_(crease_k=PETG_CREASE_K)).to_dicts()[0]
    assert got["anisotropy"] == want["anisotropy"] and got["normal_N"] == want["normal_N"]


@pytest.mark.slow
def test_two_parameters_that_act_alike_are_flagged(caplog):
    """fold_k and crease_factor on a fabricated 2 x 4 SN tube to 3 mm (its force is the folds'): the fit still
    finds the truth's fold_k and the data's crease_factor, and says the two are almost interchangeable and
    that crease_factor's interval spans its range."""
    from kiriskin.specimen import Compliance, Tube

    spec = Specimen(catalogue.get("SN"), Tube(2, 4), compliance=Compliance())
    preset = preset_for(spec)
    k_true = 1.5 * default_fold_k(spec, preset)
    data = reduce_tension(_trials(spec, preset, k_true, u_max=3.0, seed=3), step=0.25e-3)
    with caplog.at_level(logging.WARNING, logger="kiriskin.calibrate.fit"):
        c = calibrate(spec, data, fit=("fold_k", "crease_factor"), with_default=False)
    assert c.parameters["fold_k"] == pytest.approx(k_true, rel=0.1)
    assert c.parameters["crease_factor"] == pytest.approx(0.5, abs=0.1)
    assert any("act almost alike" in w for w in c.warnings)
    assert c.ci95["crease_factor"] == (pytest.approx(0.02), pytest.approx(1.0))
    assert any("cut to it" in w for w in c.warnings)


@pytest.mark.slow
def test_the_docs_shell_example_is_what_the_commands_print(ccx, tmp_path, capsys, monkeypatch):
    text = (ROOT / "docs" / "calibrate.md").read_text(encoding="utf-8")
    begin, end = "<!-- calibrate-shell:begin -->\n", "<!-- calibrate-shell:end -->"
    block = text[text.index(begin) + len(begin):text.index(end)].strip().strip("`").strip().splitlines()
    monkeypatch.chdir(tmp_path)
    fe_cmd = block[0].removeprefix("$ kiriskin ").split()
    assert fe_cmd[:2] == ["fe", "SN"]
    rc, _, err = _cli(["-q"] + fe_cmd, capsys)
    assert rc == 0, err
    cal_cmd = block[1].removeprefix("$ kiriskin ").split()
    rc, out, err = _cli(["-q"] + cal_cmd, capsys)
    assert rc == 0, err
    head, _, seconds = out.splitlines()[0].rpartition(", ")
    assert seconds.endswith(" s") and head == block[2]
