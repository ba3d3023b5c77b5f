"""The jaggedness measure (force drops above a threshold per mm) and the paper's tube set."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kiriskin.errors import AnalysisError
from kiriskin.sim.jaggedness import DROP_THRESHOLD, force_drops
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube


def _sawtooth(n_teeth: int, fall: float, samples_per_tooth: int, length: float = 10.0, slope: float = 1.0):
    """A rising force with ``n_teeth`` drops, each falling by ``fall`` of the force at its peak over a few
    samples: the exact number of drops is known (the independent route)."""
    d = np.linspace(0.0, length, n_teeth * samples_per_tooth + 1)
    trend = 1.0 + slope * d  # N, rises
    phase = (d / length * n_teeth) % 1.0
    # within a tooth: rises for 80 % of it, falls linearly by `fall` (relative) over the last 20 %
    shape = np.where(phase < 0.8, 1.0, 1.0 - fall * (phase - 0.8) / 0.2)
    return d, trend * shape


@pytest.mark.parametrize("samples", [10, 25, 100])
def test_sawtooth_drops_are_counted_once_at_any_sampling(samples):
    d, f = _sawtooth(7, 0.3, samples)
    j = force_drops(d, f)
    # the last tooth's fall ends with the curve: it counts too
    assert j.count == 7
    assert j.per_mm == pytest.approx(7 / 10.0)
    # a coarse sampling sees only part of each fall (the trough between two samples), never more
    assert np.all(j.relative > 0.05) and np.all(j.relative <= 0.3 + 1e-12)


def test_monotone_curves_and_small_wiggles_have_no_drops():
    d = np.linspace(0, 20, 400)
    assert force_drops(d, np.exp(0.2 * d)).count == 0
    wiggly = (1 + d) * (1 + 0.4 * DROP_THRESHOLD * np.sin(7 * d))  # falls of < the threshold
    assert force_drops(d, wiggly).count == 0
    # the same wiggles 5 times larger are drops
    assert force_drops(d, (1 + d) * (1 + 2.0 * DROP_THRESHOLD * np.sin(7 * d))).count > 0


def test_threshold_and_floor_select_the_major_drops():
    d, f = _sawtooth(5, 0.15, 20, slope=0.0)  # falls of 15 % (sampled: 11 %) on a flat trend
    assert force_drops(d, f, threshold=0.02).count == 5
    assert force_drops(d, f, threshold=0.3).count == 0
    assert force_drops(d, f, threshold=0.02, floor=100.0).count == 0


@pytest.mark.parametrize("kw", [dict(threshold=0.0), dict(threshold=1.0), dict(threshold=float("nan")),
                                dict(floor=-1.0)])
def test_bad_options_are_refused(kw):
    with pytest.raises(AnalysisError, match=next(iter(kw))):
        force_drops([0, 1], [0, 1], **kw)


def test_lengths_must_agree():
    with pytest.raises(AnalysisError, match="force"):
        force_drops([0, 1, 2], [0, 1])


def test_paper_tube_set_with_panels_is_smooth_and_resumes(tmp_path):
    """Two tubes with panels (smooth: no drops), their files, the table and the figure; run again,
    the files are reused (no tube is run), and a tube with only a partial CSV is run."""
    from kiriskin.sim.paper import run_paper_tubes, tube_name

    kw = dict(designs=("SN", "AP"), panels=(True,), tube=Tube(2, 4), displacement=1.0, n_increments=4)
    seen = []
    files = run_paper_tubes(tmp_path, on_tube=lambda r, reused: seen.append((r.name, reused)), **kw)
    assert seen == [(tube_name("SN", True), False), (tube_name("AP", True), False)]
    assert all(f.exists() for f in files)
    table = json.loads((tmp_path / "paper_tubes.json").read_text())
    rows = {r["tube"]: r for r in table["tubes"]}
    assert set(rows) == {"tube_SN_panels", "tube_AP_panels"}
    for r in rows.values():
        assert r["drops"] == 0 and r["reached_mm"] > 0
    assert table["claim"]["non_auxetic_more_jagged"] is None  # no thin tube in this set
    csv_before = (tmp_path / "tube_SN_panels.csv").read_bytes()
    seen.clear()
    (tmp_path / "tube_AP_panels.json").unlink()  # as if that run had been interrupted
    run_paper_tubes(tmp_path, on_tube=lambda r, reused: seen.append((r.name, reused)), **kw)
    assert seen == [(tube_name("SN", True), True), (tube_name("AP", True), False)]
    assert (tmp_path / "tube_SN_panels.csv").read_bytes() == csv_before
    assert (tmp_path / "paper_tubes_fig8.png").stat().st_size > 10_000


def test_paper_thin_tube_runs_with_the_definite_descent(tmp_path):
    """A thin tube of the set is run with the faster stepping (``THIN_JUMP`` after ``THIN_SNAP_AFTER``
    cuts), and its JSON says so; a tube with panels keeps ``run_tube``'s own (no such keys)."""
    from kiriskin.sim.paper import THIN_JUMP, THIN_SNAP_AFTER, run_paper_tubes

    run_paper_tubes(tmp_path, designs=("SN",), panels=(True, False), tube=Tube(1, 4), displacement=0.05,
                    n_increments=2)
    thin = json.loads((tmp_path / "tube_SN_no_panels.json").read_text())
    assert (thin["jump"], thin["snap_after"]) == (THIN_JUMP, THIN_SNAP_AFTER) == ("relax-definite", 2)
    assert thin["preset"] == "petg-no-panels" and thin["reached_mm"] == pytest.approx(0.05)
    stiff = json.loads((tmp_path / "tube_SN_panels.json").read_text())
    assert "jump" not in stiff and "snap_after" not in stiff


