"""Ensembles of imperfect tubes: how many hinges pop down, run after run.

The paper's tubes are printed, taped and bonded by hand; "a few hinges in each tube pop
down towards the tube's centre" (Section 5.1). An ensemble runs the same tube ``n_runs``
times, each with its own seeded random imperfection (:class:`~kiriskin.sim.imperfection.RandomField`
on top of the tube's deterministic seed), and records per run the hinges that popped out
(up), in (down) or neither (:func:`kiriskin.sim.measure.pop_counts`) and the force at the
end; :func:`summarise` gives the distribution over the ensemble.

Runs go through the design maps' executor (:func:`kiriskin.maps.store.run_tasks`): local
threads (``workers``), a Dask cluster's scheduler address (``scheduler="tcp://host:port"``),
or ``scheduler="local"``: a Dask ``LocalCluster`` of ``workers`` single-thread processes
started for the ensemble (the solver holds the GIL for much of an increment, so processes
scale better than threads).

Reproducibility: run ``i`` of an ensemble with seed ``S`` has the field seed
``SeedSequence(S).spawn(n)[i]`` (:func:`field_seeds`), whatever ``n``, the executor and
the order the runs finish in; ``kiriskin simulate DESIGN --tube --imperfection A
--correlation C --seed FIELD_SEED`` repeats one run alone.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field as dataclass_field, replace
from typing import Callable

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import bad_value, require_counts
from kiriskin.sim.calibration import PETG_PANELS, Preset
from kiriskin.sim.imperfection import RandomField
from kiriskin.sim.measure import POP_THRESHOLD, pop_counts
from kiriskin.sim.imperfection import Shape
from kiriskin.sim.stepping import Stepping
from kiriskin.specimen import Tube

log = logging.getLogger(__name__)

#: Default imperfection of an ensemble: 0.1 mm rms normal displacement (the order of a printed
#: 0.5 mm PETG panel's warp and of the tape layer's unevenness; an assumption, not measured), ...
DEFAULT_AMPLITUDE = 0.1
#: ... correlated over 3 mm (an eighth of the 25 mm cell: a hinge's flaps and its neighbour
#: panels' edges move together, neighbouring hinges independently).
DEFAULT_CORRELATION = 3.0

#: Default end displacement of an ensemble's runs (mm): shorter than a single run's 20 mm, for cost
#: (an ensemble runs many imperfect tubes, and an imperfect tube with panels costs far more per mm
#: than the perfect one; measured: docs/notes/README.md). The counts are those at the displacement
#: reached: hinges do change sides along the path (docs/simulator.md, *Random imperfections*).
DEFAULT_DISPLACEMENT = 5.0


@dataclass(frozen=True)
class EnsembleSpec:
    """What an ensemble runs: the tube (as :func:`kiriskin.sim.analysis.run_tube`) and the field.

    ``tube`` holds the remaining keyword options of :func:`~kiriskin.sim.analysis.run_tube`
    (``ends``, ``subdivide``, ``section``, ``snap``, ``fold_k``, ``ridge_ratio``,
    ``imperfection``, ``control``) as ``(name, value)`` pairs.
    """

    design: Design
    n_runs: int
    seed: int = 0
    amplitude: float = DEFAULT_AMPLITUDE
    correlation: float = DEFAULT_CORRELATION
    n_axial: int = 5
    n_circ: int = 4
    preset: Preset = PETG_PANELS
    displacement: float = DEFAULT_DISPLACEMENT
    n_increments: int = 40
    threshold: float = POP_THRESHOLD
    tube: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        require_counts(n_runs=self.n_runs, n_axial=self.n_axial, n_circ=self.n_circ, n_increments=self.n_increments)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise bad_value("seed", "an integer >= 0", self.seed)
        if not (np.isfinite(self.displacement) and self.displacement > 0):
            raise bad_value("displacement", "a finite end displacement > 0 (mm)", self.displacement)
        if not (np.isfinite(self.threshold) and self.threshold >= 0):
            raise bad_value("threshold", "a finite threshold >= 0 (fraction of the hinge length)", self.threshold)
        self.field(0)  # checks amplitude and correlation

    def field(self, field_seed: int) -> RandomField:
        """The random field of the run with ``field_seed``."""
        return RandomField(amplitude=float(self.amplitude), correlation=float(self.correlation), seed=int(field_seed))


def field_seeds(seed: int, n: int) -> np.ndarray:
    """Field seed (n,) of every run of an ensemble with ``seed``: run ``i``'s depends on ``(seed, i)`` only.

    >>> a, b = field_seeds(3, 4), field_seeds(3, 8)
    >>> bool(np.array_equal(a, b[:4])), bool(np.array_equal(a, field_seeds(4, 4)))
    (True, False)
    """
    children = np.random.SeedSequence(int(seed)).spawn(int(n))
    return np.array([int(c.generate_state(1, np.uint32)[0]) for c in children], np.int64)


@dataclass(frozen=True)
class EnsembleRun:
    """One run: its field seed, how far it got, the force at the end (N) and its pop counts."""

    run: int
    field_seed: int
    completed: bool
    message: str
    increments: int
    displacement_mm: float
    force_N: float
    up: int
    down: int
    flat: int
    wrong_way: int
    seconds: float
    tip_heights: np.ndarray = dataclass_field(default_factory=lambda: np.zeros(0), repr=False, compare=False)


def run_one(spec: EnsembleSpec, run: int) -> EnsembleRun:
    """Run ``run`` of the ensemble (a solver failure is a run that did not complete, not an error)."""
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.problem import SolverError

    seed = int(field_seeds(spec.seed, spec.n_runs)[run])
    t0 = time.perf_counter()
    try:
        tube, preset, stepping, shape = _tube_run(spec, seed)
        r = run_tube(spec.design, tube, preset=preset, stepping=stepping, shape=shape, displacement=spec.displacement)
    except (SolverError, np.linalg.LinAlgError) as exc:  # the tube could not even start
        log.warning("ensemble run %d (field seed %d) failed: %s", run, seed, exc)
        return EnsembleRun(run, seed, False, str(exc), 0, 0.0, float("nan"), 0, 0, 0, 0,
                           time.perf_counter() - t0)
    km, path = r.km, r.path
    x = km.model.nodes + path.u(path.n - 1, km.model.n_nodes)
    c = pop_counts(km, x, threshold=spec.threshold)
    return EnsembleRun(run, seed, bool(path.completed), path.message, int(path.n - 1),
                       float(r.obs.displacement[-1]), float(r.obs.force[-1]), c.up, c.down, c.flat, c.wrong_way,
                       time.perf_counter() - t0, r.obs.tip_heights[-1].copy())


def run_ensemble(spec: EnsembleSpec, *, scheduler=None, workers: int | None = None,
                 on_run: Callable[[EnsembleRun], None] | None = None) -> tuple[EnsembleRun, ...]:
    """Run every run of ``spec`` on the maps' executor; the runs in run order.

    Parameters
    ----------
    scheduler : ``None`` (local threads), ``"local"`` (a Dask ``LocalCluster`` of ``workers``
        single-thread processes), a scheduler address ``"tcp://host:port"`` or a
        ``dask.distributed.Client``.
    workers : threads, or the local cluster's processes (default: the CPU count; 1: serial).
    on_run : called with each run as it finishes (progress bars, streaming).
    """
    import os

    from functools import partial

    from kiriskin.maps.store import run_indexed

    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    require_counts(workers=workers)
    return tuple(run_indexed(partial(run_one, spec), spec.n_runs, scheduler=scheduler, workers=workers,
                             on_result=None if on_run is None else (lambda i, run, done: on_run(run))))


@dataclass(frozen=True)
class EnsembleSummary:
    """The distribution over an ensemble: pop-down counts (all runs, and the completed ones),
    their histogram ``down_histogram[k]`` = runs with ``k`` hinges down, the end force."""

    design: str
    runs: int
    completed: int
    hinges: int
    down_min: int
    down_median: float
    down_mean: float
    down_std: float
    down_max: int
    down_histogram: tuple[int, ...]
    up_mean: float
    force_mean_N: float
    force_std_N: float
    displacement_min_mm: float

    def as_dict(self) -> dict:
        from dataclasses import asdict

        return asdict(self)


def summarise(spec: EnsembleSpec, runs: tuple[EnsembleRun, ...]) -> EnsembleSummary:
    """The distribution of the pop-down counts and end forces of ``runs`` (runs that never
    started are left out of the counts)."""
    started = [r for r in runs if r.increments > 0]
    down = np.array([r.down for r in started], np.int64)
    force = np.array([r.force_N for r in started], float)
    hinges = int(started[0].up + started[0].down + started[0].flat) if started else 0
    if not started:
        nan = float("nan")
        return EnsembleSummary(spec.design.label(), len(runs), 0, 0, 0, nan, nan, nan, 0, (), nan, nan, nan, nan)
    return EnsembleSummary(
        spec.design.label(), len(runs), sum(r.completed for r in runs), hinges, int(down.min()),
        float(np.median(down)), float(down.mean()), float(down.std(ddof=1)) if len(down) > 1 else 0.0,
        int(down.max()), tuple(int(v) for v in np.bincount(down)), float(np.mean([r.up for r in started])),
        float(force.mean()), float(force.std(ddof=1)) if len(force) > 1 else 0.0,
        float(min(r.displacement_mm for r in started)))


def _tube_run(spec: EnsembleSpec, seed: int):
    """The :func:`~kiriskin.sim.analysis.run_tube` arguments of one run: the tube, the preset with
    the options put in, the stepping and the imperfect shape with the run's random field."""
    o = dict(spec.tube)
    tube = Tube(spec.n_axial, spec.n_circ, ends=o.pop("ends", "hinged"), section=o.pop("section", None))
    preset = spec.preset.overridden(fold_k=o.pop("fold_k", None), ridge_ratio=o.pop("ridge_ratio", None),
                                    subdivide=o.pop("subdivide", None))
    stepping = Stepping(increments=spec.n_increments, control=o.pop("control", "displacement"), snap=o.pop("snap", None))
    shape = Shape(imperfection=o.pop("imperfection", Shape().imperfection), field=spec.field(seed))
    if o:
        raise bad_value("tube", "options of run_tube (ends, section, fold_k, ridge_ratio, subdivide, control, snap, "
                        "imperfection)", sorted(o))
    return tube, preset, stepping, shape


def with_options(spec: EnsembleSpec, **tube) -> EnsembleSpec:
    """``spec`` with more :func:`~kiriskin.sim.analysis.run_tube` options (``None`` values dropped)."""
    merged = dict(spec.tube)
    merged.update({k: v for k, v in tube.items() if v is not None})
    return replace(spec, tube=tuple(sorted(merged.items())))
