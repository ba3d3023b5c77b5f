"""Friction per mm of skin against the skin's local opening: the friction tables of the crawl.

A **friction table** is any object with a ``medium`` name, a tuple of plain-words ``assumptions``
and a call ``table(theta) -> (f_forward, f_backward)``: the friction per mm of skin (N/mm, >= 0)
resisting motion forward (+x, the skin moving "up" in the drag test) and backward (−x), at the
panel rotation ``theta`` (rad, an array; the results broadcast like it). :class:`FrictionTable`
states that protocol; three tables are built here:

* :class:`ConstantFriction` — the same forward and backward friction at every opening (the
  ``--friction forward=F,backward=F`` of ``kiriskin crawl``);
* :func:`tabulate` — any function ``theta -> (f_fwd, f_bwd)`` sampled once at a few openings and
  interpolated linearly (:class:`TabulatedFriction`): the way another medium (granular drag, a
  measured curve) plugs into the crawl;
* :func:`strip_table` — the periodic-strip predictor (:func:`kiriskin.friction.strip.predict_strip`),
  run once per design and medium over :data:`TABLE_OPENINGS` openings in **one** batched call (the
  same design repeated, one θ each).

From the strip's forces to friction per mm
------------------------------------------
The strip gives, per cell and per direction, the drag force ``F_dir`` and the foam's normal force
``N_dir`` at a held indentation. A crawling skin is not held at a gap: it rests on the ground
under its own weight plus any preload. The table takes a **Coulomb-like ratio independent of the
load**, ``µ_dir(θ)``, and multiplies it by the normal load per mm ``w``:

``f_dir(θ) = µ_dir(θ) · w``,   ``w = ρ g C t + P / L``

(:func:`normal_load_per_mm`: ``ρ`` the sheet's density, ``C = 2 n_circ Ly`` the circumference of
the flat sheet rolled into the tube, ``t`` the panel region's thickness — the stiffening panels
taken to cover the whole sheet, an upper bound —, ``P`` the ``preload`` in N spread evenly over
the skin's length ``L``). Two ratios (``basis``):

* ``"load"`` (default): ``µ_dir = |F_dir| / N_dir``, each direction's force over its own normal
  force. **On the strip's flat foam with Coulomb contact this is µk in both directions, to the
  solver's tolerance**: in steady sliding every contact node carries µk times its normal force
  along the slide, so the drag of a cell is µk times the foam's normal force whatever the pop-ups
  do. The strip's anisotropy lives in the normal force at a held indentation (the pop-ups push
  the foam less when dragged one way), and a skin under a fixed load does not feel it: on a flat
  Coulomb foam this basis predicts (almost) no net crawl.
* ``"gap"``: ``µ_dir = |F_dir| / N̄``, ``N̄ = (N_up + N_down)/2``: the drag test's force ratio at the
  held indentation (the paper's fixed-gap anisotropy ``|F_down|/|F_up|``) carried over to the
  skin's load, with the mean coefficient kept at ``(µ_up + µ_down)/2 = µk``. This is the reading
  of the paper's motivation (anisotropic drag at a fixed gap makes a skin crawl); it assumes that
  the skin rides at the strip's indentation in both directions.

Openings
--------
The table spans ``[TABLE_THETA_START · θ_top, θ_top]``, ``θ_top = min(θ*, THETA_CAP · min λ)`` (the
strip opens at most to :data:`~kiriskin.friction.strip.THETA_CAP` of ``min λ``); outside it the
friction is held at the nearest end value (the flat, closed skin's friction is the smallest
opening's), which the table's assumptions say. Strain and opening are converted by the closed
form of :mod:`kiriskin.kinematics` (:func:`theta_of_strain`, :func:`strain_of_theta`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence, runtime_checkable

import numpy as np

from kiriskin import kinematics
from kiriskin.design import Design, design_in_mm
from kiriskin.errors import AnalysisError, KiriskinError, bad_value

#: Openings of a strip table (one batched strip solve).
TABLE_OPENINGS: int = 10
#: The table's smallest opening, as a fraction of its largest (the strip needs θ > 0; the closed,
#: flat skin takes this opening's friction).
TABLE_THETA_START: float = 0.05
#: Standard gravity (mm/s²): a mass in t times it is a force in N.
GRAVITY_MM_S2: float = 9810.0
#: The ratios of :func:`strip_table` (module docstring).
BASES: tuple[str, ...] = ("load", "gap")
#: Default number of cells along the tube (the paper's 5 x 4 tube) and around it.
N_AXIAL: int = 5
N_CIRC: int = 4


@runtime_checkable
class FrictionTable(Protocol):
    """Friction per mm of skin (N/mm) resisting forward (+x) and backward (−x) motion at opening θ."""

    medium: str
    assumptions: tuple[str, ...]

    def __call__(self, theta) -> tuple[np.ndarray, np.ndarray]: ...


def _nonnegative(name: str, v) -> float:
    v = float(v)
    if not (np.isfinite(v) and v >= 0):
        raise bad_value(name, ">= 0 and finite (N per mm)", v)
    return v


@dataclass(frozen=True)
class ConstantFriction:
    """The same friction per mm at every opening: ``forward`` resists +x motion, ``backward`` −x."""

    forward: float
    backward: float
    medium: str = "given"
    assumptions: tuple[str, ...] = ("friction per mm of skin given, the same at every opening and along the skin",)

    def __post_init__(self) -> None:
        f, b = _nonnegative("forward", self.forward), _nonnegative("backward", self.backward)
        if f + b <= 0:
            raise bad_value("forward + backward", "> 0 (a skin with no friction has no anchor)", f + b)

    def __call__(self, theta):
        shape = np.shape(theta)
        return np.full(shape, float(self.forward)), np.full(shape, float(self.backward))


@dataclass(frozen=True)
class TabulatedFriction:
    """Friction per mm at the openings ``theta`` (rad, increasing), linearly interpolated between
    them and held at the end values outside; ``info`` keeps what the table was built from."""

    theta: np.ndarray
    forward: np.ndarray
    backward: np.ndarray
    medium: str
    assumptions: tuple[str, ...] = ()
    info: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        th, f, b = (np.asarray(getattr(self, k), float).reshape(-1) for k in ("theta", "forward", "backward"))
        if not (len(th) >= 1 and len(th) == len(f) == len(b)):
            raise bad_value("theta, forward, backward", "arrays of one length >= 1", (len(th), len(f), len(b)))
        if np.any(np.diff(th) <= 0) or not np.all(np.isfinite(th)):
            raise bad_value("theta", "finite and increasing", th)
        if not (np.all(np.isfinite(f) & (f >= 0)) and np.all(np.isfinite(b) & (b >= 0))):
            raise bad_value("forward, backward", ">= 0 and finite (N per mm)", (f, b))
        if np.any(f + b <= 0):
            raise bad_value("forward + backward", "> 0 at every opening", f + b)
        object.__setattr__(self, "theta", th)
        object.__setattr__(self, "forward", f)
        object.__setattr__(self, "backward", b)

    def __call__(self, theta):
        t = np.asarray(theta, float)
        return np.interp(t, self.theta, self.forward), np.interp(t, self.theta, self.backward)

    @property
    def anisotropy(self) -> np.ndarray:
        """``backward / forward`` at the table's openings (the drag test's ``|down|/|up|``)."""
        with np.errstate(divide="ignore"):
            return self.backward / self.forward


def tabulate(fn: Callable, thetas: Sequence[float], *, medium: str,
             assumptions: Sequence[str] = ()) -> TabulatedFriction:
    """Sample ``fn(theta) -> (f_forward, f_backward)`` (N/mm) once at ``thetas`` (rad): the table of
    any medium. ``fn`` gets the array of openings; a function of one float is called per opening.

    >>> t = tabulate(lambda th: (0.01 + 0.0 * th, 0.01 + 0.1 * th), [0.1, 0.2], medium="demo")
    >>> round(float(t(0.15)[1]), 4)
    0.025
    """
    th = np.asarray(thetas, float).reshape(-1)
    try:
        f, b = fn(th)
        f, b = np.broadcast_to(np.asarray(f, float), th.shape), np.broadcast_to(np.asarray(b, float), th.shape)
    except KiriskinError:  # the law refused its input (a depth check, ...): not a law of one float
        raise
    except (TypeError, ValueError):
        pairs = [fn(float(t)) for t in th]
        f, b = np.array([p[0] for p in pairs], float), np.array([p[1] for p in pairs], float)
    return TabulatedFriction(th, np.array(f), np.array(b), medium, tuple(assumptions))


# ------------------------------------------------------------------ strain and opening
def _arms(design: Design):
    wx, wy, l, lam, Lx, Ly = kinematics.design_arrays(design)  # noqa: E741
    dx, _, ax, _ = kinematics.diagonals(wx, wy, l, Lx, Ly)
    return float(dx / Lx), float(ax), float(min(lam))


def require_mechanism(design: Design) -> None:
    """A design that cannot crawl by opening is refused: no global mechanism, or no positive εx."""
    if not design.has_global_mechanism:
        raise bad_value("design", "a design with the global mechanism (l1 = l3, l2 = l4): it opens rigidly",
                        design.label(), AnalysisError)
    if not bool(kinematics.design_max_state(design).positive):
        raise bad_value("design", "a design whose cells lengthen as they open (positive εx)", design.label(),
                        AnalysisError)


def theta_star(design: Design) -> float:
    """θ* (rad): the opening of the largest axial strain, the end of the mechanism's range."""
    return float(kinematics.design_max_state(design).theta_star)


