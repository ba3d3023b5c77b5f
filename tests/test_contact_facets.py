"""Contact at facet points (``Contact(subdivisions=s)``, :mod:`kiriskin.sim.contact.quadrature`).

Independent routes: the lattice's areas against the facets' (polygon areas), a linear field
integrated exactly, the Winkler force of a tilted triangle pressed in at one corner against the
closed form of the pressed corner's integral (converging as 1/s²), the driver's assembled tangent
against central differences of its residual with facet points sliding, and an edge that catches a
bump between its nodes, which node contact cannot see.
"""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin.sim.bc import Support
from kiriskin.sim.contact import Contact, Plane, RoughPlane, SinusoidalProfile, Step, Winkler, run_steps
from kiriskin.sim.contact.quadrature import CornerRefinement, facet_points
from kiriskin.sim.model import Stiffness, from_panels

#: Areas and linear integrals of the lattice quadrature (round-off).
QUAD_TOL = 1e-12
#: The driver's tangent against central differences of its residual, relative to its largest entry.
TANGENT_TOL = 1e-5
FD_STEP = 1e-6
FOAM = Winkler(thickness=2.0, modulus=0.5)


def _sheet():
    """A square panel (with the centre node from_panels adds) and two triangles on its edges."""
    X = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0], [2, -3, 0.5], [6, 2, 0.3]], float)
    return from_panels(X, [[0, 1, 2, 3], [0, 4, 1], [1, 5, 2]], stiffness=Stiffness(E=10.0))


def _tri_area(P):
    return 0.5 * np.linalg.norm(np.cross(P[1] - P[0], P[2] - P[0]))


@pytest.mark.parametrize("s", [1, 2, 3, 5])
def test_the_lattice_areas_are_the_facets_and_integrate_a_linear_field_exactly(s):
    m = _sheet()
    fp = facet_points(m, s)
    X = m.nodes
    square = 16.0
    tris = [_tri_area(X[[0, 4, 1]]), _tri_area(X[[1, 5, 2]])]
    assert fp.area.sum() == pytest.approx(square + sum(tris), rel=QUAD_TOL)
    np.testing.assert_allclose(np.asarray(fp.W.sum(axis=1)).ravel(), 1.0, rtol=QUAD_TOL)
    # a linear field f = a·x: its integral is the area times f at the centroid, per facet
    a = np.array([0.3, -1.1, 2.0])
    f = (fp.W @ X) @ a
    exact = square * (X[:4].mean(axis=0) @ a) + tris[0] * (X[[0, 4, 1]].mean(axis=0) @ a) \
        + tris[1] * (X[[1, 5, 2]].mean(axis=0) @ a)
    assert float(fp.area @ f) == pytest.approx(exact, rel=QUAD_TOL)
    # each shared point once: 7 nodes, s - 1 points on each of the 12 edges (the square's 4, its fan's
    # 4 spokes, the flaps' 4 outer ones), (s - 1)(s - 2)/2 inside each of the 6 triangles; the nodes first
    n_nodes = 7
    assert fp.n == n_nodes + 12 * (s - 1) + 6 * (s - 1) * (s - 2) // 2
    assert fp.node[:n_nodes].tolist() == list(range(n_nodes))


def _corner_force(s: int, depth: float) -> tuple[float, float]:
    """The foam's force on a tilted triangle pressed in at one corner (all nodes held), and the closed
    form ``E/t · δ · A_pen / 3`` of the pressed corner."""
    X = np.array([[0, 0, 0], [3, 0, 1.0], [0, 3, 1.5]], float)
    m = from_panels(X, [[0, 1, 2]], stiffness=Stiffness(E=10.0))
    c = Contact(surface=Plane(point=(0, 0, -0.5), normal=(0, 0, 1.0)), nodes="all", foundation=FOAM,
                subdivisions=s)
    h = run_steps(m, (Support(np.arange(3)),), [Step(surface_move=(0, 0, 0.5 + depth), increments=1)], contact=c)
    assert h.completed, h.message
    F = float(h.normal_N[-1])
    # the foam's plane at z = depth: the pressed part is the corner's triangle to z = depth on both edges
    a_pen = _tri_area(X) * (depth / 1.0) * (depth / 1.5)
    return F, FOAM.modulus / FOAM.thickness * depth * a_pen / 3.0


