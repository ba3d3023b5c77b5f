"""Ensembles of the periodic-strip friction predictor: a distribution of the anisotropy, not one number.

Nobody measured the drag test's contact parameters (:mod:`kiriskin.friction.params` gives the
reasoning behind each default). An ensemble draws ``n`` parameter sets from ranges of those
unknowns (:class:`Unknowns`), runs :func:`~kiriskin.friction.strip.predict_strip` once per
sample over every design (the strip's batches are over designs), and reports per design the
distribution of the anisotropy ``|down|/|up|``: mean, median, the central 95 % interval
(2.5 and 97.5 percentiles) and the shares of samples below, at and above 1
(:class:`EnsembleResult`).

Samples go through the design maps' executor (:func:`kiriskin.maps.store.run_tasks`): local
threads (``workers``) or a Dask scheduler (``scheduler``), as the tube ensembles of
:mod:`kiriskin.sim.ensemble`.

Reproducibility: sample ``i`` of an ensemble with seed ``S`` is drawn by
``numpy.random.default_rng(SeedSequence(S).spawn(n)[i])``, which depends on ``(S, i)`` only
(not on ``n``, the executor or the order the samples finish); every unknown takes one uniform
draw in the fixed order of :data:`NAMES`, fixed or not, so fixing one unknown leaves the others'
values alone.
"""

from __future__ import annotations

import csv
import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import DesignFileError, bad_value, require_counts
from kiriskin.friction import params as P
from kiriskin.friction.strip import STRIP_BATCH, StripSetup
from kiriskin.friction.symmetry import MIRROR_TOL
from kiriskin.sim.calibration import Preset

#: A sample's anisotropy within this of 1 is *even*, neither below nor above 1: the mirror law's own
#: tolerance (a design that is its own mirror image gives 1 to the solver's round-off, never exactly).
EVEN_TOL: float = MIRROR_TOL
#: The central interval reported: the 2.5 and 97.5 percentiles of the valid samples (95 %).
INTERVAL: tuple[float, float] = (2.5, 97.5)
#: Scales of a range: ``"linear"`` uniform in the value, ``"log"`` uniform in its logarithm.
SCALES = ("linear", "log")


@dataclass(frozen=True)
class Range:
    """One unknown: uniform on ``[low, high]`` (``scale="log"``: uniform in log, for a quantity
    known to a factor); ``low == high`` fixes it."""

    low: float
    high: float
    scale: str = "linear"

    def check(self, name: str) -> "Range":
        low, high = float(self.low), float(self.high)
        if not (math.isfinite(low) and math.isfinite(high)):
            raise bad_value(name, "finite low and high", (self.low, self.high))
        if low > high:
            raise bad_value(name, "low <= high", (self.low, self.high))
        if self.scale not in SCALES:
            raise bad_value(f"{name}.scale", f"one of {SCALES}", self.scale)
        if self.scale == "log" and low <= 0:
            raise bad_value(name, "low > 0 for scale 'log'", (self.low, self.high))
        return self

    @property
    def fixed(self) -> bool:
        return self.low == self.high

    def at(self, u: float) -> float:
        """The value at the uniform draw ``u`` in [0, 1)."""
        if self.fixed:
            return float(self.low)
        if self.scale == "log":
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))

    def as_dict(self) -> dict:
        return {"low": float(self.low), "high": float(self.high), "scale": self.scale}


def fixed(value: float) -> Range:
    """A range of one value."""
    return Range(float(value), float(value))


