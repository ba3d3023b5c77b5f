"""Bar and dihedral-spring forces and tangents against central finite differences of the energy."""

import numpy as np
import pytest

from kiriskin.sim.assembly import Assembler, evaluate
from kiriskin.sim.bars import bar_response
from kiriskin.sim.dihedral import dihedral, dihedral_angle
from kiriskin.sim.laws import bend_superlinear, fold_enhanced_linear, linear, ogden, rotational_linear
from kiriskin.sim.model import Model
from kiriskin.sim.imperfection import Shape

RTOL = 1e-6
#: Two exact formulas of the dihedral Hessian agree to this fraction of its largest entry (round-off).
HESSIAN_ROUNDOFF = 1e-12


def _fd_check(energy, force, tangent, x0, h):
    """Central differences: force = dW/dx and tangent = d(force)/dx, relative to their largest entry."""
    n = x0.size
    g_fd = np.empty(n)
    K_fd = np.empty((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        g_fd[i] = (energy(x0 + e) - energy(x0 - e)) / (2 * h)
        K_fd[:, i] = (force(x0 + e) - force(x0 - e)) / (2 * h)
    g, K = force(x0), tangent(x0)
    assert np.max(np.abs(g - g_fd)) <= RTOL * np.max(np.abs(g))
    assert np.max(np.abs(K - K_fd)) <= RTOL * np.max(np.abs(K))
    assert np.allclose(K, K.T, rtol=0, atol=1e-12 * np.max(np.abs(K)))


@pytest.mark.parametrize("law", [ogden, linear])
@pytest.mark.parametrize("seed", range(4))
def test_bar_force_and_tangent_equal_finite_differences(law, seed):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(1, 2, 3))
    x0 = (X + 0.3 * rng.normal(size=X.shape)).ravel()
    A, C0 = np.array([0.7]), np.array([3.0])
    r = lambda x: bar_response(X, x.reshape(1, 2, 3), A, C0, law)  # noqa: E731
    _fd_check(lambda x: r(x).energy.sum(), lambda x: r(x).force[0], lambda x: r(x).stiffness[0], x0, 1e-5)


def test_ogden_law_is_as_published():
    E = np.linspace(-0.3, 0.5, 9)
    W, S, C = ogden(E, 2.0)
    lam = np.sqrt(2 * E + 1)
    assert np.allclose(S, 2.0 / 4 * (lam**3 - lam**-1))
    assert np.allclose(C, 2.0 / 4 * (3 * lam**1 + lam**-3))
    assert np.allclose(W, 2.0 / 4 * ((lam**5 - 1) / 5 - (lam - 1)))
    assert ogden(np.array([0.0]), 2.0)[2][0] == pytest.approx(2.0)  # C(λ = 1) = C0


def _hinge_configs():
    rng = np.random.default_rng(7)
    axis = np.array([[0.0, 0, 0], [1.2, 0.1, -0.05]])
    out = []
    for angle in (np.pi - 1e-4, np.pi + 1e-4, np.pi, 0.4, 2.9, 3.6, 5.8, 6.0):  # near flat, past π, folded
        # wing 3 at +y rotated, wing 4 placed so that the dihedral is `angle`
        w3 = np.array([0.4, 0.9, 0.0])
        c, s = np.cos(np.pi - angle), np.sin(np.pi - angle)
        w4 = np.array([0.7, -0.8 * c, 0.8 * s])
        x = np.vstack([axis, w3, w4]) + 0.02 * rng.normal(size=(4, 3))
        out.append(x)
    for _ in range(4):
        out.append(rng.normal(size=(4, 3)))
    return out


@pytest.mark.parametrize("x", _hinge_configs())
def test_dihedral_gradient_and_hessian_equal_finite_differences(x):
    th, g, H = dihedral(x[None])

    def wrapped(y):
        return dihedral_angle(y.reshape(1, 4, 3))[0]

    h = 1e-6
    gf = np.empty(12)
    Hf = np.empty((12, 12))
    for i in range(12):
        e = np.zeros(12)
        e[i] = h
        d = wrapped(x.ravel() + e) - wrapped(x.ravel() - e)
        gf[i] = (d + np.pi) % (2 * np.pi) - np.pi
        gf[i] /= 2 * h
        Hf[:, i] = (dihedral((x.ravel() + e).reshape(1, 4, 3))[1][0] - dihedral((x.ravel() - e).reshape(1, 4, 3))[1][0]) / (2 * h)
    assert np.max(np.abs(g[0] - gf)) <= RTOL * np.max(np.abs(g))
    assert np.max(np.abs(H[0] - Hf)) <= RTOL * np.max(np.abs(H))


def test_dihedral_is_pi_when_flat_and_covers_both_sides():
    base = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]], float)
    assert dihedral_angle(base[None])[0] == pytest.approx(np.pi)
    up, down = base.copy(), base.copy()
    up[3, 2], down[3, 2] = 0.1, -0.1
    a, b = dihedral_angle(np.stack([up, down]))
    assert (a - np.pi) * (b - np.pi) < 0 and abs(a + b - 2 * np.pi) < 1e-12


