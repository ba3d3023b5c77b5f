"""The reduced crawl (kiriskin.locomotion): the closed form, symmetry, quadratures, the strip table, the CLI."""

from __future__ import annotations

import csv
import json
import time

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from kiriskin import catalogue, kinematics
from kiriskin.cli import main
from kiriskin.errors import AnalysisError, KiriskinError
from kiriskin.locomotion import crawl as C
from kiriskin.locomotion import table as T

#: The issue's bound on the closed form of a uniformly extending body.
CLOSED_FORM_RTOL = 0.01
#: The numerical crawl (50 sections, 32 increments per half-cycle) against a quadrature of the same
#: continuous problem: the midpoint rule of the increments and the sections' piecewise-constant strain.
QUADRATURE_RTOL = 2e-3
#: The quantile route samples ``D`` at 200 001 points (measured agreement: 6e-9).
QUANTILE_RTOL = 1e-6
#: Round-off of a crawl whose friction is the same both ways (relative to the stroke).
ROUND_OFF = 1e-10
#: The strip's coefficient µ = |F|/N is µk to its Newton tolerance (1e-6 in force).
STRIP_MU_RTOL = 1e-5

AP = catalogue.get("AP")


class FunctionTable:
    """A friction table that is no library class: the protocol is all the crawl needs."""

    medium = "test"
    assumptions = ("a test law",)

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, theta):
        return self.fn(np.asarray(theta, float))


@pytest.mark.parametrize("fp, fm", [(1e-3, 3e-3), (2e-3, 1e-3), (1e-3, 0.0), (0.5, 0.7)])
def test_uniform_extension_with_constant_friction_is_the_closed_form(fp, fm):
    r = C.crawl(AP, T.ConstantFriction(fp, fm), stroke_mm=15.0, cycles=3)
    ref = C.closed_form(fp, fm, 15.0)
    assert r.stroke_mm == pytest.approx(15.0, rel=1e-12)
    assert r.displacement_per_cycle_mm == pytest.approx(ref["displacement_per_cycle_mm"], rel=CLOSED_FORM_RTOL)
    assert r.anchor_fraction_extend == pytest.approx(ref["anchor_fraction_extend"], rel=CLOSED_FORM_RTOL)
    assert r.anchor_fraction_contract == pytest.approx(ref["anchor_fraction_contract"], rel=CLOSED_FORM_RTOL)
    assert r.efficiency == pytest.approx((fm - fp) / (fm + fp), rel=CLOSED_FORM_RTOL)
    assert r.direction == ("+x" if fm > fp else "-x")
    # every section has moved by the same amount after whole cycles (the body is back at rest length)
    net = r.x_mm[-1] - r.x_mm[0]
    assert np.ptp(net) <= 1e-9 * r.stroke_mm
    assert r.speed_mm_s == pytest.approx(r.displacement_per_cycle_mm * C.FREQUENCY_HZ)


def test_the_rear_cap_moves_back_by_the_anchor_share_of_the_stroke_in_extension():
    r = C.crawl(AP, T.ConstantFriction(1e-3, 3e-3), stroke_mm=12.0, cycles=1, increments=8)
    mid = 8  # the end of the extension
    assert r.x_mm[mid, 0] - r.x_mm[0, 0] == pytest.approx(-12.0 * 0.25, rel=1e-9)
    assert r.x_mm[mid, -1] - r.x_mm[0, -1] == pytest.approx(12.0 * 0.75, rel=1e-9)
    assert r.time_s[mid] == pytest.approx(0.5)


@pytest.mark.parametrize("table", [T.ConstantFriction(2e-3, 2e-3),
                                   FunctionTable(lambda th: (1e-3 + 0.01 * th, 1e-3 + 0.01 * th))],
                         ids=["constant", "opening-dependent"])
