"""The one record of what a run of a specimen measured, whichever backend ran it.

:class:`Observations` holds one value per converged increment (``h`` (n, 4), ``tip_heights``
(n, nh), ``fold_angles`` (n, nf)): the bar-and-hinge simulator (:mod:`kiriskin.sim`) and the
CalculiX shell model (:mod:`kiriskin.fe`) both return it, so a comparison is two runs and one
table. :func:`rigid_fit` and :func:`rotation_about` are the one panel fit both use (:func:`panel_fit`
for one panel of any number of nodes);
:func:`table`, :func:`write_csv` and :class:`CsvStream` the one CSV writer, :func:`to_dataset` the one
NetCDF layout.

CSV columns (stable interface). Every column name carries its unit (``_N``, ``_MPa``,
``_rad``, ``_mm``, ``_Nmm``; strains and normalised heights are dimensionless: ``eps_*``,
``h*_over_L``), and the file has no comment lines, so ``pandas.read_csv`` reads it with
default options.

* cell / sheet: ``step, force_N, stress_MPa, eps_x, eps_y, theta_rad, h1_over_L .. h4_over_L``;
  ``stress_MPa`` is ``force / (2 Lx t)``, ``theta_rad`` the mean measured panel rotation,
  ``h<i>_over_L`` the mean tip height of hinge type ``i`` over ``L`` (types 1, 3 over ``Ly``,
  2, 4 over ``Lx``). The shell model's rows add ``distortion_mm`` and ``displacement_mm`` (the
  measured displacement, for every layout).
* tube (bar-and-hinge): ``step, displacement_mm, force_N, radial_mid_mm`` then ``theta_rad``,
  ``distortion_mm`` (median over the panels of their distance from a rigid motion).
* the bar-and-hinge rows go on with the energy by element kind (``E_<kind>_Nmm``), then, for cells and
  sheets, ``displacement_mm`` (the measured displacement: a cell's ``εx · 2Lx`` from its seeded
  reference), and end with ``negative_eigenvalues`` where the run counted them (each state's stability,
  :mod:`kiriskin.sim.stability`).

>>> import numpy as np
>>> o = Observations.of(np.arange(2), force=np.array([0.0, 1.5]), backend="calculix")
>>> table(o, "cell")[0][-2:], bool(np.isnan(o.radial_mid).all())
(['distortion_mm', 'displacement_mm'], True)
"""

from __future__ import annotations

import csv
import logging
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Literal

import numpy as np

from kiriskin.fileio import atomic_open

log = logging.getLogger(__name__)

Backend = Literal["bar-and-hinge", "calculix"]

CELL_COLUMNS = ("step", "force_N", "stress_MPa", "eps_x", "eps_y", "theta_rad",
                "h1_over_L", "h2_over_L", "h3_over_L", "h4_over_L")
TUBE_COLUMNS = ("step", "displacement_mm", "force_N", "radial_mid_mm")
#: Nominal stress (as a fraction of E) above which a cell or sheet is stretched far past folding
#: (:meth:`Observations.plausibility`; 2 % of PETG's 2.2 GPa is 44 MPa, near its ~50 MPa yield).
PLAUSIBLE_STRESS_FRACTION: float = 0.02
#: The per-increment fields every backend measures (the rest are backend-specific, nan or empty).
COMMON_FIELDS = ("step", "displacement", "force", "stress", "eps_x", "eps_y", "theta", "theta_spread", "h",
                 "distortion", "radial_mid")


