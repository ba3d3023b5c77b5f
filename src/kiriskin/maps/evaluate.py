"""Point evaluation of a map: plain arrays in, plain arrays out (no xarray here).

An :class:`Evaluator` turns flat arrays of the ten normalised parameters
(:data:`~kiriskin.maps.spec.PARAMS`) into a dict of flat result arrays, and declares
each result variable (dtype, units, description) once. Evaluators are registered by
name (:func:`register`), so other analyses (the mechanism map) can plug in a new one
without changing the sweep machinery; a :class:`~kiriskin.maps.spec.Study` names the
one it uses.

The built-in ``"kinematics"`` evaluator reads every design at θ* (maximum positive
εx, paper Section 3.2) from :func:`kiriskin.kinematics.max_strain_state` and the
complete admissibility set from :func:`kiriskin.admissibility.margins`:

=================  =======  ===================================================================
variable           units    meaning
=================  =======  ===================================================================
admissible         —        no panel/flap overlap (complete condition set, docs/geometry.md)
first_violation    —        index into ``conditions(family)`` of the first violated one, −1 if none
mechanism          —        the closed forms describe a real motion (global mechanism, paper Appendix A)
positive           —        some θ in ``[0, min λ]`` gives εx > 0
theta_star         rad      θ of maximum positive εx
eps_x, eps_y       1        cell strains at θ*
nu                 1        ``−εy/εx`` at θ* (NaN where undefined)
h1..h4             1        pop-up heights ``h_i / L`` (types 1, 3 by Ly, 2, 4 by Lx)
A1..A4             1        opening areas ``A_i / (Lx Ly)``
=================  =======  ===================================================================

Kinematic values are NaN where there is no positive εx or no global mechanism; they
are **not** masked by admissibility (``admissible`` says where they are physical).

>>> import numpy as np
>>> p = {k: np.array([v]) for k, v in base_values(catalogue.get("SN")).items()}
>>> r = evaluate_points("symmetric", p)
>>> bool(r["admissible"][0]), round(float(r["A2"][0]), 4), int(r["first_violation"][0])
(True, 0.032, -1)
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from kiriskin import catalogue  # noqa: F401  (doctest)
from kiriskin.design import Designs, global_mechanism, hinge_scale
from kiriskin.errors import KiriskinError
from kiriskin.maps.expr import Expression
from kiriskin.maps.registry import (DEFAULT_BLOCK_POINTS, EvalFunc, Evaluator, Option, Variable, get,  # noqa: F401
                                    names, register)
from kiriskin.maps.spec import PARAMS, Study, base_values  # noqa: F401
from kiriskin.tolerances import ABS_LENGTH_TOL, PARAM_EQ_TOL

#: Points per inner evaluation chunk: keeps the (n, 16) margin temporaries in cache.
INNER_CHUNK = 16_384



# ------------------------------------------------------------------ kinematics
KINEMATIC_VARIABLES: dict[str, Variable] = {
    "admissible": Variable("bool", "1", "admissible: no panel or flap overlap (complete condition set)"),
    "first_violation": Variable("int8", "1", "index of the first violated admissibility condition (-1: none)"),
    "mechanism": Variable("bool", "1", "global mechanism: closed-form kinematics describe a real motion"),
    "positive": Variable("bool", "1", "some theta in [0, min lam] gives positive eps_x"),
    "theta_star": Variable("float64", "rad", "panel rotation theta* of maximum positive eps_x", "θ*"),
    "eps_x": Variable("float64", "1", "maximum positive cell strain eps_x", "max εx"),
    "eps_y": Variable("float64", "1", "cell strain eps_y at theta*", "εy"),
    "nu": Variable("float64", "1", "Poisson's ratio -eps_y/eps_x at theta* (NaN: undefined)", "ν"),
    **{f"h{i}": Variable("float64", "1", f"pop-up height h{i}/{'Ly' if i % 2 else 'Lx'} at theta*", f"h̄{i}")
       for i in range(1, 5)},
    **{f"A{i}": Variable("float64", "1", f"opening area A{i}/(Lx Ly) at theta*", f"Ā{i}") for i in range(1, 5)},
}


def kinematic_points(family: str, p: Mapping[str, np.ndarray], Lx: float = 1.0, Ly: float = 1.0
                     ) -> dict[str, np.ndarray]:
    """The ``"kinematics"`` evaluator (see the module docstring).

    The points become one :class:`~kiriskin.design.Designs` (their values were checked
    once, with the study's axes, so not again per block); the block is
    then evaluated in slices of :data:`INNER_CHUNK` points, each handed whole to the
    kernels (one level of chunking: the kernels' own block size is the same).
    """
    from kiriskin.admissibility import classify
    from kiriskin.kinematics import max_strain_state

    d = Designs.from_params(family, p, Lx, Ly, check=False)
    wx, wy, l, lam, _, _ = d.absolute()  # noqa: E741
    scale = hinge_scale(Lx, Ly)  # one panel size per study: (4,)
    n = d.size
    out = {k: np.empty(n, dtype=v.dtype) for k, v in KINEMATIC_VARIABLES.items()}
    area = Lx * Ly
    mechanism = global_mechanism(family, d.l, PARAM_EQ_TOL)
    for s in range(0, n, INNER_CHUNK):
        e = min(s + INNER_CHUNK, n)
        out["admissible"][s:e], out["first_violation"][s:e] = classify(
            family, wx[s:e], wy[s:e], l[s:e], lam[s:e], Lx, Ly, atol=ABS_LENGTH_TOL)
        st = max_strain_state(wx[s:e], wy[s:e], l[s:e], lam[s:e], Lx, Ly, chunk=INNER_CHUNK)
        keep = mechanism[s:e]
        out["mechanism"][s:e] = keep
        out["positive"][s:e] = st.positive
        out["theta_star"][s:e] = st.theta_star
        out["eps_x"][s:e] = st.eps_x
        out["eps_y"][s:e] = st.eps_y
        out["nu"][s:e] = st.nu
        for i in range(4):
            np.divide(st.h[:, i], scale[i], out=out[f"h{i + 1}"][s:e])
            np.divide(st.A[:, i], area, out=out[f"A{i + 1}"][s:e])
        drop = ~keep
        nu = out["nu"][s:e]
        nu[~np.isfinite(nu)] = np.nan  # an infinite ratio (eps_x = 0) is undefined
        if drop.any():  # no motion where there is no global mechanism: NaN
            for k in _MOTION:
                out[k][s:e][drop] = np.nan
    return out


#: The variables that describe the motion, NaN where the design has no global mechanism.
_MOTION = ("theta_star", "eps_x", "eps_y", "nu", "h1", "h2", "h3", "h4", "A1", "A2", "A3", "A4")


KINEMATICS = register(Evaluator(
    "kinematics", kinematic_points, KINEMATIC_VARIABLES,
    "closed-form kinematics at the theta of maximum positive eps_x (paper Section 3.2)"))


# ---------------------------------------------------------------- study level
def variables(study: Study) -> dict[str, Variable]:
    """All variables a study produces: the evaluator's, then the derived ones."""
    ev = get(study.evaluator)
    out = dict(ev.variables)
    for name, text in study.derived:
        if name in out or name in PARAMS:
            raise KiriskinError(f"derived name {name!r} clashes with a variable or parameter name")
        out[name] = Variable("float64", "1", f"derived: {text}", name, {"expression": text})
    return out


def evaluate_points(family: str, params: Mapping[str, np.ndarray], Lx: float = 1.0, Ly: float = 1.0, *,
                    evaluator: str = "kinematics", derived: tuple[tuple[str, str], ...] = (),
                    options: "Mapping[str, str] | tuple[tuple[str, str], ...]" = ()) -> dict[str, np.ndarray]:
    """Evaluate flat parameter arrays; derived expressions see variables and parameters.
    ``options``: the evaluator's keyword options (:meth:`Evaluator.resolve_options`)."""
    e = get(evaluator)
    out = e.func(family, params, Lx, Ly, **e.resolve_options(options))
    if derived:
        ns = {**params, **out}
        for name, text in derived:
            val = Expression(text).evaluate(ns)
            n = len(next(iter(params.values())))
            val = np.broadcast_to(val, (n,))
            out[name] = val.astype(float) if val.dtype != bool else val.astype(float)
            ns[name] = out[name]
    return out


def evaluate_study_points(study: Study, params: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Evaluate arbitrary points of a study (parameters already expanded for ties)."""
    return evaluate_points(study.base.family, params, study.base.Lx, study.base.Ly,
                           evaluator=study.evaluator, derived=study.derived, options=study.evaluator_options)


def evaluate_block(study: Study, block: tuple[slice, ...], coords=None) -> dict[str, np.ndarray]:
    """Evaluate one block of a study; arrays are shaped like the block."""
    p = study.block_params(block, coords)
    out = evaluate_study_points(study, p)
    shape = tuple(s.stop - s.start for s in block)
    return {k: np.asarray(v).reshape(shape) for k, v in out.items()}


# ------------------------------------------------------------------ other evaluators (register at import)
# Imported last: the module registers itself through `register` above and imports the
# mechanism package only when evaluated, so this stays cheap (and Dask workers, which
# import this module to run blocks, know every evaluator).
from kiriskin.maps import mechanism_eval as _mechanism_eval  # noqa: E402,F401
