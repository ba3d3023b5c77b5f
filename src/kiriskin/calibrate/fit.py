"""Fit the bar-and-hinge model of a specimen to its measured tension test.

The data are tension trials reduced as ``kiriskin lab tension`` reduces them
(:func:`kiriskin.lab.tension.reduce_tension`: each trial's loading branch on one displacement
grid, the mean over trials). The model is the bar-and-hinge run of the same specimen
(:func:`kiriskin.sim.backend.run`: a periodic cell stretched, or a tube pulled, to the data's last
grid point), and the fit is a bounded least-squares one (:func:`scipy.optimize.least_squares`,
trust-region reflective, forward-difference Jacobian: every residual is one model run) of the
model's force at the grid points against the trials' mean force.

The parameters (:data:`PARAMETERS`) are the connector stiffness ``fold_k`` of the folds (N·mm/rad,
three connectors per fold line, the unit of ``kiriskin simulate --fold-k``; fitted in log) and, for a
fabricated tube with panels, its compliance: ``end_strip`` and ``tape_band`` (mm) and
``crease_factor``. The fit works in scaled variables (``ln(p / p₀)`` for ``fold_k``, the fraction of
the bound interval for the others), so one finite-difference step is 1 % of either.

**The interval from the trial-to-trial scatter.** Each trial's own estimate is the fit of the mean
moved by the Gauss–Newton step of that trial's departure from the mean,
``x_i = x̂ + J⁺ (y_i − ȳ)`` (``J`` the Jacobian at the optimum; exact for a model linear in its
parameters, first order otherwise: no more model runs). The 95 % interval is
``x̂ ± t₀.₉₇₅(n − 1) s_x / √n`` (Student's t over the ``n`` trials' estimates), mapped back to the
parameter. It is the uncertainty from specimen-to-specimen (trial-to-trial) scatter, not from the
model's own error (the RMS residual says how well the model can follow the data at all). One trial
gives no interval.

A fit is refused (:class:`~kiriskin.errors.AnalysisError`, one line naming the cause) for data whose
force never rises, and warns when a parameter ends at a bound (the data ask for more than the
parameter can give; its interval is then meaningless) or when the model stops short of the data.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from kiriskin.errors import AnalysisError, bad_value
from kiriskin.lab.tension import TensionResult
from kiriskin.sim.calibration import Preset
from kiriskin.specimen import Pull, Specimen, Stretch

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: ``name``, ``unit``, where it goes (``"model"``: the
    :class:`~kiriskin.sim.calibration.BarHinge`; ``"compliance"``: the tube's
    :class:`~kiriskin.specimen.Compliance`), ``log`` (fitted as ``ln(p / p₀)``, its bounds
    ``p₀ / span`` … ``p₀ · span``) or linear within ``lower`` … ``upper``."""

    name: str
    unit: str
    where: str
    log: bool = False
    lower: float = 0.0
    upper: float = 1.0
    span: float = 1.0


#: A log parameter's bounds: its start value divided and multiplied by this.
LOG_SPAN: float = 1000.0
#: What ``--fit`` can name.
PARAMETERS: dict[str, Parameter] = {
    "fold_k": Parameter("fold_k", "N·mm/rad", "model", log=True, span=LOG_SPAN),
    "end_strip": Parameter("end_strip", "mm", "compliance", lower=0.0, upper=40.0),
    "tape_band": Parameter("tape_band", "mm", "compliance", lower=0.0, upper=5.0),
    "crease_factor": Parameter("crease_factor", "", "compliance", lower=0.02, upper=1.0),
}
#: Forward-difference step of the Jacobian in the scaled variables (1 % of fold_k, 1 % of a range).
DIFF_STEP: float = 0.01
#: Default cap on the model runs of the fit's iterations (its interval and the uncalibrated run come on top).
MAX_RUNS: int = 40
#: Relative tolerances of the fit (``least_squares``' ``xtol`` and ``ftol``).
FIT_TOL: float = 1e-3
#: A scaled parameter this close to a bound is at it (the warning).
BOUND_TOL: float = 1e-3
#: The interval's confidence.
CONFIDENCE: float = 0.95
#: Two fitted parameters whose estimates correlate beyond this (|r| in the Gauss–Newton covariance
#: ``(JᵀJ)⁻¹``) act almost alike on the force: a warning.
CORRELATION_WARN: float = 0.99


