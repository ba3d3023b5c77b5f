"""The registry of map evaluators: :class:`Evaluator`, :class:`Variable`, :func:`register`.

Evaluators (:mod:`kiriskin.maps.evaluate`'s ``"kinematics"``,
:mod:`kiriskin.maps.mechanism_eval`'s ``"mechanism"``) register here at import, so
neither imports the other (:mod:`kiriskin.maps.evaluate` re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from kiriskin.errors import KiriskinError

#: Default block size (points) of a sweep: about 250 bytes of temporaries per point and worker.
DEFAULT_BLOCK_POINTS = 1 << 19


@dataclass(frozen=True)
class Variable:
    """Metadata of one result variable."""

    dtype: str
    units: str
    long_name: str
    symbol: str = ""
    extra: Mapping[str, object] = field(default_factory=dict)


EvalFunc = Callable[..., dict[str, np.ndarray]]


@dataclass(frozen=True)
class Option:
    """One keyword option of an evaluator: its allowed values (strings), the first the default.

    ``parse`` makes a free-valued option (a depth, a fraction): it takes the given string and
    returns the value's canonical string, or raises :class:`~kiriskin.errors.KiriskinError`
    naming the option; ``choices`` are then the default and suggested values only.

    >>> Option(("periodic", "single-cell")).default
    'periodic'
    >>> Option(("60",), parse=lambda v: format(float(v), "g")).value("60.0")
    '60'
    """

    choices: tuple[str, ...]
    help: str = ""
    parse: Callable[[str], str] | None = None

    def __post_init__(self) -> None:
        if not self.choices:
            raise KiriskinError("an evaluator Option needs at least one choice, got ()")
        object.__setattr__(self, "choices", tuple(str(c) for c in self.choices))

    @property
    def default(self) -> str:
        return self.choices[0]

    def value(self, given: str, name: str = "option", evaluator: str = "") -> str:
        """``given`` checked: one of ``choices``, or (with ``parse``) its canonical form."""
        value = str(given)
        if self.parse is not None:
            return self.parse(value)
        if value not in self.choices:
            raise KiriskinError(f"evaluator option {name!r} of {evaluator!r} must be one of {list(self.choices)}, "
                                f"got {value!r}")
        return value


@dataclass(frozen=True)
class Evaluator:
    """A named point evaluation: ``func(family, params, Lx, Ly, **options) -> {variable: array}``.

    ``params`` maps each of the ten normalised parameter names to a flat float array
    (all of one length); the returned arrays have that length and the dtypes of
    ``variables``. ``func`` must be a pure, deterministic, module-level function
    (it runs on Dask workers). ``options`` declares the keyword options ``func`` takes
    (a study sets them in ``evaluator_options``); every declared option is passed, at its
    default when the study does not set it.
    """

    name: str
    func: EvalFunc
    variables: Mapping[str, Variable]
    description: str = ""
    #: points per block when the caller gives none (a block is one task; slow evaluators
    #: want small blocks so that workers share the work)
    block_points: int = DEFAULT_BLOCK_POINTS
    #: where each design is read (stored in the Dataset's ``read_at`` attribute)
    read_at: str = "theta of maximum positive eps_x (paper Section 3.2)"
    #: keyword options of ``func`` (name -> :class:`Option`)
    options: Mapping[str, Option] = field(default_factory=dict)
    #: the variables a map of this evaluator draws when none are named (``kiriskin map --png``)
    plot: tuple[str, ...] = ()
    #: a check of the options given together (``{name: value}`` as given, before the defaults are
    #: filled in): raises :class:`~kiriskin.errors.KiriskinError` naming the options that do not go
    #: together (an option of one medium given with another)
    check: Callable[[Mapping[str, str]], None] | None = None

    def resolve_options(self, options: "Mapping[str, str] | tuple[tuple[str, str], ...]" = ()) -> dict[str, str]:
        """Every declared option's value: ``options`` checked (names and values), defaults filled in.

        >>> from kiriskin.maps.evaluate import get
        >>> get("mechanism").resolve_options({"boundary": "single-cell"})
        {'boundary': 'single-cell'}
        >>> get("mechanism").resolve_options()
        {'boundary': 'periodic'}
        """
        given = dict(options.items() if isinstance(options, Mapping) else options)
        unknown = sorted(set(given) - set(self.options))
        if unknown:
            raise KiriskinError(f"evaluator option(s) {unknown} must be one of {sorted(self.options)} "
                                f"(the options of evaluator {self.name!r})")
        out = {}
        for name, opt in self.options.items():
            out[name] = opt.value(given[name], name, self.name) if name in given else opt.default
        if self.check is not None:
            self.check({k: out[k] for k in given})
        return out


_REGISTRY: dict[str, Evaluator] = {}


def admissible_points(family: str, p: Mapping[str, np.ndarray], Lx: float, Ly: float,
                      variables: Mapping[str, Variable]):
    """For an evaluator of ``variables``: the output arrays (False / NaN) with ``admissible`` filled in
    (the complete condition set), the admissible points' indices and their designs."""
    from kiriskin.admissibility import classify
    from kiriskin.design import Designs
    from kiriskin.tolerances import ABS_LENGTH_TOL

    d = Designs.from_params(family, p, Lx, Ly)
    n = d.size
    out = {k: (np.zeros(n, bool) if v.dtype == "bool" else np.full(n, np.nan)) for k, v in variables.items()}
    if n == 0:
        return out, np.zeros(0, np.int64), []
    wx, wy, l, lam, _, _ = d.absolute()  # noqa: E741
    adm, _ = classify(family, wx, wy, l, lam, Lx, Ly, atol=ABS_LENGTH_TOL)
    out["admissible"] = np.asarray(adm, bool)
    idx = np.flatnonzero(out["admissible"])
    return out, idx, [d[int(i)].to_design() for i in idx]


def register(evaluator: Evaluator) -> Evaluator:
    """Add (or replace) an evaluator under its name."""
    _REGISTRY[evaluator.name] = evaluator
    return evaluator


#: Evaluators of the layers above the maps, registered by their own module when it is imported:
#: name -> that module (imported on the first :func:`get` of the name, so the maps import nothing above
#: them and a Dask worker finds the evaluator by name too).
PLUGINS: dict[str, str] = {"friction": "kiriskin.friction.map_eval", "friction-ensemble": "kiriskin.friction.map_eval",
                           "crawl": "kiriskin.locomotion.map_eval"}


def get(name: str) -> Evaluator:
    if name not in _REGISTRY and name in PLUGINS:
        import importlib

        importlib.import_module(PLUGINS[name])
    if name not in _REGISTRY:
        raise KiriskinError(f"evaluator must be one of {sorted(_REGISTRY)}, got {name!r}")
    return _REGISTRY[name]


def names() -> tuple[str, ...]:
    """Every evaluator's name (the plugins' included, registered or not yet)."""
    return tuple(dict.fromkeys([*_REGISTRY, *PLUGINS]))
