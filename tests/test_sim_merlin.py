"""MERLIN2-exact N5B8 builder, MERLIN2 inputs as CLI runs, and the Miura fold against MERLIN2's rules.

The reference here is MERLIN2's rules (Liu & Paulino 2017; MERLIN2, 2018) written out again, panel by
panel, in plain loops and closed-form geometry: it shares no code with
:func:`kiriskin.sim.model.from_panels`.
"""

import csv
import json
import math

import numpy as np
import pytest

from kiriskin.cli import main
from kiriskin.sim import bc as B
from kiriskin.sim.formats import PanelMesh, write_merlin
from kiriskin.sim.miura import miura_geometry
from kiriskin.sim.model import Model, Stiffness, from_panels, merlin2_polygon_centre
from kiriskin.sim.newton import solve_newton
from kiriskin.sim.stepping import NEWTON
from kiriskin.sim.problem import Problem

#: Element-by-element agreement of the builder with the rules (relative).
EXACT = 1e-12
#: The fold on kiriskin's model against the fold on the reference model (of the maximum force).
FOLD_TOL = 5e-3
#: The CLI's reactions against the direct run (relative to the largest).
CLI_TOL = 1e-9

E, NU, T, LS = 1e3, 0.3, 0.01, 0.7


def general_miura(nx=4, ny=3, seed=3):
    """A generalised Miura sheet: the Miura nodes moved at random in x, y and z, so that every
    panel is a general non-planar quad (no parallelograms, unequal diagonals)."""
    X, P = miura_geometry(nx, ny, a=1.0, b=1.3, gamma=1.1, beta=0.4)
    X = X + 0.08 * np.random.default_rng(seed).standard_normal(X.shape)
    return X, P


def closest_on_line(p, u, q, v):
    """Parameters (s, r) of the closest points p + s u, q + r v of two lines (closed form)."""
    w = p - q
    a, b, c, d, e = u @ u, u @ v, v @ v, u @ w, v @ w
    den = a * c - b * b
    return (b * e - c * d) / den, (a * e - b * d) / den


def dihedral(x1, x2, x3, x4):
    """MERLIN2's dihedral angle of hinge [x1 x2 x3 x4] in [0, 2 pi) (Liu & Paulino 2017)."""
    rkj, rij, rkl = x2 - x1, x3 - x1, x2 - x4
    m, n = np.cross(rij, rkj), np.cross(rkj, rkl)
    s = np.sign(n @ rij) or 1.0
    # the angle between m and n by atan2 (acos loses sqrt(eps) near flat hinges)
    return (s * math.atan2(np.linalg.norm(np.cross(m, n)), m @ n)) % (2 * math.pi)


def merlin2_rules(X, panels, *, E, nu, t, Ls):
    """Nodes, bars {(i, j): area} and hinges {(axis, wings): (k, rest, kind)} by MERLIN2's rules."""
    G = E * t ** 3 / (12 * (1 - nu * nu))
    nodes = [np.asarray(x, float) for x in X]
    bars, hinges, edge_wing = {}, {}, {}
    for p in panels:
        P = [nodes[i] for i in p]
        L1, L2 = np.linalg.norm(P[2] - P[0]), np.linalg.norm(P[3] - P[1])
        s, r = closest_on_line(P[0], (P[2] - P[0]) / L1, P[1], (P[3] - P[1]) / L2)
        c_xyz = P[0] + s * (P[2] - P[0]) / L1 if L1 < L2 else P[1] + r * (P[3] - P[1]) / L2
        c = len(nodes)
        nodes.append(c_xyz)
        sides = [np.linalg.norm(P[(k + 1) % 4] - P[k]) for k in range(4)]
        W, H = (sides[0] + sides[2]) / 2, (sides[1] + sides[3]) / 2
        for k in range(4):
            i, j = int(p[k]), int(p[(k + 1) % 4])
            area = t * abs(H * H - nu * W * W) / (2 * H * (1 - nu * nu)) if k % 2 == 0 else \
                t * abs(W * W - nu * H * H) / (2 * W * (1 - nu * nu))
            key = (min(i, j), max(i, j))
            bars[key] = bars.get(key, 0.0) + area
            bars[(int(p[k]), c)] = t * nu * (H * H + W * W) ** 1.5 / (2 * H * W * (1 - nu * nu))
            edge_wing.setdefault(key, []).append(c)
            D = np.linalg.norm(c_xyz - P[k]) + np.linalg.norm(c_xyz - P[(k + 2) % 4])  # this spoke's diagonal
            kb = G * (D / t) ** (1 / 3) / D
            wings = (int(p[k - 1]), int(p[(k + 1) % 4]))
            hinges[((int(p[k]), c), frozenset(wings))] = (
                kb, dihedral(nodes[c], nodes[p[k]], nodes[wings[0]], nodes[wings[1]]), "bend")
    for (i, j), w in edge_wing.items():
        if len(w) == 2:
            Lf = np.linalg.norm(nodes[j] - nodes[i])
            Kl, Km = G / Ls, 0.55 * G * (Lf / t) ** (1 / 3)
            hinges[((i, j), frozenset(w))] = (1 / (1 / Kl + 1 / Km) / Lf,
                                               dihedral(nodes[i], nodes[j], nodes[w[0]], nodes[w[1]]), "fold")
    return np.array(nodes), bars, hinges


