"""Frictional contact: a pressed node dragged through a spring (Coulomb's law, stick/slip, reversal,
energy), penalty and augmented-Lagrangian gaps, and stick-slip with µs > µk."""

import logging

import numpy as np
import pytest

from kiriskin.errors import KiriskinError
from kiriskin.sim.bc import NodalLoad, Support
from kiriskin.sim.contact import CONTACT, Contact, Dynamics, Inertia, Plane, Step, run_branches, run_steps
from kiriskin.sim.laws import linear
from kiriskin.sim.model import Model
from kiriskin.sim.imperfection import Shape

#: Coulomb's law is met to this relative error (the issue asks for 1 %).
MU_TOL = 0.01
#: Energy balances (trapezoidal work along the recorded path) to this relative error.
ENERGY_TOL = 2e-3

N_LOAD = 5.0
SPRING_EA = 100.0  # bar 0-1 of length 10: k_s = 10 N/mm
KAPPA = 1e4


def block(*, vertical_ea=1.0):
    """Node 0 on the plane z = 0, pushed down by N_LOAD; a spring (bar 0-1) to the driver node 1 at
    x = -10; a weak vertical bar 0-2 to a fixed node keeps the tangent regular before contact."""
    nodes = np.array([[0, 0, 0.0], [-10, 0, 0], [0, 0, 10.0]])
    m = Model(nodes=nodes, bars=[[0, 1], [0, 2]], bar_area=[SPRING_EA, vertical_ea], bar_modulus=1.0,
              hinges=np.zeros((0, 4)), hinge_k=[], hinge_rest=[], hinge_length=[], hinge_law=[], bar_law=linear)
    bcs = [Support([1]), Support([2]), Support([0], "y"), NodalLoad([0], "z", -N_LOAD)]
    return m, bcs


def plane_contact(mu=0.3, mu_kinetic=None, **kw):
    kw.setdefault("penalty", KAPPA)
    kw.setdefault("tangential_penalty", KAPPA)
    return Contact(surface=Plane(point=(0, 0, 0), normal=(0, 0, 1)), nodes=[0], mu=mu, mu_kinetic=mu_kinetic, **kw)


def test_node_slides_at_mu_n_sticks_below_and_reverses():
    m, bcs = block()
    mu = 0.3
    # k_s = 10 N/mm, µN = 1.5 N: the spring breaks the stick after 0.15 mm of the driver
    steps = [Step(increments=2), Step(move=[(1, "x", 0.1)], increments=4),
             Step(move=[(1, "x", 0.4)], increments=8), Step(move=[(1, "x", -1.0)], increments=20)]
    h = run_steps(m, bcs, steps, contact=plane_contact(mu))
    assert h.completed, h.message
    T = h.tangential_N[:, 0]
    N = h.normal_N
    assert np.allclose(N[2:], N_LOAD, rtol=1e-3)  # the weak vertical bar takes a few µN
    stick = h.step == 1
    # below µN: stuck, the friction balances the spring (F = k_s Δ) and nothing slides
    spring = h.reaction(1, "x")  # the force the driver exerts on the spring
    assert all(len(s) == 0 for s, k in zip(h.sliding, stick) if k)
    assert np.allclose(T[stick], -spring[stick], rtol=1e-6)
    assert np.all(np.abs(T[stick]) < mu * N[stick])
    slide = np.array([len(s) == 1 for s in h.sliding])
    up = slide & (h.step == 2)
    down = slide & (h.step == 3)
    assert up.sum() >= 3 and down.sum() >= 3
    # sliding: |T| = µN (the surface resists the motion: -x while dragged +x, +x after the reversal)
    assert np.allclose(T[up], -mu * N[up], rtol=MU_TOL)
    assert np.allclose(T[down], mu * N[down], rtol=MU_TOL)
    # the block only moves while it slides, by the driver's travel beyond the elastic range
    x0 = h.z[:, 0]
    assert abs(x0[stick][-1] - x0[1]) < 2 * mu * N_LOAD / KAPPA


