"""The result of a path-following analysis: one record per converged increment."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kiriskin.sim.assembly import energy_by_group
from kiriskin.sim.stability import critical_points, crossing, negative_eigenvalues


@dataclass(frozen=True)
class SolutionPath:
    """Converged increments of an analysis (the mechanism's
    followed path is :class:`kiriskin.mechanism.continuation.ContinuationPath`).

    Attributes
    ----------
    lam : (n,) load factors (also :attr:`load_factor`); ``z`` : (n, n_z) all dofs (node displacements, then macro
    strains); ``reaction`` : (n,) generalised force conjugate to the prescribed
    displacements; ``iterations`` : (n,); ``energy`` : name → (n,) energy by element
    kind; ``theta`` : (n, nh) hinge angles; ``completed`` and ``message`` tell whether the
    requested end was reached.
    """

    lam: np.ndarray
    z: np.ndarray
    reaction: np.ndarray
    iterations: np.ndarray
    energy: dict
    theta: np.ndarray
    completed: bool = True
    message: str = ""
    jumps: tuple[int, ...] = ()  # increments reached by a jump (snap) rather than continuously
    negative: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    critical: tuple = ()

    @property
    def stable(self) -> np.ndarray:
        """Whether each state is stable (its tangent positive definite); empty when not tracked."""
        return self.negative == 0

    @property
    def n(self) -> int:
        return len(self.lam)

    @property
    def load_factor(self) -> np.ndarray:
        """The load factors (the field ``lam``; ``lam`` elsewhere is a hinge angle)."""
        return self.lam

    @property
    def fold_angle(self) -> np.ndarray:
        """Hinge (dihedral) angles per increment (the field ``theta``; θ elsewhere is the
        panel rotation)."""
        return self.theta

    def u(self, i: int, n_nodes: int) -> np.ndarray:
        """Node displacements (N, 3) of increment ``i``."""
        return self.z[i, : 3 * n_nodes].reshape(n_nodes, 3)


@dataclass
class PathRecorder:
    problem: object
    lam: list = field(default_factory=list)
    z: list = field(default_factory=list)
    reaction: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    energy: list = field(default_factory=list)
    theta: list = field(default_factory=list)
    message: str = ""
    jumps: list = field(default_factory=list)
    #: called with the recorder after every recorded increment (streaming output, progress)
    on_add: object = None
    #: count the negative eigenvalues of every recorded state (:mod:`kiriskin.sim.stability`)
    stability: bool = True
    negative: list = field(default_factory=list)
    modes: dict = field(default_factory=dict)
    switches: dict = field(default_factory=dict)  # increment -> a branch switch (kiriskin.sim.stability)
    _tangent: object = None  # the last recorded state's tangent (the critical point's "before")

    def add(self, lam, ev, its, switch: dict | None = None, negative: int | None = None) -> None:
        """Record a converged state. ``switch``: the state is the stable branch a bifurcation led to
        (:func:`kiriskin.sim.stability.switch_branch`): its record, with the primary state's ``crossing``.
        ``negative``: the state's count of negative eigenvalues if the caller has it already."""
        if switch is not None:
            switch = dict(switch)
            self.modes[len(self.lam)] = switch.pop("crossing")
            self.switches[len(self.lam)] = switch
        if self.stability and ev.tangent is not None:
            n = negative_eigenvalues(self.problem, ev.tangent) if negative is None else int(negative)
            if switch is None and self.negative and n >= 0 and self.negative[-1] >= 0 and n != self.negative[-1]:
                c = crossing(self.problem, self._tangent, ev.tangent)
                if c is not None:
                    self.modes[len(self.lam)] = c
            self.negative.append(n)
            self._tangent = ev.tangent
        self.lam.append(float(lam))
        self.z.append(ev.z.copy())
        self.reaction.append(ev.reaction)
        self.iterations.append(int(its))
        self.energy.append(energy_by_group(self.problem.model, ev.elements))
        self.theta.append(ev.elements.theta.copy())
        if self.on_add is not None:
            self.on_add(self)

    def last(self) -> SolutionPath:
        """The last recorded increment as a one-increment :class:`SolutionPath`."""
        e = self.energy[-1]
        return SolutionPath(np.array(self.lam[-1:]), np.array(self.z[-1:]), np.array(self.reaction[-1:]),
                            np.array(self.iterations[-1:]), {k: np.array([v]) for k, v in e.items()},
                            np.array(self.theta[-1:]), negative=np.array(self.negative[-1:], np.int64))

    def finish(self, completed: bool) -> SolutionPath:
        keys = self.energy[0].keys() if self.energy else ()
        negative = np.array(self.negative, np.int64)
        critical = critical_points(self.lam, negative, self.jumps, self.modes, self.switches) if len(negative) else ()
        return SolutionPath(np.array(self.lam), np.array(self.z), np.array(self.reaction), np.array(self.iterations),
                            {k: np.array([e[k] for e in self.energy]) for k in keys}, np.array(self.theta),
                            completed, self.message, tuple(self.jumps), negative, critical)
