"""A predicted drag test as lab files: one CSV per cycle in the lab layout, reduced like a measurement.

Each file is a CSV that ``pandas.read_csv`` reads as is (``time_s,displacement_mm,force_N``, no ``#``
lines); its metadata (the first note says PREDICTED) go to a sidecar ``<stem>.meta.json``, which
:func:`kiriskin.lab.readers.read_trace` merges into the trace's metadata.
:func:`reduce_prediction` writes them, reads them back with :func:`kiriskin.lab.readers.read_trace`
and reduces them with :func:`kiriskin.lab.friction.analyse_friction` — the very code path of
``kiriskin lab friction`` on a measurement, so prediction and test are reduced identically.
Each cycle is one trial, so the anisotropy's uncertainty is its scatter over cycles.

The trace has a row per drag increment, or, with ``DragSetup.sample_mm``, a row every ``sample_mm`` of
drive travel: the instantaneous values of the drag at the instants a test's logger would sample them
(linear between increments, no anti-alias filter), so that the reduction counts the peaks a test
logging at that rate would see. A fall and the reload after it within one sample interval are not one
peak of a sampled trace (see docs/friction.md, *The test's data rate*).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from kiriskin.fileio import atomic_open
from kiriskin.lab.readers import write_trace_meta
from kiriskin.friction.tube import TubePrediction

#: Samples the reduction needs in the steady part of a stroke (the lab's 3, and one for the split of the
#: strokes at their reversal).
MIN_STEADY_SAMPLES: int = 4


def _steady_samples(n: int) -> int:
    from kiriskin.lab.friction import DEFAULT_STEADY

    lo, hi = DEFAULT_STEADY
    return int(np.floor(hi * n + 1e-9) - np.ceil(lo * n - 1e-9) + 1)


def check_reducible(setup) -> None:
    """Refuse, before any run, a drag whose strokes are too short in increments for the reduction
    (:data:`MIN_STEADY_SAMPLES` samples in the steady part of each), naming a stroke and an increment
    density that would work.

    >>> from kiriskin.friction.params import DragSetup
    >>> check_reducible(DragSetup(stroke_mm=2.5, increments_per_mm=2))
    >>> check_reducible(DragSetup(stroke_mm=2.0, increments_per_mm=2))
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignError: --stroke x --increments-per-mm must satisfy >= 5 drag increments per stroke (the reduction needs 4 samples in the steady 15-95 % of a stroke): e.g. --stroke 2.5 or --increments-per-mm 2.5, got '2 mm x 2/mm = 4 increments'
    """
    from kiriskin.errors import bad_value
    from kiriskin.lab.friction import DEFAULT_STEADY

    n = setup.stroke_samples
    if _steady_samples(n) >= MIN_STEADY_SAMPLES:
        return
    need = next(k for k in range(n + 1, 10 * MIN_STEADY_SAMPLES + n) if _steady_samples(k) >= MIN_STEADY_SAMPLES)
    lo, hi = DEFAULT_STEADY
    steady = f"(the reduction needs {MIN_STEADY_SAMPLES} samples in the steady {lo:.0%}-{hi:.0%} of a stroke)"
    if setup.sample_mm is not None:
        raise bad_value("--stroke / --sample-mm",
                        f">= {need} samples per stroke {steady}: e.g. --stroke {need * setup.sample_mm:g} or "
                        f"--sample-mm {setup.stroke_mm / need:g}".replace("%-", "-").replace("% ", " % "),
                        f"{setup.stroke_mm:g} mm every {setup.sample_mm:g} mm = {n} samples")
    raise bad_value("--stroke x --increments-per-mm",
                    f">= {need} drag increments per stroke {steady}: e.g. --stroke {need / setup.per_mm:g} or "
                    f"--increments-per-mm {need / setup.stroke_mm:g}".replace("%-", "-").replace("% ", " % "),
                    f"{setup.stroke_mm:g} mm x {setup.per_mm:g}/mm = {n} increments")


#: First comment row of a predicted trace (the lab reader keeps it as the trace's notes).
BANNER = "PREDICTED by kiriskin friction (bar-and-hinge tube with frictional contact); not a measurement"


def trace_rows(pred: TubePrediction, cycle: int) -> np.ndarray:
    """``(time_s, displacement_mm, force_N)`` rows of one cycle (the time restarts at 0): one per drag
    increment, or, with ``sample_mm``, one every ``sample_mm / rate_mm_s`` seconds (the module docstring)."""
    sel = pred.cycle == cycle
    if not np.any(sel):
        raise ValueError(f"cycle {cycle} not in the prediction (cycles 0..{int(pred.cycle.max())})")
    t = pred.time_s[sel] - pred.time_s[sel][0]
    d = pred.displacement_mm[sel] - pred.displacement_mm[sel][0]
    F = pred.force_N[sel]
    sample = pred.setup.sample_mm
    if sample is None:
        return np.column_stack([t, d, F])
    dt = sample / pred.setup.rate_mm_s
    ts = dt * np.arange(int(np.floor(t[-1] / dt + 1e-9)) + 1)
    return np.column_stack([ts, np.interp(ts, t, d), np.interp(ts, t, F)])


def write_traces(pred: TubePrediction, folder: str | Path, *, stem: str = "Predicted") -> list[Path]:
    """One CSV per cycle into ``folder`` (created), ``{stem}_{k}.csv``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    name = pred.design.name or "design"
    s = pred.setup
    paths = []
    for k in range(int(pred.cycle.max()) + 1):
        rows = trace_rows(pred, k)
        path = folder / f"{stem}_{k + 1}.csv"
        meta = {"specimen": f"{name}-predicted-{k + 1}", "gap_mm": f"{pred.gap_mm:.4f}",
                "open_mm": f"{pred.open_mm:.4f}", "mu": f"{s.mu:g}", "mu_kinetic": f"{s.mu_k:g}",
                "foam": s.foundation().describe(),
                "roughness": f"rms {s.roughness_rms:g} mm, correlation {s.roughness_correlation:g} mm, "
                             f"seed {s.seed}",
                "sampled": "every drag increment" if s.sample_mm is None else f"every {s.sample_mm:g} mm of travel"}
        with atomic_open(path, "w", newline="") as fh:
            fh.write("time_s,displacement_mm,force_N\n")
            for t, d, f in rows:
                fh.write(f"{t:.4f},{d:.5f},{f:.6f}\n")
        write_trace_meta(path, [BANNER], meta)
        paths.append(path)
    return paths