@pytest.mark.parametrize("penalty", [KAPPA, 2.5])
def test_friction_work_equals_dissipation(penalty):
    """With a soft normal penalty (2.5 N/mm: the node presses 2 mm into the plane while it sticks) the
    dissipation counts the slip in the tangent plane only (it once counted the pressing too)."""
    m, bcs = block()
    mu = 0.3
    steps = [Step(increments=2), Step(move=[(1, "x", 0.6)], increments=30), Step(move=[(1, "x", -0.9)], increments=45)]
    h = run_steps(m, bcs, steps, contact=plane_contact(mu, penalty=penalty))
    assert h.completed, h.message
    sel = h.step >= 1
    T = h.tangential_N[sel]
    xb = h.z[sel, :3]
    # work done against friction along the block's path (trapezoid), minus the change of the
    # elastic energy stored in the tangential penalty (|t|²/2κt), is what the return mapping dissipates
    w_fric = -np.sum(0.5 * (T[1:] + T[:-1]) * np.diff(xb, axis=0))
    stored = 0.5 * np.sum(T * T, axis=1) / KAPPA
    D = h.dissipation[sel]
    assert D[-1] > 0.5
    assert w_fric - (stored[-1] - stored[0]) == pytest.approx(D[-1] - D[0], rel=ENERGY_TOL)
    # and globally: the driver's work = elastic energy change + dissipation (+ penalty energy)
    fx = h.reaction(1, "x")[sel]
    xd = h.z[sel, 3]
    w_drv = np.sum(0.5 * (fx[1:] + fx[:-1]) * np.diff(xd))
    pen = 0.5 * h.normal_N[sel] ** 2 / penalty + stored
    dz = np.diff(xb[:, 2])
    w_load = -N_LOAD * dz.sum()
    change = (h.energy[sel][-1] - h.energy[sel][0]) + (pen[-1] - pen[0]) + (D[-1] - D[0])
    assert w_drv + w_load == pytest.approx(change, rel=ENERGY_TOL)


def test_penalty_gap_is_n_over_kappa():
    m, bcs = block(vertical_ea=1e-3)
    h = run_steps(m, bcs, [Step(increments=2)], contact=plane_contact(0.0, penalty=500.0))
    assert h.completed
    assert h.max_penetration[-1] == pytest.approx(h.normal_N[-1] / 500.0, rel=1e-9)
    assert h.normal_N[-1] == pytest.approx(N_LOAD, rel=1e-5)


def test_augmented_lagrangian_closes_the_gap():
    m, bcs = block(vertical_ea=1e-3)
    c = plane_contact(0.3, penalty=20.0, method="augmented", gap_tol=1e-5)
    h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", 0.5)], increments=5)], contact=c)
    assert h.completed, h.message
    # the plain penalty would leave N/κ = 0.25 mm
    assert np.all(h.max_penetration[1:] <= 1e-5)
    assert h.max_penetration[-1] > 0
    assert h.normal_N[-1] == pytest.approx(N_LOAD, rel=1e-4)
    assert h.tangential_N[-1, 0] == pytest.approx(-0.3 * h.normal_N[-1], rel=MU_TOL)


def test_stick_slip_drops_by_mu_s_minus_mu_k():
    """A soft spring drags the block: static friction µs·N breaks the stick, the block jumps to where
    the spring carries µk·N and stops (quasi-static: at rest after every increment), reloads,
    jumps again: a saw-tooth of drops (µs - µk)·N, one every (µs - µk)·N/k_s of the driver."""
    m, bcs = block()
    mus, muk = 0.4, 0.3
    k_s = SPRING_EA / 10.0
    travel = 1.0
    n_inc = 200
    h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", travel)], increments=n_inc)],
                  contact=plane_contact(mus, muk))
    assert h.completed, h.message
    drop = (mus - muk) * N_LOAD
    ev = h.slip_events
    # the first slip needs µs N / k_s = 0.2 mm, then one event per (µs-µk) N / k_s = 0.05 mm
    expected = 1 + int((travel - mus * N_LOAD / k_s) / (drop / k_s))
    assert abs(len(ev) - expected) <= 1
    drops = np.array([e[1] for e in ev])
    # the peak is the last stuck increment, at most one increment of spring force below µs N
    assert np.all(drops <= drop * (1 + 1e-3))
    assert np.all(drops >= drop - k_s * travel / n_inc * 1.01)
    assert all(e[2].tolist() == [0] for e in ev)
    peak = np.abs(h.tangential_N[:, 0]).max()
    assert mus * N_LOAD - k_s * travel / n_inc <= peak <= mus * N_LOAD * (1 + 1e-9)