@pytest.mark.parametrize("law,theta0", [(fold_enhanced_linear, np.pi), (bend_superlinear, 3.0),
                                        (rotational_linear, 2.5)])
@pytest.mark.parametrize("x", _hinge_configs()[:8])
def test_spring_force_and_tangent_equal_finite_differences(law, theta0, x):
    m = Model(np.vstack([x, [[9.0, 9, 9]]]), np.array([[0, 4]]), [1e-9], [1e-9], np.array([[0, 1, 2, 3]]),
              [1.7], [theta0], [1.3], [0], hinge_laws=(law,))
    asm = Assembler.from_model(m)
    u0 = np.zeros(15)

    def part(u):
        return evaluate(m, asm, u)

    W = lambda u: part(u).energy_hinges.sum()  # noqa: E731
    f = lambda u: part(u).force[:12]  # noqa: E731
    K = lambda u: part(u).tangent.toarray()[:12, :12]  # noqa: E731
    th = dihedral_angle(x[None])[0]
    if law is bend_superlinear and abs(th - theta0) ** (1 / 3) * 4 / 3 < 1e-3:
        pytest.skip("inside the stiffness floor the tangent is not dM/dθ by design")
    _fd_check(lambda y: W(np.append(y, np.zeros(3))), lambda y: f(np.append(y, np.zeros(3))),
              lambda y: K(np.append(y, np.zeros(3))), u0[:12], 1e-6)


def test_enhanced_linear_law_limits_as_published():
    t1, t2 = np.pi / 4, 7 * np.pi / 4
    th = np.array([0.2, 1.0, 6.0])
    W, M, K = fold_enhanced_linear(th, np.pi, 2.0, 0.5)
    assert M[1] == pytest.approx(0.5 * 2.0 * (1.0 - np.pi))
    assert M[0] == pytest.approx(1.0 * ((t1 - np.pi) + np.tan(np.pi * (0.2 - t1) / (2 * t1)) / (np.pi / (2 * t1))))
    assert K[2] == pytest.approx(1.0 / np.cos(np.pi * (6.0 - t2) / (2 * (2 * np.pi - t2))) ** 2)
    # energy is continuous at the limits
    e = 1e-9
    Wl = fold_enhanced_linear(np.array([t1 - e, t1 + e, t2 - e, t2 + e]), np.pi, 2.0, 0.5)[0]
    assert abs(Wl[0] - Wl[1]) < 1e-8 and abs(Wl[2] - Wl[3]) < 1e-8