def test_isotropic_friction_gives_no_net_motion(table):
    r = C.crawl(AP, table, stroke_mm=20.0)
    assert abs(r.displacement_per_cycle_mm) <= ROUND_OFF * r.stroke_mm
    assert r.direction is None
    assert r.anchor_fraction_extend == pytest.approx(0.5, abs=1e-9)


def _law(th):
    return 1e-3 * (1 + 4 * th), 1e-3 * (2 - 3 * th)


@pytest.mark.parametrize("table", [T.ConstantFriction(1e-3, 4e-3), FunctionTable(_law)], ids=["constant", "law"])
def test_swapping_forward_and_backward_friction_reverses_the_crawl(table):
    swapped = FunctionTable(lambda th: table(th)[::-1])
    a = C.crawl(AP, table, stroke_mm=25.0, cycles=2)
    b = C.crawl(AP, swapped, stroke_mm=25.0, cycles=2)
    assert abs(a.displacement_per_cycle_mm) > 0.01 * a.stroke_mm  # the check can fail
    assert b.displacement_per_cycle_mm == pytest.approx(-a.displacement_per_cycle_mm, rel=1e-9)
    assert {a.direction, b.direction} == {"+x", "-x"}
    assert b.anchor_fraction_extend == pytest.approx(1 - a.anchor_fraction_extend, rel=1e-9)


def test_opening_dependent_friction_against_a_quadrature():
    # uniform strain, friction changing with the opening: Δ = ∫ (f- - f+)/(f+ + f-) dδ over the stroke
    stroke = 30.0
    L = T.tube_length_mm(AP)
    r = C.crawl(AP, FunctionTable(_law), stroke_mm=stroke, cycles=2)

    def rate(u):
        fp, fm = _law(T.theta_of_strain(AP, u * stroke / L))
        return (fm - fp) / (fp + fm)

    ref = stroke * quad(rate, 0.0, 1.0, epsabs=0, epsrel=1e-10)[0]
    assert abs(ref) > 0.05 * stroke  # a real crawl, not a cancellation
    assert r.displacement_per_cycle_mm == pytest.approx(ref, rel=QUADRATURE_RTOL)


def test_non_uniform_strain_and_strain_dependent_friction_against_a_quadrature():
    # ε(X, u) = u ε0 g(X), g = 1 + b (X/L - 1/2); f±(ε) linear in ε: the anchors from ∫ f± by quad,
    # the rear cap's rate -∂D/∂u at the anchor, D(X, u) = u ε0 ∫ g
    L, e0, b = 200.0, 0.06, 0.8
    fp = lambda e: 1.0 + 30.0 * e  # noqa: E731
    fm = lambda e: 2.0 - 10.0 * e  # noqa: E731
    g = lambda X: 1.0 + b * (X / L - 0.5)  # noqa: E731
    dD = lambda X: e0 * (X + b * (X * X / (2 * L) - X / 2))  # noqa: E731

    def anchor(u, ahead, behind):  # ∫_s^L ahead = ∫_0^s behind
        def bal(s):
            return (quad(lambda X: ahead(u * e0 * g(X)), s, L)[0] - quad(lambda X: behind(u * e0 * g(X)), 0, s)[0])
        return brentq(bal, 0.0, L, xtol=1e-12)

    ref = quad(lambda u: dD(anchor(u, fm, fp)) - dD(anchor(u, fp, fm)), 0.0, 1.0, epsrel=1e-9)[0]
    r = C.crawl_body(L, lambda u, X: u * e0 * g(X), lambda e: (fp(e), fm(e)), sections=50, cycles=2)
    assert r.stroke_mm == pytest.approx(e0 * L, rel=1e-9)
    assert abs(ref) > 0.02 * r.stroke_mm  # the laws cross: forward at small strain, backward later
    assert r.displacement_per_cycle_mm == pytest.approx(ref, rel=QUADRATURE_RTOL)
    # a fine discretisation converges to the same quadrature
    fine = C.crawl_body(L, lambda u, X: u * e0 * g(X), lambda e: (fp(e), fm(e)), sections=400, increments=128,
                        cycles=1)
    assert abs(fine.displacement_per_cycle_mm - ref) < abs(r.displacement_per_cycle_mm - ref) + 1e-9 * L


