"""Granular RFT (kiriskin.friction.rft) and the skin in sand (kiriskin.friction.sand, the CLI's --medium sand)."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.errors import KiriskinError
from kiriskin.friction import rft
from kiriskin.friction.medium import medium_from_name, medium_name
from kiriskin.friction.params import DragSetup
from kiriskin.friction.sand import SHARE_KEYS, Sand, predict_sand, sand_drag_per_mm

#: Round-off of sums over a few hundred facets (relative).
SUM_RTOL = 1e-9
#: Li et al. (2013): the generic shape scaled by ζ describes each medium's measured stresses to
#: about 20 % (their scaling routine, granular media); the RMS misfit allowed here.
SCALING_RMS_RTOL = 0.2
#: Li et al.'s Fourier coefficients fitted to loosely packed (LP) poppy seeds (N/cm³), as quoted from
#: their supplementary material by public RFT implementations; with ζ from one plate pushed down.
POPPY_LP = rft.Fourier(A00=0.051, A10=0.047, B11=0.053, B01=0.083, Bm11=0.020, C11=-0.026, C01=0.057, Cm11=0.0,
                       D10=0.025)
#: Li et al.'s plate: 3.81 cm × 2.54 cm, intruded at 2.54, 5.08 and 7.62 cm (mm, mm²).
PLATE_MM2 = 38.1 * 25.4
PLATE_DEPTHS_MM = (25.4, 50.8, 76.2)
DOCS = Path(__file__).resolve().parents[1] / "docs" / "sand.md"


def _plane(beta, gamma, azimuth=0.0):
    """Unit normal and velocity of a 2D RFT element (module docstring's angles) in the vertical plane
    at ``azimuth`` about z."""
    c, s = np.cos(azimuth), np.sin(azimuth)
    h = np.stack([np.full_like(beta, c), np.full_like(beta, s), np.zeros_like(beta)], axis=-1)
    z = np.array([0.0, 0.0, 1.0])
    n = np.sin(beta)[:, None] * h - np.cos(beta)[:, None] * z
    v = np.cos(gamma)[:, None] * h - np.sin(gamma)[:, None] * z
    return n, v, h


# ------------------------------------------------------------------------------------------ RFT
def test_published_plate_intrusion_poppy_seeds_follow_the_scaled_generic_shape():
    """Li et al.'s plate intrusion in LP poppy seeds: force per area against depth and angle from the
    medium's own fit, reproduced by ζ·generic with ζ from a horizontal plate pushed down."""
    beta, gamma = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 25), np.linspace(-np.pi / 2, np.pi / 2, 25))
    zeta = float(rft.alpha(0.0, np.pi / 2, 1.0, POPPY_LP)[0])  # the one measurement that sets ζ
    assert zeta == pytest.approx(0.254)
    for depth in PLATE_DEPTHS_MM:
        fx, fz = rft.plate_force_2d(beta, gamma, depth, PLATE_MM2, 1.0, POPPY_LP)
        gx, gz = rft.plate_force_2d(beta, gamma, depth, PLATE_MM2, zeta)
        measured = np.r_[fx.ravel(), fz.ravel()] / PLATE_MM2
        model = np.r_[gx.ravel(), gz.ravel()] / PLATE_MM2
        rms = np.sqrt(np.mean((model - measured) ** 2)) / np.sqrt(np.mean(measured ** 2))
        assert rms < SCALING_RMS_RTOL
    # the plate pushed down at the deepest depth: 0.254 N/cm³ · 7.62 cm · 9.68 cm² = 18.7 N
    assert rft.plate_force_2d(0.0, np.pi / 2, 76.2, PLATE_MM2, zeta)[1] == pytest.approx(18.73, abs=0.01)