def reduce_prediction(pred: TubePrediction, folder: str | Path | None = None, **kwargs):
    """Write the cycles' traces (into ``folder``, or a temporary folder) and reduce them with the lab
    friction reduction; ``kwargs`` go to :func:`~kiriskin.lab.friction.analyse_friction`.
    Returns the :class:`~kiriskin.lab.friction.FrictionResult`.

    A predicted trace has no measurement noise, so the lab's default peak threshold (ten times the
    noise, or 2 % of the mean force) has nothing to measure: unless ``prominence`` is given, a peak is a
    fall of the rod force of at least the simulator's own slip-event drop
    (:func:`kiriskin.sim.contact.driver.slip_threshold`: 1 % of the largest force), so the reduction's
    peaks and the simulator's slip events count the same falls."""
    from kiriskin.errors import AnalysisError
    from kiriskin.lab.friction import analyse_friction
    from kiriskin.lab.readers import read_trace
    from kiriskin.sim.contact.driver import slip_threshold

    if kwargs.get("prominence") is None:
        kwargs["prominence"] = slip_threshold(pred.force_N) or None
    def run(where: Path):
        paths = write_traces(pred, where)
        traces = [read_trace(p) for p in paths]
        try:
            return analyse_friction(traces, name=pred.design.name or "design", **kwargs)
        except AnalysisError as e:
            if not pred.message:
                raise
            raise AnalysisError(f"the predicted drag of {pred.design.name or pred.design.label()} stopped after "
                                f"{len(pred.force_N)} drag increments ({pred.message}), so its trace cannot be "
                                f"reduced: {e}") from None

    if folder is not None:
        return run(Path(folder))
    with tempfile.TemporaryDirectory() as tmp:
        return run(Path(tmp))


def summary(pred: TubePrediction, reduced) -> dict:
    """The documented ``kiriskin friction --json`` object (and a few more keys)."""
    f = lambda v: None if v is None or not np.isfinite(v) else float(v)  # noqa: E731
    d = reduced.to_dict()
    return {
        "design": pred.design.name or pred.design.label(),
        "up_mean_N": d["up_mean_N"], "down_mean_N": d["down_mean_N"], "anisotropy": d["anisotropy"],
        "anisotropy_sd": d["anisotropy_sd"],
        "slip_events_up": len(pred.slip_events.get("up", [])),
        "slip_events_down": len(pred.slip_events.get("down", [])),
        "normal_N_mean": f(float(np.mean(pred.normal_N))) if len(pred.normal_N) else None,
        "gap_mm": f(pred.gap_mm), "mu": f(pred.setup.mu), "mu_kinetic": f(pred.setup.mu_k),
        "open_mm": f(pred.open_mm), "opened": pred.opened, "cycles": int(pred.cycle.max()) + 1,
        "sample_mm": pred.setup.sample_mm,
        "peaks_up": d["peaks_up"], "peaks_down": d["peaks_down"],
        "snaps": len(pred.jumps), "popped_down": 0 if pred.popped_down is None else int(len(pred.popped_down)),
        "touch_share": {k: dict(zip(("panels", "1", "2", "3", "4"), [round(x, 4) for x in v]))
                        for k, v in pred.touch_share.items()},
        "foam_compression_mm": f(pred.compression_mm),
        "energy_released_N_mm": None if pred.energy is None else f(pred.energy.released[-1]),
        "energy_created": None if pred.energy is None else f(pred.energy.created),
        "latched": int(pred.latched),
        "warnings": [w for w in (pred.compression_warning,) if w],
        "message": pred.message,
    }