def test_a_part_that_does_not_stretch_anchors_the_skin_where_it_holds():
    # only the front half stretches: with f+ <= f- the unstretched rear half holds by static friction
    L = 100.0
    r = C.crawl_body(L, lambda u, X: np.where(X > L / 2, 0.05 * u, 0.0),
                     lambda e: (np.ones_like(e), 2 * np.ones_like(e)), sections=20, increments=4, cycles=1)
    ext = 4
    assert abs(r.x_mm[ext, 0] - r.x_mm[0, 0]) <= 1e-9 * L
    assert r.x_mm[ext, -1] - r.x_mm[0, -1] == pytest.approx(0.05 * L / 2, rel=1e-9)
    # and the section fractions and balance at the found shift
    D = np.concatenate([[0.0], np.cumsum(np.where(np.arange(20) >= 10, 1.0, 0.0))])
    dX = np.full(20, 5.0)
    c = C.anchor_shift(D, dX, np.ones(20), 2 * np.ones(20))
    assert abs(c) <= 1e-9


def test_the_tube_strain_against_a_quantile_route():
    """The strain of the AN tube run (about a second): stretches add up to the stroke, and with constant
    friction the crawl matches an independent route. With constant friction the balance fixes the
    length moving backward at ``q L``, ``q = f+/(f+ + f-)``, whatever the shape of ``D`` (some ring gaps
    of the tube narrow while it extends), so the rear cap's shift in an increment is minus the
    q-quantile of ``D`` over the skin; 20 sections put a node on every knot of the run's rings."""
    from kiriskin.locomotion.strain import tube_strain

    an, stroke, fp, fm = catalogue.get("AN"), 10.0, 1e-3, 3e-3
    start = time.perf_counter()
    ts = tube_strain(an, stroke)
    elapsed = time.perf_counter() - start
    L = ts.length_mm
    assert L == pytest.approx(T.tube_length_mm(an)) and ts.opening[-1] == pytest.approx(stroke)
    centres = (np.arange(50) + 0.5) * L / 50
    for u in (0.0, 0.3, 1.0):
        assert np.sum(ts(u, centres)) * L / 50 == pytest.approx(u * stroke, abs=1e-9)
    e1 = ts(1.0, centres)
    assert np.ptp(e1) > 0.2 * stroke / L  # the tube does not open uniformly (the check can fail)
    r = C.crawl(an, T.ConstantFriction(fp, fm), stroke, strain=ts, sections=20, cycles=1)
    assert r.anchor_fraction_extend == pytest.approx(fp / (fp + fm), rel=1e-9)
    assert r.anchor_fraction_contract == pytest.approx(fm / (fp + fm), rel=1e-9)
    X = np.linspace(0.0, L, 200_001)
    u = np.linspace(0.0, 1.0, C.INCREMENTS + 1)
    rel = np.array([np.interp(X, ts.knots, ts.positions(v)) for v in u])
    rel -= rel[:, :1]
    q = fp / (fp + fm)
    shifts = [-np.quantile(rel[k + 1] - rel[k], q) for k in range(C.INCREMENTS)]
    shifts += [-np.quantile(rel[k] - rel[k + 1], q) for k in range(C.INCREMENTS)]
    assert r.x_mm[-1, 0] - r.x_mm[0, 0] == pytest.approx(sum(shifts), rel=QUANTILE_RTOL)
    assert elapsed < 30.0


def test_net_friction_does_not_increase_with_the_shift():
    rng = np.random.default_rng(3)
    D = np.concatenate([[0.0], np.cumsum(rng.uniform(-0.2, 1.0, 30))])
    dX = rng.uniform(0.5, 2.0, 30)
    fp, fm = rng.uniform(0.1, 1, 30), rng.uniform(0.1, 1, 30)
    cs = np.linspace(-D.max() - 1, -D.min() + 1, 400)
    G = np.array([C.net_friction(c, D, dX, fp, fm) for c in cs])
    assert np.all(np.diff(G) <= 1e-12)
    c = C.anchor_shift(D, dX, fp, fm)
    assert abs(C.net_friction(c, D, dX, fp, fm)) <= 1e-9 * np.dot(dX, fp + fm)


