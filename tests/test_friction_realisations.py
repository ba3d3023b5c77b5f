"""The tube's drag over realisations of the rough foam (``kiriskin.friction.realisations``, ``--seeds``)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.errors import AnalysisError, KiriskinError
from kiriskin.friction.params import ROUGHNESS_RMS
from kiriskin.friction.realisations import parse_seeds, predict_realisations, table
from kiriskin.specimen import Cell, Specimen, Tube
from test_friction_sampling import _prediction
from test_friction_tube import N_AXIAL, SETUP


def test_seeds_are_read_as_lists_and_ranges_and_bad_ones_are_named():
    assert parse_seeds("0-3") == (0, 1, 2, 3) and parse_seeds(" 4, 0-1 ") == (4, 0, 1)
    for bad in ("0", "1,1", "3-1", "a-b", "-1,2", "0,,1"):
        with pytest.raises(KiriskinError, match="--seeds"):
            parse_seeds(bad)
    for huge in ("0-99999999999999999999,1", "0-1000"):
        with pytest.raises(KiriskinError, match="--seeds must satisfy at most 1000 seeds"):
            parse_seeds(huge)
    assert len(parse_seeds("0-999")) == 1000


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "kiriskin", "friction", *args], capture_output=True, text=True)


@pytest.mark.parametrize("extra, message", [
    (("--seed", "2"), "--seed do not go with --seeds"),
    (("--roughness", "0"), "--seeds needs a rough foam"),
    (("--strip",), "--seeds apply to the tube's drag, not to --strip"),
])
def test_the_cli_refuses_what_does_not_go_with_seeds(extra, message):
    r = _cli("AP", "--seeds", "0-1", *extra)
    assert r.returncode != 0 and message in r.stderr and not r.stdout


def test_workers_without_an_ensemble_or_seeds_are_still_refused():
    r = _cli("AP", "--workers", "2")
    assert r.returncode != 0 and "--workers belong to an ensemble" in r.stderr


def test_a_drag_that_stops_is_listed_with_its_reason_and_left_out_of_the_spread(monkeypatch):
    import kiriskin.friction.backend as backend

    def fake(specimen, drag, *, model=None, progress=None):
        if drag.setup.seed == 1:
            raise AnalysisError("the foam's approach did not converge")
        return _prediction()

    monkeypatch.setattr(backend, "predict", fake)
    spec = Specimen(catalogue.get("AP"), Tube(n_axial=N_AXIAL))
    r = predict_realisations(spec, SETUP, (0, 1, 2))
    d = r.to_dict()
    assert d["completed"] == 2 and d["stopped"] == {"1": "the foam's approach did not converge"}
    assert d["anisotropy_mean"] == pytest.approx(r.runs[0]["anisotropy"]) and d["anisotropy_sd"] == 0.0
    assert "stopped: the foam's approach did not converge" in table(r)
    with pytest.raises(KiriskinError, match="a tube"):
        predict_realisations(Specimen(catalogue.get("AP"), Cell()), SETUP, (0, 1))


@pytest.mark.slow
def test_each_foam_is_the_drag_on_that_foam_run_alone_and_the_spread_is_theirs():
    """A 2 x 4 AP tube on the default rough foam (2.5 mm strokes), seeds 0 and 1 on a local Dask cluster of two
    processes (the drags pickled to the workers)."""
    from kiriskin.friction.backend import predict
    from kiriskin.friction.trace import reduce_prediction, summary
    from kiriskin.specimen import Drag

    spec = Specimen(catalogue.get("AP"), Tube(n_axial=2))
    rough = SETUP.with_(roughness_rms=ROUGHNESS_RMS, open_mm=8.0, stroke_mm=2.5)
    r = predict_realisations(spec, rough, (0, 1), workers=2, scheduler="local")
    assert r.stopped == {} and sorted(r.runs) == [0, 1]
    alone = predict(spec, Drag(rough.with_(seed=1)))
    one = summary(alone, reduce_prediction(alone))
    for key in ("up_mean_N", "down_mean_N", "anisotropy", "slip_events_up", "slip_events_down"):
        assert r.runs[1][key] == pytest.approx(one[key], rel=1e-9, abs=1e-12), key
    a = np.array([r.runs[0]["anisotropy"], r.runs[1]["anisotropy"]])
    assert abs(a[0] - a[1]) > 1e-4  # another foam, another drag
    d = json.loads(json.dumps(r.to_dict()))
    assert d["anisotropy_mean"] == pytest.approx(a.mean()) and d["anisotropy_sd"] == pytest.approx(a.std(ddof=1))
    assert (d["anisotropy_min"], d["anisotropy_max"]) == (pytest.approx(a.min()), pytest.approx(a.max()))
    assert d["up_larger_share"] == float(np.mean(a < 1))
