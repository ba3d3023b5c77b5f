"""The periodic-strip friction predictor: symmetry, mirror images, Coulomb's law, batches, the evaluator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin import catalogue, kinematics
from kiriskin.friction.params import DragSetup
from kiriskin.friction.strip import StripSetup, predict_strip, tube_theta
from kiriskin.sim.calibration import PETG_PANELS

#: Round-off of the strip's Newton solves (relative force tolerance 1e-6) on a force ratio.
SOLVE_TOL = 1e-4
#: The issue's bound for symmetric designs.
SYMMETRIC_TOL = 0.03


def mirror(d):
    """The design mirrored x -> -x (:meth:`Design.mirrored`; its geometry is checked below)."""
    return d.mirrored()


#: Coordinates of the mirrored flaps against the mirrored design's (normalised lengths).
GEOMETRY_TOL = 1e-12


def _flap_set(d, reflect: bool = False) -> np.ndarray:
    """Every flap triangle of ``d``'s flat cell (reflected ``x -> -x`` if asked), wrapped into one
    lattice period by its centroid, as sorted rows of its sorted vertices."""
    from kiriskin.geometry import cell_geometry

    tri = np.asarray(cell_geometry(d).flaps, float).reshape(-1, 3, 2)
    if reflect:
        tri = tri * np.array([-1.0, 1.0])
    period = np.array([2 * d.Lx, 2 * d.Ly])
    tri = tri - (np.floor((tri.mean(axis=1) + period / 2) / period) * period)[:, None, :]
    rows = [np.array(sorted(map(tuple, t))).ravel() for t in tri]
    return np.array(sorted(tuple(np.round(r / GEOMETRY_TOL) * GEOMETRY_TOL) for r in rows))


@pytest.mark.parametrize("name", ["AP", "AN", "FIG4", "SN", "NM"])
def test_the_mirrored_design_is_the_mirror_image_of_the_cell(name):
    # an independent route: reflect the flat cell's flaps x -> -x and compare with the mirrored design's
    d = catalogue.get(name).with_(wx=0.02, wy=0.03)
    assert np.allclose(_flap_set(d, reflect=True), _flap_set(d.mirrored()), atol=10 * GEOMETRY_TOL)
    if not d.own_mirror:  # the check can fail: the reflection is not the design itself
        assert not np.allclose(_flap_set(d, reflect=True), _flap_set(d), atol=1e-6)
    assert d.mirrored().own_mirror == d.own_mirror


@pytest.fixture(scope="module")
def catalogue_strip():
    names = ("SN", "SP", "AN", "AP")
    r = predict_strip([catalogue.get(n) for n in names])
    return dict(zip(names, range(len(names)))), r


def test_tube_theta_gives_the_tube_strain():
    # AP: 20 mm over 5 cells of 50 mm is 8 % < its max 16 %: θ inside (0, θ*) with εx(θ) = 0.08
    ap, sn = catalogue.get("AP"), catalogue.get("SN")
    th = tube_theta([ap, sn], 20.0, 5)
    ex = kinematics.design_state(ap, th[0]).eps_x
    assert float(ex) == pytest.approx(20.0 / 250.0, rel=1e-12)
    # SN's largest εx is 7.7 % < 8 %: the tube is opened to θ*
    assert th[1] == pytest.approx(float(kinematics.design_max_state(sn).theta_star), rel=1e-12)


def test_symmetric_designs_drag_alike_both_ways(catalogue_strip):
    idx, r = catalogue_strip
    for name in ("SN", "SP"):
        assert r.anisotropy[idx[name]] == pytest.approx(1.0, abs=SYMMETRIC_TOL)
        assert r.steady[idx[name]]


def test_mirrored_design_trades_up_and_down():
    # an independent route: the mirror image of a skin dragged up is the skin dragged down
    ap = catalogue.get("AP")
    r = predict_strip([ap, mirror(ap)])
    assert r.up_N[0] == pytest.approx(-r.down_N[1], rel=SOLVE_TOL)
    assert r.down_N[0] == pytest.approx(-r.up_N[1], rel=SOLVE_TOL)
    assert r.anisotropy[0] * r.anisotropy[1] == pytest.approx(1.0, abs=SOLVE_TOL)
    # the dominant pop-ups trade types too
    assert np.argmax(r.touch[0]) == 2 and np.argmax(r.touch[1]) == 4


def test_asymmetric_designs_are_anisotropic_with_the_leading_popups(catalogue_strip):
    idx, r = catalogue_strip
    spread = max(abs(r.anisotropy[idx[n]] - 1.0) for n in ("SN", "SP"))
    for name in ("AN", "AP"):
        a = r.anisotropy[idx[name]]
        assert abs(a - 1.0) > 10 * spread, (name, a)
        # the tall type-2 pop-ups carry the foam; their tips point along +x (docs/geometry.md: e = +x), so they
        # lead when the skin moves up and dig in (tip-leading friction): the up force is the larger
        assert int(np.argmax(r.touch[idx[name]])) == 2
        assert a < 1.0


def test_steady_sliding_obeys_coulomb_and_equilibrium(catalogue_strip):
    # every contact node slides along the foam's motion: the rod force is exactly µk times the normal force
    idx, r = catalogue_strip
    mk = DragSetup().mu_k
    for i in idx.values():
        assert r.up_N[i] == pytest.approx(mk * r.normal_up_N[i], rel=SOLVE_TOL)
        assert -r.down_N[i] == pytest.approx(mk * r.normal_down_N[i], rel=SOLVE_TOL)


def test_batch_equals_one_design_at_a_time(catalogue_strip):
    idx, r = catalogue_strip
    for name in ("AN", "SP"):
        one = predict_strip([catalogue.get(name)])
        assert one.up_N[0] == pytest.approx(r.up_N[idx[name]], rel=1e-8)
        assert one.down_N[0] == pytest.approx(r.down_N[idx[name]], rel=1e-8)


def test_no_mechanism_no_prediction():
    r = predict_strip([catalogue.get("NM")])
    assert np.isnan(r.anisotropy[0]) and not r.steady[0]


def test_strip_setup_checks_its_values():
    with pytest.raises(ValueError, match="indentation_mm"):
        StripSetup(indentation_mm=-1.0)
    with pytest.raises(ValueError, match="mu_kinetic"):
        DragSetup(mu=0.2, mu_kinetic=0.3)


def test_friction_map_evaluator_is_the_strip():
    from kiriskin.maps.evaluate import evaluate_points
    from kiriskin.maps.spec import base_values

    ap = catalogue.get("AP")
    p = {k: np.full(2, v) for k, v in base_values(ap).items()}
    p["lam2"] = np.array([0.85, 1.5])  # AP itself; past the admissibility bound
    out = evaluate_points("asymmetric", p, evaluator="friction")
    assert out["admissible"].tolist() == [True, False]
    direct = predict_strip([ap])
    assert out["anisotropy"][0] == pytest.approx(direct.anisotropy[0], rel=1e-10)
    assert np.isnan(out["anisotropy"][1])


def test_cli_strip_json(capsys):
    from kiriskin.cli import main

    assert main(["friction", "AP", "--strip", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["design"] == "AP" and d["anisotropy"] == pytest.approx(predict_strip([catalogue.get("AP")]).anisotropy[0])


def test_cli_ridge_ratio_reaches_the_skin(capsys):
    """The drag's skin has every fold alike (the previous solver's recorded strip, by default and
    with ``--ridge-ratio 1``); ``--ridge-ratio 0`` (unsprung ridges) changes AN's down force."""
    from kiriskin.cli import main
    from kiriskin.friction.params import SKIN_PRESET

    assert SKIN_PRESET.model.ridge_ratio == 1.0 and PREVIOUS_PRESET.model.ridge_ratio == 1.0
    up, down = PREVIOUS_CATALOGUE["AN"]
    for extra in ([], ["--ridge-ratio", "1"], ["--ridge-ratio", "0"]):  # the record is node contact's
        assert main(["friction", "AN", "--strip", "--json", "--subdivisions", "1"] + extra) == 0
        d = json.loads(capsys.readouterr().out)
        assert d["up_N"] == pytest.approx(up, rel=1e-3)
        assert (d["down_N"] == pytest.approx(down, rel=PREVIOUS_TOL)) is (extra[-1:] != ["0"]), (extra, d)
    assert main(["friction", "AP", "--strip", "--ridge-ratio", "-1"]) == 2
    assert "ridge_ratio" in capsys.readouterr().err