@pytest.mark.parametrize("name", ["SN", "AN", "AP", "FIG4"])
def test_strain_and_opening_are_inverse_on_the_rising_branch(name):
    d = catalogue.get(name)
    th = np.linspace(0.0, T.theta_star(d), 9)
    wx, wy, l, lam, Lx, Ly = kinematics.design_arrays(d)  # noqa: E741
    eps = kinematics.strains(th, wx, wy, l, Lx, Ly)[0]
    assert np.all(np.diff(eps) > 0)
    assert np.allclose(T.theta_of_strain(d, eps), th, atol=1e-7)  # arccos near θ* loses half the digits
    assert np.allclose(T.strain_of_theta(d, th), eps, atol=1e-15)


def test_normal_load_is_the_weight_of_the_sheet_plus_the_preload():
    from kiriskin.specimen import PETG, Specimen, Tube

    s = Specimen(catalogue.get("SN"), Tube(5, 4))
    weight = PETG.density * 9810.0 * s.circumference * PETG.panel_t
    assert T.normal_load_per_mm(catalogue.get("SN")) == pytest.approx(weight, rel=1e-12)
    assert T.normal_load_per_mm(catalogue.get("SN"), preload_N=2.5) == pytest.approx(weight + 2.5 / 250.0, rel=1e-12)
    with pytest.raises(KiriskinError, match="preload"):
        T.normal_load_per_mm(catalogue.get("SN"), preload_N=-1.0)


def test_tabulate_samples_any_function_once():
    calls = []

    def fn(th):
        calls.append(np.size(th))
        return 1e-3 * (1 + th), 2e-3 + 0 * th

    t = T.tabulate(fn, [0.1, 0.2, 0.3], medium="m", assumptions=("x",))
    assert calls == [3] and t.medium == "m" and isinstance(t, T.FrictionTable)
    f, b = t(np.array([0.15, 0.5, 0.0]))
    assert np.allclose(f, 1e-3 * np.array([1.15, 1.3, 1.1])) and np.allclose(b, 2e-3)
    scalar = T.tabulate(lambda th: (float(np.cos(th)), 1.0) if np.ndim(th) == 0 else (_ for _ in ()).throw(TypeError()),
                        [0.1, 0.2], medium="m")
    assert scalar.forward == pytest.approx(np.cos([0.1, 0.2]))
    # a law that refuses its input (a kiriskin error) is not retried one float at a time
    calls.clear()

    def refuses(th):
        calls.append(np.size(th))
        raise KiriskinError("depth_mm must satisfy > the radius, got 1")

    with pytest.raises(KiriskinError, match="depth_mm"):
        T.tabulate(refuses, [0.1, 0.2], medium="m")
    assert calls == [2]


def test_a_stroke_past_the_mechanism_and_a_design_without_one_are_refused():
    top = C.stroke_range_mm(AP)
    assert top == pytest.approx(float(kinematics.design_max_state(AP).eps_x) * 250.0, rel=1e-12)
    with pytest.raises(KiriskinError, match="stroke_mm must satisfy"):
        C.crawl(AP, T.ConstantFriction(1.0, 2.0), stroke_mm=1.01 * top)
    with pytest.raises(AnalysisError, match="design must satisfy .*global mechanism"):
        C.crawl(catalogue.get("NM"), T.ConstantFriction(1.0, 2.0), stroke_mm=1.0)
    assert C.default_stroke_mm(AP) == pytest.approx(C.DEFAULT_STROKE_FRACTION * top)
    with pytest.raises(KiriskinError, match="table"):
        C.crawl(AP, lambda th: (1.0, 1.0))


