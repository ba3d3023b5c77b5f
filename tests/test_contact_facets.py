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
from kiriskin.sim.contact.quadrature import facet_points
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