def test_every_catalogue_design_with_a_mechanism_is_predicted():
    # FIG4's reversal converges only with full Newton steps: the careful retry of a lone design
    names = [n for n in catalogue.names() if catalogue.get(n).has_global_mechanism]
    r = predict_strip([catalogue.get(n) for n in names])
    assert np.all(np.isfinite(r.anisotropy)), dict(zip(names, r.anisotropy))
    # converged: 0.9965 at 32 points per edge of the tips (the facet lattice alone gave 1.005, the wrong
    # side of 1: tests/test_friction_facets.py)
    assert r.anisotropy[names.index("FIG4")] == pytest.approx(0.997, abs=0.001)


#: The strip's forces computed by the previous solver (commit c2a7247: one Newton damping for the
#: whole batch, no dropped stragglers, the chain-rule dihedral Hessian), batches of 32, on this
#: machine, with every fold alike (ridge ratio 1, the default then: :data:`PREVIOUS_PRESET`):
#: (λ1 = λ3 = λ4, λ2) of AP's family -> (up_N, down_N); and catalogue designs.
PREVIOUS_RANDOM = {
    (0.3079146855055481, 0.6503289280267999): (0.32236135260600024, -0.35424447582732593),
    (0.5651022309110887, 0.7472986315601499): (0.669644645134458, -0.6975142770417159),
    (0.49179862439359934, 0.6336496766719489): (0.387250666263231, -0.4244290690578911),
    (0.5740289695151073, 0.5989937453059826): (0.7355136782482448, -0.7476901924818394),
    (0.20109540006805926, 0.7487194547668428): (0.5796965257846249, -0.5966549894749945),
    (0.5768452442025991, 0.4097334941825173): (0.27951992652635393, -0.25000237982543055),  # a straggler
}
#: The catalogue, path-followed one design at a time. The previous strip (one 1 m jump per direction)
#: gave the same to 1.4e-5 (its SN up force, 1.0881217, was that far from its own down force), the
#: random designs above to 6e-6.
PREVIOUS_CATALOGUE = {"SN": (1.0881066008259788, -1.0881066008200901), "SP": (0.821400685876349, -0.821400685873058),
                      "AN": (0.505645303508103, -0.45273922460025373), "AP": (1.1390120779483246, -1.079241823089468)}