def test_generic_plate_cases():
    """A horizontal plate pushed down: α_z = ζ (the fit's nine coefficients give 1 N/cm³); pulled up: a
    quarter of that downward; a vertical plate moving along +x: drag 0.37, lift 0.037."""
    assert [float(a) for a in rft.alpha(0.0, np.pi / 2)] == pytest.approx([1.0, 0.0], abs=1e-12)
    assert [float(a) for a in rft.alpha(0.0, -np.pi / 2)] == pytest.approx([-0.25, 0.0], abs=1e-12)
    assert [float(a) for a in rft.alpha(np.pi / 2, 0.0)] == pytest.approx([0.037, 0.370], abs=1e-12)
    fx, fz = rft.plate_force_2d(np.pi / 2, 0.0, 50.0, 100.0, 0.5)
    assert fx == pytest.approx(-0.370 * 0.5 * 50 * 100 * 1e-3) and fz == pytest.approx(0.037 * 0.5 * 5.0)


def test_linear_in_depth_and_zero_above_the_surface():
    rng = np.random.default_rng(1)
    n, v = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    area = rng.uniform(1, 5, 50)
    f1 = rft.facet_forces(n, v, np.full(50, -10.0), area)
    f3 = rft.facet_forces(n, v, np.full(50, -30.0), area)
    assert np.abs(f1).max() > 0
    np.testing.assert_allclose(f3, 3 * f1, rtol=SUM_RTOL)
    assert not rft.facet_forces(n, v, np.full(50, 1.0), area).any()


def test_zeta_scales_every_force():
    rng = np.random.default_rng(2)
    n, v, z, a = rng.normal(size=(40, 3)), rng.normal(size=(40, 3)), -rng.uniform(1, 50, 40), rng.uniform(1, 5, 40)
    np.testing.assert_allclose(rft.facet_forces(n, v, z, a, 0.7), 0.7 * rft.facet_forces(n, v, z, a, 1.0), rtol=SUM_RTOL)
    with pytest.raises(KiriskinError, match="zeta"):
        rft.facet_forces(n, v, z, a, 0.0)


@pytest.mark.parametrize("azimuth", [0.0, 0.7, np.pi, -2.0])
def test_3d_formula_is_2d_rft_in_the_plane_of_the_normal(azimuth):
    """Motion in the vertical plane of the normal (v1 = 0): Treers et al.'s 3D RFT is Li et al.'s 2D
    RFT, in any vertical plane."""
    rng = np.random.default_rng(3)
    beta = rng.uniform(-np.pi / 2 + 0.01, np.pi / 2 - 0.01, 400)
    gamma = rng.uniform(-np.pi, np.pi, 400)
    n, v, h = _plane(beta, gamma, azimuth)
    lead = np.sin(beta + gamma) > 1e-6  # n · v
    f = rft.facet_forces(n[lead], v[lead], np.full(lead.sum(), -20.0), np.full(lead.sum(), 3.0), 0.4)
    fx, fz = rft.plate_force_2d(beta[lead], gamma[lead], 20.0, 3.0, 0.4)
    np.testing.assert_allclose(np.einsum("ij,ij->i", f, h[lead]), fx, atol=1e-12)
    np.testing.assert_allclose(f[:, 2], fz, atol=1e-12)
    side = np.cross([0.0, 0.0, 1.0], h[lead])
    np.testing.assert_allclose(np.einsum("ij,ij->i", f, side), 0.0, atol=1e-12)
    # the trailing side of the same elements gets nothing
    assert not rft.facet_forces(n[~lead], v[~lead], np.full((~lead).sum(), -20.0), np.full((~lead).sum(), 3.0)).any()


