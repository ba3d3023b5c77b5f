"""The perforated crease's law (kiriskin.fe.crease): its parameters, the plate-theory bracket, and the
CalculiX virtual test checked against the exact answer of an uncut strip (D φ / w at any angle)."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from kiriskin.errors import KiriskinError
from kiriskin.fe import crease as C
from kiriskin.fe.runner import Ccx

ROOT = Path(__file__).resolve().parents[1]
#: The uncut strip against cylindrical bending, D φ / w: the issue's tolerance for cylindrical bending
#: (tests/test_fe_validation.py's ELASTICA_TOL). Measured +1.2 % at the 0.05 mm mesh, +1.8 % at 0.1 mm
#: (ν = 0.38; 0.01 % with ν = 0): the expanded S6 shell is slightly stiff in plate bending.
CYLINDRICAL_TOL = 0.03
#: The moment from the reactions against the energy's derivative (two routes out of one run).
ENERGY_TOL = 0.005


# --- parameters and closed forms --------------------------------------------------------------------------


def test_defaults_and_plate_modulus():
    c = C.Crease()
    assert (c.t, c.dash, c.pitch, c.kerf, c.width, c.E, c.nu) == (0.05, 0.5, 1.0, 0.1, 1.0, 2200.0, 0.38)
    assert c.D == pytest.approx(2200 * 0.05 ** 3 / (12 * (1 - 0.38 ** 2)))
    assert c.k_plate == pytest.approx(c.D / 1.0)
    assert c.ligament == 0.5


@pytest.mark.parametrize("changes, name", [
    ({"t": 0.0}, "crease t"), ({"t": float("nan")}, "crease t"), ({"width": -1.0}, "crease width"),
    ({"E": 0}, "crease E"), ({"pitch": 0.4}, "crease pitch"), ({"dash": -0.1}, "crease dash"),
    ({"kerf": -0.1}, "crease kerf"), ({"kerf": 0.0}, "crease kerf"), ({"kerf": 0.6}, "crease kerf"),
    ({"nu": 0.5}, "crease nu"), ({"t": True}, "crease t"),
])
def test_bad_parameters_are_named(changes, name):
    with pytest.raises(KiriskinError, match=f"^{name} must satisfy"):
        C.Crease(**changes)


def test_an_uncut_crease_needs_no_kerf():
    assert C.Crease(dash=0.0, kerf=0.0).bounds()[1] == pytest.approx(C.Crease().k_plate)


def test_bracket_orders_the_estimates():
    c = C.Crease()
    lo, hi = c.bounds()
    assert lo == pytest.approx(0.5 * 2200 * 0.05 ** 3 / 12)
    assert hi == pytest.approx(c.k_plate * (1 - 0.5 * 0.1 / 1.0))
    assert lo < c.series() < hi < c.k_plate
    # the series estimate with b = 0 is the uncut strip; the band inverts it
    assert c.series(0.0) == pytest.approx(c.k_plate)
    assert C.effective_band(c, c.series(0.3)) == pytest.approx(0.3)
    with pytest.raises(KiriskinError, match="^band must satisfy"):
        c.series(2.0)
    with pytest.raises(KiriskinError, match="^crease dash must satisfy"):
        C.effective_band(C.Crease(dash=0.0), 0.02)


def test_yield_angle_of_the_uncut_strip():
    # σ_yy = E t κ / (2 (1 − ν²)), σ_xx = ν σ_yy: von Mises reaches 50 MPa at κ = φ / w
    c = C.Crease()
    phi = c.yield_angle(50.0)
    s_yy = c.E * c.t * (phi / c.width) / (2 * (1 - c.nu ** 2))
    s_xx = c.nu * s_yy
    assert math.sqrt(s_xx ** 2 - s_xx * s_yy + s_yy ** 2) == pytest.approx(50.0)
    assert C.mises([s_xx, s_yy, 0, 0, 0, 0]) == pytest.approx(50.0)
    assert C.yield_angle([1.0, 2.0], [40.0, 60.0], 50.0) == pytest.approx(1.5)
    assert math.isnan(C.yield_angle([1.0], [10.0], 50.0))


def test_fit_and_validity():
    a = np.radians(np.arange(5, 155, 5.0))
    m = 0.02 * a * (1 + 0.1 * a ** 2)
    k = C.fit_linear(a, m)
    assert k == pytest.approx(0.02, rel=0.01)
    v = C.validity_angle(a, m, k)
    assert abs(m[np.searchsorted(a, v)] / (k * a[np.searchsorted(a, v)]) - 1) > C.VALIDITY_TOL * 0.9
    assert math.isnan(C.validity_angle(a, 0.02 * a, 0.02))
    assert C.exponent([1, 2, 4], [3, 24, 192]) == pytest.approx(3.0)


# --- the mesh --------------------------------------------------------------------------------------------


def test_mesh_cuts_the_dashes_and_pairs_the_ends():
    c = C.Crease()
    cm = C.crease_model(c, 0.1, n_pitch=3, ends="periodic")
    from kiriskin.fe.mesh import Mesh

    nodes2 = cm.model.nodes[:-1, :2]  # the dummy TURN node is last
    el = cm.model.elements
    m = Mesh(nodes2, el, np.zeros(len(el), np.int64), ())
    area = m.area()
    assert np.all(area > 0)
    band = min(0.1, 0.5 * c.width)
    total = cm.L * (c.width + 2 * band) - 3 * c.dash * c.kerf
    assert area.sum() == pytest.approx(total, rel=1e-9)
    # no element centroid inside a slot
    cen = nodes2[el[:, :3]].mean(axis=1)
    xs = (np.arange(3) + 0.5) * c.pitch
    in_slot = (np.abs(cen[:, 1]) < 0.5 * c.kerf) & (np.min(np.abs(cen[:, :1] - xs[None]), axis=1) < 0.5 * c.dash)
    assert not in_slot.any()
    # every periodic pair one period apart at the same y
    d = cm.model.nodes[cm.slaves] - cm.model.nodes[cm.masters]
    np.testing.assert_allclose(d, np.tile([cm.L, 0, 0], (len(d), 1)), atol=1e-9)
    # the bands are the stiff panel section, the strip the substrate
    sec = cm.model.section
    assert {cm.model.sections[i].name for i in np.unique(sec)} == {"crease", "panel"}


@pytest.mark.parametrize("n_pitch", [1, 3])
def test_round_ended_slots_are_cut_and_the_mesh_conforms(n_pitch):
    c = C.Crease()
    cm = C.crease_model(c, 0.05, n_pitch=n_pitch, round_ends=True)
    from kiriskin.fe.mesh import Mesh

    nodes2 = cm.model.nodes[:-1, :2]
    el = cm.model.elements
    area = Mesh(nodes2, el, np.zeros(len(el), np.int64), ()).area()
    assert np.all(area > 0)
    r = 0.5 * c.kerf
    slot = (c.dash - c.kerf) * c.kerf + math.pi * r ** 2
    total = cm.L * (c.width + 2 * 0.05) - n_pitch * slot
    assert area.sum() == pytest.approx(total, rel=1e-3)  # the arcs are inscribed polygons
    assert area.sum() > total
    # conforming: no corner-to-corner edge has more than two elements, and the free edges are exactly the
    # outline and the slots (the free edges' total length)
    E = np.sort(np.concatenate([el[:, [0, 1]], el[:, [1, 2]], el[:, [2, 0]]]), axis=1)
    u, cnt = np.unique(E, axis=0, return_counts=True)
    assert cnt.max() == 2
    free = u[cnt == 1]
    length = np.linalg.norm(nodes2[free[:, 0]] - nodes2[free[:, 1]], axis=1).sum()
    outline = 2 * (cm.L + c.width + 2 * 0.05)
    slots = n_pitch * (2 * (c.dash - c.kerf) + 2 * math.pi * r)
    assert length == pytest.approx(outline + slots, rel=2e-3)
    with pytest.raises(KiriskinError, match="^crease dash must satisfy"):
        C.crease_model(C.Crease(dash=0.05, kerf=0.1), 0.05, round_ends=True)


def test_deck_prescribes_the_turn_exactly_at_the_table_points():
    c = C.Crease(dash=0.0)
    cm = C.crease_model(c, 0.2)
    text = C.deck(cm, math.radians(90), increments=3)
    lines = text.splitlines()
    i = lines.index("*AMPLITUDE, NAME=SIN")
    vals = [float(v) for ln in lines[i + 1:i + 4] for v in ln.split(",")]
    t, s = np.array(vals[0::2]), np.array(vals[1::2])
    np.testing.assert_allclose(s, np.sin(0.5 * math.radians(90) * t), atol=1e-11)
    with pytest.raises(KiriskinError, match="^angle must satisfy"):
        C.deck(cm, 0.0)
    with pytest.raises(KiriskinError, match="^ends must satisfy"):
        C.crease_model(c, 0.2, ends="free")


# --- CalculiX ---------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_uncut_strip_is_the_exact_cylindrical_bend_to_150_degrees(ccx, tmp_path):
    """The independent route: an uncut strip between rigid panels under pure moment bends to constant
    curvature, m = D φ / w exactly at any angle. Both the reactions' moment and the energy's derivative."""
    c = C.Crease(dash=0.0)
    r = C.virtual_test(c, Ccx(folder=tmp_path), mesh=C.CreaseMesh(size=0.1), increments=15)
    assert r.completed, r.message
    assert r.max_angle == pytest.approx(math.radians(150))
    ratio = r.moment / (c.k_plate * r.angle)
    assert np.all(np.abs(ratio - 1) < CYLINDRICAL_TOL), ratio
    assert r.k == pytest.approx(c.k_plate, rel=CYLINDRICAL_TOL)
    assert math.isnan(r.valid_to)  # linear over the whole run
    mid = r.angle - 0.5 * np.diff(np.concatenate([[0.0], r.angle]))
    m_mid = np.interp(mid, np.concatenate([[0.0], r.angle]), np.concatenate([[0.0], r.moment]))
    np.testing.assert_allclose(r.energy_moment, m_mid, rtol=ENERGY_TOL)
    assert np.max(r.net_force) < 0.03  # pure moment: panel A's net force ~0 against m / w


@pytest.mark.slow
def test_uncut_strip_with_nu_zero_is_exact(ccx, tmp_path):
    """With ν = 0 the shell is exact (plate = beam): the 1-2 % of the ν = 0.38 strip is the element's."""
    c = C.Crease(dash=0.0, nu=0.0)
    r = C.small_angle(c, Ccx(folder=tmp_path), size=0.1, job="nu0")
    assert r.k == pytest.approx(c.k_plate, rel=1e-3)