#: Faster path against the previous one: both are Newton solutions to a relative force tolerance of
#: 1e-6 (STRIP_TOL) from different iterates; 128 random designs differed by at most 1.9e-6. (The
#: random designs' forces were those of the strip that jumped into steady sliding.)
PREVIOUS_TOL = 1e-5
PREVIOUS_PRESET = PETG_PANELS.with_(ridge_ratio=1.0)
#: ... at the nodes (the previous solver's contact, ``subdivisions=1``).
PREVIOUS_SETUP = StripSetup(drag=DragSetup(subdivisions=1))


@pytest.mark.parametrize("drop_after", [None, 6])
def test_faster_solver_equals_the_previous_one(monkeypatch, drop_after):
    """Random designs and the catalogue as the previous solver computed them; with ``drop_after = 6``
    (and up to half the blocks) the batch surely drops stragglers, which are then solved apart."""
    import kiriskin.friction.strip as S
    import kiriskin.sim.contact.driver as D

    dropped = []
    batch = S._batch

    def spy(*a, **k):
        r, d = batch(*a, **k)
        dropped.append(int(d.sum()))
        return r, d

    monkeypatch.setattr(S, "_batch", spy)
    if drop_after is not None:
        monkeypatch.setattr(S, "STRIP_DROP_AFTER", drop_after)
        monkeypatch.setattr(D, "DROP_SHARE", 0.5)
    ap = catalogue.get("AP")
    designs = [ap.with_(lam=(l1, l2, l1, l1), name="") for l1, l2 in PREVIOUS_RANDOM]
    r = predict_strip(designs, PREVIOUS_SETUP, preset=PREVIOUS_PRESET)
    if drop_after is not None:
        assert dropped[0] >= 1, dropped
    ref = np.array(list(PREVIOUS_RANDOM.values()))
    # the previous strip jumped into steady sliding; the path reaches it to its steady tolerance
    np.testing.assert_allclose(r.up_N, ref[:, 0], rtol=S.STEADY_RTOL)
    np.testing.assert_allclose(r.down_N, ref[:, 1], rtol=S.STEADY_RTOL)
    names = list(PREVIOUS_CATALOGUE)
    rc = predict_strip([catalogue.get(n) for n in names], PREVIOUS_SETUP, preset=PREVIOUS_PRESET)
    for i, (up, down) in enumerate(PREVIOUS_CATALOGUE.values()):
        assert rc.up_N[i] == pytest.approx(up, rel=PREVIOUS_TOL)
        assert rc.down_N[i] == pytest.approx(down, rel=PREVIOUS_TOL)