@pytest.mark.parametrize("depth", [0.2, 0.5])
def test_a_corner_pressed_in_converges_to_its_integral_where_node_contact_overestimates_it(depth):
    """The pressed corner is ``depth`` of the way along both edges: node contact gives it the whole
    tributary area at full depth (37.5 and 6 times the true force); the lattice converges to it at
    second order once a sub-triangle is smaller than the corner (measured: 0.5 → 0.22 → 0.043 at
    s = 2, 4, 8 for depth 0.5; 1.34 → 0.355 at s = 4, 8 for depth 0.2)."""
    errs = {}
    for s in (1, 2, 4, 8):
        F, exact = _corner_force(s, depth)
        errs[s] = abs(F - exact) / exact
    assert errs[1] == pytest.approx(1.0 * 1.5 / depth ** 2 - 1.0, rel=1e-9)
    assert errs[8] < errs[4] < errs[2] < errs[1]
    assert errs[4] / errs[8] > 3.0  # second order is 4
    if depth == 0.5:
        assert errs[8] < 0.05


def test_the_drivers_tangent_with_sliding_facet_points_is_its_residuals_derivative():
    from kiriskin.sim.contact.driver import _System

    m = _sheet()
    surf = RoughPlane(plane=Plane(point=(0, 0, -0.3), normal=(0, 0, 1.0)),
                      profile=SinusoidalProfile(amplitude=0.2, wavelength=3.0, direction=(1, 0.4, 0)))
    c = Contact(surface=surf, nodes="all", mu=0.4, mu_kinetic=0.3, foundation=FOAM, subdivisions=3)
    steps = [Step(surface_move=(1.0, 0.0, 0.0), increments=1)]
    sy = _System(m, (Support(np.array([6])),), steps, c, None)
    sy.floors = (0.0, 0.0)
    rng = np.random.default_rng(4)
    q = rng.normal(scale=0.05, size=sy.problem.n_free)
    q[2::3] -= 0.35  # pressed in: most points in contact
    zp = sy.zp0.copy()
    off = np.array([0.4, 0.0, 0.0])
    x0 = sy.setup.points(m.nodes)
    state = sy.setup.initial_state(m.nodes, np.zeros(3))  # anchored at the start: far from the foam's slide
    assert np.allclose(state.anchor, x0)
    ev = sy.evaluate(q, 0.0, zp, off, state)
    assert ev.contact.active.sum() > 10 and ev.contact.slip[ev.contact.active].all()
    K = ev.K.toarray()
    fd = np.zeros_like(K)
    for j in range(len(q)):
        e = np.zeros(len(q))
        e[j] = FD_STEP
        rp = sy.evaluate(q + e, 0.0, zp, off, state, tangent=False).R
        rm = sy.evaluate(q - e, 0.0, zp, off, state, tangent=False).R
        fd[:, j] = -(rp - rm) / (2 * FD_STEP)
    assert np.max(np.abs(K - fd)) <= TANGENT_TOL * np.max(np.abs(K))


def test_an_edge_catches_a_bump_between_its_nodes():
    """A bar-long edge over a bump narrower than the edge: node contact sees nothing, facet points
    press on it."""
    X = np.array([[0, 0, 0], [6, 0, 0], [0, 5, 0]], float)
    m = from_panels(X, [[0, 1, 2]], stiffness=Stiffness(E=10.0))
    # a sinusoid whose crest (0.3 above its mean plane) runs along x = 3, under two edges' midpoints;
    # the nodes lie in its troughs (x = 0, 6)
    surf = RoughPlane(plane=Plane(point=(0, 0, -0.2), normal=(0, 0, 1.0)),
                      profile=SinusoidalProfile(amplitude=0.3, wavelength=6.0, direction=(1, 0, 0), phase=np.pi))
    F = {}
    for s in (1, 4):
        c = Contact(surface=surf, nodes="all", foundation=FOAM, subdivisions=s)
        h = run_steps(m, (Support(np.arange(3)),), [Step(increments=1)], contact=c)
        assert h.completed, h.message
        F[s] = float(h.normal_N[-1])
    assert F[1] == 0.0
    assert F[4] > 0.0