def test_a_run_past_the_size_limits_is_refused_before_it_starts():
    from kiriskin import limits

    with limits.override(rows=100), pytest.raises(limits.LimitError, match="crawl"):
        C.crawl(AP, T.ConstantFriction(1.0, 2.0), stroke_mm=10.0, cycles=2)


def test_predict_strip_refuses_thetas_of_the_wrong_length():
    from kiriskin.friction.strip import predict_strip

    with pytest.raises(KiriskinError, match="thetas"):
        predict_strip([AP, AP], thetas=[0.1])
    with pytest.raises(KiriskinError, match="thetas"):
        predict_strip([AP], thetas=[0.0])


def test_the_strip_table_of_ap():
    """The strip tables of AP (three openings, then the default ten; measured: about a second)."""
    from kiriskin.friction.params import DragSetup
    from kiriskin.friction.strip import StripSetup, predict_strip

    start = time.perf_counter()
    load = T.strip_table(AP, openings=3)
    elapsed = time.perf_counter() - start
    th = T.table_openings(AP, 3)
    assert np.allclose(load.theta, th) and th[-1] == pytest.approx(0.9 * 0.45)
    mu_k = DragSetup().mu_k
    w = T.normal_load_per_mm(AP)
    # the strip on its flat Coulomb foam: |F| = µk N in both directions, whatever the pop-ups do
    assert np.allclose(load.info["mu_forward"], mu_k, rtol=STRIP_MU_RTOL)
    assert np.allclose(load.info["mu_backward"], mu_k, rtol=STRIP_MU_RTOL)
    assert np.allclose(load.forward, load.info["mu_forward"] * w)
    assert C.crawl(AP, load).direction is None
    # the gap basis (the default 10 openings) keeps the strip's anisotropy, checked against one strip
    # run at the second opening
    gap = T.strip_table(AP, basis="gap")
    one = predict_strip([AP], StripSetup(theta=float(gap.theta[1])))
    assert gap.anisotropy[1] == pytest.approx(float(one.anisotropy[0]), rel=1e-4)
    assert np.allclose(0.5 * (gap.info["mu_forward"] + gap.info["mu_backward"]), mu_k, rtol=STRIP_MU_RTOL)
    # docs/locomotion.md quotes these, to the printed digits
    assert (round(float(gap.anisotropy[0]), 2), round(float(gap.anisotropy[-1]), 2)) == (1.0, 0.97)
    assert round(float(gap.theta[-1]), 3) == 0.405
    assert round(C.default_stroke_mm(AP), 2) == 20.18 and round(C.stroke_range_mm(AP), 2) == 40.36
    half = C.crawl(AP, gap)
    full = C.crawl(AP, gap, C.stroke_range_mm(AP))
    assert (round(half.efficiency, 4), half.direction) == (-0.0106, "-x")
    assert (round(full.efficiency, 3), full.direction) == (-0.018, "-x")
    assert elapsed < 30.0


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


KEYS = {"design", "medium", "stroke_mm", "cycles", "displacement_per_cycle_mm", "efficiency", "direction",
        "anchor_fraction_extend", "anchor_fraction_contract", "speed_mm_s", "assumptions"}