@dataclass(frozen=True)
class Unknowns:
    """The ranges the ensemble samples (mm, MPa). Defaults and their reasons (the central values are
    :mod:`kiriskin.friction.params`'s; the widths are assumptions of this module):

    * ``mu`` 0.2–0.5: dry polymer on polymer (PETG on PE) lies there in tribology handbooks.
    * ``mu_kinetic_ratio`` 0.6–0.9: µk sampled as a fraction of µs, so that µk ≤ µs always; the
      default 0.3/0.4 = 0.75 is the middle.
    * ``foam_modulus`` 0.125–0.5 MPa, log-uniform: Gibson & Ashby's scaling gives 0.22–0.25 MPa for a
      ~30 kg/m³ PE foam, and the density (squared in the scaling) is itself a guess: a factor 2
      either side. A CSV foam curve has its own slope and ignores it.
    * ``foam_thickness`` fixed at 6 mm: a strip bought by its thickness (with the linear foam only
      ``E/t`` matters, which the modulus's range already spans).
    * ``foam_plateau`` 0.011–0.046 MPa, used with ``foam = "crushable"`` only: from the elastic
      buckling stress of the cells to the buckling stress plus the cells' gas at a quarter of the
      thickness (the params module's reasoning).
    * ``indentation_mm`` 0.5–2 mm: how far the tallest pop-up presses into the foam is set by the
      gap and the tube's bulge, neither measured.
    * ``open_mm`` 18–22 mm: the rod holds the tube open by 20 mm; ±10 % for how the hand-assembled
      tube seats on it (it sets the strip's θ).
    """

    mu: Range = Range(0.2, 0.5)
    mu_kinetic_ratio: Range = Range(0.6, 0.9)
    foam_modulus: Range = Range(0.125, 0.5, "log")
    foam_thickness: Range = fixed(P.FOAM_THICKNESS)
    foam_plateau: Range = Range(0.011, 0.046)
    indentation_mm: Range = Range(0.5, 2.0)
    open_mm: Range = Range(18.0, 22.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            r = getattr(self, f.name)
            if not isinstance(r, Range):
                raise bad_value(f.name, "a Range(low, high[, scale])", r)
            r.check(f.name)
        for name in ("mu", "foam_modulus", "foam_thickness", "foam_plateau", "indentation_mm"):
            r = getattr(self, name)
            if r.low <= 0 and name != "mu":
                raise bad_value(name, "low > 0", (r.low, r.high))
        if self.mu.low < 0:
            raise bad_value("mu", "low >= 0", (self.mu.low, self.mu.high))
        if self.open_mm.low < 0:
            raise bad_value("open_mm", "low >= 0", (self.open_mm.low, self.open_mm.high))
        r = self.mu_kinetic_ratio
        if not (0 <= r.low and r.high <= 1):
            raise bad_value("mu_kinetic_ratio", "0 <= low <= high <= 1 (µk is at most µs)", (r.low, r.high))

    def with_(self, **kw) -> "Unknowns":
        """With some ranges replaced (a number fixes the unknown at it)."""
        return replace(self, **{k: v if isinstance(v, Range) else fixed(v) for k, v in kw.items()})

    def as_dict(self) -> dict:
        return {name: getattr(self, name).as_dict() for name in NAMES}


#: The unknowns, in the order every sample draws them.
NAMES: tuple[str, ...] = tuple(f.name for f in fields(Unknowns))


def _range_of(key: str, value) -> Range:
    """A TOML value: a number (fixed), ``[low, high]`` or ``{low, high, scale}``."""
    if isinstance(value, bool):
        raise bad_value(key, "a number, [low, high] or {low, high, scale}", value, DesignFileError)
    if isinstance(value, (int, float)):
        return fixed(value)
    if isinstance(value, list):
        if len(value) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise bad_value(key, "[low, high], two numbers", value, DesignFileError)
        return Range(float(value[0]), float(value[1]))
    if isinstance(value, dict):
        extra = sorted(set(value) - {"low", "high", "scale"})
        if extra:
            raise bad_value(key, "a table of low, high and scale only", extra, DesignFileError)
        if "low" not in value or "high" not in value:
            raise bad_value(key, "a table with low and high", value, DesignFileError)
        for k in ("low", "high"):
            if isinstance(value[k], bool) or not isinstance(value[k], (int, float)):
                raise bad_value(f"{key}.{k}", "a number", value[k], DesignFileError)
        return Range(float(value["low"]), float(value["high"]), value.get("scale", "linear"))
    raise bad_value(key, "a number, [low, high] or {low, high, scale}", value, DesignFileError)


def read_unknowns(path: str | Path, base: Unknowns = Unknowns()) -> Unknowns:
    """The :class:`Unknowns` of a TOML file (``examples/friction_unknowns.toml``): keys of
    :data:`NAMES`, each a number (fixed), ``[low, high]`` (uniform) or ``{low = …, high = …,
    scale = "log"}``; keys not given keep ``base``'s ranges; any other key is refused by name."""
    p = Path(path)
    if not p.is_file():
        raise DesignFileError(f"unknowns file {str(p)!r} does not exist")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{p}: not TOML: {exc}") from None
    unknown = sorted(set(doc) - set(NAMES))
    if unknown:
        raise bad_value(f"{p}: key {unknown[0]!r}", f"one of {', '.join(NAMES)}", doc[unknown[0]], DesignFileError)
    ranges = {k: _range_of(f"{p}: {k}", v) for k, v in doc.items()}
    try:
        return replace(base, **ranges)
    except DesignFileError:
        raise
    except Exception as exc:  # a range's own check: name the file
        raise DesignFileError(f"{p}: {exc}") from None


@dataclass(frozen=True)
class Samples:
    """``values[i, k]``: unknown ``NAMES[k]`` of sample ``i`` (µk as its fraction of µs)."""

    seed: int
    values: np.ndarray

    def __len__(self) -> int:
        return len(self.values)

    def column(self, name: str) -> np.ndarray:
        return self.values[:, NAMES.index(name)]

    def params(self, i: int) -> dict[str, float]:
        """Sample ``i``'s parameters, with ``mu_kinetic = mu_kinetic_ratio × mu``."""
        v = dict(zip(NAMES, (float(x) for x in self.values[i])))
        v["mu_kinetic"] = v["mu_kinetic_ratio"] * v["mu"]
        return v


def sample_seeds(seed: int, n: int) -> list[np.random.SeedSequence]:
    """The seed sequence of every sample: sample ``i``'s depends on ``(seed, i)`` only."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise bad_value("seed", "an integer >= 0", seed)
    require_counts(n=n)
    return np.random.SeedSequence(int(seed)).spawn(int(n))


def sample(unknowns: Unknowns, n: int, seed: int = 0) -> Samples:
    """``n`` parameter sets drawn from ``unknowns``, reproducibly (module docstring).

    >>> a, b = sample(Unknowns(), 3, seed=1), sample(Unknowns(), 5, seed=1)
    >>> bool(np.array_equal(a.values, b.values[:3]))
    True
    """
    ranges = [getattr(unknowns, name) for name in NAMES]
    rows = []
    for ss in sample_seeds(seed, n):
        u = np.random.default_rng(ss).random(len(NAMES))
        rows.append([r.at(float(x)) for r, x in zip(ranges, u)])
    return Samples(int(seed), np.array(rows, float).reshape(int(n), len(NAMES)))


def effective(unknowns: Unknowns, base: StripSetup) -> tuple[str, ...]:
    """The unknowns that vary and reach the strip of ``base`` (the plateau only with a crushable
    foam, the modulus not with a CSV curve, the opening not when ``base.theta`` is given)."""
    out = []
    for name in NAMES:
        if getattr(unknowns, name).fixed:
            continue
        if name == "foam_plateau" and base.drag.foam != "crushable":
            continue
        if name == "foam_modulus" and base.drag.foam not in P.FOAM_LAWS:
            continue
        if name == "open_mm" and base.theta is not None:
            continue
        out.append(name)
    return tuple(out)


def setup_of(base: StripSetup, params: dict[str, float]) -> StripSetup:
    """``base`` with one sample's parameters put in."""
    drag = base.drag.with_(mu=params["mu"], mu_kinetic=params["mu_kinetic"], foam_modulus=params["foam_modulus"],
                           foam_thickness=params["foam_thickness"], open_mm=params["open_mm"],
                           **({"foam_plateau": params["foam_plateau"]} if base.drag.foam == "crushable" else {}))
    return base.with_(drag=drag, indentation_mm=params["indentation_mm"])


def _run_sample(designs: tuple[Design, ...], setup: StripSetup, preset: Preset, batch: int):
    from kiriskin.friction.strip import predict_strip

    return predict_strip(designs, setup, preset=preset, batch=batch)


#: Per-sample arrays of :class:`EnsembleResult`, from the :class:`~kiriskin.friction.strip.StripResult` of each sample.
ARRAYS = ("theta", "up_N", "down_N", "normal_up_N", "anisotropy", "steady")


@dataclass(frozen=True)
class DesignStats:
    """The distribution of one design over the ensemble's valid samples (steady, finite).

    ``below``/``even``/``above``: shares of the valid samples with anisotropy below ``1 − EVEN_TOL``,
    within ``EVEN_TOL`` of 1 and above ``1 + EVEN_TOL``; they sum to 1 (NaN without valid samples).
    ``p_below`` is ``below``: the probability that the skin drags more easily down than up is
    ill-posed for a design at 1 (its own mirror image), which reports ``even = 1``."""

    design: str
    samples: int
    valid: int
    unsteady: int
    failed: int
    mean: float
    median: float
    low: float
    high: float
    below: float
    even: float
    above: float
    up_mean_N: float
    up_low_N: float
    up_high_N: float
    down_mean_N: float
    down_low_N: float
    down_high_N: float

    @property
    def steady_fraction(self) -> float:
        return self.valid / self.samples

    def as_dict(self) -> dict:
        f = lambda v: None if not math.isfinite(v) else float(v)  # noqa: E731
        return {"design": self.design, "samples": self.samples, "valid": self.valid, "unsteady": self.unsteady,
                "failed": self.failed, "steady_fraction": self.steady_fraction,
                "anisotropy": {"mean": f(self.mean), "median": f(self.median), "low": f(self.low),
                               "high": f(self.high), "interval": list(INTERVAL)},
                "p_below_1": f(self.below), "p_even": f(self.even), "p_above_1": f(self.above),
                "up_N": {"mean": f(self.up_mean_N), "low": f(self.up_low_N), "high": f(self.up_high_N)},
                "down_N": {"mean": f(self.down_mean_N), "low": f(self.down_low_N), "high": f(self.down_high_N)}}


def _interval(x: np.ndarray) -> tuple[float, float, float]:
    if not len(x):
        return (math.nan,) * 3
    lo, hi = np.percentile(x, INTERVAL)
    return float(np.mean(x)), float(lo), float(hi)


@dataclass(frozen=True)
class EnsembleResult:
    """Per sample and design (arrays ``(n_samples, n_designs)``): ``theta``, ``up_N``, ``down_N``,
    ``normal_up_N``, ``anisotropy``, ``steady``; the samples drawn, the unknowns, the base setup
    and the mirror-law warnings (prefixed by their sample)."""

    designs: tuple[Design, ...]
    unknowns: Unknowns
    base: StripSetup
    samples: Samples
    theta: np.ndarray
    up_N: np.ndarray
    down_N: np.ndarray
    normal_up_N: np.ndarray
    anisotropy: np.ndarray
    steady: np.ndarray
    warnings: tuple[str, ...] = ()

    @property
    def valid(self) -> np.ndarray:
        """Samples that count (n_samples, n_designs): steady and with a finite anisotropy."""
        return self.steady & np.isfinite(self.anisotropy)

    def stats(self) -> tuple[DesignStats, ...]:
        """The distribution of every design (:class:`DesignStats`)."""
        out = []
        for j, d in enumerate(self.designs):
            ok = self.valid[:, j]
            a = self.anisotropy[ok, j]
            n_ok = int(ok.sum())
            failed = int((~np.isfinite(self.anisotropy[:, j])).sum())
            mean, lo, hi = _interval(a)
            share = (lambda m: float(m.sum()) / n_ok) if n_ok else (lambda m: math.nan)
            out.append(DesignStats(
                design=d.label(), samples=len(self.samples), valid=n_ok, unsteady=len(self.samples) - n_ok - failed,
                failed=failed, mean=mean, median=float(np.median(a)) if n_ok else math.nan, low=lo, high=hi,
                below=share(a < 1 - EVEN_TOL), even=share(np.abs(a - 1) <= EVEN_TOL), above=share(a > 1 + EVEN_TOL),
                **dict(zip(("up_mean_N", "up_low_N", "up_high_N"), _interval(self.up_N[ok, j]))),
                **dict(zip(("down_mean_N", "down_low_N", "down_high_N"), _interval(self.down_N[ok, j])))))
        return tuple(out)

    def spec_dict(self) -> dict:
        """What was run: the number of samples, the seed, the unknowns and which of them varied."""
        return {"samples": len(self.samples), "seed": self.samples.seed, "unknowns": self.unknowns.as_dict(),
                "varied": list(effective(self.unknowns, self.base)), "foam": self.base.drag.foam}

    def to_dicts(self) -> list[dict]:
        """One JSON-ready mapping per design: the ensemble's spec and the design's distribution."""
        spec = self.spec_dict()
        return [dict(s.as_dict(), ensemble=spec) for s in self.stats()]

    def rows(self):
        """One mapping per sample and design (the CSV's rows)."""
        for i in range(len(self.samples)):
            p = self.samples.params(i)
            for j, d in enumerate(self.designs):
                yield {"sample": i, "design": d.label(), **{k: p[k] for k in CSV_PARAMS},
                       "theta": self.theta[i, j], "up_N": self.up_N[i, j], "down_N": self.down_N[i, j],
                       "normal_N": self.normal_up_N[i, j], "anisotropy": self.anisotropy[i, j],
                       "steady": bool(self.steady[i, j])}


#: Parameter columns of the CSV (µk itself, not its ratio; the plateau is only used with a crushable foam).
CSV_PARAMS = ("mu", "mu_kinetic", "foam_modulus", "foam_thickness", "foam_plateau", "indentation_mm", "open_mm")
CSV_COLUMNS = ("sample", "design") + CSV_PARAMS + ("theta", "up_N", "down_N", "normal_N", "anisotropy", "steady")


def write_csv(result: EnsembleResult, path: str | Path) -> Path:
    """One row per sample and design (:data:`CSV_COLUMNS`; a failed sample's forces empty), atomically."""
    from kiriskin.fileio import atomic_open

    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return int(v)
        if isinstance(v, (float, np.floating)):
            return repr(float(v)) if math.isfinite(v) else ""
        return v

    with atomic_open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for row in result.rows():
            w.writerow([cell(row[k]) for k in CSV_COLUMNS])
    return Path(path)


def table(result: EnsembleResult) -> str:
    """The distributions as text (what ``kiriskin friction --strip --ensemble`` prints): per design the
    mean and median anisotropy, its 95 % interval, the shares below 1 and within :data:`EVEN_TOL` of 1,
    and the samples that count (steady, finite) of all."""
    spec = result.spec_dict()
    varied = ", ".join(spec["varied"]) or "none"
    fixed_ = ", ".join(f"{k} {getattr(result.unknowns, k).low:g}" for k in NAMES if getattr(result.unknowns, k).fixed)
    lines = [f"periodic strip, {spec['samples']} samples (seed {spec['seed']}), {spec['foam']} foam; sampled: {varied}"
             + (f"; fixed: {fixed_}" if fixed_ else ""),
             f"{'design':<12} {'mean':>7} {'median':>7} {'95 % interval':>17} {'P(<1)':>6} {'P(=1)':>6} {'steady':>7}"]
    for s in result.stats():
        if not s.valid:
            lines.append(f"{s.design:<12} {'-':>7} {'-':>7} {'-':>17} {'-':>6} {'-':>6} {s.valid:>3}/{s.samples:<3}")
            continue
        lines.append(f"{s.design:<12} {s.mean:>7.4f} {s.median:>7.4f} {f'[{s.low:.4f}, {s.high:.4f}]':>17} "
                     f"{s.below:>6.2f} {s.even:>6.2f} {s.valid:>3}/{s.samples:<3}")
    lines.append(f"P(=1): anisotropy within {EVEN_TOL:g} of 1 (counted neither below nor above); steady: samples that "
                 "count (steady sliding, a prediction) of all")
    return "\n".join(lines)


def predict_ensemble(designs: Sequence[Design], unknowns: Unknowns = Unknowns(), n: int = 32, seed: int = 0, *,
                     base: StripSetup = StripSetup(), preset: Preset = P.SKIN_PRESET, batch: int = STRIP_BATCH,
                     workers: int = 1, scheduler=None,
                     progress: Callable[[int], None] | None = None) -> EnsembleResult:
    """Run the strip of every design for each of ``n`` samples of ``unknowns`` (seed ``seed``).

    ``base`` holds what is not sampled (the foam's law, ``theta``, ``n_axial``, …); each sample is
    one :func:`~kiriskin.friction.strip.predict_strip` call over all ``designs``, run on the maps'
    executor (``workers`` threads; a Dask ``scheduler``: an address or a client; or ``"local"``: a
    Dask ``LocalCluster`` of ``workers`` processes started for the ensemble). ``progress``
    is called with the number of samples done after each one.
    """
    from kiriskin.maps.store import run_indexed

    designs = tuple(designs)
    if not designs:
        raise bad_value("designs", "at least one design", designs)
    require_counts(workers=workers)
    if base.theta is not None and not unknowns.open_mm.fixed:
        raise bad_value("open_mm", "fixed (low == high) when the strip's theta is given",
                        (unknowns.open_mm.low, unknowns.open_mm.high))
    samples = sample(unknowns, n, seed)
    setups = [setup_of(base, samples.params(i)) for i in range(len(samples))]  # every sample checked before any run

    per = run_indexed(lambda i: _run_sample(designs, setups[i], preset, batch), len(samples), scheduler=scheduler,
                      workers=int(workers), on_result=None if progress is None else (lambda i, r, done: progress(done)))
    arrays = {k: np.array([getattr(r, k) for r in per]) for k in ARRAYS}
    warnings = tuple(f"sample {i}: {w}" for i, r in enumerate(per) for w in r.warnings)
    return EnsembleResult(designs, unknowns, base, samples, warnings=warnings, **arrays)


def plot_ensemble(result: EnsembleResult, path: str | Path) -> Path:
    """Per design, the valid samples' anisotropies (points and a violin), their 95 % interval (bar)
    and median (tick), and the line anisotropy = 1."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    stats = result.stats()
    m = len(result.designs)
    fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * m + 2.0), 4.0))
    rng = np.random.default_rng(0)  # jitter of the points only
    for j, s in enumerate(stats):
        a = result.anisotropy[result.valid[:, j], j]
        if len(a) >= 3 and np.ptp(a) > EVEN_TOL:  # a kernel density needs a spread
            v = ax.violinplot([a], positions=[j], widths=0.7, showextrema=False)
            for body in v["bodies"]:
                body.set_facecolor("C0")
                body.set_alpha(0.25)
        if len(a):
            ax.plot(j + rng.uniform(-0.12, 0.12, len(a)), a, ".", color="0.3", ms=3)
            ax.vlines(j, s.low, s.high, color="C3", lw=3, label="95 % interval" if j == 0 else None)
            ax.plot([j - 0.2, j + 0.2], [s.median] * 2, color="C3", lw=1.5, label="median" if j == 0 else None)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="anisotropy = 1")
    ax.set_xticks(range(m), [s.design for s in stats], rotation=45 if m > 6 else 0)
    ax.set_ylabel("anisotropy |down| / |up|")
    ax.set_title(f"periodic strip, {len(result.samples)} samples, seed {result.samples.seed}", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    from kiriskin.figures import save_figure

    try:
        save_figure(fig, path, dpi=150)
    finally:
        plt.close(fig)
    return Path(path)
