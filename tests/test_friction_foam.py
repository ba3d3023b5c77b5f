"""The foam of the predicted drag test: ``DragSetup.foam`` (linear, crushable, a CSV curve) and its
foundation, the trace's foam metadata and compression warning, and ``kiriskin friction --foam``'s
refusals (no drag is run here)."""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin.cli import main
from kiriskin.errors import KiriskinError
from kiriskin.friction.params import FOAM_DENSIFICATION_STRAIN, FOAM_PLATEAU, DragSetup
from kiriskin.friction.tube import FOAM_LINEAR_LIMIT, foam_compression_warning
from kiriskin.sim.contact import CrushableFoam, TabulatedFoam, Winkler
from kiriskin.sim.contact.foundation import CRUSH_LIMIT


def _curve(path, foam: CrushableFoam):
    e = np.round(np.arange(0.0, 0.9 + 1e-9, 0.01), 6)
    path.write_text("strain,stress_MPa\n" + "".join(f"{a},{b!r}\n" for a, b in zip(e, foam.stress(e).tolist())))
    return path


def test_the_default_foam_is_the_linear_winkler_layer_unchanged():
    s = DragSetup()
    assert s.foam == "linear"
    w = s.foundation()
    assert w == Winkler(thickness=s.foam_thickness, modulus=s.foam_modulus)
    # the trace's metadata string is the one the linear foam always wrote
    assert w.describe() == f"Winkler E {s.foam_modulus:g} MPa, t {s.foam_thickness:g} mm"


def test_crushable_and_csv_foams(tmp_path):
    s = DragSetup(foam="crushable")
    f = s.foundation()
    assert isinstance(f, CrushableFoam)
    assert (f.thickness, f.modulus, f.plateau, f.densification_strain) == (
        s.foam_thickness, s.foam_modulus, FOAM_PLATEAU, FOAM_DENSIFICATION_STRAIN)
    assert DragSetup(foam="crushable", foam_plateau=0.05).foundation().plateau == 0.05
    assert "crushable" in f.describe() and "plateau 0.03 MPa" in f.describe()
    path = _curve(tmp_path / "ldpe.csv", f)
    t = DragSetup(foam=str(path)).foundation()
    assert isinstance(t, TabulatedFoam) and t.thickness == s.foam_thickness
    assert "ldpe.csv" in t.describe()
    assert float(t.stress(0.5)) == pytest.approx(float(f.stress(0.5)), rel=1e-3)