# --- finer points where the foam can reach (CornerRefinement) ---------------------------------------


@pytest.mark.parametrize("level", [0.25, 0.4, -1.0])
def test_a_corner_refinement_partitions_the_facets_and_integrates_a_linear_field_exactly(level):
    """The pieces (the corner above the level, the trapezoid below it in two) cover each triangle once:
    the areas are the facets', a linear field's integral is exact, and every node is one point."""
    m = _sheet()
    X = m.nodes
    plain = facet_points(m, 3)
    fp = facet_points(m, 3, CornerRefinement(level=level, subdivisions=5))
    assert fp.area.sum() == pytest.approx(plain.area.sum(), rel=QUAD_TOL)
    np.testing.assert_allclose(np.asarray(fp.W.sum(axis=1)).ravel(), 1.0, rtol=QUAD_TOL)
    a = np.array([0.3, -1.1, 2.0])
    assert float(fp.area @ ((fp.W @ X) @ a)) == pytest.approx(float(plain.area @ ((plain.W @ X) @ a)), rel=QUAD_TOL)
    assert fp.node[:m.n_nodes].tolist() == list(range(m.n_nodes)) and (fp.node >= 0).sum() == m.n_nodes
    h = (fp.W @ X)[:, 2]
    if level > 0:  # the corner above the level has its own, finer lattice: more points there than before
        assert (h >= level).sum() > ((plain.W @ X)[:, 2] >= level).sum()
    else:  # every triangle reaches the level: the whole sheet at the finer lattice
        assert fp.n > facet_points(m, 5).n - 1


def test_a_corner_refinement_without_a_facet_above_its_level_is_the_plain_lattice():
    m = _sheet()
    a, b = facet_points(m, 4), facet_points(m, 4, CornerRefinement(level=10.0, subdivisions=16))
    assert (a.W != b.W).nnz == 0 and np.array_equal(a.area, b.area) and np.array_equal(a.node, b.node)


@pytest.mark.parametrize("depth", [0.2, 0.5])
def test_a_refined_corner_converges_to_its_integral_from_a_coarse_facet_lattice(depth):
    """The pressed corner of ``_corner_force``'s triangle with the facet's lattice at 2 and the part above
    ``depth`` + 0.1 mm refined: the error falls at second order in the corner's subdivisions, and at 8
    it is below the plain lattice's at 8 (the corner's points are where the pressure is)."""
    X = np.array([[0, 0, 0], [3, 0, 1.0], [0, 3, 1.5]], float)
    m = from_panels(X, [[0, 1, 2]], stiffness=Stiffness(E=10.0))
    exact = FOAM.modulus / FOAM.thickness * depth * _tri_area(X) * (depth / 1.0) * (depth / 1.5) / 3.0
    errs = {}
    for s in (2, 4, 8):
        c = Contact(surface=Plane(point=(0, 0, -0.5), normal=(0, 0, 1.0)), nodes="all", foundation=FOAM,
                    subdivisions=2, corner=CornerRefinement(level=-(depth + 0.1), subdivisions=s,
                                                            normal=(0.0, 0.0, -1.0)))
        h = run_steps(m, (Support(np.arange(3)),), [Step(surface_move=(0, 0, 0.5 + depth), increments=1)],
                      contact=c)
        assert h.completed, h.message
        errs[s] = abs(float(h.normal_N[-1]) - exact) / exact
    assert errs[8] < errs[4] < errs[2]
    assert errs[4] / errs[8] > 3.0
    assert errs[8] < abs(_corner_force(8, depth)[0] - exact) / exact


