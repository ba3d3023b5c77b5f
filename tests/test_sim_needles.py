"""Needle edges of plate meshes (:func:`kiriskin.sim.plates.needle_edges`), the node weld
(:func:`kiriskin.sim.plates.merge_nodes`) and the thin AP tube built with it."""

import numpy as np
import pytest

from kiriskin.sim.imperfection import Shape
from kiriskin.sim.plates import MIN_FAN_ANGLE_DEG, merge_nodes, needle_edges

#: Welded node positions are edge midpoints to round-off (mm).
ATOL_MM = 1e-12


def _notched_square(delta: float) -> np.ndarray:
    """A 10 mm square with a fifth vertex on its top edge ``delta`` from the corner (10, 10):
    collinear, so the area centroid stays (5, 5)."""
    return np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [10 - delta, 10, 0], [0, 10, 0]], float)


def _apex_deg(delta: float) -> float:
    """The fan apex over the edge (10, 10)–(10 − δ, 10) seen from (5, 5), in closed form."""
    return np.degrees(np.arctan2(5, 5 - delta) - np.arctan2(5, 5))


def _triangle_angles_deg(X: np.ndarray, T: np.ndarray) -> np.ndarray:
    P = X[T]
    out = []
    for i in range(3):
        a, b = P[:, (i + 1) % 3] - P[:, i], P[:, (i + 2) % 3] - P[:, i]
        c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.stack(out, axis=1)


def test_needle_edges_list_the_free_edges_below_the_apex_angle():
    """The threshold against the closed-form apex: an edge of apex 0.9 MIN is listed, of 1.1 MIN not."""
    for factor, listed in ((0.9, True), (1.1, False)):
        lo, hi = 0.0, 5.0  # the δ of the wanted apex, by bisection of the closed form
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _apex_deg(mid) < factor * MIN_FAN_ANGLE_DEG else (lo, mid)
        e = needle_edges(_notched_square(lo), [[0, 1, 2, 3, 4]])
        assert (e.tolist() == [[2, 3]]) is listed


def test_needle_edges_skip_shared_edges_and_triangles_and_see_across_a_period():
    X = _notched_square(0.05)
    # the same short edge shared with a second polygon (a fold line) is not a cut: not listed
    X2 = np.concatenate([X, [[10, 20, 0], [0, 20, 0]]])
    assert needle_edges(X2, [[0, 1, 2, 3, 4], [4, 3, 2, 5, 6]]).shape == (0, 2)
    assert needle_edges(X, [[2, 3, 4]]).shape == (0, 2)  # a triangle is meshed as itself
    # a polygon across a period of 30 mm in y (one vertex stored one period away): the same edge
    Xp = X.copy()
    Xp[3, 1] -= 30.0
    assert needle_edges(Xp, [[0, 1, 2, 3, 4]], period=(1, 30.0)).tolist() == [[2, 3]]
    for bad in (-1.0, 60.0, np.nan):
        with pytest.raises(ValueError, match="min_angle_deg"):
            needle_edges(X, [[0, 1, 2, 3, 4]], min_angle_deg=bad)


def test_merge_nodes_welds_chains_into_the_lowest_index_without_gaps():
    new = merge_nodes(7, [[5, 3], [3, 1], [6, 4]])
    assert new.tolist() == [0, 1, 2, 1, 3, 1, 3]
    assert merge_nodes(3, np.empty((0, 2))).tolist() == [0, 1, 2]


def _thin_tube(design: str, weld: bool = True):
    from kiriskin import catalogue
    from kiriskin.sim import kirigami
    from kiriskin.sim.calibration import PETG_NO_PANELS

    orig = kirigami.needle_edges
    if not weld:
        kirigami.needle_edges = lambda X, polys, **kw: np.empty((0, 2), np.int64)
    try:
        return kirigami.build(catalogue.get(design), "tube", 2, 4, preset=PETG_NO_PANELS,
                              shape=Shape(imperfection=0))
    finally:
        kirigami.needle_edges = orig


def test_thin_ap_tube_has_no_needle_triangles_after_the_weld():
    """The AP thin tube's plate mesh: smallest triangle angle 0.26° unwelded, ≥ MIN_FAN_ANGLE_DEG
    welded (measured on the built model's triangles); fewer nodes; every node but the caps' still
    on the tube wall."""
    km0, km = _thin_tube("AP", weld=False), _thin_tube("AP")
    a0 = _triangle_angles_deg(km0.model.nodes, np.asarray(km0.model.panels)).min()
    a1 = _triangle_angles_deg(km.model.nodes, np.asarray(km.model.panels)).min()
    assert a0 < 0.5 < MIN_FAN_ANGLE_DEG <= a1
    assert abs(a0 - 0.26) <= ANGLE_ROUNDING_DEG  # the unwelded needle, as docs/simulator.md quotes it
    assert abs(a1 - SMALLEST_ANGLE_DEG["AP"]) <= ANGLE_ROUNDING_DEG
    assert km.model.n_nodes < km0.model.n_nodes
    m = km.model
    wall = np.setdiff1d(np.arange(m.n_nodes), km.ref_nodes)
    rad = np.hypot(m.nodes[wall, 1], m.nodes[wall, 2])
    np.testing.assert_allclose(rad, rad[0], rtol=1e-9)