def test_bad_foams_are_refused_by_name(tmp_path):
    with pytest.raises(KiriskinError, match="foam must satisfy 'linear', 'crushable' or the path"):
        DragSetup(foam="spongy")
    with pytest.raises(KiriskinError, match="foam_plateau"):
        DragSetup(foam="crushable", foam_plateau=-1.0)
    with pytest.raises(KiriskinError, match="foam_densification"):
        DragSetup(foam="crushable", foam_densification=1.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("strain,stress\n0,0\n0.1,0.05\n0.2,0.04\n0.5,0.2\n")
    with pytest.raises(KiriskinError, match=r"bad\.csv: stress \(column 2\) must satisfy stress strictly increasing"):
        DragSetup(foam=str(bad))  # read when the setup is made: before any run


def test_the_compression_warning_follows_the_foam_law():
    t = 6.0
    linear_deep = 0.9 * t
    assert foam_compression_warning(linear_deep, t) is not None  # past the linear foam's range
    assert foam_compression_warning(linear_deep, t, linear=False) is None  # a crushable foam describes it
    assert foam_compression_warning(FOAM_LINEAR_LIMIT * t * 0.99, t) is None
    w = foam_compression_warning(CRUSH_LIMIT * t * 1.0001, t, linear=False)
    assert w is not None and "crush limit" in w


@pytest.mark.parametrize("extra, message", [
    (["--foam-plateau", "0.05"], "--foam-plateau applies to --foam crushable only, not to --foam linear"),
    (["--foam", "linear", "--foam-plateau", "0.05"], "not to --foam linear"),
    (["--foam", "{csv}", "--foam-plateau", "0.05"], "not to --foam {csv}"),
    (["--foam", "spongy"], "foam must satisfy 'linear', 'crushable' or the path"),
    (["--foam", "{bad}"], "bad.csv: stress (column 2) must satisfy"),
])
def test_cli_foam_options_are_refused_where_they_have_no_effect(tmp_path, capsys, extra, message):
    csv = _curve(tmp_path / "curve.csv", DragSetup(foam="crushable").foundation())
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0\n0.1,0.05\n0.2,0.04\n0.5,0.2\n")
    argv = ["friction", "AP", "--quiet"] + [a.format(csv=csv, bad=bad) for a in extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message.format(csv=csv) in err, err


def test_cli_help_names_the_foam_options(capsys):
    with pytest.raises(SystemExit):
        main(["friction", "--help"])
    out = capsys.readouterr().out
    assert "--foam {linear,crushable,CURVE.csv}" in out and "--foam-plateau" in out


def test_a_short_tube_drag_on_the_crushable_foam(tmp_path):
    """The 3 × 4 AN tube of tests/test_friction_tube.py (flat foam, 3 mm strokes) on the crushable foam:
    it presses the foam past the linear foam's range but not to its thickness, unwarned, and its
    traces name the foam."""
    from kiriskin import catalogue
    from kiriskin.friction.trace import write_traces
    from kiriskin.friction.tube import predict_tube
    from kiriskin.lab.readers import read_trace

    setup = DragSetup(open_mm=12.0, stroke_mm=3.0, increments_per_mm=2.0, roughness_rms=0.0, foam="crushable")
    p = predict_tube(catalogue.get("AN"), setup, n_axial=3)
    assert p.message == "" and p.opened
    t = setup.foam_thickness
    assert FOAM_LINEAR_LIMIT * t < p.compression_mm < CRUSH_LIMIT * t
    assert p.compression_warning is None
    for share in p.touch_share.values():  # the foam's normal force A σ(δ/t) per kind of node
        assert sum(share) == pytest.approx(1.0)
    meta = read_trace(write_traces(p, tmp_path)[0]).metadata
    assert meta["foam"] == setup.foundation().describe() and meta["foam"].startswith("crushable")


@pytest.mark.slow
def test_cli_drags_on_the_crushable_foam(tmp_path, capsys):
    import json

    assert main(["friction", "AP", "--foam", "crushable", "--foam-plateau", "0.04", "--stroke", "3", "--roughness",
                 "0", "--json", "--quiet", "--csv", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["message"] == "" and out["warnings"] == []
    from kiriskin.lab.readers import read_trace

    meta = read_trace(sorted(tmp_path.glob("*.csv"))[0]).metadata
    assert "crushable" in meta["foam"] and "plateau 0.04 MPa" in meta["foam"]


def test_the_strip_presses_the_foam_of_its_law():
    """The strip on the crushable foam: the foam's reaction is the law's (under 1 mm of the 6 mm foam the
    crushable law's stress is about half the linear one's), Coulomb's law holds in steady sliding, and
    the mirror law too."""
    from kiriskin import catalogue
    from kiriskin.friction.strip import StripSetup, predict_strip

    ap = catalogue.get("AP")
    lin = predict_strip([ap, ap.mirrored()])
    crush = predict_strip([ap, ap.mirrored()], StripSetup(drag=DragSetup(foam="crushable")))
    eps = 1.0 / DragSetup().foam_thickness  # the tallest tip's strain: an upper bound of every node's
    law = DragSetup(foam="crushable").foundation()
    ratio = float(law.stress(eps)) / (DragSetup().foam_modulus * eps)
    assert ratio < 0.6
    assert crush.normal_up_N[0] < lin.normal_up_N[0]
    mk = DragSetup().mu_k
    assert crush.up_N[0] == pytest.approx(mk * crush.normal_up_N[0], rel=1e-4)
    assert crush.anisotropy[0] * crush.anisotropy[1] == pytest.approx(1.0, abs=1e-4)
    assert crush.steady.all() and crush.warnings == ()
    # the figures docs/friction.md quotes
    assert (crush.normal_up_N[0], lin.normal_up_N[0]) == pytest.approx((0.06859, 0.08825), rel=DOC_RTOL)
    assert (crush.anisotropy[0], lin.anisotropy[0]) == pytest.approx((0.965, 0.963), abs=5e-4)


#: Relative rounding of the four-digit figures the docs quote.
DOC_RTOL = 2e-4