@dataclass(frozen=True)
class Observations:
    """Per-increment observables of a run (arrays of length n).

    ``lam``: the path parameter of the backend (the solver's load factor λ; ccx's step time);
    ``displacement`` (mm: a cell's ``εx · 2Lx``, a tube's or sheet's pulled end); ``force`` (N);
    ``stress`` (MPa, ``force / (2 Lx t)``); ``eps_x``, ``eps_y``; ``theta`` the mean panel
    rotation and ``theta_spread`` its max − min; ``h`` (n, 4) the mean tip height of each hinge
    type over ``L``; ``distortion`` (mm) the median over the panels of their distance from a rigid
    motion; ``radial_mid`` (mm) a tube's mid-section radial displacement (nan otherwise);
    ``tip_heights`` (n, nh) mm; ``fold_angles`` (n, nf) rad; ``energy`` the strain energy by
    element kind (N·mm); ``force_left`` the reaction at the held grip (nan where not measured);
    ``jumps`` the increments reached by a jump past a limit point; ``negative`` the number of
    negative eigenvalues of each state's tangent (0: stable; -1: unknown; ``None`` where the
    backend does not count them, :mod:`kiriskin.sim.stability`); ``backend`` who measured it.
    """

    step: np.ndarray
    lam: np.ndarray
    displacement: np.ndarray
    force: np.ndarray
    stress: np.ndarray
    eps_x: np.ndarray
    eps_y: np.ndarray
    theta: np.ndarray
    theta_spread: np.ndarray
    h: np.ndarray
    distortion: np.ndarray
    radial_mid: np.ndarray
    tip_heights: np.ndarray
    fold_angles: np.ndarray
    energy: dict = field(default_factory=dict)
    force_left: np.ndarray | None = None
    jumps: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    backend: Backend = "bar-and-hinge"
    negative: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.force_left is None:
            object.__setattr__(self, "force_left", np.full(len(self.step), np.nan))

    @classmethod
    def of(cls, step, *, backend: Backend = "bar-and-hinge", **values) -> "Observations":
        """A record of ``len(step)`` increments; fields not given are nan (``h``: (n, 4); tip
        heights and fold angles: (n, 0))."""
        step = np.asarray(step)
        n = len(step)
        nan = np.full(n, np.nan)
        base = dict(lam=nan, displacement=nan, force=nan, stress=nan, eps_x=nan, eps_y=nan, theta=nan,
                    theta_spread=nan, h=np.full((n, 4), np.nan), distortion=nan, radial_mid=nan,
                    tip_heights=np.zeros((n, 0)), fold_angles=np.zeros((n, 0)))
        base.update(values)
        return cls(step=step, backend=backend, **base)

    @property
    def n(self) -> int:
        return len(self.step)

    @property
    def total_energy(self) -> np.ndarray:
        """The strain energy summed over the element kinds (N·mm), (n,)."""
        if not self.energy:
            return np.full(self.n, np.nan)
        return np.sum([np.asarray(v, float) for v in self.energy.values()], axis=0)

    def with_(self, **changes) -> "Observations":
        return replace(self, **changes)

    def plausibility(self, specimen) -> list[str]:
        """Warnings for results outside what the model can say about ``specimen`` (the
        :class:`~kiriskin.specimen.Specimen` that was run): a tube's mean axial substrate stress
        above the material's yield, a cell's or sheet's nominal stress above
        :data:`PLAUSIBLE_STRESS_FRACTION` of ``E`` (stretched far past folding, where linear-elastic
        bars without yield or fracture do not describe it), a design without a global mechanism."""
        out = []
        mat = specimen.material
        if specimen.layout.kind == "tube" and self.force.size:
            sigma = float(np.nanmax(np.abs(self.force))) / specimen.substrate_section
            if sigma > mat.yield_stress:
                out.append(f"mean axial substrate stress reaches {sigma:.4g} MPa, above PETG's yield "
                           f"({mat.yield_stress:g} MPa): a real tube would not survive it")
        if specimen.layout.kind != "tube":
            peak = float(np.nanmax(np.abs(self.stress))) if self.stress.size else 0.0
            limit = PLAUSIBLE_STRESS_FRACTION * mat.E
            if peak > limit:
                out.append(f"nominal stress reaches {peak:.4g} MPa, above {PLAUSIBLE_STRESS_FRACTION:.0%} of "
                           f"E = {mat.E:g} MPa ({limit:.3g} MPa): the sheet is stretched far past folding, where "
                           "linear-elastic bars without yield or fracture do not describe it")
        if not specimen.design.has_global_mechanism:
            out.append("the design has no global mechanism: it deforms by stretching and bending, not by folding")
        return out

    def last(self) -> dict:
        """The final increment's common fields as plain floats (``h``: a list)."""
        out = {}
        for k in COMMON_FIELDS:
            v = getattr(self, k)
            out[k] = [float(x) for x in v[-1]] if k == "h" else float(v[-1]) if self.n else float("nan")
        return out


def field_names() -> tuple[str, ...]:
    """The names of the record's fields (for comparisons field by field)."""
    return tuple(f.name for f in fields(Observations))


