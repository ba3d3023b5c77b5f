"""The Pasternak foam (kiriskin.sim.contact.pasternak): its Winkler limit, a rigid punch against the
closed form, the complementarity problem against non-negative least squares, the coupled tangent
against finite differences, and a plate settling on it through the contact driver."""

from __future__ import annotations

import numpy as np
import pytest
from _contact_fd import anchors_around, surfaces
from scipy.special import k0, k1

from kiriskin.errors import AnalysisError, KiriskinError
from kiriskin.sim.contact import Contact, ContactState, Pasternak, Plane, Step, Winkler, respond, run_steps
from kiriskin.sim.contact.law import ContactSetup
from kiriskin.sim.contact.pasternak import compliance, in_plane, solve

FOAM = Pasternak(thickness=6.0, modulus=0.25, shear_modulus=0.1)  # ℓ = 2.19 mm
#: The punch's total force against the closed form, at 20 and at 40 lattice points across its diameter
#: (measured 1.3 % and 0.55 % below it for R = 5 mm).
PUNCH_TOL = {20: 0.02, 40: 0.008}
#: The coupled tangent against central differences, relative to each point's largest entry.
TANGENT_TOL = 1e-6
FD_STEP = 1e-6
#: Forces of the complementarity problem against non-negative least squares (relative).
LCP_TOL = 1e-8


def _disc(R: float, n: int):
    h = 2 * R / n
    g = (np.arange(n) + 0.5) * h - R
    X, Y = np.meshgrid(g, g)
    m = X**2 + Y**2 < R**2
    xy = np.c_[X[m], Y[m], np.zeros(m.sum())]
    return xy, np.full(len(xy), np.pi * R**2 / len(xy))


def test_parameters_and_refusals():
    assert FOAM.k == pytest.approx(0.25 / 6.0)
    assert FOAM.shear_layer == pytest.approx(0.1 * 6.0 / 3.0)
    assert FOAM.spread == pytest.approx(6.0 * np.sqrt(0.1 / 0.75))
    assert FOAM.coupled and FOAM.linear and not Winkler(6.0, 0.25).coupled
    for kw in (dict(shear_modulus=0.0), dict(shear_modulus=-1.0), dict(modulus=float("nan"))):
        with pytest.raises(KiriskinError, match=list(kw)[0]):
            Pasternak(**{**dict(thickness=6.0, modulus=0.25, shear_modulus=0.1), **kw})
    with pytest.raises(AnalysisError, match="coupled"):
        FOAM.force([1.0], [0.5])
    assert "Pasternak" in FOAM.describe() and "spread 2.19 mm" in FOAM.describe()
    # a shear layer so stiff that the points sink as one: a clear error, naming the spread
    rigid = Pasternak(thickness=6.0, modulus=0.25, shear_modulus=1e300)
    with pytest.raises(AnalysisError, match="not positive definite.*spread 6.93e\\+150 mm"):
        rigid.forces(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.ones(2), np.array([0.5, 0.2]))


def test_without_shear_the_foam_is_the_winkler_layer():
    """As G → 0 the compliance is diag(1/(k A)) up to the discs' edge term ℓ/a, and the forces are Winkler's."""
    rng = np.random.default_rng(2)
    xy = np.c_[rng.uniform(-20, 20, (60, 2)), np.zeros(60)]
    area = rng.uniform(0.5, 4.0, 60)
    delta = rng.uniform(-0.5, 1.0, 60)
    weak = Pasternak(thickness=6.0, modulus=0.25, shear_modulus=1e-12)
    a = np.sqrt(area / np.pi)
    C = compliance(weak, xy, area)
    assert np.abs(C * (weak.k * area)[:, None] - np.eye(60)).max() < 2 * weak.spread / a.min()
    f = weak.forces(xy, area, delta)
    w = Winkler(thickness=6.0, modulus=0.25).force(area, delta)
    assert np.allclose(f, w, rtol=2 * weak.spread / a.min(), atol=0)


@pytest.mark.parametrize("R", [2.0, 5.0])
def test_rigid_punch_converges_to_the_closed_form(R):
    """A rigid flat circular punch pressed by δ into the Pasternak layer: inside w = δ, outside
    w = δ K0(r/ℓ)/K0(R/ℓ), so F = δ (k π R² + 2π R G_p K1(R/ℓ)/(ℓ K0(R/ℓ)))."""
    ell, Gp, k = FOAM.spread, FOAM.shear_layer, FOAM.k
    delta = 0.7
    exact = delta * (k * np.pi * R**2 + 2 * np.pi * R * Gp / ell * k1(R / ell) / k0(R / ell))
    errs = []
    for n, tol in PUNCH_TOL.items():
        xy, area = _disc(R, n)
        F = FOAM.forces(xy, area, np.full(len(xy), delta)).sum()
        errs.append(abs(F / exact - 1))
        assert errs[-1] < tol, (n, F / exact)
    assert errs[1] < errs[0]
    # the shear layer's share is real: the Winkler layer alone carries k π R² δ
    assert exact > 1.3 * k * np.pi * R**2 * delta


