"""Newton–Raphson path following with load or displacement control and step control.

Both controls are the same algorithm: the load factor λ scales the applied loads
``F`` and the prescribed displacements ``g`` together (:mod:`kiriskin.sim.bc`). An
increment converges when the residual **and** the correction are small:
``|R| <= max(tol_force · max(|f|, |λF|), force_floor · EA)`` and
``|δq| <= max(tol_disp · |Δq|, length_floor · size, 1e-10 · |q|)`` (``EA`` the median
bar stiffness, ``size`` the model's extent, the last term the round-off of ``q``), or ``δq``
has stopped shrinking below ``1e-4 |Δq|`` (:func:`converged_step`). A failed increment is
cut in half; an increment that converges in few iterations lets the next one grow by
``grow``. With ``snap=True`` an increment that cannot be followed (a limit point under load
control, a snap under displacement control) is reached by descent on the potential
(:func:`relax`) instead, and the path records it as a jump; ``jump`` chooses how that state is
found (the descent, the descent from positive definite matrices only, or the arc-length trace
through the snap-back, :func:`kiriskin.sim.arclength.jump_by_arclength`; ``docs/simulator.md``
compares them on the thin tube).
"""

from __future__ import annotations

import logging

import numpy as np

from kiriskin.errors import bad_value
from kiriskin.sim.arclength import jump_by_arclength
from kiriskin.sim.equilibrium import Tolerances, correct, relax, solver_floors
from kiriskin.sim.path import PathRecorder, SolutionPath
from kiriskin.sim.problem import Problem, SolverError
from kiriskin.sim.stepping import JUMP, NEWTON, Stepping

log = logging.getLogger(__name__)


def solve_newton(problem: Problem, lam_end: float, stepping: Stepping = NEWTON, *, lam0: float = 0.0,
                 q0: np.ndarray | None = None, stop=None, on_increment=None) -> SolutionPath:
    """Follow the equilibrium path from ``λ0`` to ``λ_end`` with Newton's method, in
    ``stepping.increments`` nominal increments (:class:`~kiriskin.sim.stepping.Stepping`: its
    ``max_iter``, ``tol``, ``grow``, ``max_cuts``, ``snap``, ``snap_after``, ``fast_iter``, ``give_up``
    and ``jump``).

    ``stop(z, lam) -> bool`` ends the path early (after recording that increment).
    ``snap``: once an increment has been cut ``snap_after`` times, look for the
    equilibrium at its end by descent on the potential (:func:`relax`) — the jump a
    displacement-controlled test makes past a limit point (the force drops); such
    increments are listed in ``SolutionPath.jumps``. ``jump``: how that equilibrium is found —
    ``"relax"`` (descent on the potential from the last converged state), ``"relax-definite"``
    (the same descent with steps from positive definite matrices only, :func:`relax`'s
    ``definite``) or ``"arc-length"`` (the path traced from the last converged state by MGDCM
    through the snap-back to the first *stable* crossing of the increment's end,
    :func:`kiriskin.sim.arclength.jump_by_arclength`; if that fails, ``"relax-definite"``). An
    arc-length search that reaches the end without λ going back records a plain increment, not a
    jump. ``give_up``: an increment's Newton iterations stop
    as soon as they diverge or make no progress (:func:`correct`), not after ``max_iter``.
    ``fast_iter``: an increment that converged in at most this many iterations lets the next
    grow by ``grow`` (up to 4 nominal increments). Newton converges only linearly (ratio about
    1/4 an iteration) on the super-linear bending law near a flat panel, so a sheet of flat
    panels needs about 10 iterations an increment at any step size. ``on_increment(recorder)`` is called after every
    converged increment (:class:`~kiriskin.sim.path.PathRecorder`; streaming output).
    Returns the :class:`~kiriskin.sim.path.SolutionPath` of converged increments; a path that
    could not be completed has ``completed = False`` and a ``message``.
    """
    if not isinstance(stepping, Stepping):
        raise bad_value("stepping", "a kiriskin.sim.stepping.Stepping", stepping)
    s = stepping.resolved()
    n_steps, max_iter, tol, grow, max_cuts = s.increments, s.max_iter, s.tol, s.grow, s.max_cuts
    snap, snap_after, fast_iter, give_up, jump = s.snap, s.snap_after, s.fast_iter, s.give_up, s.jump
    q = np.zeros(problem.n_free) if q0 is None else np.asarray(q0, float).copy()
    lam = float(lam0)
    floors = solver_floors(problem, tol)
    rec = PathRecorder(problem, on_add=on_increment)
    q, ev, its = correct(problem, q, lam, q, max_iter=max_iter, tol=tol, floors=floors)
    rec.add(lam, ev, its)
    nominal = (lam_end - lam0) / n_steps
    dlam = nominal
    cuts = 0
    sign = np.sign(nominal)
    while sign * (lam_end - lam) > 1e-12 * abs(lam_end - lam0):
        step = sign * min(abs(dlam), sign * (lam_end - lam))
        try:
            dq_pred = problem.factorize(ev.tangent).solve(ev.dR_dlam * step)
            q_new, ev_new, its = correct(problem, q + dq_pred, lam + step, q, max_iter=max_iter,
                                         tol=tol, floors=floors, give_up=give_up)
        except SolverError as exc:
            # creeping towards a limit point: successes with ever smaller steps count as cuts too
            tiny = abs(dlam) <= abs(nominal) * 0.5 ** snap_after
            if snap and (cuts >= snap_after or tiny):
                try:
                    q_new, ev_new, its, jumped = _jump(problem, q, lam, ev, step, jump, tol, floors)
                except SolverError as exc2:  # a shorter jump may still be found: cut again
                    cuts += 1
                    dlam = 0.5 * dlam
                    if cuts > max_cuts or abs(dlam) < abs(nominal) * 0.5 ** max_cuts:
                        rec.message = f"stopped at lambda={lam:.6g}: {exc2}"
                        return rec.finish(completed=False)
                    continue
                log.info("jump at lambda=%.6g (%d iterations)", lam + step, its)
                q, ev, lam = q_new, ev_new, lam + step
                rec.add(lam, ev, its)
                if jumped:
                    rec.jumps.append(len(rec.lam) - 1)
                cuts = 0
                dlam = nominal
                continue
            cuts += 1
            dlam = 0.5 * dlam
            log.info("increment at lambda=%.6g cut (%s)", lam, exc)
            if cuts > max_cuts or abs(dlam) < abs(nominal) * 0.5 ** max_cuts:
                rec.message = f"stopped at lambda={lam:.6g}: {exc}"
                return rec.finish(completed=False)
            continue
        switch = negative = None
        if s.branch == "stable" and rec.stability and rec.negative:
            q_new, ev_new, switch, negative = _to_stable_branch(problem, rec, q_new, lam + step, ev_new, tol, floors)
        q, ev, lam = q_new, ev_new, lam + step
        rec.add(lam, ev, its, switch=switch, negative=negative)
        cuts = 0
        if its <= fast_iter:
            dlam = sign * min(abs(dlam) * grow, abs(nominal) * 4)
        if stop is not None and stop(ev.z, lam):
            break
    return rec.finish(completed=True)


