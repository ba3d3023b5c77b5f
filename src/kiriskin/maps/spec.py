"""Study specification: which design parameters a sweep varies, and how.

A :class:`Study` starts from a base :class:`~kiriskin.design.Design` and varies a subset of
its ten normalised parameters (:data:`PARAMS`). Each varied group is one :class:`Axis`;
a *tie* such as ``l1 = l3`` is one axis (one dimension of the result) named after its
first member, and every member takes the axis value. Two kinds of study:

* **grid** (default): every axis is a list of values (``Axis.linspace`` or
  ``Axis.values``); the result has one dimension per axis, in the order given.
* **sampled**: every axis is a range (``Axis.range``) and :class:`Sampling` draws ``n``
  points in the box (``"random"`` uniform or ``"lhs"`` Latin hypercube, seeded); the
  result has one dimension ``sample`` and the parameters as coordinates along it.

Parameters are in the paper's normalised units (``w̄ = w/L``, ``ℓ̄ = ℓ/L``, ``λ`` in
radians), exactly like :class:`~kiriskin.design.Design`.

The same study written as a TOML file (:func:`read_study`, :func:`study_from_toml`)::

    name = "lengths"
    description = "paper study (b)"
    base = "SN"                 # catalogue name, or an inline [base] table (design-file keys)
    derived = { A_sum = "A2 + A4" }

    [[axis]]
    params = "l1 = l3"          # a tie; or a single name "wx"; or a list ["l1", "l3"]
    start = 0.05
    stop = 0.95
    num = 91

    [[axis]]
    params = "l2 = l4"
    values = [0.3, 0.5, 0.7]

A sampled study has ``[sampling] method = "lhs", n = 10000, seed = 1`` and axes with
``low``/``high``.

>>> s = Study("demo", catalogue.get("SN"), (Axis.linspace("l1 = l3", 0.1, 0.5, 5),))
>>> s.dims, s.shape, s.axes[0].params
(('l1',), (5,), ('l1', 'l3'))
>>> s.design_at({"l1": 0.2}).l
(0.2, 0.3, 0.2, 0.3)
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Iterator, Literal, Mapping, Sequence

import numpy as np

from kiriskin import catalogue
from kiriskin.design import Design, Designs, check_parameter
from kiriskin.designio import design_from_mapping
from kiriskin.errors import DesignFileError, KiriskinError, bad_value
from kiriskin.maps.expr import Expression

#: The ten sweepable design parameters (normalised), named like the design keys.
PARAMS: tuple[str, ...] = ("wx", "wy", "l1", "l2", "l3", "l4", "lam1", "lam2", "lam3", "lam4")

#: Coordinate metadata of each parameter (units, description).
PARAM_INFO: dict[str, dict[str, str]] = {
    "wx": {"units": "1", "long_name": "normalised slit opening wx/Lx", "symbol": "w̄x"},
    "wy": {"units": "1", "long_name": "normalised slit opening wy/Ly", "symbol": "w̄y"},
    **{f"l{i}": {"units": "1", "long_name": f"normalised hinge length l{i}/{'Ly' if i % 2 else 'Lx'}",
                 "symbol": f"ℓ̄{i}"} for i in range(1, 5)},
    **{f"lam{i}": {"units": "rad", "long_name": f"hinge half apex angle lambda{i}", "symbol": f"λ{i}"}
       for i in range(1, 5)},
}

SAMPLE_DIM = "sample"
SamplingMethod = Literal["random", "lhs"]


class StudyError(KiriskinError):
    """A study specification is malformed (unknown parameter, bad range, bad file)."""


def _bad(name: str, condition: str, value) -> StudyError:
    return bad_value(name, condition, value, cls=StudyError)  # type: ignore[return-value]


def parse_params(params: str | Sequence[str]) -> tuple[str, ...]:
    """``"l1 = l3"``, ``"l1=l3=l4"``, ``"wx"`` or ``["l1", "l3"]`` → a tuple of names.

    >>> parse_params("lam1 = lam3 = lam4")
    ('lam1', 'lam3', 'lam4')
    """
    if isinstance(params, str):
        names = tuple(p.strip() for p in params.split("="))
    else:
        names = tuple(str(p).strip() for p in params)
    if not names or any(not n for n in names):
        raise _bad("axis params", "a parameter name or a tie such as 'l1 = l3'", params)
    for n in names:
        if n not in PARAMS:
            raise _bad("axis params", f"names from {PARAMS}", n)
    if len(set(names)) != len(names):
        raise _bad("axis params", "each name at most once in a tie", params)
    return names


def _check_value(param: str, v: float, where: str) -> None:
    # the ranges of Design (one table, kiriskin.design.PARAMETER_RANGES), as a StudyError
    check_parameter(param, v, where=where, cls=StudyError)


@dataclass(frozen=True)
class Axis:
    """One swept dimension: a parameter or a tie of parameters, and its values or range.

    Build with :meth:`linspace`, :meth:`values` (grid studies) or :meth:`range`
    (sampled studies). ``name`` (the dimension name) is the first member.
    """

    params: tuple[str, ...]
    kind: Literal["linspace", "values", "range"]
    start: float = math.nan
    stop: float = math.nan
    num: int = 0
    explicit: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", parse_params(self.params))
        where = f"axis {self.label}"
        if self.kind == "linspace":
            if int(self.num) != self.num or self.num < 1:
                raise _bad(f"{where}: num", "an integer >= 1", self.num)
            object.__setattr__(self, "num", int(self.num))
            for v in (self.start, self.stop):
                for p in self.params:
                    _check_value(p, float(v), f"{where}: start/stop")
            object.__setattr__(self, "start", float(self.start))
            object.__setattr__(self, "stop", float(self.stop))
        elif self.kind == "values":
            vals = tuple(float(v) for v in self.explicit)
            if not vals:
                raise _bad(f"{where}: values", "at least one value", self.explicit)
            for v in vals:
                for p in self.params:
                    _check_value(p, v, f"{where}: values")
            object.__setattr__(self, "explicit", vals)
        elif self.kind == "range":
            lo, hi = float(self.start), float(self.stop)
            if not lo < hi:
                raise _bad(f"{where}: low < high", "low < high", (lo, hi))
            for p in self.params:
                _check_value(p, lo, f"{where}: low")
                _check_value(p, hi, f"{where}: high")
            object.__setattr__(self, "start", lo)
            object.__setattr__(self, "stop", hi)
        else:
            raise _bad(f"{where}: kind", "'linspace', 'values' or 'range'", self.kind)

    # constructors ------------------------------------------------------------
    @classmethod
    def linspace(cls, params: str | Sequence[str], start: float, stop: float, num: int) -> "Axis":
        """``num`` evenly spaced values from ``start`` to ``stop`` inclusive."""
        return cls(parse_params(params), "linspace", start=start, stop=stop, num=num)

    @classmethod
    def values(cls, params: str | Sequence[str], values: Sequence[float]) -> "Axis":
        """An explicit list of values."""
        return cls(parse_params(params), "values", explicit=tuple(values))

    @classmethod
    def range(cls, params: str | Sequence[str], low: float, high: float) -> "Axis":
        """A range ``[low, high]`` for a sampled study."""
        return cls(parse_params(params), "range", start=low, stop=high)

    # properties --------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.params[0]

    @property
    def label(self) -> str:
        return " = ".join(self.params)

    @property
    def tied(self) -> bool:
        return len(self.params) > 1

    @property
    def grid(self) -> np.ndarray:
        if self.kind == "linspace":
            return np.linspace(self.start, self.stop, self.num)
        if self.kind == "values":
            return np.array(self.explicit, dtype=float)
        raise StudyError(f"axis {self.label} is a range (sampled study); it has no grid values")

    @property
    def bounds(self) -> tuple[float, float]:
        if self.kind == "range":
            return (self.start, self.stop)
        g = self.grid
        return (float(g.min()), float(g.max()))

    def __len__(self) -> int:
        return len(self.grid)

    def to_dict(self) -> dict:
        d: dict = {"params": self.label}
        if self.kind == "linspace":
            d.update(start=self.start, stop=self.stop, num=self.num)
        elif self.kind == "values":
            d["values"] = list(self.explicit)
        else:
            d.update(low=self.start, high=self.stop)
        return d

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "<study>") -> "Axis":
        if not isinstance(d, Mapping) or "params" not in d:
            raise StudyError(f"{source}: every [[axis]] needs 'params' (e.g. params = \"l1 = l3\"), got {d!r}")
        keys = set(d) - {"params"}
        if keys == {"start", "stop", "num"}:
            return cls.linspace(d["params"], d["start"], d["stop"], d["num"])
        if keys == {"values"}:
            return cls.values(d["params"], d["values"])
        if keys == {"low", "high"}:
            return cls.range(d["params"], d["low"], d["high"])
        raise StudyError(f"{source}: axis {d.get('params')!r} must have exactly one of "
                         f"(start, stop, num), (values) or (low, high); got keys {sorted(keys)}")


@dataclass(frozen=True)
class Sampling:
    """Random or Latin-hypercube sampling of the axis ranges (``n`` points, seeded)."""

    method: SamplingMethod = "lhs"
    n: int = 1000
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in ("random", "lhs"):
            raise _bad("sampling.method", "'random' or 'lhs'", self.method)
        if int(self.n) != self.n or self.n < 1:
            raise _bad("sampling.n", "an integer >= 1", self.n)
        if int(self.seed) != self.seed:
            raise _bad("sampling.seed", "an integer", self.seed)
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "seed", int(self.seed))

    def unit_samples(self, d: int) -> np.ndarray:
        """``(n, d)`` samples in the unit cube."""
        if self.method == "lhs":
            from scipy.stats import qmc

            return qmc.LatinHypercube(d=d, seed=np.random.default_rng(self.seed)).random(self.n)
        return np.random.default_rng(self.seed).random((self.n, d))


_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Study:
    """A parameter sweep: base design, swept axes, optional sampling and derived quantities.

    ``derived`` maps a new variable name to an expression over the evaluated
    variables and the parameters (see :mod:`kiriskin.maps.expr`), e.g.
    ``{"asym": "A2 - A4"}``. ``evaluator`` names the point evaluation
    (:mod:`kiriskin.maps.evaluate`; ``"kinematics"`` by default) and
    ``evaluator_options`` its keyword options as ``{name: value}`` (strings, e.g.
    ``{"boundary": "single-cell"}`` for ``"mechanism"``; checked against the evaluator
    when evaluated). ``markers`` are catalogue names drawn on the maps.
    """

    name: str
    base: Design
    axes: tuple[Axis, ...]
    sampling: Sampling | None = None
    derived: tuple[tuple[str, str], ...] = ()
    evaluator: str = "kinematics"
    description: str = ""
    markers: tuple[str, ...] = ()
    evaluator_options: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.base, Design):
            raise _bad("base", "a kiriskin.design.Design", self.base)
        axes = tuple(self.axes)
        if not axes:
            raise StudyError(f"study {self.name!r} needs at least one axis")
        seen: dict[str, str] = {}
        for ax in axes:
            if not isinstance(ax, Axis):
                raise _bad("axes", "Axis objects", ax)
            for p in ax.params:
                if p in seen:
                    raise StudyError(f"study {self.name!r}: parameter {p!r} is on two axes "
                                     f"({seen[p]!r} and {ax.label!r}); tie them on one axis instead")
                seen[p] = ax.label
        kinds = {ax.kind == "range" for ax in axes}
        if self.sampling is None and True in kinds:
            raise StudyError(f"study {self.name!r}: range axes (low/high) need a [sampling] section")
        if self.sampling is not None and False in kinds:
            raise StudyError(f"study {self.name!r}: a sampled study needs range axes (low/high) only")
        object.__setattr__(self, "axes", axes)
        derived = tuple((str(k), str(v)) for k, v in (self.derived.items() if isinstance(self.derived, Mapping)
                                                       else self.derived))
        for k, v in derived:
            if not _NAME_RE.match(k):
                raise _bad("derived name", "a Python-style identifier", k)
            Expression(v)  # syntax check now, names checked at evaluation
        object.__setattr__(self, "derived", derived)
        object.__setattr__(self, "markers", tuple(self.markers))
        opts = self.evaluator_options
        opts = tuple(sorted((str(k), str(v)) for k, v in (opts.items() if isinstance(opts, Mapping) else opts)))
        for k, _ in opts:
            if not _NAME_RE.match(k):
                raise _bad("evaluator_options name", "a Python-style identifier", k)
        object.__setattr__(self, "evaluator_options", opts)

    # shape -------------------------------------------------------------------
    @property
    def sampled(self) -> bool:
        return self.sampling is not None

    @property
    def dims(self) -> tuple[str, ...]:
        return (SAMPLE_DIM,) if self.sampled else tuple(ax.name for ax in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.sampling.n,) if self.sampling else tuple(len(ax) for ax in self.axes)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def ties(self) -> tuple[str, ...]:
        return tuple(ax.label for ax in self.axes if ax.tied)

    @property
    def fixed(self) -> dict[str, float]:
        """The base design's value of every parameter not swept."""
        swept = {p for ax in self.axes for p in ax.params}
        return {p: v for p, v in base_values(self.base).items() if p not in swept}

    def axis(self, name: str) -> Axis:
        for ax in self.axes:
            if ax.name == name or name in ax.params:
                return ax
        raise _bad("axis name", f"one of {[a.name for a in self.axes]}", name)

    def samples(self) -> np.ndarray:
        """``(n, len(axes))`` parameter values of a sampled study (deterministic)."""
        if self.sampling is None:
            raise StudyError(f"study {self.name!r} is a grid study, not sampled")
        u = self.sampling.unit_samples(len(self.axes))
        lo = np.array([ax.start for ax in self.axes])
        hi = np.array([ax.stop for ax in self.axes])
        return lo + u * (hi - lo)

    def coords(self) -> dict[str, np.ndarray]:
        """Coordinate arrays: one per dimension (grid) or per axis along ``sample``."""
        if self.sampled:
            s = self.samples()
            return {ax.name: s[:, i] for i, ax in enumerate(self.axes)}
        return {ax.name: ax.grid for ax in self.axes}

    def design_at(self, point: Mapping[str, float]) -> Design:
        """The design at one point (``{dim name: value}``, ties expanded)."""
        vals = base_values(self.base)
        for ax in self.axes:
            if ax.name not in point:
                raise StudyError(f"design_at needs a value for {ax.name!r}, got keys {sorted(point)}")
            for p in ax.params:
                vals[p] = float(point[ax.name])
        return design_with(self.base, vals)

    def with_(self, **changes) -> "Study":
        return replace(self, **changes)

    def with_resolution(self, num: int) -> "Study":
        """The same study with every linspace axis at ``num`` points (or ``n`` samples)."""
        if self.sampling is not None:
            return self.with_(sampling=replace(self.sampling, n=num))
        return self.with_(axes=tuple(replace(ax, num=num) if ax.kind == "linspace" else ax for ax in self.axes))

    # serialisation -----------------------------------------------------------
    def to_dict(self) -> dict:
        d: dict = {"name": self.name}
        if self.description:
            d["description"] = self.description
        d["evaluator"] = self.evaluator
        if self.evaluator_options:
            d["evaluator_options"] = dict(self.evaluator_options)
        d["base"] = self.base.to_dict()
        d["axis"] = [ax.to_dict() for ax in self.axes]
        if self.sampling is not None:
            d["sampling"] = {"method": self.sampling.method, "n": self.sampling.n, "seed": self.sampling.seed}
        if self.derived:
            d["derived"] = dict(self.derived)
        if self.markers:
            d["markers"] = list(self.markers)
        return d

    def to_json(self) -> str:
        """Canonical JSON (sorted keys): stored in result attrs, compared on resume."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "<study>") -> "Study":
        if not isinstance(d, Mapping):
            raise StudyError(f"{source}: a study must be a table of keys, got {type(d).__name__}")
        allowed = {"name", "description", "evaluator", "evaluator_options", "base", "axis", "sampling", "derived",
                   "markers"}
        unknown = sorted(set(d) - allowed)
        if unknown:
            raise StudyError(f"{source}: unknown key(s) {unknown}; allowed keys are {sorted(allowed)}")
        for k in ("base", "axis"):
            if k not in d:
                raise StudyError(f"{source}: missing required key {k!r}")
        base = d["base"]
        try:
            if isinstance(base, str):
                base = catalogue.get(base)
            else:
                base = design_from_mapping(dict(base), f"{source} [base]")
        except (DesignFileError, KiriskinError) as exc:
            raise StudyError(f"{source}: base: {exc}") from None
        axes = d["axis"]
        if not isinstance(axes, Sequence) or isinstance(axes, str):
            raise StudyError(f"{source}: 'axis' must be an array of tables ([[axis]]), got {axes!r}")
        sampling = d.get("sampling")
        if sampling is not None:
            extra = sorted(set(sampling) - {"method", "n", "seed"})
            if extra:
                raise StudyError(f"{source}: unknown key(s) {extra} in [sampling]; allowed method, n, seed")
            sampling = Sampling(**sampling)
        return cls(name=str(d.get("name", Path(source).stem)), base=base,
                   axes=tuple(Axis.from_dict(a, source) for a in axes), sampling=sampling,
                   derived=tuple(dict(d.get("derived", {})).items()),
                   evaluator=str(d.get("evaluator", "kinematics")),
                   description=str(d.get("description", "")), markers=tuple(d.get("markers", ())),
                   evaluator_options=tuple(dict(d.get("evaluator_options", {})).items()))

    @classmethod
    def from_json(cls, text: str) -> "Study":
        return cls.from_dict(json.loads(text), "<json>")

    # blocks ------------------------------------------------------------------
    def block_shape(self, block_points: int) -> tuple[int, ...]:
        """Chunk shape of at most ``block_points`` points, whole trailing dimensions first."""
        shape = self.shape
        out = [1] * len(shape)
        prod = 1
        for k in range(len(shape) - 1, -1, -1):
            take = min(shape[k], max(block_points // prod, 1))
            out[k] = take
            prod *= take
            if take < shape[k]:
                break
        return tuple(out)

    def blocks(self, block_points: int) -> list[tuple[slice, ...]]:
        """The hyper-rectangular blocks (aligned with :meth:`block_shape`) in C order."""
        bs = self.block_shape(block_points)
        counts = [-(-n // b) for n, b in zip(self.shape, bs)]
        out = []
        for idx in np.ndindex(*counts):
            out.append(tuple(slice(i * b, min((i + 1) * b, n)) for i, b, n in zip(idx, bs, self.shape)))
        return out

    def block_params(self, block: tuple[slice, ...], coords: Mapping[str, np.ndarray] | None = None
                     ) -> dict[str, np.ndarray]:
        """Normalised parameter arrays (flat, C order, read-only) of every point in ``block``;
        the fixed parameters are one value broadcast over the block (no copy)."""
        coords = self.coords() if coords is None else coords
        base = base_values(self.base)
        swept = {p for ax in self.axes for p in ax.params}
        if self.sampled:
            (sl,) = block
            n = sl.stop - sl.start
            out = {p: np.broadcast_to(v, (n,)) for p, v in base.items() if p not in swept}
            for ax in self.axes:
                v = np.ascontiguousarray(coords[ax.name][sl], dtype=float)
                for p in ax.params:
                    out[p] = v
            return out
        bshape = tuple(s.stop - s.start for s in block)
        n = int(np.prod(bshape, dtype=np.int64))
        out = {p: np.broadcast_to(v, (n,)) for p, v in base.items() if p not in swept}
        for k, (ax, sl) in enumerate(zip(self.axes, block)):
            g = coords[ax.name][sl]
            view = [1] * len(bshape)
            view[k] = len(g)
            v = np.broadcast_to(g.reshape(view), bshape).reshape(n)
            for p in ax.params:
                out[p] = v
        return out


def base_values(design: Design) -> dict[str, float]:
    """The ten normalised parameters of a design as a mapping."""
    return {k: float(v) for k, v in Designs.of(design).params().items()}


def design_with(base: Design, vals: Mapping[str, float]) -> Design:
    """``base`` with parameters replaced from a ``{name: value}`` mapping."""
    full = base_values(base)
    full.update({k: float(v) for k, v in vals.items()})
    d = Designs.from_params(base.family, full, base.Lx, base.Ly, unit=base.unit)
    return d.to_design(popup=base.popup)


def study_from_toml(text: str, source: str = "<toml>") -> Study:
    from kiriskin import validate

    data = validate.loads_toml(text, source, cls=StudyError)
    validate.check_study_mapping(data, source, cls=StudyError)
    return validate.call_checked(lambda: Study.from_dict(data, source), source, cls=StudyError)


def read_study(path: str | Path) -> Study:
    """Read a TOML study file (see the module docstring for the schema)."""
    p = Path(path)
    if not p.is_file():
        raise StudyError(f"study file {str(p)!r} does not exist")
    from kiriskin import validate

    return study_from_toml(validate.read_text(p, cls=StudyError, what="study file")[0], str(p))


def _toml_scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_scalar(x)}" for k, x in v.items()) + " }"
    return str(v)


def study_to_toml(study: Study) -> str:
    """TOML text that :func:`study_from_toml` reads back to an equal study."""
    d = study.to_dict()
    lines = []
    for k in ("name", "description", "evaluator", "evaluator_options", "markers", "derived"):
        if k in d:
            lines.append(f"{k} = {_toml_scalar(d[k])}")
    lines.append("\n[base]")
    lines += [f"{k} = {_toml_scalar(v)}" for k, v in d["base"].items()]
    if "sampling" in d:
        lines.append("\n[sampling]")
        lines += [f"{k} = {_toml_scalar(v)}" for k, v in d["sampling"].items()]
    for ax in d["axis"]:
        lines.append("\n[[axis]]")
        lines += [f"{k} = {_toml_scalar(v)}" for k, v in ax.items()]
    return "\n".join(lines) + "\n"


def iter_points(study: Study) -> Iterator[dict[str, float]]:  # pragma: no cover - convenience
    """Every point as ``{dim: value}`` (small studies only)."""
    c = study.coords()
    if study.sampled:
        for i in range(study.size):
            yield {ax.name: float(c[ax.name][i]) for ax in study.axes}
        return
    for idx in np.ndindex(*study.shape):
        yield {ax.name: float(c[ax.name][i]) for ax, i in zip(study.axes, idx)}


__all__ = ["PARAMS", "PARAM_INFO", "Axis", "Sampling", "Study", "StudyError", "read_study",
           "study_from_toml", "study_to_toml", "base_values", "design_with"]