def test_complementarity_and_the_dip_beside_a_pressed_point():
    """A point beside a deeply pressed one, penetrating the undeformed foam a little, clears the foam
    its neighbour depresses; the solution is the non-negative least-squares minimiser of ½PᵀCP − δᵀP."""
    from scipy.linalg import cholesky, solve_triangular
    from scipy.optimize import nnls

    xy = np.array([[0.0, 0, 0], [1.0, 0, 0], [30.0, 0, 0]])
    area = np.full(3, 1.0)
    delta = np.array([1.0, 0.05, 0.05])
    s = solve(FOAM, xy, area, delta)
    assert s.active.tolist() == [True, False, True]
    w = compliance(FOAM, xy, area) @ s.force
    assert w[1] > delta[1] and np.allclose(w[s.active], delta[s.active], rtol=1e-12)
    # random scatter: against NNLS
    rng = np.random.default_rng(4)
    xy = np.c_[rng.uniform(0, 12, (80, 2)), np.zeros(80)]
    area = rng.uniform(0.3, 1.5, 80)
    delta = rng.normal(0.0, 0.5, 80)
    s = solve(FOAM, xy, area, delta)
    c = delta > 0
    C = compliance(FOAM, xy[c], area[c])
    L = cholesky(C, lower=True)
    ref = nnls(L.T, solve_triangular(L, delta[c], lower=True))[0]
    assert np.allclose(s.force[c], ref, rtol=LCP_TOL, atol=LCP_TOL * ref.max())
    assert np.all(s.force[~c] == 0) and 0 < s.active.sum() < c.sum()
    # any starting active set gives the same forces
    for guess in (np.zeros(80, bool), np.ones(80, bool), rng.random(80) < 0.5):
        assert np.allclose(solve(FOAM, xy, area, delta, guess=guess).force, s.force, rtol=1e-10, atol=1e-14)
    # the foam's energy is ½ P·δ, the minimum of the complementarity problem's energy
    e = FOAM.stored_energy(xy, area, delta)
    assert e == pytest.approx(0.5 * np.dot(s.force, np.maximum(delta, 0)), rel=1e-12)


PLANE = Plane(point=(0.3, -0.2, 1.0), normal=(0.2, -0.1, 1.0))
SURFACES = surfaces(PLANE, wavelength=6.0, correlation=3.0)


def _cluster(surf, rng, n=9):
    """``n`` points within a few ℓ of each other, 0.2–0.8 mm deep into the undeformed foam."""
    t1, t2, nrm = PLANE.frame
    s = rng.uniform(-3, 3, size=(n, 2))
    depth = rng.uniform(0.2, 0.8, n)
    x = PLANE.point + s[:, :1] * t1 + s[:, 1:] * t2
    for _ in range(50):
        g, G, _ = surf.gap(x)
        x = x - ((g + depth) / (G @ nrm))[:, None] * nrm
    return x


def _full_tangent(r):
    """The blocks of -∂f/∂x (n_a, n_a, 3, 3): ``K`` on the diagonal, ``coupling`` off it."""
    full = r.coupling.copy()
    own = np.arange(len(full))
    full[own, own] = r.K
    return full