@pytest.mark.parametrize("kw, key", [(dict(level=np.nan, subdivisions=4), "level"),
                                     (dict(level=0.0, subdivisions=0), "subdivisions"),
                                     (dict(level=0.0, subdivisions=2.5), "subdivisions"),
                                     (dict(level=0.0, subdivisions=4, normal=(0, 0, 0)), "normal")])
def test_a_bad_corner_refinement_is_refused_naming_it(kw, key):
    from kiriskin.errors import DesignError

    with pytest.raises(DesignError, match=key):
        CornerRefinement(**kw)
    with pytest.raises(DesignError, match="corner"):
        Contact(surface=Plane(), corner="tips")


@pytest.mark.parametrize("s", [0, 2.0, 2.5, "4", True, None])
def test_facet_points_refuse_what_contact_refuses(s):
    """facet_points checks its subdivisions as Contact does (one rule): an integer in [1, MAX_SUBDIVISIONS],
    not a float that equals one, nor a string (which used to raise a bare ValueError)."""
    from kiriskin.errors import DesignError

    with pytest.raises(DesignError, match="subdivisions"):
        facet_points(_sheet(), s)
    with pytest.raises(DesignError, match="subdivisions"):
        Contact(surface=Plane(), subdivisions=s)


def test_only_the_refined_parts_are_a_subset_of_the_refined_lattice():
    """``only=True`` keeps the corner pieces' points (the same points, the same areas) and drops the rest;
    a level no facet reaches is refused, naming it."""
    from kiriskin.errors import DesignError

    m = _sheet()
    full = facet_points(m, 3, CornerRefinement(level=0.25, subdivisions=5))
    only = facet_points(m, 3, CornerRefinement(level=0.25, subdivisions=5, only=True))
    X = m.nodes
    assert 0 < only.n < full.n
    assert np.all((only.W @ X)[:, 2] >= 0.25 - 1e-12)
    # the area kept is the parts' above the level, from the triangles' geometry: a corner cut at the
    # level line is its triangle's area times the two fractions of its edges
    from kiriskin.sim.contact.quadrature import _triangles

    tri, _ = _triangles(m)
    expect = 0.0
    for t in tri:
        h = X[t, 2]
        up = np.flatnonzero(h >= 0.25)
        if len(up) == 1:
            c = up[0]
            fr = [(h[c] - 0.25) / (h[c] - h[o]) for o in range(3) if o != c]
            expect += _tri_area(X[t]) * fr[0] * fr[1]
        elif len(up) > 1:
            expect += _tri_area(X[t])
    assert expect > 0 and only.area.sum() == pytest.approx(expect, rel=QUAD_TOL)
    with pytest.raises(DesignError, match="level"):
        facet_points(m, 3, CornerRefinement(level=9.0, subdivisions=5, only=True))


def test_a_corner_refinement_at_other_positions_cuts_the_material_facets_there():
    """``positions``: the heights are taken, and the pieces cut, at a deformed state; the points are
    material (the same barycentric pieces), their areas the reference's. Lifting the sheet's node 4 by
    1 mm in ``positions`` refines its flap as the reference with node 4 1 mm higher would (the same
    pieces), while the areas stay the reference sheet's."""
    from kiriskin.errors import DesignError

    m = _sheet()
    X = m.nodes.copy()
    lifted = X.copy()
    lifted[4, 2] += 1.0
    at = facet_points(m, 3, CornerRefinement(level=1.0, subdivisions=5, positions=lifted))
    ref = facet_points(m.with_(nodes=lifted), 3, CornerRefinement(level=1.0, subdivisions=5))
    assert at.n == ref.n > facet_points(m, 3).n
    np.testing.assert_allclose((at.W @ lifted), (ref.W @ lifted), atol=1e-12)
    assert at.area.sum() == pytest.approx(facet_points(m, 3).area.sum(), rel=QUAD_TOL)
    with pytest.raises(DesignError, match="positions"):
        facet_points(m, 3, CornerRefinement(level=1.0, subdivisions=5, positions=lifted[:3]))
    with pytest.raises(DesignError, match="positions"):
        CornerRefinement(level=1.0, subdivisions=5, positions=np.full((3, 2), 1.0))