def test_a_node_that_keeps_sliding_stays_on_kinetic_friction():
    """``kinetic_persists``: the block breaks loose at µs N once and then slides on at µk N, increment after
    increment (a body sliding continuously), where every increment at rest gives the saw-tooth above."""
    m, bcs = block()
    mus, muk = 0.4, 0.3
    steps = [Step(increments=2), Step(move=[(1, "x", 1.0)], increments=200)]
    h = run_steps(m, bcs, steps, contact=plane_contact(mus, muk, kinetic_persists=True))
    assert h.completed, h.message
    assert len(h.slip_events) == 1
    T = np.abs(h.tangential_N[:, 0])
    assert T.max() == pytest.approx(mus * N_LOAD, rel=0.01)
    after = np.flatnonzero(T > 0.99 * T.max())[-1] + 2
    assert np.allclose(T[after:], muk * N_LOAD, rtol=MU_TOL)
    saw = run_steps(m, bcs, steps, contact=plane_contact(mus, muk))
    assert len(saw.slip_events) > 10


def test_branches_from_one_trunk_are_the_runs_of_trunk_plus_branch():
    """``run_branches`` solves the trunk once and each branch from its end: every history is the one of
    ``run_steps(trunk + branch)``, to the last bit (the records, the slip events, the step numbers)."""
    m, bcs = block()
    c = plane_contact(0.4, 0.3, kinetic_persists=True)
    trunk = [Step(increments=2), Step(move=[(1, "x", 0.1)], increments=4)]
    branches = [[Step(move=[(1, "x", 0.6)], increments=12)], [Step(move=[(1, "x", -0.6)], increments=12)], []]
    got = run_branches(m, bcs, trunk, branches, contact=c)
    assert len(got) == len(branches)
    for h, b in zip(got, branches):
        ref = run_steps(m, bcs, trunk + b, contact=c)
        assert h.completed and h.n == ref.n
        for key in ("step", "increment", "time", "z", "reactions", "normal_N", "tangential_N", "node_force",
                    "surface_offset", "dissipation", "iterations"):
            assert np.array_equal(getattr(h, key), getattr(ref, key)), key
        assert [s.tolist() for s in h.sliding] == [s.tolist() for s in ref.sliding]
        assert [(t, d, n.tolist()) for t, d, n in h.slip_events] == [(t, d, n.tolist()) for t, d, n in ref.slip_events]
    with pytest.raises(KiriskinError, match="branches"):  # a branch may move only the trunk's moved dofs
        run_branches(m, bcs, trunk, [[Step(move=[(0, "x", 0.1)])]], contact=c)