def test_reduced_assembly_and_ordered_factor_equal_the_sparse_products():
    """One-scatter ``Tᵀ K T`` equals the product of sparse matrices (periodic cell: weights ≠ 1,
    macro strains), and the problem's ordered factor solves ``K x = b`` like plain SuperLU."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from kiriskin import catalogue
    from kiriskin.sim import bc as B
    from kiriskin.sim.assembly import evaluate
    from kiriskin.sim.kirigami import build
    from kiriskin.sim.problem import Problem

    km = build(catalogue.get("SN"), "cell")
    p = Problem.build(km.model, km.bcs + (B.MacroLoad("xx", 1.0),))
    assert p.reduced.weight is not None  # periodic images carry lattice weights
    rng = np.random.default_rng(3)
    q = 0.05 * rng.standard_normal(p.n_free)
    ev = p.evaluate(q, 0.3)
    K_full = evaluate(p.model, p.assembler, ev.z[: p.model.n_dof]).tangent
    Tu = p.dofs.Tu
    ref = (Tu.T @ K_full @ Tu).toarray()
    assert np.allclose(ev.tangent.toarray(), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    b = rng.standard_normal(p.n_free)
    x_ref = spla.splu(sp.csc_matrix(ref)).solve(b)
    for _ in range(2):  # first call orders the pattern, the second reuses it
        x = p.factorize(ev.tangent).solve(b)
        assert np.linalg.norm(x - x_ref) <= 1e-8 * np.linalg.norm(x_ref)


def _octagon(radius=10.0):
    a = np.arange(8) * np.pi / 4 + np.pi / 8
    return np.c_[np.cos(a), np.sin(a), np.zeros(8)] * radius


def _plate(X, polys, r, t=0.05, E=2200.0, nu=0.38):
    from kiriskin.sim.model import Stiffness, from_panels
    from kiriskin.sim.plates import subdivide

    me = subdivide(X, polys, r)
    return me, from_panels(me.nodes, me.triangles, thickness=t, parent=me.parent, stiffness=Stiffness(E=E, nu=nu))


@pytest.mark.parametrize("r", [1, 2, 3])
def test_plate_mesh_is_a_rigid_triangulated_disk(r):
    """A subdivided octagon: a triangulated disk (Euler: E = 3V − 3 − B, B = 8r boundary
    edges), a plate hinge on every interior edge, and a flat tangent with exactly the six
    rigid-body modes in its null space, which are the rigid motions."""
    me, m = _plate(_octagon(), [list(range(8))], r)
    V, E, H = len(m.nodes), len(m.bars), len(m.hinges)
    assert V == 9 + 16 * (r - 1) + 4 * (r - 1) * (r - 2)  # corners + centre, edge nodes, interior
    assert len(me.triangles) == 8 * r * r and np.isclose(me.area().sum(), 2 * np.sqrt(2) * 100.0)
    assert E == 3 * V - 3 - 8 * r and H == E - 8 * r
    K = evaluate(m, Assembler.from_model(m), np.zeros(3 * V)).tangent.toarray()
    w = np.linalg.eigvalsh(K)
    assert np.sum(np.abs(w) < 1e-9 * np.abs(w).max()) == 6
    P = m.nodes
    rigid = [np.tile(e, V) for e in np.eye(3)]
    rigid += [np.cross(axis, P).ravel() for axis in np.eye(3)]  # infinitesimal rotations
    for v in rigid:
        assert np.linalg.norm(K @ v) <= 1e-9 * np.abs(w).max() * np.linalg.norm(v)


def _cylinder_energy_ratio(me, m, R, direction):
    """Plate-hinge energy of the mesh bent onto a cylinder of radius R across ``direction``,
    over the plate's ``D A / (2 R²)``."""
    from kiriskin.sim import calibration as cal
    from kiriskin.sim.model import PLATE

    sel = m.hinge_law == PLATE
    c, s = np.cos(direction), np.sin(direction)
    u = m.nodes[:, 0] * c + m.nodes[:, 1] * s
    v = -m.nodes[:, 0] * s + m.nodes[:, 1] * c
    uu = R * np.sin(u / R)
    Q = np.c_[uu * c - v * s, uu * s + v * c, R * (1 - np.cos(u / R))]
    dth = dihedral_angle(Q[m.hinges[sel]]) - m.hinge_rest[sel]
    W = 0.5 * np.sum(m.hinge_k[sel] * m.hinge_length[sel] * dth**2)
    return W / (0.5 * cal.plate_modulus(2200.0, 0.38, 0.05) * me.area().sum() / R**2)


@pytest.mark.parametrize("r", [2, 4, 8])
def test_plate_hinges_bend_an_equilateral_mesh_like_a_plate(r):
    """Cylindrical bending of an equilateral triangle cut into r² equilateral triangles: the
    hinges carry D κ² A / 2 over the interior, ``(1 − 1/r)`` of the whole (Seung–Nelson), in
    every direction. Tolerance: 1e-3 (the small-angle error at R = 1000 mm)."""
    X = np.array([[0, 0, 0], [20, 0, 0], [10, 10 * np.sqrt(3), 0]], float)
    me, m = _plate(X, [[0, 1, 2]], r)
    for direction in (0.0, 0.3, np.pi / 2):
        assert _cylinder_energy_ratio(me, m, 1000.0, direction) == pytest.approx(1 - 1 / r, rel=1e-3)