def test_cli_json_csv_figure_and_animation(capsys, tmp_path):
    rc, out, err = run(capsys, "crawl", "AP", "--friction", "forward=0.001,backward=0.003", "--stroke", "20",
                       "--cycles", "4", "--frequency", "2", "--json", "-q",
                       "--csv", str(tmp_path / "c.csv"), "--png", str(tmp_path / "c.png"),
                       "--gif", str(tmp_path / "c.gif"))
    assert rc == 0, err
    rec = json.loads(out)
    assert set(rec) == KEYS
    assert rec["design"] == "AP" and rec["medium"] == "given" and rec["cycles"] == 4 and rec["direction"] == "+x"
    assert rec["displacement_per_cycle_mm"] == pytest.approx(10.0, rel=CLOSED_FORM_RTOL)
    assert rec["efficiency"] == pytest.approx(0.5, rel=CLOSED_FORM_RTOL)
    assert rec["speed_mm_s"] == pytest.approx(20.0, rel=CLOSED_FORM_RTOL)
    assert any("uniform strain" in a for a in rec["assumptions"])
    rows = list(csv.reader((tmp_path / "c.csv").open()))
    assert rows[0] == ["time_s", "rear_mm", "mid_mm", "front_mm"]
    assert len(rows) == 1 + 1 + 2 * C.INCREMENTS * 4 and not any(r[0].startswith("#") for r in rows)
    last = [float(v) for v in rows[-1]]
    assert last[0] == pytest.approx(2.0) and last[2] - 125.0 == pytest.approx(40.0, rel=CLOSED_FORM_RTOL)
    assert (tmp_path / "c.png").stat().st_size > 0
    from PIL import Image

    assert Image.open(tmp_path / "c.gif").n_frames > 10


@pytest.mark.parametrize("bad", ["forward=1", "forward=a,backward=1", "up=1,down=2", "forward=-1,backward=1",
                                 "forward=0,backward=0", "forward=1,backward=2,forward=3", "1,2"])
def test_cli_bad_friction_names_the_option(capsys, bad):
    rc, out, err = run(capsys, "crawl", "AP", "--friction", bad, "-q")
    assert rc == 2 and "--friction" in err and out == ""


def test_cli_refuses_a_stroke_past_the_range_and_ineffective_options(capsys):
    rc, _, err = run(capsys, "crawl", "AP", "--friction", "forward=1,backward=2", "--stroke", "100", "-q")
    assert rc == 2 and "--stroke" in err and "40.36" in err
    rc, _, err = run(capsys, "crawl", "AP", "--friction", "forward=1,backward=2", "--preload", "1", "-q")
    assert rc == 2 and "--preload" in err
    rc, _, err = run(capsys, "crawl", "NM", "--friction", "forward=1,backward=2", "-q")
    assert rc == 2 and "design must satisfy" in err
    rc, _, err = run(capsys, "crawl", "AP", "--friction", "forward=1,backward=2", "--gif", "x.png", "-q")
    assert rc == 2 and "--gif" in err


# ------------------------------------------------------------------ in sand
#: The issue: a friction table in under 30 s; a sand table (ten RFT drags of the buried tube)
#: measured 0.3 s here, so a few seconds is the bound.
SAND_TABLE_SECONDS = 5.0
#: The sand table against predict_sand's drag of the whole tube: the same numbers, rescaled.
SAND_TABLE_RTOL = 1e-12


def test_a_sand_crawl_of_ap_goes_the_way_of_its_drag():
    from kiriskin.friction.sand import Sand, predict_sand

    stroke = C.default_stroke_mm(AP)
    start = time.perf_counter()
    table = T.sand_table(AP, Sand(), theta_top=T.theta_of_stroke(AP, stroke))
    elapsed = time.perf_counter() - start
    assert elapsed < SAND_TABLE_SECONDS
    assert table.medium == "sand" and table.theta[-1] == pytest.approx(T.theta_of_stroke(AP, stroke))
    # friction per mm of skin at rest = the buried tube's whole drag over its rest length
    r = predict_sand(AP, Sand(), theta=float(table.theta[4]))
    L = T.tube_length_mm(AP)
    assert table.forward[4] * L == pytest.approx(abs(r.up_N), rel=SAND_TABLE_RTOL)
    assert table.backward[4] * L == pytest.approx(abs(r.down_N), rel=SAND_TABLE_RTOL)
    res = C.crawl(AP, table, stroke, cycles=2)
    diff = np.sign(table.backward - table.forward)
    assert np.all(diff == diff[0]) and diff[0] != 0  # AP in sand: one direction drags more at every opening
    assert np.sign(res.efficiency) == diff[0] and res.direction == ("+x" if diff[0] > 0 else "-x")
    # uniform strain: the stride is the stroke's integral of (f- - f+)/(f+ + f-) at the opening
    eps = stroke / L

    def share(u):
        f, b = table(T.theta_of_strain(AP, u * eps))
        return (b - f) / (b + f)

    assert res.efficiency == pytest.approx(quad(share, 0.0, 1.0)[0], rel=QUADRATURE_RTOL)
    # the mirror image trades forward and backward drag: it burrows the other way, as far
    mirror = AP.mirrored()
    rm = C.crawl(mirror, T.sand_table(mirror, Sand(), theta_top=T.theta_of_stroke(mirror, stroke)), stroke)
    assert rm.efficiency == pytest.approx(-res.efficiency, rel=1e-6)


