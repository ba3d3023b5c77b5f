"""Zero-energy modes of the ideal-fold periodic cell in 3D (kiriskin.sim.modes) beside the planar
truss analogue's mechanism count and the closed-form kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import AnalysisError, KiriskinError
from kiriskin.mechanism.design import design_verdict
from kiriskin.sim.imperfection import Shape
from kiriskin.sim.kirigami import build
from kiriskin.sim.modes import GAP, ideal_fold_cell, zero_energy_modes

DESIGNS = ("SN", "SP", "AN", "AP")
#: Relative singular value below which a direction counts as absent (the rank of the modes' panel
#: z-motions): the modes are a basis of a round-off null space, whose planar direction keeps a z-part
#: of 4e-8 to 2e-6 against 0.78-1.0 for the other four (measured for the four designs at 0.2, 0.5).
RANK_RTOL = 1e-3
#: The closed-form rate lies in the planar mode to this (1 - |cos|).
RATE_TOL = 1e-4
#: Finite-difference step of the rigid folding (fraction of min λ).
FD_STEP = 1e-6


@pytest.mark.parametrize("name", DESIGNS)
def test_with_the_panels_held_planar_the_cell_has_the_planar_trusss_one_mechanism(name):
    d = catalogue.get(name)
    v = design_verdict(d)  # the periodic pivots-only truss, planar
    for fraction in (0.2, 0.5):
        z = zero_energy_modes(d, fraction=fraction, planar=True)
        assert z.count == v.m == 1
        assert abs(z.eigenvalues[1]) > GAP * z.threshold
        top = np.abs(z.eigenvalues).max()
        assert abs(z.eigenvalues[0]) <= 1e-15 * top and z.eigenvalues[1] >= 1e-13 * top


@pytest.mark.parametrize("name", DESIGNS)
def test_the_zero_modes_are_the_ones_the_folds_alone_resist(name):
    """With every fold at a small stiffness k the zero modes' eigenvalues become proportional to k,
    while the others keep theirs: the modes cost fold energy and nothing else."""
    d = catalogue.get(name)
    z = zero_energy_modes(d, fraction=0.5)
    w = {}
    for k in (1e-6, 1e-5):
        _, pb = ideal_fold_cell(d, 0.5, planar=False, fold_k=k)
        K = pb.evaluate(np.zeros(pb.n_free), 0.0).tangent.toarray()
        w[k] = np.linalg.eigvalsh(0.5 * (K + K.T))
    ratio = w[1e-5] / w[1e-6]
    np.testing.assert_allclose(ratio[:z.count], 10.0, rtol=0.5)
    np.testing.assert_allclose(ratio[z.count:z.count + 4], 1.0, rtol=0.05)


def _octagon_z_rows(z) -> np.ndarray:
    """Rows of the nodal displacement vector that are the z of a panel's octagon vertex."""
    return 3 * np.unique(z.km.octagons) + 2


@pytest.mark.parametrize("name", DESIGNS)
def test_free_panels_add_four_out_of_plane_zero_energy_modes(name):
    """Free out of plane, each hinge a ball joint at its pivot: the planar mechanism and four modes that
    move the panels out of plane, for the auxetic and the non-auxetic designs alike."""
    d = catalogue.get(name)
    for fraction in (0.2, 0.5):
        z = zero_energy_modes(d, fraction=fraction)
        assert z.count == 5, (name, fraction, z.eigenvalues[:8])
        top = np.abs(z.eigenvalues).max()  # round-off zeros, then a gap of two decades at least
        assert np.abs(z.eigenvalues[:5]).max() <= 1e-15 * top and z.eigenvalues[5] >= 1e-13 * top
        U = z.problem.dofs.Tu @ z.modes.T  # (3 n_nodes, 5) nodal displacements of the modes
        s = np.linalg.svd(U[_octagon_z_rows(z)], compute_uv=False)
        # the panels' out-of-plane motion spans four of the five: one mode keeps them in the plane
        assert int(np.sum(s > RANK_RTOL * s[0])) == 4, s


def _rigid_folding_rate(d, fraction: float) -> np.ndarray:
    """d(node positions)/dθ of the rigidly folded cell (kiriskin.configuration), by central differences."""
    lo = build(d, "cell", shape=Shape(imperfection=fraction - FD_STEP, seed="mechanism")).model.nodes
    hi = build(d, "cell", shape=Shape(imperfection=fraction + FD_STEP, seed="mechanism")).model.nodes
    return ((hi - lo) / (2 * FD_STEP * min(d.lam))).reshape(-1)


@pytest.mark.parametrize("name", DESIGNS)
def test_the_planar_zero_energy_mode_is_the_closed_form_mechanism(name):
    """The one mode of the planar cell is the rate of the rigid folding of Eqs. (1)-(5), a route
    independent of the tangent (up to a rigid translation: the folding keeps another point still)."""
    d = catalogue.get(name)
    z = zero_energy_modes(d, fraction=0.5, planar=True)
    v = _rigid_folding_rate(d, 0.5)
    Tu = z.problem.dofs.Tu.toarray()
    n = z.km.model.n_nodes
    trans = np.kron(np.ones((n, 1)), np.eye(3))  # (3n, 3) rigid translations
    coef, *_ = np.linalg.lstsq(np.hstack([Tu, trans]), v, rcond=None)
    fit = np.hstack([Tu, trans]) @ coef
    assert np.linalg.norm(fit - v) < 1e-6 * np.linalg.norm(v)  # the folding is a motion of the cell
    q = coef[:Tu.shape[1]]
    cos = abs(q @ z.modes[0]) / np.linalg.norm(q)
    assert 1.0 - cos < RATE_TOL


def test_the_probe_refuses_what_it_cannot_count():
    with pytest.raises(AnalysisError, match="no global mechanism"):
        zero_energy_modes(catalogue.get("NM"))
    with pytest.raises(KiriskinError, match="fraction"):
        zero_energy_modes(catalogue.get("SN"), fraction=1.0)


def test_the_probe_cell_has_every_fold_ideal():
    km, pb = ideal_fold_cell(catalogue.get("SP"), 0.5, planar=False)
    assert km.preset.model.fold_k == 0.0 and km.preset.model.ridge_ratio == 1.0
    assert pb.n_free > 0


def test_the_mechanism_command_counts_the_3d_modes_beside_the_trusss(capsys):
    import json

    from kiriskin.cli import main

    assert main(["mechanism", "SP", "--3d", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["m"] == 1 and rec["zero_energy_modes"]["planar_panels"] == 1
    assert rec["zero_energy_modes"]["free_panels"] == 5
    assert rec["zero_energy_modes"]["theta"] == pytest.approx(0.5 * min(catalogue.get("SP").lam))
    assert main(["mechanism", "NM", "--3d"]) == 0
    assert "not counted" in capsys.readouterr().out
    assert main(["mechanism", "SN", "--json"]) == 0  # without --3d: no such key
    assert "zero_energy_modes" not in json.loads(capsys.readouterr().out)