def test_plate_hinges_bend_an_octagon_mesh_within_ten_percent():
    """The octagon's fan triangles are not equilateral: its plate is within 10 % of D κ² A / 2 for
    r = 4 and 8, the same in every direction (eight-fold symmetry)."""
    for r in (4, 8):
        me, m = _plate(_octagon(12.0), [list(range(8))], r)
        ratios = [_cylinder_energy_ratio(me, m, 300.0, a) for a in (0.0, np.pi / 8, np.pi / 4, 1.0)]
        assert max(abs(x - 1) for x in ratios) < 0.10
        assert np.ptp(ratios) < 1e-3


def test_plate_mesh_is_conforming_across_shared_edges():
    """Two polygons sharing an edge share its r − 1 inner nodes; that edge becomes r folds."""
    from kiriskin.sim.model import FOLD

    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float) * 10
    k_line = None
    for r in (1, 3):
        me, m = _plate(X, [[0, 1, 2, 3], [1, 4, 2]], r)
        folds = m.hinges[m.hinge_law == FOLD]
        assert len(folds) == r
        k = m.hinge_k[m.hinge_law == FOLD]  # calibrated with the whole fold line's length
        k_line = k[0] if k_line is None else k_line
        np.testing.assert_allclose(k, k_line, rtol=1e-12)
        assert set(folds[:, :2].ravel().tolist()) <= set(np.flatnonzero(
            np.isclose(me.nodes[:, 0], 10.0)).tolist())  # all on the shared edge x = 10
        np.testing.assert_allclose(m.hinge_length[m.hinge_law == FOLD].sum(), 10.0)


def test_plate_mesh_across_a_period_is_the_unwrapped_mesh_shifted():
    """Two squares side by side along a period of 10 in y: the second stored with its far
    vertices at y = 0.5 and 0 (≡ 10.5 and 10, one node each). With ``period`` the mesh equals,
    node for node modulo the period, the mesh of the pattern written out without the seam; without
    it the seam square's centre, edge and interior nodes land across the pattern."""
    from kiriskin.sim.plates import subdivide

    # nodes 0-3: the square y in [8, 9]; 4, 5 the second square's far corners (y = 10 and 10.5)
    unwrapped = np.array([[0, 8, 0], [1, 8, 0], [1, 9, 0], [0, 9, 0], [1, 10.5, 0], [0, 10, 0]], float)
    stored = unwrapped.copy()
    stored[4:, 1] -= 10.0  # where the pattern keeps them: y = 0.5 and 0
    polys = [[0, 1, 2, 3], [3, 2, 4, 5]]
    for r in (1, 2, 3):
        ref = subdivide(unwrapped, polys, r)
        me = subdivide(stored, polys, r, period=(1, 10.0))
        np.testing.assert_array_equal(me.triangles, ref.triangles)
        dy = me.nodes - ref.nodes
        np.testing.assert_allclose(dy[:, [0, 2]], 0.0, atol=1e-12)
        np.testing.assert_allclose(np.mod(dy[:, 1] + 5.0, 10.0) - 5.0, 0.0, atol=1e-12)
        bad = subdivide(stored, polys, r)  # without the period: the seam square's centre is off it
        c = bad.centres[1]
        assert abs(np.mod(bad.nodes[c, 1] - ref.nodes[c, 1] + 5.0, 10.0) - 5.0) > 4.0