def test_out_of_plane_factors_and_in_plane_sliding():
    s = np.linspace(0, 1, 11)
    for f in (rft.f1, rft.f23):
        assert f(0.0) == pytest.approx(0.0, abs=1e-12) and f(1.0) == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.diff(f(s)) > 0)
    # a vertical plate sliding along its plane: the in-plane drag α_x(0, 0) = 0.136 ζ |z| A, no lift
    f = rft.facet_forces([[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]], [-40.0], [10.0], 0.5)[0]
    np.testing.assert_allclose(f, [-0.136 * 0.5 * 40 * 10 * 1e-3, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("axis", [0, 1])
def test_mirror_image_gives_mirrored_forces(axis):
    rng = np.random.default_rng(4)
    n, v, z, a = rng.normal(size=(300, 3)), rng.normal(size=(300, 3)), -rng.uniform(1, 50, 300), rng.uniform(1, 5, 300)
    n[:20, :2] = 0.0  # some horizontal facets (their frame follows the velocity)
    flip = np.ones(3)
    flip[axis] = -1
    np.testing.assert_allclose(rft.facet_forces(n * flip, v * flip, z, a), rft.facet_forces(n, v, z, a) * flip,
                               atol=1e-12)


def test_plate_split_into_many_facets_gives_the_one_facet_force():
    """Stress linear in depth: a plane plate's force is its centre's stress times its area, however it
    is cut into triangles (an independent route through triangle_facets)."""
    u, w = np.linspace(0, 1, 21), np.linspace(0, 1, 13)
    U, W = np.meshgrid(u, w, indexing="ij")
    origin, ex, ey = np.array([5.0, -3.0, -60.0]), np.array([30.0, 4.0, 12.0]), np.array([-2.0, 20.0, -9.0])
    pts = origin + U[..., None] * ex + W[..., None] * ey
    pts = pts.reshape(-1, 3)
    idx = np.arange(len(u) * len(w)).reshape(len(u), len(w))
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    centre, normal, area = rft.triangle_facets(pts, tris)
    for vel in ([1.0, 0.2, -0.5], [-0.3, 1.0, 0.8], [0.0, 0.0, -1.0]):
        sign = np.sign(normal[0] @ vel)  # the face that leads
        many = rft.facet_forces(normal * sign, np.tile(vel, (len(tris), 1)), centre[:, 2], area).sum(axis=0)
        n1 = np.cross(ex, ey) / np.linalg.norm(np.cross(ex, ey)) * sign
        one = rft.facet_forces([n1], [vel], [(origin + 0.5 * ex + 0.5 * ey)[2]], [np.linalg.norm(np.cross(ex, ey))])[0]
        np.testing.assert_allclose(many, one, rtol=1e-9)


# ------------------------------------------------------------------------------------------ sand
def test_buried_tube_drag_grows_linearly_with_depth():
    ap = catalogue.get("AP")
    depths = (50.0, 100.0, 200.0, 400.0)
    r = [predict_sand(ap, Sand(depth_mm=dd)) for dd in depths]
    up = np.array([x.up_N for x in r])
    down = np.array([x.down_N for x in r])
    for f in (up, -down):
        slope = np.diff(f) / np.diff(depths)
        assert np.all(f > 0) and np.allclose(slope, slope[0], rtol=SUM_RTOL)
    # deeply buried: the drag per mm of depth tends to the slope (the skin's own height matters less)
    assert up[-1] / depths[-1] == pytest.approx(slope[0], rel=0.02)
    assert [x.anisotropy for x in r] == pytest.approx([r[0].anisotropy] * 4, rel=0.05)


def test_zeta_scales_the_tube():
    ap = catalogue.get("AP")
    a, b = predict_sand(ap, Sand(zeta=0.2)), predict_sand(ap, Sand(zeta=0.6))
    assert b.up_N == pytest.approx(3 * a.up_N, rel=SUM_RTOL) and b.anisotropy == pytest.approx(a.anisotropy, rel=SUM_RTOL)


@pytest.mark.parametrize("name", ["SN", "SP"])
def test_own_mirror_image_drags_alike_both_ways(name):
    r = predict_sand(catalogue.get(name), Sand())
    assert r.up_N > 0 > r.down_N
    assert r.anisotropy == pytest.approx(1.0, rel=SUM_RTOL)
    assert r.vertical_up_N == pytest.approx(r.vertical_down_N, rel=SUM_RTOL)


@pytest.mark.parametrize("name", ["AP", "AN"])
def test_design_and_mirror_trade_up_and_down(name):
    d = catalogue.get(name)
    r, m = predict_sand(d, Sand()), predict_sand(d.mirrored(), Sand())
    assert r.anisotropy != pytest.approx(1.0, rel=1e-3)  # the test can tell
    assert m.up_N == pytest.approx(-r.down_N, rel=SUM_RTOL) and m.down_N == pytest.approx(-r.up_N, rel=SUM_RTOL)
    assert m.share_up["2"] == pytest.approx(r.share_down["4"], rel=SUM_RTOL)


def test_shares_vertical_force_and_assumptions():
    r = predict_sand(catalogue.get("AP"), Sand())
    for sh in (r.share_up, r.share_down):
        assert tuple(sh) == SHARE_KEYS and sum(sh.values()) == pytest.approx(1.0) and min(sh.values()) >= 0
    assert r.vertical_up_N > 0  # RFT lifts a plate dragged horizontally
    text = " ".join(r.assumptions)
    for words in ("quasi-static", "no grain inertia", "grain size", "occlusion", "rigid"):
        assert words in text
    assert r.to_dict()["assumptions"] == list(r.assumptions)


def test_pop_ups_alone():
    """``panels=False``: the panels' in-plane drag left out; the mirror law still holds, the pop-ups
    carry everything, and the tube's radius drops out (a ring of facets: the force is the depth times
    a sum over orientations), so SN and SP, with the same pop-ups, drag alike."""
    ap = catalogue.get("AP")
    r, m, full = (predict_sand(ap, Sand(), panels=False), predict_sand(ap.mirrored(), Sand(), panels=False),
                  predict_sand(ap, Sand()))
    assert r.share_up["panels"] == 0.0 and sum(r.share_up.values()) == pytest.approx(1.0)
    assert 0 < r.up_N < full.up_N and abs(r.anisotropy - 1) > abs(full.anisotropy - 1)
    assert m.up_N == pytest.approx(-r.down_N, rel=SUM_RTOL)
    sn, sp = (predict_sand(catalogue.get(n), Sand(), panels=False) for n in ("SN", "SP"))
    assert sn.up_N == pytest.approx(sp.up_N, rel=1e-9)
    assert predict_sand(catalogue.get("SN"), Sand()).up_N > predict_sand(catalogue.get("SP"), Sand()).up_N


def test_both_faces_of_a_flap_meet_the_grains():
    """Flipping every flap's winding (its other face outward) changes nothing: both faces meet the sand."""
    from kiriskin.fab.mesh import FLAP
    from kiriskin.friction import sand as S

    msh, _ = S._opened_mesh(catalogue.get("AP"), None, 20.0, 5, 4, S.SKIN_PRESET)
    z, normal, area, group, _, panel = S._buried(msh, Sand())
    flipped = np.where((msh.kind == FLAP)[:, None], -normal, normal)
    for way in (1.0, -1.0):
        a, ga = S._drag(z, normal, area, group, panel, 0.33, way)
        b, gb = S._drag(z, flipped, area, group, panel, 0.33, way)
        np.testing.assert_allclose(a, b, rtol=SUM_RTOL)
        np.testing.assert_allclose(ga, gb, rtol=SUM_RTOL, atol=1e-12)


def test_depth_within_the_tube_is_refused_by_name():
    with pytest.raises(KiriskinError, match=r"depth_mm must satisfy > the opened tube's outer radius"):
        predict_sand(catalogue.get("AP"), Sand(depth_mm=30.0))
    with pytest.raises(KiriskinError, match="depth_mm"):
        Sand(depth_mm=-1.0)


def test_shallow_cover_is_warned():
    r = predict_sand(catalogue.get("AP"), Sand(depth_mm=36.0, grain_mm=1.0))
    assert r.warnings and "grains" in r.warnings[0]


def test_drag_per_mm_for_the_crawl_model():
    ap, sand = catalogue.get("AP"), Sand()
    th = np.array([0.08, 0.12, 0.15])
    fwd, bwd = sand_drag_per_mm(ap, sand, th)
    assert fwd.shape == bwd.shape == (3,) and np.all(fwd > 0) and np.all(bwd > 0)
    r = predict_sand(ap, sand, theta=0.12)
    assert fwd[1] == pytest.approx(r.up_N / r.length_mm) and bwd[1] == pytest.approx(-r.down_N / r.length_mm)
    f0, b0 = sand_drag_per_mm(ap, sand, 0.12)
    assert np.ndim(f0) == 0 and f0 == pytest.approx(fwd[1])


def test_medium_by_name():
    assert isinstance(medium_from_name("foam"), DragSetup) and medium_from_name("foam", mu=0.3).mu == 0.3
    s = medium_from_name("sand", depth_mm=80.0, zeta=0.4)
    assert s == Sand(zeta=0.4, depth_mm=80.0) and medium_name(s) == "sand"
    with pytest.raises(KiriskinError, match="medium"):
        medium_from_name("water")
    with pytest.raises(KiriskinError, match="mu"):
        medium_from_name("sand", mu=0.3)


def test_cli_sand_json_and_refusals(capsys):
    assert main(["friction", "AP", "--medium", "sand", "--depth", "60", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("up_N", "down_N", "anisotropy", "share_up", "share_down", "vertical_up_N", "vertical_down_N",
                "assumptions"):
        assert key in out
    r = predict_sand(catalogue.get("AP"), Sand(depth_mm=60.0))
    assert out["up_N"] == pytest.approx(r.up_N) and out["medium"] == "sand"
    assert main(["friction", "AP", "--zeta", "0.3"]) == 2
    assert "--zeta apply to --medium sand only" in capsys.readouterr().err
    assert main(["friction", "AP", "--medium", "sand", "--mu", "0.3"]) == 2
    assert "--mu apply to the foam" in capsys.readouterr().err
    assert main(["friction", "AP", "--pop-ups-only"]) == 2
    assert "--pop-ups-only apply to --medium sand only" in capsys.readouterr().err
    assert main(["friction", "AP", "--medium", "sand", "--pop-ups-only", "--json"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert alone["share_up"]["panels"] == 0.0 and alone["up_N"] < out["up_N"]
    assert main(["friction", "AP", "--medium", "sand", "--strip"]) == 2
    capsys.readouterr()
    assert main(["friction", "AP", "--medium", "sand", "--depth", "20"]) == 2
    assert "--depth must satisfy" in capsys.readouterr().err
    assert main(["friction", "AP", "--medium", "sand", "--zeta", "-1"]) == 2
    assert "--zeta must satisfy > 0" in capsys.readouterr().err


def test_numbers_quoted_in_docs():
    """docs/sand.md's worked example (AP at 60 mm, ζ = 0.33, the default opening)."""
    text = DOCS.read_text()
    r = predict_sand(catalogue.get("AP"), Sand(depth_mm=60.0, zeta=0.33))
    quoted = (f"up {r.up_N:.1f} N", f"down {r.down_N:.1f} N", f"anisotropy {r.anisotropy:.3f}",
              f"panels {r.share_up['panels']:.0%}", f"type 2 {r.share_up['2']:.0%}",
              f"lift {r.vertical_up_N:.0f} N", f"radius {r.outer_radius_mm:.1f} mm", f"{r.length_mm:.0f} mm long",
              f"θ = {r.theta:.4f} rad")
    for q in quoted:
        assert q in text, q
    alone = predict_sand(catalogue.get("AP"), Sand(depth_mm=60.0, zeta=0.33), panels=False)
    line = next(ln for ln in text.splitlines() if "pop-ups only:" in ln)
    for q in (f"up {alone.up_N:.1f} N", f"down {alone.down_N:.1f} N", f"anisotropy {alone.anisotropy:.3f}",
              f"type 2 {alone.share_up['2']:.0%}"):
        assert q in line, q
    sn = predict_sand(catalogue.get("SN"), Sand(depth_mm=60.0))
    assert f"SN: up {sn.up_N:.1f} N" in text
    assert re.search(r"0\.136", text) and re.search(r"0\.370", text) and "−0.25" in text and "0.037" in text
