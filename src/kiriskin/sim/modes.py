"""Zero-energy modes of a periodic cell with ideal folds, in three dimensions.

The mechanism analysis of :mod:`kiriskin.mechanism` counts the global mechanisms of the paper's
truss analogue, which is planar (its pivots-only truss, paper Appendix A) or holds every node but the
tips in the plane (the full truss): it counts the motions of panels that stay in the sheet's plane.
A cell whose panels are free out of plane has more. Its hinges are then open chains of three
concurrent folds, a ball joint at each pivot (``docs/simulator.md``), and the panels can tilt.

:func:`zero_energy_modes` counts them on the bar-and-hinge periodic cell
(:func:`kiriskin.sim.kirigami.build`) with ideal folds (every fold line, ridges included, at zero
stiffness) and rigid panels (the bars and the panels' bending hinges as calibrated): the null space of
its tangent at the rigidly folded state at ``θ = fraction · min λ``, built as its stress-free
reference. An eigenvalue is zero when its magnitude is at most :data:`ZERO_RTOL` times the largest
(round-off: for SN, SP, AN and AP at 0.2 and 0.5 min λ the zero ones are below 1e-15 of it and
the next above 1e-13, tested; at 0.9 min λ the next falls to about 1e-13), and
the count is refused unless the spectrum has a gap of :data:`GAP` on both sides of that threshold.
The macro strains εx, εy are free, shear is off, the first pivot is held (the periodic cell's rigid
motions are gone). ``planar=True`` holds the panels' octagon vertices at ``z = 0``, as
:func:`kiriskin.sim.analysis.run_cell` does.

For SN, SP, AN and AP at their defaults the count is 1 with the panels held planar (the planar
truss's ``m = 1`` and the closed-form mechanism, whose rate the mode is: tested) and 5 with free
panels: four out-of-plane zero-energy modes beside the planar mechanism, for every one of the four
(``tests/test_sim_modes.py``). An ideal-fold shell cell with free panels can therefore leave the
closed form at no cost, as the CalculiX SP cell does (``docs/fe.md``); with fold stiffness, or
with the panels held planar, the three models tell the same story.

>>> from kiriskin import catalogue
>>> zero_energy_modes(catalogue.get("SN"), planar=True).count
1
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import AnalysisError, bad_value
from kiriskin.sim.analysis import planar_cell_support
from kiriskin.sim.calibration import PETG_PANELS, Preset
from kiriskin.sim.imperfection import Shape
from kiriskin.sim.kirigami import KirigamiModel, build
from kiriskin.sim.problem import Problem

#: An eigenvalue of the ideal-fold tangent is zero when its magnitude is at most this times the largest.
ZERO_RTOL: float = 1e-14
#: The count needs the zero eigenvalues this far below the threshold and the others this far above it.
GAP: float = 10.0


@dataclass(frozen=True)
class ZeroModes:
    """The zero-energy modes of a periodic ideal-fold cell (:func:`zero_energy_modes`).

    ``count``: how many; ``eigenvalues``: the tangent's eigenvalues in ascending order (N/mm), the
    first ``count`` of them zero to round-off; ``threshold``: the magnitude below which they count as
    zero (:data:`ZERO_RTOL` times the largest); ``modes`` (count, n_free): an orthonormal basis of the
    zero modes in the problem's reduced dofs; ``problem``, ``km``: the cell they belong to.
    """

    design: str
    theta: float
    planar: bool
    count: int
    eigenvalues: np.ndarray
    threshold: float
    modes: np.ndarray
    problem: Problem
    km: KirigamiModel

    def to_json(self) -> dict:
        return {"design": self.design, "theta": self.theta, "planar": self.planar, "count": self.count,
                "threshold": self.threshold, "lowest_eigenvalues": self.eigenvalues[:self.count + 4].tolist()}


def ideal_fold_cell(design: Design, theta_fraction: float, *, planar: bool, fold_k: float = 0.0,
                    preset: Preset = PETG_PANELS) -> tuple[KirigamiModel, Problem]:
    """The periodic bar-and-hinge cell of ``design``, stress-free at the rigidly folded state at
    ``θ = theta_fraction · min λ``, every fold line at ``fold_k`` (the ridges too), εx and εy free."""
    pre = preset.with_(fold_k=float(fold_k), ridge_ratio=1.0)
    km = build(design, "cell", preset=pre, shape=Shape(imperfection=float(theta_fraction), seed="mechanism"))
    return km, Problem.build(km.model, km.bcs + ((planar_cell_support(km),) if planar else ()))


def _tangent(problem: Problem) -> np.ndarray:
    K = problem.evaluate(np.zeros(problem.n_free), 0.0).tangent.toarray()
    return 0.5 * (K + K.T)


def zero_energy_modes(design: Design, *, fraction: float = 0.5, planar: bool = False,
                      preset: Preset = PETG_PANELS) -> ZeroModes:
    """The zero-energy modes of the periodic ideal-fold cell of ``design`` at ``θ = fraction · min λ``
    (module docstring): panels free out of plane, or held planar (``planar``)."""
    if not design.has_global_mechanism:
        raise AnalysisError(f"{design.label()}: no global mechanism, so no rigidly folded state to probe")
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction < 1.0):
        raise bad_value("fraction", "0 < fraction < 1 (of min λ)", fraction)
    km, pb = ideal_fold_cell(design, fraction, planar=planar, preset=preset)
    w, V = np.linalg.eigh(_tangent(pb))
    threshold = ZERO_RTOL * float(np.abs(w).max())
    zero = np.abs(w) <= threshold
    count = int(zero.sum())
    if not zero[:count].all():  # a zero eigenvalue above a negative one: the state is not stress-free
        raise AnalysisError(f"{design.label()}: negative eigenvalues below the zero ones; not a stress-free state")
    rest = np.abs(w[count:])
    if (count and np.abs(w[:count]).max() > threshold / GAP) or (len(rest) and rest.min() < GAP * threshold):
        raise AnalysisError(f"{design.label()}: no clear gap in the ideal-fold cell's spectrum at "
                            f"{threshold:.3g} N/mm (lowest {np.array2string(w[:count + 3], precision=3)})")
    return ZeroModes(design.label(), float(fraction * min(design.lam)), bool(planar), count, w, threshold,
                     V[:, :count].T.copy(), pb, km)