# ------------------------------------------------------------------------ panel fit
def rigid_fit(ref: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Best rigid motion of point sets ``ref`` onto ``cur`` (..., k, 3) (Kabsch, reflections excluded).

    Returns the centred ``A``, ``B`` (..., k, 3), the rotations ``R`` (..., 3, 3) with
    ``B ≈ A Rᵀ`` and the rms misfit (...,) of the points from the fitted motion (mm).

    >>> A = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0.0]])
    >>> c, s = np.cos(0.3), np.sin(0.3)
    >>> R0 = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    >>> _, _, R, mis = rigid_fit(A, A @ R0.T + 5.0)
    >>> bool(np.allclose(R, R0)), float(mis) < 1e-12
    (True, True)
    """
    A = ref - ref.mean(axis=-2, keepdims=True)
    B = cur - cur.mean(axis=-2, keepdims=True)
    H = np.einsum("...ki,...kj->...ij", A, B)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("...ij,...jk->...ik", U, Vt)))
    D = np.zeros_like(H)
    D[..., 0, 0] = D[..., 1, 1] = 1.0
    D[..., 2, 2] = d
    R = np.einsum("...ji,...jk,...kl->...il", Vt, D, np.swapaxes(U, -1, -2))  # R = V D Uᵀ
    mis = np.sqrt(np.mean(np.sum((B - np.einsum("...ij,...kj->...ki", R, A)) ** 2, axis=-1), axis=-1))
    return A, B, R, mis


def rotation_about(R: np.ndarray, direction: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Signed angle (rad) by which ``R`` (..., 3, 3) turns the unit ``direction`` (..., 3), measured
    about ``normal`` (..., 3): a panel's in-plane rotation from its fitted motion."""
    Rt = np.einsum("...ij,...j->...i", R, direction)
    return np.arctan2(np.sum(normal * np.cross(direction, Rt), axis=-1), np.sum(direction * Rt, axis=-1))


def panel_fit(ref: np.ndarray, cur: np.ndarray, normal: np.ndarray) -> tuple[float, float]:
    """Signed rotation about ``normal`` of the best rigid fit of one panel's nodes ``ref`` onto ``cur``
    (k, 3) — of its node farthest from the centroid — and the rms misfit (mm)."""
    A, _, R, mis = rigid_fit(ref, cur)
    t1 = A[np.argmax(np.linalg.norm(A, axis=1))]
    return float(rotation_about(R, t1 / np.linalg.norm(t1), normal)), float(mis)


# ------------------------------------------------------------------------ CSV
def table(obs: Observations, layout: str) -> tuple[list[str], np.ndarray]:
    """Column names and rows (n, k) of the observations of a run of a ``layout``."""
    o = obs
    if o.backend == "calculix":  # the measured displacement last (kiriskin calibrate reads it as a test's)
        cols = list(CELL_COLUMNS) + ["distortion_mm", "displacement_mm"]
        data = [o.step, o.force, o.stress, o.eps_x, o.eps_y, o.theta] + [o.h[:, i] for i in range(4)] + \
            [o.distortion, o.displacement]
        return cols, np.column_stack(data)
    if layout == "tube":
        cols = list(TUBE_COLUMNS) + ["theta_rad", "distortion_mm"]
        data = [o.step, o.displacement, o.force, o.radial_mid, o.theta, o.distortion]
    else:
        cols = list(CELL_COLUMNS)
        data = [o.step, o.force, o.stress, o.eps_x, o.eps_y, o.theta] + [o.h[:, i] for i in range(4)]
    names = sorted(o.energy)
    cols += [f"E_{k}_Nmm" for k in names]
    data += [o.energy[k] for k in names]
    if layout != "tube":  # a cell's or sheet's measured displacement (εx · 2Lx from the reference; the grip's)
        cols.append("displacement_mm")
        data.append(o.displacement)
    if o.negative is not None and len(o.negative) == len(o.step):
        cols.append("negative_eigenvalues")
        data.append(o.negative)
    return cols, np.column_stack(data)