@dataclass(frozen=True)
class Calibration:
    """A fit's outcome (model units: mm, N).

    ``parameters`` the fitted values, ``start`` the start values, ``ci95`` each one's interval
    (``None`` with one trial), ``per_trial`` each trial's estimate; ``grid_mm`` the data's grid,
    ``data_N`` (trials × grid) and ``mean_N``/``sd_N``; ``model_N`` the fitted model's force there,
    ``start_N`` the start's and ``default_N`` the uncalibrated preset's (``None`` if not run);
    ``rms_N`` the RMS residual of the mean; ``runs`` the model runs; ``seconds``; ``preset`` the
    calibrated preset; ``warnings``.
    """

    design: str
    layout: str
    fit: tuple[str, ...]
    parameters: dict
    start: dict
    ci95: dict | None
    per_trial: dict
    grid_mm: np.ndarray
    data_N: np.ndarray
    mean_N: np.ndarray
    sd_N: np.ndarray
    model_N: np.ndarray
    start_N: np.ndarray
    default_N: np.ndarray | None
    rms_N: float
    runs: int
    seconds: float
    preset: Preset
    sources: tuple = ()
    warnings: tuple[str, ...] = ()
    at_bound: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        """``kiriskin calibrate --json``."""
        return {"design": self.design, "layout": self.layout, "fit": list(self.fit),
                "parameters": dict(self.parameters),
                "units": {k: PARAMETERS[k].unit for k in self.fit},
                "start": dict(self.start),
                "ci95": None if self.ci95 is None else {k: list(v) for k, v in self.ci95.items()},
                "per_trial": {k: list(v) for k, v in self.per_trial.items()},
                "rms_N": self.rms_N, "evaluations": self.runs, "seconds": self.seconds,
                "trials": int(self.data_N.shape[0]), "at_bound": list(self.at_bound),
                "warnings": list(self.warnings)}


def default_fold_k(specimen: Specimen, preset: Preset) -> float:
    """The connector stiffness (N·mm/rad) equivalent to the preset's folds on this design: the median
    over the cell's kirigami fold lines of ``k_f L_F / 3`` (``k_f`` the preset's stiffness per length,
    :func:`~kiriskin.sim.calibration.kirigami_fold_k`; three connectors per fold line)."""
    from kiriskin.sim.calibration import kirigami_fold_k
    from kiriskin.sim.kirigami import HINGE_GROUPS, build
    from kiriskin.sim.model import FOLD

    if preset.model.fold_k is not None:
        return float(preset.model.fold_k)
    m = build(specimen.design, "cell", preset=replace(preset, compliance=None)).model
    folds = (m.hinge_law == FOLD) & (m.hinge_group < len(HINGE_GROUPS))
    L = m.hinge_length[folds]
    return float(np.median(kirigami_fold_k(preset, L) * L / 3.0))


