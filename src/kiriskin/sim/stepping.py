"""How a path is followed: one frozen :class:`Stepping` that every path follower of the simulator reads.

The Newton path follower (:func:`kiriskin.sim.newton.solve_newton`), the arc-length method
(:func:`kiriskin.sim.arclength.solve_mgdcm`), its jump search
(:func:`kiriskin.sim.arclength.jump_by_arclength`) and the contact driver
(:func:`kiriskin.sim.contact.driver.run_steps`) take a ``stepping`` instead of a dozen keyword
flags. Each reads the fields it uses; each has its own default (:data:`NEWTON`, :data:`MGDCM`,
:data:`JUMP` here, ``CONTACT`` in the contact driver), the values it always had.

>>> s = NEWTON.with_(increments=40, snap=True)
>>> s.increments, s.snap, s.max_iter
(40, True, 25)
>>> NEWTON.snap is None   # the analysis decides (a thin tube jumps past its snaps)
True
>>> Stepping(increments=0)
Traceback (most recent call last):
...
kiriskin.errors.DesignError: increments must satisfy an integer >= 1, got 0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

from kiriskin.errors import bad_value
from kiriskin.sim.equilibrium import Tolerances

#: The ``branch`` choices: which branch Newton follows past a bifurcation.
BRANCHES: tuple[str, ...] = ("primary", "stable")
#: The ``jump`` choices: how a snap's end state is found (:func:`kiriskin.sim.newton.solve_newton`).
JUMPS: tuple[str, ...] = ("relax", "relax-definite", "arc-length")
#: The ``damping`` choices of the contact driver's quasi-static Newton steps.
DAMPINGS: tuple[str, ...] = ("cycles", "off", "retry")


def _count(name: str, v, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise bad_value(name, f"an integer >= {low}", v)
    return v


@dataclass(frozen=True)
class Stepping:
    """How a path is followed.

    ``increments`` : nominal increments (Newton: of the prescribed range; arc-length: the number
        traced; the jump search: the most it traces).
    ``control`` : what an analysis prescribes, ``"displacement"`` (Newton) or ``"arc-length"`` (MGDCM,
        through limit points and snap-backs); read by :mod:`kiriskin.sim.analysis`.
    ``tol`` : convergence tolerances and floors (:class:`~kiriskin.sim.equilibrium.Tolerances`).
    ``max_iter`` : Newton iterations of one increment before it is cut.
    ``max_cuts`` : cuts (halvings) of one increment before the path stops.
    ``grow``, ``fast_iter`` : an increment that converged in ``fast_iter`` iterations lets the next
        grow by ``grow`` (Newton: at most, up to 4 nominal increments; arc-length: fewer than
        ``fast_iter``; the jump search sizes each increment for ``fast_iter`` iterations, growth at
        most ``grow``, Ramm's rule); ``None``: the analysis' choice (:meth:`resolved`; 4 for
        Newton).
    ``snap``, ``snap_after``, ``jump`` : Newton only. Once an increment has been cut ``snap_after``
        times, its end state is found past the snap (``jump``: ``"relax"`` descent on the
        potential, ``"relax-definite"`` the same from positive definite matrices only,
        ``"arc-length"`` the path traced through the snap-back) and recorded as a jump.
        ``snap=None``: the analysis' choice (a tube's model decides it: thin skins jump; else off).
    ``give_up`` : an increment's Newton iterations stop as soon as they diverge or make no progress,
        not after ``max_iter``; ``None``: as ``snap``.
    ``damping`` : the contact driver's quasi-static Newton steps: ``"cycles"`` halves the step while
        the residual cycles, ``"off"`` full steps, ``"retry"`` full steps then, if the increment
        fails, damped ones from the same state.
    ``max_move`` : the contact driver: largest nodal move (mm) of a quasi-static increment before it
        counts as a jump and is cut (``None``: its default, a fraction of the median bar length).
    ``branch`` : Newton only. Past a bifurcation (a state with more negative eigenvalues than the last,
        :mod:`kiriskin.sim.stability`), ``"primary"`` follows the primary branch on; ``"stable"`` moves to
        the stable branch that meets it: the state pushed along the critical mode, both ways, and relaxed
        by descent on the potential at the same load factor, the stable one of lower potential kept
        (:func:`kiriskin.sim.newton.solve_newton`).
    """

    increments: int = 20
    control: Literal["displacement", "arc-length"] = "displacement"
    tol: Tolerances = Tolerances()
    max_iter: int = 25
    max_cuts: int = 12
    grow: float = 1.5
    fast_iter: int | None = None
    snap: bool | None = None
    snap_after: int = 4
    jump: str = "relax"
    give_up: bool | None = None
    damping: Literal["cycles", "off", "retry"] = "cycles"
    max_move: float | None = None
    branch: Literal["primary", "stable"] = "primary"

    def __post_init__(self) -> None:
        _count("increments", self.increments, 1)
        _count("max_iter", self.max_iter, 1)
        _count("max_cuts", self.max_cuts, 0)
        if self.fast_iter is not None:
            _count("fast_iter", self.fast_iter, 0)
        for key in ("snap", "give_up"):
            if getattr(self, key) not in (None, True, False):
                raise bad_value(key, "True, False or None (the analysis' choice)", getattr(self, key))
        _count("snap_after", self.snap_after, 0)
        if self.control not in ("displacement", "arc-length"):
            raise bad_value("control", "'displacement' or 'arc-length'", self.control)
        if not isinstance(self.tol, Tolerances):
            raise bad_value("tol", "a kiriskin.sim.equilibrium.Tolerances", self.tol)
        if not (isinstance(self.grow, (int, float)) and math.isfinite(self.grow) and self.grow >= 1):
            raise bad_value("grow", "a finite grow >= 1", self.grow)
        if self.jump not in JUMPS:
            raise bad_value("jump", " or ".join(map(repr, JUMPS)), self.jump)
        if self.damping not in DAMPINGS:
            raise bad_value("damping", " or ".join(map(repr, DAMPINGS)), self.damping)
        if self.max_move is not None and not (isinstance(self.max_move, (int, float)) and self.max_move > 0):
            raise bad_value("max_move", "max_move > 0 (mm) or None", self.max_move)
        if self.branch not in BRANCHES:
            raise bad_value("branch", " or ".join(map(repr, BRANCHES)), self.branch)

    def with_(self, **changes) -> "Stepping":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def resolved(self, *, snap: bool = False, fast_iter: int = 4) -> "Stepping":
        """This stepping with the choices it leaves open (``None``) made: ``snap`` and
        ``fast_iter`` as given, ``give_up`` as ``snap``.

        >>> Stepping().resolved().snap, Stepping().resolved(snap=True).give_up
        (False, True)
        """
        s = self.snap if self.snap is not None else bool(snap)
        return replace(self, snap=s, give_up=s if self.give_up is None else self.give_up,
                       fast_iter=fast_iter if self.fast_iter is None else self.fast_iter)


#: Newton path following (:func:`kiriskin.sim.newton.solve_newton`).
NEWTON = Stepping()
#: The arc-length method (:func:`kiriskin.sim.arclength.solve_mgdcm`; MERLIN2's rules: fewer than 3
#: iterations grow the increment by 1.5, more than 15 halve it).
MGDCM = Stepping(increments=50, max_iter=15, fast_iter=3, max_cuts=10)
#: The ready analyses (:mod:`kiriskin.sim.analysis`): 40 nominal increments.
ANALYSIS = Stepping(increments=40)
#: The arc-length jump search past a snap (:func:`kiriskin.sim.arclength.jump_by_arclength`).
JUMP = Stepping(increments=60, max_iter=15, fast_iter=6, grow=2.0, max_cuts=6)