def test_a_design_that_is_its_own_mirror_does_not_burrow_and_zeta_only_scales():
    from kiriskin.friction.sand import Sand

    sn = catalogue.get("SN")
    res = C.crawl(sn, T.sand_table(sn), cycles=2)
    assert abs(res.efficiency) <= ROUND_OFF and res.direction is None
    # zeta scales both directions' drag alike: the table scales, the stride does not change
    a, b = T.sand_table(AP, Sand(zeta=0.2)), T.sand_table(AP, Sand(zeta=0.4))
    assert np.allclose(b.forward, 2 * a.forward, rtol=1e-12) and np.allclose(b.backward, 2 * a.backward, rtol=1e-12)
    assert C.crawl(AP, a).efficiency == pytest.approx(C.crawl(AP, b).efficiency, rel=1e-9)


def test_cli_crawl_in_sand(capsys):
    from kiriskin.friction.sand import ASSUMPTIONS

    rc, out, err = run(capsys, "crawl", "AP", "--medium", "sand", "--depth", "70", "--cycles", "2", "--json", "-q")
    assert rc == 0, err
    rec = json.loads(out)
    assert set(rec) == KEYS and rec["medium"] == "sand" and rec["cycles"] == 2
    assert set(ASSUMPTIONS) <= set(rec["assumptions"]) and any("70 mm below" in a for a in rec["assumptions"])
    from kiriskin.friction.sand import Sand

    ref = C.crawl(AP, T.sand_table(AP, Sand(depth_mm=70.0), theta_top=T.theta_of_stroke(AP, C.default_stroke_mm(AP))))
    assert rec["efficiency"] == pytest.approx(ref.efficiency, rel=1e-12)
    # a depth not below the opened tube's radius, the sand's options on the foam, the foam's in sand
    rc, _, err = run(capsys, "crawl", "AP", "--medium", "sand", "--depth", "30", "-q")
    assert rc == 2 and err.count("--depth must satisfy > the opened tube's outer radius 35.48 mm") == 1
    # the radius named is that of the most open skin: just past it the crawl runs
    rc, _, err = run(capsys, "crawl", "AP", "--medium", "sand", "--depth", "35.4", "-q")
    assert rc == 2 and "outer radius 35.48 mm" in err
    rc, _, err = run(capsys, "crawl", "AP", "--medium", "sand", "--depth", "36", "--cycles", "1", "--json", "-q")
    assert rc == 0 and "warning: AP: the skin is only" in err and "RFT needs many grains of cover" in err
    rc, _, err = run(capsys, "crawl", "AP", "--medium", "sand", "--zeta", "0", "-q")
    assert rc == 2 and "--zeta must satisfy" in err
    rc, _, err = run(capsys, "crawl", "AP", "--depth", "80", "-q")
    assert rc == 2 and "--depth apply to --medium sand only" in err
    for opt in (["--basis", "gap"], ["--preload", "1"], ["--friction", "forward=1,backward=2"]):
        rc, _, err = run(capsys, "crawl", "AP", "--medium", "sand", *opt, "-q")
        assert rc == 2 and f"{opt[0]} apply to the foam, not to --medium sand" in err