def test_thin_tube_plate_mesh_stays_on_the_tube_wall():
    """The thin-skin tube (plate meshes, circular section): no bar crosses the tube — every bar is
    shorter than the longest polygon edge of the flat pattern, measured by minimum image around
    the circumference — and every node but the caps' reference nodes lies on the wall (radius R
    to 1e-9). Before seam polygons were meshed across the seam, 380 bars of the 5 × 4 SN tube
    were chords of up to 64 mm (the diameter) through the tube."""
    from kiriskin import catalogue
    from kiriskin.sim import kirigami
    from kiriskin.sim.calibration import PETG_NO_PANELS

    seen = {}
    orig = kirigami.subdivide_polygons

    def spy(X, polys, r, **kw):
        seen.update(X=X, polys=polys, period=kw.get("period"))
        return orig(X, polys, r, **kw)

    kirigami.subdivide_polygons = spy
    try:
        km = kirigami.build(catalogue.get("SN"), "tube", 2, 4, preset=PETG_NO_PANELS, shape=Shape(imperfection=0))
    finally:
        kirigami.subdivide_polygons = orig
    axis, length = seen["period"]
    X = seen["X"]
    longest = 0.0
    for p in seen["polys"]:
        d = X[np.roll(p, -1)] - X[p]
        d[:, axis] -= length * np.round(d[:, axis] / length)
        longest = max(longest, float(np.linalg.norm(d, axis=1).max()))
    m = km.model
    L = np.linalg.norm(m.nodes[m.bars[:, 1]] - m.nodes[m.bars[:, 0]], axis=1)
    assert L.max() <= longest * (1 + 1e-9)
    wall = np.setdiff1d(np.arange(m.n_nodes), km.ref_nodes)
    rad = np.hypot(m.nodes[wall, 1], m.nodes[wall, 2])
    np.testing.assert_allclose(rad, length / (2 * np.pi), rtol=1e-9)


def test_subdivide_rejects_bad_input():
    from kiriskin.sim.plates import subdivide

    with pytest.raises(ValueError, match="r"):
        subdivide(_octagon(), [list(range(8))], 0)
    with pytest.raises(ValueError, match="polygons"):
        subdivide(_octagon(), [[0, 1, 1]], 2)
    for period in ((3, 1.0), (1, 0.0), (1, np.nan), 5.0, (True, 1.0), (1, "ten")):
        with pytest.raises(ValueError, match="period"):
            subdivide(_octagon(), [list(range(8))], 2, period=period)


def test_dihedral_in_blocks_equals_one_piece():
    """Hinges are evaluated in blocks of ``BLOCK`` (cache): the same numbers as in one piece."""
    from kiriskin.sim import dihedral as D

    x = np.random.default_rng(3).standard_normal((2 * D.BLOCK + 17, 4, 3))
    whole = D._dihedral(x, True)
    for a, b in zip(D.dihedral(x), whole):
        np.testing.assert_array_equal(a, b)
    t, g, h = D.dihedral(x, hessian=False)
    assert h is None and np.array_equal(g, whole[1])


def test_tangents_formed_later_are_the_same_numbers():
    """``dihedral_later`` and ``element_state_later`` (the contact driver's: a converged iterate's
    tangent is never formed) give the arrays of ``dihedral`` and ``element_state``, bit for bit."""
    from kiriskin import catalogue
    from kiriskin.sim import dihedral as D
    from kiriskin.sim.assembly import element_state, element_state_later
    from kiriskin.sim.kirigami import build

    rng = np.random.default_rng(5)
    for n in (7, D.BLOCK, 2 * D.BLOCK + 17):
        x = rng.standard_normal((n, 4, 3))
        theta, grad, hessian = D.dihedral_later(x)
        for a, b in zip((theta, grad, hessian()), D.dihedral(x)):
            np.testing.assert_array_equal(a, b)
    km = build(catalogue.get("AP"), "cell", shape=Shape(imperfection=0.3, seed="mechanism"))
    asm = Assembler.from_model(km.model)
    u = 0.05 * rng.standard_normal(km.model.n_dof)
    ref, kb, kh = element_state(km.model, asm, u)
    got, tangents = element_state_later(km.model, asm, u)
    np.testing.assert_array_equal(got.force, ref.force)
    assert got.energy == ref.energy
    for a, b in zip(tangents(), (kb, kh)):
        np.testing.assert_array_equal(a, b)
    assert tangents()[1] is tangents()[1]  # formed once


def test_dihedral_hessian_by_blocks_equals_the_chain_rule():
    """The Hessian assembled node block by node block equals the chain rule through the 3 × 12
    Jacobians (the first implementation), to round-off, on random, near-flat and folded hinges."""
    from kiriskin.sim import dihedral as D

    rng = np.random.default_rng(11)
    x = np.concatenate([rng.standard_normal((300, 4, 3)), np.stack(_hinge_configs())])
    H = D._dihedral(x, True)[2]
    ref = _hessian_chain_rule(x)
    scale = np.max(np.abs(ref), axis=(1, 2))
    assert np.max(np.max(np.abs(H - ref), axis=(1, 2)) / scale) <= HESSIAN_ROUNDOFF