def test_kinetic_persistence_is_the_overdamped_limit_of_a_slow_drive():
    """Why the drag's quasi-static increments keep a sliding node on kinetic friction: integrated in
    time (HHT-α), the spring-dragged block with a mass and a strong viscous drag (damping ratio 5),
    driven at a speed far below the one its slip would reach, breaks loose at µs N once and then
    slides on at µk N — it never comes to rest, so static friction never re-applies. That is what
    ``kinetic_persists`` gives quasi-statically, and not the saw-tooth of every increment at rest."""
    m, bcs = block()
    mus, muk = 0.4, 0.3
    mass = np.full(3, 1e-3)  # t: with k_s = 10 N/mm, ω = 100 rad/s
    damping = 1000.0  # 1/s: a_M / (2 ω) = 5, overdamped
    travel, duration = 1.0, 20.0  # 0.05 mm/s; a slip's excess (µs - µk) N over a_M m moves at 0.5 mm/s
    steps = [Step(increments=2), Step(move=[(1, "x", travel)], increments=500, dynamic=True, duration=duration,
                                      dynamics=Dynamics(mass_damping=damping))]
    h = run_steps(m, bcs, steps, contact=plane_contact(mus, muk), inertia=Inertia(mass=mass))
    assert h.completed, h.message
    assert len(h.slip_events) == 1
    T = np.abs(h.tangential_N[:, 0])
    assert T.max() == pytest.approx(mus * N_LOAD, rel=MU_TOL)
    after = T[int(np.argmax(T)) + 1:]
    # sliding on: friction at µk N (less the viscous share a_M m V = 0.05 N of the spring's pull, which
    # the friction does not carry: it is the block's own) to Coulomb's tolerance
    np.testing.assert_allclose(after[len(after) // 4:], muk * N_LOAD, rtol=MU_TOL)
    quasi = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", travel)], increments=200)],
                      contact=plane_contact(mus, muk, kinetic_persists=True))
    Tq = np.abs(quasi.tangential_N[:, 0])
    assert len(quasi.slip_events) == 1
    assert Tq[-1] == pytest.approx(after[-1], rel=MU_TOL)


def test_an_increment_the_sliding_state_cannot_follow_is_tried_again_from_rest(monkeypatch):
    """Under kinetic persistence the sliding state is tried first, with cuts but no dynamic crossing; an
    increment it cannot follow is a snap, after which the contacts are at rest: the next attempt starts
    with every node at rest and may cross dynamically (the demo's 5 x 4 AP drag stopped after a dynamic
    crossing of the sliding state that never settled, and took 15 min, before this rule)."""
    import kiriskin.sim.contact.driver as drv
    from kiriskin.sim.problem import SolverError

    real = drv._static_increment
    calls = []

    def first_sliding_fails(sy, cur, target, **kw):
        calls.append((cur.state.sliding.copy(), kw["crossing"]))
        if cur.state.sliding.any() and sum(c[0].any() for c in calls) == 1:
            raise SolverError("stand-in: the sliding state cannot follow")
        return real(sy, cur, target, **kw)

    m, bcs = block()
    steps = [Step(increments=2), Step(move=[(1, "x", 1.0)], increments=40)]
    monkeypatch.setattr(drv, "_static_increment", first_sliding_fails)
    h = run_steps(m, bcs, steps, contact=plane_contact(0.4, 0.3, kinetic_persists=True))
    assert h.completed, h.message
    failed = [i for i, c in enumerate(calls) if c[0].any()][0]
    assert calls[failed][1] is None  # the sliding state: no dynamic crossing
    retry_sliding, retry_crossing = calls[failed + 1]
    assert not retry_sliding.any() and retry_crossing is not None  # then from rest, crossing allowed


def test_equal_coefficients_give_no_slip_events():
    m, bcs = block()
    h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", 1.0)], increments=50)],
                  contact=plane_contact(0.3))
    assert h.completed
    assert h.slip_events == []


def test_newton_is_quadratic_in_slip(caplog):
    m, bcs = block()
    with caplog.at_level(logging.DEBUG, logger="kiriskin.sim.contact.driver"):
        h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", 0.6)], increments=6)],
                      contact=plane_contact(0.3))
    assert any("newton residuals" in r.message for r in caplog.records)
    # an increment that starts sliding: the residual falls quadratically (r_{k+1} <= C r_k²) to the
    # round-off floor, in a few iterations
    n_checked = 0
    for res, s in zip(h.residuals, h.sliding):
        r = np.array(res)
        r = r[r > 1e-12 * r[0]]
        if len(s) and len(r) >= 3:
            assert np.all(r[2:] <= 10.0 * r[1:-1] ** 2 / r[0]), res
            assert len(res) <= 6, res
            n_checked += 1
    assert n_checked >= 3


def test_bad_contact_parameters():
    surf = Plane(point=(0, 0, 0), normal=(0, 0, 1))
    with pytest.raises(KiriskinError, match="mu_kinetic"):
        Contact(surface=surf, mu=0.2, mu_kinetic=0.3)
    with pytest.raises(KiriskinError, match="method"):
        Contact(surface=surf, method="lagrange")
    with pytest.raises(KiriskinError, match="normal"):
        Plane(normal=(0, 0, 0))
    with pytest.raises(KiriskinError, match="increments"):
        Step(increments=0)
    with pytest.raises(KiriskinError, match=r"move\[0\]"):
        Step(move=[(0, "w", 1.0)])