#: The smallest triangle angle (degrees) of each paper design's thin-tube plate mesh, welded, as
#: ``docs/simulator.md`` (*Needles*) quotes them; to this rounding.
SMALLEST_ANGLE_DEG = {"SN": 43.6, "SP": 10.5, "AN": 2.9, "AP": 15.2}
ANGLE_ROUNDING_DEG = 0.05


@pytest.mark.parametrize("design", ["SN", "SP", "AN"])
def test_the_weld_leaves_designs_without_needles_bit_for_bit(design):
    km0, km = _thin_tube(design, weld=False), _thin_tube(design)
    a = _triangle_angles_deg(km.model.nodes, np.asarray(km.model.panels)).min()
    assert abs(a - SMALLEST_ANGLE_DEG[design]) <= ANGLE_ROUNDING_DEG
    np.testing.assert_array_equal(km.model.nodes, km0.model.nodes)
    np.testing.assert_array_equal(np.asarray(km.model.panels), np.asarray(km0.model.panels))
    np.testing.assert_array_equal(km.model.hinges, km0.model.hinges)


def test_welded_nodes_sit_at_the_midpoints_of_the_flat_edges():
    """In the flat placement: every needle edge's two ends become one node at its midpoint."""
    from kiriskin import catalogue
    from kiriskin.geometry import cell_geometry
    from kiriskin.sim import kirigami
    from kiriskin.sim.calibration import PETG_NO_PANELS
    from kiriskin.specimen.topology import topology

    d = kirigami.physical_design(catalogue.get("AP"), PETG_NO_PANELS)
    period = (1, 2 * 4 * d.Ly)
    pl = kirigami._place(topology("tube", 2, 4, ends="hinged"), d, cell_geometry(d), PETG_NO_PANELS)
    pairs = needle_edges(pl.X, pl.polys, period=period)
    assert len(pairs) > 0
    X0, keys0 = pl.X.copy(), list(pl.keys)
    kirigami._weld_needles(pl, period)
    assert len(pl.X) == len(X0) - len(pairs)
    assert needle_edges(pl.X, pl.polys, period=period).shape == (0, 2)
    for u, v in pairs:
        edge = X0[v] - X0[u]
        edge[1] -= period[1] * np.round(edge[1] / period[1])
        w = pl.index[keys0[u]]
        assert w == pl.index[keys0[v]]
        np.testing.assert_allclose(pl.X[w], X0[u] + 0.5 * edge, atol=ATOL_MM)
        np.testing.assert_allclose(pl.flat[w], pl.X[w], atol=ATOL_MM)


def test_a_chain_of_needle_edges_welds_into_one_node_at_the_mean():
    """Two consecutive needle edges of one polygon (three nodes within 0.1 mm): one node at their mean,
    the polygon without the repeats, the flat placement and the keys' index alike."""
    from kiriskin.sim import kirigami

    X = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [9.95, 10, 0], [9.9, 10, 0], [0, 10, 0]], float)
    pl = kirigami._Placement(np.eye(2))
    pl.pos, pl.keys = list(X), [("R", (0, 0), 0, j) for j in range(6)]
    pl.index = {k: i for i, k in enumerate(pl.keys)}
    pl.polys, pl.octagons, pl.HN = [[0, 1, 2, 3, 4, 5]], [], np.zeros((0, 4), np.int64)
    pl.X, pl.flat = X.copy(), X.copy()
    assert needle_edges(X, pl.polys).tolist() == [[2, 3], [3, 4]]
    kirigami._weld_needles(pl, None)
    assert pl.polys == [[0, 1, 2, 3]] and len(pl.X) == 4
    np.testing.assert_allclose(pl.X[2], X[2:5].mean(axis=0), atol=ATOL_MM)
    np.testing.assert_allclose(pl.flat, pl.X, atol=ATOL_MM)
    assert [pl.index[("R", (0, 0), 0, j)] for j in range(6)] == [0, 1, 2, 2, 2, 3]


@pytest.mark.slow
def test_the_welded_thin_ap_tube_runs_past_where_its_needles_stopped_it():
    """The 2 × 4 thin AP tube (``make paper``'s stepping, 16 increments to 8 mm) reaches 8 mm welded.
    Unwelded it stopped at 4.67 mm: "24 hinge(s) have a wing triangle collapsed onto the axis … the mesh
    has folded through itself there" (measured 2026-12-25; the 5 × 4 tube at 12.70 mm). About 15 s."""
    from kiriskin import catalogue
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.calibration import PETG_NO_PANELS
    from kiriskin.sim.paper import THIN_JUMP, THIN_SNAP_AFTER
    from kiriskin.sim.stepping import Stepping
    from kiriskin.specimen import Tube

    r = run_tube(catalogue.get("AP"), Tube(n_axial=2, n_circ=4), preset=PETG_NO_PANELS,
                 stepping=Stepping(increments=16).with_(jump=THIN_JUMP, snap_after=THIN_SNAP_AFTER), displacement=8.0)
    assert r.path.completed, r.path.message
    assert r.obs.displacement[-1] == pytest.approx(8.0)
