"""The machine's compliance (``DragSetup.rod_stiffness``): the rod between the drive and the tube as a
spring, which sets the stick-slip of a drag on a flat foam as it does in a real test.

With a rigid rod the 2 × 4 AP slides steadily on the flat foam (no slip events: every node slides
together once the stroke has started). Held by a spring ``k``, under the drag's default law (a
sliding node stays on kinetic friction: the continuous drive's quasi-static limit) the tube breaks
loose once at µs N and then slides on at µk N: without inertia nothing brings it back to rest. With
every increment at rest (``kinetic_persists=False``: each slip ends at rest, as the overshoot of an
inertial slip does) it sticks until the spring carries µs N, slips to where it carries µk N and
reloads: a saw-tooth whose drop is ``(µs − µk) N`` and whose period is that drop over ``k`` in drive
travel, each to one increment of the drive (the peak is the last stuck increment).
"""

from __future__ import annotations

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.friction.params import DragSetup
from kiriskin.friction.tube import predict_tube

#: At the nodes (``subdivisions=1``): the 2 × 4 AP's few contact nodes stick and slip together, a block
#: on a spring. (With facet points the skin slides at µk from its first slip: each of its many points
#: carries little, and every increment carries each past its stick range.)
FLAT = DragSetup(open_mm=4.0, stroke_mm=4.0, roughness_rms=0.0, subdivisions=1)  # 8 increments per mm
N_AXIAL = 2
#: The stiff-spring limit: a rod of 1e5 N/mm moves the tube by 1e-5 mm at 1 N, so its force is the
#: rigid rod's to this fraction of the largest force.
STIFF_LIMIT_TOL = 1e-3
#: Force tolerance of the saw-tooth's bounds (relative to µs N: Newton's and the foam's slope).
SAW_TOL = 1e-3


@pytest.fixture(scope="module")
def soft():
    return predict_tube(catalogue.get("AP"), FLAT.with_(rod_stiffness=0.5, kinetic_persists=False), n_axial=N_AXIAL)


def test_a_compliant_rod_breaks_loose_once_under_the_continuous_drive(soft):
    """The default law: one slip event up, then the rod carries kinetic friction (where every increment
    at rest gives the saw-tooth of the test below)."""
    s = FLAT.with_(rod_stiffness=0.5)
    assert s.kinetic_persists
    p = predict_tube(catalogue.get("AP"), s, n_axial=N_AXIAL)
    assert p.message == ""
    up = p.direction > 0
    assert len(p.slip_events["up"]) == 1 < len(soft.slip_events["up"])
    ratio = p.force_N[up] / p.normal_N[up]
    tail = ratio[3 * len(ratio) // 4:]  # after the break-loose, about halfway up (µs N / k of drive travel)
    np.testing.assert_allclose(tail, s.mu_k, rtol=SAW_TOL)


def test_a_stiff_rod_drags_as_the_rigid_rod():
    s = FLAT.with_(stroke_mm=1.0)
    rigid = predict_tube(catalogue.get("AP"), s, n_axial=N_AXIAL)
    stiff = predict_tube(catalogue.get("AP"), s.with_(rod_stiffness=1e5), n_axial=N_AXIAL)
    assert rigid.message == stiff.message == ""
    assert len(rigid.force_N) == len(stiff.force_N)
    np.testing.assert_allclose(stiff.force_N, rigid.force_N, atol=STIFF_LIMIT_TOL * np.max(np.abs(rigid.force_N)))
    assert not rigid.slip_events["up"]  # steady sliding on the flat foam


def test_a_compliant_rod_sticks_and_slips_with_the_period_its_stiffness_sets(soft):
    s = soft.setup
    k, step = s.rod_stiffness, 1.0 / s.per_mm
    up = soft.direction > 0
    N = float(np.mean(soft.normal_N[up][len(soft.normal_N[up]) // 2:]))
    drop = (s.mu - s.mu_k) * N
    # the rod force never passes static friction, and once sliding never falls below kinetic friction
    ratio = soft.force_N[up] / soft.normal_N[up]
    assert ratio.max() <= s.mu * (1 + SAW_TOL)
    assert ratio.max() > s.mu - k * step / N  # the peak is at most one increment of spring force below µs N
    events = soft.slip_events["up"]
    assert len(events) >= 3
    x = np.array([e["displacement_mm"] for e in events])
    drops = np.array([e["drop_N"] for e in events])
    # the period in drive travel: (µs − µk) N / k, on the increments' grid (the next increment up)
    period = drop / k
    assert np.all(np.abs(np.diff(x[:-1]) - np.ceil(period / step - 1e-9) * step) <= 1e-9 + step)
    assert np.all(drops <= drop * (1 + SAW_TOL))  # no event is merged with the reversal's unloading
    inner = drops[1:-1]  # the first slip leaves the rest state, the last is cut by the reversal
    assert np.all(inner >= drop - k * step - SAW_TOL * s.mu * N)


def test_the_rod_stiffness_is_checked():
    with pytest.raises(ValueError, match="rod_stiffness"):
        DragSetup(rod_stiffness=0.0)
    with pytest.raises(ValueError, match="rod_stiffness"):
        DragSetup(rod_stiffness=float("inf"))


def test_the_cli_takes_the_rod_stiffness(drag_setups, capsys):
    """``--rod-stiffness`` reaches the drag's setup (the run itself is the tests' above), and a bad value
    is refused by name."""
    from kiriskin.cli import main

    seen = drag_setups
    assert main(["friction", "AP", "--rod-stiffness", "0.5", "--quiet"]) == 2
    assert seen and seen[0].rod_stiffness == 0.5
    capsys.readouterr()
    assert main(["friction", "AP", "--rod-stiffness", "-1", "--quiet"]) == 2
    assert "rod_stiffness" in capsys.readouterr().err