def test_winkler_foundation_penetration_is_the_foam_compression():
    from kiriskin.sim.contact import Winkler, tributary_area
    from kiriskin.sim.model import from_panels

    m, bcs = block(vertical_ea=1e-3)
    w = Winkler(thickness=10.0, modulus=0.05)
    area = 4000.0  # mm²: κ = E A / t = 20 N/mm, δ = 0.25 mm
    c = Contact(surface=Plane(point=(0, 0, 0), normal=(0, 0, 1)), nodes=[0], foundation=w, area=area)
    h = run_steps(m, bcs, [Step(increments=4)], contact=c, stepping=CONTACT.with_(max_move=100.0))
    assert h.completed, h.message
    # pressure E δ / t over the tributary area carries the load
    delta = h.max_penetration[-1]
    assert w.pressure(delta) * area == pytest.approx(h.normal_N[-1], rel=1e-9)
    assert delta == pytest.approx(N_LOAD * 10.0 / (0.05 * area), rel=1e-3)
    # tributary areas of a panel model share each panel among its vertices
    pm = from_panels(np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [3, 0, 0.]]), [[0, 1, 2, 3], [1, 4, 2]])
    a = tributary_area(pm)
    assert a.sum() == pytest.approx(2.5) and a[0] == pytest.approx(0.5) and a[4] == pytest.approx(0.5 / 3)
    with pytest.raises(KiriskinError, match="method"):
        Contact(surface=Plane(), foundation=w, method="augmented")


@pytest.mark.parametrize("mu", [0.0, 0.25])
def test_sliding_over_a_sinusoid_is_the_inclined_plane(mu):
    """A node pressed by N and dragged over ``h = A cos(2πx/λ)`` meets, at the local slope
    ``tan θ = h'(x)``, the inclined-plane resistance ``F = N tan(θ + φ)`` (``tan φ = µ``):
    the normal force leans back by θ, friction adds φ. Frictionless, F averages to zero over a wave."""
    from kiriskin.sim.contact import RoughPlane, SinusoidalProfile

    A, lam = 0.05, 2.0
    surf = RoughPlane(plane=Plane(point=(0, 0, 0), normal=(0, 0, 1)),
                      profile=SinusoidalProfile(amplitude=A, wavelength=lam, direction=(1, 0, 0)))
    m, bcs = block(vertical_ea=1e-4)
    m = m.with_(bar_area=np.array([1e5, 1e-4]))  # a stiff driver spring: the node follows the driver
    x0 = m.nodes.copy()
    x0[:, 2] += A  # on the crest
    m = m.with_(nodes=x0)
    c = Contact(surface=surf, nodes=[0], mu=mu, penalty=1e5, tangential_penalty=1e5)
    n = 40
    h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", lam)], increments=n)], contact=c)
    assert h.completed, h.message
    sel = h.step == 1
    x = m.nodes[0, 0] + h.z[sel, 0]
    slope = -A * 2 * np.pi / lam * np.sin(2 * np.pi * x / lam)
    # the surface's force on the node leans back by θ + φ from the vertical
    Fs = h.surface_force[sel]
    assert np.allclose(-Fs[:, 0] / Fs[:, 2], np.tan(np.arctan(slope) + np.arctan(mu)), rtol=1e-6, atol=1e-9)
    # and the driver pulls with N tan(θ + φ) (to the driver spring's tilt, 0.4 % over the trough)
    F = h.reaction(1, "x")[sel]
    assert np.allclose(F, N_LOAD * np.tan(np.arctan(slope) + np.arctan(mu)), rtol=1e-2, atol=1e-3)
    if mu == 0.0:
        assert abs(np.mean(F)) < 1e-3 * N_LOAD
        assert h.dissipation[-1] == 0.0