def test_paper_thin_tubes_refined_at_twice_the_increments(tmp_path):
    """``refine``: the thin tubes again at twice the increments into ``refined/`` (the tubes with
    panels not), their rows in the table's JSON and CSV, the claim read at both sizes; run again,
    every file is reused."""
    import csv

    from kiriskin.sim.paper import REFINED_DIR, run_paper_tubes

    kw = dict(designs=("SN", "SP"), panels=(True, False), tube=Tube(1, 4), displacement=0.05, n_increments=2,
              refine=True)
    seen = []
    run_paper_tubes(tmp_path, on_tube=lambda r, reused: seen.append((r.name, r.meta["n_increments"], reused)), **kw)
    assert seen == [("tube_SN_panels", 2, False), ("tube_SN_no_panels", 2, False), ("tube_SP_panels", 2, False),
                    ("tube_SP_no_panels", 2, False), ("tube_SN_no_panels", 4, False), ("tube_SP_no_panels", 4, False)]
    assert sorted(p.name for p in (tmp_path / REFINED_DIR).glob("*.json")) == ["tube_SN_no_panels.json",
                                                                              "tube_SP_no_panels.json"]
    table = json.loads((tmp_path / "paper_tubes.json").read_text())
    assert [(r["tube"], r["n_increments"]) for r in table["refined"]] == [("tube_SN_no_panels", 4),
                                                                         ("tube_SP_no_panels", 4)]
    assert {r["n_increments"] for r in table["tubes"]} == {2}
    c = table["claim"]
    assert c["refined_non_auxetic_more_jagged"] is not None and c["robust_to_increment_size"] is not None
    with open(tmp_path / "paper_tubes.csv", newline="") as f:
        assert [r["n_increments"] for r in csv.DictReader(f)] == ["2"] * 4 + ["4"] * 2
    seen.clear()
    run_paper_tubes(tmp_path, on_tube=lambda r, reused: seen.append(reused), **kw)
    assert seen == [True] * 6
    run_paper_tubes(tmp_path, on_tube=lambda r, reused: seen.append((r.name, reused)),
                    **{**kw, "designs": ("SN",), "panels": (False,), "n_increments": 4, "refine": False})
    assert seen[-1] == ("tube_SN_no_panels", False)  # files of 2 increments are not those of 4: run again


def test_claim_at_two_increment_sizes():
    """The claim's increment-size criterion against hand-counted cases: robust only when both sizes give
    the same ordering and both gaps exceed the larger change of a group's mean."""
    from kiriskin.sim.paper import claim

    def rows(na, au):
        return [dict(panels=False, auxetic=False, drops_per_mm=na), dict(panels=False, auxetic=True, drops_per_mm=au),
                dict(panels=True, auxetic=False, drops_per_mm=9.0)]  # a tube with panels is not counted

    c = claim(rows(0.8, 0.5), rows(0.7, 0.55))  # change 0.1, gaps 0.3 and 0.15
    assert c["increment_change_drops_per_mm"] == pytest.approx(0.1) and c["robust_to_increment_size"] is True
    c = claim(rows(0.8, 0.5), rows(0.6, 0.55))  # change 0.2, smaller gap 0.05: same sign, not robust
    assert c["refined_non_auxetic_more_jagged"] is True and c["robust_to_increment_size"] is False
    c = claim(rows(0.8, 0.5), rows(0.5, 0.6))  # the ordering flips
    assert c["refined_non_auxetic_more_jagged"] is False and c["robust_to_increment_size"] is False
    c = claim(rows(0.8, 0.5), rows(0.7, 0.55)[:1])  # no auxetic tube refined
    assert c["robust_to_increment_size"] is None and c["increment_change_drops_per_mm"] is None
    assert "robust_to_increment_size" not in claim(rows(0.8, 0.5))