def strain_of_theta(design: Design, theta):
    """Axial strain εx of the cells at opening θ (closed form, :func:`kiriskin.kinematics.strains`)."""
    wx, wy, l, lam, Lx, Ly = kinematics.design_arrays(design)  # noqa: E741
    return kinematics.strains(np.asarray(theta, float), wx, wy, l, Lx, Ly)[0]


def theta_of_strain(design: Design, eps):
    """Opening θ (rad) of cells of axial strain ``eps`` on the rising branch ``[0, θ*]``, in closed form.

    ``εx = cos θ − 1 + (cy/Lx) sin θ = (dx/Lx) cos(θ − αx) − 1`` (:mod:`kiriskin.kinematics`,
    ``dx cos αx = Lx``, ``dx sin αx = cy``), so ``θ = αx − arccos((1 + εx) Lx/dx)``; ``eps`` is clipped
    to ``[0, εx*]`` (the caller checks the stroke's range).

    >>> from kiriskin import catalogue
    >>> d = catalogue.get("SN")
    >>> round(float(theta_of_strain(d, strain_of_theta(d, 0.2))), 12)
    0.2
    """
    r, ax, lam_min = _arms(design)
    top = min(ax, lam_min)
    eps_top = r * np.cos(top - ax) - 1.0
    e = np.clip(np.asarray(eps, float), 0.0, eps_top)
    return ax - np.arccos(np.clip((1.0 + e) / r, -1.0, 1.0))


