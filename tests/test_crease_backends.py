"""One crease law for both backends: the bar-and-hinge model's ``crease_k`` (a fold stiffness per unit length
of fold line) and the shell's crease strip chosen to reproduce it; the first-principles value of the default
perforated crease (``PETG_CREASE_K``) against docs/crease.md."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.compare import _matched
from kiriskin.errors import DesignError
from kiriskin.fe.crease import Crease
from kiriskin.fe.pieces import Shell
from kiriskin.sim.calibration import PETG_PANELS, PETG_SPECIMEN, BarHinge, kirigami_fold_k
from kiriskin.sim.kirigami import HINGE_GROUPS, build
from kiriskin.sim.model import FOLD
from kiriskin.sim.presetio import preset_from_toml, preset_to_toml
from kiriskin.specimen import Cell, Specimen
from kiriskin.specimen.material import PETG, PETG_CREASE_K

ROOT = Path(__file__).resolve().parents[1]


def test_the_crease_constant_is_the_docs_extrapolated_law():
    """PETG_CREASE_K is the Richardson-extrapolated k of docs/crease.md's mesh study (which
    tests/test_fe_crease.py regenerates from the CalculiX virtual tests), to its printed digits."""
    text = (ROOT / "docs" / "crease.md").read_text(encoding="utf-8")
    block = text[text.index("<!-- crease-convergence:begin -->"):text.index("<!-- crease-convergence:end -->")]
    k_inf = float(re.search(r"k∞ = ([0-9.]+) N/rad", block).group(1))
    assert PETG_CREASE_K == pytest.approx(k_inf, abs=5e-6)
    # and it is the default crease's (the crease the constant names)
    c = Crease()
    assert (c.t, c.E, c.nu) == (PETG.substrate, PETG.E, PETG.nu)
    lo, hi = c.bounds()
    assert lo < PETG_CREASE_K < hi


def test_crease_k_sets_every_kirigami_fold_per_unit_length():
    m = build(catalogue.get("SN"), "cell", preset=PETG_PANELS.with_(crease_k=PETG_CREASE_K, ridge_ratio=1.0)).model
    folds = (m.hinge_law == FOLD) & (m.hinge_group < len(HINGE_GROUPS))
    assert folds.any()
    np.testing.assert_allclose(m.hinge_k[folds], PETG_CREASE_K)
    L = np.array([7.5, 10.6])
    np.testing.assert_allclose(kirigami_fold_k(PETG_PANELS.with_(crease_k=0.02), L), 0.02)
    # fold_k (the paper's connectors) takes precedence, as documented
    np.testing.assert_allclose(kirigami_fold_k(PETG_PANELS.with_(crease_k=0.02, fold_k=0.01), L), 0.03 / L)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), True, "0.02"])
def test_a_bad_crease_k_is_named(bad):
    with pytest.raises(DesignError, match="^crease_k must satisfy"):
        BarHinge(crease_k=bad)


def test_the_crease_law_includes_the_perforation():
    """A fabricated tube's crease_factor weakens the fold springs of the MERLIN2 calibration, not those of a
    crease law (already perforated); the bars along the fold lines are weakened either way."""
    from kiriskin.specimen import Compliance, Tube
    from kiriskin.sim.backend import preset_for

    spec = Specimen(catalogue.get("SN"), Tube(2, 4), compliance=Compliance(end_strip=0.0, tape_band=0.0))
    law = preset_for(spec).with_(crease_k=PETG_CREASE_K)
    m = build(spec.design, "tube", 2, 4, preset=law).model
    folds = (m.hinge_law == FOLD) & (m.hinge_group < len(HINGE_GROUPS))
    springs = folds & (m.hinge_group != HINGE_GROUPS.index("ridge"))
    np.testing.assert_allclose(m.hinge_k[springs], PETG_CREASE_K)
    uncut = build(spec.design, "tube", 2, 4, preset=law.with_(compliance=Compliance.rigid())).model
    assert np.sum(m.bar_area) < np.sum(uncut.bar_area)  # the fold-line bars at the crease factor


def test_the_shell_strip_reproduces_the_law():
    s = Shell().reproducing(PETG_CREASE_K, PETG)
    assert s.strip_stiffness(PETG) == pytest.approx(PETG_CREASE_K, rel=1e-12)
    wide = Shell(crease_width=1.6).reproducing(PETG_CREASE_K, PETG)
    assert wide.strip_stiffness(PETG) == pytest.approx(PETG_CREASE_K, rel=1e-12)
    assert wide.crease_modulus_ratio == pytest.approx(4 * s.crease_modulus_ratio)
    # the plate-theory route: an uncut strip of the reproducing modulus is D' / w
    c = Crease(dash=0.0, width=s.crease_width, E=PETG.E * s.crease_modulus_ratio)
    assert c.k_plate == pytest.approx(PETG_CREASE_K, rel=1e-12)
    with pytest.raises(DesignError, match="ideal_folds"):
        Shell(ideal_folds=True).reproducing(PETG_CREASE_K, PETG)


def test_compare_gives_the_shell_the_models_crease():
    spec = Specimen(catalogue.get("SN"), Cell())
    law = PETG_PANELS.with_(crease_k=PETG_CREASE_K).model
    assert _matched(Shell(), law, spec).strip_stiffness(PETG) == pytest.approx(PETG_CREASE_K)
    assert _matched(Shell(), PETG_PANELS.model, spec) == Shell()  # no law: the shell as given
    assert _matched(Shell(), None, spec) == Shell()


def test_a_preset_file_carries_the_crease_law():
    p = PETG_SPECIMEN.with_(crease_k=PETG_CREASE_K)
    assert preset_from_toml(preset_to_toml(p)).model.crease_k == PETG_CREASE_K
