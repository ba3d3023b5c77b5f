"""Surfaces (gap, normal and curvature against finite differences; the random profile's statistics)
and the consistent tangent of the contact law against finite differences, in stick and in slip."""

import numpy as np
import pytest
from _contact_fd import fd_tangent

from kiriskin.sim.contact import (Contact, ContactState, Plane, RandomProfile, RoughPlane, SinusoidalProfile,
                                  respond)
from kiriskin.sim.contact.law import ContactSetup

#: The consistent tangent matches central differences to this relative error (the issue asks 1e-6).
TANGENT_TOL = 1e-6
FD_STEP = 1e-5

PLANE = Plane(point=(0.3, -0.2, 1.0), normal=(0.2, -0.1, 1.0))
SURFACES = {
    "plane": PLANE,
    "sinusoid": RoughPlane(plane=PLANE, profile=SinusoidalProfile(amplitude=0.2, wavelength=2.0, direction=(1, 0.3, 0))),
    "random": RoughPlane(plane=PLANE, profile=RandomProfile(rms=0.1, correlation_length=1.0, seed=3, extent=20.0,
                                                            n_modes=64)),
}


def _points(surf, n, depth, rng):
    """Points at ``depth`` below the surface (g = -depth), scattered in the plane."""
    t1, t2, nrm = PLANE.frame
    s = rng.uniform(-3, 3, size=(n, 2))
    x = PLANE.point + s[:, :1] * t1 + s[:, 1:] * t2
    for _ in range(50):  # Newton on g along the normal
        g, G, _ = surf.gap(x)
        x = x - ((g + depth) / (G @ nrm))[:, None] * nrm
    return x


@pytest.mark.parametrize("name", list(SURFACES))
def test_gap_gradient_and_hessian_match_finite_differences(name):
    surf = SURFACES[name]
    rng = np.random.default_rng(0)
    x = rng.uniform(-2, 2, size=(7, 3))
    off = np.array([0.1, 0.4, -0.2])
    g, G, H = surf.gap(x, off)
    for j in range(3):
        e = np.zeros(3)
        e[j] = FD_STEP
        gp, Gp, _ = surf.gap(x + e, off)
        gm, Gm, _ = surf.gap(x - e, off)
        assert np.allclose((gp - gm) / (2 * FD_STEP), G[:, j], rtol=1e-7, atol=1e-8)
        assert np.allclose((Gp - Gm) / (2 * FD_STEP), H[:, :, j], rtol=1e-6, atol=1e-7)
    # a translated surface: the gap depends on x - offset only
    assert np.allclose(surf.gap(x + off, off)[0], surf.gap(x)[0])


