"""The foam with shear (``foam_shear``, ``--foam-shear``: the Pasternak layer of
kiriskin.sim.contact.pasternak) in the friction predictor: where it is taken and refused, and a short
tube drag on it against the same drag on the Winkler layer."""

from __future__ import annotations

import numpy as np
import pytest
from _mirror import assert_tube_mirror_law

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.errors import KiriskinError
from kiriskin.friction.params import DragSetup
from kiriskin.friction.strip import StripSetup
from kiriskin.sim.contact import Pasternak, Winkler

#: The short drag of tests/test_friction_foam.py (the 3 × 4 AN tube, flat foam, 3 mm strokes).
SHORT = DragSetup(open_mm=12.0, stroke_mm=3.0, increments_per_mm=2.0, roughness_rms=0.0)
#: Gibson & Ashby's open-cell foam: G ≈ 3E/8 (Cellular Solids, 2nd ed., Ch. 5), for E = 0.25 MPa.
SHEAR = 0.094
#: Mirror laws of a drag: forces against their mirror images, relative to the largest.
MIRROR_FORCE_TOL = 1e-5


def test_the_setup_takes_a_shear_modulus_on_the_linear_foam_only(tmp_path):
    assert isinstance(DragSetup().foundation(), Winkler)
    f = DragSetup(foam_shear=SHEAR).foundation()
    assert isinstance(f, Pasternak) and f.shear_modulus == SHEAR and f.modulus == DragSetup().foam_modulus
    for bad in (0.0, -0.1, float("nan")):
        with pytest.raises(KiriskinError, match="foam_shear"):
            DragSetup(foam_shear=bad)
    with pytest.raises(KiriskinError, match="foam_shear.*crushable"):
        DragSetup(foam="crushable", foam_shear=SHEAR)
    # the strip refuses it: its batch sets every design over one patch of foam
    with pytest.raises(KiriskinError, match="drag.foam_shear.*strip"):
        StripSetup(drag=DragSetup(foam_shear=SHEAR))


def test_the_cli_hands_the_shear_to_the_tube_and_refuses_it_elsewhere(drag_setups, capsys):
    assert main(["friction", "AP", "--foam-shear", "0.1", "--quiet"]) == 2
    assert drag_setups and drag_setups[0].foam_shear == 0.1
    capsys.readouterr()
    assert main(["friction", "AP", "--strip", "--foam-shear", "0.1"]) == 2
    assert "--foam-shear apply to the tube's drag, not to --strip" in capsys.readouterr().err
    assert main(["friction", "AP", "--foam", "crushable", "--foam-shear", "0.1"]) == 2
    assert "--foam-shear applies to --foam linear only" in capsys.readouterr().err


@pytest.mark.slow
def test_a_short_tube_drag_on_the_foam_with_shear(tmp_path):
    """The short AN drag on the Winkler layer and with the shear: both complete; with shear the foam
    presses the skin harder at the same gap (a pressed tip lowers its neighbours' foam, but the layer also
    carries load out past the contact), the touch shares (from the coupled solve) still sum to 1, the rod
    balances the foam's tangential force, and the traces name the foam."""
    from kiriskin.friction.trace import write_traces
    from kiriskin.friction.tube import predict_tube
    from kiriskin.lab.readers import read_trace

    an = catalogue.get("AN")
    plain = predict_tube(an, SHORT, n_axial=3)
    shear = predict_tube(an, SHORT.with_(foam_shear=SHEAR), n_axial=3)
    assert plain.message == shear.message == ""
    assert np.mean(shear.normal_N) > 1.1 * np.mean(plain.normal_N)
    for share in shear.touch_share.values():
        assert sum(share) == pytest.approx(1.0)
    scale = np.max(np.abs(shear.force_N))
    np.testing.assert_allclose(shear.force_N, -shear.surface_x_N, atol=1e-6 * scale)
    meta = read_trace(write_traces(shear, tmp_path)[0]).metadata
    assert meta["foam"] == SHORT.with_(foam_shear=SHEAR).foundation().describe()
    assert meta["foam"].startswith("Pasternak")


@pytest.mark.slow
def test_the_tubes_mirror_law_holds_on_the_foam_with_shear():
    """AP and its mirror image dragged the other way first on the flat foam with shear: the same drag,
    mirrored (the coupled solve has no preferred direction)."""
    setup = DragSetup(open_mm=12.0, stroke_mm=1.0, roughness_rms=0.0, subdivisions=4, foam_shear=SHEAR)
    assert_tube_mirror_law(setup, MIRROR_FORCE_TOL)


@pytest.mark.slow
def test_the_paper_sp_tube_presses_the_foam_with_shear_through_the_latch(caplog):
    """The paper's 5 × 4 SP tube pressed into the foam with shear: in its approach one contact point at rest
    flips between stick and slip at every Newton iteration (``µs > µk`` leaves it no state). The driver's latch
    puts it on kinetic friction and the short drag (3 mm strokes) completes; without the latch the approach cycled through
    every cut and crossing (more than 5 minutes, against about 13 s: docs/notes, the latch)."""
    import logging

    from kiriskin.friction.tube import predict_tube

    caplog.set_level(logging.INFO, logger="kiriskin.sim.contact.driver")
    r = predict_tube(catalogue.get("SP"), DragSetup(foam_shear=SHEAR, stroke_mm=3.0, increments_per_mm=2.0))
    assert r.message == ""
    # the prediction counts the latches of the solves it kept: at most those logged (a failed attempt's are
    # logged too)
    logged = [int(m.split()[1]) for m in caplog.messages if m.startswith("latched ")]
    assert 1 <= r.latched <= sum(logged)
    from kiriskin.friction.trace import reduce_prediction, summary

    assert summary(r, reduce_prediction(r))["latched"] == r.latched  # `kiriskin friction --json`
    scale = np.max(np.abs(r.force_N))
    np.testing.assert_allclose(r.force_N, -r.surface_x_N, atol=1e-6 * scale)
