"""The stability of the states along a path, and the critical points between them.

At every converged increment the reduced tangent ``K`` (free dofs, prescribed ones held) is
classified by its **inertia**, the number of its negative eigenvalues (:func:`negative_eigenvalues`):
0 is a stable state (a strict local minimum of the potential under the prescribed displacements or
loads), ``n > 0`` a saddle with ``n`` directions of descent. Where the count changes between two
increments the path has crossed a **critical point** (:func:`critical_points`):

* a **limit point** when the load factor turns there (λ has an extremum: only under load or
  arc-length control, where λ is free);
* a **jump** when the increment was reached by a jump past a snap (``SolutionPath.jumps``);
* otherwise a **bifurcation**: an eigenvalue crosses zero while the load factor goes on — another
  equilibrium branch meets the path there. Newton follows the primary branch on by default; past a
  bifurcation to a positive count it is **unstable**, a branch that a test, with its imperfections,
  leaves. With ``Stepping(branch="stable")`` it moves to the stable branch there
  (:func:`switch_branch`).

The count: CHOLMOD's ``LLᵀ`` (with ``cvxopt``) accepts a positive definite ``K`` — 0, no more
work; otherwise an ``LDLᵀ`` in the problem's order (SuperLU's LU of ``K[p][:, p]`` with no
pivoting, whose ``U = D Lᵀ``), and by Sylvester's law of inertia the number of negative pivots is
the number of negative eigenvalues. A factorisation that needs a pivot exchange (an exactly zero
pivot) gives no count (``-1``). The **critical mode** is the eigenvector of the eigenvalue of ``K``
nearest zero at the first increment past the change (:func:`critical_mode`, shift-invert Lanczos).

>>> import numpy as np, scipy.sparse as sp
>>> from kiriskin.sim.problem import Problem
>>> K = sp.diags([3.0, -1.0, 2.0, -0.5], format="csc")
>>> count_negative_pivots(K, np.arange(4))
2
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from kiriskin.sim.ordering import ldl_pivots

#: Kinds of critical points.
KINDS: tuple[str, ...] = ("limit", "bifurcation", "jump")


def count_negative_pivots(K: sp.spmatrix, perm: np.ndarray) -> int:
    """Negative pivots of the no-pivoting LDLᵀ of the symmetric ``K[p][:, p]`` (= negative eigenvalues of
    ``K``, Sylvester; :func:`~kiriskin.sim.ordering.ldl_pivots`), or ``-1`` when it needs a row exchange or
    fails."""
    if K.shape[0] == 0:
        return 0
    d = ldl_pivots(K, perm)
    return -1 if d is None else int(np.count_nonzero(d < 0))


def negative_eigenvalues(problem, K: sp.spmatrix) -> int:
    """The number of negative eigenvalues of the reduced tangent ``K`` of ``problem`` (``-1``: unknown)."""
    from kiriskin.sim.problem import _cholesky_pattern, _on_pattern

    o = problem._order
    n = K.shape[0]
    if n == 0:
        return 0
    if "perm" in o and _on_pattern(K, problem.reduced):
        chol = _cholesky_pattern(o)
        if chol is not None and chol.factor(K.data[o["gather"]], o["perm"]) is not None:
            return 0
    return count_negative_pivots(K, o.get("perm", np.arange(n)))


#: Seed of the shift-invert iteration's start vector: ARPACK's own is random, and so would be the mode's
#: sign and, through it, which of two mirror branches a switch takes first.
MODE_SEED: int = 0


def critical_mode(K: sp.spmatrix) -> tuple[float, np.ndarray] | None:
    """The eigenvalue of ``K`` nearest zero and its unit eigenvector (free dofs; its largest component
    positive, so that the same ``K`` gives the same mode in every run), or ``None`` when the shift-invert
    iteration fails (``K`` singular to round-off, or no convergence)."""
    n = K.shape[0]
    if n < 3:
        w, v = np.linalg.eigh(K.toarray())
        i = int(np.argmin(np.abs(w)))
        mu, x = float(w[i]), v[:, i]
    else:
        v0 = np.random.default_rng(MODE_SEED).standard_normal(n)
        try:
            w, v = spla.eigsh(sp.csc_matrix(K), k=1, sigma=0.0, which="LM", v0=v0)
        except (RuntimeError, spla.ArpackError, spla.ArpackNoConvergence):
            return None
        mu, x = float(w[0]), v[:, 0] / np.linalg.norm(v[:, 0])
    return mu, x if x[np.argmax(np.abs(x))] > 0 else -x


def crossing(problem, before, after) -> dict | None:
    """What is known of the eigenvalue that crossed zero between two recorded states' tangents: the
    eigenvalue nearest zero of each (``before`` may be ``None``) and the critical mode past the change
    (full dofs, :meth:`~kiriskin.sim.bc.ConstraintMap` ``T``: node displacements first), or ``None``
    when the mode cannot be computed; ``mode_node`` the node that moves most in it."""
    m = critical_mode(after)
    if m is None:
        return None
    mu_b, v = m
    mu_a = None
    if before is not None:
        ma = critical_mode(before)
        mu_a = None if ma is None else ma[0]
    full = problem.dofs.T @ v
    nu = 3 * problem.dofs.n_nodes
    node = int(np.argmax(np.linalg.norm(full[:nu].reshape(-1, 3), axis=1))) if nu else -1
    scale = np.max(np.abs(full))
    return {"eigenvalue": mu_b, "eigenvalue_before": mu_a, "mode": full / scale, "mode_node": node,
            "mode_free": v / scale}


def _turns(lam: np.ndarray, i: int) -> bool:
    """Whether the load factor turns at increment ``i - 1`` or ``i`` (an extremum of λ)."""
    d = np.diff(lam)
    around = d[max(i - 2, 0):min(i + 1, len(d))]
    nz = around[np.abs(around) > 0]
    return bool(len(nz) > 1 and np.any(np.sign(nz[1:]) != np.sign(nz[:-1])))


def _turning_value(lam: np.ndarray, i: int) -> float:
    """λ at the increment nearest ``i`` (among ``i - 2 … i + 1``) where it turns (its steps change sign)."""
    best = None
    for j in range(max(i - 2, 1), min(i + 2, len(lam) - 1)):
        a, b = lam[j] - lam[j - 1], lam[j + 1] - lam[j]
        if a * b < 0 and (best is None or abs(j - i + 0.5) < abs(best - i + 0.5)):
            best = j
    return float(lam[best]) if best is not None else float("nan")


#: A branch switch's push along the critical mode, as fractions of the model's largest extent (tried in
#: turn until one relaxes onto a stable state away from the primary one).
SWITCH_AMPLITUDES: tuple[float, ...] = (1e-3, 1e-2)
#: A relaxed state this close to the primary one (of the push) is the primary branch again.
SWITCH_RETURN: float = 0.1


def switch_branch(problem, q: np.ndarray, lam: float, ev, mode_free: np.ndarray, *, tol, floors):
    """The stable equilibrium at ``lam`` on the branch that meets the unstable state ``(q, ev)`` along
    ``mode_free`` (the critical mode, free dofs, largest full component 1): ``q`` pushed both ways by each
    of :data:`SWITCH_AMPLITUDES` × the model's extent and relaxed by descent on the potential
    (:func:`kiriskin.sim.equilibrium.relax`, positive definite steps); of the stable states that did not
    return to the primary one, the one of lowest potential (the + push first on a tie). Returns
    ``(q, evaluation, iterations, potential_primary, potential_branch)`` or ``None``."""
    from kiriskin.sim.equilibrium import potential, relax
    from kiriskin.sim.problem import SolverError

    m = problem.model
    size = float(np.max(np.ptp(m.nodes, axis=0))) if len(m.nodes) else 1.0
    pi0 = potential(problem, ev)
    for a in SWITCH_AMPLITUDES:
        found = []
        for sign in (1.0, -1.0):
            push = sign * a * size * mode_free
            try:
                q1, ev1, its = relax(problem, q + push, lam, tol=tol, floors=floors, definite=True)
            except SolverError:
                continue
            if np.linalg.norm(q1 - q) < SWITCH_RETURN * np.linalg.norm(push):
                continue
            if negative_eigenvalues(problem, ev1.tangent) != 0:
                continue
            found.append((potential(problem, ev1), q1, ev1, its))
        if found:
            pi, q1, ev1, its = min(found, key=lambda f: f[0])
            if pi < pi0:
                return q1, ev1, its, pi0, pi
    return None


def critical_points(lam, negative, jumps=(), modes: dict | None = None,
                    switches: dict | None = None) -> tuple[dict, ...]:
    """The critical points of a path: one record per increment ``i`` whose count of negative eigenvalues
    differs from increment ``i - 1``'s (both known): ``increment``, ``load_factor`` (λ at ``i - 1`` and
    ``i``: the point lies between), ``kind`` (:data:`KINDS`), ``negative_before``, ``negative_after``,
    ``stable_after``, ``estimate`` (a bifurcation's or jump's λ where the eigenvalue nearest zero,
    interpolated linearly between the two states, vanishes; a limit point's, λ at the increment where
    it turns, a bound of the turn's value); with ``modes`` (increment → :func:`crossing`) its
    ``eigenvalue``, ``eigenvalue_before``, ``mode`` (full dofs, largest component 1) and ``mode_node``.
    ``switches`` (increment → record of the switch, ``solve_newton(..., branch="stable")``): the
    bifurcations where the path moved to the stable branch; their ``switched`` is True, ``negative_after``
    the primary state's count, and they carry the two states' potentials.

    >>> [c["kind"] for c in critical_points([0.0, 0.5, 1.0, 1.5], [0, 0, 1, 1])]
    ['bifurcation']
    >>> [c["kind"] for c in critical_points([0.0, 0.5, 0.6, 0.5], [0, 0, 1, 1])]
    ['limit']
    """
    lam = np.asarray(lam, float)
    neg = np.asarray(negative, int)
    switches = switches or {}
    jumped = set(jumps)
    out = []
    for i in range(1, len(neg)):
        a, b = int(neg[i - 1]), int(neg[i])
        sw = switches.get(i)
        if sw is not None:
            b = int(sw["negative_primary"])
        if a < 0 or b < 0 or a == b:
            continue
        kind = "jump" if i in jumped else ("limit" if _turns(lam, i) else "bifurcation")
        rec = {"increment": i, "load_factor": (float(lam[i - 1]), float(lam[i])), "kind": kind,
               "negative_before": a, "negative_after": b, "stable_after": b == 0, "estimate": None}
        c = (modes or {}).get(i)
        if kind == "limit":
            rec["estimate"] = _turning_value(lam, i)
        elif c is not None and c["eigenvalue_before"] is not None and c["eigenvalue_before"] * c["eigenvalue"] < 0:
            s = c["eigenvalue_before"] / (c["eigenvalue_before"] - c["eigenvalue"])
            rec["estimate"] = float(lam[i - 1] + s * (lam[i] - lam[i - 1]))
        if c is not None:
            rec.update({k: v for k, v in c.items() if k != "mode_free"})
        rec["switched"] = sw is not None
        if sw is not None:
            rec.update(kind="bifurcation", stable_after=int(neg[i]) == 0, potential_primary=sw["potential_primary"],
                       potential_branch=sw["potential_branch"])
        out.append(rec)
    return tuple(out)


def summary_line(points: tuple[dict, ...], negative) -> str:
    """One line for a run's summary: the critical points crossed and whether the last state is stable."""
    neg = np.asarray(negative, int)
    last = int(neg[-1]) if len(neg) else -1
    state = "stable" if last == 0 else ("unknown" if last < 0 else f"unstable ({last} negative eigenvalues)")
    if not points:
        return f"no critical point crossed; last state {state}"
    what = ", ".join(f"{p['kind']} between lambda {p['load_factor'][0]:.4g} and {p['load_factor'][1]:.4g} "
                     f"({p['negative_before']} -> {p['negative_after']})" for p in points)
    return f"{len(points)} critical point(s): {what}; last state {state}"