@pytest.mark.parametrize("name", list(SURFACES))
@pytest.mark.parametrize("regime", ["stick", "slip", "slip-kinetic"])
def test_coupled_tangent_matches_finite_differences(name, regime):
    surf = SURFACES[name]
    rng = np.random.default_rng(7)
    x = _cluster(surf, rng)
    n = len(x)
    area = np.full(n, 1.0)
    kt = 2e3
    c = Contact(surface=surf, nodes=np.arange(n), mu=0.4, mu_kinetic=0.3, foundation=FOAM, area=area,
                tangential_penalty=kt)
    setup = ContactSetup(c, np.arange(n), FOAM.stiffness(area), np.full(n, kt), area=area)
    off = np.array([0.05, -0.02, 0.01])
    x = x + off
    anchor = anchors_around(PLANE, x - off, 1e-6 if regime == "stick" else 5e-3, rng)
    state = ContactState(anchor, np.full(n, regime == "slip-kinetic"), np.zeros(n))
    r = respond(setup, x, off, state)
    ia = np.flatnonzero(r.active)
    assert len(ia) >= 3 and r.coupling is not None
    if regime == "stick":
        assert not r.slip.any()
    else:
        assert r.slip[ia].all()
    full = _full_tangent(r)
    # the scale is the coupling's (between different points), not the tangential penalty's (2e3 N/mm)
    between = full.copy()
    between[np.arange(len(ia)), np.arange(len(ia))] = 0.0
    scale = np.abs(between).max()
    assert scale > 1e-4 * np.abs(full).max()
    # central differences, point by point and axis by axis (the active set and the slip fixed)
    for col, i in enumerate(ia):
        for j in range(3):
            e = np.zeros((n, 3))
            e[i, j] = FD_STEP
            rp = respond(setup, x + e, off, state, tangent=False)
            rm = respond(setup, x - e, off, state, tangent=False)
            assert np.array_equal(rp.active, r.active) and np.array_equal(rp.slip, r.slip)
            fd = -(rp.force - rm.force)[ia] / (2 * FD_STEP)
            err = np.abs(full[:, col, :, j] - fd).max(axis=1)
            own = err[col] / np.abs(full[col, col]).max()  # the point's own block: its own scale
            err[col] = 0.0
            assert err.max() < TANGENT_TOL * scale and own < TANGENT_TOL, (i, j, err.max() / scale, own)


@pytest.mark.parametrize("anchor_shift", [0.0, 5.0])
def test_driver_tangent_with_the_coupled_foam_is_the_residuals_derivative(anchor_shift):
    """The reduced tangent with a Pasternak foam (the contact blocks and the coupling between points,
    through the facet points' interpolation and the cell's periodic ties) against central differences
    of the residual along a random direction: in stick and in slip."""
    from dataclasses import replace

    from kiriskin import catalogue
    from kiriskin.friction.strip import StripSetup, _contact, opened_cell, stack
    from kiriskin.sim.contact import driver as D

    strip = stack([opened_cell(catalogue.get("AP"), 0.3)])
    contact, _ = _contact(StripSetup(), strip)
    contact = replace(contact, foundation=FOAM)
    sy = D._System(strip.model, strip.bcs, [D.Step()], contact, None, None)
    st = sy.setup.initial_state(strip.model.nodes, np.zeros(3))
    st = ContactState(st.anchor - [anchor_shift, 0.0, 0.0], st.sliding, st.lam)
    off = np.array([0.0, 0.0, -0.6])
    ev = sy.evaluate(sy.q0, 0.0, sy.zp0, off, st)
    assert ev.contact.active.sum() >= 4 and ev.contact.coupling is not None
    assert ev.contact.slip[ev.contact.active].any() == (anchor_shift > 0)  # 8 of 10 points slip
    dq = np.random.default_rng(1).normal(size=len(sy.q0))
    h = 1e-6
    rp = sy.evaluate(sy.q0 + h * dq, 0.0, sy.zp0, off, st, tangent=False)
    rm = sy.evaluate(sy.q0 - h * dq, 0.0, sy.zp0, off, st, tangent=False)
    assert np.array_equal(rp.contact.active, ev.contact.active)
    assert np.array_equal(rp.contact.slip, ev.contact.slip)
    # the contact's part of the tangent (the folded cell's elements are not smooth at the reference)
    Kc = ev.K - sy.problem.reduced.matrix(ev.kb, ev.kh)
    fd = -sy.TT @ (rp.f_c - rm.f_c) / (2 * h)
    Kdq = Kc @ dq
    assert np.abs(Kdq - fd).max() < TANGENT_TOL * np.abs(Kdq).max()
    # without the coupling the tangent is measurably wrong (the test sees it)
    uncoupled = Kc - sy._coupling_matrix(ev.contact)
    assert np.abs(uncoupled @ dq - fd).max() > 1e-2 * np.abs(Kdq).max()