def theta_of_stroke(design: Design, stroke_mm: float, n_axial: int = N_AXIAL) -> float:
    """The opening (rad) of a tube of ``n_axial`` cells stretched uniformly by ``stroke_mm``: the
    largest a uniform-strain crawl of that stroke reaches (the top of its sand table)."""
    return float(theta_of_strain(design, float(stroke_mm) / tube_length_mm(design, n_axial)))


def tube_length_mm(design: Design, n_axial: int = N_AXIAL, *, panel_mm: float | None = None) -> float:
    """Rest length (mm) of a tube of ``n_axial`` cells, ``2 n_axial Lx`` (the simulator's size rule)."""
    from kiriskin.friction.params import SKIN_PRESET

    return 2.0 * n_axial * design_in_mm(design, default_L=SKIN_PRESET.L if panel_mm is None else panel_mm).Lx


def normal_load_per_mm(design: Design, *, n_axial: int = N_AXIAL, n_circ: int = N_CIRC, preload_N: float = 0.0,
                       material=None) -> float:
    """Normal load per mm of skin (N/mm): the skin's own weight ``ρ g (2 n_circ Ly) t`` (the panel
    region's thickness over the whole sheet) plus ``preload_N`` spread over the tube's length.

    >>> from kiriskin import catalogue
    >>> round(normal_load_per_mm(catalogue.get("SN")) * 1e3, 4)    # mN per mm: 200 mm x 0.55 mm of PETG
    1.3705
    """
    from kiriskin.friction.params import SKIN_PRESET

    if not (np.isfinite(preload_N) and preload_N >= 0):
        raise bad_value("preload", ">= 0 and finite (N)", preload_N)
    mat = SKIN_PRESET.material if material is None else material
    d = design_in_mm(design, default_L=SKIN_PRESET.L)
    weight = mat.density * GRAVITY_MM_S2 * (2.0 * n_circ * d.Ly) * mat.panel_t
    return float(weight + preload_N / tube_length_mm(design, n_axial))


def table_openings(design: Design, n: int = TABLE_OPENINGS) -> np.ndarray:
    """The openings of a strip table: ``n`` evenly spaced from ``TABLE_THETA_START · θ_top`` to
    ``θ_top = min(θ*, THETA_CAP · min λ)``."""
    from kiriskin.friction.strip import THETA_CAP

    if int(n) != n or n < 2:
        raise bad_value("openings", "an integer >= 2", n)
    top = min(theta_star(design), THETA_CAP * min(design.lam))
    return np.linspace(TABLE_THETA_START * top, top, int(n))


