"""A predicted drag recorded at a test's data interval (``DragSetup.sample_mm``, ``--sample-mm``).

A test machine logs the rod force at a data rate: a fall and its reload within one sample interval
are not a peak of what it records. The predicted trace sampled at ``sample_mm`` holds the drag's
instantaneous values at the logger's instants, and the lab reduction counts its peaks; at every
increment (the default) it counts every fall the increments resolve.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import KiriskinError
from kiriskin.friction.params import DragSetup
from kiriskin.friction.trace import check_reducible, reduce_prediction, trace_rows
from kiriskin.friction.tube import TubePrediction

#: Lasting falls of the synthetic stroke (mm) and their drop (N): larger than the force's rise over one
#: sample interval, so the sampled trace falls too.
FALLS_UP, FALLS_DOWN, DROP = (0.9, 1.5, 2.1, 2.7), (0.9, 1.5, 2.1), 0.15
#: Notches of the up stroke: a fall of NOTCH_DROP and the reload NOTCH_MM later, each between two
#: instants of a SAMPLE_MM logger (none contains a multiple of it).
NOTCHES, NOTCH_DROP, NOTCH_MM = (0.6, 1.1, 1.6, 2.35), 0.03, 0.04
SAMPLE_MM = 0.25
#: The synthetic drag's increment (mm).
STEP_MM = 0.005


def _prediction(sample_mm=None) -> TubePrediction:
    """A synthetic 3 mm up-and-down drag (no solve) with the falls and notches above."""
    n = int(round(3.0 / STEP_MM)) + 1
    x = np.linspace(0.0, 3.0, n)

    def force(at, notches):
        f = 1.0 + 0.3 * x - DROP * np.sum([x >= a for a in at], axis=0)
        for c in notches:
            f = f - NOTCH_DROP * ((x >= c) & (x < c + NOTCH_MM))
        return f

    f = np.r_[force(FALLS_UP, NOTCHES), -force(FALLS_DOWN, ())[::-1][1:]]
    d = np.r_[x, x[::-1][1:]]
    t = np.r_[0.0, np.cumsum(np.abs(np.diff(d)))]
    direction = np.r_[np.ones(n), -np.ones(n - 1)]
    setup = DragSetup(increments_per_mm=1.0 / STEP_MM, sample_mm=sample_mm)
    return TubePrediction(catalogue.get("AP"), setup, 32.0, 20.0, True, t, d, f, np.ones(len(d)), direction,
                          np.zeros(len(d), int), {}, {}, friction_N=-f)


def test_a_trace_sampled_at_its_increment_is_the_trace():
    every = trace_rows(_prediction(), 0)
    sampled = trace_rows(_prediction(STEP_MM), 0)
    assert sampled.shape == every.shape
    np.testing.assert_allclose(sampled, every, rtol=0, atol=1e-12)


def test_the_logger_records_at_its_interval_and_misses_what_falls_between_its_samples():
    rows = trace_rows(_prediction(SAMPLE_MM), 0)
    assert len(rows) == int(round(6.0 / SAMPLE_MM)) + 1
    np.testing.assert_allclose(np.diff(rows[:, 0]), SAMPLE_MM)  # 1 mm/s: seconds = mm
    every = reduce_prediction(_prediction()).to_dict()
    sampled = reduce_prediction(_prediction(SAMPLE_MM)).to_dict()
    # every increment: the lasting falls and the notches; the logger: the lasting falls only
    assert (every["peaks_up"], every["peaks_down"]) == (len(FALLS_UP) + len(NOTCHES), len(FALLS_DOWN))
    assert (sampled["peaks_up"], sampled["peaks_down"]) == (len(FALLS_UP), len(FALLS_DOWN))
    assert sampled["up_mean_N"] == pytest.approx(every["up_mean_N"], rel=0.02)


def test_a_sample_finer_than_the_increment_or_too_few_samples_per_stroke_is_refused():
    with pytest.raises(KiriskinError, match=r"sample_mm .*>= the drag's increment 1/increments_per_mm = 0.125 mm"):
        DragSetup(sample_mm=0.1)
    with pytest.raises(KiriskinError, match="sample_mm"):
        DragSetup(sample_mm=-1.0)
    with pytest.raises(KiriskinError, match=r"sample_mm must satisfy <= the stroke, 30 mm"):
        DragSetup(sample_mm=1e308)
    with pytest.raises(KiriskinError, match=r"--stroke / --sample-mm .* 5 samples per stroke.*4 samples"):
        check_reducible(DragSetup(stroke_mm=1.0, sample_mm=0.25))
    check_reducible(DragSetup(stroke_mm=1.25, sample_mm=0.25))
    assert DragSetup(stroke_mm=30.0, sample_mm=0.25).stroke_samples == 120
    assert DragSetup(stroke_mm=30.0).stroke_samples == DragSetup(stroke_mm=30.0).stroke_increments == 240


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "kiriskin", "friction", *args], capture_output=True, text=True)


def test_the_strip_refuses_a_data_interval_and_the_tube_checks_it_before_any_run():
    r = _cli("AP", "--strip", "--sample-mm", "0.25")
    assert r.returncode != 0 and "--sample-mm apply to the tube's drag, not to --strip" in r.stderr
    r = _cli("AP", "--stroke", "1", "--sample-mm", "0.25", "--json")
    assert r.returncode != 0 and "--stroke / --sample-mm" in r.stderr and not r.stdout