def test_dynamic_stick_slip_of_a_spring_driven_block():
    """With inertia (HHT-α) the block overshoots: driver at speed V, spring k, mass m (ω² = k/m).
    Sliding starts at F = µs N; with u the spring's excess over µk N/k, ``u'' = -ω² u``,
    ``u(0) = (µs-µk)N/k``, ``u'(0) = V``; the block stops when its velocity ``V - u'`` vanishes, at
    ``ωt = 2π - 2 atan(u0 ω/V)``, with the spring force ``F_stop = µk N + k u(t)`` (≈ (2µk - µs)N
    for slow drives), then sticks until F is back at µs N: drops ``µs N - F_stop`` and a period
    ``t_slide + (µs N - F_stop)/(k V)``."""
    from kiriskin.sim.contact import Dynamics, slip_events

    m, bcs = block()
    mus, muk = 0.4, 0.3
    k, mass, V = SPRING_EA / 10.0, 1e-3, 1.0
    w = np.sqrt(k / mass)
    u0 = (mus - muk) * N_LOAD / k
    tau = 2 * np.pi - 2 * np.arctan(u0 * w / V)
    F_stop = muk * N_LOAD + k * (u0 * np.cos(tau) + V / w * np.sin(tau))
    drop = mus * N_LOAD - F_stop
    period = tau / w + drop / (k * V)
    duration = 0.32
    steps = [Step(increments=2), Step(move=[(1, "x", 0.15)], increments=5),  # just below µs N
             Step(move=[(1, "x", V * duration)], increments=200, dynamic=True, duration=duration,
                  dynamics=Dynamics(alpha=-0.1))]
    h = run_steps(m, bcs, steps, contact=plane_contact(mus, muk), inertia=Inertia(mass=np.array([mass, 1.0, 1.0])))
    assert h.completed, h.message
    assert h.dynamic[h.step == 2].all()
    # while sliding the friction is kinetic
    sliding = np.array([len(s) == 1 for s in h.sliding]) & (h.step == 2)
    assert np.allclose(-h.tangential_N[sliding, 0], muk * h.normal_N[sliding], rtol=1e-9)
    # the events of the spring force (what a load cell on the driver reads; the friction force also
    # carries the ringing of the stuck block on its tangential penalty)
    F = h.reaction(1, "x")
    ev = slip_events(h.time, np.c_[F, 0 * F, 0 * F], h.sliding)
    assert len(ev) >= 2
    drops = np.array([e[1] for e in ev])
    # dt = 1.6 ms = 2.5 % of 2π/ω: the stop and the break are caught within a step
    assert np.allclose(drops, drop, rtol=0.03)
    assert np.allclose(np.diff([e[0] for e in ev]), period, rtol=0.05)


def test_a_slip_jump_too_long_for_an_increment_is_crossed_dynamically():
    """A soft spring (k = 0.1 N/mm) pulls the block: the slip from µs N to µk N moves it
    (µs - µk) N / k = 5 mm, ten times the largest quasi-static increment move; the increment is
    crossed by damped dynamics and ends at rest with the spring between (2µk - µs) N and µk N."""
    m, bcs = block(vertical_ea=1e-3)
    m = m.with_(bar_area=np.array([1.0, 1e-3]))
    mus, muk = 0.4, 0.3
    h_qs = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", -12.0)], increments=12)], contact=plane_contact(mus, muk), stepping=CONTACT.with_(max_cuts=2), inertia=Inertia(crossing=None))
    assert not h_qs.completed and "max_move" in h_qs.message
    h = run_steps(m, bcs, [Step(increments=2), Step(move=[(1, "x", -12.0)], increments=12)], contact=plane_contact(mus, muk), stepping=CONTACT.with_(max_cuts=2))
    assert h.completed, h.message
    assert h.dynamic.any()
    F = -h.reaction(1, "x")
    i = int(np.flatnonzero(h.dynamic)[0])
    assert F[i - 1] <= mus * h.normal_N[i - 1] * (1 + 1e-9)
    assert (2 * muk - mus) * N_LOAD * 0.999 <= F[i] <= muk * N_LOAD * 1.001
    assert len(h.slip_events) >= 1
    assert (mus - muk) * N_LOAD * 0.5 < h.slip_events[0][1] <= 2 * (mus - muk) * N_LOAD * 1.001


def test_tributary_area_of_a_folded_cell_is_the_panel_by_panel_sum():
    """The vectorised tributary areas (panels grouped by vertex count) equal each panel's own area
    (:func:`kiriskin.sim.model._polygon_area_centroid`) shared by its vertices, on a folded cell."""
    from kiriskin import catalogue
    from kiriskin.sim.contact import tributary_area
    from kiriskin.sim.kirigami import build
    from kiriskin.sim.model import _polygon_area_centroid

    m = build(catalogue.get("AP"), "cell", shape=Shape(imperfection=0.5, seed="mechanism")).model
    ref = np.zeros(m.n_nodes)
    for p in m.panels:
        np.add.at(ref, p, abs(_polygon_area_centroid(m.nodes[p])[0]) / len(p))
    assert len({len(p) for p in m.panels}) > 1
    np.testing.assert_allclose(tributary_area(m), ref, rtol=1e-13, atol=0)