def strip_table(design: Design, *, drag=None, openings: int = TABLE_OPENINGS, preload_N: float = 0.0,
                n_axial: int = N_AXIAL, n_circ: int = N_CIRC, basis: str = "load", preset=None,
                indentation_mm: float | None = None) -> TabulatedFriction:
    """The friction table of ``design`` on the foam from the periodic strip (module docstring): one
    :func:`~kiriskin.friction.strip.predict_strip` call over :func:`table_openings`; ``drag`` the
    contact parameters (:class:`~kiriskin.friction.params.DragSetup`), ``basis`` the ratio."""
    require_mechanism(design)
    t = strip_tables([design], drag=drag, openings=openings, preload_N=preload_N, n_axial=n_axial, n_circ=n_circ,
                     basis=basis, preset=preset, indentation_mm=indentation_mm)[0]
    if isinstance(t, AnalysisError):
        raise t
    return t


def strip_tables(designs: Sequence[Design], *, drag=None, openings: int = TABLE_OPENINGS, preload_N: float = 0.0,
                 n_axial: int = N_AXIAL, n_circ: int = N_CIRC, basis: str = "load", preset=None,
                 indentation_mm: float | None = None) -> list:
    """:func:`strip_table` of many designs in **one** batched strip solve (every design repeated at
    its :func:`table_openings`): one entry per design, its :class:`TabulatedFriction` or the
    :class:`~kiriskin.errors.AnalysisError` that says why it has none (no global mechanism, no
    positive εx, the strip gave a friction at fewer than two openings). A design map's foam tables."""
    from kiriskin.friction.params import SKIN_PRESET, DragSetup
    from kiriskin.friction.strip import StripSetup, predict_strip

    if basis not in BASES:
        raise bad_value("basis", " or ".join(repr(b) for b in BASES), basis)
    drag = DragSetup() if drag is None else drag
    preset = SKIN_PRESET if preset is None else preset
    kw = {} if indentation_mm is None else {"indentation_mm": indentation_mm}
    out: list = [None] * len(designs)
    todo, ths = [], []
    for k, d in enumerate(designs):
        try:
            require_mechanism(d)
        except AnalysisError as exc:
            out[k] = exc
            continue
        todo.append(k)
        ths.append(table_openings(d, openings))
    if not todo:
        return out
    r = predict_strip([designs[k] for k, th in zip(todo, ths) for _ in th], StripSetup(drag=drag, **kw),
                      preset=preset, thetas=np.concatenate(ths))
    start = 0
    for k, th in zip(todo, ths):
        sl = slice(start, start + len(th))
        start += len(th)
        out[k] = _strip_rows(designs[k], th, r.up_N[sl], r.down_N[sl], r.normal_up_N[sl], r.normal_down_N[sl],
                             r.steady[sl], basis=basis, preload_N=preload_N, n_axial=n_axial, n_circ=n_circ,
                             material=preset.material)
    return out


def _strip_rows(design: Design, th, up, down, n_up, n_down, steady, *, basis: str, preload_N: float, n_axial: int,
                n_circ: int, material):
    """One design's table from its rows of the strip's result (or the AnalysisError saying why not)."""
    up, down = np.abs(up), np.abs(down)
    n_up, n_down = np.abs(n_up), np.abs(n_down)
    ok = np.isfinite(up) & np.isfinite(down) & (n_up > 0) & (n_down > 0)
    if ok.sum() < 2:
        return AnalysisError(f"the strip gave a friction at {int(ok.sum())} of {len(th)} openings of "
                             f"{design.label()}: no table")
    if basis == "load":
        mu_f, mu_b = up / np.where(ok, n_up, 1.0), down / np.where(ok, n_down, 1.0)
    else:
        mean = 0.5 * (n_up + n_down)
        mu_f, mu_b = up / np.where(ok, mean, 1.0), down / np.where(ok, mean, 1.0)
    w = normal_load_per_mm(design, n_axial=n_axial, n_circ=n_circ, preload_N=preload_N, material=material)
    own = normal_load_per_mm(design, n_axial=n_axial, n_circ=n_circ, material=material)
    ratio = ("each direction's drag over its own normal force (on a flat Coulomb foam: µk both ways)"
             if basis == "load" else
             "each direction's drag over the mean normal force of the two directions at the strip's held "
             "indentation (the drag test's fixed-gap anisotropy)")
    assumptions = (
        f"friction coefficient per direction from the periodic strip on a flat foam: {ratio}",
        "Coulomb-like: that coefficient does not depend on the load, so friction per mm = coefficient x "
        "normal load per mm",
        f"normal load: the skin's own weight ({own * 1e3:.4g} mN per mm; stiffening panels over the whole "
        f"sheet) plus a preload of {preload_N:g} N, spread evenly along the skin (the actuator's and caps' "
        "weight only as part of the preload)",
        f"friction held at the table's end values outside θ = {th[ok][0]:.4g} to {th[ok][-1]:.4g} rad "
        "(the closed skin takes the smallest opening's)",
    )
    if not np.all(steady[ok]):
        assumptions += (f"the strip did not reach steady sliding at {int((~steady[ok]).sum())} opening(s)",)
    return TabulatedFriction(th[ok], mu_f[ok] * w, mu_b[ok] * w, "foam", assumptions,
                             info={"basis": basis, "mu_forward": mu_f[ok], "mu_backward": mu_b[ok],
                                   "load_N_per_mm": w, "steady": steady[ok]})