def model_elements(m: Model):
    bars = {tuple(sorted(map(int, b))): a for b, a in zip(m.bars, m.bar_area)}
    hinges = {}
    for h, k, th in zip(m.hinges, m.hinge_k, m.hinge_rest):
        axis = tuple(sorted(map(int, h[:2])))
        hinges[(axis, frozenset(map(int, h[2:])))] = (k, th)
    return bars, hinges


def test_merlin2_builder_equals_merlin2_rules_element_by_element():
    X, P = general_miura()
    m = from_panels(X, P, thickness=T, builder="merlin2", stiffness=Stiffness(E=E, nu=NU, length_scale=LS))
    nodes, bars, hinges = merlin2_rules(X, P, E=E, nu=NU, t=T, Ls=LS)
    assert np.abs(m.nodes - nodes).max() <= EXACT * np.ptp(X)
    mb, mh = model_elements(m)
    assert set(mb) == set(bars)
    assert max(abs(mb[b] / bars[b] - 1) for b in bars) <= EXACT
    assert set(mh) == set(hinges)
    assert max(abs(mh[h][0] / hinges[h][0] - 1) for h in hinges) <= EXACT
    # the rest angles (either orientation of the wings gives theta or 2 pi - theta)
    assert max(min(abs(mh[h][1] - hinges[h][1]), abs(mh[h][1] + hinges[h][1] - 2 * math.pi))
               for h in hinges) <= 1e-10
    # per-spoke calibration is what makes the difference: the two diagonals of a panel differ
    kb = [v[0] for v in hinges.values() if v[2] == "bend"]
    assert max(kb) / min(kb) > 1.2


def test_default_builder_is_merlin2_for_quads_and_centroid_for_octagons():
    X, P = general_miura(3, 2, seed=5)
    auto, exact = (from_panels(X, P, thickness=T, builder=b, stiffness=Stiffness(E=E, nu=NU)) for b in ("auto", "merlin2"))
    assert np.array_equal(auto.nodes, exact.nodes) and np.array_equal(auto.hinge_k, exact.hinge_k)
    cen = from_panels(X, P, thickness=T, builder="centroid", stiffness=Stiffness(E=E, nu=NU))
    assert np.abs(cen.nodes - exact.nodes).max() > 1e-3  # non-parallelograms: the centres differ
    ang = np.linspace(0, 2 * math.pi, 9)[:-1]
    octo = np.c_[np.cos(ang) * (1 + 0.3 * np.sin(3 * ang)), np.sin(ang), np.zeros(8)]
    a = from_panels(octo, [list(range(8))], thickness=T, stiffness=Stiffness(E=E, nu=NU))
    c = from_panels(octo, [list(range(8))], thickness=T, builder="centroid", stiffness=Stiffness(E=E, nu=NU))
    assert np.array_equal(a.nodes, c.nodes) and np.array_equal(a.hinge_k, c.hinge_k)
    with pytest.raises(Exception, match="builder"):
        from_panels(X, P, builder="n4b5")


def test_merlin2_polygon_centre_minimises_its_objective():
    from scipy.optimize import minimize

    rng = np.random.default_rng(1)
    ang = np.sort(rng.uniform(0, 2 * math.pi, 7))
    P = np.c_[np.cos(ang) * 2.0, np.sin(ang), 0.05 * rng.standard_normal(7)]
    i, j = np.triu_indices(7, 2)
    keep = ~((i == 0) & (j == 6))
    i, j = i[keep], j[keep]

    def f(c):
        return float(np.sum(np.linalg.norm(np.cross(P[j] - c, P[i] - c), axis=1)
                            / np.sum((P[j] - P[i]) ** 2, axis=1)))

    c = merlin2_polygon_centre(P)
    ref = minimize(f, P.mean(axis=0), method="Nelder-Mead", options=dict(xatol=1e-12, fatol=1e-15,
                                                                        maxiter=20000)).x
    assert f(c) <= f(ref) + 1e-12
    assert np.linalg.norm(c - ref) <= 1e-6 * np.ptp(P)


