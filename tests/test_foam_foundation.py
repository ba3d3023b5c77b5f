"""Foundations of the contact law: the crushable foam (its limits, the contact tangent against
central differences, a block pressed into it), the Winkler layer through the common interface
(bit-identical to the penalty law), and the tabulated foam (CSV reading, its errors, interpolation)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from _contact_fd import fd_tangent, surfaces

from kiriskin.errors import KiriskinError
from kiriskin.sim.contact import (CONTACT, Contact, ContactState, CrushableFoam, Foundation, Plane, Step, TabulatedFoam,
                                  Winkler, respond, run_steps)
from kiriskin.sim.contact.foundation import CRUSH_LIMIT
from kiriskin.sim.contact.law import ContactSetup

#: The consistent tangent matches central differences to this relative error per node (as the
#: penalty law's test, tests/test_contact_tangent.py).
TANGENT_TOL = 1e-6
FD_STEP = 1e-5
#: A curve tabulated every 0.005 of strain from the crushable law and read back through PCHIP
#: reproduces it within this fraction of the plateau stress, over the tabulated range.
INTERPOLATION_TOL = 1e-3
#: Slopes and energies of the laws against central differences of their stress / energy.
LAW_FD_TOL = 1e-6

PLANE = Plane(point=(0.3, -0.2, 1.0), normal=(0.2, -0.1, 1.0))
SURFACES = surfaces(PLANE, wavelength=2.0, correlation=1.0)
FOAM = CrushableFoam(thickness=1.0, modulus=1.0, plateau=0.1, densification_strain=0.9)
#: nominal strains of the six nodes of the tangent test: elastic rise, plateau, densification
STRAINS = np.array([0.05, 0.2, 0.45, 0.7, 0.9, 0.97])


def _points(surf, depth, rng):
    """Points at ``depth`` (one per point) below the surface (g = -depth), scattered in the plane."""
    t1, t2, nrm = PLANE.frame
    s = rng.uniform(-3, 3, size=(len(depth), 2))
    x = PLANE.point + s[:, :1] * t1 + s[:, 1:] * t2
    for _ in range(50):  # Newton on g along the normal
        g, G, _ = surf.gap(x)
        x = x - ((g + depth) / (G @ nrm))[:, None] * nrm
    return x


def _foam_setup(surf, foam, area, mu=0.4, mu_k=0.3, kt=2e3):
    n = len(area)
    c = Contact(surface=surf, nodes=np.arange(n), mu=mu, mu_kinetic=mu_k, foundation=foam, area=area,
                tangential_penalty=kt)
    return ContactSetup(c, np.arange(n), foam.stiffness(area), np.full(n, kt), area=np.asarray(area, float))


# ---------------------------------------------------------------------------------------------- the law
def test_crushable_law_limits():
    f = FOAM
    # small strains: the initial slope is the modulus
    assert f.tangent(0.0) == 0.0 and f.stress(0.0) == 0.0  # out of contact at ε <= 0
    assert float(f.tangent(1e-9)) == pytest.approx(f.modulus, rel=1e-6)
    assert float(f.stress(1e-6)) / 1e-6 == pytest.approx(f.modulus, rel=1e-5)
    assert f.stress(-0.3) == 0.0
    # the plateau: flat, within 10 % of A, over the middle of the range (E/A = 10)
    e = np.linspace(0.3, 0.6, 31)
    assert np.all(np.abs(f.stress(e) / f.plateau - 1.0) < 0.1)
    # densification: the stress doubles at ε_D and diverges as ε → 1 like B (1 - ε)^-n
    assert float(f.stress(f.densification_strain)) == pytest.approx(2.0 * f.plateau, rel=1e-3)
    for one in (1e-2, 1e-3):
        assert float(f.stress(1 - one)) * one**2 == pytest.approx(f.densification, rel=2 * one)
    assert float(f.stress(CRUSH_LIMIT)) > 1e3 * f.plateau
    # monotone and C¹ everywhere (the linear continuation past the crush limit included)
    e = np.r_[np.linspace(0, CRUSH_LIMIT, 20001), np.linspace(CRUSH_LIMIT + 1e-3, 1.5, 50)]
    assert np.all(np.diff(f.stress(e)) > 0) and np.all(f.tangent(e[1:]) > 0)
    ec = CRUSH_LIMIT
    assert float(f.stress(ec + 1e-12)) == pytest.approx(float(f.stress(ec - 1e-12)), rel=1e-7)  # slope 2.5e6
    assert float(f.tangent(ec + 1e-12)) == pytest.approx(float(f.tangent(ec - 1e-12)), rel=1e-6)


@pytest.mark.parametrize("foam", [FOAM, CrushableFoam(thickness=2.0, modulus=0.3, plateau=0.02, exponent=3.0,
                                                     shape=0.2, densification_strain=0.8)], ids=["m0", "m0.2"])
def test_crushable_slope_and_energy_are_derivatives(foam):
    e = np.r_[np.linspace(1e-3, 0.998, 300), 1.0, 1.2]
    h = 1e-7
    fd = (foam.stress(e + h) - foam.stress(e - h)) / (2 * h)
    assert np.max(np.abs(fd / foam.tangent(e) - 1)) < LAW_FD_TOL
    fd = (foam.strain_energy(e + h) - foam.strain_energy(e - h)) / (2 * h)
    assert np.max(np.abs(fd / foam.stress(e) - 1)) < LAW_FD_TOL
    # the energy per node is A t ∫σ dε, its derivative in δ the force
    area, d = 3.0, 0.4 * foam.thickness
    de = (foam.energy(area, d + h) - foam.energy(area, d - h)) / (2 * h)
    assert float(de) == pytest.approx(float(foam.force(area, d)), rel=LAW_FD_TOL)


def test_bad_crushable_parameters():
    for kw, name in (({"plateau": 0.0}, "plateau"), ({"modulus": -1.0}, "modulus"),
                     ({"densification_strain": 1.0}, "densification_strain"), ({"exponent": 1.0}, "exponent"),
                     ({"shape": -0.1}, "shape"), ({"shape": 1.0}, "shape")):
        args = {"thickness": 10.0, "modulus": 0.05, "plateau": 0.01} | kw
        with pytest.raises(KiriskinError, match=name):
            CrushableFoam(**args)
    with pytest.raises(KiriskinError, match="foundation"):
        Contact(surface=Plane(), foundation="foam")
    with pytest.raises(KiriskinError, match="method"):
        Contact(surface=Plane(), foundation=FOAM, method="augmented")


# ---------------------------------------------------------------------------------------------- the tangent
@pytest.mark.parametrize("name", list(SURFACES))
@pytest.mark.parametrize("regime", ["stick", "slip", "slip-kinetic"])
def test_crushable_contact_tangent_matches_finite_differences(name, regime):
    surf = SURFACES[name]
    rng = np.random.default_rng(1)
    n = len(STRAINS)
    area = np.full(n, 100.0)  # mm²: p_n = 100 σ, 10 N on the plateau
    setup = _foam_setup(surf, FOAM, area)
    x = _points(surf, STRAINS * FOAM.thickness, rng)
    off = np.array([0.05, -0.02, 0.01])
    x = x + off
    t1, t2, _ = PLANE.frame
    size = 1e-4 if regime == "stick" else 5e-2  # 0.2 N < µ p (> 1.5 N); 100 N > µ p (< 60 N)
    dirs = rng.normal(size=(n, 2))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    anchor = (x - off) + size * (dirs[:, :1] * t1 + dirs[:, 1:] * t2)
    state = ContactState(anchor, np.full(n, regime == "slip-kinetic"), np.zeros(n))
    r = respond(setup, x, off, state)
    assert np.all(r.active)
    assert np.all(r.slip == (regime != "stick"))
    # the normal force is the foam's A σ(δ/t) at the penetration δ = -g
    assert np.allclose(np.linalg.norm(r.normal_force, axis=1) / np.linalg.norm(surf.gap(x - off)[1], axis=1),
                       FOAM.force(area, -r.gap), rtol=1e-12)
    K_fd = fd_tangent(setup, x, off, state, r.slip, FD_STEP)
    err = np.abs(r.K - K_fd).max(axis=(1, 2)) / np.abs(r.K).max(axis=(1, 2))  # per node: their stiffnesses
    assert np.all(err < TANGENT_TOL), err                                      # span five decades


# ---------------------------------------------------------------------------------------------- Winkler
def test_winkler_through_the_interface_is_the_penalty_law_bit_for_bit():
    w = Winkler(thickness=6.0, modulus=0.25)
    rng = np.random.default_rng(5)
    area = rng.uniform(1.0, 30.0, 40)
    delta = rng.uniform(-1.0, 3.0, 40)
    kappa = 0.25 * area / 6.0
    f, k = w.normal(area, delta)
    assert isinstance(w, Foundation) and w.linear
    assert np.array_equal(w.stiffness(area), kappa)
    assert np.array_equal(f, kappa * np.maximum(delta, 0.0))
    assert np.array_equal(k, np.where(delta > 0, kappa, 0.0))
    assert np.array_equal(w.pressure(delta), 0.25 * np.maximum(delta, 0.0) / 6.0)
    assert np.array_equal(w.energy(area, delta), 0.5 * 0.25 * area * 6.0 * np.maximum(delta / 6.0, 0.0) ** 2)
    # respond on a Winkler foundation is the penalty law with κ = E A / t, bit for bit
    surf = SURFACES["random"]
    n = 8
    area = area[:n]
    x = _points(surf, np.r_[-0.1, 0.2, -0.05, 0.1, 0.3, -0.2, 0.05, 0.15], rng)
    state = ContactState(x + rng.normal(scale=3e-3, size=x.shape), np.zeros(n, bool), np.zeros(n))
    foam = _foam_setup(surf, w, area)
    plain = Contact(surface=surf, nodes=np.arange(n), mu=0.4, mu_kinetic=0.3, penalty=1.0, tangential_penalty=2e3)
    pen = ContactSetup(plain, np.arange(n), w.stiffness(area), np.full(n, 2e3))
    assert not foam.nonlinear
    ra, rb = respond(foam, x, np.zeros(3), state), respond(pen, x, np.zeros(3), state)
    assert 0 < ra.active.sum() < n
    for key in ("gap", "active", "slip", "force", "pressure", "K"):
        assert np.array_equal(getattr(ra, key), getattr(rb, key)), key

    # the generic (nonlinear) path with a linear law gives the same forces to round-off
    class LinearFoam(Foundation):
        thickness, modulus = 6.0, 0.25

        def _law(self, x):
            return self.modulus * x, np.full_like(x, self.modulus)

        def _law_energy(self, x):
            return 0.5 * self.modulus * x**2

    gen = _foam_setup(surf, LinearFoam(), area)
    assert gen.nonlinear
    rc = respond(gen, x, np.zeros(3), state)
    assert np.array_equal(rc.active, rb.active)
    assert np.allclose(rc.force, rb.force, rtol=1e-12, atol=1e-14)
    assert np.allclose(rc.K, rb.K, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------------------- a block
N_LOAD = 5.0


def test_block_on_the_crushable_foam_settles_at_the_laws_inverse():
    """The Winkler block of tests/test_contact_friction.py on a crushable foam: node 0 pressed by 5 N
    on 250 mm² of a 10 mm foam (E 0.05 MPa, plateau 0.01 MPa, ε_D 0.9) settles where A σ(δ/t) = N:
    σ = 0.02 MPa, twice the plateau, at about ε_D (a linear foam would be at 4 mm)."""
    from scipy.optimize import brentq

    from kiriskin.sim.bc import NodalLoad, Support
    from kiriskin.sim.laws import linear
    from kiriskin.sim.model import Model

    nodes = np.array([[0, 0, 0.0], [-10, 0, 0], [0, 0, 10.0]])
    m = Model(nodes=nodes, bars=[[0, 1], [0, 2]], bar_area=[100.0, 1e-3], bar_modulus=1.0,
              hinges=np.zeros((0, 4)), hinge_k=[], hinge_rest=[], hinge_length=[], hinge_law=[], bar_law=linear)
    bcs = [Support([1]), Support([2]), Support([0], "y"), NodalLoad([0], "z", -N_LOAD)]
    foam = CrushableFoam(thickness=10.0, modulus=0.05, plateau=0.01, densification_strain=0.9)
    area = 250.0
    c = Contact(surface=Plane(point=(0, 0, 0), normal=(0, 0, 1)), nodes=[0], foundation=foam, area=area)
    h = run_steps(m, bcs, [Step(increments=8)], contact=c, stepping=CONTACT.with_(max_move=100.0))
    assert h.completed, h.message
    delta = h.max_penetration[-1]
    # the foam carries the normal force at its penetration ...
    assert float(foam.force(area, delta)) == pytest.approx(h.normal_N[-1], rel=1e-9)
    # ... the load (less the weak bar's 1e-4 N/mm) ...
    assert h.normal_N[-1] == pytest.approx(N_LOAD, rel=1e-3)
    # ... at the law's inverse δ = t σ⁻¹(N/A) (a bracketing root of the law)
    eps = brentq(lambda e: float(foam.stress(e)) - N_LOAD / area, 0.0, CRUSH_LIMIT, xtol=1e-14)
    assert delta == pytest.approx(10.0 * eps, rel=1e-3)
    assert 0.85 < eps < 0.95
    assert h.max_penetration.max() < 10.0  # the thickness is never reached
    # the initial stiffness E A / t sets the contact's κ (and the tangential penalty from it)
    s = c.setup(m)
    assert np.array_equal(s.kappa, foam.stiffness([area])) and np.array_equal(s.kt, s.kappa)


# ---------------------------------------------------------------------------------------------- tabulated
def _write(path: Path, rows, header="strain,stress_MPa") -> Path:
    path.write_text((header + "\n" if header else "") + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def test_a_curve_of_the_crushable_law_reads_back_within_the_interpolation_tolerance(tmp_path):
    e = np.round(np.arange(0.0, 0.9 + 1e-9, 0.005), 6)
    p = _write(tmp_path / "curve.csv", zip(e.tolist(), FOAM.stress(e).tolist()))
    t = TabulatedFoam.from_csv(p, thickness=FOAM.thickness)
    x = np.linspace(0.0, 0.9, 5001)
    assert np.max(np.abs(t.stress(x) - FOAM.stress(x))) < INTERPOLATION_TOL * FOAM.plateau
    assert t.modulus == pytest.approx(FOAM.modulus, rel=INTERPOLATION_TOL * 10)
    # monotone, C¹ at the last point, diverging past it; slope and energy are derivatives
    y = np.r_[np.linspace(0, 0.998, 5000), 1.0, 1.3]
    assert np.all(np.diff(t.stress(y)) > 0)
    eL = 0.9
    assert float(t.tangent(eL + 1e-12)) == pytest.approx(float(t.tangent(eL - 1e-12)), rel=1e-6)
    assert float(t.stress(CRUSH_LIMIT)) > 10 * float(t.stress(eL))
    h = 1e-7
    z = np.linspace(1e-3, 0.998, 400)
    assert np.max(np.abs((t.stress(z + h) - t.stress(z - h)) / (2 * h) / t.tangent(z) - 1)) < LAW_FD_TOL
    assert np.max(np.abs((t.strain_energy(z + h) - t.strain_energy(z - h)) / (2 * h) / t.stress(z) - 1)) < LAW_FD_TOL
    # the origin is prepended when the curve starts past it
    t2 = TabulatedFoam.from_csv(_write(tmp_path / "no_origin.csv", [(0.1, 0.05), (0.5, 0.1), (0.8, 0.3)], header=""),
                                thickness=5.0)
    assert t2.strains[0] == 0.0 and t2.stresses[0] == 0.0 and len(t2.strains) == 4
    assert "no_origin.csv" in t2.describe()


@pytest.mark.parametrize("rows, column, condition", [
    ([(0, 0), (0.1, 0.05), (0.2, 0.04), (0.5, 0.2)], "stress (column 2)", "strictly increasing"),
    ([(0, 0), (0.2, 0.05), (0.1, 0.06), (0.5, 0.2)], "strain (column 1)", "strictly increasing"),
    ([(0, 0), (0.1, -0.05), (0.5, 0.2)], "stress (column 2)", ">= 0"),
    ([(0, 0), (0.1, "nan"), (0.5, 0.2)], "stress (column 2)", "finite"),
    ([(0, 0), ("inf", 0.1), (0.5, 0.2)], "strain (column 1)", "finite"),
    ([(0, 0), (0.1, 0.05)], "strain, stress", "at least 3 points"),
    ([(0, 0.01), (0.1, 0.05), (0.5, 0.2)], "stress (column 2)", "stress 0 at strain 0"),
    ([(0, 0), (0.1, 0.05), (1.0, 0.2)], "strain (column 1)", "last strain"),
    ([(0, 0), (0.1, "abc"), (0.5, 0.2)], "stress (column 2)", "a number"),
    ([(0, 0), (0.1, 0.05, 3), (0.5, 0.2)], "line 3", "two columns"),
])
def test_csv_errors_name_the_file_the_column_and_the_condition(tmp_path, rows, column, condition):
    p = _write(tmp_path / "bad_curve.csv", rows)
    with pytest.raises(KiriskinError) as exc:
        TabulatedFoam.from_csv(p, thickness=6.0)
    msg = str(exc.value)
    assert str(p) in msg and column in msg and condition in msg, msg

# ---------------------------------------------------------------------------------------------- docs
def test_the_contact_pages_foundation_example_runs_as_written(capsys):
    doc = Path(__file__).resolve().parent.parent / "docs" / "contact.md"
    text = doc.read_text(encoding="utf-8")
    section = text[text.index("## Foundations"):]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)[:1]
    scope: dict = {}
    exec(compile(code, str(doc), "exec"), scope)  # noqa: S102 - the documented example itself
    h, foam, area = scope["h"], scope["foam"], scope["area"]
    assert h.completed
    assert float(foam.force(area, h.max_penetration[-1])) == pytest.approx(h.normal_N[-1], rel=1e-9)
    printed = [float(v) for v in re.findall(r"(\d+\.\d+) mm", capsys.readouterr().out)]
    assert len(printed) == 2 and printed[0] == pytest.approx(printed[1], abs=2e-3), printed