def _check_data(data: TensionResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid (mm) past zero, the trials' forces (N) and their mean there; refused when unusable."""
    u = np.asarray(data.grid, float) * 1e3
    F = np.asarray(data.forces, float)
    keep = (u > 0) & np.all(np.isfinite(F), axis=0)
    if keep.sum() < 2:
        raise AnalysisError(f"{data.name}: the trials share fewer than 2 grid points past zero displacement "
                            "(nothing to fit)")
    u, F = u[keep], F[:, keep]
    mean = F.mean(axis=0)
    if not mean.max() > max(mean[0], 0.0):
        raise AnalysisError(f"{data.name}: the mean force never rises (from {mean[0]:.4g} N to at most "
                            f"{mean.max():.4g} N): not a tension test")
    return u, F, mean


def _scale(spec: Parameter, p0: float):
    """(to scaled, from scaled, scaled bounds) of a parameter starting at ``p0``."""
    if spec.log:
        return (lambda p: math.log(p / p0), lambda x: p0 * math.exp(x),
                (-math.log(spec.span), math.log(spec.span)))
    w = spec.upper - spec.lower
    return (lambda p: (p - spec.lower) / w, lambda x: spec.lower + x * w, (0.0, 1.0))


def _apply(specimen: Specimen, preset: Preset, values: dict) -> tuple[Specimen, Preset]:
    model = {k: v for k, v in values.items() if PARAMETERS[k].where == "model"}
    comp = {k: v for k, v in values.items() if PARAMETERS[k].where == "compliance"}
    if comp:
        specimen = replace(specimen, compliance=replace(specimen.compliance, **comp))
    if model:
        preset = preset.with_(**model)
    return specimen, preset


def _loading(specimen: Specimen, preset: Preset, u_max: float):
    """The loading that takes the specimen's measured displacement to ``u_max`` mm: a tube's pull; a
    cell's stretch, whose displacement is its macro strain times the period ``a₁`` measured from the
    seeded reference (:func:`kiriskin.sim.analysis.run_cell`), so the seed's strain is added."""
    if specimen.layout.kind == "tube":
        return Pull(u_max)
    from kiriskin.sim.imperfection import Shape
    from kiriskin.sim.kirigami import build

    km = build(specimen.design, "cell", preset=preset, shape=Shape(imperfection=specimen.imperfection))
    a1 = float(np.linalg.norm(km.lattice[0]))
    return Stretch(eps_end=float(km.seed_strain[0]) + u_max / a1)


def model_curve(specimen: Specimen, preset: Preset, u_max: float, *, stepping=None,
                loading=None) -> tuple[np.ndarray, np.ndarray, bool, str]:
    """The bar-and-hinge model's ``(displacement mm, force N, completed, message)`` of the specimen
    pulled to ``u_max`` mm (a cell: its ``εx · 2 Lx``). ``loading``: that pull if the caller has it
    (:func:`_loading`, the same for every fold stiffness)."""
    from kiriskin.sim.backend import run
    from kiriskin.sim.stepping import ANALYSIS

    if specimen.material != preset.material:
        raise bad_value("preset", "the specimen's material", preset.material.name, AnalysisError)
    if loading is None:
        loading = _loading(specimen, preset, u_max)
    r = run(specimen, loading, model=preset.model, stepping=stepping or ANALYSIS)
    o = r.obs
    done = bool(getattr(r.path, "completed", True))
    return np.asarray(o.displacement, float), np.asarray(o.force, float), done, str(getattr(r.path, "message", ""))


def _on_grid(u_model, F_model, grid) -> tuple[np.ndarray, int]:
    """The model's force at the grid points, the points past its reach at its last force; how many."""
    order = np.argsort(u_model, kind="stable")
    um, Fm = u_model[order], F_model[order]
    beyond = int(np.count_nonzero(grid > um[-1] + 1e-9))
    return np.interp(grid, um, Fm), beyond


def calibrate(specimen: Specimen, data: TensionResult, *, fit: Sequence[str] = ("fold_k",),
              preset: Preset | None = None, stepping=None, max_runs: int = MAX_RUNS,
              with_default: bool = True, progress: Callable[[int], None] | None = None) -> Calibration:
    """Fit ``fit`` (names of :data:`PARAMETERS`) of the bar-and-hinge model of ``specimen`` to the
    tension trials ``data`` (see the module docstring). ``preset``: the model to start from (default
    the specimen's, :func:`kiriskin.sim.backend.preset_for`); ``stepping``: the model runs'
    (:class:`~kiriskin.sim.stepping.Stepping`); ``with_default``: run the uncalibrated preset once
    more for comparison (the figure); ``progress(runs)`` after every model run."""
    from scipy.optimize import least_squares
    from scipy.stats import t as student

    from kiriskin.sim.backend import preset_for

    t0 = time.perf_counter()
    names = tuple(dict.fromkeys(fit))
    if not names:
        raise bad_value("fit", "at least one parameter", list(fit), AnalysisError)
    for k in names:
        if k not in PARAMETERS:
            raise bad_value("fit", f"names among {', '.join(PARAMETERS)}", k, AnalysisError)
        if PARAMETERS[k].where == "compliance" and specimen.compliance is None:
            raise AnalysisError(f"--fit {k}: a compliance parameter of a fabricated tube with panels "
                                f"(this specimen is a {specimen.layout.kind} without one)")
    if not (isinstance(max_runs, int) and max_runs > len(names)):
        raise bad_value("max_runs", f"an integer > {len(names)} (the parameters)", max_runs, AnalysisError)
    base = preset_for(specimen) if preset is None else preset
    grid, F, mean = _check_data(data)
    u_max = float(grid[-1])
    loading = _loading(specimen, base, u_max)  # geometry only: one for every run

    start = {k: (default_fold_k(specimen, base) if k == "fold_k" else float(getattr(specimen.compliance, k)))
             for k in names}
    scales = {k: _scale(PARAMETERS[k], start[k]) for k in names}
    lo = np.array([scales[k][2][0] for k in names])
    hi = np.array([scales[k][2][1] for k in names])
    x0 = np.clip(np.array([scales[k][0](start[k]) for k in names]), lo, hi)

    cache: dict = {}
    runs = [0]
    short: list[str] = []

    def values_of(x) -> dict:
        return {k: float(scales[k][1](xi)) for k, xi in zip(names, x)}

    def run_at(values: dict, sp=None, pr=None) -> tuple[np.ndarray, float]:
        """The model's force on the grid and its reach (mm), one run per parameter set (cached)."""
        key = tuple(round(values[k], 12) for k in names) if sp is None else ("default",)
        if key in cache:
            return cache[key]
        s, p = (sp, pr) if sp is not None else _apply(specimen, base, values)
        u, f, done, msg = model_curve(s, p, u_max, stepping=stepping, loading=loading)
        runs[0] += 1
        if progress is not None:
            progress(runs[0])
        on, beyond = _on_grid(u, f, grid)
        if beyond:
            short.append(msg)
        cache[key] = (on, float(u.max()))
        return cache[key]

    def curve(values: dict, sp=None, pr=None) -> np.ndarray:
        return run_at(values, sp, pr)[0]

    def residual(x):
        return curve(values_of(x)) - mean

    # least_squares counts the residual's evaluations, not those of its finite-difference Jacobian
    # (one run per parameter each): an iteration costs 1 + len(names) model runs
    res = least_squares(residual, x0, bounds=(lo, hi), method="trf", diff_step=DIFF_STEP,
                        x_scale=1.0, xtol=FIT_TOL, ftol=FIT_TOL, max_nfev=max(2, max_runs // (1 + len(names))))
    x = res.x
    fitted = values_of(x)
    warnings: list[str] = []
    at_bound = tuple(k for k, xi, a, b in zip(names, x, lo, hi) if xi - a < BOUND_TOL or b - xi < BOUND_TOL)
    for k in at_bound:
        warnings.append(f"{k} ended at a bound of its range ({fitted[k]:.4g} {PARAMETERS[k].unit}): the data ask "
                        "for more than this parameter can give; its interval is not meaningful")
    if res.status == 0:
        warnings.append(f"the fit stopped at its cap of about {max_runs} model runs without converging (max_runs)")

    # the interval's Jacobian: forward differences at the optimum (backward at an upper bound) on the grid
    # points every run of it reached (a run that stops short holds its force: no derivative there)
    f0, fit_reach = run_at(fitted)
    reach = fit_reach
    cols = []
    for i, k in enumerate(names):
        xh = x.copy()
        xh[i] += DIFF_STEP if x[i] + DIFF_STEP <= hi[i] else -DIFF_STEP
        fh, rh = run_at(values_of(xh))
        reach = min(reach, rh)
        cols.append((fh - f0) / (xh[i] - x[i]))
    J = np.stack(cols, axis=1)
    if fit_reach < u_max - 1e-9:
        warnings.append(f"the fitted model stopped at {fit_reach:.4g} of the data's {u_max:.4g} mm "
                        f"({short[-1] or 'no message'}); the fit held its last force beyond")
    elif short:
        warnings.append(f"{len(short)} of the fit's model runs stopped short of the data's {u_max:.4g} mm (their "
                        "force held at the last point reached)")
    n = F.shape[0]
    dev = F - mean
    ok = grid <= reach + 1e-9
    full_rank = ok.sum() >= len(names) and np.linalg.matrix_rank(J[ok]) == len(names)
    if not full_rank:
        warnings.append("the data do not determine every fitted parameter (their effects on the force are "
                        "not independent over the range the model reached): no interval")
    step = np.linalg.pinv(J[ok]) @ dev[:, ok].T  # (params, trials): each trial's Gauss-Newton departure
    xs = x[:, None] + step
    per_trial = {k: [float(scales[k][1](v)) for v in xs[i]] for i, k in enumerate(names)}
    ci = None
    if n >= 2 and full_rank:
        half = float(student.ppf(0.5 + CONFIDENCE / 2, n - 1)) * xs.std(axis=1, ddof=1) / math.sqrt(n)
        ci = {}
        for i, k in enumerate(names):
            a, b = x[i] - half[i], x[i] + half[i]
            if a < lo[i] or b > hi[i]:  # past the parameter's range: the data do not determine it there
                warnings.append(f"the 95 % interval of {k} reaches past its range and is cut to it: the trials' "
                                "scatter does not determine it")
                a, b = max(a, lo[i]), min(b, hi[i])
            ci[k] = (float(scales[k][1](a)), float(scales[k][1](b)))
    elif n < 2:
        warnings.append("one trial: no trial-to-trial scatter, so no interval")
    if full_rank and len(names) > 1:  # nearly interchangeable parameters: their correlation in (JᵀJ)⁻¹
        cov = np.linalg.inv(J[ok].T @ J[ok])
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                if abs(corr[i, j]) > CORRELATION_WARN:
                    warnings.append(f"{names[i]} and {names[j]} act almost alike on the force (correlation "
                                    f"{corr[i, j]:+.4f}): the data hardly tell them apart")

    model_N = f0
    start_N = curve(values_of(x0))
    default_N = curve({}, specimen, base) if with_default else None
    sp_fit, pr_fit = _apply(specimen, base, fitted)
    # the runs took the specimen's compliance (kiriskin.sim.backend.preset_for): so does the preset
    out_preset = pr_fit.with_(name=f"calibrated-{specimen.design.label()}", compliance=sp_fit.compliance)
    for w in warnings:
        log.warning("%s", w)
    return Calibration(
        design=specimen.design.label(), layout=_layout_name(specimen), fit=names, parameters=fitted, start=start,
        ci95=ci, per_trial=per_trial, grid_mm=grid, data_N=F, mean_N=mean, sd_N=F.std(axis=0, ddof=1) if n > 1
        else np.zeros_like(mean), model_N=model_N, start_N=start_N, default_N=default_N,
        rms_N=float(np.sqrt(np.mean((model_N - mean) ** 2))), runs=runs[0],
        seconds=time.perf_counter() - t0, preset=out_preset, sources=tuple(str(s) for s in data.sources),
        warnings=tuple(warnings), at_bound=at_bound)


def _layout_name(specimen: Specimen) -> str:
    lay = specimen.layout
    return f"tube {lay.n_axial} x {lay.n_circ}" if lay.kind == "tube" else lay.kind


__all__ = ["Calibration", "PARAMETERS", "Parameter", "calibrate", "default_fold_k", "model_curve"]
