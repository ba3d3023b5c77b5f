"""Rigid counter-surfaces: a plane, and a plane with a roughness profile, all nodes at once.

A surface is described by a **gap function** ``g(x)`` of a point ``x`` (mm): ``g > 0`` outside
(on the side the normal points to, where the body is), ``g < 0`` inside. For a plane through
``p`` with unit normal ``n`` translated by ``o`` (the surface's rigid motion) it is the signed
distance ``g = n·(x - p - o)``. A rough plane adds a height field ``h`` over the plane's
in-plane coordinates, ``g = n·r - h(P₀ r)`` with ``r = x - p - o`` and ``P₀ = I - n nᵀ``: the
vertical gap to the rough surface (equal to the normal distance to first order in the slopes).
Every surface returns, for all points at once, ``g`` (n,), its gradient ``G = ∇g`` (n, 3) and
Hessian ``H = ∇²g`` (n, 3, 3); the contact normal is ``ν = G/|G|``.

Roughness profiles are sums of plane waves ``h(r) = Σ a_m cos(k_m·r + φ_m)`` (C∞, so the normal
and its derivative exist everywhere and are exact):

* :class:`SinusoidalProfile` — one wave of amplitude ``A`` and wavelength ``λ`` along a direction.
* :class:`RandomProfile` — a Gaussian random surface of RMS height ``σ`` and (Gaussian)
  correlation length ``ℓ`` (autocorrelation ``σ² exp(-|r|²/ℓ²)``), by seeded spectral synthesis:
  wave vectors drawn from the normalised power spectrum (a normal law of variance ``2/ℓ²`` per
  component), rounded to the lattice ``2π/extent`` so that the surface is periodic with period
  ``extent`` in both directions, equal wave vectors merged, and the amplitudes scaled so that the
  RMS over one period is exactly ``σ``.

>>> import numpy as np
>>> s = Plane(point=(0, 0, 30.0), normal=(0, 0, -1.0))
>>> g, G, H = s.gap(np.array([[1.0, 2.0, 29.5]]))
>>> float(g[0]), G[0].tolist()
(0.5, [0.0, 0.0, -1.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kiriskin.errors import bad_value


def _vec3(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise bad_value(name, "three finite numbers", v)
    return a


def _positive(name: str, v) -> float:
    if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and v > 0):
        raise bad_value(name, f"{name} > 0", v)
    return float(v)


@dataclass(frozen=True)
class Plane:
    """A rigid plane through ``point`` with unit ``normal`` pointing out of the surface, toward the body."""

    point: tuple = (0.0, 0.0, 0.0)
    normal: tuple = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        p = _vec3("point", self.point)
        n = _vec3("normal", self.normal)
        ln = float(np.linalg.norm(n))
        if not ln > 0:
            raise bad_value("normal", "a nonzero vector", self.normal)
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n / ln)

    @property
    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An orthonormal frame ``(t1, t2, n)`` of the plane (``t1`` along the axis least aligned with ``n``)."""
        n = self.normal
        e = np.eye(3)[int(np.argmin(np.abs(n)))]
        t1 = e - (e @ n) * n
        t1 /= np.linalg.norm(t1)
        return t1, np.cross(n, t1), n

    @property
    def bound(self) -> float:
        """Largest height of the surface over the plane (a plane: 0)."""
        return 0.0

    def gap(self, x: np.ndarray, offset=(0.0, 0.0, 0.0), *, derivatives: bool = True, hessian: bool = True):
        """``(g, G, H)`` of points ``x`` (n, 3) with the surface translated by ``offset`` (``H`` None
        with ``hessian=False``)."""
        x = np.asarray(x, dtype=float).reshape(-1, 3)
        g = (x - self.point - np.asarray(offset, float)) @ self.normal
        if not derivatives:
            return g, None, None
        return g, np.broadcast_to(self.normal, x.shape).copy(), np.zeros((len(x), 3, 3)) if hessian else None


def _waves(r: np.ndarray, a: np.ndarray, k: np.ndarray, phi: np.ndarray, derivatives: bool, hessian: bool = True):
    """Height, gradient and Hessian (``None`` without ``hessian``) of ``Σ a cos(k·r + φ)`` at points
    ``r`` (n, 3); ``k`` (m, 3)."""
    ph = r @ k.T + phi
    c = np.cos(ph) * a
    h = c.sum(axis=1)
    if not derivatives:
        return h, None, None
    s = np.sin(ph) * a
    return h, -(s @ k), -np.einsum("nm,mi,mj->nij", c, k, k, optimize=True) if hessian else None