def _to_stable_branch(problem: Problem, rec: PathRecorder, q, lam: float, ev, tol: Tolerances,
                      floors: tuple[float, float]):
    """``branch="stable"``: a state with more negative eigenvalues than the last recorded one lies past a
    bifurcation; the stable branch there (:func:`kiriskin.sim.stability.switch_branch`) replaces it, with the
    record of the switch. Returns ``(q, evaluation, switch or None, its count of negative eigenvalues)``
    (the count handed on to the recorder, which need not count again)."""
    from kiriskin.sim.stability import crossing, negative_eigenvalues, switch_branch

    before = rec.negative[-1]
    n = negative_eigenvalues(problem, ev.tangent)
    if before < 0 or n <= before:
        return q, ev, None, n
    c = crossing(problem, rec._tangent, ev.tangent)
    if c is None:
        return q, ev, None, n
    sw = switch_branch(problem, q, lam, ev, c["mode_free"], tol=tol, floors=floors)
    if sw is None:
        log.info("no stable branch found past the bifurcation at lambda=%.6g: the primary branch goes on", lam)
        return q, ev, None, n
    q1, ev1, its, pi0, pi1 = sw
    log.info("bifurcation at lambda=%.6g: moved to the stable branch (potential %.6g, primary %.6g; %d iterations)",
             lam, pi1, pi0, its)
    # switch_branch keeps only stable states: the count is 0
    return q1, ev1, {"crossing": c, "negative_primary": n, "potential_primary": pi0, "potential_branch": pi1}, 0


def _jump(problem: Problem, q: np.ndarray, lam: float, ev, step: float, jump: str, tol: Tolerances,
          floors: tuple[float, float]):
    """The equilibrium at ``lam + step`` past a snap from the converged ``(q, lam)``:
    ``(q, evaluation, iterations, jumped)``; raises :class:`SolverError`."""
    if jump == "arc-length":
        try:
            j = jump_by_arclength(problem, q, lam, ev, lam + step, lam_bar=step, stepping=JUMP.with_(tol=tol),
                                  floors=floors)
            log.info("arc-length jump to lambda=%.6g: %d increments, %d iterations, %d unstable crossings",
                     lam + step, j.steps, j.iterations, j.rejected)
            return j.q, j.ev, j.iterations, j.turned
        except SolverError as exc:
            log.info("arc-length jump to lambda=%.6g failed (%s): descent instead", lam + step, exc)
    q_new, ev_new, its = relax(problem, q, lam + step, tol=tol, floors=floors, definite=jump != "relax")
    return q_new, ev_new, its, True