def test_retry_mode_runs_a_failed_increment_again_with_damped_steps(monkeypatch):
    """``damp_cycles="retry"``: an increment that fails with full Newton steps is solved again from
    the same state with damped ones, and the failed attempt leaves no record. Here the full-step
    attempt of every sliding increment is made to fail; the run must equal the damped run, record
    for record."""
    from kiriskin.sim.contact import driver
    from kiriskin.sim.problem import SolverError

    m, bcs = block()
    steps = [Step(increments=2), Step(move=[(1, "x", 0.4)], increments=6)]
    ref = run_steps(m, bcs, steps, contact=plane_contact(0.3), stepping=CONTACT.with_(damping="cycles"))
    assert ref.completed, ref.message
    plain = run_steps(m, bcs, steps, contact=plane_contact(0.3), stepping=CONTACT.with_(damping="retry"))
    assert plain.n == ref.n and np.allclose(plain.tangential_N, ref.tangential_N, rtol=1e-9, atol=1e-12)

    real = driver._static_increment
    tried = []

    def full_steps_fail(sy, cur, target, **kw):
        tried.append(sy.damp_cycles)
        if not sy.damp_cycles and np.any(target[1]):  # a move of the driver
            before = kw["before_jump"]
            before(cur, 0.5)  # the failed attempt records an equilibrium, which must be forgotten
            raise SolverError("full steps refused (stand-in)")
        return real(sy, cur, target, **kw)

    monkeypatch.setattr(driver, "_static_increment", full_steps_fail)
    h = run_steps(m, bcs, steps, contact=plane_contact(0.3), stepping=CONTACT.with_(damping="retry"))
    assert h.completed, h.message
    assert tried.count(True) == 6  # each of the six driver increments was tried again, damped
    assert h.n == ref.n and list(h.step) == list(ref.step)
    assert np.allclose(h.tangential_N, ref.tangential_N, rtol=1e-9, atol=1e-12)
    monkeypatch.setattr(driver, "_static_increment", real)
    with pytest.raises(KiriskinError, match="damping"):
        run_steps(m, bcs, steps, contact=plane_contact(0.3), stepping=CONTACT.with_(damping="sometimes"))


def test_a_moved_tie_reference_carries_its_followers():
    """A Step.move of a RigidTie's reference moves the tied node with it (before, the move set the
    reference's dof alone and left the tied node behind); the reported reaction at the reference plus
    the tied node's balances the support's; a LinearTie follower with an unknown of its own takes its
    share of the move, and its force is reported at the moved dof."""
    from kiriskin.sim.bc import LinearTie, RigidTie

    nodes = np.array([[0, 0, 0.0], [10, 0, 0], [20, 0, 0], [20, 1, 0]])
    m = Model(nodes=nodes, bars=[[0, 1], [1, 2], [1, 3]], bar_area=1.0, bar_modulus=1.0,
              hinges=np.zeros((0, 4), int), hinge_k=[], hinge_rest=[], hinge_length=[], hinge_law=[])
    bcs = (Support(np.array([0])), RigidTie(np.array([3]), 2), Support(np.array([1, 2]), "yz"))
    h = run_steps(m, bcs, [Step(increments=1), Step(move=[(2, "x", 0.5)], increments=2)])
    assert h.completed
    z = np.asarray(h.z)[-1].reshape(-1, 3)
    assert z[2, 0] == pytest.approx(0.5) and z[3, 0] == pytest.approx(0.5) and abs(z[3, 1]) < 1e-12
    assert 0 < z[1, 0] < 0.5
    rd = h.reaction_dofs
    rx = np.asarray(h.reactions)[-1]
    pull = rx[(rd[:, 1] == 0) & np.isin(rd[:, 0], [2, 3])].sum()
    assert pull > 0 and pull == pytest.approx(-rx[(rd[:, 0] == 0) & (rd[:, 1] == 0)].sum(), rel=1e-9)
    # node 3 halfway between nodes 1 and 2 along x (node 1 free): moving node 2 moves node 3 by half as
    # much at once, and half of node 3's bar force is reported at node 2 (the other half is node 1's)
    bcs2 = (Support(np.array([0])), LinearTie(3, ((1, 0.5), (2, 0.5)), "x"), Support(np.array([1, 2, 3]), "yz"))
    h2 = run_steps(m, bcs2, [Step(increments=1), Step(move=[(2, "x", 0.5)], increments=2)])
    z2 = np.asarray(h2.z)[-1].reshape(-1, 3)
    assert z2[3, 0] == pytest.approx(0.5 * (z2[1, 0] + z2[2, 0]), abs=1e-12) and 0 < z2[1, 0] < 0.5
    rd2, r2 = h2.reaction_dofs, np.asarray(h2.reactions)[-1]
    at2 = r2[(rd2[:, 0] == 2) & (rd2[:, 1] == 0)].sum()
    assert at2 == pytest.approx(-r2[(rd2[:, 0] == 0) & (rd2[:, 1] == 0)].sum(), rel=1e-9)