def test_auxetic_designs_are_sn_and_an_as_the_paper_says():
    """The table's ``auxetic`` column: the paper (Section 5.2) calls the tubes of its Fig. 9(a), (c),
    SN and AN, auxetic; independently, their closed-form εy along the mechanism has εx's sign."""
    from kiriskin import catalogue
    from kiriskin.configuration import configure
    from kiriskin.sim.paper import is_auxetic

    assert [n for n in ("SN", "SP", "AN", "AP") if is_auxetic(n)] == ["SN", "AN"]
    for n in ("SN", "SP", "AN", "AP"):
        d = catalogue.get(n)
        ex, ey = configure(d, 0.3 * min(d.lam)).strains[:2]
        assert (ex * ey > 0) is is_auxetic(d), (n, ex, ey)


def test_paper_tubes_cli_refuses_a_design(capsys):
    from kiriskin.cli import main

    assert main(["simulate", "SN", "--paper-tubes"]) != 0
    assert "--paper-tubes" in capsys.readouterr().err


def test_paper_tubes_cli_runs_to_two_centimetres_by_default(tmp_path, monkeypatch, capsys):
    """``make paper``'s command (no ``--displacement``) asks for the paper's 2 cm; a given one is passed on.
    ``run_paper_tubes`` is replaced by a recorder (the real runs take hours; the set is tested above)."""
    import inspect

    import kiriskin.sim.paper as paper
    from kiriskin.cli import main

    assert inspect.signature(paper.run_paper_tubes).parameters["displacement"].default == 20.0
    calls = []

    def fake(out, **kw):
        calls.append(kw)
        f = tmp_path / "paper_tubes.json"
        f.write_text(json.dumps({"tubes": []}))
        return [f]

    monkeypatch.setattr(paper, "run_paper_tubes", fake)
    assert main(["simulate", "--paper-tubes", "--out", str(tmp_path)]) == 0
    assert main(["simulate", "--paper-tubes", "--out", str(tmp_path), "--displacement", "3"]) == 0
    assert main(["simulate", "--paper-tubes", "--out", str(tmp_path), "--refine"]) == 0
    assert "displacement" not in calls[0]
    assert calls[1]["displacement"] == 3.0
    assert (calls[0]["refine"], calls[2]["refine"]) == (False, True)
    assert calls[0]["designs"] == paper.PAPER_DESIGNS and calls[0]["tube"].n_axial == 5


@pytest.mark.slow
def test_thin_tubes_are_jagged_and_tubes_with_panels_smooth():
    """Paper Section 5.1 and Fig. 8: the tubes without panels (thin circular skins) have force drops,
    the same tube with panels none. 2 × 4 tubes to 1 mm in 10 increments (the 5 × 4 ones take far
    longer: the benchmark and ``make paper`` run those). Measured on the seam-corrected mesh: SN 3 drops
    at 10 and at 20 increments, SP 4 at both (on the earlier, wrong seam mesh SN had 5 and 8)."""
    from kiriskin import catalogue
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.calibration import PETG_NO_PANELS

    kw = dict(displacement=1.0, stepping=Stepping(increments=10))
    # SN (thin jagged, with panels smooth) is read off the same way in
    # test_sim_kirigami.py::test_tube_without_panels_buckles_locally_with_a_jagged_force_curve;
    # here the non-auxetic thin tube SP (one run saves the suite's time)
    o = run_tube(catalogue.get("SP"), Tube(2, 4), preset=PETG_NO_PANELS, **kw).obs
    assert force_drops(o.displacement, o.force).count > 0
    smooth = run_tube(catalogue.get("SP"), Tube(n_axial=2, n_circ=4), stepping=Stepping(increments=4), displacement=1.0).obs
    assert force_drops(smooth.displacement, smooth.force).count == 0


def test_demo_jaggedness_table(tmp_path):
    from types import SimpleNamespace

    from kiriskin.sim.report import write_jaggedness

    d, f = _sawtooth(3, 0.3, 20)
    fake = SimpleNamespace(obs=SimpleNamespace(displacement=d, force=f, jumps=np.array([5, 9])))
    path = write_jaggedness(tmp_path / "j.csv", {"saw": fake})
    lines = path.read_text().splitlines()
    assert lines[0].startswith("tube,reached_mm,drops")
    assert lines[1].split(",")[:3] == ["saw", "10", "3"]