@dataclass(frozen=True)
class SinusoidalProfile:
    """``h = A cos(2π d·r/λ)``, ``d`` the unit in-plane ``direction`` (a component along the normal is dropped)."""

    amplitude: float
    wavelength: float
    direction: tuple = (1.0, 0.0, 0.0)
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.amplitude) and self.amplitude >= 0):
            raise bad_value("amplitude", "amplitude >= 0", self.amplitude)
        _positive("wavelength", self.wavelength)
        object.__setattr__(self, "direction", _vec3("direction", self.direction))

    def modes(self, frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Amplitudes (m,), wave vectors (m, 3) and phases (m,) of the profile on a plane's frame."""
        n = frame[2]
        d = self.direction - (self.direction @ n) * n
        ld = float(np.linalg.norm(d))
        if ld < 1e-9 * float(np.linalg.norm(self.direction)) or ld == 0.0:
            raise bad_value("direction", "a direction not normal to the plane", self.direction.tolist())
        return (np.array([float(self.amplitude)]), (2 * np.pi / self.wavelength) * (d / ld)[None],
                np.array([float(self.phase)]))


@dataclass(frozen=True)
class RandomProfile:
    """A seeded Gaussian random height field (see module docstring), periodic with period ``extent`` (mm)."""

    rms: float
    correlation_length: float
    seed: int = 0
    extent: float = 100.0
    n_modes: int = 256
    _cache: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rms) and self.rms >= 0):
            raise bad_value("rms", "rms >= 0", self.rms)
        _positive("correlation_length", self.correlation_length)
        _positive("extent", self.extent)
        if self.extent < 4 * self.correlation_length:
            raise bad_value("extent", f"extent >= 4 correlation_length = {4 * self.correlation_length}",
                            self.extent)
        if not (int(self.n_modes) == self.n_modes and self.n_modes >= 1):
            raise bad_value("n_modes", "an integer >= 1", self.n_modes)

    def spectrum(self) -> tuple[np.ndarray, np.ndarray]:
        """Integer lattice wave numbers (m, 2) (units ``2π/extent``) and complex amplitudes (m,)."""
        if "s" not in self._cache:
            rng = np.random.default_rng(self.seed)
            k = rng.normal(0.0, np.sqrt(2.0) / self.correlation_length, size=(int(self.n_modes), 2))
            c = np.exp(1j * rng.uniform(0.0, 2 * np.pi, int(self.n_modes)))
            ik = np.rint(k * self.extent / (2 * np.pi)).astype(np.int64)
            # one half-plane: a wave at -k is the conjugate wave at +k
            flip = (ik[:, 0] < 0) | ((ik[:, 0] == 0) & (ik[:, 1] < 0))
            ik[flip] *= -1
            c[flip] = np.conj(c[flip])
            keep = np.any(ik != 0, axis=1)  # the mean height is the plane's
            ik, c = ik[keep], c[keep]
            uniq, inv = np.unique(ik, axis=0, return_inverse=True)
            cu = np.zeros(len(uniq), complex)
            np.add.at(cu, inv.ravel(), c)
            var = 0.5 * float(np.sum(np.abs(cu) ** 2))
            cu *= self.rms / np.sqrt(var) if var > 0 else 0.0
            self._cache["s"] = (uniq, cu)
        return self._cache["s"]

    def modes(self, frame):
        ik, c = self.spectrum()
        k2 = ik * (2 * np.pi / self.extent)
        k = k2[:, :1] * frame[0] + k2[:, 1:] * frame[1]
        return np.abs(c), k, np.angle(c)


@dataclass(frozen=True)
class RoughPlane:
    """A plane with a roughness profile: ``g = n·r - h(P₀ r)``, ``r = x - p - o`` (module docstring)."""

    plane: Plane
    profile: SinusoidalProfile | RandomProfile

    def __post_init__(self) -> None:
        if not isinstance(self.plane, Plane):
            raise bad_value("plane", "a Plane", self.plane)
        if not hasattr(self.profile, "modes"):
            raise bad_value("profile", "a SinusoidalProfile or RandomProfile", self.profile)
        self.profile.modes(self.plane.frame)  # validate the direction against the normal

    @property
    def normal(self) -> np.ndarray:
        return self.plane.normal

    @property
    def frame(self):
        return self.plane.frame

    @property
    def bound(self) -> float:
        """Largest height ``Σ |a_m|`` of the profile: ``g ≥ n·r - bound`` everywhere."""
        return float(np.abs(self.profile.modes(self.plane.frame)[0]).sum())

    @property
    def slope_bound(self) -> float:
        """Largest slope ``Σ |a_m| |k_m|`` of the profile: ``|h(r) - h(r')| ≤ slope_bound · |r - r'|``
        (in the plane)."""
        a, k, _ = self.profile.modes(self.plane.frame)
        return float(np.sum(np.abs(a) * np.linalg.norm(k, axis=1)))

    def height(self, x: np.ndarray, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Height ``h`` of the profile below points ``x`` (n, 3)."""
        r = np.asarray(x, float).reshape(-1, 3) - self.plane.point - np.asarray(offset, float)
        a, k, phi = self.profile.modes(self.plane.frame)
        return _waves(r, a, k, phi, False)[0]

    def gap(self, x: np.ndarray, offset=(0.0, 0.0, 0.0), *, derivatives: bool = True, hessian: bool = True):
        """``(g, G, H)`` of points ``x`` (n, 3) with the surface translated by ``offset`` (``H`` None
        with ``hessian=False``: the gradient alone costs a ninth of the Hessian).

        The wave vectors lie in the plane, so ``h(P₀ r) = h(r)`` and the chain rule through
        ``P₀`` is exact: ``G = n - ∇h``, ``H = -∇²h``.
        """
        x = np.asarray(x, dtype=float).reshape(-1, 3)
        n = self.plane.normal
        r = x - self.plane.point - np.asarray(offset, float)
        a, k, phi = self.profile.modes(self.plane.frame)
        h, dh, d2h = _waves(r, a, k, phi, derivatives, hessian)
        g = r @ n - h
        if not derivatives:
            return g, None, None
        return g, n - dh, -d2h if hessian else None


Surface = Plane | RoughPlane
