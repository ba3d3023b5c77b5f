"""The periodic shell cell in CalculiX: mesh bookkeeping, dummy-node force, ideal-fold kinematics."""

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import KiriskinError
from kiriskin import fe
from kiriskin.fe import deck as D
from kiriskin.fe.build import build
from kiriskin.fe.mesh import mesh_polygons
from kiriskin.fe.pieces import Shell
from kiriskin.fe.results import read_dat
from kiriskin.fe.runner import Ccx, run
from kiriskin.sim.analysis import closed_form, default_theta_end
from kiriskin.specimen import Cell, Sheet, Specimen, Stretch, Tube

#: The issue's tolerance for the shell mechanism against the closed form.
KINEMATICS_TOL = 0.02
#: Accuracy of ccx's ties on expanded shells at t/W = 0.005 (measured 0.04 %).
TIE_TOL = 1e-3
COARSE = 4.0  # mm: coarse meshes keep the FE tests fast


def build_cell(design, seed_theta: float = 0.0, **shell):
    """The shell cell of ``design`` (PETG) with these :class:`Shell` options."""
    return build(Specimen(design, Cell()), Shell(**shell), seed_theta=seed_theta)


@pytest.mark.parametrize("layout", [Cell(), Sheet(2, 1), Tube(1, 2)])
def test_the_cell_is_the_one_by_one_layout_of_the_one_builder(layout):
    """One builder over the topology: the cell's pieces, like a sheet's or tube's, are the hinge
    instances and panels of the layout's topology, the bar-and-hinge model's too (same hinges,
    types, pop-up signs, skin panels and senses)."""
    from kiriskin.sim.kirigami import build as bar_build

    d = catalogue.get("AP")
    spec = Specimen(d, layout)
    shell = build(spec, Shell(mesh_size=8.0))
    n, m = layout.counts
    bar = bar_build(d, layout.kind, n, m)
    assert shell.topology == spec.topology and shell.layout == layout.kind
    assert len(shell.hinge_nodes) == len(spec.topology.hinges) == len(bar.hinge_nodes)
    assert len(shell.panel_nodes) == len(bar.octagons) == 4 * n * m
    np.testing.assert_array_equal(shell.hinge_type, bar.hinge_type)
    np.testing.assert_array_equal(shell.hinge_popup, bar.hinge_popup)
    np.testing.assert_array_equal(shell.panel_sense, bar.panel_sense)
    if layout.kind == "cell":  # the 8 hinge instances, every flap copy across the boundary tied periodically
        assert len(spec.topology.hinges) == 8 and len(shell.image_nodes) > 0 and shell.dummies is not None
    else:
        assert shell.dummies is None and len(shell.image_nodes) == 0


@pytest.mark.parametrize("name,kwargs", [("mesh_size", dict(mesh_size=0.0)), ("mesh_size", dict(mesh_size=np.nan)),
                                         ("crease_width", dict(crease_width=-0.1)),
                                         ("crease_thickness", dict(crease_thickness=0.0)),
                                         ("crease_modulus_ratio", dict(crease_modulus_ratio=np.inf)),
                                         ("ideal_folds", dict(ideal_folds="yes"))])
def test_shell_options_refuse_bad_values_by_name(name, kwargs):
    with pytest.raises(KiriskinError, match=f"^{name} must satisfy"):
        Shell(**kwargs)
    assert Shell(ideal_folds=True, crease_width=float("nan")).ideal_folds  # ignored with ideal folds


@pytest.mark.parametrize("name,kwargs", [("procedure", dict(procedure="explicit")), ("threads", dict(threads=0)),
                                         ("threads", dict(threads=1.5)), ("timeout", dict(timeout=-1.0)),
                                         ("progress", dict(progress="yes")), ("reuse", dict(reuse=None)),
                                         ("grow_iterations", dict(grow_iterations=17)),
                                         ("mass_scale", dict(mass_scale=0.0))])
def test_ccx_options_refuse_bad_values_by_name(name, kwargs):
    with pytest.raises(KiriskinError, match=f"^{name} must satisfy"):
        Ccx(**kwargs)
    assert fe.Ccx is Ccx and fe.Shell is Shell  # exported beside kiriskin.fe.run