@pytest.mark.parametrize("extra, flag", [(["--gap", "33"], "--gap"), (["--stroke", "5"], "--stroke"),
                                         (["--roughness", "0"], "--roughness"), (["--seed", "3"], "--seed"),
                                         (["--facing", "face"], "--facing"), (["--png", "x.png"], "--png"),
                                         (["--kinetic-persists"], "--kinetic-persists"), (["--first", "down"], "--first"),
                                         (["--rod-stiffness", "2"], "--rod-stiffness")])
def test_strip_refuses_the_tube_options_it_would_ignore(extra, flag, capsys):
    """``--strip`` is one cell on a flat foam in steady sliding: a tube option given with it has no
    effect, so it is refused by name before anything runs (it was silently ignored). With ``--ensemble``
    the strip takes ``--seed``, ``--csv`` and ``--png`` for the ensemble's seed and files; the others
    are still refused."""
    from kiriskin.cli import main

    assert main(["friction", "AP", "--strip"] + extra) == 2
    err = capsys.readouterr().err
    assert flag in err and "not to --strip" in err
    if flag in ("--seed", "--png"):
        return  # taken by the ensemble: tests/test_friction_ensemble.py
    assert main(["friction", "AP", "--strip", "--ensemble", "2"] + extra) == 2
    err = capsys.readouterr().err
    assert flag in err and "not to --strip" in err


def test_the_tube_refuses_the_strip_indentation(capsys):
    from kiriskin.cli import main

    assert main(["friction", "AP", "--indentation", "0.5"]) == 2
    assert "--indentation apply to --strip only" in capsys.readouterr().err


def test_friction_csv_is_a_folder_and_may_exist(tmp_path, monkeypatch, capsys):
    """``kiriskin friction AP --csv DIR`` run twice (or into any existing folder) was refused as "an
    existing folder" by the file-path check; ``--csv`` is a folder (issue 28 item 3). The drag itself is
    replaced by a recorder; a regular file is still refused before it."""
    import kiriskin.friction as F
    from kiriskin.cli import main
    from kiriskin.errors import KiriskinError

    def recorder(*a, **kw):
        raise KiriskinError("recorder reached")

    monkeypatch.setattr(F, "predict", recorder)
    folder = tmp_path / "ap-pred"
    folder.mkdir()
    main(["friction", "AP", "--csv", str(folder), "--quiet"])
    assert "recorder reached" in capsys.readouterr().err  # the existing folder was accepted
    f = tmp_path / "a_file"
    f.write_text("x")
    assert main(["friction", "AP", "--csv", str(f), "--quiet"]) == 2
    assert "--csv must satisfy a folder" in capsys.readouterr().err


