"""The equilibrium at a fixed load factor: tolerances, the Newton corrector, descent, stability.

The pieces every path follower shares (:mod:`kiriskin.sim.newton`'s displacement- and load-controlled
stepping, :mod:`kiriskin.sim.arclength`'s MGDCM and its jump trace, the contact driver):
:class:`Tolerances` and :func:`converged_step` (an increment converges when the residual **and**
the correction are small, see :mod:`kiriskin.sim.newton`), :func:`solver_floors` (the force and
length floors from the model's stiffness and size), :func:`correct` (Newton at fixed λ),
:func:`relax` (descent on the potential at fixed λ: the end of a snap) and
:func:`positive_definite` / :func:`definite_factor` (whether a state is stable). They live apart
from :func:`~kiriskin.sim.newton.solve_newton` so that the arc-length module, which the stepping
calls for its trace-based jump, depends on them and not on the stepping.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from kiriskin.errors import bad_value
from kiriskin.sim.ordering import SparseCholesky, ldl_pivots
from kiriskin.sim.problem import Problem, SolverError, _cholesky_pattern, _on_pattern
from kiriskin.tolerances import SOLVER_DISP_RTOL, SOLVER_FORCE_FLOOR, SOLVER_FORCE_RTOL, SOLVER_LENGTH_FLOOR

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Tolerances:
    """Convergence tolerances (relative) and floors (absolute, in model units)."""

    force: float = SOLVER_FORCE_RTOL
    disp: float = SOLVER_DISP_RTOL
    force_floor: float = SOLVER_FORCE_FLOOR
    length_floor: float = SOLVER_LENGTH_FLOOR


#: A correction below this fraction of the total displacement is round-off: it counts as converged
#: (without it an increment that starts at its solution — a restart — could never converge).
ROUNDOFF: float = 1e-10
#: A correction that stops shrinking while below this fraction of the increment is at round-off.
STAGNATION: float = 1e-4
#: Largest nodal move of one :func:`relax` step, in median bar lengths.
RELAX_MAX_MOVE: float = 0.25
#: A hinge whose wing sine (:func:`kiriskin.sim.dihedral.wing_sines`) is below this has a wing triangle
#: collapsed onto its axis: a failed :func:`relax` names such hinges (:func:`collapsed_hinges`).
COLLAPSED_WING_SINE: float = 1e-4
#: ``give_up``: an increment whose residual grows past this multiple of its first one is diverging.
DIVERGED: float = 1e3
#: ``give_up``: an increment whose residual is not below its first one after this many iterations is not converging.
NO_PROGRESS_ITER: int = 8


def hopeless(rn: float, r_first: float, done: int) -> str | None:
    """``give_up``'s test of an iteration: ``"diverged"`` once the residual ``rn`` exceeds
    :data:`DIVERGED` times the first one, ``"made no progress"`` once it is still above the first
    after ``done >= NO_PROGRESS_ITER`` iterations past the first, else ``None``."""
    if rn > DIVERGED * r_first:
        return "diverged"
    if done >= NO_PROGRESS_ITER and rn > r_first:
        return "made no progress"
    return None


def converged_step(dq_norm: float, prev: float, q: np.ndarray, q_start: np.ndarray, tol: Tolerances,
                   lfloor: float) -> bool:
    """The correction test: ``|δq|`` small against the increment, the floor or the round-off of ``q``,
    or no longer shrinking (``|δq| ≥ |δq_prev| / 2``) while below ``1e-4 |Δq|`` — the round-off
    floor of an ill-conditioned tangent (soft folds next to stiff panels, free macro strains)."""
    step = float(np.linalg.norm(q - q_start))
    if dq_norm <= max(tol.disp * step, lfloor, ROUNDOFF * float(np.linalg.norm(q))):
        return True
    return bool(np.isfinite(prev) and dq_norm >= 0.5 * prev and dq_norm <= STAGNATION * step)


#: The force floor is at least this many times the round-off of the stiffest bar's force,
#: ``eps · size · max(EA / L)`` (a bar's strain comes from coordinates of the model's size).
ROUNDOFF_FACTOR: float = 4.0


def solver_floors(problem: Problem, tol: Tolerances) -> tuple[float, float]:
    """Absolute ``(force, length)`` convergence floors of a problem (``tol``'s fractions of its
    scales). The force floor is also never below :data:`ROUNDOFF_FACTOR` times the round-off of the
    stiffest bar's force: a bar of stiffness ``EA/L`` whose ends sit at coordinates of the model's
    ``size`` has its force known to ``eps · size · EA/L`` only (the 5 × 4 AP specimen tube, whose tape
    bands make 0.03 mm bars of EA 2.5e5 N, stalls at 1.1e-8 N, above the median-EA floor of 8.4e-9 N)."""
    m = problem.model
    size = float(np.ptp(m.nodes, axis=0).max()) or 1.0
    L = np.linalg.norm(m.nodes[m.bars[:, 1]] - m.nodes[m.bars[:, 0]], axis=1)
    ea = float(np.median(m.bar_area * m.bar_modulus)) if len(L) else 1.0
    stiff = float(np.max(m.bar_area * m.bar_modulus / np.maximum(L, 1e-300))) if len(L) else 0.0
    roundoff = ROUNDOFF_FACTOR * np.finfo(float).eps * size * stiff
    return max(tol.force_floor * ea, roundoff), tol.length_floor * size


def correct(problem: Problem, q: np.ndarray, lam: float, q_start: np.ndarray, *, max_iter: int,
            tol: Tolerances, floors: tuple[float, float], give_up: bool = False):
    """Newton iterations at fixed λ from ``q``; returns ``(q, evaluation, iterations)`` or raises.

    ``give_up``: raise as soon as the iterations diverge (the residual above :data:`DIVERGED` times
    the first) or make no progress (not below the first after :data:`NO_PROGRESS_ITER`
    iterations) instead of after ``max_iter``: an increment that ends in a jump need not spend
    ``max_iter`` iterations to find out."""
    ffloor, lfloor = floors
    dq_norm = prev = np.inf
    r_first = np.inf
    for it in range(max_iter + 1):
        ev = problem.evaluate(q, lam)
        rn = float(np.linalg.norm(ev.residual))
        if not np.isfinite(rn):
            raise SolverError(f"non-finite residual at lambda={lam:.6g}")
        if it == 0:
            r_first = rn
        elif give_up and (why := hopeless(rn, r_first, it)):
            raise SolverError(f"Newton {why} in {it} iterations at lambda={lam:.6g} "
                              f"(|R| = {rn:.3e}, first {r_first:.3e})")
        ok_r = rn <= max(tol.force * ev.force_scale, ffloor)
        if ok_r and (it == 0 and rn == 0.0 or converged_step(dq_norm, prev, q, q_start, tol, lfloor)):
            return q, ev, it
        if it == max_iter:
            break
        dq = problem.factorize(ev.tangent).solve(ev.residual)
        q = q + dq
        prev, dq_norm = dq_norm, float(np.linalg.norm(dq))
    raise SolverError(f"Newton did not converge in {max_iter} iterations at lambda={lam:.6g} "
                      f"(|R| = {rn:.3e})")


def potential(problem: Problem, ev) -> float:
    """Total potential ``Π = W(z) - λ Fᵀ z`` of an evaluation from :meth:`Problem.evaluate`."""
    return float(ev.elements.energy) - float(ev.ext_work)


def relax(problem: Problem, q: np.ndarray, lam: float, *, tol: Tolerances, floors: tuple[float, float],
          max_iter: int = 2000, definite: bool = False):
    """Equilibrium at fixed λ by descent on the total potential (damped Newton).

    Each step solves ``(K + μ D) δ = R`` with ``D = diag|K|`` and accepts it only if the
    potential decreases (``μ`` shrinks by 3 then, grows by 5 otherwise), so it ends in a
    minimum of the potential — where a displacement-controlled test lands after a snap. The
    damping only steers the search: convergence is checked on the residual of the undamped
    problem and on the step, as in :func:`correct`. No node moves by more than
    ``RELAX_MAX_MOVE`` median bar lengths in one step. A snap of a large thin skin (a tube without
    panels) can take hundreds of steps, hence the default ``max_iter``.
    ``definite``: take a step only from a positive definite ``K + μ D`` (:func:`definite_factor`;
    otherwise ``μ`` grows by 5 with no trial evaluation), so every step is a descent direction;
    a refused matrix costs neither an evaluation nor, with ``cvxopt``, an LU (an indefinite
    ``K + μ D`` is otherwise factored by SuperLU, and the potential mostly rejects its step).
    Returns ``(q, evaluation, iterations)`` or raises.
    """
    ffloor, lfloor = floors
    q_entry = q
    ev = problem.evaluate(q, lam)
    pi = potential(problem, ev)
    m = problem.model
    n_u = 3 * m.n_nodes
    Tu = problem.dofs.T[:n_u]
    # a trust region: no node moves by more than a quarter of the median bar in one step, so a
    # step cannot carry a panel through its neighbour (where the energy is not continuous)
    max_move = RELAX_MAX_MOVE * float(np.median(np.linalg.norm(m.nodes[m.bars[:, 1]] - m.nodes[m.bars[:, 0]],
                                                                  axis=1))) if len(m.bars) else np.inf
    d = np.abs(ev.tangent.diagonal())
    d = np.where(d > 0, d, d.max() if d.max() > 0 else 1.0)
    mu = 1e-2
    prev = np.inf

    def ok_residual(e) -> bool:
        return float(np.linalg.norm(e.residual)) <= max(tol.force * e.force_scale, ffloor)

    for it in range(max_iter):
        try:
            Kd = ev.tangent + mu * sp.diags(d)
            f = definite_factor(problem, Kd) if definite else problem.factorize(Kd)
        except SolverError:
            f = None
        if f is None:
            mu *= 5.0
            if definite and mu > 1e12:  # no damping makes it positive definite
                break
            continue
        dq = f.solve(ev.residual)
        move = float(np.max(np.linalg.norm((Tu @ dq).reshape(-1, 3), axis=1))) if n_u else 0.0
        if move > max_move:
            dq = dq * (max_move / move)
        trial = problem.evaluate(q + dq, lam)
        pt = potential(problem, trial)
        descent = pt <= pi or (pt <= pi + 1e-9 * abs(pi)  # Π at its round-off: the residual decides
                                and np.linalg.norm(trial.residual) < np.linalg.norm(ev.residual))
        dn = float(np.linalg.norm(dq))
        if np.isfinite(pt) and descent:
            q, ev, pi = q + dq, trial, pt
            mu = max(mu / 3.0, 1e-12)
            if ok_residual(ev) and converged_step(dn, prev, q, q_entry, tol, lfloor):
                return q, ev, it + 1
            prev = dn
        else:
            # rejected, but the residual is converged and the step is at round-off: done
            if ok_residual(ev) and dn <= STAGNATION * float(np.linalg.norm(q - q_entry)):
                return q, ev, it + 1
            mu *= 5.0
            if mu > 1e12:
                break
    raise SolverError(f"relaxation did not find an equilibrium at lambda={lam:.6g}"
                      + collapsed_hinges(problem, q, lam))


def collapsed_hinges(problem: Problem, q: np.ndarray, lam: float) -> str:
    """What a failed descent at ``(q, λ)`` found collapsed: ``""``, or a clause naming how many hinges
    have a wing triangle collapsed onto their axis (wing sine below :data:`COLLAPSED_WING_SINE`),
    the smallest sine, its hinge and group. There the dihedral angle is ill-defined and its force
    ``M ∂θ/∂x`` jumps with round-off moves, so no descent can settle: the plate mesh has folded
    through itself (a needle triangle over a short polygon edge inverts under a small strain)."""
    from kiriskin.sim.dihedral import wing_sines

    m = problem.model
    if not len(m.hinges):
        return ""
    x = m.nodes + problem.z(q, lam)[: 3 * m.n_nodes].reshape(-1, 3)
    s = wing_sines(x[m.hinges])
    bad = np.flatnonzero(s < COLLAPSED_WING_SINE)
    if not len(bad):
        return ""
    h = int(bad[np.argmin(s[bad])])
    group = m.hinge_groups[m.hinge_group[h]] if len(m.hinge_groups) else "?"
    return (f"; {len(bad)} hinge(s) have a wing triangle collapsed onto the axis (wing sine < "
            f"{COLLAPSED_WING_SINE:g}; smallest {s[h]:.2e} at hinge {h}, group {group!r}): the mesh has "
            f"folded through itself there")


def positive_definite(problem: Problem, K: sp.spmatrix) -> bool:
    """Whether the reduced tangent ``K`` of ``problem`` is positive definite: the equilibrium is a
    strict local minimum of the potential (stable under the prescribed displacements).

    With ``cvxopt``, a ``K`` on the problem's pattern is stable iff CHOLMOD factors it with no
    pivot ``L_jj² < CHOLESKY_MIN_PIVOT · K_jj`` (:mod:`kiriskin.sim.ordering`; a tangent that close
    to singular counts as not stable). Otherwise the inertia of an ``LDLᵀ`` in the problem's order
    decides: an LU of ``K[p][:, p]`` with no pivoting (:func:`lu_pivots_positive`). See
    :func:`definite_factor`.
    """
    try:
        return definite_factor(problem, K) is not None
    except SolverError:
        return False


def definite_factor(problem: Problem, K: sp.spmatrix):
    """The problem's factor of ``K`` if ``K`` is positive definite, else ``None`` (the test of
    :func:`positive_definite`). A ``K`` on the problem's pattern, once its order is known, is given to
    CHOLMOD alone (a refused one costs no LU); anything else, or everything without ``cvxopt``, is
    factored by :meth:`Problem.factorize` and, if that is an LU, checked by its pivots
    (:func:`lu_pivots_positive`). Raises :class:`SolverError` if the LU finds ``K`` singular."""
    o = problem._order
    if "perm" in o and _on_pattern(K, problem.reduced):
        chol = _cholesky_pattern(o)
        if chol is not None:  # CHOLMOD decides alone: a refused K costs no LU
            return chol.factor(K.data[o["gather"]], o["perm"])
    f = problem.factorize(K)
    if isinstance(f, SparseCholesky):
        return f
    perm = o.get("perm")
    return f if lu_pivots_positive(K, np.arange(K.shape[0]) if perm is None else perm) else None


def lu_pivots_positive(K: sp.spmatrix, perm: np.ndarray) -> bool:
    """Whether every pivot of the LU of the symmetric ``K[p][:, p]`` without row exchanges is positive.

    Without row exchanges the LU of a symmetric matrix is ``L D Lᵀ`` with ``U = D Lᵀ``, and by
    Sylvester's law of inertia ``K`` is positive definite iff every pivot ``U_jj`` is positive. A
    factorisation that exchanged rows anyway (an exactly zero pivot) or failed says "not positive
    definite" (:func:`~kiriskin.sim.ordering.ldl_pivots`)."""
    d = ldl_pivots(K, perm)
    return d is not None and bool(np.all(d > 0))