def test_a_point_that_keeps_flipping_between_stick_and_slip_is_latched_onto_kinetic_friction():
    """The driver's latch (``driver._latch``): a point at rest found slipping, then sticking, twice, is put on
    kinetic friction; a point that keeps slipping, one that flips once, one already sliding and one out of
    contact are not touched."""
    from types import SimpleNamespace

    from kiriskin.sim.contact.driver import LATCH_RESTICKS, _latch
    from kiriskin.sim.contact.law import ContactState

    n = 5
    state = ContactState(np.zeros((n, 3)), np.array([False, False, False, True, False]), np.zeros(n))
    active = np.array([True, True, True, True, False])
    # per iteration, which points slip: 0 flips every iteration, 1 flips once, 2 always slips,
    # 3 is sliding already (it flips too), 4 is out of contact
    seq = [[1, 1, 1, 1, 0], [0, 0, 1, 0, 0], [1, 0, 1, 1, 0], [0, 0, 1, 0, 0]]
    slipped = counts = None
    caught = []
    for k, row in enumerate(seq):
        c = SimpleNamespace(slip=np.array(row, bool), active=active)
        slipped, counts, n_caught = _latch(state, c, slipped, counts)
        caught.append(n_caught)
        if k < 2 * LATCH_RESTICKS - 1:
            assert not state.sliding[0], k
    assert LATCH_RESTICKS == 2
    assert caught == [0, 0, 0, 1]
    assert state.sliding.tolist() == [True, False, False, True, False]


def test_a_crossing_whose_moving_polish_fails_is_polished_with_the_points_at_rest(monkeypatch):
    """The 5 × 4 AP drag's crossings creep on friction, and Newton from the creeping state, with the points
    sliding, cycled between active sets at every polish until the crossing gave up after 200 periods
    (docs/notes). Stand-in here: every static solve with a sliding point fails. Without
    ``polish_at_rest`` the crossing cannot end; with it, the polish from rest lands on an equilibrium that
    static friction holds (the spring's pull at most µs N, at rest)."""
    import kiriskin.sim.contact.driver as drv
    from kiriskin.sim.contact import Crossing
    from kiriskin.sim.problem import SolverError

    real = drv._solve_static
    at_rest = []

    def sliding_fails(sy, q, lam, zp, off, state, **kw):
        if state is not None and state.sliding.any():
            raise SolverError("stand-in: Newton cycles with the points sliding")
        at_rest.append(True)
        return real(sy, q, lam, zp, off, state, **kw)

    m, bcs = block(vertical_ea=1e-3)
    m = m.with_(bar_area=np.array([1.0, 1e-3]))
    mus, muk = 0.4, 0.3
    steps = [Step(increments=2), Step(move=[(1, "x", -12.0)], increments=12)]
    contact = plane_contact(mus, muk, kinetic_persists=True)
    monkeypatch.setattr(drv, "_solve_static", sliding_fails)
    stuck = run_steps(m, bcs, steps, contact=contact, stepping=CONTACT.with_(max_cuts=2),
                      inertia=Inertia(crossing=Crossing(polish_at_rest=False, max_periods=5.0)))
    assert not stuck.completed and "stand-in" in stuck.message
    h = run_steps(m, bcs, steps, contact=contact, stepping=CONTACT.with_(max_cuts=2),
                  inertia=Inertia(crossing=Crossing(max_periods=5.0)))
    assert h.completed, h.message
    assert h.dynamic.any() and at_rest
    F = -h.reaction(1, "x")
    i = int(np.flatnonzero(h.dynamic)[0])
    assert (2 * muk - mus) * N_LOAD * 0.999 <= F[i] <= mus * N_LOAD * (1 + 1e-9)