def test_a_stroke_too_short_for_the_reduction_is_refused_before_the_run(capsys):
    """``kiriskin friction SN --stroke 2`` failed after the drag, naming an internal temporary CSV (issue
    28 item 6); it is refused at once, with a stroke and an increment density that work."""
    import time

    from kiriskin.cli import main

    t0 = time.perf_counter()
    assert main(["friction", "SN", "--stroke", "2", "--increments-per-mm", "2", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - t0 < 5.0  # nothing was run
    assert "--stroke 2.5 or --increments-per-mm 2.5" in err and "tmp" not in err
    # at the default density (8 per mm on the default foam) a half-millimetre stroke is too short
    assert main(["friction", "SN", "--stroke", "0.5", "--quiet"]) == 2
    assert "--stroke 0.625 or --increments-per-mm 10" in capsys.readouterr().err


def _own_mirror_ap():
    """The AP lengths with λ = 0.23 on all four hinges: ℓ2 = ℓ4 and λ2 = λ4, its own mirror image."""
    return catalogue.get("AP").with_(lam=(0.23,) * 4, name="AP-equal-lam")


def test_a_design_that_is_its_own_mirror_drags_alike_both_ways():
    # the case: one 1 m jump per direction gave 0.456 (it lands on another branch than a path)
    d = _own_mirror_ap()
    assert d.own_mirror
    r = predict_strip([d])
    assert r.anisotropy[0] == pytest.approx(1.0, abs=SOLVE_TOL)
    assert r.steady[0] and r.warnings == ()
    assert r.touch[0] == pytest.approx(r.touch_down[0][[0, 1, 4, 3, 2]], abs=SOLVE_TOL)  # 2 <-> 4


def test_mirror_images_are_reciprocal_where_the_anisotropy_changes_sign():
    # the case: AN at µk 0.5 (the jump gave 1.054, a path 0.856 and the mirror no reciprocal)
    an = catalogue.get("AN")
    r = predict_strip([an, an.mirrored()], StripSetup(drag=DragSetup(mu=0.5, mu_kinetic=0.5)))
    assert r.anisotropy[0] * r.anisotropy[1] == pytest.approx(1.0, abs=SOLVE_TOL)
    assert r.up_N[0] == pytest.approx(-r.down_N[1], rel=SOLVE_TOL)
    assert r.steady.all() and r.warnings == ()


def test_the_steady_flag_fails_on_a_slide_too_short_to_settle(monkeypatch):
    # the own-mirror cell's force falls from 0.276 N to 0.126 N over its first ~6 mm: 2 mm is not steady
    from kiriskin.friction import strip as S

    monkeypatch.setattr(S, "SLIDES", S.SLIDES[:1])  # the short slide only (2 mm, 1 mm window)
    r = predict_strip([_own_mirror_ap(), catalogue.get("AP")])
    assert not r.steady[0]
    assert r.steady[1]  # AP settles within a millimetre
    # with the longer slide the own-mirror cell settles (on the second, longer slide)
    monkeypatch.undo()
    assert predict_strip([_own_mirror_ap()]).steady[0]


def test_the_steady_forces_do_not_depend_on_the_slide_increment(monkeypatch):
    from kiriskin.friction import strip as S

    designs = [_own_mirror_ap(), catalogue.get("AN")]
    coarse = predict_strip(designs)
    monkeypatch.setattr(S, "SLIDE_STEP_MM", S.SLIDE_STEP_MM / 2)
    fine = predict_strip(designs)
    assert fine.up_N == pytest.approx(coarse.up_N, rel=INCREMENT_TOL)
    assert fine.down_N == pytest.approx(coarse.down_N, rel=INCREMENT_TOL)


#: Steady strip forces at two slide increments: relative agreement (the steady test's own tolerance).
INCREMENT_TOL = 3e-4


def test_mirror_law_check_names_the_designs():
    from kiriskin.friction.symmetry import mirror_violations

    an = catalogue.get("AN")
    msgs = mirror_violations([an, an.mirrored(), catalogue.get("SP")], [0.9, 1.0, 1.0])
    assert len(msgs) == 1 and "AN" in msgs[0] and "AN-mirror" in msgs[0] and "0.9" in msgs[0]
    assert mirror_violations([catalogue.get("SP")], [np.nan]) == []


def test_the_docs_strip_table_is_the_codes():
    """docs/friction.md's strip table is the demo's table of the catalogue designs (scripts/findings_table.py)."""
    from pathlib import Path

    from kiriskin.friction.report import STRIP_DESIGNS, strip_markdown

    doc = (Path(__file__).resolve().parents[1] / "docs" / "friction.md").read_text(encoding="utf-8")
    begin, end = "<!-- strip:begin -->\n", "<!-- strip:end -->"
    block = doc[doc.index(begin) + len(begin):doc.index(end)]
    assert block == strip_markdown(predict_strip([catalogue.get(n) for n in STRIP_DESIGNS]))