def sand_table(design: Design, sand=None, *, openings: int = TABLE_OPENINGS, theta_top: float | None = None,
               n_axial: int = N_AXIAL, n_circ: int = N_CIRC, preset=None, panels: bool = True) -> TabulatedFriction:
    """The friction table of ``design``'s tube buried in ``sand`` (:class:`~kiriskin.friction.sand.Sand`,
    default bed): granular RFT's drag of the buried tube moving forward (+x) and backward (−x)
    (:func:`~kiriskin.friction.sand.sand_drag_per_mm`, per mm of the opened tube), sampled by
    :func:`tabulate` at ``openings`` openings from ``TABLE_THETA_START · top`` to ``top``
    (``theta_top``, e.g. the opening a crawl's stroke reaches; ``None``: the strip table's
    ``min(θ*, THETA_CAP · min λ)``).

    No load or weight enters: the grains' stress grows with depth, not with the skin's weight. The
    drag per mm of opened tube is turned into friction per mm of skin at rest (the crawl's material
    length) by the opened length over the rest length, ``1 + εx(θ)``: a factor common to both
    directions, so the anisotropy is the sand's. A ``sand.depth_mm`` not beyond the tube's outer
    radius at the table's largest opening is refused (the error names ``depth_mm``)."""
    from kiriskin.friction.params import SKIN_PRESET
    from kiriskin.friction.sand import ASSUMPTIONS, Sand, sand_drag_per_mm

    require_mechanism(design)
    sand = Sand() if sand is None else sand
    if not isinstance(sand, Sand):
        raise bad_value("sand", "a kiriskin.friction.sand.Sand", type(sand).__name__)
    preset = SKIN_PRESET if preset is None else preset
    if theta_top is None:
        th = table_openings(design, openings)
    else:
        top = float(theta_top)
        if not (np.isfinite(top) and top > 0):
            raise bad_value("theta_top", "> 0 and finite (rad)", theta_top)
        if int(openings) != openings or openings < 2:
            raise bad_value("openings", "an integer >= 2", openings)
        th = np.linspace(TABLE_THETA_START * top, top, int(openings))

    def per_mm_of_skin(theta):
        # the most open first: a depth check that fails names the radius of the table's largest opening
        top_first = np.atleast_1d(np.asarray(theta, float))[::-1]
        f, b = sand_drag_per_mm(design, sand, top_first, n_axial=n_axial, n_circ=n_circ, preset=preset,
                                panels=panels)
        stretch = 1.0 + strain_of_theta(design, top_first)
        return (f * stretch)[::-1], (b * stretch)[::-1]

    notes = (f"sand: the tube's axis {sand.depth_mm:g} mm below a flat surface of dry grains, RFT scale zeta "
             f"{sand.zeta:g} N/cm^3" + ("" if panels else ", the pop-ups alone (panels' in-plane drag left out)"),
             "friction per mm of skin: the buried tube's RFT drag forward and backward at the opening, over its "
             "rest length (no load or weight: the grains' stress grows with depth)",
             f"friction held at the table's end values outside θ = {th[0]:.4g} to {th[-1]:.4g} rad "
             "(the closed skin takes the smallest opening's)")
    t = tabulate(per_mm_of_skin, th, medium="sand", assumptions=notes + tuple(ASSUMPTIONS))
    return TabulatedFriction(t.theta, t.forward, t.backward, t.medium, t.assumptions,
                             info={"depth_mm": float(sand.depth_mm), "zeta": float(sand.zeta), "panels": bool(panels)})
