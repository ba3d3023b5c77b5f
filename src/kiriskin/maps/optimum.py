"""Best point of a quantity under constraints: grid refinement, then a continuous optimiser.

1. Evaluate the study's own grid (or samples); the feasible points are admissible,
   have the global mechanism and a positive εx, a finite objective and satisfy every
   ``subject_to`` condition (e.g. ``"nu < 0"``).
2. Refine: a new ``num``-point grid per dimension over the neighbouring cells of the
   best point (clipped to the study's bounds), ``refinements`` times.
3. Polish with :func:`scipy.optimize.minimize` (SLSQP) from there, with the complete
   admissibility margins and the conditions' margins as inequality constraints; its
   answer is kept only if it is feasible by the same test and not worse.

Optima on an admissibility bound (studies (b) and (d) of the paper) are found from
the feasible side, so the reported design is admissible.

>>> from kiriskin.maps import presets
>>> best = optimum(presets.get("study-b", num=41), maximize="A2")
>>> round(best.params["l1"], 2), round(best.params["l2"], 2)
(0.3, 0.7)
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import KiriskinError
from kiriskin.maps.evaluate import evaluate_study_points
from kiriskin.maps.expr import Expression
from kiriskin.maps.spec import PARAMS, Study, base_values

#: grid refinement rounds of :func:`optimum` by default
REFINEMENTS = 6

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class Optimum:
    """The best feasible point found (``params`` keyed by the study's dimension names)."""

    params: dict[str, float]
    value: float
    design: Design
    objective: str
    sense: str
    constraints: tuple[str, ...]
    grid_value: float
    method: str
    evaluations: int
    state: dict[str, float] = field(default_factory=dict)

    def to_json_dict(self) -> dict:
        """The machine-readable form ``{"params": {...}, "value": ...}``."""
        return {"params": dict(self.params), "value": self.value}


def _expand(study: Study, cols: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    n = len(next(iter(cols.values())))
    p = {k: np.full(n, v) for k, v in base_values(study.base).items()}
    for ax in study.axes:
        for name in ax.params:
            p[name] = np.asarray(cols[ax.name], dtype=float)
    return p


class _Problem:
    def __init__(self, study: Study, objective: str, sense: str, constraints: tuple[str, ...]):
        self.study = study
        self.obj = Expression(objective)
        self.sign = 1.0 if sense == "max" else -1.0
        self.cons = tuple(Expression(c) for c in constraints)
        for c in self.cons:
            if not c.is_condition:
                raise KiriskinError(f"subject_to must satisfy 'a comparison such as nu < 0', got {c.text!r}")
        self.evaluations = 0

    def evaluate(self, cols: dict[str, np.ndarray]):
        p = _expand(self.study, cols)
        res = evaluate_study_points(self.study, p)
        ns = {**p, **res}
        self.evaluations += len(p["wx"])
        val = np.broadcast_to(self.obj.evaluate(ns).astype(float), p["wx"].shape)
        # evaluators without these flags (e.g. "friction") mark such points NaN, caught by isfinite
        base = np.broadcast_to(res["admissible"] & res.get("mechanism", True) & res.get("positive", True),
                               val.shape).copy()
        for c in self.cons:
            base &= np.broadcast_to(c.evaluate(ns).astype(bool), base.shape)
        #: the points that would be feasible whatever the objective's value (for the error of one undefined everywhere)
        self.base_ok = base
        return val, base & np.isfinite(val), ns


def _grid(axes_vals: list[np.ndarray], names: list[str]) -> dict[str, np.ndarray]:
    mesh = np.meshgrid(*axes_vals, indexing="ij")
    return {n: m.ravel() for n, m in zip(names, mesh)}


def optimum_steps(refinements: int = REFINEMENTS, continuous: bool = True) -> int:
    """Number of ``progress`` calls :func:`optimum` makes (starting grid, refinements, polish)."""
    return 1 + int(refinements) + int(bool(continuous))


def optimum(study: Study, maximize: str | None = None, *, minimize: str | None = None,
            subject_to: tuple[str, ...] | list[str] = (), refinements: int = REFINEMENTS, num: int = 11,
            continuous: bool = True, progress: Callable[[str], None] | None = None) -> Optimum:
    """Best point of ``maximize`` (or ``minimize``) over the study's parameter box.

    Parameters
    ----------
    study : Study
        Its axes give the box (grid bounds or sampled ranges) and the starting grid.
    maximize, minimize : str
        An expression over the variable and parameter names (``"A2 - A4"``). Exactly one.
    subject_to : sequence of str
        Conditions (``"nu < 0"``, ``"eps_x >= 0.05"``), all required.
    refinements, num : int
        Grid refinement rounds, and points per dimension in each.
    continuous : bool
        Polish with SLSQP from the refined point.
    progress : callable, optional
        Called with a short label after each stage (the starting grid, every refinement, the
        polish): :func:`optimum_steps` calls in all.
    """
    if (maximize is None) == (minimize is None):
        raise KiriskinError("optimum needs exactly one of maximize= or minimize=")
    sense = "max" if maximize is not None else "min"
    text = maximize if maximize is not None else minimize
    prob = _Problem(study, text, sense, tuple(subject_to))
    names = [ax.name for ax in study.axes]
    lo = np.array([ax.bounds[0] for ax in study.axes])
    hi = np.array([ax.bounds[1] for ax in study.axes])

    # 1. the study's own points
    if study.sampled:
        cols = {n: v for n, v in study.coords().items()}
        steps = (hi - lo) / max(study.size ** (1 / len(names)), 2)
    else:
        grids = [ax.grid for ax in study.axes]
        cols = _grid(grids, names)
        steps = np.array([np.max(np.diff(np.sort(g))) if len(g) > 1 else 0.0 for g in grids])
    val, ok, _ = prob.evaluate(cols)
    step = progress if progress is not None else (lambda label: None)
    step(f"grid {len(val)} points")
    if not ok.any() and prob.base_ok.any():
        raise KiriskinError(f"optimum: the objective {text!r} is not a finite number at any of the "
                            f"{int(prob.base_ok.sum())} admissible points of study {study.name!r} (a division by "
                            "zero, a logarithm of zero or less, ...)")
    if not ok.any():
        raise KiriskinError(f"optimum: no feasible point in study {study.name!r} for {text!r} "
                            f"subject to {list(subject_to)} (admissible, with mechanism and positive eps_x)")
    score = np.where(ok, prob.sign * val, -np.inf)
    i = int(np.argmax(score))
    x = np.array([cols[n][i] for n in names])
    best = float(score[i])

    # 2. refine around the best cell
    for r in range(refinements):
        axes_vals = [np.unique(np.clip(np.linspace(x[k] - steps[k], x[k] + steps[k], num), lo[k], hi[k]))
                     for k in range(len(names))]
        cols = _grid(axes_vals, names)
        val, ok, _ = prob.evaluate(cols)
        score = np.where(ok, prob.sign * val, -np.inf)
        j = int(np.argmax(score))
        if score[j] >= best:
            best = float(score[j])
            x = np.array([cols[n][j] for n in names])
        steps = 2 * steps / (num - 1)
        step(f"refinement {r + 1}/{refinements}")
    grid_best = best
    method = "grid"

    # 3. continuous polish
    if continuous and np.any(hi > lo):
        xc = _polish(prob, study, x, lo, hi, best)
        if xc is not None:
            v, ok1, _ = prob.evaluate({n: np.array([xc[k]]) for k, n in enumerate(names)})
            if ok1[0] and prob.sign * v[0] >= best:
                x, best, method = xc, float(prob.sign * v[0]), "grid+SLSQP"
    if continuous:
        step(f"SLSQP, {prob.evaluations} evaluations")

    params = {n: float(x[k]) for k, n in enumerate(names)}
    v, ok1, ns = prob.evaluate({n: np.array([x[k]]) for k, n in enumerate(names)})
    state = {k: float(np.asarray(ns[k])[0]) for k in ("theta_star", "eps_x", "eps_y", "nu") + tuple(
        f"{q}{i}" for q in "hA" for i in range(1, 5)) if k in ns}
    return Optimum(params=params, value=float(v[0]), design=study.design_at(params), objective=text, sense=sense,
                   constraints=tuple(subject_to), grid_value=float(prob.sign * grid_best), method=method,
                   evaluations=prob.evaluations, state=state)


def _polish(prob: _Problem, study: Study, x0, lo, hi, best):
    from scipy.optimize import minimize

    from kiriskin.admissibility import margins

    names = [ax.name for ax in study.axes]
    fam, Lx, Ly = study.base.family, study.base.Lx, study.base.Ly
    scale = np.array([Ly, Lx, Ly, Lx])

    def point(x):
        return {n: np.array([x[k]]) for k, n in enumerate(names)}

    def f(x):
        val, _, _ = prob.evaluate(point(x))
        v = prob.sign * val[0]
        return -v if np.isfinite(v) else -best + 1e3

    def g(x):
        p = _expand(study, point(x))
        l = np.stack([p[f"l{i}"] for i in range(1, 5)], axis=-1) * scale  # noqa: E741
        lam = np.stack([p[f"lam{i}"] for i in range(1, 5)], axis=-1)
        parts = [margins(fam, p["wx"] * Lx, p["wy"] * Ly, l, lam, Lx, Ly).ravel()]
        res = evaluate_study_points(study, p)
        ns = {**p, **res}
        # evaluators without the kinematic flags (e.g. "friction", "crawl") mark such points NaN (f's fallback)
        parts.append(np.array([1.0 if res.get("positive", np.ones(1, bool))[0] else -1.0]))
        for c in prob.cons:
            ms = c.margins(ns)
            if ms is not None:
                parts.append(np.nan_to_num(np.concatenate([np.ravel(m) for m in ms]), nan=-1.0))
        return np.concatenate(parts)

    try:
        r = minimize(f, x0, method="SLSQP", bounds=list(zip(lo, hi)),
                     constraints=[{"type": "ineq", "fun": g}], options={"maxiter": 200, "ftol": 1e-12})
    except (ValueError, ArithmeticError) as exc:  # pragma: no cover - scipy edge cases
        log.info("SLSQP failed: %s", exc)
        return None
    return np.clip(r.x, lo, hi) if np.all(np.isfinite(r.x)) else None


__all__ = ["Optimum", "optimum", "PARAMS"]