def test_polygon_area_centroid_is_the_fan_formula():
    """Area, centroid and normal of a polygon (cross products written out) equal the fan formula
    with ``np.cross``/``np.roll``, bit for bit, and a unit square's values."""
    from kiriskin.sim.model import _polygon_area_centroid

    rng = np.random.default_rng(5)
    for k in (3, 4, 5, 8):
        P = rng.standard_normal((k, 3))
        c0 = P.mean(axis=0)
        a, b = P - c0, np.roll(P, -1, axis=0) - c0
        cr = np.cross(a, b)
        unit = cr.sum(axis=0) / np.linalg.norm(cr.sum(axis=0))
        tri = 0.5 * cr @ unit
        area, cent, nrm = _polygon_area_centroid(P)
        assert area == float(tri.sum()) and np.array_equal(nrm, unit)
        assert np.array_equal(cent, c0 + (tri[:, None] * (a + b) / 3.0).sum(axis=0) / tri.sum())
    area, cent, nrm = _polygon_area_centroid(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]))
    assert area == pytest.approx(1.0) and np.allclose(cent, [0.5, 0.5, 0]) and np.allclose(nrm, [0, 0, 1])


_I3 = np.eye(3)
_Z3 = np.zeros((3, 3))
#: Jacobians of r_kj = x2 - x1, r_ij = x3 - x1, r_kl = x2 - x4 w.r.t. [x1, x2, x3, x4].
_J_KJ = np.hstack([-_I3, _I3, _Z3, _Z3])
_J_IJ = np.hstack([-_I3, _Z3, _I3, _Z3])
_J_KL = np.hstack([_Z3, _I3, _Z3, -_I3])


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]×`` of (n, 3) vectors, (n, 3, 3)."""
    z = np.zeros(v.shape[0])
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1),
                     np.stack([v[:, 2], z, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def _hessian_chain_rule(x: np.ndarray) -> np.ndarray:
    """The dihedral Hessian (nh, 12, 12) by the chain rule through the (3 × 12) Jacobians of
    ``r_kj, r_ij, r_kl``: the first implementation, the reference of the block-by-block one."""
    rkj, rij, rkl = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 1] - x[:, 3]
    m, n = np.cross(rij, rkj), np.cross(rkj, rkl)
    mm = np.sum(m * m, axis=1)
    nn = np.sum(n * n, axis=1)
    s2 = np.sum(rkj * rkj, axis=1)
    s = np.sqrt(s2)
    a = np.sum(rij * rkj, axis=1) / s2
    b = np.sum(rkl * rkj, axis=1) / s2
    g3 = (s / mm)[:, None] * m
    g4 = -(s / nn)[:, None] * n
    Jm = _skew(rij) @ _J_KJ - _skew(rkj) @ _J_IJ
    Jn = _skew(rkj) @ _J_KL - _skew(rkl) @ _J_KJ
    Js = (rkj / s[:, None]) @ _J_KJ
    Ja = (rkj @ _J_IJ + rij @ _J_KJ) / s2[:, None] - (2.0 * a / s2)[:, None] * (rkj @ _J_KJ)
    Jb = (rkj @ _J_KL + rkl @ _J_KJ) / s2[:, None] - (2.0 * b / s2)[:, None] * (rkj @ _J_KJ)
    Pm = _I3[None] - 2.0 * m[:, :, None] * m[:, None, :] / mm[:, None, None]
    Pn = _I3[None] - 2.0 * n[:, :, None] * n[:, None, :] / nn[:, None, None]
    J3 = (m / mm[:, None])[:, :, None] * Js[:, None, :] + (s / mm)[:, None, None] * (Pm @ Jm)
    J4 = -((n / nn[:, None])[:, :, None] * Js[:, None, :] + (s / nn)[:, None, None] * (Pn @ Jn))
    outer = lambda u, v: u[:, :, None] * v[:, None, :]  # noqa: E731
    J1 = outer(g3, Ja) + (a - 1.0)[:, None, None] * J3 - outer(g4, Jb) - b[:, None, None] * J4
    J2 = outer(g4, Jb) + (b - 1.0)[:, None, None] * J4 - outer(g3, Ja) - a[:, None, None] * J3
    H = np.concatenate([J1, J2, J3, J4], axis=1)
    return 0.5 * (H + np.transpose(H, (0, 2, 1)))