def test_random_profile_statistics():
    p = RandomProfile(rms=0.1, correlation_length=1.0, seed=7, extent=40.0)
    surf = RoughPlane(plane=Plane(), profile=p)
    n = 320
    s = np.arange(n) * (p.extent / n)
    X, Y = np.meshgrid(s, s, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    h = surf.height(pts).reshape(n, n)
    # RMS over one period is exactly the requested one (the amplitudes are scaled to it) ...
    assert np.sqrt(np.mean(h**2)) == pytest.approx(0.1, rel=1e-9)
    assert abs(h.mean()) < 1e-12
    # ... it is periodic with period extent ...
    assert np.allclose(surf.height(pts + [p.extent, 0, 0]), h.ravel(), atol=1e-10)
    # ... and its autocorrelation at lag ℓ is exp(-1) (Gaussian), within the sampling of 256 modes
    lag = int(round(1.0 / (p.extent / n)))
    c = 0.5 * (np.mean(h * np.roll(h, lag, 0)) + np.mean(h * np.roll(h, lag, 1))) / np.mean(h * h)
    assert c == pytest.approx(np.exp(-1.0), abs=0.08)
    # seeded: the same seed gives the same surface, another seed another
    same = RoughPlane(plane=Plane(), profile=RandomProfile(rms=0.1, correlation_length=1.0, seed=7, extent=40.0))
    other = RoughPlane(plane=Plane(), profile=RandomProfile(rms=0.1, correlation_length=1.0, seed=8, extent=40.0))
    assert np.array_equal(same.height(pts[:50]), h.ravel()[:50])
    assert not np.allclose(other.height(pts[:50]), h.ravel()[:50])
    # a changed copy draws its own spectrum (no cache carried over)
    from dataclasses import replace

    moved = RoughPlane(plane=Plane(), profile=replace(p, seed=8))
    assert np.array_equal(moved.height(pts[:50]), other.height(pts[:50]))


def test_sinusoid_height():
    prof = SinusoidalProfile(amplitude=0.2, wavelength=2.0, direction=(1, 0, 0))
    surf = RoughPlane(plane=Plane(point=(0, 0, 30.0), normal=(0, 0, -1.0)), profile=prof)
    x = np.array([[0.0, 0, 29.0], [0.5, 0, 29.0], [1.0, 3.0, 29.0]])
    assert np.allclose(surf.height(x), [0.2, 0.0, -0.2], atol=1e-12)
    assert np.allclose(surf.gap(x)[0], 1.0 - np.array([0.2, 0.0, -0.2]))


def _setup(surf, n, mu=0.4, mu_k=0.3, kappa=1e3, kt=2e3):
    c = Contact(surface=surf, nodes=np.arange(n), mu=mu, mu_kinetic=mu_k, penalty=kappa, tangential_penalty=kt)
    return ContactSetup(c, np.arange(n), np.full(n, kappa), np.full(n, kt))


@pytest.mark.parametrize("name", list(SURFACES))
@pytest.mark.parametrize("regime", ["stick", "slip", "slip-kinetic"])
@pytest.mark.parametrize("method", ["penalty", "augmented"])
def test_consistent_tangent_matches_finite_differences(name, regime, method):
    surf = SURFACES[name]
    rng = np.random.default_rng(1)
    n = 6
    setup = _setup(surf, n)
    x = _points(surf, n, 0.01, rng)
    off = np.array([0.05, -0.02, 0.01])
    x = x + off
    t1, t2, _ = PLANE.frame
    # anchors: a tangential elastic gap of 1e-4 mm (stick: 0.2 N < µ p ~ 4 N) or 0.05 mm (slip: 100 N;
    # large enough that the direction's curvature ~ 1/|gap|² leaves the central differences accurate)
    size = 1e-4 if regime == "stick" else 5e-2
    dirs = rng.normal(size=(n, 2))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    anchor = (x - off) + size * (dirs[:, :1] * t1 + dirs[:, 1:] * t2)
    lam = np.full(n, 3.0) if method == "augmented" else np.zeros(n)
    state = ContactState(anchor, np.full(n, regime == "slip-kinetic"), lam)
    r = respond(setup, x, off, state)
    assert np.all(r.active)
    assert np.all(r.slip == (regime != "stick"))
    # the fixed state must not change between the ± steps
    K_fd = fd_tangent(setup, x, off, state, r.slip, FD_STEP)
    err = np.abs(r.K - K_fd).max() / np.abs(r.K).max()
    assert err < TANGENT_TOL, err
    if regime != "stick":
        # slip: the tangent is unsymmetric (why the solve takes the LU)
        asym = np.abs(r.K - np.transpose(r.K, (0, 2, 1))).max() / np.abs(r.K).max()
        assert asym > 1e-4
        # the friction sits on the kinetic cone
        assert np.allclose(np.linalg.norm(r.friction, axis=1), 0.3 * r.pressure, rtol=1e-12)


def test_friction_is_tangent_to_the_local_surface():
    surf = SURFACES["sinusoid"]
    rng = np.random.default_rng(2)
    setup = _setup(surf, 5)
    x = _points(surf, 5, 0.02, rng)
    state = ContactState(x + rng.normal(scale=0.01, size=x.shape), np.zeros(5, bool), np.zeros(5))
    r = respond(setup, x, np.zeros(3), state)
    _, G, _ = surf.gap(x)
    assert np.allclose(np.sum(r.friction * G, axis=1), 0.0, atol=1e-10)
    assert np.allclose(np.cross(r.normal_force, G), 0.0, atol=1e-10)


def test_vectorised_response_equals_one_node_at_a_time():
    surf = SURFACES["random"]
    rng = np.random.default_rng(4)
    n = 8
    setup = _setup(surf, n)
    x = _points(surf, n, 0.01, rng)
    x[::3] += PLANE.normal * 0.05  # some nodes out of contact
    state = ContactState(x + rng.normal(scale=3e-3, size=x.shape), np.zeros(n, bool), np.zeros(n))
    r = respond(setup, x, np.zeros(3), state)
    assert 0 < r.active.sum() < n and r.slip.any()
    for i in range(n):
        one = _setup(surf, 1)
        ri = respond(one, x[i:i + 1], np.zeros(3), ContactState(state.anchor[i:i + 1], state.sliding[i:i + 1],
                                                               state.lam[i:i + 1]))
        assert np.allclose(ri.force[0], r.force[i], rtol=1e-12, atol=1e-12)


def test_candidate_margin_changes_nothing_but_the_work():
    """On a rough plane with ``candidates`` only the nodes whose gap's lower bound ``plane gap - Σ|a|``
    lets them press (below 0: no multipliers here) evaluate the profile; the others keep the lower
    bound as their gap and get no force."""
    from dataclasses import replace

    surf = SURFACES["random"]
    rng = np.random.default_rng(5)
    n = 12
    setup = _setup(surf, n)
    x = _points(surf, n, 0.01, rng)
    x[::2] += PLANE.normal * rng.uniform(0.05, 3.0, size=(n + 1) // 2)[:, None]
    state = ContactState(x + rng.normal(scale=3e-3, size=x.shape), np.zeros(n, bool), np.zeros(n))
    full = respond(setup, x, np.zeros(3), state)
    cut = respond(replace(setup, candidates=True), x, np.zeros(3), state)
    assert np.array_equal(full.active, cut.active) and full.active.sum() >= n // 2
    assert np.array_equal(full.force, cut.force) and np.array_equal(full.K, cut.K)
    far = cut.gap != full.gap
    assert far.any()
    assert np.all(cut.gap[far] <= full.gap[far]) and np.all(cut.gap[far] >= 0.0)


@pytest.mark.parametrize("anchor_shift", [0.0, 5.0])
def test_contact_blocks_scattered_into_the_tangent_equal_the_sparse_product(anchor_shift):
    """The driver adds the contact nodes' 3 × 3 blocks into the reduced tangent's own pattern by one
    scatter (periodic ties included): the same matrix as ``K + Tᵀ K_c T`` by sparse products, in
    stick (anchors where the nodes are) and in slip (anchors 5 mm away)."""
    from kiriskin import catalogue
    from kiriskin.friction.strip import StripSetup, _contact, opened_cell, stack
    from kiriskin.sim.contact import driver as D

    cells = [opened_cell(catalogue.get(n), 0.3) for n in ("AP", "SN")]
    strip = stack(cells)
    contact, _ = _contact(StripSetup(), strip)
    sy = D._System(strip.model, strip.bcs, [D.Step()], contact, None, None)
    assert sy.contact_scatter is not None
    st = sy.setup.initial_state(strip.model.nodes, np.zeros(3))
    st = ContactState(st.anchor - [anchor_shift, 0.0, 0.0], st.sliding, st.lam)
    ev = sy.evaluate(sy.q0, 0.0, sy.zp0, np.array([0.0, 0.0, -0.6]), st)
    assert ev.contact.active.sum() >= 4 and (ev.contact.slip[ev.contact.active].all() == (anchor_shift > 0))
    ref = sy.problem.reduced.matrix(ev.kb, ev.kh) + sy._contact_matrix(ev.contact)
    scale = abs(ref).max()
    assert abs(ev.K - ref).max() <= 1e-14 * scale


def test_contact_scatter_found_point_by_point_is_the_one_of_all_points():
    """The scatter of the contact blocks is found for a point when it is first active: the same
    contributions, in the same order, as found for all points at once; and a pattern that lacks
    one contribution's entry is found out before any point is active (the sparse product's route)."""
    from types import SimpleNamespace

    import scipy.sparse as sp

    from kiriskin import catalogue
    from kiriskin.friction.strip import StripSetup, _contact, opened_cell, stack
    from kiriskin.sim.contact import driver as D

    strip = stack([opened_cell(catalogue.get("AP"), 0.3)])
    contact, _ = _contact(StripSetup(), strip)
    sy = D._System(strip.model, strip.bcs, [D.Step()], contact, None, None)
    red = sy.problem.reduced
    sc = D._ContactScatter.build(sy.Tc, red)
    n = sc.Tc.shape[1]
    keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(red.indptr)) * n + red.indices
    node, entry, w, pos = D._contact_scatter(sc.Tc, keys)  # all points at once
    rng = np.random.default_rng(0)
    for pts in (np.sort(rng.choice(sy.setup.n, 50, replace=False)), np.arange(0, sy.setup.n, 7)):
        at, ww, p = sc.of(pts)
        sel = np.isin(node, pts)
        assert np.array_equal(pts[at // 9], node[sel]) and np.array_equal(at % 9, entry[sel])
        assert np.array_equal(ww, w[sel]) and np.array_equal(p, pos[sel])
    # drop one entry that a contribution needs: no scatter (found before any point is active)
    col = np.searchsorted(red.indptr, pos[len(pos) // 2], side="right") - 1
    row = red.indices[pos[len(pos) // 2]]
    K = sp.csc_matrix((np.ones(red.nnz), red.indices, red.indptr), shape=(n, n))
    K[row, col] = 0.0
    K.eliminate_zeros()
    K.sort_indices()
    assert K.nnz == red.nnz - 1
    assert D._ContactScatter.build(sy.Tc, SimpleNamespace(indptr=K.indptr, indices=K.indices)) is None


def _limit_every_point(sy, dq, ev):
    """The step limit with every contact point tested (the driver interpolates only those near enough),
    and whether a point landed."""
    from kiriskin.sim.contact import driver as D

    du = sy.Tu @ dq
    move = np.zeros(sy.n_blocks)
    np.maximum.at(move, sy.node_block, np.max(np.abs(du.reshape(-1, 3)), axis=1))
    s = np.where(move > sy.max_move, sy.max_move / np.where(move > 0, move, 1.0), 1.0)
    c, cs = ev.contact, sy.setup
    dup = cs.points(du.reshape(-1, 3))
    floor = -D.CONTACT_LANDING * sy.max_move
    pb = sy.node_block[cs.anchor_nodes]
    out = ~c.active & (c.gap - np.minimum(s[pb], 1.0) * np.linalg.norm(dup, axis=1) < floor)
    need = np.zeros(0, bool)
    if np.any(out):
        x = cs.points(sy.model.nodes + ev.z[: sy.nu].reshape(-1, 3))[out]
        g, G, _ = cs.contact.surface.gap(x, ev.offset, hessian=False)
        dg = np.sum(G * dup[out], axis=1)
        b = pb[out]
        need = (g + s[b] * dg < floor) & (dg < 0)
        if np.any(need):
            land = np.full(sy.n_blocks, np.inf)
            np.minimum.at(land, b[need], (floor - g[need]) / dg[need])
            s = np.maximum(np.minimum(s, land), 0.0)
    return dq * np.minimum(s, 1.0)[sy.dof_block], bool(need.any())


def test_step_limit_tests_only_the_points_that_may_land():
    """The step limit interpolates the moves of the contact points only where a bound of the move could
    carry them through the floor: the same limited step, to the last bit, as testing every point, on
    steps from tiny to large (points landing or not)."""
    from kiriskin import catalogue
    from kiriskin.friction.strip import StripSetup, _contact, opened_cell, stack
    from kiriskin.sim.contact import driver as D

    cells = [opened_cell(catalogue.get(n), 0.3) for n in ("AP", "SN")]
    strip = stack(cells)
    contact, _ = _contact(StripSetup(), strip)
    blocks = np.repeat(np.arange(2), [c.model.n_nodes for c in cells])
    sy = D._System(strip.model, strip.bcs, [D.Step()], contact, None, blocks)
    st = sy.setup.initial_state(strip.model.nodes, np.zeros(3))
    ev = sy.evaluate(sy.q0, 0.0, sy.zp0, np.array([0.0, 0.0, -0.3]), st)
    assert ev.contact.active.any() and not ev.contact.active.all()
    rng = np.random.default_rng(2)
    landed = 0
    for scale in (1e-6, 1e-3, 0.05, 0.3, 3.0):
        for _ in range(4):
            dq = scale * rng.standard_normal(len(sy.q0))
            (ref, land), got = _limit_every_point(sy, dq, ev), sy.limit(dq, ev)
            assert np.array_equal(got, ref)
            landed += land
    assert landed >= 4
