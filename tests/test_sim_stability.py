"""The stability of a path's states and its critical points (kiriskin.sim.stability): the count of negative
eigenvalues against a dense eigensolver, the Euler strut's bifurcations against linear buckling (load and
mode), the von Mises truss's limit points under arc-length control, and the outputs that report them."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp

from kiriskin.cli import main
from kiriskin.sim.arclength import solve_mgdcm
from kiriskin.sim.bc import NodalLoad, Support
from kiriskin.sim.buckling import linear_buckling
from kiriskin.sim.laws import linear
from kiriskin.sim.model import Model
from kiriskin.sim.newton import solve_newton
from kiriskin.sim.problem import Problem
from kiriskin.sim.stability import count_negative_pivots, critical_points, summary_line
from kiriskin.sim.stepping import MGDCM, NEWTON

from test_sim_buckling import truss_strut

#: The bifurcation's interpolated load factor against linear buckling's (first and second mode).
BIFURCATION_TOL = (0.005, 0.01)
#: |cos| of the critical mode against the buckling mode.
MODE_COS = (0.9999, 0.99)


@pytest.mark.parametrize("seed", range(6))
def test_the_count_is_the_dense_eigensolvers(seed):
    """Sylvester's inertia of the no-pivoting LDLᵀ against numpy's eigenvalues, on random sparse symmetric
    matrices with a known spectrum (Q diag(w) Qᵀ made sparse-banded by a random banded Q is not sparse;
    so: a sparse symmetric matrix, its eigenvalues counted densely)."""
    rng = np.random.default_rng(seed)
    n = 40
    A = sp.random(n, n, density=0.1, random_state=rng)
    K = (A + A.T + sp.diags(rng.uniform(-1.5, 3.0, n))).tocsc()
    w = np.linalg.eigvalsh(K.toarray())
    got = count_negative_pivots(K, rng.permutation(n))
    assert got in (-1, int(np.sum(w < 0)))  # -1 only if a pivot is exactly zero
    assert count_negative_pivots(K + 10 * sp.eye(n, format="csc"), np.arange(n)) == int(np.sum(w + 10 < 0))


@pytest.fixture(scope="module")
def strut():
    m, bcs = truss_strut()
    p = Problem.build(m, bcs)
    r = linear_buckling(p, n_modes=2)
    path = solve_newton(p, 4.6 * r.factors[0], NEWTON.with_(increments=23))
    return r, path


def test_the_perfect_strut_bifurcates_at_the_buckling_loads(strut):
    """The straight strut under a growing end load stays straight (the primary path), loses its stability at
    the Euler load and again at the second buckling load: two bifurcations, at linear buckling's factors,
    with its modes (an independent route: the generalised eigenproblem of the unloaded state)."""
    r, path = strut
    assert path.completed
    kinds = [c["kind"] for c in path.critical]
    assert kinds == ["bifurcation", "bifurcation"]
    for i, c in enumerate(path.critical):
        lo, hi = c["load_factor"]
        assert lo < r.factors[i] < hi
        assert c["estimate"] == pytest.approx(r.factors[i], rel=BIFURCATION_TOL[i])
        assert (c["negative_before"], c["negative_after"]) == (i, i + 1) and not c["stable_after"]
        mode = r.modes[i][: len(c["mode"])]
        cos = abs(np.dot(c["mode"], mode)) / np.linalg.norm(c["mode"]) / np.linalg.norm(mode)
        assert cos > MODE_COS[i]
    assert np.all(path.negative[path.lam < 0.99 * r.factors[0]] == 0)
    assert path.negative[-1] == 2 and not path.stable[-1]


def test_the_von_mises_truss_passes_two_limit_points_under_arc_length():
    """Past P_lim = 2 EA h³ / (3√3 L0³) the arc-length path descends unstable (one negative eigenvalue)
    and turns again at the lower limit point, where it is stable again."""
    h, EA = 0.2, 100.0
    nodes = np.array([[-1.0, 0, 0], [1.0, 0, 0], [0, h, 0]])
    m = Model(nodes, np.array([[0, 2], [1, 2]]), np.array([1.0, 1.0]), EA, np.zeros((0, 4), int), [], [], [], [],
              bar_law=linear)
    p = Problem.build(m, (Support([0, 1]), Support([2], "xz"), NodalLoad([2], "y", -1.0)))
    p_lim = 2 * EA * h**3 / (3 * np.sqrt(3) * np.hypot(1.0, h) ** 3)
    path = solve_mgdcm(p, lam_bar=0.1 * p_lim, stepping=MGDCM.with_(increments=40))
    assert [c["kind"] for c in path.critical] == ["limit", "limit"]
    first, second = path.critical
    assert (first["negative_before"], first["negative_after"]) == (0, 1)
    assert (second["negative_before"], second["negative_after"]) == (1, 0) and second["stable_after"]
    assert first["estimate"] == pytest.approx(p_lim, rel=0.02)  # the largest λ near the turn
    assert second["estimate"] == pytest.approx(-p_lim, rel=0.1)
    unstable = path.negative == 1
    assert np.all(np.abs(path.lam[unstable]) <= p_lim * (1 + 1e-9))


def test_critical_points_of_counts():
    assert critical_points([0, 1, 2, 3], [0, 0, 0, 0]) == ()
    assert critical_points([0, 1, 2, 3], [0, -1, 1, 1]) == ()  # an unknown count hides the change
    (c,) = critical_points([0, 1, 2, 3], [0, 0, 2, 0], jumps=(3,))[1:]
    assert c["kind"] == "jump" and c["stable_after"]
    assert "last state stable" in summary_line((), [0, 0])
    assert "unstable (2 negative" in summary_line((), [0, 2])


def test_simulate_reports_the_stability(capsys, tmp_path):
    rc = main(["-q", "simulate", "SN", "--cell", "--strain", "0.02", "--increments", "4", "--json",
               "--csv", str(tmp_path / "sn.csv")])
    assert rc == 0
    rec = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert rec["stability"] == {"critical_points": [], "negative_eigenvalues_end": 0, "stable_end": True}
    head, *rows = (tmp_path / "sn.csv").read_text().splitlines()
    assert head.split(",")[-1] == "negative_eigenvalues"
    assert all(r.split(",")[-1] == "0" for r in rows)
    rc = main(["-q", "simulate", "SN", "--cell", "--strain", "0.02", "--increments", "4"])
    assert "stability: no critical point crossed; last state stable" in capsys.readouterr().out


#: The switched strut's load against the pinned elastica's at its midspan deflection (the truss strut's
#: chords and shortening aside).
ELASTICA_TOL = 0.05


def test_branch_stable_moves_the_strut_to_its_buckled_branch(strut):
    """With ``branch="stable"`` the strut leaves the straight (unstable) path at its bifurcation for the
    buckled one: every state stable, a lower potential, and a load at its deflection that the pinned
    elastica gives (an independent route: P/P_cr = (2K(p)/π)², δ/L = p/K(p), K the complete elliptic
    integral of the first kind of modulus p)."""
    from scipy.optimize import brentq
    from scipy.special import ellipk

    r, _ = strut
    m, bcs = truss_strut()
    p = Problem.build(m, bcs)
    primary = solve_newton(p, 1.3 * r.factors[0], NEWTON.with_(increments=13))
    stable = solve_newton(p, 1.3 * r.factors[0], NEWTON.with_(increments=13, branch="stable"))
    assert primary.completed and stable.completed
    assert primary.negative[-1] == 1 and np.all(stable.negative == 0)
    (c,) = stable.critical
    assert c["switched"] and c["kind"] == "bifurcation" and c["stable_after"] and c["negative_after"] == 1
    assert c["potential_branch"] < c["potential_primary"]
    lateral = lambda path: np.abs(path.z[-1][1:3 * m.n_nodes:3]).max()  # noqa: E731
    assert lateral(primary) < 0.01 and lateral(stable) > 5.0
    L = 40.0 + 2 * 1.0  # pin to pin
    delta = lateral(stable) / L
    k = brentq(lambda q: q / ellipk(q * q) - delta, 1e-6, 0.8)  # δ/L rises to its maximum near p = 0.8
    assert stable.lam[-1] / r.factors[0] == pytest.approx((2 * ellipk(k * k) / np.pi) ** 2, rel=ELASTICA_TOL)


def test_the_branch_option_is_checked():
    from kiriskin.errors import DesignError

    with pytest.raises(DesignError, match="^branch must satisfy"):
        NEWTON.with_(branch="lowest")
    rc = main(["-q", "simulate", "SN", "--cell", "--arc-length", "--branch", "stable"])
    assert rc == 2


def test_the_critical_mode_is_the_same_in_every_run():
    """ARPACK starts from a random vector; the mode (and so which way a branch switch pushes first) must
    not depend on it: a seeded start and the largest component positive."""
    from kiriskin.sim.stability import critical_mode

    rng = np.random.default_rng(4)
    A = sp.random(30, 30, density=0.2, random_state=rng)
    K = (A + A.T + sp.diags(rng.uniform(0.5, 2.0, 30))).tocsc()
    (mu1, v1), (mu2, v2) = critical_mode(K), critical_mode(K)
    assert mu1 == mu2 and np.array_equal(v1, v2)
    assert v1[np.argmax(np.abs(v1))] > 0
    w = np.linalg.eigvalsh(K.toarray())
    assert mu1 == pytest.approx(w[np.argmin(np.abs(w))], rel=1e-8)