def test_a_loaded_grid_settles_into_the_dish_the_closed_form_gives():
    """A 7 × 7 grid of nodes 2 mm apart (held in the plane, joined by bars of negligible stiffness),
    each pressed by 0.02 N into the Pasternak foam: Newton with the coupled tangent converges
    quadratically, every node carries its load, and the depths are ``w = C P`` of the compliance (a
    uniformly loaded patch sinks into a dish, deeper at its centre); on the Winkler layer they would be
    uniform, ``P/(k A)``, deeper than the dish's centre."""
    from kiriskin.sim.bc import NodalLoad, Support
    from kiriskin.sim.contact import CONTACT
    from kiriskin.sim.laws import linear
    from kiriskin.sim.model import Model

    n, h, load = 7, 2.0, 0.02
    g = np.arange(n) * h
    X, Y = np.meshgrid(g, g)
    nodes = np.c_[X.ravel(), Y.ravel(), np.full(n * n, -0.01)]  # 0.01 mm into the foam: active at once
    idx = np.arange(n * n).reshape(n, n)
    bars = np.r_[np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()], np.c_[idx[:-1].ravel(), idx[1:].ravel()]]
    m = Model(nodes=nodes, bars=bars, bar_area=1e-9, bar_modulus=1.0, hinges=np.zeros((0, 4)), hinge_k=[],
              hinge_rest=[], hinge_length=[], hinge_law=[], bar_law=linear)
    allnodes = np.arange(n * n)
    bcs = [Support(allnodes, "xy"), NodalLoad(allnodes, "z", -load)]
    area = np.full(n * n, h * h)
    c = Contact(surface=Plane(point=(0, 0, 0), normal=(0, 0, 1)), nodes=allnodes, foundation=FOAM, area=area)
    hist = run_steps(m, bcs, [Step(increments=2)], contact=c, stepping=CONTACT.with_(max_move=100.0))
    assert hist.completed, hist.message
    assert max(hist.iterations) <= 6
    assert hist.normal_N[-1] == pytest.approx(load * n * n, rel=1e-6)
    depth = 0.01 - np.asarray(hist.z[-1]).reshape(-1, 3)[:, 2]
    w = compliance(FOAM, in_plane(nodes, (0, 0, 1)), area) @ np.full(n * n, load)
    assert np.allclose(depth, w, rtol=1e-5)
    centre, corner = depth[idx[n // 2, n // 2]], depth[idx[0, 0]]
    assert centre > 1.5 * corner
    # the shear layer carries load out beyond the patch: even its centre stays above the Winkler
    # layer's uniform depth (which a patch much wider than ℓ would reach)
    assert centre < load / (FOAM.k * h * h)


def test_the_foams_energy_is_the_potential_of_its_forces_along_the_normal():
    """``½ P·δ`` (the springs' and the shear layer's energy at equilibrium) has, along the surface's normal,
    the gradient ``-f_N``: central differences of moves along it are the normal forces. In the plane its
    gradient is the tilt the law leaves out (pasternak.Solution): nonzero, and summing to zero over the points."""
    rng = np.random.default_rng(11)
    x = _cluster(PLANE, rng, n=12)
    area = rng.uniform(0.5, 1.5, 12)
    nrm = np.asarray(PLANE.normal)

    def energy(xx):
        return FOAM.stored_energy(in_plane(xx, nrm), area, -PLANE.gap(xx)[0])

    c = Contact(surface=PLANE, nodes=np.arange(12), foundation=FOAM, area=area)  # frictionless
    setup = ContactSetup(c, np.arange(12), FOAM.stiffness(area), FOAM.stiffness(area), area=area)
    r = respond(setup, x, np.zeros(3), ContactState(x.copy(), np.zeros(12, bool), np.zeros(12)))
    assert 0 < r.active.sum() < 12 and np.abs(r.normal_force - r.force).max() == 0.0
    h = 1e-6
    t1, _, _ = PLANE.frame
    tilt = np.zeros(12)
    for i in range(12):
        dE = (energy(x + h * np.eye(12)[i][:, None] * nrm) - energy(x - h * np.eye(12)[i][:, None] * nrm)) / (2 * h)
        assert dE == pytest.approx(-float(r.normal_force[i] @ nrm), rel=1e-6, abs=1e-12)
        tilt[i] = (energy(x + h * np.eye(12)[i][:, None] * t1) - energy(x - h * np.eye(12)[i][:, None] * t1)) / (2 * h)
    assert np.abs(tilt).max() > 1e-3 * np.abs(r.normal_force).max()
    assert abs(tilt.sum()) < 1e-6 * np.abs(tilt).max()


def test_the_contact_pages_punch_runs_as_written(capsys):
    import re
    from pathlib import Path

    doc = Path(__file__).resolve().parent.parent / "docs" / "contact.md"
    text = doc.read_text(encoding="utf-8")
    section = text[text.index("### A foam with shear"):]
    code = re.findall(r"```python\n(.*?)```", section, flags=re.S)[0]
    exec(compile(code, str(doc), "exec"), {})  # noqa: S102 - the documented example itself
    out = capsys.readouterr().out
    ratios = [float(v) for v in re.findall(r"N, (\d\.\d+) of the closed form", out)]
    assert len(ratios) == 3 and abs(ratios[2] - 1) < PUNCH_TOL[40] and abs(ratios[1] - 1) < PUNCH_TOL[20]
    assert abs(ratios[2] - 1) < abs(ratios[1] - 1)