def reference_model(X, P, *, E, nu, t, Ls) -> Model:
    """A :class:`Model` holding exactly the elements of :func:`merlin2_rules` (MERLIN2-built data)."""
    nodes, bars, hinges = merlin2_rules(X, P, E=E, nu=nu, t=t, Ls=Ls)
    hk = list(hinges.items())
    hin = np.array([[*axis, *sorted(w)] for (axis, w), _ in hk], dtype=np.int64)
    rest = np.array([dihedral(*nodes[h]) for h in hin])  # the wings' order as stored
    return Model(nodes=nodes, bars=np.array(list(bars)), bar_area=np.array(list(bars.values())),
                 bar_modulus=E, hinges=hin, hinge_k=np.array([v[0] for _, v in hk]), hinge_rest=rest,
                 hinge_length=np.linalg.norm(nodes[hin[:, 1]] - nodes[hin[:, 0]], axis=1),
                 hinge_law=np.array([0 if v[2] == "fold" else 1 for _, v in hk]))


def fold_bcs(X, nx, ny, squeeze):
    """The Miura fold: left edge held in x (one corner in y, z; the other in z), the right edge
    pushed along -x by ``squeeze`` of the length."""
    i = np.arange(len(X)) // (ny + 1)
    left, right = np.flatnonzero(i == 0), np.flatnonzero(i == nx)
    return (B.Support(left, "x"), B.Support(left[:1], "yz"), B.Support(left[-1:], "z"),
            B.Prescribed(right, "x", -squeeze * np.ptp(X[:, 0])))


def test_miura_fold_past_its_limit_equals_the_run_on_merlin2_built_data():
    nx = ny = 5
    X, P = miura_geometry(nx, ny, a=1.0, b=1.3, gamma=1.1, beta=0.3)
    bcs = fold_bcs(X, nx, ny, 0.4)
    runs = {}
    for name, m in (("kiriskin", from_panels(X, P, thickness=T, stiffness=Stiffness(E=E, nu=NU, length_scale=LS))),
                    ("merlin2", reference_model(X, P, E=E, nu=NU, t=T, Ls=LS)),
                    ("centroid", from_panels(X, P, thickness=T, builder="centroid", stiffness=Stiffness(E=E, nu=NU, length_scale=LS)))):
        path = solve_newton(Problem.build(m, bcs), 1.0, NEWTON.with_(increments=40))
        assert path.completed, (name, path.message)
        runs[name] = path
    grid = np.linspace(0, 1, 201)
    f = {k: np.interp(grid, p.lam, p.reaction) for k, p in runs.items()}
    fmax = np.abs(f["merlin2"]).max()
    peak = int(np.argmax(np.abs(f["merlin2"])))
    assert 0.05 < grid[peak] < 0.6 and np.abs(f["merlin2"][-40:]).max() < 0.95 * fmax  # past a limit point
    assert np.abs(f["kiriskin"] - f["merlin2"]).max() <= FOLD_TOL * fmax
    assert np.abs(f["centroid"] - f["merlin2"]).max() > 4 * FOLD_TOL * fmax  # the test can tell the builders apart


def miura_fold_file(path, nx=3, ny=3, squeeze=0.2, force=None):
    """The fold of :func:`fold_bcs` as a MERLIN2 input (Supp flags, Load = end displacements, or
    end forces ``force`` per node)."""
    X, P = miura_geometry(nx, ny, a=1.0, b=1.3, gamma=1.1, beta=0.3)
    i = np.arange(len(X)) // (ny + 1)
    left, right = np.flatnonzero(i == 0), np.flatnonzero(i == nx)
    supp = np.array([[n, 1, int(n == left[0]), int(n in (left[0], left[-1]))] for n in left], float)
    push = -squeeze * np.ptp(X[:, 0]) if force is None else -force
    load = np.array([[n, push, 0, 0] for n in right], float)
    write_merlin(path, PanelMesh(X, tuple(P), supp, load))
    return X, P, right