def test_no_public_fe_function_takes_more_than_eight_parameters():
    import ast
    from pathlib import Path

    root = Path(fe.__file__).parent
    long = []
    for f in sorted(root.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not node.name.startswith("_"):
                a = node.args
                n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + bool(a.vararg) + bool(a.kwarg)
                n -= bool(a.args) and a.args[0].arg in ("self", "cls")
                if n > 8:
                    long.append(f"{f.name}:{node.name} ({n})")
    assert not long, long


@pytest.mark.parametrize("ideal", [False, True])
def test_cell_mesh_covers_panels_and_flaps_and_ties_are_combinatorial(ideal):
    d = catalogue.get("SP")
    c = build_cell(d, mesh_size=COARSE, ideal_folds=ideal)
    g_area = 4 * c.Lx * c.Ly
    from kiriskin.geometry import cell_geometry
    from kiriskin.design import design_in_mm

    g = cell_geometry(design_in_mm(d))
    a, b = g.void[:, 2] - g.void[:, 0], g.void[:, 3] - g.void[:, 1]
    void = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()
    assert c.mesh.area().sum() == pytest.approx(g_area - void, rel=1e-9)
    assert c.mesh.area().min() > 0
    # every tie joins two nodes at the same place, or at places one lattice shift apart
    eq = c.model.equations
    rows = eq.nodes[eq.dofs[:, 0] == 1]
    X = c.model.nodes
    shift = np.zeros((len(rows), 2))
    for j, dn in enumerate(c.dummies):
        hit = rows[:, 2:] == dn
        shift[:, j] = -(eq.coef[eq.dofs[:, 0] == 1][:, 2:] * hit).sum(axis=1)
    gap = X[rows[:, 0], :2] - X[rows[:, 1], :2] - shift @ c.lattice
    assert np.abs(gap).max() < 1e-9 * c.Lx
    # a slit stays open: no tie between the two panels along x = 0 other than at pivots
    assert len(set(rows[:, 0].tolist())) == len(rows)  # each dependent node once


def _hanging_nodes(c) -> int:
    """Nodes lying inside an edge that only one element uses (a non-conforming mesh)."""
    el = c.mesh.elements
    edges = np.concatenate([el[:, [0, 1, 3]], el[:, [1, 2, 4]], el[:, [2, 0, 5]]])
    key = np.sort(edges[:, :2], axis=1)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    free = edges[count[inv.ravel()] == 1]
    X = c.mesh.nodes
    A, B = X[free[:, 0]], X[free[:, 1]]
    AB = B - A
    L2 = np.sum(AB * AB, axis=1)
    t = np.einsum("ek,nek->ne", AB, X[:, None, :] - A[None]) / L2
    dist = np.linalg.norm(A[None] + t[..., None] * AB[None] - X[:, None, :], axis=2)
    ends = (np.arange(len(X))[:, None] == free[None, :, 0]) | (np.arange(len(X))[:, None] == free[None, :, 1]) \
        | (np.arange(len(X))[:, None] == free[None, :, 2])
    on = (t > 1e-6) & (t < 1 - 1e-6) & (dist < 1e-7 * c.Lx) & ~ends
    # across a slit (on a lattice line x = 0, ±Lx or y = 0, ±Ly) the neighbouring panel's free
    # edge lies on the same line: only a node off the lattice lines can be a hanging one
    lx, ly = X[:, 0] / c.Lx, X[:, 1] / c.Ly
    slit = (np.abs(lx - np.round(lx)) < 1e-9) | (np.abs(ly - np.round(ly)) < 1e-9)
    return int(on[~slit].sum())


@pytest.mark.parametrize("name", ["SN", "AP"])
def test_crease_mesh_is_conforming_across_every_fold(name):
    c = build_cell(catalogue.get(name), mesh_size=COARSE)
    assert _hanging_nodes(c) == 0


def test_crease_wider_than_the_flap_is_refused():
    with pytest.raises(KiriskinError, match="crease_width"):
        build_cell(catalogue.get("AN"), crease_width=50.0)


def test_dummy_nodes_carry_the_force_of_a_periodic_plate(ccx, tmp_path):
    """A homogeneous periodic plate, stretched through the same dummy-node ties: the dummy
    node's reaction is E t H εx and εy = -ν εx (uniaxial stress), linear.

    ccx ties the reference node of an expanded shell, which leaves a through-thickness
    boundary layer at tied nodes: measured 4 % low at t/W = 0.05, 0.04 % at t/W = 0.005
    (the substrate's, where every periodic tie of the crease model sits)."""
    W, H, t, E, nu = 10.0, 6.0, 0.05, 2200.0, 0.38
    m = mesh_polygons({"a": (0, 0), "b": (W, 0), "c": (W, H), "d": (0, H)}, [["a", "b", "c", "d"]], 2.0)
    X = np.column_stack([m.nodes, np.zeros(len(m.nodes))])
    tol = 1e-9 * W
    # periodic pairs by coordinates (a plain plate: no slits)
    left, right = np.flatnonzero(X[:, 0] < tol), np.flatnonzero(X[:, 0] > W - tol)
    bottom, top = np.flatnonzero(X[:, 1] < tol), np.flatnonzero(X[:, 1] > H - tol)
    pairs = []
    for src, dst, s in ((left, right, (1, 0)), (bottom, top, (0, 1))):
        for i in dst:
            j = src[np.argmin(np.linalg.norm(X[src, :2] + np.array(s) * [W, H] - X[i, :2], axis=1))]
            pairs.append((i, j, s))
    # the corner (W, H) is an image of (0, 0) through both: keep one dependency per node
    seen, keep = set(), []
    for i, j, s in pairs:
        if i not in seen:
            seen.add(i)
            keep.append((i, j, s))
    # resolve chains: a master that is itself a dependent node
    dep = {i: (j, np.array(s)) for i, j, s in keep}
    final = []
    for i in dep:
        j, s = dep[i]
        while j in dep:
            j2, s2 = dep[j]
            j, s = j2, s + s2
        final.append((i, j, s))
    N = len(X)
    d1, d2 = N, N + 1
    eq = D.ties([f[0] for f in final], [f[1] for f in final], np.array([f[2] for f in final]), (d1, d2))
    model = D.ShellModel(np.concatenate([X, [[W, 0, 0], [0, H, 0]]]), m.elements, "S6",
                         np.zeros(len(m.elements), np.int64), (D.Section("p", t, E, nu),),
                         {"DUMMY": np.array([d1, d2]), "IMAGES": np.array([f[0] for f in final])}, eq)
    pin = int(np.argmin(np.linalg.norm(X, axis=1)))
    ex = 1e-3
    cards = D.model_cards(model) + ["*BOUNDARY"] + D.boundary([pin], 1, 3) + D.boundary([d1], 2, 3)
    cards += D.boundary([d2], 1, 1) + D.boundary([d2], 3, 3) + ["*STEP", "*STATIC", "*BOUNDARY"]
    cards += D.boundary([d1], 1, 1, ex * W) + ["*NODE PRINT, NSET=DUMMY", "U, RF", "*NODE PRINT, NSET=IMAGES", "RF",
                                               "*END STEP"]
    r = run("\n".join(cards) + "\n", tmp_path, job="plate")
    dat = read_dat(r.path(".dat"))
    _, ids, U = dat.series("displacements", "DUMMY")
    _, img_ids, RF = dat.series("forces", "IMAGES")
    o = np.argsort(ids)
    U = U[-1][o]
    shifts = {f[0] + 1: f[2] for f in final}
    F = sum(shifts[int(i)][:, None] * RF[-1][k] for k, i in enumerate(img_ids))  # (2, 3): reaction sum
    assert F[0, 0] == pytest.approx(E * t * H * ex, rel=TIE_TOL)
    assert U[1, 1] / H == pytest.approx(-nu * ex, rel=TIE_TOL)
    assert abs(F[1, 1]) < 1e-6 * F[0, 0]  # εy free: no force across y
    # ccx gives the dummy node itself no reaction (it belongs to no element): hence the sum
    _, _, RFd = dat.series("forces", "DUMMY")
    assert np.abs(RFd).max() < 1e-9 * F[0, 0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["SN", "SP", "AN", "AP"])
def test_ideal_fold_cell_follows_the_closed_form_to_08_theta_star(ccx, name):
    """Perfect hinges (coincident nodes tied in translation), seeded with the kinematic mode,
    panels held at z = 0: the one mechanism of the planar truss (m = 1) and of the planar ideal-fold
    bar-and-hinge cell (tests/test_sim_modes.py) is the path the shell follows, for all four designs.
    With free panels the ideal-fold cell has four more zero-energy modes, out of plane, for all four
    (kiriskin.sim.modes), so the shell may leave the closed form at no cost (free SP panels tilt 15°,
    docs/fe.md) and the free SN run takes minutes; the free-panel ν = -1 check is the crease test below."""
    d = catalogue.get(name)
    te = default_theta_end(d, 0.8)
    r = fe.run(Specimen(d, Cell()), Stretch(theta_end=te), shell=Shell(ideal_folds=True, mesh_size=COARSE),
               ccx=Ccx(procedure="static"), n_increments=4, planar=True)
    o = r.obs
    assert r.completed
    assert o.theta[-1] > 0.5 * te  # the stretch folded the cell (θ is ill-conditioned in εx near θ*)
    cf = closed_form(d, o.theta)
    np.testing.assert_allclose(o.eps_x, cf.eps_x, atol=KINEMATICS_TOL * np.abs(cf.eps_x).max())
    np.testing.assert_allclose(o.eps_y, cf.eps_y, atol=KINEMATICS_TOL * np.abs(cf.eps_y).max())
    np.testing.assert_allclose(o.h, cf.h, atol=KINEMATICS_TOL * np.nanmax(np.abs(cf.h)))
    assert o.distortion.max() < 1e-3  # the panels move rigidly (mm)
    if name == "SN":  # ν = -1 along the whole stretch
        np.testing.assert_allclose(o.eps_y / o.eps_x, 1.0, atol=KINEMATICS_TOL)


@pytest.mark.slow
def test_crease_cell_of_sn_is_auxetic_with_nu_minus_one(ccx):
    """The crease-strip SN cell (a coarse, wide-crease mesh for speed) follows ν = -1 within 2 %
    and needs a growing force: its folds have stiffness."""
    d = catalogue.get("SN")
    r = fe.run(Specimen(d, Cell()), Stretch(eps_end=0.012), shell=Shell(mesh_size=6.0, crease_width=1.0),
               ccx=Ccx(procedure="static"), n_increments=3)
    o = r.obs
    assert r.completed
    np.testing.assert_allclose(o.eps_y / o.eps_x, 1.0, atol=KINEMATICS_TOL)
    cf = closed_form(d, o.theta)
    np.testing.assert_allclose(o.eps_y, cf.eps_y, atol=KINEMATICS_TOL * np.abs(cf.eps_y).max())
    assert np.all(np.diff(o.force) > 0) and o.force[-1] > 0
    # stress is the force over the panel-region section, as kiriskin simulate defines it
    np.testing.assert_allclose(o.stress, o.force / (2 * r.cell.Lx * 0.55))


@pytest.mark.slow
def test_buckling_mode_of_the_flat_cell_is_periodic_and_out_of_plane(ccx, tmp_path):
    """Pass 1 of the imperfection workflow: *BUCKLE about the flat crease cell under tension."""
    from kiriskin.fe.analysis import BUCKLE_MIN_FACTOR, buckle_mode

    c = build_cell(catalogue.get("SN"), mesh_size=6.0, crease_width=1.0)
    phi, factors = buckle_mode(c, tmp_path)
    assert factors[0] >= BUCKLE_MIN_FACTOR and np.all(np.diff(factors) >= 0)
    z = np.abs(phi[: c.dummies[0], 2]).max()
    assert z > 10 * np.abs(phi[: c.dummies[0], :2]).max()  # an out-of-plane mode (pop-up)
    # the mode satisfies the periodic ties (the dummy nodes carry no out-of-plane part)
    eq = c.model.equations
    rows = eq.nodes[eq.dofs[:, 0] == 3][:, :2]
    np.testing.assert_allclose(phi[rows[:, 0], 2], phi[rows[:, 1], 2], atol=1e-4 * z)
    # the chosen mode lifts the tips the way the design pops up (positively correlated)
    HN = c.hinge_nodes
    tip = phi[HN[:, 1], 2] - phi[HN[:, [0, 2, 3]], 2].mean(axis=1)
    assert tip @ c.hinge_popup > 0


def test_mass_scale_scales_only_the_dynamic_decks_densities():
    """``mass_scale`` multiplies every ``*DENSITY`` of the cell's ``*DYNAMIC`` deck and leaves the static
    deck alone; a non-positive or non-finite value is refused by name (before any run)."""
    from kiriskin.fe.analysis import _stretch_deck

    cell = build_cell(catalogue.get("SN"), mesh_size=8.0, crease_width=1.6)

    def densities(deck: str) -> list[float]:
        lines = deck.splitlines()
        return [float(lines[i + 1]) for i, line in enumerate(lines) if line.startswith("*DENSITY")]

    base = densities(_stretch_deck(cell, 0.1, procedure="dynamic", n_increments=2))
    heavy = densities(_stretch_deck(cell, 0.1, procedure="dynamic", n_increments=2, mass_scale=1e3))
    static = densities(_stretch_deck(cell, 0.1, procedure="static", n_increments=2, mass_scale=1e3))
    assert len(base) == len(heavy) >= 2
    assert np.allclose(heavy, 1e3 * np.array(base), rtol=1e-12) and static == base
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(KiriskinError, match="mass_scale"):
            Ccx(mass_scale=bad)
