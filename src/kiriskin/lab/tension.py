"""Tension tests of tubes: trials resampled on a common displacement grid, mean ± SD.

Method (``docs/lab.md``):

1. Each trial's **loading branch** is used: the samples up to the first maximum of the
   displacement. Samples after it (unloading) are counted and reported, not used.
2. Samples at the same displacement are averaged; the branch is sorted by displacement
   and linearly interpolated (``numpy.interp``) onto the grid.
3. The grid spans only the displacement range **common to all trials** (no trial is
   extrapolated), at a fixed step (default 0.5 mm) on round multiples of the step.
4. At each grid point: mean and sample SD (n − 1) over the trials.
5. With a gauge length ``L0`` the axial strain is ``ε = u / L0``.

A model curve (the simulator's, when available) is compared on the same grid; outside
its range it is NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from kiriskin.errors import AnalysisError
from kiriskin.lab.readers import Trace, TrialSet, read_trace
from kiriskin.lab.stats import mean_sd

#: Default grid step (m).
DEFAULT_STEP = 0.5e-3


def loading_branch(displacement, force) -> tuple[np.ndarray, np.ndarray, int]:
    """Samples up to the first maximum of the displacement, and the number after it."""
    x = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    k = int(np.argmax(x))
    return x[: k + 1], f[: k + 1], int(x.size - k - 1)


def resample(displacement, force, grid) -> np.ndarray:
    """Force of one loading branch linearly interpolated at ``grid``.

    Samples with equal displacement are averaged first, so the abscissae strictly
    increase (``numpy.interp`` needs it); grid points outside the branch are NaN.

    >>> resample([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 3.0, 4.0], [0.5, 1.0, 1.5, 3.0]).tolist()
    [1.0, 2.0, 3.0, nan]
    """
    x = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    g = np.asarray(grid, dtype=float)
    xs, inv = np.unique(x, return_inverse=True)
    fs = np.bincount(inv.reshape(-1), weights=f) / np.bincount(inv.reshape(-1))
    out = np.interp(g, xs, fs)
    return np.where((g < xs[0]) | (g > xs[-1]), np.nan, out)


def common_grid(branches: Sequence[np.ndarray], step: float = DEFAULT_STEP) -> np.ndarray:
    """Grid on multiples of ``step`` inside the displacement range every branch covers."""
    if not step > 0:
        raise AnalysisError(f"grid step must satisfy step > 0, got {step!r}")
    lo = max(float(np.min(b)) for b in branches)
    hi = min(float(np.max(b)) for b in branches)
    i0 = math.ceil(lo / step - 1e-9)
    i1 = math.floor(hi / step + 1e-9)
    if i1 - i0 < 1:
        raise AnalysisError(
            f"the trials share the displacement range [{lo * 1e3:.4g}, {hi * 1e3:.4g}] mm, which holds fewer "
            f"than two grid points at step {step * 1e3:.4g} mm; use a smaller step"
        )
    from kiriskin import limits

    limits.check("samples", i1 - i0 + 1, f"the displacement grid at step {step * 1e3:.4g} mm: the number of points")
    return np.arange(i0, i1 + 1) * step


@dataclass(frozen=True, kw_only=True)
class TensionResult:
    """Reduced tension trials of one trial set (SI units).

    ``forces[i, j]`` is trial ``i`` at ``grid[j]``; ``mean``, ``sd`` (n − 1) over trials.
    """

    name: str
    grid: np.ndarray
    forces: np.ndarray
    mean: np.ndarray
    sd: np.ndarray
    sources: tuple[Path, ...]
    used_samples: tuple[int, ...]
    after_peak: tuple[int, ...]
    gauge_length: float | None = None
    synthetic: bool = False
    traces: tuple[Trace, ...] = field(default=(), repr=False, compare=False)

    @property
    def n(self) -> int:
        return int(self.forces.shape[0])

    @property
    def strain(self) -> np.ndarray | None:
        """Axial strain ``u / L0`` at the grid points, if a gauge length was given."""
        return None if self.gauge_length is None else self.grid / self.gauge_length

    def to_dict(self) -> dict:
        """The documented machine-readable summary (``kiriskin lab tension --json``)."""
        clean = lambda a: [None if not np.isfinite(v) else float(v) for v in a]  # noqa: E731
        d = {
            "name": self.name,
            "trials": self.n,
            "files": [str(p) for p in self.sources],
            "synthetic": self.synthetic,
            "displacement_m": clean(self.grid),
            "force_mean_N": clean(self.mean),
            "force_sd_N": clean(self.sd),
        }
        if self.gauge_length is not None:
            d["gauge_length_m"] = self.gauge_length
            d["strain"] = clean(self.strain)
        return d


def reduce_tension(trials: TrialSet | Sequence[Trace], *, step: float = DEFAULT_STEP,
                   gauge_length: float | None = None, name: str | None = None) -> TensionResult:
    """Resample the loading branches of the trials on a common grid; mean and SD (n − 1).

    >>> import numpy as np
    >>> from pathlib import Path
    >>> x = np.linspace(0, 0.01, 101)
    >>> tr = [Trace(Path(f"t{i}.csv"), "plain", x, (1 + 0.1 * i) * x * 100, None, {}) for i in range(3)]
    >>> r = reduce_tension(tr, step=0.005)
    >>> r.grid.tolist(), np.round(r.mean, 6).tolist(), np.round(r.sd, 6).tolist()
    ([0.0, 0.005, 0.01], [0.0, 0.55, 1.1], [0.0, 0.05, 0.1])
    """
    traces = tuple(trials.traces) if isinstance(trials, TrialSet) else tuple(trials)
    if not traces:
        raise AnalysisError("reduce_tension needs at least one trial, got none")
    if gauge_length is not None and not gauge_length > 0:
        raise AnalysisError(f"gauge_length must satisfy gauge_length > 0, got {gauge_length!r}")
    branches = [loading_branch(t.displacement, t.force) for t in traces]
    grid = common_grid([b[0] for b in branches], step)
    forces = np.stack([resample(x, f, grid) for x, f, _ in branches])
    mean, sd, _ = mean_sd(forces, axis=0)
    if name is None:
        name = trials.name if isinstance(trials, TrialSet) else traces[0].source.parent.name
    return TensionResult(
        name=name, grid=grid, forces=forces, mean=mean, sd=sd,
        sources=tuple(t.source for t in traces), used_samples=tuple(int(b[0].size) for b in branches),
        after_peak=tuple(b[2] for b in branches), gauge_length=gauge_length,
        synthetic=any(t.synthetic for t in traces), traces=traces,
    )


def read_model_curve(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A model force–displacement curve from CSV (e.g. columns ``displacement_mm, force_N``), SI."""
    t = read_trace(path)
    return np.array(t.displacement), np.array(t.force)


def model_on_grid(grid, displacement, force) -> np.ndarray:
    """A model curve at the grid points; NaN outside the model's displacement range."""
    x = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    if x.shape != f.shape or x.ndim != 1 or x.size < 2:
        raise AnalysisError(f"a model curve needs two 1-D arrays of equal length >= 2, got {x.shape} and {f.shape}")
    order = np.argsort(x, kind="stable")
    return resample(x[order], f[order], grid)
