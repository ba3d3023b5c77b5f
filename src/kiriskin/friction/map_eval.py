"""The ``"friction"`` map evaluator: the periodic-strip friction predictor at every point.

A thin adapter from the map machinery (flat arrays of the ten normalised parameters) to
:func:`kiriskin.friction.strip.predict_strip` with its defaults (the tube's 20 mm opening, the
default foam, µs/µk, 1 mm indentation of the tallest pop-up). Each point is one design: the
strip's block-diagonal batches solve many at once, but a point still costs a small nonlinear
contact solve, so this evaluator wants small blocks (:data:`BLOCK_POINTS`).

==============  =======  ====================================================================
variable        dtype    meaning
==============  =======  ====================================================================
admissible      bool     no panel/flap overlap (complete condition set)
anisotropy      float64  |down| / |up| machine force of the strip (NaN: no prediction)
up_N, down_N    float64  steady sliding force per cell (N; up > 0, down < 0)
normal_N        float64  foam force on the cell during the up slide (N)
theta           float64  the strip's panel rotation (rad): the tube's at the opening
opened          bool     the strip opened as its tube (θ the tube's, not capped by the hinge angles)
steady          bool     both slides stationary at their ends, every contact node sliding
==============  =======  ====================================================================

Inadmissible designs, designs without a global mechanism or without positive εx get NaN. A design
whose hinge angles stop its strip short of the tube's θ (near λ = 0 the skin cannot open) keeps its
numbers, of a skin held nearly closed, but ``opened`` is False there and the map's figure masks it
(:func:`kiriskin.maps.plots.plot_map` hatches the points where a variable with the attribute
``mask_where_false`` is False).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from kiriskin.maps.registry import Evaluator, Option, Variable, admissible_points, register

#: Points per block: a few strip batches per task (each point is a small nonlinear contact solve).
BLOCK_POINTS: int = 64

FRICTION_VARIABLES: dict[str, Variable] = {
    "admissible": Variable("bool", "1", "admissible: no panel or flap overlap (complete condition set)"),
    "anisotropy": Variable("float64", "1", "friction anisotropy |down|/|up| of the periodic strip", "|F↓|/|F↑|"),
    "up_N": Variable("float64", "N", "steady sliding force per cell, up (+x)", "F↑"),
    "down_N": Variable("float64", "N", "steady sliding force per cell, down (-x)", "F↓"),
    "normal_N": Variable("float64", "N", "normal force of the foam on one cell", "N"),
    "theta": Variable("float64", "rad", "panel rotation of the opened strip", "θ"),
    "opened": Variable("bool", "1", "the strip opened as its tube (theta the tube's, not capped by the hinge angles)",
                       extra={"mask_where_false": "cannot open: the hinge angles stop it short of the tube's opening"}),
    "steady": Variable("bool", "1", "both slides stationary at their ends, every contact node sliding"),
}


def friction_points(family: str, p: Mapping[str, np.ndarray], Lx: float = 1.0, Ly: float = 1.0
                    ) -> dict[str, np.ndarray]:
    """The ``"friction"`` evaluator (see the module docstring)."""
    from kiriskin.friction.strip import StripSetup, predict_strip, reaches_tube_theta

    out, idx, designs = admissible_points(family, p, Lx, Ly, FRICTION_VARIABLES)
    if len(idx):
        setup = StripSetup()
        r = predict_strip(designs, setup)
        out["anisotropy"][idx] = r.anisotropy
        out["up_N"][idx] = r.up_N
        out["down_N"][idx] = r.down_N
        out["normal_N"][idx] = r.normal_up_N
        out["theta"][idx] = r.theta
        out["opened"][idx] = reaches_tube_theta(designs, r.theta, setup.drag.open_mm, setup.n_axial)
        out["steady"][idx] = r.steady
    return out


FRICTION = register(Evaluator(
    "friction", friction_points, FRICTION_VARIABLES,
    "periodic-strip friction predictor: steady sliding up and down on the default foam",
    block_points=BLOCK_POINTS, read_at="the tube's 20 mm opening (kiriskin.friction.strip.tube_theta)",
    plot=("anisotropy", "up_N", "down_N", "normal_N")))


#: Samples of the ``"friction-ensemble"`` evaluator per point (option ``samples``) and its seed: every
#: point of a map sees the same samples of the unknowns (:mod:`kiriskin.friction.ensemble`).
ENSEMBLE_SAMPLES: tuple[str, ...] = ("16", "8", "32", "64")
ENSEMBLE_SEED: int = 0
#: Points per block of the ensemble evaluator (each point costs ``samples`` strip solves).
ENSEMBLE_BLOCK_POINTS: int = 16

ENSEMBLE_VARIABLES: dict[str, Variable] = {
    "admissible": FRICTION_VARIABLES["admissible"],
    "anisotropy_mean": Variable("float64", "1", "mean friction anisotropy |down|/|up| over the sampled unknowns",
                                "⟨|F↓|/|F↑|⟩"),
    "anisotropy_low": Variable("float64", "1", "2.5th percentile of the anisotropy over the sampled unknowns",
                               "a₂.₅"),
    "anisotropy_high": Variable("float64", "1", "97.5th percentile of the anisotropy over the sampled unknowns",
                                "a₉₇.₅"),
    "p_below_1": Variable("float64", "1", "share of the samples with anisotropy below 1 (larger force up)",
                          "P(a < 1)"),
    "valid": Variable("float64", "1", "samples with a steady prediction", "n"),
}


def friction_ensemble_points(family: str, p: Mapping[str, np.ndarray], Lx: float = 1.0, Ly: float = 1.0, *,
                             samples: str = ENSEMBLE_SAMPLES[0]) -> dict[str, np.ndarray]:
    """The ``"friction-ensemble"`` evaluator: at every point the strip's anisotropy over ``samples`` draws of
    the default unknowns (:class:`kiriskin.friction.ensemble.Unknowns`, seed :data:`ENSEMBLE_SEED`): its
    mean, 95 % interval and the share below 1. Its interval is the band the anisotropy lies in for the
    parameters nobody measured; ``optimum`` can maximise a bound of it (e.g. ``1 - anisotropy_high``)."""
    from kiriskin.friction.ensemble import predict_ensemble

    out, idx, designs = admissible_points(family, p, Lx, Ly, ENSEMBLE_VARIABLES)
    if len(idx):
        r = predict_ensemble(designs, n=int(samples), seed=ENSEMBLE_SEED)
        for k, st in zip(idx, r.stats()):
            out["anisotropy_mean"][k], out["anisotropy_low"][k], out["anisotropy_high"][k] = st.mean, st.low, st.high
            out["p_below_1"][k], out["valid"][k] = st.below, st.valid
    return out


FRICTION_ENSEMBLE = register(Evaluator(
    "friction-ensemble", friction_ensemble_points, ENSEMBLE_VARIABLES,
    "periodic-strip friction over sampled unknowns (µ, µk, foam modulus, indentation, opening): mean, 95 % "
    "interval, P(anisotropy < 1)",
    block_points=ENSEMBLE_BLOCK_POINTS, read_at="the tube's opening, sampled (kiriskin.friction.ensemble)",
    options={"samples": Option(ENSEMBLE_SAMPLES, "samples of the unknowns per point")},
    plot=("anisotropy_mean", "anisotropy_low", "anisotropy_high", "p_below_1")))
