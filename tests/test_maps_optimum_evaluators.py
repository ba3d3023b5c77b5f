"""``optimum`` with an evaluator that has no kinematic flags (as ``friction``): points it cannot
predict are NaN, and only those are left out."""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin.maps import presets
from kiriskin.maps.optimum import optimum
from kiriskin.maps.registry import Evaluator, Variable, register


def _lam2_points(family, p, Lx=1.0, Ly=1.0):
    from kiriskin.admissibility import classify
    from kiriskin.design import Designs

    d = Designs.from_params(family, p, Lx, Ly)
    wx, wy, l, lam, _, _ = d.absolute()  # noqa: E741
    adm = np.asarray(classify(family, wx, wy, l, lam, Lx, Ly)[0], bool)
    val = np.where(adm & (np.asarray(p["lam2"]) < 1.0), np.asarray(p["lam2"], float), np.nan)
    return {"admissible": adm, "score": val}


@pytest.fixture
def no_flags_evaluator():
    from kiriskin.maps import registry

    register(Evaluator("test-no-flags", _lam2_points,
                       {"admissible": Variable("bool", "1", "admissible"), "score": Variable("float64", "1", "lam2 < 1")}))
    yield "test-no-flags"
    registry._REGISTRY.pop("test-no-flags", None)  # leave the registry as the other tests know it


def test_optimum_needs_no_mechanism_flags_from_its_evaluator(no_flags_evaluator):
    study = presets.with_evaluator(presets.get("study-d", 5), no_flags_evaluator)
    best = optimum(study, maximize="score", continuous=False)
    assert best.value < 1.0
    assert best.params["lam2"] == pytest.approx(best.value)
    # a grid point past lam2 = 1 would score higher were NaN not left out
    assert best.value > 0.5


def test_an_objective_undefined_everywhere_is_named_as_such(capsys):
    """``optimum --maximize "1/0"`` said "no feasible point" (issue 28 item 7): the points are feasible,
    the objective is not a finite number at any of them."""
    from kiriskin.cli import main

    assert main(["optimum", "study-b", "--maximize", "1/0", "--resolution", "4"]) == 2
    err = capsys.readouterr().err
    assert "is not a finite number at any of the" in err and "no feasible point" not in err


def test_the_continuous_polish_needs_no_mechanism_flags_either(no_flags_evaluator):
    """SLSQP's constraints read ``positive``, which such evaluators do not return (a KeyError before)."""
    study = presets.with_evaluator(presets.get("study-d", 5), no_flags_evaluator)
    best = optimum(study, maximize="score", refinements=1, continuous=True)
    assert 0.5 < best.value < 1.0 and best.params["lam2"] == pytest.approx(best.value)