@pytest.mark.slow
def test_uncut_strip_surface_stress_is_the_closed_form(ccx, tmp_path):
    """The stresses read from the expanded shells: the uncut strip's middle against cylindrical bending
    (small strain: +1.5 % at 10°, 0.05 mm mesh; at 0.1 mm and 40° it is +3 %, the mesh's and the finite
    strain's share)."""
    c = C.Crease(dash=0.0)
    r = C.virtual_test(c, Ccx(folder=tmp_path), mesh=C.CreaseMesh(size=0.05), angle=math.radians(20), increments=2,
                         stress=True)
    np.testing.assert_allclose(r.ligament_stress, c.surface_mises(r.angle), rtol=CYLINDRICAL_TOL)
    assert np.all(r.peak_stress >= r.ligament_stress)


@pytest.mark.slow
def test_perforated_crease_lies_in_its_bracket(ccx, tmp_path):
    c = C.Crease()
    r = C.small_angle(c, Ccx(folder=tmp_path), size=0.1, job="perf")
    lo, hi = c.bounds()
    assert lo < r.k < hi
    assert 0 < C.effective_band(c, r.k) < c.width


@pytest.mark.slow
def test_mirror_ends_are_the_limit_of_long_periodic_strips(ccx, tmp_path):
    """Periodic ends tie the mid-surface only: soft near the ends, less so the longer the strip; the mirror
    ends give the long strip's value in one pitch (the uncut strip: k(L) = k∞ − c / L fitted on 3 and 5 pitches)."""
    c = C.Crease(dash=0.0)
    ccx_ = Ccx(folder=tmp_path)
    mirror = C.small_angle(c, ccx_, size=0.1, job="m").k
    per = {n: C.small_angle(c, ccx_, size=0.1, n_pitch=n, ends="periodic", job=f"p{n}").k for n in (1, 3, 5)}
    assert per[1] < per[3] < per[5] < mirror
    k_inf = (5 * per[5] - 3 * per[3]) / 2
    assert k_inf == pytest.approx(mirror, rel=0.003)


def _block(key: str) -> str:
    text = (ROOT / "docs" / "crease.md").read_text(encoding="utf-8")
    begin, end = f"<!-- crease-{key}:begin -->\n", f"<!-- crease-{key}:end -->"
    return text[text.index(begin) + len(begin):text.index(end)]


def _script():
    sys.path.insert(0, str(ROOT / "scripts"))
    import crease_tables

    return crease_tables


@pytest.mark.slow
@pytest.mark.parametrize("key", ["law", "uncut", "convergence", "study", "ends", "yield", "round"])
def test_the_docs_tables_are_the_codes(ccx, tmp_path, key):
    """docs/crease.md's tables are what scripts/crease_tables.py computes (regenerate with it)."""
    assert _block(key) == _script().tables(tmp_path, which=(key,))[key]