def test_cli_merlin_input_runs_as_displacement_control_and_reports_each_increment(tmp_path, capsys):
    f = tmp_path / "fold.m"
    X, P, right = miura_fold_file(f)
    args = ["simulate", "--merlin", str(f), "--E", str(E), "--nu", str(NU), "--thickness", str(T),
            "--length-scale", str(LS), "--increments", "8"]
    assert main(args + ["--json", "--csv", str(tmp_path / "r.csv")]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["increment"] for r in rows] == list(range(len(rows))) and rows[-1]["load_factor"] == 1.0
    assert set(rows[0]) == {"step", "increment", "load_factor", "reactions", "negative_eigenvalues"}
    assert sorted({n for n, a, _ in rows[-1]["reactions"]}) == right.tolist()
    assert {a for _, a, _ in rows[-1]["reactions"]} == {0}
    # the same fold run directly: the reactions' sum times the displacement is the path's reaction
    m = from_panels(X, P, thickness=T, stiffness=Stiffness(E=E, nu=NU, length_scale=LS))
    path = solve_newton(Problem.build(m, fold_bcs(X, 3, 3, 0.2)), 1.0, NEWTON.with_(increments=8))
    assert np.allclose([r["load_factor"] for r in rows], path.lam)
    assert [r["negative_eigenvalues"] for r in rows] == path.negative.tolist()
    total = np.array([sum(v for _, _, v in r["reactions"]) for r in rows])
    ref = path.reaction / (-0.2 * np.ptp(X[:, 0]))
    assert np.abs(total - ref).max() <= CLI_TOL * np.abs(ref).max() and np.abs(ref).max() > 0
    with open(tmp_path / "r.csv") as fh:
        table = list(csv.reader(fh))
    assert table[0][:2] == ["increment", "load_factor"] and len(table) == len(rows) + 1
    assert table[0][2] == f"reaction_{right[0]}_x"
    # force control: Load rows as forces, followed by MGDCM; the supports balance the loads
    miura_fold_file(f, force=1e-3)
    args[-1] = "6"
    assert main(args + ["--force", "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 7 and rows[-1]["load_factor"] > 0
    load = -1e-3 * len(right)
    for r in rows[1:]:
        fx = sum(v for _, a, v in r["reactions"] if a == 0)
        assert abs(fx + r["load_factor"] * load) <= 1e-7 * abs(load * r["load_factor"])


@pytest.mark.parametrize("text, match", [
    ("Node = [0 0 0; 1 0 x];\nPanel = {[1 2 3]};\n", r"bad.m:1: Node: not a number: 'x'"),
    ("Node = [0 0 0; 1 0 0;\n 0 1];\nPanel = {[1 2 3]};\n", r"bad.m:2: Node: a row must have 3 columns"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\n\nPanel = {[1 2 3];\n [1 2 4]};\n", r"bad.m:4: Panel 2 must have"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 3]};\nSupp = [1 1 1 1;\n 9 1 1 1];\n", r"bad.m:4: Supp: the node"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 3]};\nSupp = [1 1 2 1];\n", r"bad.m:3: Supp: the fixity"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 3]};\nLoad = [1 1 0 0]\n", r"bad.m:3: Load: expected"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 3]};\nSupp = [1 1 1 1];\nLoad = [1 1 0 0];\n",
     r"Load: node 1 has a non-zero displacement along x, which Supp fixes"),
    ("Node = [0 0 0; 1 0 0; 0 1 0];\nPanel = {[1 2 3]};\n", r"no Load rows"),
])
def test_cli_merlin_bad_files_name_the_key_and_line(tmp_path, capsys, text, match):
    f = tmp_path / "bad.m"
    f.write_text(text)
    assert main(["simulate", "--merlin", str(f)]) == 2
    err = capsys.readouterr().err
    assert __import__("re").search(match, err), err


@pytest.mark.slow
def test_20x20_miura_fold_runs_past_its_limit_point_to_the_end():
    from kiriskin.sim.miura import fold_bcs, miura

    m = miura(20, 20, beta=0.3, thickness=T, stiffness=Stiffness(E=E, nu=NU))
    path = solve_newton(Problem.build(m, fold_bcs(m, 0.15)), 1.0,
                        NEWTON.with_(increments=10, snap=True, fast_iter=10))
    assert path.completed and path.lam[-1] == 1.0, path.message
    assert path.reaction.max() > 1.03 * path.reaction[-1] > 0  # the force rose and fell: past its limit
    # the force grows with the width: the 20 x 20 fold needs more than twice the 5 x 5's
    small = miura(5, 5, beta=0.3, thickness=T, stiffness=Stiffness(E=E, nu=NU))
    ref = solve_newton(Problem.build(small, fold_bcs(small, 0.15)), 1.0, NEWTON.with_(increments=10))
    assert ref.completed and path.reaction.max() > 2 * ref.reaction.max()