def to_dataset(obs: Observations, layout: str, *, hinge_type=None, spring_kind=None, attrs=None):
    """An ``xarray.Dataset`` with every observable per increment (needs the ``maps`` extra): the one
    NetCDF layout of a run.

    CF-minded: every variable has ``units`` and ``long_name``. ``hinge_type`` (nh,) the type (1-4) of
    each hinge of ``tip_heights``; ``spring_kind`` ``(kinds (nf,), names)`` the kind of each rotational
    spring of ``fold_angles``, an ``int8`` flag variable (``flag_values``/``flag_meanings``), not a
    string variable; ``attrs`` the run's global attributes.
    """
    import xarray as xr

    o = obs
    one = "1"
    lam_units = "mm" if layout == "tube" else one

    def v(dims, data, units, long_name, **extra):
        return dims, data, {"units": units, "long_name": long_name, **extra}

    data = {
        "load_factor": v("step", o.lam, lam_units, "load factor lambda (the prescribed end displacement "
                         "of a tube, the macro strain of a cell or sheet)"),
        "force": v("step", o.force, "N", "pulling force"),
        "displacement": v("step", o.displacement, "mm", "end displacement"),
        "stress": v("step", o.stress, "MPa", "nominal stress", definition="force / (2 Lx t)"),
        "eps_x": v("step", o.eps_x, one, "cell strain eps_x"),
        "eps_y": v("step", o.eps_y, one, "cell strain eps_y"),
        "theta": v("step", o.theta, "rad", "mean measured panel rotation"),
        "h": v(("step", "hinge_type"), o.h, one, "mean tip height of a hinge type / L"),
        "tip_height": v(("step", "hinge"), o.tip_heights, "mm", "tip height of each hinge"),
    }
    if hinge_type is not None:
        data["hinge_type_of"] = v("hinge", np.asarray(hinge_type, dtype=np.int8), one, "type (1-4) of each hinge")
    data["fold_angle"] = v(("step", "spring"), o.fold_angles, "rad", "fold angle of each rotational spring")
    if spring_kind is not None:
        kinds, names = spring_kind
        data["spring_kind"] = v("spring", np.asarray(kinds, dtype=np.int8), one, "kind of each rotational spring",
                                flag_values=np.arange(len(names), dtype=np.int8), flag_meanings=" ".join(names))
    data["radial_mid"] = v("step", o.radial_mid, "mm", "mean radial displacement of the tube's mid-section")
    data.update({f"energy_{k}": v("step", e, "N mm", f"elastic energy of the {k} elements")
                 for k, e in o.energy.items()})
    coords = {"step": ("step", o.step, {"units": one, "long_name": "converged increment"}),
              "hinge_type": ("hinge_type", np.arange(1, 5, dtype=np.int8), {"units": one, "long_name": "hinge type"})}
    return xr.Dataset(data, coords=coords, attrs=dict(attrs or {}))


def _format_row(r) -> list[str]:
    return [str(int(r[0]))] + [f"{v:.10g}" for v in r[1:]]


def write_csv(path, obs: Observations, layout: str) -> Path:
    """The CSV of :func:`table`, written atomically."""
    cols, rows = table(obs, layout)
    with atomic_open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow(_format_row(r))
    return Path(path)


def partial_path(path) -> Path:
    """Where :class:`CsvStream` writes while a run is going on: ``NAME.partial.csv``."""
    p = Path(path)
    return p.with_name(p.stem + ".partial" + p.suffix)


class CsvStream:
    """Write the CSV of a run row by row as its increments converge.

    Rows go to :func:`partial_path` (``NAME.partial.csv``), each flushed as it is written, and the
    file is renamed to ``NAME.csv`` when the run ends (:meth:`finish`). An interrupted run
    (Ctrl-C, a kill) leaves the rows computed so far under the ``.partial`` name and nothing
    under the final name; a row is written with a single ``write`` so the partial file holds
    whole rows. The rows equal those of :func:`write_csv` of the finished run.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with CsvStream(d / "r.csv", "cell") as s:
    ...     partial_path(d / "r.csv").exists()
    True
    """

    def __init__(self, path, layout: str):
        self.path = Path(path)
        self.layout = layout
        self.partial = partial_path(self.path)
        self.rows = 0
        self._fh = None
        self._done = False

    def __enter__(self) -> "CsvStream":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.partial, "w", encoding="utf-8", newline="")
        return self

    def write(self, obs: Observations) -> None:
        """Append the rows of one-increment (or more) observations."""
        cols, rows = table(obs, self.layout)
        lines = []
        if self.rows == 0:
            lines.append(",".join(cols))
        lines += [",".join(_format_row(r)) for r in rows]
        self._fh.write("\n".join(lines) + "\n")
        self._fh.flush()
        self.rows += len(rows)

    def finish(self) -> Path:
        """Close and rename the rows to the final name."""
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        os.replace(self.partial, self.path)
        self._done = True
        return self.path

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._done:
            return
        if exc_type is None:
            self.finish()
            return
        self._fh.close()
        if self.rows == 0:
            self.partial.unlink(missing_ok=True)
        else:
            log.warning("run interrupted: %d rows computed so far are in %s", self.rows, self.partial)
