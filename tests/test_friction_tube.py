"""The predicted drag test on coarse tubes (3 cells along, 4 around; a flat foam; short strokes).

The 5 × 4 tube of the paper runs in ``benchmarks/bench_friction.py`` and the demo; these tests
keep the same test on a shorter tube, opened to the same axial strain (8 %), so that the suite
stays fast.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import KiriskinError
from kiriskin.friction.params import SKIN_PRESET, DragSetup
from kiriskin.friction.strip import StripSetup, predict_strip
from kiriskin.friction.trace import reduce_prediction, summary
from kiriskin.friction.tube import cap_radius, predict_tube
from kiriskin.specimen.material import PETG_CREASE_K

N_AXIAL = 3
OPEN_MM = 20.0 * N_AXIAL / 5  # the paper's 2 cm over 5 cells, as a strain
SETUP = DragSetup(open_mm=OPEN_MM, stroke_mm=3.0, roughness_rms=0.0)  # the default 8 increments per mm
SYMMETRIC_TOL = 0.03


@pytest.fixture(scope="module")
def runs():
    return {n: predict_tube(catalogue.get(n), SETUP, n_axial=N_AXIAL) for n in ("SN", "SP", "AN", "AP")}


#: The skin with the first-principles crease law (docs/crease.md) in place of MERLIN2's fold calibration.
CREASE_PRESET = SKIN_PRESET.with_(name="petg-panels-crease", crease_k=PETG_CREASE_K)


@pytest.fixture(scope="module")
def crease_runs():
    return {n: predict_tube(catalogue.get(n), SETUP, n_axial=N_AXIAL, preset=CREASE_PRESET)
            for n in ("SN", "SP", "AN", "AP")}


def steady_mean(p, direction):
    f = p.force_N[p.direction == direction]
    return float(np.mean(f[len(f) // 2:]))


@pytest.mark.slow
def test_rod_carries_the_foams_friction(runs):
    for p in runs.values():
        assert p.opened, p.message
        np.testing.assert_allclose(p.force_N, -p.friction_N, atol=1e-6 * np.max(np.abs(p.force_N)))


@pytest.mark.slow
def test_gap_just_clears_the_caps(runs):
    p = runs["SN"]
    assert p.gap_mm == pytest.approx(cap_radius(p.km) + 0.5)
    assert cap_radius(p.km) == pytest.approx(25.0 / (2 * np.sin(np.pi / 8)))


@pytest.mark.slow
def test_symmetric_tubes_drag_alike_both_ways(runs):
    for n in ("SN", "SP"):
        p = runs[n]
        a = abs(steady_mean(p, -1)) / abs(steady_mean(p, 1))
        assert a == pytest.approx(1.0, abs=SYMMETRIC_TOL), (n, a)


@pytest.mark.slow
def test_auxetic_tube_presses_harder_and_drags_more(runs):
    # the paper's observation (Section 5.2): at the same gap, the auxetic tube bulges into the foam
    sn, sp = runs["SN"], runs["SP"]
    assert np.mean(sn.normal_N) > 1.2 * np.mean(sp.normal_N)
    assert abs(steady_mean(sn, 1)) > abs(steady_mean(sp, 1))
    assert abs(steady_mean(sn, -1)) > abs(steady_mean(sp, -1))


@pytest.mark.slow
def test_strip_and_tube_agree_on_the_sign_of_the_anisotropy(runs):
    strip = predict_strip([catalogue.get(n) for n in ("AN", "AP")],
                          StripSetup(drag=SETUP, n_axial=N_AXIAL))
    for i, n in enumerate(("AN", "AP")):
        p = runs[n]
        a_tube = abs(steady_mean(p, -1)) / abs(steady_mean(p, 1))
        assert np.sign(a_tube - 1.0) == np.sign(strip.anisotropy[i] - 1.0), (n, a_tube, strip.anisotropy[i])


@pytest.mark.slow
def test_prediction_is_reduced_like_a_measurement(runs, tmp_path, capsys):
    from kiriskin.cli import main

    p = runs["AP"]
    red = reduce_prediction(p, tmp_path / "AP")
    s = summary(p, red)
    assert main(["lab", "friction", str(tmp_path / "AP"), "--json", "-o", str(tmp_path / "lab")]) == 0
    lab = json.loads(capsys.readouterr().out)
    lab = lab[0] if isinstance(lab, list) else lab.get("sets", [lab])[0] if "sets" in lab else lab
    assert lab["up_mean_N"] == pytest.approx(s["up_mean_N"], rel=1e-12)
    assert lab["down_mean_N"] == pytest.approx(s["down_mean_N"], rel=1e-12)
    # the lab reduction's steady means agree with the trace's own second-half means
    assert s["up_mean_N"] == pytest.approx(steady_mean(p, 1), rel=0.05)


def test_predicted_traces_read_with_pandas_defaults_and_keep_their_metadata(runs, tmp_path, caplog):
    """``friction --csv`` wrote ``# foam = ...`` lines, so ``pandas.read_csv`` with defaults failed
    (issue 28 item 4; docs/files.md promises no ``#`` lines). The CSV is now header and rows; its
    metadata sit in a sidecar that the lab reader merges and a trial set passes over."""
    import logging

    import pandas as pd

    from kiriskin.lab.readers import read_trace, read_trial_set
    from kiriskin.friction.trace import BANNER, write_traces

    paths = write_traces(runs["AP"], tmp_path / "AP")
    for path in paths:
        assert not any(line.startswith("#") for line in path.read_text().splitlines())
        df = pd.read_csv(path)
        assert df.columns.tolist() == ["time_s", "displacement_mm", "force_N"]
        assert np.allclose(df["force_N"].to_numpy(), read_trace(path).force, atol=1e-6)
    t = read_trace(paths[0])
    assert t.metadata["notes"] == BANNER and t.metadata["specimen"] == "AP-predicted-1"
    assert t.metadata["foam"].startswith("Winkler E ")
    with caplog.at_level(logging.WARNING, logger="kiriskin"):
        ts = read_trial_set(tmp_path / "AP")
    assert ts.n == len(paths) and ts.skipped == () and "skipped" not in caplog.text


def test_a_drag_whose_foam_never_reaches_its_gap_is_a_clear_error(monkeypatch):
    """If the foam's approach stops before the drag starts, there is no trace to report: one
    AnalysisError naming the design and the solver's reason, not an index error."""
    import types

    import kiriskin.sim.contact as contact
    from kiriskin.errors import AnalysisError

    def approach_fails(model, bcs, steps, **kw):
        return types.SimpleNamespace(completed=False, message="Newton did not converge (stand-in)",
                                     step=np.zeros(2, np.int64))

    monkeypatch.setattr(contact, "run_steps", approach_fails)
    with pytest.raises(AnalysisError, match=r"AP.*approach.*stand-in"):
        predict_tube(catalogue.get("AP"), DragSetup(open_mm=1.0, stroke_mm=1.0), n_axial=2)


@pytest.mark.slow
def test_the_foams_compression_is_recorded_and_warned_past_its_linear_range(runs):
    """The drag records the foam's largest compression (the Winkler layer's deepest penetration) and
    warns past half its thickness, where a linear foam no longer describes it (issue 31)."""
    from kiriskin.friction.tube import FOAM_LINEAR_LIMIT

    t = SETUP.foam_thickness
    for name, p in runs.items():
        assert np.isfinite(p.compression_mm) and p.compression_mm > 0, name
        assert (p.compression_warning is None) == (p.compression_mm <= FOAM_LINEAR_LIMIT * t), name
        s = summary(p, reduce_prediction(p, None))
        assert s["foam_compression_mm"] == pytest.approx(p.compression_mm)
        assert s["warnings"] == ([p.compression_warning] if p.compression_warning else [])


def test_the_stroke_does_not_change_the_foam():
    """The rough foam is one object: its random profile (spectrum, and so its heights) is the same for
    every stroke (its period grew with the stroke, so AP's anisotropy moved with the stroke; issue 31),
    and a drag that would leave the foam strip is refused by name."""
    from kiriskin.friction.tube import FOAM_STRIP_MM, counter_surface, foam_profile
    from kiriskin.sim.contact import RoughPlane
    from kiriskin.sim.kirigami import build

    a, b = foam_profile(DragSetup(stroke_mm=10.0)), foam_profile(DragSetup(stroke_mm=30.0))
    ka, ca = a.spectrum()
    kb, cb = b.spectrum()
    assert np.array_equal(ka, kb) and np.array_equal(ca, cb)
    km = build(catalogue.get("AP"), "tube", 1, 4)
    x = km.model.nodes
    s10 = counter_surface(km, DragSetup(stroke_mm=10.0), x)[0]
    s30 = counter_surface(km, DragSetup(stroke_mm=30.0), x)[0]
    assert isinstance(s10, RoughPlane)
    pts = np.array([[0.0, 0.0, 0.0], [7.3, 1.0, 2.0], [-40.0, 3.0, 1.0]])
    np.testing.assert_array_equal(s10.height(pts), s30.height(pts))
    with pytest.raises(KiriskinError, match="stroke_mm must satisfy a drag that stays on the"):
        counter_surface(km, DragSetup(stroke_mm=FOAM_STRIP_MM), x)


def _sawtooth_prediction(drop: float):
    """A synthetic drag (no solve): the rod force rising along each 3 mm stroke and falling by ``drop``
    N at known places, 4 falls up and 3 down."""
    from kiriskin.friction.tube import TubePrediction

    n = 121
    up, dn = np.linspace(0, 3, n), np.linspace(3, 0, n)[1:]

    def saw(x, at):
        return 1.0 + 0.3 * x - drop * np.sum([x >= a for a in at], axis=0)

    f = np.r_[saw(up, (0.9, 1.5, 2.1, 2.7)), -saw(3 - dn, (0.9, 1.5, 2.1))]
    d = np.r_[up, dn]
    t = np.r_[0.0, np.cumsum(np.abs(np.diff(d)))]
    direction = np.r_[np.ones(n), -np.ones(n - 1)]
    return TubePrediction(catalogue.get("AP"), DragSetup(), 32.0, 20.0, True, t, d, f, np.ones(len(d)), direction,
                          np.zeros(len(d), int), {}, {}, friction_N=-f)


def test_a_predicted_traces_peaks_are_the_simulators_slip_events():
    """A prediction has no noise: its reduction counts a peak for every fall of at least the simulator's
    slip-event drop (1 % of the largest force), so peaks and slip events agree; the lab's default (2 % of
    the mean force, or ten times the noise) misses falls between the two (issue 31: 0 peaks for every
    design)."""
    from kiriskin.friction.trace import reduce_prediction, write_traces
    from kiriskin.lab.friction import analyse_friction
    from kiriskin.lab.readers import read_trace
    from kiriskin.sim.contact.driver import slip_events

    pred = _sawtooth_prediction(0.03)  # falls of 0.0225 N: above 1 % of the largest force, below 2 % of the mean
    red = reduce_prediction(pred).to_dict()
    f = pred.force_N
    reversal = int(np.flatnonzero(pred.direction < 0)[0])  # the elastic unloading there is no slip
    falls = set((np.flatnonzero(np.diff(np.abs(f)) < -0.01) + 1).tolist()) - {reversal}
    sliding = [np.array([0]) if i in falls else np.zeros(0, np.int64) for i in range(len(f))]
    events = slip_events(pred.time_s, np.abs(f)[:, None], sliding)
    assert len(events) == 7 and (red["peaks_up"], red["peaks_down"]) == (4.0, 3.0)
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        lab = analyse_friction([read_trace(p) for p in write_traces(pred, Path(tmp))]).to_dict()
    assert (lab["peaks_up"], lab["peaks_down"]) == (0.0, 0.0)  # the measurement's threshold sees none


@pytest.mark.slow
def test_a_drag_sampled_at_its_increment_reduces_as_the_drag(runs):
    """``sample_mm`` equal to the drag's increment records the drag's own rows (tests/test_friction_sampling.py
    for a coarser logger)."""
    import dataclasses

    pred = runs["AP"]
    every = reduce_prediction(pred).to_dict()
    sampled = reduce_prediction(dataclasses.replace(pred, setup=pred.setup.with_(sample_mm=1 / pred.setup.per_mm)))
    sampled = sampled.to_dict()
    for key in ("up_mean_N", "down_mean_N", "anisotropy", "peaks_up", "peaks_down"):
        assert sampled[key] == pytest.approx(every[key], rel=1e-6), key


def test_a_drag_that_stopped_before_its_down_stroke_says_so_when_it_cannot_be_reduced():
    """The 5 x 4 AP drag at 128 increments per mm stopped a few increments into its down stroke; the CLI
    said only that the trace had no down stroke."""
    import dataclasses

    from kiriskin.errors import AnalysisError

    pred = _sawtooth_prediction(0.03)
    keep = np.flatnonzero(pred.direction > 0)[-1] + 3  # three increments past the reversal
    cut = {k: getattr(pred, k)[:keep] for k in ("time_s", "displacement_mm", "force_N", "normal_N", "direction",
                                                 "cycle", "friction_N")}
    stopped = dataclasses.replace(pred, message="stopped in step 2: dynamic crossing did not settle", **cut)
    with pytest.raises(AnalysisError, match=r"AP stopped after 123 drag increments \(stopped in step 2: dynamic "
                                            r"crossing did not settle\), so its trace cannot be reduced: .*no down"):
        reduce_prediction(stopped)
    with pytest.raises(AnalysisError, match="no down") as e:
        reduce_prediction(dataclasses.replace(stopped, message=""))
    assert "stopped after" not in str(e.value)


@pytest.fixture(scope="module")
def frictionless_rough():
    """The 3 × 4 AP on the default rough foam without friction, at 4 and 8 increments per mm."""
    base = SETUP.with_(roughness_rms=0.15, mu=0.0, mu_kinetic=0.0)
    return {k: predict_tube(catalogue.get("AP"), base.with_(increments_per_mm=k), n_axial=N_AXIAL) for k in (4.0, 8.0)}


@pytest.mark.slow
def test_the_rod_balances_the_foams_whole_force_on_a_rough_foam(frictionless_rough):
    # friction plus the x part of the normal force on the foam's slopes: with µ = 0 the friction is nil
    # and the rod still carries the slopes' share
    for p in frictionless_rough.values():
        assert p.message == ""
        scale = np.max(np.abs(p.force_N))
        np.testing.assert_allclose(p.force_N, -p.surface_x_N, atol=1e-6 * scale)
        assert np.max(np.abs(p.friction_N)) < 1e-9 * scale < np.max(np.abs(p.force_N + p.friction_N))


@pytest.mark.slow
def test_without_friction_the_drag_dissipates_only_what_snaps_release(frictionless_rough):
    """The energy account of a frictionless drag: the foam's work is the stored energy's change plus what
    the snaps released; over the up-and-down cycle the skin returns to its stored energy, so the rod's
    net work is what the snaps released, and it is positive (nothing else can dissipate). A stroke's
    own mean force need not resist it: a stroke may give back energy stored before it (measured on the
    facet points: up −0.005 N, down −0.015 N, against 0.5 N with friction). The energy the increments
    create (their discretisation error) shrinks with the increment."""
    fine, coarse = frictionless_rough[8.0], frictionless_rough[4.0]
    for p in (fine, coarse):
        assert p.energy.friction[-1] == 0.0
        e = p.energy
        assert abs(e.stored[-1] - e.stored[0]) < ENERGY_CREATED_TOL * e.work[-1]  # back where it started
        travel = np.abs(np.diff(np.r_[0.0, p.displacement_mm]))
        work = float(np.sum(p.force_N * travel * np.where(p.direction == 1, 1.0, -1.0)))
        # the rod's work at the increments' ends (rectangles) against the foam's work (trapezoids): they
        # differ by at most half the force's change times the travel, summed over the increments (the
        # rod balances the foam's force: test above)
        bound = 0.5 * float(np.sum(np.abs(np.diff(np.r_[0.0, p.force_N])) * travel))
        assert abs(work - e.work[-1]) <= bound * (1 + 1e-6) + 1e-9
        assert e.released[-1] > 0
    assert fine.energy.created < 0.5 * coarse.energy.created
    assert fine.energy.created < ENERGY_CREATED_TOL


#: Energy created by the frictionless 3 × 4 AP drag at 8 increments per mm, as a fraction of the work
#: (measured 0.015 on the default rough foam; 0.050 at 4 per mm, 0.17 at 2).
ENERGY_CREATED_TOL = 0.02


def test_a_flat_frictionless_drag_does_no_work():
    p = predict_tube(catalogue.get("AP"), SETUP.with_(mu=0.0, mu_kinetic=0.0, stroke_mm=1.0), n_axial=2)
    assert np.max(np.abs(p.force_N)) < 1e-9
    assert abs(p.energy.released[-1]) < 1e-9 and p.energy.created < 1e-9


def _findings_block(text: str, key: str = "findings") -> str:
    begin, end = f"<!-- {key}:begin -->\n", f"<!-- {key}:end -->"
    return text[text.index(begin) + len(begin):text.index(end)]


@pytest.mark.slow
def test_the_docs_findings_table_is_the_codes(runs):
    """docs/friction.md's table of the paper's findings is what kiriskin.friction.findings gives on the
    strip and on this module's four coarse tubes (regenerate: scripts/findings_table.py)."""
    from pathlib import Path

    from kiriskin.friction.findings import docs_table

    strip = predict_strip([catalogue.get(n) for n in ("SN", "SP", "AN", "AP")])
    table = docs_table(strip, runs, SETUP, N_AXIAL)
    doc = (Path(__file__).resolve().parents[1] / "docs" / "friction.md").read_text(encoding="utf-8")
    assert _findings_block(doc) == table
    from kiriskin.friction.findings import tubes_table

    _assert_same_table(_findings_block(doc, "coarse-tubes"), tubes_table(runs), ROUNDOFF_POPS)


#: Pop-down counts of the coarse tubes that round-off decides, with the counts seen: in the AN tube one
#: type-1 hinge (instance 7) ends 0.39 mm (5 % of its length) below its base with OpenBLAS's Haswell
#: kernels (an AMD EPYC's default) and stays up with its Prescott kernels (``OPENBLAS_CORETYPE``), every
#: other cell of the table equal to its rounding (measured 2026-12-25). docs/friction.md says so.
ROUNDOFF_POPS = {"AN": (0, 1)}


def _assert_same_table(doc: str, code: str, roundoff_pops: dict) -> None:
    """The two Markdown tables cell by cell; a design's "pops down" cell of ``roundoff_pops`` may be any
    of its counts, in both."""
    rows_doc, rows_code = ([[c.strip() for c in line.strip("|").split("|")] for line in t.strip().splitlines()]
                           for t in (doc, code))
    assert rows_doc[0] == rows_code[0] and len(rows_doc) == len(rows_code)
    col = rows_doc[0].index("pops down")
    for a, b in zip(rows_doc[2:], rows_code[2:]):
        if a[0] in roundoff_pops:
            allowed = {str(n) for n in roundoff_pops[a[0]]}
            assert a[col] in allowed and b[col] in allowed, (a, b)
            a, b = a[:col] + a[col + 1:], b[:col] + b[col + 1:]
        assert a == b


@pytest.mark.slow
def test_the_docs_contact_point_refinement_is_the_codes(runs):
    """docs/friction.md's refinement study of the contact points is the strips' and this module's coarse
    AP tube's at every subdivision count (regenerate: scripts/findings_table.py); the default's tube
    is the ``runs`` fixture's."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "scripts"))
    from findings_table import refinement

    doc = (root / "docs" / "friction.md").read_text(encoding="utf-8")
    assert _findings_block(doc, "contact-points") == refinement()


@pytest.mark.slow
def test_the_mirror_image_of_a_tube_drag_is_the_mirrored_design_dragged_the_other_way_first():
    """The mirror law for the tube: the mirrored design's tube is the reflection x -> -x of the design's, so
    on a flat foam the mirrored design dragged down first is the design dragged up first, reflected —
    increment by increment, forces and travel negated (the reciprocal anisotropy follows)."""
    ap = catalogue.get("AP")
    a = predict_tube(ap, SETUP, n_axial=N_AXIAL)
    b = predict_tube(ap.mirrored(), SETUP.with_(first="down"), n_axial=N_AXIAL)
    assert a.message == b.message == ""
    assert len(a.force_N) == len(b.force_N)
    scale = np.max(np.abs(a.force_N))
    np.testing.assert_allclose(b.force_N, -a.force_N, atol=MIRROR_FORCE_TOL * scale)
    np.testing.assert_allclose(b.displacement_mm, -a.displacement_mm, atol=1e-12)
    np.testing.assert_allclose(b.normal_N, a.normal_N, atol=MIRROR_FORCE_TOL * np.max(np.abs(a.normal_N)))
    assert b.direction.tolist() == (-a.direction).tolist()
    for way, other in (("up", "down"), ("down", "up")):
        assert len(a.slip_events[way]) == len(b.slip_events[other])


#: Force agreement of mirrored drags, relative to the largest force (Newton's tolerance on two mirrored paths).
MIRROR_FORCE_TOL = 1e-5


def test_the_drag_takes_the_friction_law_it_is_given_and_reports_its_progress():
    """``kinetic_persists`` (the default) reaches the drag's contact: on the 2 x 4 AP's 1 mm strokes with
    node contact the two laws differ (on the facet points at 8 increments per mm every increment carries
    every point past its stick range, and the two laws agree). The progress is by increments done:
    it never falls and reaches 1 at the end only."""
    s = SETUP.with_(stroke_mm=1.0, subdivisions=1)
    assert s.kinetic_persists is True
    seen = []
    kin = predict_tube(catalogue.get("AP"), s, n_axial=2, progress=seen.append)
    rest = predict_tube(catalogue.get("AP"), s.with_(kinetic_persists=False), n_axial=2)
    assert rest.message == kin.message == ""
    assert not np.allclose(rest.force_N, kin.force_N, rtol=1e-3)
    assert np.all(np.diff(seen) >= 0) and seen[-1] == 1.0
    assert max(seen[:-1]) < 1.0
    with pytest.raises(ValueError, match="kinetic_persists"):
        DragSetup(kinetic_persists="yes")


@pytest.mark.slow
def test_the_drag_figure_says_what_its_colours_are_and_clips_no_title(runs):
    """Issue 28 item 13: the tube figure's bar title was clipped at the right edge, and its tips were
    coloured by hinge type without a legend."""
    import matplotlib.pyplot as plt

    from kiriskin.friction.plots import prediction_figure

    fig = prediction_figure(runs["AP"])
    fig.canvas.draw()
    box = fig.bbox
    r = fig.canvas.get_renderer()
    for ax in fig.axes:
        t = ax.title.get_window_extent(r)
        assert box.x0 - 1 <= t.x0 and t.x1 <= box.x1 + 1, ax.title.get_text()
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert {f"tip of type {k}" for k in (1, 2, 3, 4)} <= set(labels)
    plt.close(fig)
    # a drag that stopped says so in its title (the demo's figure once showed a drag stopped a third of
    # the way down as if it were whole)
    from dataclasses import replace

    stopped = replace(runs["AP"], message="stopped in step 2, after 71 increments: dynamic crossing did not "
                                          "settle in 200.0 periods")
    fig = prediction_figure(stopped)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    title = fig.axes[0].title
    assert "stopped in step 2" in title.get_text()
    t = title.get_window_extent(r)
    assert fig.bbox.x0 - 1 <= t.x0 and t.x1 <= fig.bbox.x1 + 1 and t.y1 <= fig.bbox.y1 + 1
    plt.close(fig)


@pytest.mark.slow
def test_the_crease_law_keeps_the_symmetric_tubes_symmetric_and_the_rod_balanced(crease_runs):
    for n, p in crease_runs.items():
        assert p.opened and not p.message, (n, p.message)
        np.testing.assert_allclose(p.force_N, -p.friction_N, atol=1e-6 * np.max(np.abs(p.force_N)))
    for n in ("SN", "SP"):
        p = crease_runs[n]
        assert abs(steady_mean(p, -1)) / abs(steady_mean(p, 1)) == pytest.approx(1.0, abs=SYMMETRIC_TOL), n


@pytest.mark.slow
def test_the_docs_crease_table_is_the_codes(runs, crease_runs):
    """docs/friction.md's table of the predictions with MERLIN2's folds and with the crease law (regenerate
    with scripts/findings_table.py)."""
    from pathlib import Path

    from kiriskin.friction.findings import crease_table

    names = ("SN", "SP", "AN", "AP")
    strips = {"MERLIN2 folds": predict_strip([catalogue.get(n) for n in names]),
              "crease law": predict_strip([catalogue.get(n) for n in names], preset=CREASE_PRESET)}
    doc = (Path(__file__).resolve().parents[1] / "docs" / "friction.md").read_text(encoding="utf-8")
    assert _findings_block(doc, "crease") == crease_table(strips, {"MERLIN2 folds": runs, "crease law": crease_runs})
