"""Implicit dynamics for the contact driver: HHT-α (Newmark family), lumped mass, Rayleigh damping.

The semi-discrete equations ``M a + C v + f(u) = F(t) + f_c(u)`` are integrated by the HHT-α
method (Hilber, Hughes & Taylor 1977): with ``R = F + f_c - f`` the out-of-balance force,

    M a₁ = (1 + α)(R₁ - C v₁) - α (R₀ - C v₀),
    u₁ = u₀ + Δt v₀ + Δt² ((1/2 - β) a₀ + β a₁),   v₁ = v₀ + Δt ((1 - γ) a₀ + γ a₁),

``β = (1 - α)²/4``, ``γ = 1/2 - α``, ``-1/3 ≤ α ≤ 0``. ``α = 0`` is the trapezoidal rule (no
numerical dissipation: a linear undamped oscillator keeps its energy exactly); ``α < 0`` damps
the high frequencies, second-order accurate. Each step is solved by Newton with the tangent
``M/(βΔt²) + (1 + α)(K + γ/(βΔt) C)``.

Mass is lumped at the nodes. With a panel thickness it is each panel's ``ρ t A`` shared equally
by its vertices and, for panels with a centre node (:func:`kiriskin.sim.model.from_panels`), that
centre; otherwise (no panels, a model file) the bars' volume ``ρ A L`` split between their ends.
Rayleigh damping ``C = a_M M + a_K K₀`` uses the elastic tangent ``K₀`` (without the contact
penalties) at the start of the dynamic step.
Units: mm, N, s, so mass is in tonnes (``ρ`` in t/mm³: 1.27 g/cm³ = 1.27·10⁻⁹ t/mm³).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.errors import bad_value


@dataclass(frozen=True)
class Dynamics:
    """HHT-α parameters: ``alpha`` in [-1/3, 0], Rayleigh ``mass_damping`` a_M (1/s) and
    ``stiffness_damping`` a_K (s)."""

    alpha: float = -0.05
    mass_damping: float = 0.0
    stiffness_damping: float = 0.0

    def __post_init__(self) -> None:
        if not -1.0 / 3.0 - 1e-12 <= self.alpha <= 0.0:
            raise bad_value("alpha", "-1/3 <= alpha <= 0", self.alpha)
        for key in ("mass_damping", "stiffness_damping"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0):
                raise bad_value(key, f"{key} >= 0", v)

    @property
    def beta(self) -> float:
        return 0.25 * (1.0 - self.alpha) ** 2

    @property
    def gamma(self) -> float:
        return 0.5 - self.alpha


@dataclass(frozen=True)
class Crossing:
    """How a quasi-static increment that Newton cannot follow (a snap, a stick-slip jump) is crossed
    dynamically: the increment is applied over ``ramp_steps`` HHT steps of ``1/steps_per_period`` of
    the lowest natural period ``T₁`` (at the start of the run), with mass-proportional damping of
    ratio ``damping_ratio`` at ``T₁``, then held until the kinetic energy and the residual vanish
    (at most ``max_periods`` periods); the state is then polished by quasi-static Newton.

    A skin that creeps to rest on friction (one node sliding ever more slowly) settles only as
    ``1/t``: so at the end of every ``polish_every`` steps after the ramp, once the kinetic energy
    is below ``polish_ke`` times the strain energy, quasi-static Newton (at most ``polish_iter``
    iterations) is tried from the moving state, and the crossing ends where it converges
    (``polish_every = 0``: only at rest). Where it does not — Newton cycles between the sliding points'
    active sets, as with ``µs > µk`` a point may have no state — and ``polish_at_rest``, it is tried again
    with every contact point at rest: the motion has all but stopped, and a point that has stopped sliding
    is held by static friction again (the stick condition of Karnopp's friction model, *J. Dyn. Syst.
    Meas. Control* 107, 1985), which tests each point afresh."""

    alpha: float = -0.1
    damping_ratio: float = 1.0
    steps_per_period: int = 20
    ramp_steps: int = 5
    max_periods: float = 200.0
    polish_every: int = 20
    polish_ke: float = 1e-5
    polish_iter: int = 20
    polish_at_rest: bool = True

    def __post_init__(self) -> None:
        Dynamics(alpha=self.alpha)
        if not self.damping_ratio >= 0:
            raise bad_value("damping_ratio", "damping_ratio >= 0", self.damping_ratio)
        for key in ("steps_per_period", "ramp_steps", "polish_iter"):
            if int(getattr(self, key)) < 1:
                raise bad_value(key, f"{key} >= 1", getattr(self, key))
        if int(self.polish_every) < 0:
            raise bad_value("polish_every", "polish_every >= 0 (0: polish only at rest)", self.polish_every)
        if not (np.isfinite(self.polish_ke) and self.polish_ke >= 0):
            raise bad_value("polish_ke", "polish_ke >= 0 and finite", self.polish_ke)


def lumped_mass(model, density: float, *, thickness=None) -> np.ndarray:
    """Nodal masses (N,) in tonnes for ``density`` (t/mm³) — see the module docstring.

    >>> import numpy as np
    >>> from kiriskin.sim.model import from_panels
    >>> m = from_panels(np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0.]]), [[0, 1, 2, 3]])
    >>> mass = lumped_mass(m, 1.0, thickness=0.5)
    >>> float(mass.sum()), float(mass[4])
    (1.0, 0.2)
    """
    from kiriskin.sim.model import _polygon_area_centroid

    if not (np.isfinite(density) and density > 0):
        raise bad_value("density", "density > 0", density)
    n = model.n_nodes
    mass = np.zeros(n)
    if thickness is not None and model.panels:
        t = np.broadcast_to(np.asarray(thickness, float), (len(model.panels),))
        n_centres = sum(len(p) > 3 for p in model.panels)
        centre = n - n_centres
        for i, p in enumerate(model.panels):
            area, cent, _ = _polygon_area_centroid(model.nodes[p])
            owners = list(p)
            if len(p) > 3:  # from_panels appends the centres in panel order: check it is that node
                if centre < n and np.allclose(model.nodes[centre], cent, atol=1e-9 * max(1.0, np.abs(cent).max())):
                    owners.append(centre)
                centre += 1
            np.add.at(mass, owners, density * t[i] * abs(area) / len(owners))
        if np.all(mass > 0):
            return mass
    L = np.linalg.norm(model.nodes[model.bars[:, 1]] - model.nodes[model.bars[:, 0]], axis=1)
    bar_mass = np.zeros(n)
    np.add.at(bar_mass, model.bars.ravel(), np.repeat(0.5 * density * model.bar_area * L, 2))
    return np.where(mass > 0, mass, bar_mass)
